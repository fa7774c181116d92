//! `random-walk`: Sutton & Barto's random walk (Example 6.2; with 19 states
//! and a reward of -1 on the left, the walk of Figure 7.2).
//!
//! ```text
//!   left-end  A  B  C  D  E  right-end       (states=5: Example 6.2)
//!      0      1  2  3  4  5      6
//! ```
//!
//! * States: the two ends (terminal) and `states` cells between them, named
//!   `A`, `B`, ... (`s1`, `s2`, ... past 26 cells). The ends are states 0
//!   and `states + 1`.
//! * Actions `left` and `right`, each moving one cell for certain; under the
//!   uniform random policy (`carrot predict random-walk uniform`) this is the
//!   book's walk, each step left or right with probability 1/2.
//! * Stepping onto the right end pays `right` (1) and ends the episode;
//!   onto the left end pays `left` (0) and ends it; every other step pays 0.
//! * Start: the middle cell (C for 5 cells, J for 19; the right one of the
//!   two middle cells when `states` is even). Discount γ = 1.
//!
//! The values under the uniform random policy with `left=0`, `right=1` are
//! `V(k) = k / (states + 1)` for cell `k` (1/6 .. 5/6 for Example 6.2);
//! with `left=-1` they are `V(k) = 2k / (states + 1) - 1` (-0.9 .. 0.9 for
//! Figure 7.2's 19 cells).

use carrot_core::{Mdp, MdpBuilder, ModelError, OutcomeSpec};

/// The registry name.
pub const NAME: &str = "random-walk";

/// The most cells a walk may have.
pub const MAX_CELLS: usize = 1 << 20;

/// The walk's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomWalk {
    /// The cells between the ends (5).
    pub states: usize,
    /// The reward for stepping onto the left end (0).
    pub left: f64,
    /// The reward for stepping onto the right end (1).
    pub right: f64,
}

impl Default for RandomWalk {
    fn default() -> Self {
        RandomWalk { states: 5, left: 0.0, right: 1.0 }
    }
}

/// The name of cell `k` (from 1) of a walk of `cells` cells.
fn cell_name(k: usize, cells: usize) -> String {
    if cells <= 26 {
        char::from(b'A' + (k - 1) as u8).to_string()
    } else {
        format!("s{k}")
    }
}

impl RandomWalk {
    /// Build the model.
    pub fn build(&self) -> Result<Mdp, ModelError> {
        let n = self.states;
        if !(1..=MAX_CELLS).contains(&n) {
            return Err(ModelError::Shape(format!("a random walk needs 1..={MAX_CELLS} states, found {n}")));
        }
        if !(self.left.is_finite() && self.right.is_finite()) {
            return Err(ModelError::Shape(format!(
                "the rewards at the ends must be finite, found left={} and right={}",
                self.left, self.right
            )));
        }
        let total = n + 2;
        let mut names = Vec::with_capacity(total);
        names.push("left-end".to_string());
        names.extend((1..=n).map(|k| cell_name(k, n)));
        names.push("right-end".to_string());
        let mut b = MdpBuilder::new(total, 2);
        b.name(NAME)
            .state_names(names)
            .action_names(vec!["left".into(), "right".into()])
            .discount(1.0)
            .start(vec![(n / 2 + 1, 1.0)]);
        b.terminal(0).terminal(n + 1);
        // the rewards are paid on entering the ends, as the course format writes them
        let mut rewards = vec![0.0; total];
        (rewards[0], rewards[n + 1]) = (self.left, self.right);
        b.state_rewards(rewards);
        for k in 1..=n {
            b.outcome(k, 0, OutcomeSpec::new(k - 1, 1.0, 0.0)).outcome(k, 1, OutcomeSpec::new(k + 1, 1.0, 0.0));
        }
        b.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::outcomes;

    #[test]
    fn example_6_2_has_five_cells_between_two_terminal_ends_and_starts_at_c() {
        let m = RandomWalk::default().build().unwrap();
        assert_eq!(m.num_states(), 7);
        assert_eq!(m.state_names(), ["left-end", "A", "B", "C", "D", "E", "right-end"]);
        assert_eq!(m.start(), [(3, 1.0)]);
        assert!(m.is_terminal(0) && m.is_terminal(6) && !m.is_terminal(3));
        assert_eq!(outcomes(&m, 5, 1), vec![(6, 1.0, 1.0, true)]);
        assert_eq!(outcomes(&m, 1, 0), vec![(0, 1.0, 0.0, true)]);
        assert_eq!(outcomes(&m, 3, 0), vec![(2, 1.0, 0.0, false)]);
        assert_eq!(m.discount(), 1.0);
    }

    #[test]
    fn figure_7_2_has_nineteen_cells_starting_at_j_and_minus_one_on_the_left() {
        let m = RandomWalk { states: 19, left: -1.0, right: 1.0 }.build().unwrap();
        assert_eq!(m.num_states(), 21);
        assert_eq!(m.state_names()[m.start()[0].0 as usize], "J");
        assert_eq!(outcomes(&m, 1, 0), vec![(0, 1.0, -1.0, true)]);
        assert!(RandomWalk { states: 0, ..RandomWalk::default() }.build().is_err());
    }
}
