//! Training sets: one row per transition, as CSV or JSON Lines.
//!
//! The columns, in this order, are `episode, t, state, action, reward,
//! next_state, percept, terminated, truncated, text` (see
//! [`carrot_core::Transition`]). States, actions and percepts are 0-based
//! integers; `percept` is empty (CSV) or `null` (JSONL) when the environment
//! has none; `terminated` and `truncated` are `true` or `false`; `text` is
//! the output text of the transition, possibly empty.
//!
//! ```text
//! episode,t,state,action,reward,next_state,percept,terminated,truncated,text
//! 0,0,0,3,-1,1,,false,false,
//! 0,1,1,1,10,8,,true,false,you made it
//! ```
//!
//! The same rows as JSON Lines, one object per line (unknown keys are
//! ignored; `percept` and `text` may be left out):
//!
//! ```text
//! {"episode":0,"t":0,"state":0,"action":3,"reward":-1.0,"next_state":1,"percept":null,"terminated":false,"truncated":false,"text":""}
//! ```
//!
//! Files are written atomically: rows go to a temporary file in the same
//! directory, which replaces the target only when [`TransitionWriter::finish`]
//! is called. A writer dropped without `finish` (a failed run) leaves nothing.

// FormatError is the crate's one error type; its size is the crate's choice.
#![allow(clippy::result_large_err)]

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use carrot_core::Transition;
use serde::{Deserialize, Serialize};

use crate::error::{quoted, ErrorKind, FormatError};

/// The column names, in order.
pub const COLUMNS: [&str; 10] =
    ["episode", "t", "state", "action", "reward", "next_state", "percept", "terminated", "truncated", "text"];

/// How a training set is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransitionFormat {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object per line.
    Jsonl,
}

impl TransitionFormat {
    /// The format for a file name: `.jsonl`, `.ndjson` and `.json` are JSON Lines, anything else CSV.
    pub fn from_path(path: &Path) -> TransitionFormat {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("jsonl" | "ndjson" | "json") => TransitionFormat::Jsonl,
            _ => TransitionFormat::Csv,
        }
    }
}

#[derive(Serialize)]
struct RowOut<'a> {
    episode: u64,
    t: u64,
    state: usize,
    action: usize,
    reward: f64,
    next_state: usize,
    percept: Option<usize>,
    terminated: bool,
    truncated: bool,
    text: &'a str,
}

#[derive(Deserialize)]
struct RowIn {
    episode: u64,
    t: u64,
    state: usize,
    action: usize,
    reward: f64,
    next_state: usize,
    #[serde(default)]
    percept: Option<usize>,
    terminated: bool,
    truncated: bool,
    #[serde(default)]
    text: String,
}

fn csv_field(out: &mut String, s: &str) {
    let needs_quotes = s.contains([',', '"', '\n', '\r']) || s.starts_with(' ') || s.ends_with(' ');
    if needs_quotes {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// One row as a CSV line (with its `\n`).
pub fn csv_row(t: &Transition) -> String {
    let percept = t.percept.map_or(String::new(), |p| p.to_string());
    let mut out = format!(
        "{},{},{},{},{},{},{},{},{},",
        t.episode, t.t, t.state, t.action, t.reward, t.next_state, percept, t.terminated, t.truncated
    );
    csv_field(&mut out, &t.text);
    out.push('\n');
    out
}

/// One row as a JSON line (with its `\n`).
pub fn jsonl_row(t: &Transition) -> String {
    let row = RowOut {
        episode: t.episode,
        t: t.t,
        state: t.state,
        action: t.action,
        reward: t.reward,
        next_state: t.next_state,
        percept: t.percept,
        terminated: t.terminated,
        truncated: t.truncated,
        text: &t.text,
    };
    let mut s = serde_json::to_string(&row).unwrap_or_default();
    s.push('\n');
    s
}

/// All rows as text (CSV with its header, or JSON Lines).
pub fn to_string(rows: &[Transition], format: TransitionFormat) -> String {
    let mut out = String::new();
    if format == TransitionFormat::Csv {
        out.push_str(&COLUMNS.join(","));
        out.push('\n');
    }
    for t in rows {
        out.push_str(&match format {
            TransitionFormat::Csv => csv_row(t),
            TransitionFormat::Jsonl => jsonl_row(t),
        });
    }
    out
}

/// Writes a training set row by row into a temporary file that becomes
/// `path` on [`finish`](TransitionWriter::finish). Dropped unfinished, it
/// removes the temporary file and leaves `path` as it was.
#[derive(Debug)]
pub struct TransitionWriter {
    out: BufWriter<crate::atomic::AtomicFile>,
    path: PathBuf,
    format: TransitionFormat,
    rows: u64,
}

impl TransitionWriter {
    /// Start writing `path` in `format` (the CSV header is written now).
    pub fn create(path: &Path, format: TransitionFormat) -> Result<TransitionWriter, FormatError> {
        let name = path.display().to_string();
        let tmp = crate::atomic::AtomicFile::create(path)?;
        let mut w = TransitionWriter { out: BufWriter::new(tmp), path: path.to_path_buf(), format, rows: 0 };
        if format == TransitionFormat::Csv {
            let header = format!("{}\n", COLUMNS.join(","));
            w.out.write_all(header.as_bytes()).map_err(|e| FormatError::io(&name, &e))?;
        }
        Ok(w)
    }

    /// Append one row.
    pub fn write(&mut self, t: &Transition) -> Result<(), FormatError> {
        let line = match self.format {
            TransitionFormat::Csv => csv_row(t),
            TransitionFormat::Jsonl => jsonl_row(t),
        };
        self.out.write_all(line.as_bytes()).map_err(|e| FormatError::io(&self.path.display().to_string(), &e))?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flush and put the file in place; returns the number of rows.
    pub fn finish(self) -> Result<u64, FormatError> {
        let name = self.path.display().to_string();
        let tmp = self.out.into_inner().map_err(|e| FormatError::io(&name, e.error()))?;
        tmp.commit()?;
        Ok(self.rows)
    }

    /// Flush and keep the rows written so far under the partial name of
    /// the destination ([`crate::atomic::partial_path`]), leaving the
    /// destination as it was; returns the file written and the number of rows.
    pub fn finish_partial(self) -> Result<(PathBuf, u64), FormatError> {
        let name = self.path.display().to_string();
        let tmp = self.out.into_inner().map_err(|e| FormatError::io(&name, e.error()))?;
        Ok((tmp.commit_partial()?, self.rows))
    }
}

/// Write `rows` to `path` atomically, in the format its extension names.
pub fn write_transitions(path: &Path, rows: &[Transition]) -> Result<(), FormatError> {
    let mut w = TransitionWriter::create(path, TransitionFormat::from_path(path))?;
    for t in rows {
        w.write(t)?;
    }
    w.finish().map(|_| ())
}

/// Read a training set; the format comes from the extension, or from the
/// content when the extension is neither (a first character `{` is JSON Lines).
pub fn read_transitions(path: &Path) -> Result<Vec<Transition>, FormatError> {
    let cap = crate::limits::MAX_FILE_BYTES;
    let (text, name) = crate::text::read_text(path, &cap, cap.value())?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let jsonl = match ext.as_deref() {
        Some("jsonl" | "ndjson" | "json") => true,
        Some("csv") => false,
        _ => text.trim_start().starts_with('{'),
    };
    if jsonl {
        parse_jsonl(&name, &text)
    } else {
        parse_csv(&name, &text)
    }
}

/// Parse JSON Lines; blank lines are skipped. `file` is used in errors.
pub fn parse_jsonl(file: &str, text: &str) -> Result<Vec<Transition>, FormatError> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let r: RowIn = serde_json::from_str(line).map_err(|e| {
            let msg = e.to_string();
            let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
            FormatError::syntax(file, i + 1, e.column().max(1), format!("expected a transition object: {msg}"))
        })?;
        if !r.reward.is_finite() {
            return Err(FormatError::invalid(file, i + 1, 1, "the reward must be a finite number"));
        }
        rows.push(Transition {
            episode: r.episode,
            t: r.t,
            state: r.state,
            action: r.action,
            reward: r.reward,
            next_state: r.next_state,
            percept: r.percept,
            terminated: r.terminated,
            truncated: r.truncated,
            text: r.text,
        });
    }
    Ok(rows)
}

/// Parse CSV with a header row naming the columns (in any order; extra
/// columns are ignored). `file` is used in errors.
pub fn parse_csv(file: &str, text: &str) -> Result<Vec<Transition>, FormatError> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).flexible(true).from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| csv_error(file, &e))?.clone();
    let mut index = [0usize; 10];
    for (k, name) in COLUMNS.iter().enumerate() {
        index[k] = header.iter().position(|h| h.trim() == *name).ok_or_else(|| {
            let found: Vec<&str> = header.iter().collect();
            FormatError::expected(file, 1, 1, &format!("a header with the column `{name}`"), &quoted(&found.join(",")))
        })?;
    }
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(file, &e)),
        }
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.len() == 1 && record.get(0).is_some_and(|f| f.trim().is_empty()) {
            continue;
        }
        if record.len() < header.len() {
            return Err(FormatError::expected(
                file,
                line,
                1,
                &format!("{} fields", header.len()),
                &format!("{}", record.len()),
            ));
        }
        // The column of a field, exact when no field before it is quoted.
        let column =
            |k: usize| 1 + (0..index[k]).map(|j| record.get(j).map_or(0, |f| f.chars().count()) + 1).sum::<usize>();
        let field = |k: usize| record.get(index[k]).unwrap_or("").trim();
        let uint = |k: usize| -> Result<u64, FormatError> {
            field(k).parse::<u64>().map_err(|_| {
                FormatError::expected(
                    file,
                    line,
                    column(k),
                    &format!("a non-negative integer ({})", COLUMNS[k]),
                    &quoted(field(k)),
                )
            })
        };
        let index_of = |k: usize| -> Result<usize, FormatError> {
            let v = uint(k)?;
            usize::try_from(v)
                .ok()
                .filter(|&v| v < u32::MAX as usize)
                .ok_or_else(|| FormatError::invalid(file, line, column(k), format!("{} {v} is too large", COLUMNS[k])))
        };
        let flag = |k: usize| -> Result<bool, FormatError> {
            match field(k) {
                "true" | "True" | "TRUE" | "1" => Ok(true),
                "false" | "False" | "FALSE" | "0" => Ok(false),
                other => Err(FormatError::expected(
                    file,
                    line,
                    column(k),
                    &format!("true or false ({})", COLUMNS[k]),
                    &quoted(other),
                )),
            }
        };
        let reward = field(4).parse::<f64>().ok().filter(|r| r.is_finite()).ok_or_else(|| {
            FormatError::expected(file, line, column(4), "a finite number (reward)", &quoted(field(4)))
        })?;
        let percept = if field(6).is_empty() { None } else { Some(index_of(6)?) };
        rows.push(Transition {
            episode: uint(0)?,
            t: uint(1)?,
            state: index_of(2)?,
            action: index_of(3)?,
            reward,
            next_state: index_of(5)?,
            percept,
            terminated: flag(7)?,
            truncated: flag(8)?,
            text: record.get(index[9]).unwrap_or("").to_string(),
        });
    }
    Ok(rows)
}

fn csv_error(file: &str, e: &csv::Error) -> FormatError {
    let line = e.position().map_or(1, |p| p.line() as usize);
    FormatError {
        kind: ErrorKind::Syntax,
        file: file.to_string(),
        line: Some(line),
        column: None,
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows() -> Vec<Transition> {
        vec![
            Transition {
                episode: 0,
                t: 0,
                state: 0,
                action: 3,
                reward: -1.0,
                next_state: 1,
                percept: None,
                terminated: false,
                truncated: false,
                text: String::new(),
            },
            Transition {
                episode: 0,
                t: 1,
                state: 1,
                action: 1,
                reward: 0.1,
                next_state: 2,
                percept: Some(3),
                terminated: true,
                truncated: false,
                text: String::from("Argh! \"Quit\", smiling"),
            },
        ]
    }

    #[test]
    fn csv_round_trips_and_looks_as_documented() {
        let text = to_string(&rows(), TransitionFormat::Csv);
        assert_eq!(
            text,
            "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n\
             0,0,0,3,-1,1,,false,false,\n\
             0,1,1,1,0.1,2,3,true,false,\"Argh! \"\"Quit\"\", smiling\"\n"
        );
        assert_eq!(parse_csv("t.csv", &text).unwrap(), rows());
    }

    #[test]
    fn jsonl_round_trips() {
        let text = to_string(&rows(), TransitionFormat::Jsonl);
        assert!(
            text.starts_with(r#"{"episode":0,"t":0,"state":0,"action":3,"reward":-1.0,"next_state":1,"percept":null,"#)
        );
        assert_eq!(parse_jsonl("t.jsonl", &text).unwrap(), rows());
    }

    #[test]
    fn csv_errors_name_file_line_column() {
        let text = "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n0,0,0,3,-1,1,,false,false,\n0,1,x,1,0,2,,true,false,\n";
        let e = parse_csv("log.csv", text).unwrap_err();
        assert_eq!(e.to_string(), "log.csv:3:5: expected a non-negative integer (state), found \"x\"");
        let text =
            "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n0,0,0,3,-1,1,,maybe,false,\n";
        let e = parse_csv("log.csv", text).unwrap_err();
        assert_eq!(e.to_string(), "log.csv:2:15: expected true or false (terminated), found \"maybe\"");
        let e = parse_csv("log.csv", "episode,t,state\n0,0,0\n").unwrap_err();
        assert_eq!(e.location(), "log.csv:1:1");
        assert!(e.message.contains("`action`"), "{e}");
        let text = "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n0,0,0\n";
        assert_eq!(parse_csv("log.csv", text).unwrap_err().to_string(), "log.csv:2:1: expected 10 fields, found 3");
    }

    #[test]
    fn jsonl_errors_name_file_line_column() {
        let text = "{\"episode\":0,\"t\":0,\"state\":0,\"action\":3,\"reward\":-1,\"next_state\":1,\"terminated\":false,\"truncated\":false}\n{\"episode\":0}\n";
        let e = parse_jsonl("log.jsonl", text).unwrap_err();
        assert_eq!(e.location(), "log.jsonl:2:13");
        assert!(e.message.contains("missing field `t`"), "{e}");
    }

    #[test]
    fn writer_is_atomic() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.csv");
        let mut w = TransitionWriter::create(&path, TransitionFormat::Csv).unwrap();
        w.write(&rows()[0]).unwrap();
        drop(w); // a failed run
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary file is left behind");
        write_transitions(&path, &rows()).unwrap();
        assert_eq!(read_transitions(&path).unwrap(), rows());
        let path = dir.path().join("log.jsonl");
        write_transitions(&path, &rows()).unwrap();
        assert_eq!(read_transitions(&path).unwrap(), rows());
    }
}
