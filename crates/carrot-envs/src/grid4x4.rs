//! `grid4x4`: the 4x4 gridworld whose Q-table is the refresher's 16 x 4 matrix.
//!
//! The refresher draws a 4x4 grid with states s1 at (0,0) to s16 at (3,3)
//! and a Q-table of 16 states by 4 actions, without fixing the rewards. This
//! world fills them in the spirit of the delivery grid
//! ([`crate::delivery`]):
//!
//! ```text
//!   s1  S   s2  .   s3  .   s4  .        S start, X hazard, G goal
//!   s5  .   s6  X   s7  .   s8  .
//!   s9  .   s10 .   s11 X   s12 .
//!   s13 .   s14 .   s15 .   s16 G
//! ```
//!
//! * States s1..s16, row-major: s(4r + c + 1) is the cell (r, c).
//! * Actions up, down, left, right (a1 ↑, a2 ↓, a3 ←, a4 →).
//! * Entering any state costs -1; walking into the edge keeps the agent in
//!   place and still costs -1.
//! * Entering s6 or s11, the hazards, gives -10 and sends the agent back to
//!   s1; the episode goes on.
//! * Entering s16, the goal, gives +10 and ends the episode.
//! * Start s1, discount γ = 0.9, no slip (options: `slip=P`, `discount=G`).
//!
//! The shortest safe paths take six moves (along the edges, or through s7 or
//! s10), so Q*(s1, right) = -(1 + 0.9 + ... + 0.9⁴) + 0.9⁵ × 10 = 1.8098.

use carrot_core::{GridWorld, Mdp, ModelError};

use crate::delivery::numbered_grid;

/// The registry name.
pub const NAME: &str = "grid4x4";

/// The map: `S` start, `.` open, `X` hazard, `G` goal.
pub const MAP: [&str; 4] = ["S...", ".X..", "..X.", "...G"];

/// The 4x4 gridworld's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid4x4 {
    /// Probability of slipping to one of the two perpendicular moves (0).
    pub slip: f64,
    /// Discount γ (0.9).
    pub discount: f64,
}

impl Default for Grid4x4 {
    fn default() -> Self {
        Grid4x4 { slip: 0.0, discount: 0.9 }
    }
}

impl Grid4x4 {
    /// The grid description.
    pub fn grid(&self) -> GridWorld {
        numbered_grid(&MAP, -1.0, -10.0, 10.0, self.slip, self.discount)
    }

    /// Build the model.
    pub fn build(&self) -> Result<Mdp, ModelError> {
        self.grid().build(NAME)
    }
}

/// The 4x4 gridworld with its default parameters.
pub fn grid4x4() -> Mdp {
    Grid4x4::default().build().expect("the 4x4 grid is a valid model")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{optimal_q, outcomes};

    const UP: usize = 0;
    const DOWN: usize = 1;
    const LEFT: usize = 2;
    const RIGHT: usize = 3;

    #[test]
    fn shape_matches_the_slide() {
        let m = grid4x4();
        assert_eq!((m.num_states(), m.num_actions()), (16, 4));
        let names: Vec<String> = (1..=16).map(|i| format!("s{i}")).collect();
        assert_eq!(m.state_names(), names.as_slice());
        assert_eq!(m.action_names(), ["up", "down", "left", "right"]);
        let layout = m.layout().unwrap();
        assert_eq!((layout.rows, layout.cols), (4, 4));
        // s16 sits at (3, 3)
        assert_eq!(layout.cell_state[3 * 4 + 3], Some(15));
        assert_eq!((0..16).filter(|&s| m.is_terminal(s)).collect::<Vec<_>>(), [15]);
    }

    #[test]
    fn moves_hazards_and_goal() {
        let m = grid4x4();
        assert_eq!(outcomes(&m, 0, RIGHT), [(1, 1.0, -1.0, false)]);
        assert_eq!(outcomes(&m, 0, LEFT), [(0, 1.0, -1.0, false)]);
        assert_eq!(outcomes(&m, 1, DOWN), [(0, 1.0, -10.0, false)]);
        assert_eq!(outcomes(&m, 11, LEFT), [(0, 1.0, -10.0, false)]);
        assert_eq!(outcomes(&m, 11, DOWN), [(15, 1.0, 10.0, true)]);
        assert_eq!(outcomes(&m, 14, RIGHT), [(15, 1.0, 10.0, true)]);
        assert_eq!(outcomes(&m, 3, UP), [(3, 1.0, -1.0, false)]);
    }

    #[test]
    fn optimal_value_of_the_start() {
        let q = optimal_q(&grid4x4());
        let expected = -(1.0 + 0.9 + 0.81 + 0.729 + 0.6561) + 0.59049 * 10.0;
        assert!((q[RIGHT] - expected).abs() < 1e-9, "{}", q[RIGHT]);
        assert!((q[DOWN] - expected).abs() < 1e-9);
    }
}
