//! Q-table and policy files, and NumPy arrays for exporters.
//!
//! The format of a Q-table file is chosen by its extension:
//!
//! * `.csv`: shaped like the slide's table. The header is `state,<action
//!   names>`, then one row per state in order, named:
//!   ```text
//!   state,up,down,left,right
//!   s1,-0.19,0,0,-0.1
//!   ```
//!   Numbers are written in their shortest form that reads back exactly.
//! * `.json`: the table with its context. Metadata keys given by the caller
//!   (`env`, `algorithm`, `hyperparameters`, `seed`, `stats`, ...) come
//!   first, `carrot_version` is added unless given, then `states`, `actions`
//!   and `q` (one array per state). Non-finite values are written as the
//!   strings `"inf"`, `"-inf"` and `"NaN"`.
//! * `.npy`: an S x A float64 array, C order, little-endian, that
//!   `numpy.load` reads directly. It carries no names: read back, states and
//!   actions are numbered.
//!
//! Policies are written as CSV (`state,action`) or JSON (`{"state":
//! "action"}`, in state order). Every writer is atomic: it writes a temporary
//! file in the same directory and renames it over the target, so a failed run
//! never leaves a half-written file.

use std::fmt::Write as _;
use std::path::Path;

use carrot_core::QTable;
use serde_json::{json, Map, Value};

use crate::error::{line_col, quoted, ErrorKind, FormatError};

/// The format of a Q-table or policy file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    /// `.csv`
    Csv,
    /// `.json`
    Json,
    /// `.npy` (Q-tables only)
    Npy,
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// Writes a Q-table's bytes, with metadata where the format carries it; `&str` names the file.
pub type QTableWriter = fn(&QTable, &Map<String, Value>, &str) -> Result<Vec<u8>, FormatError>;
/// The text of a policy from state names and action names.
pub type PolicyWriter = fn(&[String], &[String]) -> String;
/// Reads a policy's text; the second `&str` names the file.
pub type PolicyReader = fn(&str, &str) -> Result<Vec<(String, String)>, FormatError>;

/// One file format of Q-tables (and policies): a row of [`TABLE_FILES`].
pub struct TableFile {
    /// The format.
    pub format: TableFormat,
    /// The extension, lower case, without the dot.
    pub extension: &'static str,
    /// The bytes of a Q-table, with the caller's metadata where the format carries it.
    pub write_qtable: QTableWriter,
    /// Reads a Q-table's bytes; `&str` names the file in errors.
    pub read_qtable: fn(&[u8], &str) -> Result<QTable, FormatError>,
    /// The text of a policy (state names, action names), if the format holds policies.
    pub write_policy: Option<PolicyWriter>,
    /// Reads a policy's text, if the format holds policies.
    pub read_policy: Option<PolicyReader>,
}

fn text<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, FormatError> {
    crate::text::text_of(bytes, file)
}

/// Every Q-table and policy format. `solve --out`, `learn --out`, `show`,
/// `eval` and the other readers and writers of tables read this table.
pub static TABLE_FILES: &[TableFile] = &[
    TableFile {
        format: TableFormat::Csv,
        extension: "csv",
        write_qtable: |q, _, _| Ok(qtable_to_csv(q).into_bytes()),
        read_qtable: |b, f| parse_qtable_csv(text(b, f)?, f),
        write_policy: Some(policy_to_csv),
        read_policy: Some(parse_policy_csv),
    },
    TableFile {
        format: TableFormat::Json,
        extension: "json",
        write_qtable: |q, meta, _| Ok(qtable_to_json(q, meta).into_bytes()),
        read_qtable: |b, f| parse_qtable_json(text(b, f)?, f),
        write_policy: Some(policy_to_json),
        read_policy: Some(parse_policy_json),
    },
    TableFile {
        format: TableFormat::Npy,
        extension: "npy",
        write_qtable: |q, _, f| {
            npy_bytes(&NpyArray::F64 { shape: vec![q.rows(), q.actions()], data: q.values().to_vec() })
                .map_err(|m| FormatError::unsupported(f, m.to_string()))
        },
        read_qtable: parse_qtable_npy,
        write_policy: None,
        read_policy: None,
    },
];

fn or_list(exts: impl Iterator<Item = &'static str>) -> String {
    crate::text::extension_list(&exts.collect::<Vec<_>>())
}

fn row(format: TableFormat) -> &'static TableFile {
    TABLE_FILES.iter().find(|r| r.format == format).unwrap_or(&TABLE_FILES[0])
}

fn extension_of(path: &Path) -> String {
    path.extension()
        .map_or("no extension".to_string(), |e| format!("\".{}\"", e.to_string_lossy().to_ascii_lowercase()))
}

/// The format given by a path's extension.
pub fn table_format(path: &Path) -> Result<TableFormat, FormatError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    TABLE_FILES.iter().find(|r| ext.as_deref() == Some(r.extension)).map(|r| r.format).ok_or_else(|| {
        FormatError::unsupported(
            &display(path),
            format!(
                "expected a file name ending in {}, found {}",
                or_list(TABLE_FILES.iter().map(|r| r.extension)),
                extension_of(path)
            ),
        )
    })
}

/// The row of a policy format, or the error naming the formats that hold policies.
fn policy_row(format: TableFormat, file: &str) -> Result<&'static TableFile, FormatError> {
    let r = row(format);
    if r.read_policy.is_some() && r.write_policy.is_some() {
        return Ok(r);
    }
    Err(FormatError::unsupported(
        file,
        format!(
            "expected a policy file ending in {}, found \".{}\"",
            or_list(TABLE_FILES.iter().filter(|r| r.read_policy.is_some()).map(|r| r.extension)),
            r.extension
        ),
    ))
}

pub use crate::atomic::write_atomic;

fn read_text(path: &Path) -> Result<String, FormatError> {
    crate::text::read_text(path).map(|(text, _)| text)
}
// ---------------------------------------------------------------- Q-tables

/// Writes a Q-table in the format of the path's extension. `metadata` is
/// merged at the top of a JSON file and ignored by CSV and NPY.
pub fn write_qtable(path: &Path, q: &QTable, metadata: &Map<String, Value>) -> Result<(), FormatError> {
    let bytes = (row(table_format(path)?).write_qtable)(q, metadata, &display(path))?;
    write_atomic(path, &bytes)
}

/// Reads a Q-table in the format of the path's extension.
pub fn read_qtable(path: &Path) -> Result<QTable, FormatError> {
    let name = display(path);
    let r = row(table_format(path)?);
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(&name, &e))?;
    (r.read_qtable)(&bytes, &name)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV text of a Q-table: `state,<action names>`, then one named row per state.
pub fn qtable_to_csv(q: &QTable) -> String {
    let mut o = String::from("state");
    for a in q.action_names() {
        o.push(',');
        o.push_str(&csv_field(a));
    }
    o.push('\n');
    for s in 0..q.rows() {
        o.push_str(&csv_field(&q.row_names()[s]));
        for v in q.row(s) {
            let _ = write!(o, ",{v}");
        }
        o.push('\n');
    }
    o
}

/// Parses the CSV text of a Q-table.
pub fn parse_qtable_csv(text: &str, file: &str) -> Result<QTable, FormatError> {
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    let mut header: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(1, |p| p.line() as usize);
            FormatError::syntax(file, line, 1, format!("expected CSV, found {e}"))
        })?;
        let line = rec.position().map_or(1, |p| p.line() as usize);
        // Column of field i: one past the previous fields and their commas (exact when unquoted).
        let col = |i: usize| 1 + rec.iter().take(i).map(|f| f.chars().count() + 1).sum::<usize>();
        match &header {
            None => {
                if rec.get(0).map(str::trim) != Some("state") {
                    return Err(FormatError::expected(
                        file,
                        line,
                        1,
                        "a header starting with `state`",
                        &quoted(rec.get(0).unwrap_or("")),
                    ));
                }
                if rec.len() < 2 {
                    return Err(FormatError::expected(
                        file,
                        line,
                        col(1) - 1,
                        "at least one action name after `state`",
                        "none",
                    ));
                }
                header = Some(rec.iter().skip(1).map(|s| s.trim().to_string()).collect());
            }
            Some(h) => {
                if rec.len() != h.len() + 1 {
                    return Err(FormatError::invalid(
                        file,
                        line,
                        1,
                        format!(
                            "expected {} fields (a state name and {} values), found {}",
                            h.len() + 1,
                            h.len(),
                            rec.len()
                        ),
                    ));
                }
                rows.push(rec[0].trim().to_string());
                for i in 1..rec.len() {
                    let f = rec[i].trim();
                    match f.parse::<f64>() {
                        Ok(v) => values.push(v),
                        Err(_) => return Err(FormatError::expected(file, line, col(i), "a number", &quoted(f))),
                    }
                }
            }
        }
    }
    let Some(actions) = header else {
        return Err(FormatError::whole_file(
            ErrorKind::Syntax,
            file,
            "expected a header `state,<action names>`, found an empty file",
        ));
    };
    let n = rows.len();
    QTable::from_values(n, actions.len(), values, rows, actions).map_err(|e| FormatError::table(file, e))
}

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

fn json_str(s: &str) -> String {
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
                other => Err(bad(format!("{other} at index {i}"))),
            })
            .collect(),
        Some(other) => Err(bad(other.to_string())),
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
            return Err(invalid(format!("q[{s}]: expected a list of {} numbers, found {row}", actions.len())));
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
            values.push(x.ok_or_else(|| invalid(format!("q[{s}][{a}]: expected a number, found {v}")))?);
        }
    }
    QTable::from_values(states.len(), actions.len(), values, states, actions).map_err(|e| FormatError::table(file, e))
}

/// Parses an `.npy` file holding an S x A array of float64 (or float32) as a
/// Q-table with numbered states and actions.
pub fn parse_qtable_npy(bytes: &[u8], file: &str) -> Result<QTable, FormatError> {
    let arr = parse_npy(bytes, file)?;
    let (shape, data) = match arr {
        NpyArray::F64 { shape, data } => (shape, data),
        other => {
            return Err(FormatError::whole_file(
                ErrorKind::Invalid,
                file,
                format!("expected an array of float64, found {}", other.descr()),
            ))
        }
    };
    let [rows, cols] = shape[..] else {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!("expected a 2-dimensional array (states x actions), found shape {shape:?}"),
        ));
    };
    QTable::from_values(rows, cols, data, Vec::new(), Vec::new()).map_err(|e| FormatError::table(file, e))
}

// ---------------------------------------------------------------- policies

/// Writes a policy: for each state, the name of the action to take. CSV
/// (`state,action`) or JSON (`{"state": "action"}` in state order), by extension.
pub fn write_policy(path: &Path, state_names: &[String], actions: &[String]) -> Result<(), FormatError> {
    let name = display(path);
    if state_names.len() != actions.len() {
        return Err(FormatError::unsupported(
            &name,
            format!("expected one action per state, found {} states and {} actions", state_names.len(), actions.len()),
        ));
    }
    let write = policy_row(table_format(path)?, &name)?.write_policy;
    let text = write.map_or_else(String::new, |w| w(state_names, actions));
    write_atomic(path, text.as_bytes())
}

fn policy_to_csv(state_names: &[String], actions: &[String]) -> String {
    let mut o = String::from("state,action\n");
    for (s, a) in state_names.iter().zip(actions) {
        let _ = writeln!(o, "{},{}", csv_field(s), csv_field(a));
    }
    o
}

fn policy_to_json(state_names: &[String], actions: &[String]) -> String {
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

/// Parses a policy's text: `(state, action)` names in file order.
pub fn parse_policy(text: &str, file: &str, format: TableFormat) -> Result<Vec<(String, String)>, FormatError> {
    let read = policy_row(format, file)?.read_policy;
    read.map_or_else(|| Ok(Vec::new()), |r| r(text, file))
}

fn parse_policy_csv(text: &str, file: &str) -> Result<Vec<(String, String)>, FormatError> {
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

fn parse_policy_json(text: &str, file: &str) -> Result<Vec<(String, String)>, FormatError> {
    let Ordered(items) = serde_json::from_str(text).map_err(|e| json_error(&e, file))?;
    items
        .into_iter()
        .map(|(k, v)| match v {
            Value::String(a) => Ok((k, a)),
            other => Err(FormatError::whole_file(
                ErrorKind::Invalid,
                file,
                format!("state {}: expected an action name, found {other}", quoted(&k)),
            )),
        })
        .collect()
}

/// Reads a policy file: `(state, action)` names in file order.
pub fn read_policy(path: &Path) -> Result<Vec<(String, String)>, FormatError> {
    let format = table_format(path)?;
    parse_policy(&read_text(path)?, &display(path), format)
}

// ---------------------------------------------------------------- NumPy

/// An array for an `.npy` file or an `.npz` member: a shape and data in C order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyArray {
    /// float64 (`<f8`).
    F64 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<f64>,
    },
    /// int64 (`<i8`).
    I64 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<i64>,
    },
    /// uint32 (`<u4`).
    U32 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<u32>,
    },
    /// bool (`|b1`).
    Bool {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<bool>,
    },
}

impl NpyArray {
    /// NumPy's type string (`<f8`, `<i8`, `<u4`, `|b1`).
    pub fn descr(&self) -> &'static str {
        match self {
            NpyArray::F64 { .. } => "<f8",
            NpyArray::I64 { .. } => "<i8",
            NpyArray::U32 { .. } => "<u4",
            NpyArray::Bool { .. } => "|b1",
        }
    }
    /// The shape.
    pub fn shape(&self) -> &[usize] {
        match self {
            NpyArray::F64 { shape, .. }
            | NpyArray::I64 { shape, .. }
            | NpyArray::U32 { shape, .. }
            | NpyArray::Bool { shape, .. } => shape,
        }
    }
    /// The values, little-endian, as an `.npy` file holds them, in chunks.
    fn put(&self, emit: &mut dyn FnMut(&[u8])) {
        match self {
            NpyArray::F64 { data, .. } => emit_values(emit, data.iter().copied(), f64::to_le_bytes),
            NpyArray::I64 { data, .. } => emit_values(emit, data.iter().copied(), i64::to_le_bytes),
            NpyArray::U32 { data, .. } => emit_values(emit, data.iter().copied(), u32::to_le_bytes),
            NpyArray::Bool { data, .. } => emit_values(emit, data.iter().map(|&b| b as u8), |b| [b]),
        }
    }
    fn len(&self) -> usize {
        match self {
            NpyArray::F64 { data, .. } => data.len(),
            NpyArray::I64 { data, .. } => data.len(),
            NpyArray::U32 { data, .. } => data.len(),
            NpyArray::Bool { data, .. } => data.len(),
        }
    }
}

/// The NPY v1.0 header (magic, version, length, dict padded with spaces and
/// a newline so that the data starts at a multiple of 64 bytes).
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims = match shape {
        [n] => format!("({n},)"),
        s => format!("({})", s.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {dims}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Why an array or an archive cannot be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArrayError {
    /// The product of the shape's dimensions overflows.
    #[error("the array's shape overflows")]
    ShapeOverflow,
    /// The shape does not hold as many values as the array has.
    #[error("an array of shape {shape:?} needs {want} values, found {found}")]
    WrongLength {
        /// The shape.
        shape: Vec<usize>,
        /// The values it holds.
        want: usize,
        /// The values given.
        found: usize,
    },
    /// The header would be past NPY v1.0's 64 KiB.
    #[error("the array has too many dimensions for an NPY v1.0 header")]
    HeaderTooLong,
    /// An archive member past the zip format's 4 GiB.
    #[error("member {0:?} is larger than 4 GiB")]
    MemberTooLarge(String),
    /// An archive past the zip format's 4 GiB.
    #[error("the archive is larger than 4 GiB")]
    ArchiveTooLarge,
    /// More members than the zip format's 65535.
    #[error("too many members")]
    TooManyMembers,
    /// A member name past the zip format's 64 KiB.
    #[error("member name {0:?} is too long")]
    NameTooLong(String),
}

/// The bytes of an `.npy` file holding `arr`.
pub fn npy_bytes(arr: &NpyArray) -> Result<Vec<u8>, ArrayError> {
    let shape = arr.shape();
    let want = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or(ArrayError::ShapeOverflow)?;
    if want != arr.len() {
        return Err(ArrayError::WrongLength { shape: shape.to_vec(), want, found: arr.len() });
    }
    let header = npy_header(arr.descr(), shape);
    if header.len() > 65535 + 10 {
        return Err(ArrayError::HeaderTooLong);
    }
    let mut out = header;
    arr.put(&mut |chunk| out.extend_from_slice(chunk));
    Ok(out)
}

/// Writes an `.npy` file of float64.
pub fn write_npy_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<(), FormatError> {
    let arr = NpyArray::F64 { shape: shape.to_vec(), data: data.to_vec() };
    write_atomic(path, &npy_bytes(&arr).map_err(|m| FormatError::unsupported(&display(path), m.to_string()))?)
}

/// Writes an `.npy` file of uint32.
pub fn write_npy_u32(path: &Path, shape: &[usize], data: &[u32]) -> Result<(), FormatError> {
    let arr = NpyArray::U32 { shape: shape.to_vec(), data: data.to_vec() };
    write_atomic(path, &npy_bytes(&arr).map_err(|m| FormatError::unsupported(&display(path), m.to_string()))?)
}

/// Parses an `.npy` file (versions 1 to 3, little-endian or single-byte
/// types, C or Fortran order; Fortran order is transposed to C order).
pub fn parse_npy(bytes: &[u8], file: &str) -> Result<NpyArray, FormatError> {
    let bad = |m: String| FormatError::whole_file(ErrorKind::Syntax, file, m);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("expected an .npy file (starting with \\x93NUMPY), found other bytes".into()));
    }
    let (hlen, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(bad(format!("expected NPY version 1, 2 or 3, found {v}"))),
    };
    let end = start
        .checked_add(hlen)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| bad("the NPY header is cut short".into()))?;
    let header = std::str::from_utf8(&bytes[start..end]).map_err(|_| bad("the NPY header is not text".into()))?;
    let field = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))? + key.len() + 2;
        let rest = header[i..].trim_start().strip_prefix(':')?.trim_start();
        Some(rest)
    };
    let descr = field("descr")
        .and_then(|r| r.strip_prefix('\''))
        .and_then(|r| r.split('\'').next())
        .ok_or_else(|| bad(format!("expected 'descr' in the NPY header, found {}", quoted(header.trim()))))?;
    let fortran = match field("fortran_order") {
        Some(r) if r.starts_with("True") => true,
        Some(r) if r.starts_with("False") => false,
        _ => return Err(bad(format!("expected 'fortran_order' in the NPY header, found {}", quoted(header.trim())))),
    };
    let shape_text = field("shape")
        .and_then(|r| r.strip_prefix('('))
        .and_then(|r| r.split(')').next())
        .ok_or_else(|| bad(format!("expected 'shape' in the NPY header, found {}", quoted(header.trim()))))?;
    let mut shape = Vec::new();
    for d in shape_text.split(',').map(str::trim).filter(|d| !d.is_empty()) {
        shape.push(
            d.parse::<usize>()
                .map_err(|_| bad(format!("expected a dimension in the NPY shape, found {}", quoted(d))))?,
        );
    }
    let n =
        shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| bad("the NPY shape overflows".into()))?;
    let data = &bytes[end..];
    let size = match descr {
        "<f8" | "<i8" => 8,
        "<f4" | "<u4" | "<i4" => 4,
        "|b1" | "|u1" => 1,
        other => {
            return Err(bad(format!(
                "expected a dtype of <f8, <f4, <i8, <i4, <u4, |b1 or |u1, found {}",
                quoted(other)
            )))
        }
    };
    if n.checked_mul(size) != Some(data.len()) {
        return Err(bad(format!(
            "expected {} bytes of data for shape {shape:?}, found {}",
            n.saturating_mul(size),
            data.len()
        )));
    }
    let order = |i: usize| -> usize {
        if !fortran || shape.len() < 2 {
            return i;
        }
        // C index i -> Fortran offset
        let mut rem = i;
        let mut idx = vec![0; shape.len()];
        for k in (0..shape.len()).rev() {
            idx[k] = rem % shape[k];
            rem /= shape[k];
        }
        let mut off = 0;
        for k in (0..shape.len()).rev() {
            off = off * shape[k] + idx[k];
        }
        off
    };
    let chunk = |i: usize| &data[order(i) * size..order(i) * size + size];
    let arr = match descr {
        "<f8" => NpyArray::F64 {
            data: (0..n).map(|i| f64::from_le_bytes(chunk(i).try_into().unwrap_or([0; 8]))).collect(),
            shape,
        },
        "<f4" => NpyArray::F64 {
            data: (0..n).map(|i| f32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4])) as f64).collect(),
            shape,
        },
        "<i8" => NpyArray::I64 {
            data: (0..n).map(|i| i64::from_le_bytes(chunk(i).try_into().unwrap_or([0; 8]))).collect(),
            shape,
        },
        "<i4" => NpyArray::I64 {
            data: (0..n).map(|i| i32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4])) as i64).collect(),
            shape,
        },
        "<u4" => NpyArray::U32 {
            data: (0..n).map(|i| u32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4]))).collect(),
            shape,
        },
        "|b1" => NpyArray::Bool { data: (0..n).map(|i| chunk(i)[0] != 0).collect(), shape },
        _ => NpyArray::U32 { data: (0..n).map(|i| chunk(i)[0] as u32).collect(), shape },
    };
    Ok(arr)
}

/// CRC-32 (IEEE, as zip uses), fed in pieces.
struct Crc32(u32);

impl Crc32 {
    fn new() -> Crc32 {
        Crc32(!0)
    }
    fn update(&mut self, bytes: &[u8]) {
        static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| {
            let mut t = [0u32; 256];
            for (i, e) in t.iter_mut().enumerate() {
                let mut c = i as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                }
                *e = c;
            }
            t
        });
        let mut c = self.0;
        for &b in bytes {
            c = table[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
        }
        self.0 = c;
    }
    fn finish(&self) -> u32 {
        !self.0
    }
}

#[cfg(test)]
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = Crc32::new();
    c.update(bytes);
    c.finish()
}

/// Why an archive could not be written: its shape, or the writer.
#[derive(Debug, thiserror::Error)]
pub enum NpzError {
    /// An array or the archive breaks a limit of the formats.
    #[error(transparent)]
    Array(#[from] ArrayError),
    /// The writer failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// An `.npz` archive written as it goes: a zip of `<name>.npy` members,
/// stored uncompressed, as `numpy.savez` writes. A member's bytes are made
/// twice, in chunks, by the `fill` it is given: once for its CRC and size,
/// which the local header needs first, and once to be written. Nothing the
/// size of an array is held.
pub struct NpzWriter<W: std::io::Write> {
    out: W,
    written: usize,
    central: Vec<u8>,
    count: usize,
}

/// 1980-01-01, so archives are byte-identical across runs.
const DOS_DATE: u16 = (1 << 5) | 1;

impl<W: std::io::Write> NpzWriter<W> {
    /// An empty archive written to `out`.
    pub fn new(out: W) -> NpzWriter<W> {
        NpzWriter { out, written: 0, central: Vec::new(), count: 0 }
    }

    fn put(&mut self, bytes: &[u8]) -> Result<(), NpzError> {
        self.out.write_all(bytes)?;
        self.written += bytes.len();
        Ok(())
    }

    /// Append the member `name.npy`: an array of type `descr` (`<f8`,
    /// `<i8`, `<u4`, `|b1`), shape `shape` and `len` values, whose
    /// little-endian bytes `fill` hands, chunk by chunk, to the function it
    /// is given (twice: see the type's documentation).
    pub fn member(
        &mut self,
        name: &str,
        descr: &str,
        shape: &[usize],
        len: usize,
        fill: impl Fn(&mut dyn FnMut(&[u8])),
    ) -> Result<(), NpzError> {
        let want = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or(ArrayError::ShapeOverflow)?;
        if want != len {
            return Err(ArrayError::WrongLength { shape: shape.to_vec(), want, found: len }.into());
        }
        let header = npy_header(descr, shape);
        if header.len() > 65535 + 10 {
            return Err(ArrayError::HeaderTooLong.into());
        }
        let fname = format!("{name}.npy");
        let nlen = u16::try_from(fname.len()).map_err(|_| ArrayError::NameTooLong(name.to_string()))?;
        let offset = u32::try_from(self.written).map_err(|_| ArrayError::ArchiveTooLarge)?;
        // The first pass: the CRC and the size of the member's data.
        let mut crc = Crc32::new();
        crc.update(&header);
        let mut size = header.len();
        fill(&mut |chunk| {
            crc.update(chunk);
            size += chunk.len();
        });
        let size = u32::try_from(size).map_err(|_| ArrayError::MemberTooLarge(name.to_string()))?;
        let mut fields = Vec::with_capacity(26);
        common_fields(&mut fields, crc.finish(), size, nlen);
        self.put(&0x0403_4b50u32.to_le_bytes())?;
        self.put(&fields)?;
        self.put(fname.as_bytes())?;
        self.put(&header)?;
        // The second pass: the data itself.
        let mut failed = None;
        let mut written = 0usize;
        let out = &mut self.out;
        fill(&mut |chunk| {
            if failed.is_none() {
                match out.write_all(chunk) {
                    Ok(()) => written += chunk.len(),
                    Err(e) => failed = Some(e),
                }
            }
        });
        if let Some(e) = failed {
            return Err(e.into());
        }
        self.written += written;
        self.central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        self.central.extend_from_slice(&20u16.to_le_bytes()); // version made by
        self.central.extend_from_slice(&fields);
        self.central.extend_from_slice(&0u16.to_le_bytes()); // comment
        self.central.extend_from_slice(&0u16.to_le_bytes()); // disk
        self.central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        self.central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        self.central.extend_from_slice(&offset.to_le_bytes());
        self.central.extend_from_slice(fname.as_bytes());
        self.count += 1;
        Ok(())
    }

    /// Append `arr` as the member `name.npy`.
    pub fn array(&mut self, name: &str, arr: &NpyArray) -> Result<(), NpzError> {
        self.member(name, arr.descr(), arr.shape(), arr.len(), |emit| arr.put(emit))
    }

    /// Write the central directory; the writer is handed back.
    pub fn finish(mut self) -> Result<W, NpzError> {
        let count = u16::try_from(self.count).map_err(|_| ArrayError::TooManyMembers)?;
        let cd_offset = u32::try_from(self.written).map_err(|_| ArrayError::ArchiveTooLarge)?;
        let central = std::mem::take(&mut self.central);
        let mut end = Vec::with_capacity(22);
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        end.extend_from_slice(&count.to_le_bytes());
        end.extend_from_slice(&count.to_le_bytes());
        end.extend_from_slice(&(central.len() as u32).to_le_bytes());
        end.extend_from_slice(&cd_offset.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        self.put(&central)?;
        self.put(&end)?;
        Ok(self.out)
    }
}

/// Hand `values`, little-endian, to `emit` in chunks of about 64 KiB.
pub fn emit_values<T, const N: usize>(
    emit: &mut dyn FnMut(&[u8]),
    values: impl Iterator<Item = T>,
    to_le: impl Fn(T) -> [u8; N],
) {
    const CHUNK: usize = 1 << 16;
    let mut chunk = Vec::with_capacity(CHUNK);
    for v in values {
        chunk.extend_from_slice(&to_le(v));
        if chunk.len() + N > CHUNK {
            emit(&chunk);
            chunk.clear();
        }
    }
    if !chunk.is_empty() {
        emit(&chunk);
    }
}

/// The fields a zip member's local header and its central directory entry share.
fn common_fields(v: &mut Vec<u8>, crc: u32, size: u32, nlen: u16) {
    v.extend_from_slice(&20u16.to_le_bytes()); // version needed
    v.extend_from_slice(&0u16.to_le_bytes()); // flags
    v.extend_from_slice(&0u16.to_le_bytes()); // stored
    v.extend_from_slice(&0u16.to_le_bytes()); // time
    v.extend_from_slice(&DOS_DATE.to_le_bytes());
    v.extend_from_slice(&crc.to_le_bytes());
    v.extend_from_slice(&size.to_le_bytes());
    v.extend_from_slice(&size.to_le_bytes());
    v.extend_from_slice(&nlen.to_le_bytes());
    v.extend_from_slice(&0u16.to_le_bytes()); // extra
}

/// The bytes of an `.npz` archive of named arrays ([`NpzWriter`]).
pub fn npz_bytes(members: &[(&str, NpyArray)]) -> Result<Vec<u8>, NpzError> {
    let mut npz = NpzWriter::new(Vec::new());
    for (name, arr) in members {
        npz.array(name, arr)?;
    }
    npz.finish()
}

/// Writes an `.npz` archive of named arrays (`numpy.load(path)[name]`).
pub fn write_npz(path: &Path, members: &[(&str, NpyArray)]) -> Result<(), FormatError> {
    write_atomic(path, &npz_bytes(members).map_err(|m| FormatError::unsupported(&display(path), m.to_string()))?)
}

/// The 1-based (line, column) of a byte offset, re-exported for callers
/// that locate errors in text they parsed themselves.
pub fn locate(text: &str, offset: usize) -> (usize, usize) {
    line_col(text, offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> QTable {
        let mut q =
            QTable::new(2, 3, 0.0, vec!["s1".into(), "s,2".into()], vec!["up".into(), "down".into(), "a\"b".into()]);
        q.set(0, 0, -0.19);
        q.set(0, 2, 4.58);
        q.set(1, 1, 1e-7);
        q.set(1, 2, f64::NEG_INFINITY);
        q
    }

    #[test]
    fn csv_is_the_slides_table_and_round_trips() {
        let mut q = QTable::new(2, 2, 0.0, vec!["s1".into(), "s2".into()], vec!["up".into(), "right".into()]);
        q.set(0, 1, -0.1);
        q.set(1, 0, -0.271);
        assert_eq!(qtable_to_csv(&q), "state,up,right\ns1,0,-0.1\ns2,-0.271,0\n");
        let q = table();
        assert_eq!(parse_qtable_csv(&qtable_to_csv(&q), "q.csv").unwrap(), q);
    }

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

    #[test]
    fn npy_header_bytes_are_exact() {
        let h = npy_header("<f8", &[9, 4]);
        let mut want = b"\x93NUMPY\x01\x00\x76\x00{'descr': '<f8', 'fortran_order': False, 'shape': (9, 4), }".to_vec();
        want.resize(127, b' ');
        want.push(b'\n');
        assert_eq!(h, want);
        assert_eq!(h.len() % 64, 0);
        assert!(npy_header("<u4", &[5]).windows(4).any(|w| w == b"(5,)"));
    }

    #[test]
    fn files_round_trip_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let q = table();
        for ext in ["csv", "json"] {
            let p = dir.path().join(format!("q.{ext}"));
            write_qtable(&p, &q, &Map::new()).unwrap();
            assert_eq!(read_qtable(&p).unwrap(), q);
        }
        let p = dir.path().join("q.npy");
        write_qtable(&p, &q, &Map::new()).unwrap();
        let back = read_qtable(&p).unwrap();
        assert_eq!(back.values(), q.values());
        assert_eq!(back.row_names(), ["0", "1"]);
        // nothing but the three files: no temporaries left behind
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
        let e = write_qtable(&dir.path().join("q.txt"), &q, &Map::new()).unwrap_err();
        assert!(
            e.to_string().ends_with("q.txt: expected a file name ending in .csv, .json or .npy, found \".txt\""),
            "{e}"
        );
        let e = write_qtable(&dir.path().join("missing/q.csv"), &q, &Map::new()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
    }

    #[test]
    fn policies_round_trip_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let states: Vec<String> = ["s9", "s1", "x,y"].iter().map(|s| s.to_string()).collect();
        let actions: Vec<String> = ["up", "right", "down"].iter().map(|s| s.to_string()).collect();
        for ext in ["csv", "json"] {
            let p = dir.path().join(format!("pi.{ext}"));
            write_policy(&p, &states, &actions).unwrap();
            let back = read_policy(&p).unwrap();
            let want: Vec<(String, String)> = states.iter().cloned().zip(actions.iter().cloned()).collect();
            assert_eq!(back, want);
        }
        assert_eq!(
            std::fs::read_to_string(dir.path().join("pi.csv")).unwrap(),
            "state,action\ns9,up\ns1,right\n\"x,y\",down\n"
        );
    }

    #[test]
    fn reader_errors_say_what_and_where() {
        let cases: &[(&str, &str)] = &[
            ("name,up\n", "q.csv:1:1: expected a header starting with `state`, found \"name\""),
            ("state\n", "q.csv:1:6: expected at least one action name after `state`, found none"),
            ("state,up,down\ns1,0\n", "q.csv:2:1: expected 3 fields (a state name and 2 values), found 2"),
            ("state,up,down\ns1,0,x\n", "q.csv:2:6: expected a number, found \"x\""),
            ("", "q.csv: expected a header `state,<action names>`, found an empty file"),
        ];
        for (text, want) in cases {
            assert_eq!(parse_qtable_csv(text, "q.csv").unwrap_err().to_string(), *want);
        }
        let cases: &[(&str, &str)] = &[
            ("{\"states\": [1]", "q.json:1:14: expected JSON: EOF while parsing an object"),
            ("[]", "q.json: expected a JSON object with `states`, `actions` and `q`"),
            (
                "{\"states\": [1], \"actions\": [], \"q\": []}",
                "q.json: expected `states` to be a list of names, found 1 at index 0",
            ),
            (
                "{\"states\": [\"a\"], \"actions\": [\"x\"], \"q\": []}",
                "q.json: expected 1 rows in `q` (one per state), found 0",
            ),
            (
                "{\"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [[true]]}",
                "q.json: q[0][0]: expected a number, found true",
            ),
            (
                "{\"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [[1, 2]]}",
                "q.json: q[0]: expected 1 values (one per action), found 2",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(parse_qtable_json(text, "q.json").unwrap_err().to_string(), *want);
        }
        assert_eq!(
            parse_qtable_npy(b"PK\x03\x04", "q.npy").unwrap_err().to_string(),
            "q.npy: expected an .npy file (starting with \\x93NUMPY), found other bytes"
        );
        let mut short = npy_bytes(&NpyArray::F64 { shape: vec![2, 2], data: vec![0.0; 4] }).unwrap();
        short.truncate(short.len() - 3);
        assert_eq!(
            parse_qtable_npy(&short, "q.npy").unwrap_err().to_string(),
            "q.npy: expected 32 bytes of data for shape [2, 2], found 29"
        );
        let one = npy_bytes(&NpyArray::F64 { shape: vec![3], data: vec![0.0; 3] }).unwrap();
        assert_eq!(
            parse_qtable_npy(&one, "q.npy").unwrap_err().to_string(),
            "q.npy: expected a 2-dimensional array (states x actions), found shape [3]"
        );
        assert_eq!(
            parse_policy("state,action\ns1\n", "p.csv", TableFormat::Csv).unwrap_err().to_string(),
            "p.csv:2:1: expected 2 fields `state,action`, found 1 fields"
        );
        assert_eq!(
            parse_policy("{\"s1\": 3}", "p.json", TableFormat::Json).unwrap_err().to_string(),
            "p.json: state \"s1\": expected an action name, found 3"
        );
    }

    #[test]
    fn npz_is_a_stored_zip_with_valid_crcs() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        let z = npz_bytes(&[
            ("q", NpyArray::F64 { shape: vec![1, 2], data: vec![1.5, -2.0] }),
            ("counts", NpyArray::U32 { shape: vec![2], data: vec![3, 4] }),
        ])
        .unwrap();
        assert_eq!(&z[..4], b"PK\x03\x04");
        assert_eq!(&z[z.len() - 22..z.len() - 18], b"PK\x05\x06");
        assert_eq!(u16::from_le_bytes([z[z.len() - 12], z[z.len() - 11]]), 2);
        // the first member's data parses back
        let name_len = u16::from_le_bytes([z[26], z[27]]) as usize;
        let size = u32::from_le_bytes([z[18], z[19], z[20], z[21]]) as usize;
        let data = &z[30 + name_len..30 + name_len + size];
        assert_eq!(parse_npy(data, "q.npy").unwrap(), NpyArray::F64 { shape: vec![1, 2], data: vec![1.5, -2.0] });
    }

    /// numpy itself loads what we write. CARROT_TEST_PYTHON chooses the
    /// interpreter (CI points it at a venv with numpy, where a missing numpy
    /// fails); without it the check is skipped when python3 has no numpy.
    #[test]
    fn numpy_loads_our_files() {
        let chosen = std::env::var("CARROT_TEST_PYTHON").ok();
        let python = chosen.clone().unwrap_or_else(|| "python3".into());
        let ok =
            std::process::Command::new(&python).args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success());
        if !ok {
            assert!(chosen.is_none(), "CARROT_TEST_PYTHON={python} has no numpy");
            eprintln!("numpy not available to {python}; skipping (set CARROT_TEST_PYTHON)");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let q = table();
        write_qtable(&dir.path().join("q.npy"), &q, &Map::new()).unwrap();
        write_npy_u32(&dir.path().join("u.npy"), &[2, 2], &[1, 2, 3, 4]).unwrap();
        write_npz(
            &dir.path().join("a.npz"),
            &[
                ("q", NpyArray::F64 { shape: vec![2, 3], data: q.values().to_vec() }),
                ("done", NpyArray::Bool { shape: vec![2], data: vec![true, false] }),
            ],
        )
        .unwrap();
        let script = "import numpy as np, sys\n\
            d = sys.argv[1]\n\
            q = np.load(d + '/q.npy'); assert q.dtype == np.float64 and q.shape == (2, 3), q\n\
            assert q[0, 0] == -0.19 and q[1, 2] == -np.inf and q[1, 1] == 1e-7\n\
            u = np.load(d + '/u.npy'); assert u.dtype == np.uint32 and u.tolist() == [[1, 2], [3, 4]]\n\
            z = np.load(d + '/a.npz'); assert (z['q'] == q).all() and z['done'].tolist() == [True, False]\n\
            np.save(d + '/f.npy', np.asfortranarray(np.arange(6.0).reshape(2, 3)))\n";
        let out = std::process::Command::new(&python).args(["-c", script]).arg(dir.path()).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let f = std::fs::read(dir.path().join("f.npy")).unwrap();
        let back = parse_qtable_npy(&f, "f.npy").unwrap();
        assert_eq!(back.values(), &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    }
}
