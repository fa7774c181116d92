//! Policy files read for a model: [`read_policy_file`] tells what a file
//! holds by its extension and content, and maps its state and action names
//! onto the model's.
//!
//! A file is one of:
//!
//! * a policy, one action per state: CSV `state,action` or JSON
//!   `{"state": "action"}` (as `carrot solve --policy` writes, read by
//!   [`crate::qtable_io::read_policy`]);
//! * a time-dependent policy, one action per state and time step: CSV
//!   `state,t0,t1,...` or JSON `{"state": ["action at t0", ...]}` (as `carrot
//!   solve --horizon H --policy` writes);
//! * a stochastic policy, a probability per state and action (such as Sutton
//!   & Barto's uniform random policy), in one of three shapes:
//!   * CSV, a row per state: header `state,P(up),P(down),...`, one
//!     `P(action)` column per action of the model, in any order;
//!   * CSV, a row per (state, action): header `state,action,probability`;
//!     actions not listed have probability 0;
//!   * JSON, `{"state": {"action": probability, ...}, ...}`;
//!
//!   a state's probabilities are in [0, 1] and sum to 1 (within 1e-9);
//! * a Q-table (`.npy`, a `.csv` with any other header, a `.json` with a `q`
//!   key), parsed from the same bytes by [`crate::qtable_io::parse_qtable`]
//!   (the file is read once, so a FIFO or a pipe works too).
//!
//! The kinds are told apart by header or structure, never by their numbers,
//! so a Q-table is never mistaken for a stochastic policy. Actions are named,
//! or numbered from 0. Terminal states may be left out; every other state
//! needs an action (a distribution) and no state may be given twice. A file
//! that names what the model does not have is one
//! [`ErrorKind::DoesNotFit`] error listing every problem.

use std::collections::HashMap;
use std::path::Path;

use carrot_core::{Mdp, TabularPolicy, TimedPolicy};
use serde_json::Value;

use crate::error::{ErrorKind, FormatError};
use crate::qtable_io::parse_json;

/// What a policy file holds, read for a model.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicyFile {
    /// One action per state.
    Deterministic(TabularPolicy),
    /// A distribution per state: `rows[s]` lists `(action, probability)`,
    /// actions in range and probabilities summing to 1 within 1e-9; a terminal
    /// state left out of the file is `[(0, 1.0)]` (it takes no action).
    Stochastic(Vec<Vec<(usize, f64)>>),
    /// `actions[t][s]`.
    Timed(TimedPolicy),
    /// A Q-table, as [`crate::qtable_io::read_qtable`] reads it (its shape is not checked against the model).
    QTable(carrot_core::QTable),
}

enum FileKind {
    Policy,
    Timed,
    QTable,
    /// A stochastic policy, a row per state (`state,P(a),...`).
    StochasticWide,
    /// A stochastic policy, a row per pair (`state,action,probability`).
    StochasticLong,
    /// A stochastic policy in JSON (`{"state": {"action": p}}`).
    StochasticJson,
}

/// The action of a `P(action)` column header.
fn probability_column(h: &str) -> Option<&str> {
    h.strip_prefix("P(").and_then(|r| r.strip_suffix(')'))
}

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

/// The kind of a file with extension `ext` (lower case) and text `text`.
fn kind_of(ext: &str, text: &str) -> FileKind {
    match ext {
        "csv" => {
            let header: Vec<String> =
                text.lines().next().unwrap_or("").split(',').map(|f| f.trim().to_string()).collect();
            if header.len() == 2 && header[0] == "state" && header[1] == "action" {
                FileKind::Policy
            } else if header.len() == 3 && header[0] == "state" && header[1] == "action" && header[2] == "probability" {
                FileKind::StochasticLong
            } else if header.len() >= 2
                && header[0] == "state"
                && header[1..].iter().all(|h| probability_column(h).is_some())
            {
                FileKind::StochasticWide
            } else if header.len() >= 2
                && header[0] == "state"
                && header[1..].iter().enumerate().all(|(t, h)| *h == format!("t{t}"))
            {
                FileKind::Timed
            } else {
                FileKind::QTable
            }
        }
        "json" => match serde_json::from_str::<Value>(text) {
            Ok(Value::Object(o)) if o.contains_key("q") => FileKind::QTable,
            Ok(Value::Object(o)) if o.values().next().is_some_and(Value::is_array) => FileKind::Timed,
            Ok(Value::Object(o)) if o.values().next().is_some_and(Value::is_object) => FileKind::StochasticJson,
            _ => FileKind::Policy,
        },
        // let the policy reader say what it expects
        _ => FileKind::Policy,
    }
}

/// Reads the policy file at `path` for model `m` (see the module
/// documentation), once, at most [`crate::limits::MAX_FILE_BYTES`].
pub fn read_policy_file(m: &Mdp, path: &Path) -> Result<PolicyFile, FormatError> {
    let file = path.display().to_string();
    let ext = extension(path);
    let cap = crate::limits::MAX_FILE_BYTES;
    let bytes = crate::read::read_capped(path, &cap, cap.value())?;
    if ext == "npy" {
        return crate::qtable_io::parse_qtable(crate::qtable_io::TableFormat::Npy, &bytes, &file)
            .map(PolicyFile::QTable);
    }
    parse_policy_file(m, &ext, crate::text::text_of(&bytes, &file)?, &file)
}

/// [`read_policy_file`] on the text of a file with extension `ext` (lower
/// case, without the dot); `file` names it in errors.
pub fn parse_policy_file(m: &Mdp, ext: &str, text: &str, file: &str) -> Result<PolicyFile, FormatError> {
    if ext == "npy" {
        let npy = crate::qtable_io::TableFormat::Npy;
        return crate::qtable_io::parse_qtable(npy, text.as_bytes(), file).map(PolicyFile::QTable);
    }
    match kind_of(ext, text) {
        FileKind::QTable => {
            // kind_of finds Q-tables in .csv and .json files only
            let format =
                if ext == "json" { crate::qtable_io::TableFormat::Json } else { crate::qtable_io::TableFormat::Csv };
            crate::qtable_io::parse_qtable(format, text.as_bytes(), file).map(PolicyFile::QTable)
        }
        FileKind::Policy => {
            let format = match ext {
                "json" => crate::qtable_io::TableFormat::Json,
                "csv" => crate::qtable_io::TableFormat::Csv,
                _ => crate::qtable_io::table_format(Path::new(file))?,
            };
            let pairs = crate::qtable_io::parse_policy(text, file, format)?;
            Ok(PolicyFile::Deterministic(TabularPolicy(map_pairs(m, &pairs, file, None)?)))
        }
        FileKind::Timed => read_timed(m, text, ext == "csv", file).map(PolicyFile::Timed),
        FileKind::StochasticJson => read_stochastic(m, read_stochastic_json(text, file)?, file),
        FileKind::StochasticWide => read_stochastic(m, read_stochastic_csv(text, false, file)?, file),
        FileKind::StochasticLong => read_stochastic(m, read_stochastic_csv(text, true, file)?, file),
    }
}

/// The index of action `a`: its name, or its number.
fn action_index(m: &Mdp, a: &str) -> Option<usize> {
    m.action_names().iter().position(|n| n == a).or_else(|| a.parse::<usize>().ok().filter(|&i| i < m.num_actions()))
}

/// The problem of an action `a` the model does not have, given `at` for state `s`.
fn no_action(m: &Mdp, at: &str, s: &str, a: &str) -> String {
    format!("{at}: state '{s}': no action is named '{a}' (the actions are: {})", m.action_names().join(", "))
}

/// Places entries `(where, state name, what is written)` on the model's
/// states: every state at most once, every non-terminal state given
/// (terminal states may be left out; `needs` names what the others need).
/// `value` reads what is written for a state, adding its problems; `None`
/// leaves the state without one. The problems come in the file's order.
fn place<'a, T, U>(
    m: &Mdp,
    entries: impl IntoIterator<Item = (String, &'a str, T)>,
    needs: &str,
    mut value: impl FnMut(&str, &str, T, &mut Vec<String>) -> Option<U>,
) -> (Vec<Option<U>>, Vec<String>) {
    let mut placed: Vec<Option<U>> = (0..m.num_states()).map(|_| None).collect();
    let mut problems = Vec::new();
    // one lookup per entry, not a scan of the states
    let index: HashMap<&str, usize> = m.state_names().iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    for (at, state, written) in entries {
        let Some(&s) = index.get(state) else {
            problems.push(format!("{at}: no state is named '{state}'"));
            continue;
        };
        if placed[s].is_some() {
            problems.push(format!("{at}: state '{state}' is given twice"));
            continue;
        }
        placed[s] = value(&at, state, written, &mut problems);
    }
    for (s, p) in placed.iter().enumerate() {
        if p.is_none() && !m.is_terminal(s) {
            problems.push(format!("state '{}' has no {needs} (it is not terminal)", m.state_names()[s]));
        }
    }
    (placed, problems)
}

/// Maps `(state, action)` name pairs onto the model; `part` names the part
/// of `file` they come from in errors.
fn map_pairs(m: &Mdp, pairs: &[(String, String)], file: &str, part: Option<&str>) -> Result<Vec<usize>, FormatError> {
    let entries = pairs.iter().enumerate().map(|(i, (s, a))| (format!("entry {}", i + 1), s.as_str(), a.as_str()));
    let (actions, problems) = place(m, entries, "action", |at, s, a, problems| {
        let found = action_index(m, a);
        if found.is_none() {
            problems.push(no_action(m, at, s, a));
        }
        found
    });
    if !problems.is_empty() {
        return Err(FormatError::does_not_fit(file, part, problems));
    }
    Ok(actions.into_iter().map(|a| a.unwrap_or(0)).collect())
}

/// A time-dependent policy from CSV (`csv`) or JSON text.
fn read_timed(m: &Mdp, text: &str, csv: bool, file: &str) -> Result<TimedPolicy, FormatError> {
    let invalid = |message: String| FormatError::whole_file(ErrorKind::Invalid, file, message);
    // rows[s] = actions at t = 0.., as (state name, action names)
    let mut rows: Vec<(String, Vec<String>)> = Vec::new();
    if csv {
        let mut steps = 0;
        for (i, line) in text.lines().enumerate() {
            let fields: Vec<String> = line.split(',').map(|f| f.trim().trim_matches('"').to_string()).collect();
            if i == 0 {
                steps = fields.len() - 1;
                continue;
            }
            if line.trim().is_empty() {
                continue;
            }
            if fields.len() != steps + 1 {
                return Err(FormatError::syntax(
                    file,
                    i + 1,
                    1,
                    format!(
                        "expected {} fields (a state and one action per time step), found {}",
                        steps + 1,
                        fields.len()
                    ),
                ));
            }
            rows.push((fields[0].clone(), fields[1..].to_vec()));
        }
    } else {
        let Value::Object(o) = parse_json(text, file)? else {
            return Err(invalid("expected an object {\"state\": [actions...]}".into()));
        };
        for (s, acts) in o {
            let list = acts.as_array().map(|a| a.iter().filter_map(|x| x.as_str().map(String::from)).collect());
            match list {
                Some(l) => rows.push((s, l)),
                None => return Err(invalid(format!("state '{s}': expected a list of action names"))),
            }
        }
    }
    let steps = rows.first().map_or(0, |r| r.1.len());
    if steps == 0 || rows.iter().any(|r| r.1.len() != steps) {
        return Err(invalid("expected the same positive number of time steps for every state".into()));
    }
    let mut timed = Vec::with_capacity(steps);
    for t in 0..steps {
        let pairs: Vec<(String, String)> = rows.iter().map(|(s, a)| (s.clone(), a[t].clone())).collect();
        timed.push(map_pairs(m, &pairs, file, Some(&format!("time step {t}")))?);
    }
    Ok(TimedPolicy(timed))
}

/// One state's distribution as written: where, the state, `(action, probability)`.
struct Written {
    at: String,
    state: String,
    /// Each action's probability, with where it is written (a row per pair
    /// puts each on its own line).
    probs: Vec<(String, f64, String)>,
}

/// An error of `kind` on line `line` of `file` (the whole line: no column).
fn on_line(kind: ErrorKind, file: &str, line: usize, message: String) -> FormatError {
    FormatError { line: Some(line), ..FormatError::whole_file(kind, file, message) }
}

/// A probability written as `text` on line `line` of `file` or, without a
/// line, at `at` (a state and action of a JSON file).
fn probability(file: &str, line: Option<usize>, at: &str, text: &str) -> Result<f64, FormatError> {
    let found = text.trim();
    let kind = match found.parse::<f64>() {
        Ok(p) if p.is_finite() && (0.0..=1.0).contains(&p) => return Ok(p),
        Ok(_) => ErrorKind::Invalid,
        Err(_) => ErrorKind::Syntax,
    };
    let expected = format!("expected a probability in [0, 1], found \"{found}\"");
    Err(match line {
        Some(l) => on_line(kind, file, l, expected),
        None => FormatError::whole_file(kind, file, format!("{at}: {expected}")),
    })
}

/// The distributions of a stochastic policy in JSON.
fn read_stochastic_json(text: &str, file: &str) -> Result<Vec<Written>, FormatError> {
    let invalid = |message: String| FormatError::whole_file(ErrorKind::Invalid, file, message);
    let Value::Object(o) = parse_json(text, file)? else {
        return Err(invalid("expected an object {\"state\": {\"action\": p}}".into()));
    };
    let mut written = Vec::with_capacity(o.len());
    for (s, dist) in o {
        let at = format!("state '{s}'");
        let Value::Object(d) = dist else {
            return Err(invalid(format!("{at}: expected an object {{\"action\": probability}}")));
        };
        let mut probs = Vec::with_capacity(d.len());
        for (a, p) in d {
            let p = p.as_f64().map_or_else(|| p.to_string(), |x| x.to_string());
            probs.push((a.clone(), probability(file, None, &format!("{at}, action '{a}'"), &p)?, at.clone()));
        }
        written.push(Written { at, state: s, probs });
    }
    Ok(written)
}

/// The distributions of a stochastic policy in CSV: a row per (state,
/// action) when `long`, else a row per state with a `P(action)` column per action.
fn read_stochastic_csv(text: &str, long: bool, file: &str) -> Result<Vec<Written>, FormatError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .map(|(_, l)| l.split(',').map(|f| f.trim().trim_matches('"').to_string()).collect())
        .unwrap_or_default();
    let mut written: Vec<Written> = Vec::new();
    // where in `written` each state's first row went (rows per pair)
    let mut first: HashMap<String, usize> = HashMap::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let fields: Vec<&str> = line.split(',').map(|f| f.trim().trim_matches('"')).collect();
        if fields.len() != header.len() {
            return Err(on_line(
                ErrorKind::Syntax,
                file,
                line_no,
                format!("expected {} fields, as in the header, found {}", header.len(), fields.len()),
            ));
        }
        let at = format!("line {line_no}");
        if long {
            let p = probability(file, Some(line_no), &at, fields[2])?;
            match first.get(fields[0]) {
                Some(&w) => written[w].probs.push((fields[1].to_string(), p, at)),
                None => {
                    first.insert(fields[0].to_string(), written.len());
                    let probs = vec![(fields[1].to_string(), p, at.clone())];
                    written.push(Written { at, state: fields[0].to_string(), probs });
                }
            }
        } else {
            let mut probs = Vec::with_capacity(header.len() - 1);
            for (h, f) in header[1..].iter().zip(&fields[1..]) {
                let a = probability_column(h).unwrap_or(h);
                probs.push((a.to_string(), probability(file, Some(line_no), &at, f)?, at.clone()));
            }
            written.push(Written { at, state: fields[0].to_string(), probs });
        }
    }
    Ok(written)
}

/// Maps the distributions written in `file` onto the model.
fn read_stochastic(m: &Mdp, written: Vec<Written>, file: &str) -> Result<PolicyFile, FormatError> {
    let entries = written.iter().map(|w| (w.at.clone(), w.state.as_str(), &w.probs));
    let (rows, problems) = place(m, entries, "distribution", |at, s, probs, problems| {
        let mut row: Vec<(usize, f64)> = Vec::with_capacity(probs.len());
        for (a, p, written_at) in probs {
            match action_index(m, a) {
                Some(ai) if row.iter().any(|&(x, _)| x == ai) => {
                    problems.push(format!("{written_at}: state '{s}': action '{a}' is given twice"))
                }
                Some(ai) => row.push((ai, *p)),
                None => problems.push(no_action(m, at, s, a)),
            }
        }
        let sum: f64 = row.iter().map(|&(_, p)| p).sum();
        if (sum - 1.0).abs() > 1e-9 {
            problems.push(format!("{at}: state '{s}': the probabilities sum to {sum}, expected 1"));
        }
        Some(row)
    });
    if !problems.is_empty() {
        return Err(FormatError::does_not_fit(file, None, problems));
    }
    // terminal states take no action; any distribution will do
    Ok(PolicyFile::Stochastic(rows.into_iter().map(|r| r.unwrap_or_else(|| vec![(0, 1.0)])).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::{MdpBuilder, OutcomeSpec};

    /// States a, b and the terminal c; actions up and down.
    fn model() -> Mdp {
        let mut b = MdpBuilder::new(3, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0)).outcome(0, 1, OutcomeSpec::new(2, 1.0, 1.0));
        b.outcome(1, 0, OutcomeSpec::new(2, 1.0, 1.0)).outcome(1, 1, OutcomeSpec::new(0, 1.0, 0.0));
        b.state_names(vec!["a".into(), "b".into(), "c".into()]).action_names(vec!["up".into(), "down".into()]);
        b.terminal(2).start(vec![(0, 1.0)]);
        b.build().unwrap()
    }

    /// Reads `text` written as `name` in a fresh directory.
    fn read(name: &str, text: &str) -> Result<PolicyFile, FormatError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        read_policy_file(&model(), &path)
    }

    /// The error of reading `text` as `name`, its file name shown as `name`.
    fn error(name: &str, text: &str) -> FormatError {
        let mut e = read(name, text).unwrap_err();
        e.file = Path::new(&e.file).file_name().unwrap().to_string_lossy().into_owned();
        e
    }

    #[test]
    fn each_kind_of_policy_file_is_told_by_its_header_or_structure() {
        let half = vec![vec![(0, 0.5), (1, 0.5)], vec![(1, 1.0)], vec![(0, 1.0)]];
        // a row per state lists every action, those of probability 0 too
        let wide = vec![vec![(0, 0.5), (1, 0.5)], vec![(0, 0.0), (1, 1.0)], vec![(0, 1.0)]];
        let cases: &[(&str, &str, PolicyFile)] = &[
            ("p.csv", "state,action\na,up\nb,1\n", PolicyFile::Deterministic(TabularPolicy(vec![0, 1, 0]))),
            ("p.json", "{\"a\": \"down\", \"b\": \"up\"}", PolicyFile::Deterministic(TabularPolicy(vec![1, 0, 0]))),
            (
                "t.csv",
                "state,t0,t1\na,up,down\nb,down,up\n",
                PolicyFile::Timed(TimedPolicy(vec![vec![0, 1, 0], vec![1, 0, 0]])),
            ),
            ("t.json", "{\"a\": [\"up\"], \"b\": [\"up\"]}", PolicyFile::Timed(TimedPolicy(vec![vec![0, 0, 0]]))),
            ("w.csv", "state,P(up),P(down)\na,0.5,0.5\n\"b\", 0 ,1\n\n", PolicyFile::Stochastic(wide)),
            (
                "l.csv",
                "state,action,probability\na,up,0.5\nb,down,1\na,down,0.5\n",
                PolicyFile::Stochastic(half.clone()),
            ),
            ("s.json", "{\"a\": {\"0\": 0.5, \"down\": 0.5}, \"b\": {\"1\": 1}}", PolicyFile::Stochastic(half)),
        ];
        for (name, text, want) in cases {
            assert_eq!(&read(name, text).unwrap(), want, "{name}");
        }
    }

    #[test]
    fn a_missing_policy_file_is_an_io_error_naming_it() {
        let e = read_policy_file(&model(), Path::new("no/such/p.csv")).unwrap_err();
        assert_eq!((e.kind.clone(), e.line), (ErrorKind::Io, None));
        assert!(e.to_string().starts_with("no/such/p.csv: "), "{e}");
    }

    #[test]
    fn a_malformed_json_policy_is_a_typed_format_error_at_its_line_and_column() {
        let e = error("p.json", "{\n  \"a\": [\"up\", oops]\n}\n");
        assert_eq!((e.kind.clone(), e.line, e.column), (ErrorKind::Syntax, Some(2), Some(15)), "{e}");
        assert!(e.to_string().starts_with("p.json:2:15: expected JSON"), "{e}");
    }

    #[test]
    fn malformed_rows_are_syntax_errors_at_their_line() {
        let cases: &[(&str, &str, &str)] = &[
            (
                "t.csv",
                "state,t0,t1\na,up\n",
                "t.csv:2:1: expected 3 fields (a state and one action per time step), found 2",
            ),
            ("w.csv", "state,P(up),P(down)\n\na,1\n", "w.csv:3: expected 3 fields, as in the header, found 2"),
            ("l.csv", "state,action,probability\na,up,x\n", "l.csv:2: expected a probability in [0, 1], found \"x\""),
        ];
        for (name, text, want) in cases {
            let e = error(name, text);
            assert_eq!((e.kind.clone(), e.to_string()), (ErrorKind::Syntax, want.to_string()), "{name}");
        }
    }

    #[test]
    fn well_formed_files_of_the_wrong_shape_or_range_are_invalid() {
        let cases: &[(&str, &str, &str)] = &[
            ("l.csv", "state,action,probability\na,up,2\n", "l.csv:2: expected a probability in [0, 1], found \"2\""),
            ("w.csv", "state,P(up)\na,NaN\n", "w.csv:2: expected a probability in [0, 1], found \"NaN\""),
            (
                "s.json",
                "{\"a\": {\"up\": 1.5}}",
                "s.json: state 'a', action 'up': expected a probability in [0, 1], found \"1.5\"",
            ),
            (
                "s.json",
                "{\"a\": {\"up\": 1}, \"b\": 3}",
                "s.json: state 'b': expected an object {\"action\": probability}",
            ),
            ("t.json", "{\"a\": [\"up\"], \"b\": \"up\"}", "t.json: state 'b': expected a list of action names"),
            (
                "t.json",
                "{\"a\": [\"up\"], \"b\": [\"up\", \"down\"]}",
                "t.json: expected the same positive number of time steps for every state",
            ),
            ("t.csv", "state,t0\n", "t.csv: expected the same positive number of time steps for every state"),
        ];
        for (name, text, want) in cases {
            let e = error(name, text);
            assert_eq!((e.kind.clone(), e.to_string()), (ErrorKind::Invalid, want.to_string()), "{name}: {text}");
        }
    }

    #[test]
    fn a_file_that_does_not_fit_the_model_lists_every_problem_in_the_files_order() {
        let e = error("p.csv", "state,action\na,fly\nz,up\na,up\n");
        let problems = vec![
            "entry 1: state 'a': no action is named 'fly' (the actions are: up, down)".to_string(),
            "entry 2: no state is named 'z'".to_string(),
            // entry 3 gives 'a' the action entry 1 did not
            "state 'b' has no action (it is not terminal)".to_string(),
        ];
        assert_eq!(e.to_string(), format!("p.csv does not fit the environment:\n  {}", problems.join("\n  ")));
        assert_eq!(e.kind, ErrorKind::DoesNotFit(problems));
        let e = error("p.csv", "state,action\na,up\nb,up\na,down\n");
        assert_eq!(e.kind, ErrorKind::DoesNotFit(vec!["entry 3: state 'a' is given twice".into()]));
        let e = error("t.csv", "state,t0,t1\na,up,up\nb,up,fly\n");
        assert!(e.to_string().starts_with("t.csv (time step 1) does not fit the environment:\n  entry 2: state 'b'"));
        let e = error("w.csv", "state,P(up),P(down),P(1)\na,0.5,0.25,0.25\nb,1,0,0\nb,1,0,0\n");
        assert_eq!(
            e.kind,
            ErrorKind::DoesNotFit(vec![
                "line 2: state 'a': action '1' is given twice".into(),
                "line 2: state 'a': the probabilities sum to 0.75, expected 1".into(),
                "line 3: state 'b': action '1' is given twice".into(),
                "line 4: state 'b' is given twice".into(),
            ])
        );
        // a row per pair: a pair given twice is reported on the line that gives it again
        let e = error("l.csv", "state,action,probability\na,up,1\nb,up,0.5\nb,down,0.5\nb,up,0.5\n");
        assert_eq!(e.kind, ErrorKind::DoesNotFit(vec!["line 5: state 'b': action 'up' is given twice".into()]));
        let e = error("s.json", "{\"a\": {\"up\": 1}}");
        assert_eq!(e.kind, ErrorKind::DoesNotFit(vec!["state 'b' has no distribution (it is not terminal)".into()]));
    }
}
