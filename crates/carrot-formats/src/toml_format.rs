//! A self-describing TOML format for models written by hand.
//!
//! ```toml
//! name = "two-state"
//! discount = 0.9            # default 0.9
//! max_steps = 100           # optional time limit
//! reward_paid = "on_entering"    # or "for_being_in" (Russell & Norvig's R(s)); default on_entering
//! states = ["a", "b"]
//! actions = ["stay", "go"]
//! percepts = ["dim", "bright"]   # optional; then every transition names one
//! terminal = ["b"]          # optional: no action is taken in these states
//! reset = []                # optional: reset states (below)
//! start = { a = 1.0 }       # or start = "a"; default: the first state
//!
//! [state_rewards]           # optional: received on entering a state
//! b = 10.0
//!
//! [[transition]]
//! from = "a"
//! action = "go"
//! to = "b"
//! probability = 1.0         # default 1
//! reward = 1.0              # default 0; added to the reward of the state entered
//! percept = "bright"        # required when `percepts` is given
//! text = "you made it"      # optional output text
//! terminates = false        # optional: end the episode without a terminal state
//! ```
//!
//! States, actions and percepts are referred to by name. The transitions of
//! each (state, action) are kept in the order written; their probabilities
//! must sum to 1 within 1e-9, and every (state, action) of a state that is not
//! terminal needs at least one. Errors point at the line and column of the
//! offending value.
//!
//! Entering a state listed in `reset` pays its reward and sends the agent
//! back to the start distribution at once; the episode goes on (see
//! [`carrot_core::mdp`]). Transitions say that they go `to` the reset state.
//! A reset state cannot be terminal.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::ops::Range;

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec, RewardTiming, PROBABILITY_TOLERANCE};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{line_col, quoted, ErrorKind, FormatError};

/// The discount of a TOML model that gives none.
pub const DEFAULT_DISCOUNT: f64 = 0.9;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    name: Option<String>,
    discount: Option<Spanned<f64>>,
    max_steps: Option<Spanned<i64>>,
    reward_paid: Option<Spanned<String>>,
    states: Spanned<Vec<Spanned<String>>>,
    actions: Spanned<Vec<Spanned<String>>>,
    percepts: Option<Spanned<Vec<Spanned<String>>>>,
    terminal: Option<Vec<Spanned<String>>>,
    reset: Option<Vec<Spanned<String>>>,
    start: Option<Spanned<toml::Value>>,
    state_rewards: Option<BTreeMap<Spanned<String>, Spanned<f64>>>,
    #[serde(default, rename = "transition")]
    transitions: Vec<Spanned<Transition>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Transition {
    from: Spanned<String>,
    action: Spanned<String>,
    to: Spanned<String>,
    probability: Option<Spanned<f64>>,
    #[serde(default)]
    reward: Option<Spanned<f64>>,
    percept: Option<Spanned<String>>,
    #[serde(default)]
    text: String,
    #[serde(default)]
    terminates: bool,
}

struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    fn at(&self, span: Range<usize>, message: String) -> FormatError {
        let (l, c) = line_col(self.text, span.start);
        FormatError::invalid(self.file, l, c, message)
    }
    fn line(&self, span: &Range<usize>) -> usize {
        line_col(self.text, span.start).0
    }
}

fn names(
    ctx: &Ctx<'_>,
    list: &Spanned<Vec<Spanned<String>>>,
    what: &str,
) -> Result<(Vec<String>, HashMap<String, usize>), FormatError> {
    if list.get_ref().is_empty() {
        return Err(ctx.at(list.span(), format!("expected at least one {what} name, found an empty list")));
    }
    let mut map = HashMap::new();
    let mut v = Vec::new();
    for (i, n) in list.get_ref().iter().enumerate() {
        if map.insert(n.get_ref().clone(), i).is_some() {
            return Err(ctx.at(n.span(), format!("{what} name {} is used twice", quoted(n.get_ref()))));
        }
        v.push(n.get_ref().clone());
    }
    Ok((v, map))
}

fn lookup(
    ctx: &Ctx<'_>,
    map: &HashMap<String, usize>,
    name: &Spanned<String>,
    what: &str,
    key: &str,
) -> Result<usize, FormatError> {
    map.get(name.get_ref()).copied().ok_or_else(|| {
        ctx.at(name.span(), format!("expected a {what} named in `{key}`, found {}", quoted(name.get_ref())))
    })
}

/// Parses a model in the TOML format; `file` names it in errors, and its
/// stem names the model unless the file gives `name`.
pub fn parse_toml(text: &str, file: &str) -> Result<Mdp, FormatError> {
    let ctx = Ctx { text, file };
    let doc: Doc = toml::from_str(text).map_err(|e| {
        let (l, c) = e.span().map_or((1, 1), |s| line_col(text, s.start));
        let message: Vec<&str> = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        FormatError::syntax(file, l, c, message.join(", "))
    })?;
    let (state_names, states) = names(&ctx, &doc.states, "state")?;
    let (action_names, actions) = names(&ctx, &doc.actions, "action")?;
    let percepts = match &doc.percepts {
        Some(p) => Some(names(&ctx, p, "percept")?),
        None => None,
    };
    let (ns, na) = (state_names.len(), action_names.len());

    let mut terminal: HashMap<usize, usize> = HashMap::new();
    for t in doc.terminal.iter().flatten() {
        let s = lookup(&ctx, &states, t, "state", "states")?;
        terminal.insert(s, ctx.line(&t.span()));
    }

    let mut b = MdpBuilder::new(ns, na);
    for r in doc.reset.iter().flatten() {
        let s = lookup(&ctx, &states, r, "state", "states")?;
        if let Some(l) = terminal.get(&s) {
            return Err(ctx.at(
                r.span(),
                format!(
                    "state {} is terminal (line {l}); a reset state sends the agent back to the start and the \
                     episode goes on, so it cannot be terminal",
                    quoted(r.get_ref())
                ),
            ));
        }
        b.reset_state(s);
    }
    let mut pairs: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    let mut order: Vec<(usize, usize)> = Vec::new();
    for (i, t) in doc.transitions.iter().enumerate() {
        let tr = t.get_ref();
        let s = lookup(&ctx, &states, &tr.from, "state", "states")?;
        let a = lookup(&ctx, &actions, &tr.action, "action", "actions")?;
        let n = lookup(&ctx, &states, &tr.to, "state", "states")?;
        if let Some(l) = terminal.get(&s) {
            return Err(ctx.at(
                tr.from.span(),
                format!(
                    "state {} is terminal (line {l}), so no action is taken there; expected no transition from it",
                    quoted(tr.from.get_ref())
                ),
            ));
        }
        let p = tr.probability.as_ref().map_or(1.0, |p| *p.get_ref());
        if !(0.0..=1.0).contains(&p) {
            let span = tr.probability.as_ref().map_or(t.span(), |p| p.span());
            return Err(ctx.at(span, format!("expected a probability in [0, 1], found {p}")));
        }
        let r = tr.reward.as_ref().map_or(0.0, |r| *r.get_ref());
        if !r.is_finite() {
            let span = tr.reward.as_ref().map_or(t.span(), |r| r.span());
            return Err(ctx.at(span, format!("expected a finite reward, found {r}")));
        }
        let mut o = OutcomeSpec::new(n, p, r).text(tr.text.clone()).terminates(tr.terminates);
        match (&percepts, &tr.percept) {
            (Some((_, map)), Some(pn)) => o.percept = Some(lookup(&ctx, map, pn, "percept", "percepts")?),
            (Some(_), None) => {
                return Err(ctx.at(
                    t.span(),
                    "expected `percept = ...` in every transition (the model lists `percepts`), found none".to_string(),
                ))
            }
            (None, Some(pn)) => {
                return Err(ctx.at(
                    pn.span(),
                    format!("expected no percept (the model lists no `percepts`), found {}", quoted(pn.get_ref())),
                ))
            }
            (None, None) => {}
        }
        b.outcome(s, a, o);
        let e = pairs.entry((s, a)).or_default();
        if e.is_empty() {
            order.push((s, a));
        }
        e.push(i);
    }
    for key in &order {
        let idx = &pairs[key];
        let prob = |i: usize| doc.transitions[i].get_ref().probability.as_ref().map_or(1.0, |p| *p.get_ref());
        let sum: f64 = idx.iter().map(|&i| prob(i)).sum();
        if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
            let lines: Vec<String> = idx.iter().map(|&i| ctx.line(&doc.transitions[i].span()).to_string()).collect();
            let first = doc.transitions[idx[0]].get_ref();
            let span = first.probability.as_ref().map_or(first.from.span(), |p| p.span());
            return Err(ctx.at(
                span,
                format!(
                    "the transitions of state {}, action {} have probabilities summing to {sum}, expected 1 \
                     (within 1e-9); see the [[transition]] table{} on line{} {}",
                    quoted(&state_names[key.0]),
                    quoted(&action_names[key.1]),
                    if lines.len() == 1 { "" } else { "s" },
                    if lines.len() == 1 { "" } else { "s" },
                    lines.join(", ")
                ),
            ));
        }
    }
    let missing_total = (ns - terminal.len()) * na - pairs.len();
    if missing_total > 0 {
        // At most MAX_LISTED_PAIRS are named, as in the course format.
        let missing: Vec<String> = (0..ns)
            .filter(|s| !terminal.contains_key(s))
            .flat_map(|s| (0..na).map(move |a| (s, a)))
            .filter(|key| !pairs.contains_key(key))
            .take(crate::course::MAX_LISTED_PAIRS)
            .map(|(s, a)| format!("({}, {})", state_names[s], action_names[a]))
            .collect();
        let more = missing_total - missing.len();
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!(
                "expected a transition for every (state, action) whose state is not terminal; {missing_total} pair{} \
                 ha{} none: {}{}",
                if missing_total == 1 { "" } else { "s" },
                if missing_total == 1 { "s" } else { "ve" },
                missing.join(" "),
                if more > 0 { format!(" and {more} more") } else { String::new() }
            ),
        ));
    }
    if let Some(sr) = &doc.state_rewards {
        let mut v = vec![0.0; ns];
        for (k, r) in sr {
            let s = lookup(&ctx, &states, k, "state", "states")?;
            if !r.get_ref().is_finite() {
                return Err(ctx.at(r.span(), format!("expected a finite reward, found {}", r.get_ref())));
            }
            v[s] = *r.get_ref();
        }
        b.state_rewards(v);
    }
    let mut start_line = None;
    if let Some(st) = &doc.start {
        start_line = Some(ctx.line(&st.span()));
        let dist = match st.get_ref() {
            toml::Value::String(s) => vec![(
                states.get(s).copied().ok_or_else(|| {
                    ctx.at(st.span(), format!("expected a state named in `states`, found {}", quoted(s)))
                })?,
                1.0,
            )],
            toml::Value::Table(t) => {
                let mut v = Vec::new();
                for (k, p) in t {
                    let s = states.get(k).copied().ok_or_else(|| {
                        ctx.at(st.span(), format!("expected a state named in `states`, found {}", quoted(k)))
                    })?;
                    let p = match p {
                        toml::Value::Float(x) => *x,
                        toml::Value::Integer(i) => *i as f64,
                        other => {
                            return Err(ctx.at(
                                st.span(),
                                format!(
                                    "expected a probability for start state {}, found {}",
                                    quoted(k),
                                    crate::error::shown(other)
                                ),
                            ))
                        }
                    };
                    v.push((s, p));
                }
                v
            }
            other => {
                return Err(ctx.at(
                    st.span(),
                    format!("expected a state name or a table {{ state = probability }}, found {}", other.type_str()),
                ))
            }
        };
        b.start(dist);
    }
    if let Some(g) = &doc.discount {
        if !(0.0..=1.0).contains(g.get_ref()) {
            return Err(ctx.at(g.span(), format!("expected a discount in [0, 1], found {}", g.get_ref())));
        }
    }
    let max_steps = match &doc.max_steps {
        Some(m) => match u32::try_from(*m.get_ref()) {
            Ok(n) if n > 0 => Some(n),
            _ => {
                return Err(ctx.at(
                    m.span(),
                    format!("expected a positive number of steps (at most 4294967295), found {}", m.get_ref()),
                ))
            }
        },
        None => None,
    };
    let reward_timing = match &doc.reward_paid {
        Some(t) => RewardTiming::from_name(t.get_ref()).ok_or_else(|| {
            ctx.at(t.span(), format!("expected \"on_entering\" or \"for_being_in\", found {}", quoted(t.get_ref())))
        })?,
        None => RewardTiming::OnEntering,
    };
    b.name(doc.name.clone().unwrap_or_else(|| crate::text::stem(file)))
        .discount(doc.discount.as_ref().map_or(DEFAULT_DISCOUNT, |g| *g.get_ref()))
        .max_steps(max_steps)
        .reward_timing(reward_timing)
        .state_names(state_names)
        .action_names(action_names);
    if let Some((p, _)) = percepts {
        b.percept_names(p);
    }
    for s in terminal.keys() {
        b.terminal(*s);
    }
    b.build().map_err(|e| match (&e, start_line) {
        (carrot_core::ModelError::StartDistribution(_), Some(l)) => FormatError::model(file, Some(l), e),
        _ => FormatError::model(file, None, e),
    })
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    let mut o = String::with_capacity(s.len() + 2);
    o.push('"');
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\t' => o.push_str("\\t"),
            '\r' => o.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(o, "\\u{:04X}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// A TOML key: bare when it can be, quoted otherwise.
fn toml_key(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        s.to_string()
    } else {
        toml_str(s)
    }
}

/// A float that reads back exactly: the shortest round-trip form, with an
/// exponent for magnitudes that would not fit a TOML integer.
pub(crate) fn toml_float(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('.') || x.abs() < 1e15 {
        s
    } else {
        format!("{x:e}")
    }
}

fn str_list(names: &[String]) -> String {
    let v: Vec<String> = names.iter().map(|n| toml_str(n)).collect();
    format!("[{}]", v.join(", "))
}

/// Writes a model in the TOML format. Rewards per state entered, when the
/// model has them, go to `[state_rewards]`, and each transition carries only
/// the rest of its reward. Reset states go to `reset`, and the transitions
/// into them are written as given, going `to` the reset state. Grid layouts
/// are not written.
pub fn write_toml(mdp: &Mdp) -> String {
    let mut o = String::new();
    let sn = mdp.state_names();
    let an = mdp.action_names();
    let pn = mdp.percept_names();
    let _ = writeln!(o, "name = {}", toml_str(mdp.name()));
    let _ = writeln!(o, "discount = {}", toml_float(mdp.discount()));
    if let Some(n) = mdp.max_steps() {
        let _ = writeln!(o, "max_steps = {n}");
    }
    if mdp.reward_timing() != RewardTiming::OnEntering {
        let _ = writeln!(o, "reward_paid = {}", toml_str(mdp.reward_timing().name()));
    }
    let _ = writeln!(o, "states = {}", str_list(sn));
    let _ = writeln!(o, "actions = {}", str_list(an));
    if mdp.num_percepts().is_some() {
        let _ = writeln!(o, "percepts = {}", str_list(pn));
    }
    let terminal: Vec<String> = (0..mdp.num_states()).filter(|&s| mdp.is_terminal(s)).map(|s| sn[s].clone()).collect();
    if !terminal.is_empty() {
        let _ = writeln!(o, "terminal = {}", str_list(&terminal));
    }
    if !mdp.reset_states().is_empty() {
        let reset: Vec<String> = mdp.reset_states().iter().map(|&s| sn[s as usize].clone()).collect();
        let _ = writeln!(o, "reset = {}", str_list(&reset));
    }
    let start: Vec<String> =
        mdp.start().iter().map(|&(s, p)| format!("{} = {}", toml_key(&sn[s as usize]), toml_float(p))).collect();
    let _ = writeln!(o, "start = {{ {} }}", start.join(", "));
    let sr = mdp.state_rewards();
    if let Some(sr) = sr {
        o.push_str("\n[state_rewards]\n");
        for (s, r) in sr.iter().enumerate() {
            let _ = writeln!(o, "{} = {}", toml_key(&sn[s]), toml_float(*r));
        }
    }
    // No action is taken in a terminal state: the format has no transitions
    // from one (a model from Gymnasium keeps its moves out of them all the same).
    for s in (0..mdp.num_states()).filter(|&s| !mdp.is_terminal(s)) {
        for (a, action) in an.iter().enumerate() {
            for out in mdp.given_outcomes(s, a) {
                let _ = write!(
                    o,
                    "\n[[transition]]\nfrom = {}\naction = {}\nto = {}\nprobability = {}\n",
                    toml_str(&sn[s]),
                    toml_str(action),
                    toml_str(&sn[out.next]),
                    toml_float(out.prob)
                );
                let entry = sr.map_or(0.0, |r| r[out.next]);
                let own = out.reward - entry;
                if own != 0.0 {
                    let _ = writeln!(o, "reward = {}", toml_float(own));
                }
                if let Some(p) = out.percept {
                    let _ = writeln!(o, "percept = {}", toml_str(&pn[p]));
                }
                if !out.text.is_empty() {
                    let _ = writeln!(o, "text = {}", toml_str(out.text));
                }
                if out.terminated && !mdp.is_terminal(out.next) {
                    o.push_str("terminates = true\n");
                }
            }
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = r#"name = "two-state"
discount = 0.9
states = ["a", "b"]
actions = ["stay", "go"]
terminal = ["b"]
start = { a = 1.0 }

[state_rewards]
b = 10

[[transition]]
from = "a"
action = "stay"
to = "a"
reward = -1

[[transition]]
from = "a"
action = "go"
to = "b"
probability = 0.75
text = "made it"

[[transition]]
from = "a"
action = "go"
to = "a"
probability = 0.25
reward = -2
terminates = true
"#;

    fn err(text: &str) -> String {
        parse_toml(text, "m.toml").unwrap_err().to_string()
    }

    #[test]
    fn parses_names_rewards_and_flags() {
        let m = parse_toml(TWO, "x.toml").unwrap();
        assert_eq!((m.name(), m.num_states(), m.num_actions(), m.discount()), ("two-state", 2, 2, 0.9));
        let stay: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(stay, vec![(0, 1.0, -1.0, false)]);
        let go: Vec<_> = m.outcomes(0, 1).map(|o| (o.next, o.prob, o.reward, o.terminated, o.text)).collect();
        assert_eq!(go, vec![(1, 0.75, 10.0, true, "made it"), (0, 0.25, -2.0, true, "")]);
        assert_eq!(m.state_rewards(), Some(&[0.0, 10.0][..]));
    }

    #[test]
    fn round_trips() {
        let m = parse_toml(TWO, "x.toml").unwrap();
        let text = write_toml(&m);
        assert_eq!(parse_toml(&text, "y.toml").unwrap(), m, "{text}");
        let course = crate::course::parse_course(
            "states: happy sad\nactions: smile\npercepts: smile cry\nstart: 0=0.5 1=0.5\nmax_steps: 9\n\
             0 0 0 0 0.8 It makes me happy when you smile\n0 0 1 1 0.2 \"quoted\" \\ text\n1 0 1 1 1\n0 10\n1 -10\n",
            "p.course",
        )
        .unwrap();
        let text = write_toml(&course);
        assert_eq!(parse_toml(&text, "p.toml").unwrap(), course, "{text}");
    }

    #[test]
    fn errors_point_at_the_value() {
        let cases: &[(&str, &str)] = &[
            ("states = [\"a\"]\n", "m.toml:1:1: missing field `actions`"),
            ("states = [\"a\"]\nactions = [\"x\"]\ncolour = 1\n", "m.toml:3:1: unknown field `colour`, expected one of `name`, `discount`, `max_steps`, `reward_paid`, `states`, `actions`, `percepts`, `terminal`, `reset`, `start`, `state_rewards`, `transition`"),
            ("states = [\"a\"\n", "m.toml:2:1: invalid array, expected `]`"),
            ("states = []\nactions = [\"x\"]\n", "m.toml:1:10: expected at least one state name, found an empty list"),
            ("states = [\"a\", \"a\"]\nactions = [\"x\"]\n", "m.toml:1:16: state name \"a\" is used twice"),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"c\"\n", "m.toml:6:6: expected a state named in `states`, found \"c\""),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"y\"\nto = \"a\"\n", "m.toml:5:10: expected a action named in `actions`, found \"y\""),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\nprobability = 0.5\n", "m.toml:7:15: the transitions of state \"a\", action \"x\" have probabilities summing to 0.5, expected 1 (within 1e-9); see the [[transition]] table on line 3"),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\nprobability = 1.5\n", "m.toml:7:15: expected a probability in [0, 1], found 1.5"),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\nprobability = \"1\"\n", "m.toml:7:15: invalid type: string \"1\", expected f64"),
            ("states = [\"a\", \"b\"]\nactions = [\"x\"]\n", "m.toml: expected a transition for every (state, action) whose state is not terminal; 2 pairs have none: (a, x) (b, x)"),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\n", "m.toml:5:8: state \"a\" is terminal (line 3), so no action is taken there; expected no transition from it"),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\ndiscount = 2.0\n", "m.toml:4:12: expected a discount in [0, 1], found 2"),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\nmax_steps = -3\n", "m.toml:4:13: expected a positive number of steps (at most 4294967295), found -3"),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\nstart = \"q\"\n", "m.toml:4:9: expected a state named in `states`, found \"q\""),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\nstart = { a = 0.5 }\n", "m.toml:4: the start distribution must be non-negative and sum to 1 (found 0.5)"),
            ("states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\n[state_rewards]\nz = 1\n", "m.toml:5:1: expected a state named in `states`, found \"z\""),
            ("states = [\"a\"]\nactions = [\"x\"]\npercepts = [\"p\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\n", "m.toml:4:1: expected `percept = ...` in every transition (the model lists `percepts`), found none"),
            ("states = [\"a\"]\nactions = [\"x\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"a\"\npercept = \"p\"\n", "m.toml:7:11: expected no percept (the model lists no `percepts`), found \"p\""),
        ];
        for (text, want) in cases {
            assert_eq!(&err(text), want, "for {text:?}");
        }
    }

    const CORRIDOR: &str = r#"states = ["a", "b", "c"]
actions = ["right"]
terminal = ["c"]
reset = ["b"]
start = "a"

[state_rewards]
a = -1
b = -10
c = 10

[[transition]]
from = "a"
action = "right"
to = "b"

[[transition]]
from = "b"
action = "right"
to = "c"
"#;

    #[test]
    fn reset_states_round_trip() {
        let m = parse_toml(CORRIDOR, "c.toml").unwrap();
        assert_eq!(m.reset_states(), [1]);
        let o: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(o, vec![(0, 1.0, -10.0, false)]);
        let text = write_toml(&m);
        assert!(text.contains("reset = [\"b\"]\n"), "{text}");
        assert!(text.contains("from = \"a\"\naction = \"right\"\nto = \"b\"\nprobability = 1\n\n"), "{text}");
        assert_eq!(parse_toml(&text, "c.toml").unwrap(), m, "{text}");
    }

    #[test]
    fn bad_reset_lists_say_where() {
        let e = err(&CORRIDOR.replace("reset = [\"b\"]", "reset = [\"b\", \"q\"]"));
        assert_eq!(e, "m.toml:4:15: expected a state named in `states`, found \"q\"");
        let e = err(&CORRIDOR.replace("reset = [\"b\"]", "reset = [\"c\"]"));
        assert_eq!(
            e,
            "m.toml:4:10: state \"c\" is terminal (line 3); a reset state sends the agent back to the start and \
             the episode goes on, so it cannot be terminal"
        );
        let e = err(&CORRIDOR.replace("reset = [\"b\"]", "reset = \"b\""));
        assert!(e.starts_with("m.toml:4:9: invalid type: string \"b\", expected a sequence"), "{e}");
    }

    #[test]
    fn missing_pairs_are_counted_and_listed_up_to_a_limit() {
        let names = |p: &str, n: usize| (0..n).map(|i| format!("\"{p}{i}\"")).collect::<Vec<_>>().join(", ");
        let text = format!("states = [{}]\nactions = [{}]\n", names("s", 300), names("a", 300));
        let e = parse_toml(&text, "m.toml").unwrap_err().to_string();
        assert!(e.starts_with("m.toml: expected a transition for every (state, action) whose state is not terminal; 90000 pairs have none: (s0, a0) (s0, a1) "), "{e}");
        assert!(e.ends_with(" (s0, a199) and 89800 more"), "{e}");
    }
}
