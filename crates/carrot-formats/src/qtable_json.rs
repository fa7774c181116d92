//! Q-tables as JSON: the table with its context. Metadata keys given by the
//! caller (`env`, `algorithm`, `hyperparameters`, `seed`, `stats`, ...) come
//! first, `carrot_version` is added unless given, then `states`, `actions`
//! and `q` (one array per state). Non-finite values are written as the
//! strings `"inf"`, `"-inf"` and `"NaN"`.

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
        if matches!(k.as_str(), "states" | "actions" | "q") {
            continue;
        }
        let _ = writeln!(o, "  {}: {},", json_str(k), serde_json::to_string(v).unwrap_or_else(|_| "null".into()));
    }
    let list = |names: &[String]| names.iter().map(|n| json_str(n)).collect::<Vec<_>>().join(", ");
    let _ = writeln!(o, "  \"states\": [{}],", list(q.row_names()));
    let _ = writeln!(o, "  \"actions\": [{}],", list(q.action_names()));
    o.push_str("  \"q\": [");
    for s in 0..q.rows() {
        let row: Vec<String> = q.row(s).iter().map(|&v| json_text(v)).collect();
        let _ = write!(o, "{}\n    [{}]", if s == 0 { "" } else { "," }, row.join(", "));
    }
    o.push_str(if q.rows() == 0 { "]\n}\n" } else { "\n  ]\n}\n" });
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
    if rows.len() != states.len() {
        return Err(invalid(format!("expected {} rows in `q` (one per state), found {}", states.len(), rows.len())));
    }
    carrot_core::qtable::check_shape(states.len(), actions.len()).map_err(|e| FormatError::table(file, e))?;
    let mut values = Vec::with_capacity(states.len() * actions.len());
    for (s, row) in rows.iter().enumerate() {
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
    QTable::from_values(states.len(), actions.len(), values, states, actions).map_err(|e| FormatError::table(file, e))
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
