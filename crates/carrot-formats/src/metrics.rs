//! Per-episode metrics and aggregated learning curves, as CSV or JSON Lines.
//!
//! A metrics file has one row per episode with the columns
//! `episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value,first_action`
//! (`greedy_value`, the exact value of the greedy policy from the start,
//! is empty, or `null` in JSON Lines, on the episodes where it was not
//! computed; `first_action`, the index of the episode's first action, is
//! the last column, so that readers of the older columns keep working, and
//! may be absent from a file). A curve file aggregates runs:
//! `env,config,episode,n,mean,ci95` (the mean return over `n` runs and the
//! half-width of its normal-approximation 95% confidence interval).
//! Numbers are written in Rust's shortest round-trip form, so the same run
//! gives the same bytes.

use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};

use crate::error::FormatError;
use crate::limits::{LimitError, MAX_METRICS_BYTES, MAX_METRICS_ROWS};
use crate::transitions::TransitionFormat;

/// One episode's metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeMetrics {
    /// The episode, from 0.
    pub episode: u64,
    /// Undiscounted return.
    pub return_: f64,
    /// Steps.
    pub length: u64,
    /// ε (or the exploration parameter) at the episode's end.
    pub epsilon: f64,
    /// α at the episode's last update.
    pub alpha: f64,
    /// Mean |TD error| of the episode's updates.
    pub mean_abs_td: f64,
    /// Ended in a terminal state.
    pub terminated: bool,
    /// Cut short by a time limit.
    pub truncated: bool,
    /// The exact value of the greedy policy after the episode, when computed.
    pub greedy_value: Option<f64>,
    /// The index of the episode's first action (Example 6.7's "left from A"), when recorded.
    pub first_action: Option<usize>,
}

impl From<&carrot_core::EpisodeStats> for EpisodeMetrics {
    /// An episode's statistics as the metrics file records them (no greedy value).
    fn from(s: &carrot_core::EpisodeStats) -> EpisodeMetrics {
        EpisodeMetrics {
            episode: s.episode,
            return_: s.return_,
            length: s.steps,
            epsilon: s.epsilon,
            alpha: s.alpha,
            mean_abs_td: s.mean_abs_td,
            terminated: s.terminated,
            truncated: s.truncated,
            greedy_value: None,
            first_action: None,
        }
    }
}

/// The metrics file's columns, in order.
pub const METRICS_COLUMNS: [&str; 10] = [
    "episode",
    "return",
    "length",
    "epsilon",
    "alpha",
    "mean_abs_td",
    "terminated",
    "truncated",
    "greedy_value",
    "first_action",
];

fn json_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else if x.is_nan() {
        "\"NaN\"".into()
    } else if x > 0.0 {
        "\"inf\"".into()
    } else {
        "\"-inf\"".into()
    }
}

fn csv_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else if x.is_nan() {
        "NaN".into()
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// One row of a metrics file, newline included.
pub fn metrics_row(m: &EpisodeMetrics, format: TransitionFormat) -> String {
    match format {
        TransitionFormat::Csv => format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            m.episode,
            csv_number(m.return_),
            m.length,
            csv_number(m.epsilon),
            csv_number(m.alpha),
            csv_number(m.mean_abs_td),
            m.terminated,
            m.truncated,
            m.greedy_value.map(csv_number).unwrap_or_default(),
            m.first_action.map(|a| a.to_string()).unwrap_or_default()
        ),
        TransitionFormat::Jsonl => format!(
            "{{\"episode\":{},\"return\":{},\"length\":{},\"epsilon\":{},\"alpha\":{},\"mean_abs_td\":{},\"terminated\":{},\"truncated\":{},\"greedy_value\":{},\"first_action\":{}}}\n",
            m.episode,
            json_number(m.return_),
            m.length,
            json_number(m.epsilon),
            json_number(m.alpha),
            json_number(m.mean_abs_td),
            m.terminated,
            m.truncated,
            m.greedy_value.map_or_else(|| "null".to_string(), json_number),
            m.first_action.map_or_else(|| "null".to_string(), |a| a.to_string())
        ),
    }
}

/// Writes a metrics file row by row into a temporary file that becomes
/// `path` on [`finish`](MetricsWriter::finish); dropped unfinished, it
/// leaves `path` as it was.
#[derive(Debug)]
pub struct MetricsWriter {
    out: std::io::BufWriter<crate::atomic::AtomicFile>,
    path: PathBuf,
    format: TransitionFormat,
}

impl MetricsWriter {
    /// Start writing `path`; the format follows the extension (`.jsonl`, `.ndjson`, `.json`: JSON Lines; else CSV).
    pub fn create(path: &Path) -> Result<MetricsWriter, FormatError> {
        let name = path.display().to_string();
        let format = TransitionFormat::from_path(path);
        let tmp = crate::atomic::AtomicFile::create(path)?;
        let mut w = MetricsWriter { out: std::io::BufWriter::new(tmp), path: path.to_path_buf(), format };
        if format == TransitionFormat::Csv {
            let header = format!("{}\n", METRICS_COLUMNS.join(","));
            w.out.write_all(header.as_bytes()).map_err(|e| FormatError::io(&name, &e))?;
        }
        Ok(w)
    }

    /// Append one episode.
    pub fn write(&mut self, m: &EpisodeMetrics) -> Result<(), FormatError> {
        self.out
            .write_all(metrics_row(m, self.format).as_bytes())
            .map_err(|e| FormatError::io(&self.path.display().to_string(), &e))
    }

    /// Flush, sync and put the file in place.
    pub fn finish(self) -> Result<(), FormatError> {
        let name = self.path.display().to_string();
        let tmp = self.out.into_inner().map_err(|e| FormatError::io(&name, e.error()))?;
        tmp.commit()?;
        Ok(())
    }

    /// Flush and keep the rows written so far under the partial name of
    /// the destination ([`crate::atomic::partial_path`]: `m.csv` ->
    /// `m.partial.csv`), leaving the destination as it was; returns the file written.
    pub fn finish_partial(self) -> Result<PathBuf, FormatError> {
        let name = self.path.display().to_string();
        let tmp = self.out.into_inner().map_err(|e| FormatError::io(&name, e.error()))?;
        tmp.commit_partial()
    }
}

/// One point of an aggregated learning curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// The environment.
    pub env: String,
    /// The configuration's label.
    pub config: String,
    /// The episode.
    pub episode: u64,
    /// Runs averaged.
    pub n: u64,
    /// Mean return.
    pub mean: f64,
    /// Half-width of the 95% confidence interval of the mean.
    pub ci95: f64,
}

/// The columns of a curve file.
pub const CURVE_COLUMNS: [&str; 6] = ["env", "config", "episode", "n", "mean", "ci95"];

/// Write curve points as CSV, atomically.
pub fn write_curves(path: &Path, points: &[CurvePoint]) -> Result<(), FormatError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let name = path.display().to_string();
    let io = |e: csv::Error| FormatError::io(&name, &std::io::Error::other(e.to_string()));
    w.write_record(CURVE_COLUMNS).map_err(io)?;
    for p in points {
        w.write_record([
            p.env.clone(),
            p.config.clone(),
            p.episode.to_string(),
            p.n.to_string(),
            csv_number(p.mean),
            csv_number(p.ci95),
        ])
        .map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| FormatError::io(&name, &std::io::Error::other(e.to_string())))?;
    crate::qtable_io::write_atomic(path, &bytes)
}

/// Write a table of rows under `header` as CSV, atomically (summaries, rankings).
pub fn write_table(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<(), FormatError> {
    let name = path.display().to_string();
    let io = |e: csv::Error| FormatError::io(&name, &std::io::Error::other(e.to_string()));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(io)?;
    for r in rows {
        w.write_record(r).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| FormatError::io(&name, &std::io::Error::other(e.to_string())))?;
    crate::qtable_io::write_atomic(path, &bytes)
}

/// What a metrics or curves file holds ([`read_metrics_file`]).
#[derive(Debug, Clone, PartialEq)]
pub enum MetricsFile {
    /// Per-episode metrics of one run ([`METRICS_COLUMNS`]).
    Run(Vec<EpisodeMetrics>),
    /// Points of aggregated curves ([`CURVE_COLUMNS`]), in file order.
    Curves(Vec<CurvePoint>),
}

/// The caps in force for one read of a metrics or curves file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricsLimits {
    /// [`crate::limits::MAX_METRICS_BYTES`].
    pub bytes: usize,
    /// [`crate::limits::MAX_METRICS_ROWS`].
    pub rows: usize,
}

impl Default for MetricsLimits {
    /// The defaults of the caps, whatever the environment says.
    fn default() -> MetricsLimits {
        MetricsLimits { bytes: MAX_METRICS_BYTES.default, rows: MAX_METRICS_ROWS.default }
    }
}

impl MetricsLimits {
    /// The defaults, overridden by `CARROT_MAX_METRICS_BYTES` and `CARROT_MAX_METRICS_ROWS` when set.
    pub fn from_env() -> MetricsLimits {
        MetricsLimits { bytes: MAX_METRICS_BYTES.value(), rows: MAX_METRICS_ROWS.value() }
    }
}

/// The encoding a metrics file's name gives: `.csv` is CSV; `.jsonl`,
/// `.ndjson` and `.json` are JSON Lines (what [`MetricsWriter`] writes for
/// them); any other name is an error.
pub fn metrics_format(path: &Path) -> Result<TransitionFormat, FormatError> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("csv") => Ok(TransitionFormat::Csv),
        Some("jsonl" | "ndjson" | "json") => Ok(TransitionFormat::Jsonl),
        _ => Err(FormatError::unsupported(
            &path.display().to_string(),
            "cannot tell the format of a metrics file from its name: name it .csv or .jsonl",
        )),
    }
}

/// Read the metrics or curves file at `path`, under the caps the
/// environment sets ([`MetricsLimits::from_env`]). The extension gives the
/// encoding ([`metrics_format`]); a CSV header with a `config` column makes
/// it a curves file.
///
/// A metrics file is CSV with the header of [`METRICS_COLUMNS`] (columns in
/// any order, `greedy_value` optional and empty when not computed, flags
/// `true`/`false` or `1`/`0`), or JSON Lines with the same keys
/// (`greedy_value` null or absent; a number may be written `"NaN"`, `"inf"`
/// or `"-inf"`, as [`metrics_row`] writes them). A curves file is CSV with the
/// header of [`CURVE_COLUMNS`] (`ci95` read only where `n > 1`, else 0).
/// Errors are at `file:line:column`.
pub fn read_metrics_file(path: &Path) -> Result<MetricsFile, FormatError> {
    read_metrics_file_with(path, &MetricsLimits::from_env())
}

/// [`read_metrics_file`] under the caps `limits`.
pub fn read_metrics_file_with(path: &Path, limits: &MetricsLimits) -> Result<MetricsFile, FormatError> {
    let name = path.display().to_string();
    let format = metrics_format(path)?;
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(&name, &e))?;
    read_metrics_from(file, &name, format, limits)
}

/// The episodes of the metrics file of one run at `path` ([`read_metrics_file`];
/// a curves file is an error).
pub fn read_metrics(path: &Path) -> Result<Vec<EpisodeMetrics>, FormatError> {
    match read_metrics_file(path)? {
        MetricsFile::Run(m) => Ok(m),
        MetricsFile::Curves(_) => Err(FormatError::whole_file(
            crate::error::ErrorKind::Invalid,
            &path.display().to_string(),
            "expected the metrics of one run, found an aggregated curves file",
        )),
    }
}

/// Read a metrics or curves file named `name` from `r` ([`read_metrics_file`]).
pub fn read_metrics_from<R: Read>(
    r: R,
    name: &str,
    format: TransitionFormat,
    limits: &MetricsLimits,
) -> Result<MetricsFile, FormatError> {
    let mut lim = Limited { inner: r, left: limits.bytes as u64, hit: false };
    // a leading UTF-8 byte-order mark (as Excel writes) is not part of the header
    let mut buf = std::io::BufReader::new(&mut lim);
    if std::io::BufRead::fill_buf(&mut buf).is_ok_and(|b| b.starts_with(b"\xef\xbb\xbf")) {
        std::io::BufRead::consume(&mut buf, 3);
    }
    let out = match format {
        TransitionFormat::Csv => read_csv(&mut buf, name, limits),
        TransitionFormat::Jsonl => read_jsonl(&mut buf, name, limits).map(MetricsFile::Run),
    };
    drop(buf);
    if lim.hit {
        let cap = MAX_METRICS_BYTES;
        let found = limits.bytes.saturating_add(1);
        let e = LimitError { name: cap.name, what: cap.what, limit: limits.bytes, found, var: cap.var };
        return Err(FormatError::limit(name, e));
    }
    out
}

/// A reader that fails once more than `left` bytes have been read.
struct Limited<R> {
    inner: R,
    left: u64,
    hit: bool,
}

impl<R: Read> Read for Limited<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n as u64 > self.left {
            self.hit = true;
            return Err(std::io::Error::other("byte cap reached"));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

fn check_rows(rows: usize, limits: &MetricsLimits, name: &str) -> Result<(), FormatError> {
    MAX_METRICS_ROWS.check_against(rows, limits.rows, name).map(drop)
}

fn csv_error(name: &str, e: &csv::Error) -> FormatError {
    match (e.kind(), e.position()) {
        (csv::ErrorKind::Io(io), _) => FormatError::io(name, io),
        (_, Some(p)) => FormatError::syntax(name, p.line() as usize, 1, format!("malformed CSV: {e}")),
        (_, None) => FormatError::whole_file(crate::error::ErrorKind::Syntax, name, format!("malformed CSV: {e}")),
    }
}

/// The 1-based column where field `i` of `rec` starts, as a CSV writer
/// writes the record (a field is quoted when it holds a comma, a quote or a
/// line break).
fn field_column(rec: &csv::StringRecord, i: usize) -> usize {
    1 + rec
        .iter()
        .take(i)
        .map(|f| {
            let quoted = f.contains([',', '"', '\n', '\r']);
            f.chars().count() + 1 + if quoted { 2 + f.matches('"').count() } else { 0 }
        })
        .sum::<usize>()
}

/// One CSV record being read: where it is, for errors.
struct Row<'a> {
    name: &'a str,
    rec: &'a csv::StringRecord,
    line: usize,
}

impl Row<'_> {
    fn text(&self, col: usize) -> &str {
        self.rec.get(col).unwrap_or("").trim()
    }

    fn bad(&self, col: usize, expected: &str) -> FormatError {
        let found = self.rec.get(col).unwrap_or("");
        FormatError::expected(self.name, self.line, field_column(self.rec, col), expected, &format!("'{found}'"))
    }

    fn parse<T: std::str::FromStr>(&self, col: usize, expected: &str) -> Result<T, FormatError> {
        self.text(col).parse().map_err(|_| self.bad(col, expected))
    }

    fn flag(&self, col: usize, column: &str) -> Result<bool, FormatError> {
        match self.text(col) {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(self.bad(col, &format!("true, false, 1 or 0 in column `{column}`"))),
        }
    }
}

fn read_csv<R: Read>(r: R, name: &str, limits: &MetricsLimits) -> Result<MetricsFile, FormatError> {
    let mut rdr = csv::ReaderBuilder::new().from_reader(r);
    let header: Vec<String> =
        rdr.headers().map_err(|e| csv_error(name, &e))?.iter().map(|h| h.trim().to_string()).collect();
    let missing = |column: &str| {
        FormatError::expected(
            name,
            1,
            1,
            &format!("a header with a `{column}` column"),
            &format!("'{}'", header.join(",")),
        )
    };
    let find = |column: &str| header.iter().position(|h| h == column);
    let mut rec = csv::StringRecord::new();
    let mut rows = 0usize;
    if find("config").is_some() {
        let cols: Vec<usize> =
            CURVE_COLUMNS.iter().map(|c| find(c).ok_or_else(|| missing(c))).collect::<Result<_, _>>()?;
        let mut points = Vec::new();
        while rdr.read_record(&mut rec).map_err(|e| csv_error(name, &e))? {
            rows += 1;
            check_rows(rows, limits, name)?;
            let row = Row { name, rec: &rec, line: rec.position().map_or(0, |p| p.line() as usize) };
            let n: u64 = row.parse(cols[3], "a whole number in column `n`")?;
            points.push(CurvePoint {
                env: row.text(cols[0]).to_string(),
                config: row.text(cols[1]).to_string(),
                episode: row.parse(cols[2], "a whole number in column `episode`")?,
                n,
                mean: row.parse(cols[4], "a number in column `mean`")?,
                ci95: if n > 1 { row.parse(cols[5], "a number in column `ci95`")? } else { 0.0 },
            });
        }
        return Ok(MetricsFile::Curves(points));
    }
    let mut cols = [0usize; 8];
    for (i, c) in METRICS_COLUMNS.iter().enumerate().take(8) {
        cols[i] = find(c).ok_or_else(|| missing(c))?;
    }
    let greedy = find("greedy_value");
    let first = find("first_action");
    let mut out = Vec::new();
    while rdr.read_record(&mut rec).map_err(|e| csv_error(name, &e))? {
        rows += 1;
        check_rows(rows, limits, name)?;
        let row = Row { name, rec: &rec, line: rec.position().map_or(0, |p| p.line() as usize) };
        out.push(EpisodeMetrics {
            episode: row.parse(cols[0], "a whole number in column `episode`")?,
            return_: row.parse(cols[1], "a number in column `return`")?,
            length: row.parse(cols[2], "a whole number in column `length`")?,
            epsilon: row.parse(cols[3], "a number in column `epsilon`")?,
            alpha: row.parse(cols[4], "a number in column `alpha`")?,
            mean_abs_td: row.parse(cols[5], "a number in column `mean_abs_td`")?,
            terminated: row.flag(cols[6], "terminated")?,
            truncated: row.flag(cols[7], "truncated")?,
            greedy_value: match greedy {
                Some(g) if !row.text(g).is_empty() => Some(row.parse(g, "a number in column `greedy_value`")?),
                _ => None,
            },
            first_action: match first {
                Some(f) if !row.text(f).is_empty() => Some(row.parse(f, "an action index in column `first_action`")?),
                _ => None,
            },
        });
    }
    Ok(MetricsFile::Run(out))
}

fn read_jsonl<R: Read>(r: R, name: &str, limits: &MetricsLimits) -> Result<Vec<EpisodeMetrics>, FormatError> {
    let mut out = Vec::new();
    let mut buf = std::io::BufReader::new(r);
    let mut line = Vec::new();
    let mut no = 0usize;
    loop {
        line.clear();
        if buf.read_until(b'\n', &mut line).map_err(|e| FormatError::io(name, &e))? == 0 {
            break;
        }
        no += 1;
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        check_rows(out.len() + 1, limits, name)?;
        let v: serde_json::Value = serde_json::from_slice(&line)
            .map_err(|e| FormatError::syntax(name, no, e.column().max(1), format!("malformed JSON: {e}")))?;
        out.push(json_metrics(&v, &String::from_utf8_lossy(&line), name, no)?);
    }
    Ok(out)
}

fn json_metrics(v: &serde_json::Value, text: &str, name: &str, line: usize) -> Result<EpisodeMetrics, FormatError> {
    use serde_json::Value;
    let bad = |key: &str, expected: &str| {
        let column = text.find(&format!("\"{key}\"")).map_or(1, |at| text[..at].chars().count() + 1);
        let found = v.get(key).map_or_else(|| "no such key".to_string(), |x| x.to_string());
        FormatError::expected(name, line, column, &format!("{expected} for `{key}`"), &found)
    };
    let number = |x: &Value| match x {
        Value::String(s) if matches!(s.as_str(), "NaN" | "inf" | "-inf") => s.parse().ok(),
        _ => x.as_f64(),
    };
    let num = |k: &str| v.get(k).and_then(number).ok_or_else(|| bad(k, "a number"));
    let whole = |k: &str| v.get(k).and_then(Value::as_u64).ok_or_else(|| bad(k, "a whole number"));
    let flag = |k: &str| match v.get(k) {
        Some(Value::Bool(b)) => Ok(*b),
        Some(Value::Number(n)) if n.as_u64() == Some(1) => Ok(true),
        Some(Value::Number(n)) if n.as_u64() == Some(0) => Ok(false),
        _ => Err(bad(k, "true, false, 1 or 0")),
    };
    Ok(EpisodeMetrics {
        episode: whole("episode")?,
        return_: num("return")?,
        length: whole("length")?,
        epsilon: num("epsilon")?,
        alpha: num("alpha")?,
        mean_abs_td: num("mean_abs_td")?,
        terminated: flag("terminated")?,
        truncated: flag("truncated")?,
        greedy_value: match v.get("greedy_value") {
            None | Some(Value::Null) => None,
            Some(x) => Some(number(x).ok_or_else(|| bad("greedy_value", "a number or null"))?),
        },
        first_action: match v.get("first_action") {
            None | Some(Value::Null) => None,
            Some(x) => Some(
                x.as_u64()
                    .and_then(|a| usize::try_from(a).ok())
                    .ok_or_else(|| bad("first_action", "an action index or null"))?,
            ),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_have_every_column_and_an_empty_greedy_value_when_not_computed() {
        let m = EpisodeMetrics {
            episode: 3,
            return_: -1.5,
            length: 4,
            epsilon: 0.5,
            alpha: 0.1,
            mean_abs_td: 0.25,
            terminated: true,
            truncated: false,
            greedy_value: None,
            first_action: None,
        };
        assert_eq!(metrics_row(&m, TransitionFormat::Csv), "3,-1.5,4,0.5,0.1,0.25,true,false,,\n");
        let with = EpisodeMetrics { greedy_value: Some(2.0), first_action: Some(1), ..m };
        assert_eq!(metrics_row(&with, TransitionFormat::Csv), "3,-1.5,4,0.5,0.1,0.25,true,false,2.0,1\n");
        let j = metrics_row(&with, TransitionFormat::Jsonl);
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!((v["greedy_value"].as_f64(), v["first_action"].as_u64()), (Some(2.0), Some(1)));
        assert!(j.ends_with(",\"first_action\":1}\n"), "the last key: {j}");
        assert_eq!(v.as_object().unwrap().len(), METRICS_COLUMNS.len());
    }

    #[test]
    fn a_byte_order_mark_before_the_header_is_ignored() {
        let m = EpisodeMetrics {
            episode: 0,
            return_: 1.0,
            length: 1,
            epsilon: 0.1,
            alpha: 0.1,
            mean_abs_td: 0.0,
            terminated: true,
            truncated: false,
            greedy_value: None,
            first_action: Some(2),
        };
        let csv = format!("\u{feff}{}\n{}", METRICS_COLUMNS.join(","), metrics_row(&m, TransitionFormat::Csv));
        let jsonl = format!("\u{feff}{}", metrics_row(&m, TransitionFormat::Jsonl));
        for (text, format) in [(csv, TransitionFormat::Csv), (jsonl, TransitionFormat::Jsonl)] {
            let back = read_metrics_from(text.as_bytes(), "m", format, &MetricsLimits::default()).unwrap();
            assert_eq!(back, MetricsFile::Run(vec![m]), "{format:?}");
        }
    }

    #[test]
    fn the_returns_of_a_metrics_file_read_back_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.csv");
        let mut w = MetricsWriter::create(&path).unwrap();
        let returns = [0.1 + 0.2, -1.0 / 3.0, f64::NEG_INFINITY];
        for (i, &r) in returns.iter().enumerate() {
            let m = EpisodeMetrics {
                episode: i as u64,
                return_: r,
                length: 1,
                epsilon: 0.5,
                alpha: 0.1,
                mean_abs_td: 0.0,
                terminated: true,
                truncated: false,
                greedy_value: None,
                first_action: Some(i),
            };
            w.write(&m).unwrap();
        }
        w.finish().unwrap();
        let read: Vec<f64> = read_metrics(&path).unwrap().iter().map(|m| m.return_).collect();
        assert_eq!(read, returns);
        let firsts: Vec<Option<usize>> = read_metrics(&path).unwrap().iter().map(|m| m.first_action).collect();
        assert_eq!(firsts, [Some(0), Some(1), Some(2)]);
        let header = METRICS_COLUMNS.join(",");
        std::fs::write(&path, format!("{header}\n0,x,1,0.5,0.1,0,true,false,\n")).unwrap();
        assert!(read_metrics(&path).unwrap_err().to_string().contains(":2:"));
    }

    const CSV: &str = "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value\n\
                       0,-3.5,4,1,0.5,0.25,true,false,\n\
                       1,1,2,0.9,0.5,0.125,1,0,0.75\n";

    fn read(text: &str, format: TransitionFormat, limits: &MetricsLimits) -> Result<MetricsFile, FormatError> {
        read_metrics_from(text.as_bytes(), "m", format, limits)
    }

    fn run(f: MetricsFile) -> Vec<EpisodeMetrics> {
        match f {
            MetricsFile::Run(v) => v,
            MetricsFile::Curves(_) => panic!("read as curves"),
        }
    }

    #[test]
    fn csv_metrics_read_with_empty_greedy_values_and_numeric_flags() {
        let m = run(read(CSV, TransitionFormat::Csv, &MetricsLimits::default()).unwrap());
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].return_, m[0].length, m[0].terminated, m[0].greedy_value), (-3.5, 4, true, None));
        assert_eq!((m[1].epsilon, m[1].truncated, m[1].greedy_value), (0.9, false, Some(0.75)));
        // a file written before the `first_action` column reads as it did
        assert!(m.iter().all(|r| r.first_action.is_none()));
    }

    #[test]
    fn jsonl_metrics_read_the_same_as_csv() {
        let j = "{\"episode\":0,\"return\":-3.5,\"length\":4,\"epsilon\":1,\"alpha\":0.5,\"mean_abs_td\":0.25,\"terminated\":true,\"truncated\":false,\"greedy_value\":null}\n\n\
                 {\"episode\":1,\"return\":1,\"length\":2,\"epsilon\":0.9,\"alpha\":0.5,\"mean_abs_td\":0.125,\"terminated\":1,\"truncated\":0,\"greedy_value\":0.75}\n";
        let a = run(read(j, TransitionFormat::Jsonl, &MetricsLimits::default()).unwrap());
        let b = run(read(CSV, TransitionFormat::Csv, &MetricsLimits::default()).unwrap());
        assert_eq!(a, b);
    }

    #[test]
    fn aggregated_curves_read_as_points_with_no_ci_where_one_run() {
        let csv = "env,config,episode,n,mean,ci95\nlake,a,0,3,1.0,0.5\nlake,\"b, c\",0,1,2.0,\n";
        let MetricsFile::Curves(c) = read(csv, TransitionFormat::Csv, &MetricsLimits::default()).unwrap() else {
            panic!("read as a run")
        };
        let a = CurvePoint { env: "lake".into(), config: "a".into(), episode: 0, n: 3, mean: 1.0, ci95: 0.5 };
        let b = CurvePoint { config: "b, c".into(), n: 1, mean: 2.0, ci95: 0.0, ..a.clone() };
        assert_eq!(c, vec![a, b]);
    }

    #[test]
    fn written_metrics_and_curves_read_back_the_same() {
        let m = run(read(CSV, TransitionFormat::Csv, &MetricsLimits::default()).unwrap());
        let odd = EpisodeMetrics { return_: f64::NEG_INFINITY, epsilon: f64::INFINITY, ..m[1] };
        for format in [TransitionFormat::Csv, TransitionFormat::Jsonl] {
            let mut text = if format == TransitionFormat::Csv {
                format!("{}\n", METRICS_COLUMNS.join(","))
            } else {
                String::new()
            };
            for x in m.iter().chain([&odd]) {
                text.push_str(&metrics_row(x, format));
            }
            let back = run(read(&text, format, &MetricsLimits::default()).unwrap());
            assert_eq!(back[..2], m[..], "{format:?}");
            assert_eq!(back[2], odd, "{format:?}");
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curves.csv");
        let points = vec![CurvePoint {
            env: "e".into(),
            config: "q, a=0.1".into(),
            episode: 2,
            n: 2,
            mean: 0.1 + 0.2,
            ci95: 1.0 / 3.0,
        }];
        write_curves(&path, &points).unwrap();
        assert_eq!(read_metrics_file(&path).unwrap(), MetricsFile::Curves(points));
    }

    #[test]
    fn a_bad_field_is_an_error_at_its_line_and_column() {
        let e = read(&CSV.replace("-3.5", "lots"), TransitionFormat::Csv, &MetricsLimits::default()).unwrap_err();
        assert_eq!((e.file.as_str(), e.line, e.column), ("m", Some(2), Some(3)), "{e}");
        assert!(e.message.contains("return") && e.message.contains("'lots'"), "{e}");
        let curves = "env,config,episode,n,mean,ci95\nlake,\"a, b\",0,x,1.0,0.5\n";
        let e = read(curves, TransitionFormat::Csv, &MetricsLimits::default()).unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(15)), "{e}");
        let j = "\n{\"episode\":0,\"return\":\"lots\"}\n";
        let e = read(j, TransitionFormat::Jsonl, &MetricsLimits::default()).unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(14)), "{e}");
        let e = read("{\"episode\":", TransitionFormat::Jsonl, &MetricsLimits::default()).unwrap_err();
        assert_eq!((e.kind.clone(), e.line), (crate::ErrorKind::Syntax, Some(1)), "{e}");
    }

    #[test]
    fn missing_columns_unknown_names_and_caps_are_typed_errors() {
        let e = read("episode,return\n0,1\n", TransitionFormat::Csv, &MetricsLimits::default()).unwrap_err();
        assert_eq!(e.line, Some(1), "{e}");
        assert!(e.message.contains("`length`"), "{e}");
        let rows = MetricsLimits { rows: 1, ..MetricsLimits::default() };
        let e = read(CSV, TransitionFormat::Csv, &rows).unwrap_err();
        assert!(matches!(&e.kind, crate::ErrorKind::Limit(l) if l.name == "MAX_METRICS_ROWS"), "{e}");
        let bytes = MetricsLimits { bytes: 20, ..MetricsLimits::default() };
        let e = read(CSV, TransitionFormat::Csv, &bytes).unwrap_err();
        assert!(matches!(&e.kind, crate::ErrorKind::Limit(l) if l.name == "MAX_METRICS_BYTES"), "{e}");
        let e = metrics_format(Path::new("m.txt")).unwrap_err();
        assert_eq!(e.kind, crate::ErrorKind::Unsupported, "{e}");
    }
}
