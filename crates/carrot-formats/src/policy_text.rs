//! Policies as text: CSV (`state,action`) or JSON (`{"state": "action"}`,
//! in state order).

use std::fmt::Write as _;

use serde_json::Value;

use crate::error::{quoted, shown, ErrorKind, FormatError};
use crate::qtable_csv::csv_field;
use crate::qtable_json::{json_error, json_str};

pub(crate) fn policy_to_csv(state_names: &[String], actions: &[String]) -> String {
    let mut o = String::from("state,action\n");
    for (s, a) in state_names.iter().zip(actions) {
        let _ = writeln!(o, "{},{}", csv_field(s), csv_field(a));
    }
    o
}

pub(crate) fn policy_to_json(state_names: &[String], actions: &[String]) -> String {
    let items: Vec<String> =
        state_names.iter().zip(actions).map(|(s, a)| format!("  {}: {}", json_str(s), json_str(a))).collect();
    if items.is_empty() {
        "{}\n".to_string()
    } else {
        format!("{{\n{}\n}}\n", items.join(",\n"))
    }
}

/// An object read as a list of (key, value) in file order.
struct Ordered(Vec<(String, Value)>);

impl<'de> serde::Deserialize<'de> for Ordered {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Ordered;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON object {\"state\": \"action\"}")
            }
            fn visit_map<M: serde::de::MapAccess<'de>>(self, mut m: M) -> Result<Ordered, M::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = m.next_entry::<String, Value>()? {
                    v.push((k, x));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(V)
    }
}

pub(crate) fn parse_policy_csv(text: &str, file: &str) -> Result<Vec<(String, String)>, FormatError> {
    let mut out = Vec::new();
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| {
            FormatError::syntax(
                file,
                e.position().map_or(1, |p| p.line() as usize),
                1,
                format!("expected CSV, found {e}"),
            )
        })?;
        let line = rec.position().map_or(1, |p| p.line() as usize);
        if rec.len() != 2 {
            return Err(FormatError::expected(
                file,
                line,
                1,
                "2 fields `state,action`",
                &format!("{} fields", rec.len()),
            ));
        }
        if i == 0 {
            if (rec[0].trim(), rec[1].trim()) != ("state", "action") {
                return Err(FormatError::expected(
                    file,
                    line,
                    1,
                    "the header `state,action`",
                    &quoted(&rec.iter().collect::<Vec<_>>().join(",")),
                ));
            }
            continue;
        }
        out.push((rec[0].trim().to_string(), rec[1].trim().to_string()));
    }
    Ok(out)
}

pub(crate) fn parse_policy_json(text: &str, file: &str) -> Result<Vec<(String, String)>, FormatError> {
    let Ordered(items) = serde_json::from_str(text).map_err(|e| json_error(&e, file))?;
    items
        .into_iter()
        .map(|(k, v)| match v {
            Value::String(a) => Ok((k, a)),
            other => Err(FormatError::whole_file(
                ErrorKind::Invalid,
                file,
                format!("state {}: expected an action name, found {}", quoted(&k), shown(&other)),
            )),
        })
        .collect()
}
