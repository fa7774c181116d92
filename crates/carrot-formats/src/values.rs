//! Files of one value per state (`carrot solve --values`,
//! `carrot evaluate-policy --values`), and the CSV quoting every table
//! carrot writes by hand shares.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::FormatError;
use crate::qtable_io::{json_number, npy_bytes, write_atomic, NpyArray};

/// A CSV field, quoted when it holds a comma, a quote, a line break or
/// surrounding spaces.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A number as CSV text: shortest round-trip form, `inf`, `-inf`, `NaN`.
fn csv_number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x}")
    }
}

/// Write a value per state, atomically: CSV `state,value`, JSON
/// `{..meta, "states": [...], "values": [...]}` or an `.npy` float64 vector,
/// by the extension of `path` (any other is [`crate::ErrorKind::Unsupported`]).
pub fn write_values(
    path: &Path,
    states: &[String],
    values: &[f64],
    meta: &Map<String, Value>,
) -> Result<(), FormatError> {
    let file = path.display().to_string();
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let bytes = match ext.as_str() {
        "csv" => {
            let mut o = String::from("state,value\n");
            for (s, v) in states.iter().zip(values) {
                let _ = writeln!(o, "{},{}", csv_field(s), csv_number(*v));
            }
            o.into_bytes()
        }
        "json" => {
            let mut v = Value::Object(meta.clone());
            v["states"] = json!(states);
            v["values"] = Value::Array(values.iter().map(|&x| json_number(x)).collect());
            format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()).into_bytes()
        }
        "npy" => {
            let arr = NpyArray::F64 { shape: vec![values.len()], data: values.to_vec() };
            npy_bytes(&arr).map_err(|e| FormatError::unsupported(&file, e.to_string()))?
        }
        other => {
            let found = if other.is_empty() { "no extension".to_string() } else { format!("\".{other}\"") };
            return Err(FormatError::unsupported(
                &file,
                format!("expected a values file ending in .csv, .json or .npy, found {found}"),
            ));
        }
    };
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_values_file_of_an_unknown_extension_is_unsupported_and_names_the_extensions() {
        let e = write_values(Path::new("v.txt"), &["a".into()], &[1.0], &Map::new()).unwrap_err();
        assert!(matches!(e.kind, crate::ErrorKind::Unsupported));
        assert_eq!(e.to_string(), "v.txt: expected a values file ending in .csv, .json or .npy, found \".txt\"");
    }

    #[test]
    fn csv_fields_are_quoted_only_when_they_must_be() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field(" x"), "\" x\"");
    }
}
