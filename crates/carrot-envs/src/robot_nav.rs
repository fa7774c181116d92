//! `robot-nav`: the course's robot navigation, on Russell & Norvig's 4x3 world.
//!
//! The course text describes robot navigation as: the state is the location,
//! the actions are forward, back, left and right, rewards are given per cell,
//! and movement defines the transitions. This module fixes the grid to the
//! course textbook's own example (Russell & Norvig, *Artificial Intelligence:
//! A Modern Approach*, ch. 17 and 21):
//!
//! ```text
//!   y=3   (1,3) .   (2,3) .   (3,3) .   (4,3) G +1
//!   y=2   (1,2) .   (2,2) #   (3,2) .   (4,2) X -1
//!   y=1   (1,1) S   (2,1) .   (3,1) .   (4,1) .
//!         x=1       x=2       x=3       x=4
//! ```
//!
//! * States are the 11 open cells, named `(x,y)` with column x in 1..4 and
//!   row y in 1..3 counted from the bottom, as in the book. They are numbered
//!   row-major from the top left: `(1,3)` is state 0, `(4,3)` state 3,
//!   `(1,2)` state 4, `(4,2)` state 6, `(1,1)` state 7, `(4,1)` state 10.
//! * Actions forward, back, left, right are fixed compass headings, not turns
//!   of a robot with a heading: forward moves north (y + 1), back south
//!   (y - 1), left west (x - 1), right east (x + 1).
//! * The robot slips: the intended move happens with probability 0.8 and each
//!   perpendicular move with 0.1 (option `slip=P` gives 1 - P and P/2).
//!   Moving into the wall at (2,2) or the edge keeps it in place.
//! * Rewards are given on entering a cell: +1 for (4,3), -1 for (4,2), both
//!   terminal, and -0.04 for every other cell (option `step_reward=R`),
//!   including the cell the robot stays in when it bumps.
//! * Start (1,1); discount γ = 1 (option `discount=G`).
//!
//! Russell & Norvig pay R(s) for *being in* s, and the model declares that
//! convention ([`RewardTiming::ForBeingIn`]): `carrot solve robot-nav`
//! reports their utilities U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s'), so
//! U(1,1) = 0.705 as in Fig. 17.3. The agent still receives R(s') on
//! entering s' step by step (that is what a learner samples); the value
//! of those rewards, V(s), is one step short of U: U(s) = R(s) + γ V(s)
//! (V(1,1) = 0.745 at γ = 1). The optimal policies are the same.

use carrot_core::{Cell, CellKind, Direction, GridWorld, HazardMode, Mdp, ModelError, RewardTiming};

/// The registry name.
pub const NAME: &str = "robot-nav";

/// The robot-navigation world's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotNav {
    /// Probability of slipping to one of the two perpendicular moves (0.2).
    pub slip: f64,
    /// Discount γ (1).
    pub discount: f64,
    /// Reward on entering a non-terminal cell (-0.04).
    pub step_reward: f64,
}

impl Default for RobotNav {
    fn default() -> Self {
        RobotNav { slip: 0.2, discount: 1.0, step_reward: -0.04 }
    }
}

impl RobotNav {
    /// The actions: forward (north), back (south), left (west), right (east).
    pub fn actions() -> Vec<(String, Direction)> {
        vec![
            ("forward".into(), Direction::Up),
            ("back".into(), Direction::Down),
            ("left".into(), Direction::Left),
            ("right".into(), Direction::Right),
        ]
    }

    /// The grid description.
    pub fn grid(&self) -> GridWorld {
        let open = Cell { kind: CellKind::Open, reward: self.step_reward };
        let wall = Cell { kind: CellKind::Wall, reward: 0.0 };
        let start = Cell { kind: CellKind::Start, reward: self.step_reward };
        let goal = Cell { kind: CellKind::Goal, reward: 1.0 };
        let pit = Cell { kind: CellKind::Hazard, reward: -1.0 };
        #[rustfmt::skip]
        let cells = vec![
            open,  open, open, goal,
            open,  wall, open, pit,
            start, open, open, open,
        ];
        let mut names = Vec::new();
        for y in (1..=3).rev() {
            for x in 1..=4 {
                if (x, y) != (2, 2) {
                    names.push(format!("({x},{y})"));
                }
            }
        }
        GridWorld {
            rows: 3,
            cols: 4,
            cells,
            slip: self.slip,
            hazard: HazardMode::End,
            discount: self.discount,
            actions: RobotNav::actions(),
            state_names: Some(names),
            max_steps: None,
            reward_timing: RewardTiming::ForBeingIn,
        }
    }

    /// Build the model.
    pub fn build(&self) -> Result<Mdp, ModelError> {
        self.grid().build(NAME)
    }
}

/// The robot-navigation world with its default parameters.
pub fn robot_nav() -> Mdp {
    RobotNav::default().build().expect("the robot-navigation world is a valid model")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{optimal_q, outcomes};

    const FORWARD: usize = 0;
    const BACK: usize = 1;
    const LEFT: usize = 2;
    const RIGHT: usize = 3;

    fn state(m: &Mdp, name: &str) -> usize {
        m.state_names().iter().position(|n| n == name).unwrap()
    }

    #[test]
    fn states_actions_terminals() {
        let m = robot_nav();
        assert_eq!(
            m.state_names(),
            ["(1,3)", "(2,3)", "(3,3)", "(4,3)", "(1,2)", "(3,2)", "(4,2)", "(1,1)", "(2,1)", "(3,1)", "(4,1)"]
        );
        assert_eq!(m.action_names(), ["forward", "back", "left", "right"]);
        assert_eq!(m.start(), [(7, 1.0)]);
        assert_eq!(m.discount(), 1.0);
        let terminal: Vec<&str> =
            (0..m.num_states()).filter(|&s| m.is_terminal(s)).map(|s| m.state_names()[s].as_str()).collect();
        assert_eq!(terminal, ["(4,3)", "(4,2)"]);
    }

    #[test]
    fn exact_outcomes() {
        let m = robot_nav();
        let s = |n| state(&m, n);
        // forward from the start: north 0.8, west bumps the edge 0.1, east 0.1
        assert_eq!(
            outcomes(&m, s("(1,1)"), FORWARD),
            [(s("(1,2)"), 0.8, -0.04, false), (s("(1,1)"), 0.1, -0.04, false), (s("(2,1)"), 0.1, -0.04, false)]
        );
        // right from (3,3) into the +1 terminal
        assert_eq!(
            outcomes(&m, s("(3,3)"), RIGHT),
            [(s("(4,3)"), 0.8, 1.0, true), (s("(3,3)"), 0.1, -0.04, false), (s("(3,2)"), 0.1, -0.04, false)]
        );
        // right from (3,2) into the -1 terminal
        assert_eq!(
            outcomes(&m, s("(3,2)"), RIGHT),
            [(s("(4,2)"), 0.8, -1.0, true), (s("(3,3)"), 0.1, -0.04, false), (s("(3,1)"), 0.1, -0.04, false)]
        );
        // right from (1,2) bumps the wall at (2,2)
        assert_eq!(
            outcomes(&m, s("(1,2)"), RIGHT),
            [(s("(1,2)"), 0.8, -0.04, false), (s("(1,3)"), 0.1, -0.04, false), (s("(1,1)"), 0.1, -0.04, false)]
        );
        // back from (4,1) bumps the south edge; left slips south (edge) and... west
        assert_eq!(
            outcomes(&m, s("(4,1)"), BACK),
            [(s("(4,1)"), 0.8, -0.04, false), (s("(4,1)"), 0.1, -0.04, false), (s("(3,1)"), 0.1, -0.04, false)]
        );
        assert_eq!(
            outcomes(&m, s("(2,1)"), LEFT),
            [(s("(1,1)"), 0.8, -0.04, false), (s("(2,1)"), 0.1, -0.04, false), (s("(2,1)"), 0.1, -0.04, false)]
        );
    }

    #[test]
    fn options_reach_the_model() {
        let m = RobotNav { slip: 0.0, discount: 0.9, step_reward: -0.1 }.build().unwrap();
        assert_eq!(outcomes(&m, 7, FORWARD), [(4, 1.0, -0.1, false)]);
        assert_eq!(m.discount(), 0.9);
    }

    /// Russell & Norvig's utilities (Fig. 17.3), in the model's own
    /// convention: U(s) = R(s) + γ V(s) from the values of the rewards on entering.
    #[test]
    fn optimal_utilities_in_the_models_convention_are_figure_17_3() {
        let m = robot_nav();
        assert_eq!(m.reward_timing(), RewardTiming::ForBeingIn);
        let q = optimal_q(&m);
        let v: Vec<f64> =
            (0..m.num_states()).map(|s| (0..4).map(|a| q[s * 4 + a]).fold(f64::NEG_INFINITY, f64::max)).collect();
        let u = m.values_in_convention(m.discount(), &v);
        for (cell, book) in [
            ("(1,1)", 0.705),
            ("(1,2)", 0.762),
            ("(1,3)", 0.812),
            ("(2,3)", 0.868),
            ("(3,3)", 0.918),
            ("(2,1)", 0.655),
            ("(3,1)", 0.611),
            ("(3,2)", 0.660),
            ("(4,1)", 0.388),
            ("(4,3)", 1.0),
            ("(4,2)", -1.0),
        ] {
            let got = u[state(&m, cell)];
            // the book prints three decimals
            assert!((got - book).abs() <= 5e-4, "{cell}: {got} vs {book}");
            // and V, the value of the rewards on entering, is one step short
            assert!((v[state(&m, cell)] - (got + 0.04)).abs() < 1e-12 || m.is_terminal(state(&m, cell)));
        }
        // the book's policy at (3,1) and (4,1): west, away from the pit
        let best = |n: &str| (0..4).max_by(|&a, &b| q[state(&m, n) * 4 + a].total_cmp(&q[state(&m, n) * 4 + b]));
        assert_eq!(best("(3,1)"), Some(LEFT));
        assert_eq!(best("(4,1)"), Some(LEFT));
        assert_eq!(best("(3,2)"), Some(FORWARD));
    }
}
