//! [`GridWorld`]: a grid of cells turned into an [`Mdp`].
//!
//! One definition of grid movement serves the built-in grids and the ASCII
//! map files, so they cannot drift apart.
//!
//! * States are the cells that are not walls, in row-major order.
//! * Each action moves in one [`Direction`]. Walking into a wall or the edge
//!   keeps the agent in place; it still "enters" its own cell and receives
//!   that cell's reward.
//! * With slip probability `p` (the *total* probability of not moving as
//!   intended), the intended move happens with probability `1 - p` and each
//!   perpendicular move with `p / 2` (outcomes listed in that order:
//!   intended, counter-clockwise, clockwise; equal next states are not
//!   merged). The textbooks' "0.8 intended, 0.1 to each side" is `p = 0.2`.
//! * Entering a cell pays the cell's reward. Entering a goal ends the
//!   episode. Entering a hazard either ends the episode or sends the agent
//!   back to the start distribution ([`HazardMode`]), paying the hazard's
//!   reward either way.
//! * Since every move pays the reward of the cell it enters, the model keeps
//!   the cell rewards as its [`Mdp::state_rewards`] (the outcomes carry no
//!   reward of their own), and a resetting hazard is one of its
//!   [`Mdp::reset_states`]: the model's outcomes go straight from the move
//!   into the hazard to the start states, and file formats can still write
//!   the move as entering the hazard.

use crate::error::ModelError;
use crate::mdp::{Direction, GridLayout, Mdp, MdpBuilder, OutcomeSpec, RewardTiming};

/// What a cell is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// An ordinary cell.
    Open,
    /// Not a state; moves into it stay in place.
    Wall,
    /// A start cell (the start distribution is uniform over them).
    Start,
    /// Entering it ends the episode.
    Goal,
    /// Entering it ends the episode or restarts it, by [`HazardMode`].
    Hazard,
}

impl CellKind {
    /// The map character of this kind.
    pub fn symbol(self) -> char {
        match self {
            CellKind::Open => '.',
            CellKind::Wall => '#',
            CellKind::Start => 'S',
            CellKind::Goal => 'G',
            CellKind::Hazard => 'X',
        }
    }
}

/// One cell: its kind and the reward received on entering it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Kind.
    pub kind: CellKind,
    /// Reward on entering.
    pub reward: f64,
}

/// What entering a hazard does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HazardMode {
    /// The episode ends there.
    #[default]
    End,
    /// The agent is sent back to the start; the episode goes on.
    Reset,
}

/// A grid world description.
#[derive(Debug, Clone, PartialEq)]
pub struct GridWorld {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Cells, row-major.
    pub cells: Vec<Cell>,
    /// Total probability of slipping to a perpendicular direction (half to each side).
    pub slip: f64,
    /// What hazards do.
    pub hazard: HazardMode,
    /// Discount γ.
    pub discount: f64,
    /// The actions: a name and a direction each.
    pub actions: Vec<(String, Direction)>,
    /// State names, one per non-wall cell; `None` gives `r<row>c<col>`.
    pub state_names: Option<Vec<String>>,
    /// A time limit.
    pub max_steps: Option<u32>,
    /// When a cell's reward is paid: on entering it (the default) or for
    /// being in it (Russell & Norvig); see [`RewardTiming`].
    pub reward_timing: RewardTiming,
}

impl GridWorld {
    /// The four moves named up, down, left, right.
    pub fn compass_actions() -> Vec<(String, Direction)> {
        vec![
            ("up".into(), Direction::Up),
            ("down".into(), Direction::Down),
            ("left".into(), Direction::Left),
            ("right".into(), Direction::Right),
        ]
    }

    /// Build the model.
    pub fn build(&self, name: &str) -> Result<Mdp, ModelError> {
        let (rows, cols) = (self.rows, self.cols);
        if rows.checked_mul(cols) != Some(self.cells.len()) {
            return Err(ModelError::Shape(format!(
                "a {rows}x{cols} grid needs {} cells, found {}",
                rows.saturating_mul(cols),
                self.cells.len()
            )));
        }
        if !(0.0..=1.0).contains(&self.slip) {
            return Err(ModelError::Shape(format!("slip probability must be in [0, 1], found {}", self.slip)));
        }
        let mut cell_state = vec![None; self.cells.len()];
        let mut n = 0u32;
        for (i, c) in self.cells.iter().enumerate() {
            if c.kind != CellKind::Wall {
                cell_state[i] = Some(n);
                n += 1;
            }
        }
        let ns = n as usize;
        let na = self.actions.len();
        let starts: Vec<usize> = self
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.kind == CellKind::Start)
            .filter_map(|(i, _)| cell_state[i].map(|s| s as usize))
            .collect();
        if starts.is_empty() {
            return Err(ModelError::Shape("the grid has no start cell".into()));
        }
        let p_start = 1.0 / starts.len() as f64;
        let mut b = MdpBuilder::new(ns, na);
        b.name(name).discount(self.discount).max_steps(self.max_steps).reward_timing(self.reward_timing);
        b.start(starts.iter().map(|&s| (s, p_start)).collect());
        let names = match &self.state_names {
            Some(v) => v.clone(),
            None => (0..self.cells.len())
                .filter(|&i| cell_state[i].is_some())
                .map(|i| format!("r{}c{}", i / cols, i % cols))
                .collect(),
        };
        b.state_names(names);
        b.action_names(self.actions.iter().map(|(n, _)| n.clone()).collect());
        let moves_per_action = if self.slip > 0.0 { 3 } else { 1 };
        let acting = self
            .cells
            .iter()
            .filter(|c| match c.kind {
                CellKind::Wall | CellKind::Goal => false,
                CellKind::Hazard => self.hazard == HazardMode::Reset,
                _ => true,
            })
            .count();
        b.reserve_outcomes(acting * na * moves_per_action);
        let target = |i: usize, d: Direction| -> usize {
            let (dr, dc) = d.delta();
            let (r, c) = ((i / cols) as isize + dr, (i % cols) as isize + dc);
            if r < 0 || c < 0 || r >= rows as isize || c >= cols as isize {
                return i;
            }
            let j = r as usize * cols + c as usize;
            if self.cells[j].kind == CellKind::Wall {
                i
            } else {
                j
            }
        };
        for (i, cell) in self.cells.iter().enumerate() {
            let Some(s) = cell_state[i] else { continue };
            let s = s as usize;
            if matches!(cell.kind, CellKind::Goal) || (cell.kind == CellKind::Hazard && self.hazard == HazardMode::End)
            {
                b.terminal(s);
                continue;
            }
            for (a, &(_, d)) in self.actions.iter().enumerate() {
                let [ccw, cw] = d.perpendicular();
                let moves = [(d, 1.0 - self.slip), (ccw, self.slip / 2.0), (cw, self.slip / 2.0)];
                let moves = if self.slip > 0.0 { &moves[..] } else { &[(d, 1.0)][..] };
                for &(dir, p) in moves {
                    // `target` never lands on a wall, so `j` always has a state.
                    let next = cell_state[target(i, dir)].unwrap_or(s as u32) as usize;
                    b.outcome(s, a, OutcomeSpec::new(next, p, 0.0));
                }
            }
        }
        if self.hazard == HazardMode::Reset {
            for (i, c) in self.cells.iter().enumerate() {
                if let (CellKind::Hazard, Some(s)) = (c.kind, cell_state[i]) {
                    b.reset_state(s as usize);
                }
            }
        }
        b.state_rewards(
            self.cells.iter().zip(&cell_state).filter(|(_, st)| st.is_some()).map(|(c, _)| c.reward).collect(),
        );
        b.layout(GridLayout {
            rows,
            cols,
            cells: self.cells.iter().map(|c| c.kind.symbol()).collect(),
            cell_state,
            action_dirs: self.actions.iter().map(|&(_, d)| Some(d)).collect(),
        });
        b.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(kind: CellKind, reward: f64) -> Cell {
        Cell { kind, reward }
    }

    #[test]
    fn walls_and_edges_keep_you_in_place() {
        let g = GridWorld {
            rows: 1,
            cols: 3,
            cells: vec![cell(CellKind::Start, -1.0), cell(CellKind::Wall, 0.0), cell(CellKind::Goal, 5.0)],
            slip: 0.0,
            hazard: HazardMode::End,
            discount: 1.0,
            actions: GridWorld::compass_actions(),
            state_names: None,
            max_steps: None,
            reward_timing: RewardTiming::OnEntering,
        };
        let m = g.build("t").unwrap();
        assert_eq!(m.num_states(), 2);
        assert_eq!(m.state_names(), ["r0c0", "r0c2"]);
        for a in 0..4 {
            let o: Vec<_> = m.outcomes(0, a).collect();
            assert_eq!((o.len(), o[0].next, o[0].reward), (1, 0, -1.0));
        }
        assert!(m.is_terminal(1));
    }

    #[test]
    fn slip_goes_perpendicular_and_hazards_reset() {
        let g = GridWorld {
            rows: 2,
            cols: 2,
            cells: vec![
                cell(CellKind::Start, -1.0),
                cell(CellKind::Hazard, -10.0),
                cell(CellKind::Open, -1.0),
                cell(CellKind::Goal, 10.0),
            ],
            slip: 0.2,
            hazard: HazardMode::Reset,
            discount: 0.9,
            actions: GridWorld::compass_actions(),
            state_names: None,
            max_steps: None,
            reward_timing: RewardTiming::OnEntering,
        };
        let m = g.build("t").unwrap();
        // from the start, "right": 0.8 into the hazard (back to start, -10),
        // 0.1 up (edge: stay, -1), 0.1 down (to r1c0, -1)
        let o: Vec<_> = m.outcomes(0, 3).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(o, vec![(0, 0.8, -10.0, false), (0, 0.1, -1.0, false), (2, 0.1, -1.0, false)]);
        assert!(!m.is_terminal(1));
        assert!(m.is_terminal(3));
        // the hazard is a reset state; as given, the move enters it
        assert_eq!(m.reset_states(), [1]);
        assert_eq!(m.state_rewards(), Some(&[-1.0, -10.0, -1.0, 10.0][..]));
        let given: Vec<_> = m.given_outcomes(0, 3).map(|o| (o.next, o.prob, o.reward)).collect();
        assert_eq!(given, vec![(1, 0.8, -10.0), (0, 0.1, -1.0), (2, 0.1, -1.0)]);
    }
}
