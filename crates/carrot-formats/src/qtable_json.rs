//! Q-tables as JSON: the table with its context. Metadata keys given by the
//! caller (`env`, `algorithm`, `hyperparameters`, `seed`, `stats`, ...) come
//! first, `carrot_version` is added unless given, then `states`, `actions`
//! and `q` (one array per state). Non-finite values are written as the
//! strings `"inf"`, `"-inf"` and `"NaN"`.
//!
//! A time-aware table (one layer per step of a horizon `H`) has the key
//! `horizon` (`H`) before `states`; `states` names one layer's states and
//! `q` holds `H` layers, `q[t][s]` the row of state `s` after `t` steps
//! (`H - t` steps left), as npy's `q[t, s, a]`.

use std::fmt::Write as _;

use carrot_core::QTable;
use serde_json::{json, Map, Value};

use crate::error::{shown, ErrorKind, FormatError};

/// A number for JSON: finite values as numbers, others as the strings
/// `"inf"`, `"-inf"` and `"NaN"` (JSON has no such numbers). Every JSON
/// file carrot writes, and every JSON report, spells them so.
pub fn json_number(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else if x.is_nan() {
        json!("NaN")
    } else if x > 0.0 {
        json!("inf")
    } else {
        json!("-inf")
    }
}

fn json_text(v: f64) -> String {
    json_number(v).to_string()
}

pub(crate) fn json_str(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// The JSON text of a Q-table, with `metadata` merged at the top.
pub fn qtable_to_json(q: &QTable, metadata: &Map<String, Value>) -> String {
    let mut o = String::from("{\n");
    if !metadata.contains_key("carrot_version") {
        let _ = writeln!(o, "  \"carrot_version\": {},", json_str(env!("CARGO_PKG_VERSION")));
    }
    for (k, v) in metadata {
        if matches!(k.as_str(), "horizon" | "states" | "actions" | "q") {
            continue;
        }
        let _ = writeln!(o, "  {}: {},", json_str(k), serde_json::to_string(v).unwrap_or_else(|_| "null".into()));
    }
    let list = |names: &[String]| names.iter().map(|n| json_str(n)).collect::<Vec<_>>().join(", ");
    if let Some(h) = q.horizon() {
        let _ = writeln!(o, "  \"horizon\": {h},");
    }
    let _ = writeln!(o, "  \"states\": [{}],", list(&q.row_names()[..q.states()]));
    let _ = writeln!(o, "  \"actions\": [{}],", list(q.action_names()));
    o.push_str("  \"q\": [");
    let row = |s: usize| q.row(s).iter().map(|&v| json_text(v)).collect::<Vec<String>>().join(", ");
    match q.horizon() {
        None => {
            for s in 0..q.rows() {
                let _ = write!(o, "{}\n    [{}]", if s == 0 { "" } else { "," }, row(s));
            }
        }
        Some(h) => {
            for t in 0..h as usize {
                let _ = write!(o, "{}\n    [", if t == 0 { "" } else { "," });
                for s in 0..q.states() {
                    let _ = write!(o, "{}\n      [{}]", if s == 0 { "" } else { "," }, row(q.row_at(t, s)));
                }
                o.push_str(if q.states() == 0 { "]" } else { "\n    ]" });
            }
        }
    }
    o.push_str(if q.rows() == 0 && q.horizon().is_none() { "]\n}\n" } else { "\n  ]\n}\n" });
    o
}

/// The JSON document `text` of `file` (a policy, a table): malformed JSON is a
/// syntax error at its `file:line:column`.
pub fn parse_json(text: &str, file: &str) -> Result<Value, FormatError> {
    serde_json::from_str(text).map_err(|e| json_error(&e, file))
}

/// A JSON syntax error at its line and column, without serde_json's own "at line L column C".
pub(crate) fn json_error(e: &serde_json::Error, file: &str) -> FormatError {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = text.strip_suffix(&suffix).unwrap_or(&text);
    FormatError::syntax(file, e.line().max(1), e.column().max(1), format!("expected JSON: {message}"))
}

fn json_names(doc: &Map<String, Value>, key: &str, file: &str) -> Result<Vec<String>, FormatError> {
    let bad = |found: String| {
        FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!("expected `{key}` to be a list of names, found {found}"),
        )
    };
    match doc.get(key) {
        Some(Value::Array(v)) => v
            .iter()
            .enumerate()
            .map(|(i, x)| match x {
                Value::String(s) => Ok(s.clone()),
                other => Err(bad(format!("{} at index {i}", shown(other)))),
            })
            .collect(),
        Some(other) => Err(bad(shown(other))),
        None => Err(bad("no such key".into())),
    }
}

/// Parses the JSON text of a Q-table (metadata keys are ignored).
pub fn parse_qtable_json(text: &str, file: &str) -> Result<QTable, FormatError> {
    let doc: Value = serde_json::from_str(text).map_err(|e| json_error(&e, file))?;
    let Value::Object(doc) = doc else {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            "expected a JSON object with `states`, `actions` and `q`",
        ));
    };
    let states = json_names(&doc, "states", file)?;
    let actions = json_names(&doc, "actions", file)?;
    let invalid = |m: String| FormatError::whole_file(ErrorKind::Invalid, file, m);
    let Some(Value::Array(rows)) = doc.get("q") else {
        return Err(invalid("expected `q` to be a list of rows".into()));
    };
    let horizon = match doc.get("horizon") {
        None => None,
        Some(v) => match v.as_u64().and_then(|h| u32::try_from(h).ok()).filter(|&h| h > 0) {
            Some(h) => Some(h),
            None => {
                return Err(invalid(format!(
                    "expected `horizon` to be a number of steps (at least 1), found {}",
                    shown(v)
                )))
            }
        },
    };
    // A time-aware table's layers, flattened into its rows (row t * S + s).
    let rows: Vec<&Value> = match horizon {
        None => rows.iter().collect(),
        Some(h) => {
            if rows.len() != h as usize {
                return Err(invalid(format!(
                    "expected {h} layers in `q` (one per step of the horizon), found {}",
                    rows.len()
                )));
            }
            let mut flat = Vec::new();
            for (t, layer) in rows.iter().enumerate() {
                match layer {
                    Value::Array(l) if l.len() == states.len() => flat.extend(l),
                    Value::Array(l) => {
                        return Err(invalid(format!(
                            "q[{t}]: expected {} rows (one per state), found {}",
                            states.len(),
                            l.len()
                        )))
                    }
                    other => return Err(invalid(format!("q[{t}]: expected a list of rows, found {}", shown(other)))),
                }
            }
            flat
        }
    };
    let layers = horizon.unwrap_or(1) as usize;
    if rows.len() != states.len() * layers {
        return Err(invalid(format!("expected {} rows in `q` (one per state), found {}", states.len(), rows.len())));
    }
    let n = rows.len();
    carrot_core::qtable::check_shape(n, actions.len()).map_err(|e| FormatError::table(file, e))?;
    let mut values = Vec::with_capacity(n * actions.len());
    for (i, row) in rows.iter().enumerate() {
        let s = match horizon {
            Some(_) => format!("{}][{}", i / states.len().max(1), i % states.len().max(1)),
            None => i.to_string(),
        };
        let row = *row;
        let Value::Array(row) = row else {
            return Err(invalid(format!("q[{s}]: expected a list of {} numbers, found {}", actions.len(), shown(row))));
        };
        if row.len() != actions.len() {
            return Err(invalid(format!(
                "q[{s}]: expected {} values (one per action), found {}",
                actions.len(),
                row.len()
            )));
        }
        for (a, v) in row.iter().enumerate() {
            let x = match v {
                Value::Number(n) => n.as_f64(),
                Value::String(s) => match s.as_str() {
                    "inf" => Some(f64::INFINITY),
                    "-inf" => Some(f64::NEG_INFINITY),
                    "NaN" => Some(f64::NAN),
                    _ => None,
                },
                _ => None,
            };
            values.push(x.ok_or_else(|| invalid(format!("q[{s}][{a}]: expected a number, found {}", shown(v))))?);
        }
    }
    let names: Vec<String> = (0..layers).flat_map(|_| states.iter().cloned()).collect();
    let q = QTable::from_values(n, actions.len(), values, names, actions).map_err(|e| FormatError::table(file, e))?;
    match horizon {
        Some(h) => q.with_horizon(h).map_err(|e| FormatError::table(file, e)),
        None => Ok(q),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qtable_io::tests::table;

    #[test]
    fn json_carries_metadata_and_round_trips() {
        let q = table();
        let mut meta = Map::new();
        meta.insert("env".into(), Value::from("delivery-grid"));
        meta.insert("seed".into(), Value::from(7));
        let text = qtable_to_json(&q, &meta);
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["env"], "delivery-grid");
        assert_eq!(v["seed"], 7);
        assert_eq!(v["carrot_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(v["q"][1][2], "-inf");
        assert_eq!(parse_qtable_json(&text, "q.json").unwrap(), q);
    }
}
