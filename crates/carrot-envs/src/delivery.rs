//! `delivery-grid`: the refresher's 3x3 delivery gridworld.
//!
//! A robot delivers a package from s1 to s9 while avoiding a hazard at s5:
//!
//! ```text
//!   s1 S   s2 .   s3 .        S start, X hazard, G goal
//!   s4 .   s5 X   s6 .
//!   s7 .   s8 .   s9 G
//! ```
//!
//! * States s1..s9, row-major from the top left (indices 0..8).
//! * Actions up, down, left, right: the refresher's a1 ↑, a2 ↓, a3 ←, a4 →,
//!   in that order (indices 0..3).
//! * Entering any state costs -1 (the battery drains 1%). Walking into the
//!   edge keeps the robot in place and still costs -1.
//! * Entering s5, the hazard, gives -10 and sends the robot back to s1 to
//!   start again ([`HazardMode::Reset`]); the episode goes on. s5 stays a
//!   state of the model, but no move ever ends there.
//! * Entering s9, the goal, gives +10 and ends the episode.
//! * Start s1, discount γ = 0.9, no slip (options: `slip=P`, `discount=G`).
//!
//! The optimal policy goes around the hazard in four moves, for example
//! s1 → s2 → s3 → s6 → s9: Q*(s1, right) = -1 - 0.9 - 0.81 + 0.729 × 10 = 4.58.

use carrot_core::{Cell, CellKind, GridWorld, HazardMode, Mdp, ModelError, RewardTiming};

/// The registry name.
pub const NAME: &str = "delivery-grid";

/// The map: `S` start, `.` open, `X` hazard, `G` goal.
pub const MAP: [&str; 3] = ["S..", ".X.", "..G"];

/// The delivery gridworld's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeliveryGrid {
    /// Probability of slipping to one of the two perpendicular moves (0).
    pub slip: f64,
    /// Discount γ (0.9).
    pub discount: f64,
}

impl Default for DeliveryGrid {
    fn default() -> Self {
        DeliveryGrid { slip: 0.0, discount: 0.9 }
    }
}

impl DeliveryGrid {
    /// The grid description.
    pub fn grid(&self) -> GridWorld {
        numbered_grid(&MAP, -1.0, -10.0, 10.0, self.slip, self.discount)
    }

    /// Build the model.
    pub fn build(&self) -> Result<Mdp, ModelError> {
        self.grid().build(NAME)
    }
}

/// The delivery gridworld with its default parameters.
pub fn delivery_grid() -> Mdp {
    DeliveryGrid::default().build().expect("the delivery grid is a valid model")
}

/// A grid without walls whose states are named s1..sN row-major, from a map
/// of `S`, `.`, `X`, `G`: entering `S` or `.` pays `step`, `X` pays `hazard`
/// and sends the agent back to the start, `G` pays `goal` and ends the
/// episode. Actions up, down, left, right.
pub(crate) fn numbered_grid(map: &[&str], step: f64, hazard: f64, goal: f64, slip: f64, discount: f64) -> GridWorld {
    let cells: Vec<Cell> = map
        .iter()
        .flat_map(|row| row.chars())
        .map(|c| match c {
            'S' => Cell { kind: CellKind::Start, reward: step },
            'X' => Cell { kind: CellKind::Hazard, reward: hazard },
            'G' => Cell { kind: CellKind::Goal, reward: goal },
            _ => Cell { kind: CellKind::Open, reward: step },
        })
        .collect();
    GridWorld {
        rows: map.len(),
        cols: map.first().map_or(0, |r| r.len()),
        state_names: Some((1..=cells.len()).map(|i| format!("s{i}")).collect()),
        cells,
        slip,
        hazard: HazardMode::Reset,
        discount,
        actions: GridWorld::compass_actions(),
        max_steps: None,
        reward_timing: RewardTiming::OnEntering,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{optimal_q, outcomes};

    const UP: usize = 0;
    const DOWN: usize = 1;
    const RIGHT: usize = 3;

    #[test]
    fn names_and_shape() {
        let m = delivery_grid();
        assert_eq!(m.name(), "delivery-grid");
        assert_eq!(m.state_names(), ["s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9"]);
        assert_eq!(m.action_names(), ["up", "down", "left", "right"]);
        assert_eq!(m.start(), [(0, 1.0)]);
        assert_eq!(m.discount(), 0.9);
        let terminal: Vec<bool> = (0..9).map(|s| m.is_terminal(s)).collect();
        assert_eq!(terminal, [false, false, false, false, false, false, false, false, true]);
        assert_eq!(m.layout().unwrap().cells.iter().collect::<String>(), "S...X...G");
    }

    #[test]
    fn the_refreshers_moves() {
        let m = delivery_grid();
        // (next, prob, reward, terminated)
        assert_eq!(outcomes(&m, 0, RIGHT), [(1, 1.0, -1.0, false)]);
        assert_eq!(outcomes(&m, 1, DOWN), [(0, 1.0, -10.0, false)]);
        assert_eq!(outcomes(&m, 5, DOWN), [(8, 1.0, 10.0, true)]);
        assert_eq!(outcomes(&m, 0, UP), [(0, 1.0, -1.0, false)]);
        assert_eq!(outcomes(&m, 3, RIGHT), [(0, 1.0, -10.0, false)]);
        // s5 is never entered
        assert!(!m.reachable()[4]);
    }

    #[test]
    fn optimal_values_go_around_the_hazard() {
        let m = delivery_grid();
        let q = optimal_q(&m);
        let at = |s: usize, a: usize| q[s * 4 + a];
        let expected = -1.0 - 0.9 - 0.81 + 0.729 * 10.0;
        assert!((at(0, RIGHT) - expected).abs() < 1e-9, "{}", at(0, RIGHT));
        assert!((at(0, DOWN) - expected).abs() < 1e-9);
        assert!((at(5, DOWN) - 10.0).abs() < 1e-9);
        // from s2 going down into the hazard is worse than going right
        assert!(at(1, DOWN) < at(1, RIGHT));
    }

    #[test]
    fn slip_spreads_over_perpendicular_moves() {
        let m = DeliveryGrid { slip: 0.2, discount: 0.9 }.build().unwrap();
        // right from s1: 0.8 to s2, 0.1 up (edge: stay), 0.1 down to s4
        assert_eq!(outcomes(&m, 0, RIGHT), [(1, 0.8, -1.0, false), (0, 0.1, -1.0, false), (3, 0.1, -1.0, false)]);
    }
}
