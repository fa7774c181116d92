//! Readers for the files that curves are drawn from.
//!
//! * A **metrics file**, one row per episode of one run: CSV with the header
//!   `episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value`
//!   (columns in any order; `greedy_value` empty when not computed), or JSON
//!   lines with the same keys (`greedy_value` null or absent). Flags are
//!   `true`/`false` or `1`/`0`.
//! * An **aggregated curves file**, CSV with the header
//!   `env,config,episode,n,mean,ci95`: one curve per (env, config), with a
//!   band of `mean ± ci95` where `n > 1`.
//!
//! Reading is bounded by [`ReadLimits`]: at most
//! [`MAX_METRICS_BYTES`] bytes and [`MAX_METRICS_ROWS`] rows by default.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::data::{Band, Curve, EpisodeMetrics};
use crate::error::ReadError;

/// Default cap on the bytes read from one file: 1 GiB.
pub const MAX_METRICS_BYTES: u64 = 1 << 30;
/// Default cap on the rows read from one file: 10 million.
pub const MAX_METRICS_ROWS: u64 = 10_000_000;

/// How much a reader accepts; raise the fields to read larger files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Bytes read from one file ([`MAX_METRICS_BYTES`]).
    pub max_bytes: u64,
    /// Rows read from one file ([`MAX_METRICS_ROWS`]).
    pub max_rows: u64,
}

impl Default for ReadLimits {
    fn default() -> ReadLimits {
        ReadLimits { max_bytes: MAX_METRICS_BYTES, max_rows: MAX_METRICS_ROWS }
    }
}

/// The encoding of a metrics file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Comma-separated values with a header.
    Csv,
    /// One JSON object a line.
    Jsonl,
}

impl Encoding {
    /// The encoding named by a path's extension (`.csv`, `.jsonl` or `.ndjson`).
    pub fn of_path(path: &Path) -> Result<Encoding, ReadError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("csv") => Ok(Encoding::Csv),
            Some("jsonl" | "ndjson") => Ok(Encoding::Jsonl),
            _ => Err(ReadError::UnknownFormat(path.display().to_string())),
        }
    }
}

/// What a file held.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricsFile {
    /// Per-episode metrics of one run.
    Run(Vec<EpisodeMetrics>),
    /// Aggregated curves, one per (env, config).
    Curves(Vec<Curve>),
}

/// The metrics file's columns, in order (carrot-formats' definition).
pub use carrot_formats::metrics::METRICS_COLUMNS;
/// The header columns of an aggregated curves file.
pub const CURVE_COLUMNS: [&str; 6] = ["env", "config", "episode", "n", "mean", "ci95"];

/// A reader that fails once more than `max` bytes have been read.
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
            return Err(std::io::Error::other("byte limit reached"));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

/// Read the file at `path`: its extension gives the encoding, its CSV header
/// tells a metrics file from an aggregated curves file.
pub fn read_path(path: &Path, limits: &ReadLimits) -> Result<MetricsFile, ReadError> {
    let encoding = Encoding::of_path(path)?;
    read(std::fs::File::open(path)?, encoding, limits)
}

/// Read a metrics file or an aggregated curves file from `r`.
pub fn read<R: Read>(r: R, encoding: Encoding, limits: &ReadLimits) -> Result<MetricsFile, ReadError> {
    let mut lim = Limited { inner: r, left: limits.max_bytes, hit: false };
    let out = match encoding {
        Encoding::Csv => read_csv(&mut lim, limits),
        Encoding::Jsonl => read_jsonl(&mut lim, limits).map(MetricsFile::Run),
    };
    if lim.hit {
        return Err(ReadError::OverLimit { what: "bytes", max: limits.max_bytes, setting: "ReadLimits::max_bytes" });
    }
    out
}

fn over_rows(limits: &ReadLimits) -> ReadError {
    ReadError::OverLimit { what: "rows", max: limits.max_rows, setting: "ReadLimits::max_rows" }
}

fn field<T: std::str::FromStr>(
    text: &str,
    line: u64,
    column: &'static str,
    expected: &'static str,
) -> Result<T, ReadError> {
    text.trim().parse().map_err(|_| ReadError::Field { line, column, value: text.to_string(), expected })
}

fn flag(text: &str, line: u64, column: &'static str) -> Result<bool, ReadError> {
    match text.trim() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(ReadError::Field { line, column, value: text.to_string(), expected: "true, false, 1 or 0" }),
    }
}

fn read_csv<R: Read>(r: R, limits: &ReadLimits) -> Result<MetricsFile, ReadError> {
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(r);
    let header = rdr.headers()?.clone();
    let find = |name: &'static str| header.iter().position(|h| h == name).ok_or(ReadError::MissingColumn(name));
    if header.iter().any(|h| h == "config") {
        let cols: Vec<usize> = CURVE_COLUMNS.iter().map(|c| find(c)).collect::<Result<_, _>>()?;
        return read_curve_rows(rdr, &cols, limits).map(MetricsFile::Curves);
    }
    let cols: Vec<Option<usize>> = METRICS_COLUMNS.iter().map(|c| find(c).ok()).collect();
    for (i, c) in cols.iter().enumerate().take(8) {
        if c.is_none() {
            return Err(ReadError::MissingColumn(METRICS_COLUMNS[i]));
        }
    }
    let mut out = Vec::new();
    let mut rec = csv::StringRecord::new();
    while rdr.read_record(&mut rec)? {
        if out.len() as u64 >= limits.max_rows {
            return Err(over_rows(limits));
        }
        let line = rec.position().map_or(0, |p| p.line());
        let get = |i: usize| cols[i].and_then(|c| rec.get(c)).unwrap_or("");
        let greedy = get(8);
        out.push(EpisodeMetrics {
            episode: field(get(0), line, "episode", "a whole number")?,
            return_: field(get(1), line, "return", "a number")?,
            length: field(get(2), line, "length", "a whole number")?,
            epsilon: field(get(3), line, "epsilon", "a number")?,
            alpha: field(get(4), line, "alpha", "a number")?,
            mean_abs_td: field(get(5), line, "mean_abs_td", "a number")?,
            terminated: flag(get(6), line, "terminated")?,
            truncated: flag(get(7), line, "truncated")?,
            greedy_value: if greedy.is_empty() { None } else { Some(field(greedy, line, "greedy_value", "a number")?) },
        });
    }
    Ok(MetricsFile::Run(out))
}

fn read_curve_rows<R: Read>(
    mut rdr: csv::Reader<R>,
    cols: &[usize],
    limits: &ReadLimits,
) -> Result<Vec<Curve>, ReadError> {
    // (env, config, curve, every point has n > 1)
    let mut groups: Vec<(String, String, Curve, Band)> = Vec::new();
    let mut rec = csv::StringRecord::new();
    let mut rows = 0u64;
    while rdr.read_record(&mut rec)? {
        rows += 1;
        if rows > limits.max_rows {
            return Err(over_rows(limits));
        }
        let line = rec.position().map_or(0, |p| p.line());
        let get = |i: usize| rec.get(cols[i]).unwrap_or("");
        let (env, config) = (get(0), get(1));
        let episode: u64 = field(get(2), line, "episode", "a whole number")?;
        let n: u64 = field(get(3), line, "n", "a whole number")?;
        let mean: f64 = field(get(4), line, "mean", "a number")?;
        let ci: f64 = if n > 1 { field(get(5), line, "ci95", "a number")? } else { 0.0 };
        let k = match groups.iter().position(|g| g.0 == env && g.1 == config) {
            Some(k) => k,
            None => {
                let empty = Curve { label: String::new(), episodes: vec![], mean: vec![], band: None };
                groups.push((env.to_string(), config.to_string(), empty, Band { lo: vec![], hi: vec![] }));
                groups.len() - 1
            }
        };
        let g = &mut groups[k];
        g.2.episodes.push(episode);
        g.2.mean.push(mean);
        g.3.lo.push(mean - ci);
        g.3.hi.push(mean + ci);
        if n > 1 {
            g.2.band = Some(Band { lo: vec![], hi: vec![] });
        }
    }
    let several_envs = groups.iter().any(|g| g.0 != groups[0].0);
    Ok(groups
        .into_iter()
        .map(|(env, config, mut c, band)| {
            c.label = if several_envs { format!("{env} · {config}") } else { config };
            if c.band.is_some() {
                c.band = Some(band);
            }
            c
        })
        .collect())
}

fn read_jsonl<R: Read>(r: R, limits: &ReadLimits) -> Result<Vec<EpisodeMetrics>, ReadError> {
    let mut out = Vec::new();
    let mut buf = BufReader::new(r);
    let mut line = Vec::new();
    let mut no = 0u64;
    loop {
        line.clear();
        if buf.read_until(b'\n', &mut line)? == 0 {
            break;
        }
        no += 1;
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        if out.len() as u64 >= limits.max_rows {
            return Err(over_rows(limits));
        }
        let v: serde_json::Value =
            serde_json::from_slice(&line).map_err(|source| ReadError::Json { line: no, source })?;
        out.push(json_metrics(&v, no)?);
    }
    Ok(out)
}

fn json_metrics(v: &serde_json::Value, line: u64) -> Result<EpisodeMetrics, ReadError> {
    use serde_json::Value;
    let bad = |column: &'static str, expected: &'static str| ReadError::Field {
        line,
        column,
        value: v.get(column).map_or_else(|| "(missing)".to_string(), |x| x.to_string()),
        expected,
    };
    let num = |c: &'static str| v.get(c).and_then(Value::as_f64).ok_or_else(|| bad(c, "a number"));
    let whole = |c: &'static str| v.get(c).and_then(Value::as_u64).ok_or_else(|| bad(c, "a whole number"));
    let flag = |c: &'static str| match v.get(c) {
        Some(Value::Bool(b)) => Ok(*b),
        Some(Value::Number(n)) if n.as_u64() == Some(1) => Ok(true),
        Some(Value::Number(n)) if n.as_u64() == Some(0) => Ok(false),
        _ => Err(bad(c, "true, false, 1 or 0")),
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
            Some(x) => Some(x.as_f64().ok_or_else(|| bad("greedy_value", "a number or null"))?),
        },
    })
}

/// Write `metrics` as a metrics file in `encoding`: the header (CSV) and
/// one row or JSON object per episode, with the keys of
/// [`METRICS_COLUMNS`] (`greedy_value` empty or null when not computed).
/// What [`read`] reads back.
pub fn write_metrics<W: std::io::Write>(
    mut w: W,
    metrics: &[EpisodeMetrics],
    encoding: Encoding,
) -> std::io::Result<()> {
    use carrot_formats::transitions::TransitionFormat;
    let format = match encoding {
        Encoding::Csv => TransitionFormat::Csv,
        Encoding::Jsonl => TransitionFormat::Jsonl,
    };
    if encoding == Encoding::Csv {
        writeln!(w, "{}", METRICS_COLUMNS.join(","))?;
    }
    for m in metrics {
        w.write_all(carrot_formats::metrics::metrics_row(m, format).as_bytes())?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value\n\
                       0,-3.5,4,1,0.5,0.25,true,false,\n\
                       1,1,2,0.9,0.5,0.125,1,0,0.75\n";

    fn run(f: MetricsFile) -> Vec<EpisodeMetrics> {
        match f {
            MetricsFile::Run(v) => v,
            MetricsFile::Curves(_) => panic!("read as curves"),
        }
    }

    #[test]
    fn csv_metrics_read_with_empty_greedy_values_and_numeric_flags() {
        let m = run(read(CSV.as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap());
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].return_, m[0].length, m[0].terminated, m[0].greedy_value), (-3.5, 4, true, None));
        assert_eq!((m[1].epsilon, m[1].truncated, m[1].greedy_value), (0.9, false, Some(0.75)));
    }

    #[test]
    fn jsonl_metrics_read_the_same_as_csv() {
        let j = "{\"episode\":0,\"return\":-3.5,\"length\":4,\"epsilon\":1,\"alpha\":0.5,\"mean_abs_td\":0.25,\"terminated\":true,\"truncated\":false,\"greedy_value\":null}\n\n\
                 {\"episode\":1,\"return\":1,\"length\":2,\"epsilon\":0.9,\"alpha\":0.5,\"mean_abs_td\":0.125,\"terminated\":1,\"truncated\":0,\"greedy_value\":0.75}\n";
        let a = run(read(j.as_bytes(), Encoding::Jsonl, &ReadLimits::default()).unwrap());
        let b = run(read(CSV.as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap());
        assert_eq!(a, b);
    }

    #[test]
    fn aggregated_curves_group_by_config_with_a_ci_band() {
        let csv = "env,config,episode,n,mean,ci95\nlake,a,0,3,1.0,0.5\nlake,b,0,1,2.0,\nlake,a,1,3,2.0,0.25\n";
        let MetricsFile::Curves(c) = read(csv.as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap() else {
            panic!("read as a run")
        };
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].label.as_str(), &c[0].episodes[..], &c[0].mean[..]), ("a", &[0, 1][..], &[1.0, 2.0][..]));
        assert_eq!(c[0].band.as_ref().unwrap().hi, vec![1.5, 2.25]);
        assert_eq!((c[1].label.as_str(), c[1].band.is_none()), ("b", true));
    }

    #[test]
    fn written_metrics_read_back_the_same_in_both_encodings() {
        let m = run(read(CSV.as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap());
        for enc in [Encoding::Csv, Encoding::Jsonl] {
            let mut buf = Vec::new();
            write_metrics(&mut buf, &m, enc).unwrap();
            assert_eq!(run(read(&buf[..], enc, &ReadLimits::default()).unwrap()), m, "{enc:?}");
        }
    }

    #[test]
    fn bad_fields_missing_columns_and_limits_are_typed_errors() {
        let bad = CSV.replace("-3.5", "lots");
        let e = read(bad.as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap_err();
        assert!(matches!(e, ReadError::Field { line: 2, column: "return", .. }), "{e}");
        let e = read("episode,return\n0,1\n".as_bytes(), Encoding::Csv, &ReadLimits::default()).unwrap_err();
        assert!(matches!(e, ReadError::MissingColumn("length")), "{e}");
        let rows = ReadLimits { max_rows: 1, ..ReadLimits::default() };
        let e = read(CSV.as_bytes(), Encoding::Csv, &rows).unwrap_err();
        assert!(matches!(e, ReadError::OverLimit { what: "rows", .. }), "{e}");
        let bytes = ReadLimits { max_bytes: 20, ..ReadLimits::default() };
        let e = read(CSV.as_bytes(), Encoding::Csv, &bytes).unwrap_err();
        assert!(matches!(e, ReadError::OverLimit { what: "bytes", .. }), "{e}");
        let e = Encoding::of_path(Path::new("m.txt")).unwrap_err();
        assert!(matches!(e, ReadError::UnknownFormat(_)), "{e}");
    }
}
