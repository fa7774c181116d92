//! The `gymnasium-json` format: a model in the shape of Gymnasium's `env.unwrapped.P`.
//!
//! One JSON object with exactly four keys:
//!
//! ```json
//! {"states": 2, "actions": 1,
//!  "P": [[[[0.5, 0, -1.0, false], [0.5, 1, 1.0, true]]],
//!        [[[1.0, 1, 0.0, true]]]],
//!  "initial": [1.0, 0.0]}
//! ```
//!
//! * `P[s][a]` is the list of outcomes of the pair, each
//!   `[probability, next_state, reward, terminated]`, in the model's own
//!   order (duplicates are kept): exactly Gymnasium's `P[s][a]` for the
//!   toy-text environments.
//! * `initial` is the dense start distribution (Gymnasium's `initial_state_distrib`).
//!
//! Floats are written by `serde_json`, which prints the shortest text that
//! reads back to the same `f64`, so a model survives the trip bit for bit.
//!
//! # What the format does not carry
//!
//! Names, percepts, output texts, the discount and the time limit are not
//! written. Reading gives states and actions named by their indices,
//! discount 1 (Gymnasium's returns are undiscounted) and no time limit.
//! Per-outcome rewards are written as the model stores them.
//!
//! # Terminal states, when reading
//!
//! The format has terminated *transitions*, not terminal *states*. A state is
//! read as terminal when it is entered by at least one outcome, every outcome
//! that enters it (its own self-loops included) is terminated, and its start
//! probability is 0. This finds FrozenLake's holes and goal (absorbing,
//! terminated self-loops) and CliffWalking's goal, and never changes what an
//! episode does: such a state is only ever reached by ending the episode.
//! Taxi has no such state (moves between its delivered states do not terminate).
//! When writing, a terminal state that no outcome enters (and that has no
//! outcomes of its own) gets a terminated self-loop of reward 0 for every
//! action, Gymnasium's absorbing state, so that it reads back as terminal.
#![allow(clippy::result_large_err)] // FormatError, the crate's error type, is returned by value.

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec};
use serde::Deserialize;

use crate::error::{ErrorKind, FormatError};

/// Whether `mdp` can be written as `gymnasium-json`: Gymnasium's `P` lists
/// outcomes for every action of every state, so a non-terminal state with an
/// action that has none (a state no move reaches, such as a drone inside a
/// building) cannot be written, and read back it would be refused.
pub fn check_writable(mdp: &Mdp, file: &str) -> Result<(), FormatError> {
    let na = mdp.num_actions();
    let mut empty = (0..mdp.num_states())
        .filter(|&s| !mdp.is_terminal(s))
        .flat_map(|s| (0..na).map(move |a| (s, a)))
        .filter(|&(s, a)| !mdp.has_outcomes(s, a));
    let Some((s, a)) = empty.next() else {
        return Ok(());
    };
    let more = empty.count();
    Err(FormatError::unsupported(
        file,
        format!(
            "state {}, action {} has no outcomes{}, and the state is not terminal: gymnasium-json's P lists \
             outcomes for every action of every state (write .npz or .toml)",
            mdp.state_names()[s],
            mdp.action_names()[a],
            if more > 0 { format!(" (and {more} pairs more)") } else { String::new() }
        ),
    ))
}

/// Write `mdp` as a `gymnasium-json` object (one line, ending in a newline).
pub fn to_string(mdp: &Mdp) -> String {
    let (ns, na) = (mdp.num_states(), mdp.num_actions());
    // A terminal state that no outcome enters would read back as a state
    // without moves: give it Gymnasium's absorbing self-loops (terminated,
    // reward 0), by which the reader knows a terminal state.
    let mut entered = vec![false; ns];
    for k in 0..mdp.num_transitions() {
        entered[mdp.next_state(k)] = true;
    }
    let mut out = String::with_capacity(64 + mdp.num_transitions() * 32);
    out.push_str(&format!("{{\"states\":{ns},\"actions\":{na},\"P\":["));
    for (s, &is_entered) in entered.iter().enumerate() {
        if s > 0 {
            out.push(',');
        }
        out.push('[');
        for a in 0..na {
            if a > 0 {
                out.push(',');
            }
            out.push('[');
            if mdp.is_terminal(s) && !is_entered && !mdp.has_outcomes(s, a) {
                out.push_str(&format!("[1.0,{s},0.0,true]"));
            }
            for (i, o) in mdp.outcomes(s, a).enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push('[');
                number(&mut out, o.prob);
                out.push(',');
                out.push_str(&o.next.to_string());
                out.push(',');
                number(&mut out, o.reward);
                out.push_str(if o.terminated { ",true]" } else { ",false]" });
            }
            out.push(']');
        }
        out.push(']');
    }
    out.push_str("],\"initial\":[");
    for (s, p) in mdp.start_dense().into_iter().enumerate() {
        if s > 0 {
            out.push(',');
        }
        number(&mut out, p);
    }
    out.push_str("]}\n");
    out
}

fn number(out: &mut String, x: f64) {
    // serde_json prints the shortest round-trip representation (ryu).
    out.push_str(&serde_json::to_string(&x).unwrap_or_else(|_| "null".to_string()));
}

/// `[probability, next_state, reward, terminated]`: one outcome of Gymnasium's `P[s][a]`.
pub type Entry = (f64, u64, f64, bool);

/// A model as Gymnasium's toy-text environments hold it: `P[s][a]` lists
/// the outcomes of taking `a` in `s`, and `initial` the start distribution
/// (`initial_state_distrib`). What a `gymnasium-json` file holds, and what
/// the Python package reads from an environment's `unwrapped.P` directly.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// The number of states.
    pub states: u64,
    /// The number of actions.
    pub actions: u64,
    /// `P[s][a]`, one entry per state and action.
    #[serde(rename = "P")]
    pub p: Vec<Vec<Vec<Entry>>>,
    /// The start distribution, one probability per state.
    pub initial: Vec<f64>,
}

/// Read a `gymnasium-json` object; `file` names it in errors.
///
/// Malformed JSON and wrong types are reported at `file:line:column`;
/// shape errors name the offending entry (`P[3][1][0]`). The model is
/// validated like every model (each pair's probabilities sum to 1 within
/// 1e-9, the start distribution sums to 1).
pub fn parse(text: &str, file: &str) -> Result<Mdp, FormatError> {
    let doc: Table = serde_json::from_str(text).map_err(|e| {
        let msg = e.to_string();
        // serde_json appends " at line L column C"; the location goes in front instead.
        let msg = msg.rsplit_once(" at line ").map_or(msg.as_str(), |(m, _)| m).to_string();
        FormatError::syntax(file, e.line().max(1), e.column().max(1), msg)
    })?;
    from_table(&doc, file)
}

/// The model of a [`Table`], with the checks and the terminal states of
/// [`parse`] (a state entered only by terminating outcomes, where no episode
/// starts, is terminal); `file` names it in errors. Discount 1, as
/// Gymnasium's environments are undiscounted.
pub fn from_table(doc: &Table, file: &str) -> Result<Mdp, FormatError> {
    let invalid = |msg: String| FormatError::whole_file(ErrorKind::Invalid, file, msg);
    let limit = carrot_core::MAX_STATES as u64;
    if doc.states == 0 || doc.states > limit || doc.actions == 0 || doc.actions > u32::MAX as u64 {
        return Err(invalid(format!(
            "expected 1 to {limit} states and at least 1 action, found {} states and {} actions",
            doc.states, doc.actions
        )));
    }
    let (ns, na) = (doc.states as usize, doc.actions as usize);
    if doc.p.len() != ns {
        return Err(invalid(format!("\"P\" has {} entries, expected one per state ({ns})", doc.p.len())));
    }
    if doc.initial.len() != ns {
        return Err(invalid(format!("\"initial\" has {} entries, expected one per state ({ns})", doc.initial.len())));
    }
    let mut entered = vec![0u32; ns]; // 0: never entered, 1: only by terminated outcomes, 2: otherwise
    for (s, row) in doc.p.iter().enumerate() {
        if row.len() != na {
            return Err(invalid(format!("P[{s}] has {} entries, expected one per action ({na})", row.len())));
        }
        for (a, outcomes) in row.iter().enumerate() {
            for (k, &(p, next, r, _)) in outcomes.iter().enumerate() {
                if next >= doc.states {
                    return Err(invalid(format!("P[{s}][{a}][{k}]: next state {next} is out of range 0..{ns}")));
                }
                if !(0.0..=1.0).contains(&p) {
                    return Err(invalid(format!("P[{s}][{a}][{k}]: probability {p} is not in [0, 1]")));
                }
                if !r.is_finite() {
                    return Err(invalid(format!("P[{s}][{a}][{k}]: reward {r} is not finite")));
                }
            }
        }
    }
    for row in &doc.p {
        for outcomes in row {
            for &(_, next, _, terminated) in outcomes {
                let e = &mut entered[next as usize];
                *e = if terminated { (*e).max(1) } else { 2 };
            }
        }
    }
    if let Some((s, p)) = doc.initial.iter().enumerate().find(|(_, p)| !(0.0..=1.0).contains(*p)) {
        return Err(invalid(format!("initial[{s}]: probability {p} is not in [0, 1]")));
    }
    let mut b = MdpBuilder::new(ns, na);
    b.name(file);
    for (s, row) in doc.p.iter().enumerate() {
        for (a, outcomes) in row.iter().enumerate() {
            for &(p, next, r, terminated) in outcomes {
                b.outcome(s, a, OutcomeSpec::new(next as usize, p, r).terminates(terminated));
            }
        }
        if entered[s] == 1 && doc.initial[s] == 0.0 {
            b.terminal(s);
        }
    }
    b.start(doc.initial.iter().copied().enumerate().collect());
    b.discount(1.0);
    b.build().map_err(|e| FormatError::model(file, None, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Mdp {
        let mut b = MdpBuilder::new(3, 2);
        for a in 0..2 {
            b.outcome(0, a, OutcomeSpec::new(1, 1.0 / 3.0, -1.0))
                .outcome(0, a, OutcomeSpec::new(1, 1.0 / 3.0, -1.0))
                .outcome(0, a, OutcomeSpec::new(2, 1.0 / 3.0, 0.1 + 0.2).terminates(true))
                .outcome(1, a, OutcomeSpec::new(0, 1.0, 0.0))
                .outcome(2, a, OutcomeSpec::new(2, 1.0, 0.0).terminates(true));
        }
        b.terminal(2).start(vec![(0, 0.75), (1, 0.25)]);
        b.build().unwrap()
    }

    #[test]
    fn writes_the_fixed_shape() {
        let text = to_string(&chain());
        assert!(text.starts_with(
            "{\"states\":3,\"actions\":2,\"P\":[[[[0.3333333333333333,1,-1.0,false],[0.3333333333333333,1,-1.0,false],\
             [0.3333333333333333,2,0.30000000000000004,true]],"
        ));
        assert!(text.ends_with("\"initial\":[0.75,0.25,0.0]}\n"), "{text}");
    }

    #[test]
    fn a_terminal_state_no_outcome_enters_reads_back_as_terminal() {
        let mut b = MdpBuilder::new(3, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, -1.0)).outcome(1, 0, OutcomeSpec::new(0, 1.0, 0.0));
        b.terminal(1).terminal(2).start(vec![(0, 1.0)]);
        let m = b.build().unwrap();
        let text = to_string(&m);
        assert!(text.contains("[[[1.0,2,0.0,true]]]"), "{text}");
        let back = parse(&text, "m.json").unwrap();
        assert_eq!(back.terminal_states(), [false, true, true]);
    }

    #[test]
    fn round_trips_bit_for_bit_and_finds_terminals() {
        let m = chain();
        let back = parse(&to_string(&m), "m.json").unwrap();
        assert_eq!(to_string(&back), to_string(&m));
        assert_eq!(back.terminal_states(), m.terminal_states());
        for s in 0..3 {
            for a in 0..2 {
                let x: Vec<_> =
                    m.outcomes(s, a).map(|o| (o.prob.to_bits(), o.next, o.reward.to_bits(), o.terminated)).collect();
                let y: Vec<_> =
                    back.outcomes(s, a).map(|o| (o.prob.to_bits(), o.next, o.reward.to_bits(), o.terminated)).collect();
                assert_eq!(x, y);
            }
        }
    }

    #[test]
    fn errors_are_located() {
        let e = parse("{\"states\": 1,\n \"actions\": x}", "m.json").unwrap_err();
        assert_eq!(e.location(), "m.json:2:13");
        assert!(e.to_string().starts_with("m.json:2:13: expected value"), "{e}");
        let e =
            parse("{\"states\":1,\"actions\":1,\"P\":[[[[1.0,0,0,\"no\"]]]],\"initial\":[1]}", "m.json").unwrap_err();
        assert!(e.to_string().contains("invalid type: string \"no\", expected a boolean"), "{e}");
        let e =
            parse("{\"states\":1,\"actions\":1,\"P\":[[[[1.0,3,0,false]]]],\"initial\":[1]}", "m.json").unwrap_err();
        assert_eq!(e.to_string(), "m.json: P[0][0][0]: next state 3 is out of range 0..1");
        let e =
            parse("{\"states\":1,\"actions\":1,\"P\":[[[[0.5,0,0,false]]]],\"initial\":[1]}", "m.json").unwrap_err();
        assert!(e.to_string().contains("probabilities sum to 0.5"), "{e}");
        let e = parse("{\"states\":2,\"actions\":1,\"P\":[[[]]],\"initial\":[1, 0]}", "m.json").unwrap_err();
        assert_eq!(e.to_string(), "m.json: \"P\" has 1 entries, expected one per state (2)");
        let e = parse("{\"states\":1,\"actions\":1,\"P\":[[[[1,0,0,false]]]],\"initial\":[1],\"x\":1}", "m.json");
        assert!(e.unwrap_err().to_string().contains("unknown field `x`"));
        let e = parse("{\"states\":18446744073709551615,\"actions\":1,\"P\":[],\"initial\":[]}", "m.json").unwrap_err();
        assert!(e.to_string().contains("expected 1 to"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse(&text, "fuzz.json");
        }

        #[test]
        fn mutated_documents_never_panic(cut in 0usize..120, ch in proptest::char::any()) {
            let mut text = to_string(&chain());
            let at = cut.min(text.len());
            if text.is_char_boundary(at) {
                text.insert(at, ch);
            }
            let _ = parse(&text, "fuzz.json");
        }
    }
}
