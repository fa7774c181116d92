//! The files curves are drawn from, as carrot-plot's data.
//!
//! Parsing is carrot-formats': [`carrot_formats::metrics::read_metrics_file`]
//! reads a **metrics file** (one row per episode of one run, CSV or JSON
//! Lines with the columns of [`METRICS_COLUMNS`]) or an **aggregated curves
//! file** (CSV with the header `env,config,episode,n,mean,ci95`), with its
//! errors at `file:line:column` and its caps
//! ([`carrot_formats::limits::MAX_METRICS_BYTES`],
//! [`carrot_formats::limits::MAX_METRICS_ROWS`]). This module groups a curves
//! file's points into [`Curve`]s: one per (env, config), with a band of
//! `mean ± ci95` where `n > 1`.

use std::path::Path;

use carrot_formats::metrics::CurvePoint;
use carrot_formats::transitions::TransitionFormat;
use carrot_formats::FormatError;

use crate::data::{Band, Curve, EpisodeMetrics};

/// What a file held.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricsFile {
    /// Per-episode metrics of one run.
    Run(Vec<EpisodeMetrics>),
    /// Aggregated curves, one per (env, config).
    Curves(Vec<Curve>),
}

impl From<carrot_formats::metrics::MetricsFile> for MetricsFile {
    fn from(f: carrot_formats::metrics::MetricsFile) -> MetricsFile {
        match f {
            carrot_formats::metrics::MetricsFile::Run(m) => MetricsFile::Run(m),
            carrot_formats::metrics::MetricsFile::Curves(points) => MetricsFile::Curves(curves_of(&points)),
        }
    }
}

/// The metrics file's columns, in order (carrot-formats' definition).
pub use carrot_formats::metrics::{CURVE_COLUMNS, METRICS_COLUMNS};

/// Read the metrics or curves file at `path`
/// ([`carrot_formats::metrics::read_metrics_file`]).
pub fn read_path(path: &Path) -> Result<MetricsFile, FormatError> {
    carrot_formats::metrics::read_metrics_file(path).map(MetricsFile::from)
}

/// The curves of a curves file's points, in the order each (env, config)
/// first appears: labelled by the config, or `env · config` when there are
/// several environments, with a band of `mean ± ci95` when some point has
/// `n > 1`.
pub fn curves_of(points: &[CurvePoint]) -> Vec<Curve> {
    // (env, config, curve, band)
    let mut groups: Vec<(&str, &str, Curve, Band)> = Vec::new();
    for p in points {
        let k = match groups.iter().position(|g| g.0 == p.env && g.1 == p.config) {
            Some(k) => k,
            None => {
                let empty = Curve { label: String::new(), episodes: vec![], mean: vec![], band: None };
                groups.push((&p.env, &p.config, empty, Band { lo: vec![], hi: vec![] }));
                groups.len() - 1
            }
        };
        let g = &mut groups[k];
        let ci = if p.n > 1 { p.ci95 } else { 0.0 };
        g.2.episodes.push(p.episode);
        g.2.mean.push(p.mean);
        g.3.lo.push(p.mean - ci);
        g.3.hi.push(p.mean + ci);
        if p.n > 1 {
            g.2.band = Some(Band { lo: vec![], hi: vec![] });
        }
    }
    let several_envs = groups.iter().any(|g| g.0 != groups[0].0);
    groups
        .into_iter()
        .map(|(env, config, mut c, band)| {
            c.label = if several_envs { format!("{env} · {config}") } else { config.to_string() };
            if c.band.is_some() {
                c.band = Some(band);
            }
            c
        })
        .collect()
}

/// Write `metrics` as a metrics file in `format`: the header (CSV) and
/// one row or JSON object per episode, with the keys of
/// [`METRICS_COLUMNS`] (`greedy_value` empty or null when not computed).
/// What [`read_path`] reads back.
pub fn write_metrics<W: std::io::Write>(
    mut w: W,
    metrics: &[EpisodeMetrics],
    format: TransitionFormat,
) -> std::io::Result<()> {
    if format == TransitionFormat::Csv {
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

    fn point(env: &str, config: &str, episode: u64, n: u64, mean: f64, ci95: f64) -> CurvePoint {
        CurvePoint { env: env.into(), config: config.into(), episode, n, mean, ci95 }
    }

    #[test]
    fn aggregated_curves_group_by_config_with_a_ci_band() {
        let points = [
            point("lake", "a", 0, 3, 1.0, 0.5),
            point("lake", "b", 0, 1, 2.0, 0.0),
            point("lake", "a", 1, 3, 2.0, 0.25),
        ];
        let c = curves_of(&points);
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].label.as_str(), &c[0].episodes[..], &c[0].mean[..]), ("a", &[0, 1][..], &[1.0, 2.0][..]));
        assert_eq!(c[0].band.as_ref().unwrap().hi, vec![1.5, 2.25]);
        assert_eq!((c[1].label.as_str(), c[1].band.is_none()), ("b", true));
    }

    #[test]
    fn curves_of_several_environments_are_labelled_with_the_environment() {
        let c = curves_of(&[point("lake", "a", 0, 1, 1.0, 0.0), point("cliff", "a", 0, 1, 2.0, 0.0)]);
        let labels: Vec<&str> = c.iter().map(|c| c.label.as_str()).collect();
        assert_eq!(labels, ["lake · a", "cliff · a"]);
    }

    #[test]
    fn written_metrics_read_back_the_same_in_both_encodings() {
        let dir = tempfile::tempdir().unwrap();
        let m = vec![EpisodeMetrics {
            episode: 0,
            return_: -3.5,
            length: 4,
            epsilon: 1.0,
            alpha: 0.5,
            mean_abs_td: 0.25,
            terminated: true,
            truncated: false,
            greedy_value: Some(0.75),
            first_action: None,
        }];
        for (format, name) in [(TransitionFormat::Csv, "m.csv"), (TransitionFormat::Jsonl, "m.jsonl")] {
            let path = dir.path().join(name);
            write_metrics(std::fs::File::create(&path).unwrap(), &m, format).unwrap();
            assert_eq!(read_path(&path).unwrap(), MetricsFile::Run(m.clone()), "{format:?}");
        }
    }
}
