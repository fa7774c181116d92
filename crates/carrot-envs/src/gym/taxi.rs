//! Taxi, exactly as Gymnasium 1.4's `TaxiEnv` builds `P`.
//!
//! A 5 x 5 grid with walls, four coloured stands R (0, 0), G (0, 4),
//! Y (4, 0), B (4, 3). A state is `((taxi_row * 5 + taxi_col) * 5 +
//! passenger) * 4 + destination`, where the passenger is at a stand (0..4)
//! or in the taxi (4): 500 states. Actions are 0 south, 1 north, 2 east,
//! 3 west, 4 pickup, 5 dropoff. Each step pays -1, a wrong pickup or
//! dropoff -10, a dropoff at the destination +20 and terminates.
//! Dropping the passenger at another stand leaves them there (-1).
//!
//! The episode starts uniformly in the 300 states whose passenger waits at
//! a stand other than the destination. Taxi has no terminal *state*:
//! termination is a property of the drop-off transition, and the 100 states
//! whose passenger is at the destination are only ever entered by it. The
//! model keeps Gymnasium's moves out of them all the same.
//!
//! With `is_rainy`, a move that is not blocked goes as intended with
//! `rainy_probability` and to either side with `(1 - rainy_probability) / 2`
//! each; the outcomes are listed intended, left, right, as in Gymnasium
//! (a sideways move into a wall stays put, following Gymnasium's own wall
//! test, which this module copies character for character).
//!
//! `fickle_passenger` is *sample-only*: in Gymnasium it changes the
//! destination at random during `step`, outside `P`, and it draws extra
//! random numbers at `reset`. It is not part of the explicit model, so it is
//! rejected here.

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec};

use super::GymError;
use crate::error::EnvsError;
use crate::options::Options;

/// Action names, in Gymnasium's numbering.
pub const ACTIONS: [&str; 6] = ["south", "north", "east", "west", "pickup", "dropoff"];

/// Gymnasium's `MAP`.
pub const MAP: [&str; 7] =
    ["+---------+", "|R: | : :G|", "| : | : : |", "| : : : : |", "| | : | : |", "|Y| : |B: |", "+---------+"];

const LOCS: [(usize, usize); 4] = [(0, 0), (0, 4), (4, 0), (4, 3)];
const LOC_NAMES: [char; 5] = ['R', 'G', 'Y', 'B', 'T'];
const MAX: usize = 4;

/// The arguments of Gymnasium's `TaxiEnv` that shape `P`, plus the time limit.
/// `Default` is `Taxi-v4`: dry, 200 steps.
#[derive(Debug, Clone, PartialEq)]
pub struct TaxiOptions {
    /// `is_rainy`.
    pub is_rainy: bool,
    /// `rainy_probability`: the probability of moving as intended in rain.
    pub rainy_probability: f64,
    /// The time limit.
    pub max_steps: Option<u32>,
}

impl Default for TaxiOptions {
    fn default() -> Self {
        TaxiOptions { is_rainy: false, rainy_probability: 0.8, max_steps: Some(200) }
    }
}

const KEYS: [&str; 3] = ["rainy", "rainy_probability", "max_steps"];

/// The option keys [`TaxiOptions::parse`] accepts.
pub const OPTION_KEYS: &[(&str, &str)] = &[
    ("rainy", "true | false (alias is_rainy; default false)"),
    ("rainy_probability", "probability of moving as intended in rain (default 0.8)"),
    ("max_steps", "time limit, or none (default 200)"),
];

impl TaxiOptions {
    /// Read parsed options on top of `base` (`rainy=true,rainy_probability=0.9`); see [`OPTION_KEYS`].
    pub fn from_options(base: TaxiOptions, mut o: Options) -> Result<Self, EnvsError> {
        o.resolve_aliases(&[("is_rainy", "rainy")])?;
        if let Some(key) = ["fickle_passenger", "fickle_probability", "fickle"].into_iter().find(|k| o.get(k).is_some())
        {
            let error = GymError::SampleOnly {
                key: key.to_string(),
                why: "fickle_passenger changes the destination during step, outside the explicit model P".into(),
            };
            return Err(EnvsError::Gym { env: o.env().to_string(), error });
        }
        o.check_keys(&KEYS)?;
        Ok(TaxiOptions {
            is_rainy: o.bool_or("rainy", base.is_rainy)?,
            rainy_probability: o.f64_or("rainy_probability", base.rainy_probability)?,
            max_steps: o.steps_or("max_steps", base.max_steps)?,
        })
    }

    /// Parse carrot-style options on top of `base` (`rainy=true,rainy_probability=0.9`).
    pub fn parse_onto(base: TaxiOptions, text: &str) -> Result<Self, EnvsError> {
        Self::from_options(base, Options::parse("taxi", text)?)
    }

    /// Parse carrot-style options on top of the defaults.
    pub fn parse(text: &str) -> Result<Self, EnvsError> {
        Self::parse_onto(Self::default(), text)
    }
}

fn encode(row: usize, col: usize, pass: usize, dest: usize) -> usize {
    ((row * 5 + col) * 5 + pass) * 4 + dest
}

fn desc(row: usize, col: usize) -> u8 {
    MAP[row].as_bytes()[col]
}

fn pickup(loc: (usize, usize), pass: usize, reward: f64) -> (usize, f64) {
    if pass < 4 && loc == LOCS[pass] {
        (4, reward)
    } else {
        (pass, -10.0)
    }
}

fn dropoff(loc: (usize, usize), pass: usize, dest: usize, reward: f64) -> (usize, f64, bool) {
    if loc == LOCS[dest] && pass == 4 {
        (dest, 20.0, true)
    } else if pass == 4 && LOCS.contains(&loc) {
        (LOCS.iter().position(|&l| l == loc).unwrap_or(pass), reward, false)
    } else {
        (pass, -10.0, false)
    }
}

/// Gymnasium's `_calc_new_position` (clamp, then check the wall character).
fn calc_new_position(row: usize, col: usize, (dr, dc): (isize, isize)) -> (usize, usize) {
    let nr = (row as isize + dr).clamp(0, MAX as isize) as usize;
    let nc = (col as isize + dc).clamp(0, MAX as isize) as usize;
    if dc == 1 && desc(1 + nr, 2 * nc) != b':' {
        return (row, col);
    }
    if dc == -1 && desc(1 + nr, 2 * nc + 2) != b':' {
        return (row, col);
    }
    (nr, nc)
}

/// Build Taxi as Gymnasium does (see the module docs).
pub fn taxi(opts: &TaxiOptions) -> Result<Mdp, GymError> {
    if !(0.0..=1.0).contains(&opts.rainy_probability) {
        return Err(GymError::BadValue {
            key: "rainy_probability".into(),
            value: opts.rainy_probability.to_string(),
            expected: "a probability in [0, 1]".into(),
        });
    }
    let lateral = (1.0 - opts.rainy_probability) / 2.0;
    let mut b = MdpBuilder::new(500, 6);
    b.name(if opts.is_rainy { "TaxiRainy" } else { "Taxi" });
    let mut start = Vec::with_capacity(300);
    for row in 0..5 {
        for col in 0..5 {
            for pass in 0..5 {
                for dest in 0..4 {
                    let s = encode(row, col, pass, dest);
                    if pass < 4 && pass != dest {
                        start.push(s);
                    }
                    for action in 0..6 {
                        if opts.is_rainy {
                            rainy(&mut b, (row, col, pass, dest), action, opts.rainy_probability, lateral);
                        } else {
                            dry(&mut b, (row, col, pass, dest), action);
                        }
                    }
                }
            }
        }
    }
    let p = 1.0 / start.len() as f64;
    b.start(start.into_iter().map(|s| (s, p)).collect());
    let mut names = Vec::with_capacity(500);
    for s in 0..500 {
        let (dest, pass, col, row) = (s % 4, (s / 4) % 5, (s / 20) % 5, s / 100);
        names.push(format!("r{row}c{col}_p{}_d{}", LOC_NAMES[pass], LOC_NAMES[dest]));
    }
    b.state_names(names);
    b.action_names(ACTIONS.iter().map(|s| s.to_string()).collect());
    b.discount(1.0);
    b.max_steps(opts.max_steps);
    Ok(b.build()?)
}

fn dry(b: &mut MdpBuilder, (row, col, pass, dest): (usize, usize, usize, usize), action: usize) {
    let s = encode(row, col, pass, dest);
    let loc = (row, col);
    let (mut nr, mut nc, mut np) = (row, col, pass);
    let mut reward = -1.0;
    let mut terminated = false;
    if action == 0 {
        nr = (row + 1).min(MAX);
    } else if action == 1 {
        nr = row.saturating_sub(1);
    }
    if action == 2 && desc(1 + row, 2 * col + 2) == b':' {
        nc = (col + 1).min(MAX);
    } else if action == 3 && desc(1 + row, 2 * col) == b':' {
        nc = col.saturating_sub(1);
    } else if action == 4 {
        (np, reward) = pickup(loc, np, reward);
    } else if action == 5 {
        (np, reward, terminated) = dropoff(loc, np, dest, reward);
    }
    b.outcome(s, action, OutcomeSpec::new(encode(nr, nc, np, dest), 1.0, reward).terminates(terminated));
}

fn rainy(b: &mut MdpBuilder, (row, col, pass, dest): (usize, usize, usize, usize), action: usize, p: f64, side: f64) {
    const MOVES: [[(isize, isize); 3]; 4] =
        [[(1, 0), (0, 1), (0, -1)], [(-1, 0), (0, -1), (0, 1)], [(0, 1), (-1, 0), (1, 0)], [(0, -1), (1, 0), (-1, 0)]];
    let s = encode(row, col, pass, dest);
    let loc = (row, col);
    let (mut left, mut right) = (loc, loc);
    let (mut nr, mut nc, mut np) = (row, col, pass);
    let mut reward = -1.0;
    let mut terminated = false;
    let moves = (action == 0 && row < MAX)
        || (action == 1 && row > 0)
        || (action == 2 && desc(1 + row, 2 * col + 2) == b':')
        || (action == 3 && desc(1 + row, 2 * col) == b':');
    if moves {
        let (dr, dc) = MOVES[action][0];
        nr = (row as isize + dr).clamp(0, MAX as isize) as usize;
        nc = (col as isize + dc).clamp(0, MAX as isize) as usize;
        left = calc_new_position(row, col, MOVES[action][1]);
        right = calc_new_position(row, col, MOVES[action][2]);
    } else if action == 4 {
        (np, reward) = pickup(loc, np, reward);
    } else if action == 5 {
        (np, reward, terminated) = dropoff(loc, np, dest, reward);
    }
    let intended = encode(nr, nc, np, dest);
    if action <= 3 {
        let l = encode(left.0, left.1, np, dest);
        let r = encode(right.0, right.1, np, dest);
        b.outcome(s, action, OutcomeSpec::new(intended, p, -1.0).terminates(terminated));
        b.outcome(s, action, OutcomeSpec::new(l, side, -1.0).terminates(terminated));
        b.outcome(s, action, OutcomeSpec::new(r, side, -1.0).terminates(terminated));
    } else {
        b.outcome(s, action, OutcomeSpec::new(intended, 1.0, reward).terminates(terminated));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcomes(m: &Mdp, s: usize, a: usize) -> Vec<(f64, usize, f64, bool)> {
        m.outcomes(s, a).map(|o| (o.prob, o.next, o.reward, o.terminated)).collect()
    }

    #[test]
    fn dry_taxi() {
        let m = taxi(&TaxiOptions::default()).unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.max_steps(), m.discount()), (500, 6, Some(200), 1.0));
        assert_eq!(m.action_names(), ["south", "north", "east", "west", "pickup", "dropoff"]);
        assert_eq!(m.start().len(), 300);
        assert!(m.start().iter().all(|&(_, p)| p == 1.0 / 300.0));
        assert_eq!(m.num_transitions(), 3000);
        // Taxi at R with the passenger aboard, destination R: drop off.
        let s = encode(0, 0, 4, 0);
        assert_eq!(outcomes(&m, s, 5), [(1.0, encode(0, 0, 0, 0), 20.0, true)]);
        // Drop at G while the destination is R: the passenger waits at G.
        assert_eq!(outcomes(&m, encode(0, 4, 4, 0), 5), [(1.0, encode(0, 4, 1, 0), -1.0, false)]);
        // Wall between (0, 1) and (0, 2): east is blocked.
        assert_eq!(outcomes(&m, encode(0, 1, 0, 1), 2), [(1.0, encode(0, 1, 0, 1), -1.0, false)]);
        assert_eq!(outcomes(&m, encode(2, 2, 0, 1), 4), [(1.0, encode(2, 2, 0, 1), -10.0, false)]);
        assert_eq!(m.state_names()[encode(1, 2, 4, 3)], "r1c2_pT_dB");
        assert!(TaxiOptions::parse("fickle_passenger=true").unwrap_err().to_string().contains("sample-only"));
    }

    #[test]
    fn states_entered_only_by_the_drop_off_are_not_reachable() {
        let m = taxi(&TaxiOptions::default()).unwrap();
        let r = m.reachable();
        // The passenger waits at the destination only after the drop-off that ends the episode.
        assert_eq!(r.iter().filter(|&&x| x).count(), 400);
        assert!(!r[encode(0, 0, 0, 0)] && r[encode(0, 0, 4, 0)] && r[encode(0, 0, 1, 0)]);
    }

    #[test]
    fn rainy_taxi() {
        let m = taxi(&TaxiOptions::parse("rainy=true").unwrap()).unwrap();
        let (p, side) = (0.8, (1.0 - 0.8) / 2.0);
        // (2, 2) south: intended (3, 2), left = east (2, 3), right = west (2, 1).
        let s = encode(2, 2, 0, 1);
        assert_eq!(
            outcomes(&m, s, 0),
            [
                (p, encode(3, 2, 0, 1), -1.0, false),
                (side, encode(2, 3, 0, 1), -1.0, false),
                (side, encode(2, 1, 0, 1), -1.0, false)
            ]
        );
        // South from the bottom row is blocked: three outcomes that stay.
        let s = encode(4, 2, 0, 1);
        assert_eq!(outcomes(&m, s, 0).iter().map(|o| o.1).collect::<Vec<_>>(), [s, s, s]);
    }
}
