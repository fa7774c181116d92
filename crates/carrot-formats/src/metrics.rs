//! Per-episode metrics and aggregated learning curves, as CSV or JSON Lines.
//!
//! A metrics file has one row per episode with the columns
//! `episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value`
//! (`greedy_value`, the exact value of the greedy policy from the start,
//! is empty, or `null` in JSON Lines, on the episodes where it was not
//! computed). A curve file aggregates runs:
//! `env,config,episode,n,mean,ci95` (the mean return over `n` runs and the
//! half-width of its normal-approximation 95% confidence interval).
//! Numbers are written in Rust's shortest round-trip form, so the same run
//! gives the same bytes.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::FormatError;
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
        }
    }
}

/// The metrics file's columns, in order.
pub const METRICS_COLUMNS: [&str; 9] =
    ["episode", "return", "length", "epsilon", "alpha", "mean_abs_td", "terminated", "truncated", "greedy_value"];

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
            "{},{},{},{},{},{},{},{},{}\n",
            m.episode,
            csv_number(m.return_),
            m.length,
            csv_number(m.epsilon),
            csv_number(m.alpha),
            csv_number(m.mean_abs_td),
            m.terminated,
            m.truncated,
            m.greedy_value.map(csv_number).unwrap_or_default()
        ),
        TransitionFormat::Jsonl => format!(
            "{{\"episode\":{},\"return\":{},\"length\":{},\"epsilon\":{},\"alpha\":{},\"mean_abs_td\":{},\"terminated\":{},\"truncated\":{},\"greedy_value\":{}}}\n",
            m.episode,
            json_number(m.return_),
            m.length,
            json_number(m.epsilon),
            json_number(m.alpha),
            json_number(m.mean_abs_td),
            m.terminated,
            m.truncated,
            m.greedy_value.map_or_else(|| "null".to_string(), json_number)
        ),
    }
}

/// Writes a metrics file row by row into a temporary file that becomes
/// `path` on [`finish`](MetricsWriter::finish); dropped unfinished, it
/// leaves `path` as it was.
#[derive(Debug)]
pub struct MetricsWriter {
    out: std::io::BufWriter<tempfile::NamedTempFile>,
    path: PathBuf,
    format: TransitionFormat,
}

impl MetricsWriter {
    /// Start writing `path`; the format follows the extension (`.jsonl`, `.ndjson`, `.json`: JSON Lines; else CSV).
    pub fn create(path: &Path) -> Result<MetricsWriter, FormatError> {
        let name = path.display().to_string();
        let format = TransitionFormat::from_path(path);
        let tmp = crate::qtable_io::temp_beside(path).map_err(|e| FormatError::io(&name, &e))?;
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
        tmp.as_file().sync_all().map_err(|e| FormatError::io(&name, &e))?;
        tmp.persist(&self.path).map_err(|e| FormatError::io(&name, &e.error))?;
        Ok(())
    }
}

/// The `return` column of a CSV metrics file (as [`MetricsWriter`] writes
/// it), one value per episode in order. Rows are bounded by the file's
/// length; a row whose return is not a number is an error at its line.
pub fn read_returns(path: &Path) -> Result<Vec<f64>, FormatError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(&name, &e))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    let column = header.split(',').position(|c| c == "return").ok_or_else(|| {
        FormatError::expected(&name, 1, 1, "a metrics header with a `return` column", &format!("'{header}'"))
    })?;
    lines
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(i, l)| {
            let field = l.split(',').nth(column).unwrap_or_default();
            field.parse::<f64>().map_err(|_| FormatError::expected(&name, i + 2, 1, "a return", &format!("'{field}'")))
        })
        .collect()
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
        };
        assert_eq!(metrics_row(&m, TransitionFormat::Csv), "3,-1.5,4,0.5,0.1,0.25,true,false,\n");
        let j = metrics_row(&EpisodeMetrics { greedy_value: Some(2.0), ..m }, TransitionFormat::Jsonl);
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["greedy_value"], 2.0);
        assert_eq!(v.as_object().unwrap().len(), METRICS_COLUMNS.len());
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
            };
            w.write(&m).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(read_returns(&path).unwrap(), returns);
        std::fs::write(&path, "episode,return\n0,x\n").unwrap();
        assert!(read_returns(&path).unwrap_err().to_string().contains(":2:"));
    }
}
