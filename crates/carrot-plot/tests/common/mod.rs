//! A small grid with every kind of cell, solved exactly.
#![allow(dead_code)]

use carrot_algos::planners::{value_iteration, ValueIteration};
use carrot_core::{Cell, CellKind, GridWorld, HazardMode, Mdp, QTable, RewardTiming};

/// ```text
/// S . . .
/// . # . X
/// . . . G
/// ```
pub fn grid() -> Mdp {
    let c = |kind, reward| Cell { kind, reward };
    let (o, w, x, g, s) = (
        c(CellKind::Open, -0.04),
        c(CellKind::Wall, 0.0),
        c(CellKind::Hazard, -1.0),
        c(CellKind::Goal, 1.0),
        c(CellKind::Start, -0.04),
    );
    GridWorld {
        rows: 3,
        cols: 4,
        cells: vec![s, o, o, o, o, w, o, x, o, o, o, g],
        slip: 0.0,
        hazard: HazardMode::End,
        discount: 0.9,
        actions: GridWorld::compass_actions(),
        state_names: None,
        max_steps: Some(50),
        reward_timing: RewardTiming::OnEntering,
    }
    .build("tiny-grid")
    .unwrap()
}

/// The optimal Q-table of [`grid`].
pub fn solved(m: &Mdp) -> QTable {
    value_iteration(m, &ValueIteration::default()).unwrap().q
}

/// The cell index of (row, col) in [`grid`].
pub fn cell(r: usize, c: usize) -> usize {
    r * 4 + c
}
