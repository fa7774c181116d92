//! CliffWalking, exactly as Gymnasium 1.4's `CliffWalkingEnv` builds `P`.
//!
//! A 4 x 12 grid; states are `row * 12 + col`. The agent starts at (3, 0),
//! state 36, and walks to the goal at (3, 11), state 47. The cells between
//! them, (3, 1) .. (3, 10), are the cliff. Actions are 0 up, 1 right,
//! 2 down, 3 left. Every move pays -1; a move into the cliff pays -100 and
//! puts the agent back at the start, without ending the episode. Entering
//! the goal terminates. There is no time limit.
//!
//! In carrot's model the cliff cells are *reset states* paying -100 on
//! entering, and every other cell pays -1 on entering, which gives exactly
//! Gymnasium's outcomes and lets the course format write the model.
//!
//! Gymnasium gives every cell, the cliff and the goal included, ordinary
//! moves in `P`; carrot keeps them all, and marks the goal terminal (every
//! outcome entering it terminates, so nothing changes but that no action is
//! taken there). With `is_slippery` (`CliffWalkingSlippery-v1`) an action
//! `a` has the three outcomes `(a - 1) % 4, a, (a + 1) % 4`, each `1 / 3`.

use carrot_core::{Direction, GridLayout, Mdp, MdpBuilder, OutcomeSpec};

use super::GymError;
use crate::error::EnvsError;
use crate::options::Options;

/// Action names, in Gymnasium's numbering.
pub const ACTIONS: [&str; 4] = ["up", "right", "down", "left"];

const ROWS: usize = 4;
const COLS: usize = 12;
const START: usize = 36;
const GOAL: usize = 47;

/// The arguments of Gymnasium's `CliffWalkingEnv`, plus the time limit.
/// `Default` is `CliffWalking-v1`: not slippery, no time limit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CliffWalkingOptions {
    /// `is_slippery`.
    pub is_slippery: bool,
    /// The time limit.
    pub max_steps: Option<u32>,
}

const KEYS: [&str; 2] = ["slippery", "max_steps"];

/// The option keys [`CliffWalkingOptions::parse`] accepts.
pub const OPTION_KEYS: &[(&str, &str)] = &[
    ("slippery", "true | false (alias is_slippery; default false)"),
    ("max_steps", "time limit, or none (default none)"),
];

impl CliffWalkingOptions {
    /// Read parsed options on top of `base` (`slippery=true`); see [`OPTION_KEYS`].
    pub fn from_options(base: CliffWalkingOptions, mut o: Options) -> Result<Self, EnvsError> {
        o.check_keys_with_aliases(&KEYS, &[("is_slippery", "slippery")])?;
        Ok(CliffWalkingOptions {
            is_slippery: o.bool_or("slippery", base.is_slippery)?,
            max_steps: o.steps_or("max_steps", base.max_steps)?,
        })
    }

    /// Parse carrot-style options on top of `base` (`slippery=true`).
    pub fn parse_onto(base: CliffWalkingOptions, text: &str) -> Result<Self, EnvsError> {
        Self::from_options(base, Options::parse("cliff-walking", text)?)
    }

    /// Parse carrot-style options on top of the defaults.
    pub fn parse(text: &str) -> Result<Self, EnvsError> {
        Self::parse_onto(Self::default(), text)
    }
}

fn is_cliff(r: usize, c: usize) -> bool {
    r == ROWS - 1 && (1..COLS - 1).contains(&c)
}

/// Build CliffWalking as Gymnasium does (see the module docs).
pub fn cliff_walking(opts: &CliffWalkingOptions) -> Result<Mdp, GymError> {
    // POSITION_MAPPING: UP (-1, 0), RIGHT (0, 1), DOWN (1, 0), LEFT (0, -1).
    const DELTA: [(isize, isize); 4] = [(-1, 0), (0, 1), (1, 0), (0, -1)];
    let ns = ROWS * COLS;
    let mut b = MdpBuilder::new(ns, 4);
    b.name(if opts.is_slippery { "CliffWalkingSlippery" } else { "CliffWalking" });
    let moves: &[usize] = &[0, 1, 2, 3];
    for s in 0..ns {
        let (r, c) = (s / COLS, s % COLS);
        for &a in moves {
            let dirs: Vec<usize> = if opts.is_slippery { vec![(a + 3) % 4, a, (a + 1) % 4] } else { vec![a] };
            let prob = 1.0 / dirs.len() as f64;
            for d in dirs {
                let (dr, dc) = DELTA[d];
                let nr = (r as isize + dr).clamp(0, ROWS as isize - 1) as usize;
                let nc = (c as isize + dc).clamp(0, COLS as isize - 1) as usize;
                // Rewards are paid on entering (-1, the cliff -100); the cliff
                // is a reset state, so the outcome becomes (START, prob, -100).
                let n = nr * COLS + nc;
                b.outcome(s, a, OutcomeSpec::new(n, prob, 0.0).terminates(n == GOAL));
            }
        }
    }
    b.terminal(GOAL);
    for s in (0..ns).filter(|&s| is_cliff(s / COLS, s % COLS)) {
        b.reset_state(s);
    }
    b.state_rewards((0..ns).map(|s| if is_cliff(s / COLS, s % COLS) { -100.0 } else { -1.0 }).collect());
    b.start(vec![(START, 1.0)]);
    b.state_names((0..ns).map(|s| format!("r{}c{}", s / COLS, s % COLS)).collect());
    b.action_names(ACTIONS.iter().map(|s| s.to_string()).collect());
    b.discount(1.0);
    b.max_steps(opts.max_steps);
    let cells = (0..ns)
        .map(|s| match s {
            START => 'S',
            GOAL => 'G',
            _ if is_cliff(s / COLS, s % COLS) => 'X',
            _ => '.',
        })
        .collect();
    b.layout(GridLayout {
        rows: ROWS,
        cols: COLS,
        cells,
        cell_state: (0..ns).map(|s| Some(s as u32)).collect(),
        action_dirs: vec![Some(Direction::Up), Some(Direction::Right), Some(Direction::Down), Some(Direction::Left)],
    });
    Ok(b.build()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcomes(m: &Mdp, s: usize, a: usize) -> Vec<(f64, usize, f64, bool)> {
        m.outcomes(s, a).map(|o| (o.prob, o.next, o.reward, o.terminated)).collect()
    }

    #[test]
    fn plain_cliff_walking() {
        let m = cliff_walking(&CliffWalkingOptions::default()).unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.max_steps(), m.discount()), (48, 4, None, 1.0));
        assert_eq!(m.start(), &[(36, 1.0)]);
        assert_eq!(outcomes(&m, 36, 1), [(1.0, 36, -100.0, false)]);
        assert_eq!(outcomes(&m, 36, 0), [(1.0, 24, -1.0, false)]);
        assert_eq!(outcomes(&m, 35, 2), [(1.0, 47, -1.0, true)]);
        assert_eq!(outcomes(&m, 0, 0), [(1.0, 0, -1.0, false)]);
        // The goal keeps its moves, like Gymnasium's P, and is terminal.
        assert!(m.is_terminal(47));
        assert_eq!(outcomes(&m, 47, 0), [(1.0, 35, -1.0, false)]);
        assert_eq!(outcomes(&m, 47, 2), [(1.0, 47, -1.0, true)]);
        assert_eq!(m.terminal_states().iter().filter(|&&t| t).count(), 1);
        assert_eq!(m.layout().unwrap().cells[40], 'X');
    }

    #[test]
    fn slippery_cliff_walking() {
        let m = cliff_walking(&CliffWalkingOptions::parse("slippery=true").unwrap()).unwrap();
        let third = 1.0 / 3.0;
        // From the start, up: left (stay, -1), up (24), right (cliff).
        assert_eq!(
            outcomes(&m, 36, 0),
            [(third, 36, -1.0, false), (third, 24, -1.0, false), (third, 36, -100.0, false)]
        );
        assert!(CliffWalkingOptions::parse("slippery=1,windy=true").is_err());
    }
}
