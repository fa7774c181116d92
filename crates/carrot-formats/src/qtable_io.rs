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
//! A time-aware table ([`QTable::with_horizon`], `carrot learn
//! --time-aware`) has one layer per step `t` of its horizon `H` (state `s`
//! after `t` steps, `H - t` steps left): in CSV the header is
//! `steps_left,state,<action names>` and the rows go layer by layer from
//! `steps_left = H` down to 1; in JSON `horizon` is `H`, `states` names one
//! layer and `q[t][s]` is a row; in npy the array is `H x S x A`, `q[t, s, a]`.
//!
//! Policies are written as CSV (`state,action`) or JSON (`{"state":
//! "action"}`, in state order). Every writer is atomic: it writes a temporary
//! file in the same directory and renames it over the target, so a failed run
//! never leaves a half-written file.
//!
//! The formats themselves live in `qtable_csv`, `qtable_json`,
//! `policy_text`, `npy` and `npz_writer`; this module is their table
//! ([`TABLE_FILES`]) and the readers and writers of files by extension.

use std::path::Path;

use carrot_core::QTable;
use serde_json::{Map, Value};

use crate::error::{line_col, FormatError};
use crate::policy_text::{parse_policy_csv, parse_policy_json, policy_to_csv, policy_to_json};

pub use crate::npy::{
    emit_values, npy_bytes, npy_header, parse_npy, parse_qtable_npy, qtable_array, write_npy_f64, write_npy_u32,
    ArrayError, NpyArray,
};
pub use crate::npz_writer::{npz_bytes, write_npz, NpzError, NpzWriter};
pub use crate::qtable_csv::{parse_qtable_csv, qtable_to_csv};
pub use crate::qtable_json::{json_number, parse_json, parse_qtable_json, qtable_to_json};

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
        write_qtable: |q, _, f| npy_bytes(&qtable_array(q)).map_err(|m| FormatError::unsupported(f, m.to_string())),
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
    let cap = crate::limits::MAX_FILE_BYTES;
    crate::text::read_text(path, &cap, cap.value()).map(|(text, _)| text)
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
    let format = table_format(path)?;
    let cap = crate::limits::MAX_FILE_BYTES;
    let bytes = crate::read::read_capped(path, &cap, cap.value())?;
    parse_qtable(format, &bytes, &display(path))
}

/// Parses a Q-table's bytes, already read, in `format`; `file` names it in
/// errors. A file is read once: a pipe or a FIFO gives its bytes only once.
pub fn parse_qtable(format: TableFormat, bytes: &[u8], file: &str) -> Result<QTable, FormatError> {
    (row(format).read_qtable)(bytes, file)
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

/// Parses a policy's text: `(state, action)` names in file order.
pub fn parse_policy(text: &str, file: &str, format: TableFormat) -> Result<Vec<(String, String)>, FormatError> {
    let read = policy_row(format, file)?.read_policy;
    read.map_or_else(|| Ok(Vec::new()), |r| r(text, file))
}

/// Reads a policy file: `(state, action)` names in file order.
pub fn read_policy(path: &Path) -> Result<Vec<(String, String)>, FormatError> {
    let format = table_format(path)?;
    parse_policy(&read_text(path)?, &display(path), format)
}

/// The 1-based (line, column) of a byte offset, re-exported for callers
/// that locate errors in text they parsed themselves.
pub fn locate(text: &str, offset: usize) -> (usize, usize) {
    line_col(text, offset)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::error::ErrorKind;

    pub(crate) fn table() -> QTable {
        let mut q =
            QTable::new(2, 3, 0.0, vec!["s1".into(), "s,2".into()], vec!["up".into(), "down".into(), "a\"b".into()]);
        q.set(0, 0, -0.19);
        q.set(0, 2, 4.58);
        q.set(1, 1, 1e-7);
        q.set(1, 2, f64::NEG_INFINITY);
        q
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

    /// A time-aware table of 3 steps over the 2 states of [`table`].
    pub(crate) fn timed_table() -> QTable {
        let names: Vec<String> = (0..3).flat_map(|_| ["s1".to_string(), "s,2".to_string()]).collect();
        let values: Vec<f64> = (0..18).map(|i| if i == 7 { f64::NEG_INFINITY } else { i as f64 * 0.5 - 1.0 }).collect();
        let actions = vec!["up".into(), "down".into(), "a\"b".into()];
        QTable::from_values(6, 3, values, names, actions).unwrap().with_horizon(3).unwrap()
    }

    #[test]
    fn time_aware_tables_round_trip_with_their_time_dimension() {
        let dir = tempfile::tempdir().unwrap();
        let q = timed_table();
        for ext in ["csv", "json"] {
            let p = dir.path().join(format!("q.{ext}"));
            write_qtable(&p, &q, &Map::new()).unwrap();
            let back = read_qtable(&p).unwrap();
            assert_eq!(back, q, "{ext}");
            assert_eq!((back.horizon(), back.states()), (Some(3), 2));
        }
        let csv = std::fs::read_to_string(dir.path().join("q.csv")).unwrap();
        assert!(
            csv.starts_with("steps_left,state,up,down,\"a\"\"b\"\n3,s1,-1,-0.5,0\n3,\"s,2\",0.5,1,1.5\n2,s1,2,-inf,"),
            "{csv}"
        );
        assert!(csv.ends_with("\n1,\"s,2\",6.5,7,7.5\n"), "{csv}");
        let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("q.json")).unwrap()).unwrap();
        assert_eq!(json["horizon"], 3);
        assert_eq!(json["states"], serde_json::json!(["s1", "s,2"]));
        assert_eq!(json["q"][1][0][1], "-inf");
        assert_eq!(json["q"][2][1], serde_json::json!([6.5, 7.0, 7.5]));
        let p = dir.path().join("q.npy");
        write_qtable(&p, &q, &Map::new()).unwrap();
        let back = read_qtable(&p).unwrap();
        assert_eq!((back.horizon(), back.states(), back.values()), (Some(3), 2, q.values()));
        match parse_npy(&std::fs::read(&p).unwrap(), "q.npy").unwrap() {
            NpyArray::F64 { shape, .. } => assert_eq!(shape, [3, 2, 3]),
            other => panic!("{other:?}"),
        }
        // layers out of order, a layer short, a horizon that is no count
        let cases: &[(&str, &str)] = &[
            (
                "steps_left,state,x\n2,a,0\n1,a,0\n2,a,0\n1,a,0\n",
                "q.csv:3:1: expected steps_left 2 (layers of 2 states from 2 down to 1), found 1",
            ),
            (
                "steps_left,state,x\n2,a,0\n2,b,0\n1,a,0\n",
                "q.csv: expected 2 layers of equal size (steps_left 2 down to 1), found 3 rows",
            ),
            ("steps_left,state,x\n0,a,0\n", "q.csv:2:1: expected steps left (at least 1), found \"0\""),
        ];
        for (text, want) in cases {
            assert_eq!(parse_qtable_csv(text, "q.csv").unwrap_err().to_string(), *want);
        }
        let cases: &[(&str, &str)] = &[
            (
                "{\"horizon\": 0, \"states\": [], \"actions\": [\"x\"], \"q\": []}",
                "q.json: expected `horizon` to be a number of steps (at least 1), found 0",
            ),
            (
                "{\"horizon\": 2, \"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [[[1]]]}",
                "q.json: expected 2 layers in `q` (one per step of the horizon), found 1",
            ),
            (
                "{\"horizon\": 1, \"states\": [\"a\"], \"actions\": [\"x\"], \"q\": [[[1, 2]]]}",
                "q.json: q[0][0]: expected 1 values (one per action), found 2",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(parse_qtable_json(text, "q.json").unwrap_err().to_string(), *want);
        }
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
            "q.npy: expected a 2-dimensional array (states x actions) or a 3-dimensional one (steps x states x actions), found shape [3]"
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
