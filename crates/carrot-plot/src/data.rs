//! The plain data that pictures are drawn from: per-episode metrics,
//! curves with an optional band, and the statistics that make them
//! (rolling means, mean ± 95% CI across seeds).

/// One episode of a run, as the metrics file records it (the one
/// definition, in carrot-formats, which writes the file).
pub use carrot_formats::metrics::EpisodeMetrics;

/// A quantity of [`EpisodeMetrics`] that can be plotted against episodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// The undiscounted return.
    Return,
    /// The episode length.
    Length,
    /// ε.
    Epsilon,
    /// α.
    Alpha,
    /// Mean |TD error|.
    MeanAbsTd,
    /// The exact value of the greedy policy.
    GreedyValue,
}

/// One row per [`Field`]: its name (the metrics file's column) and the axis
/// label with units.
const FIELDS: [(Field, &str, &str); 6] = [
    (Field::Return, "return", "return per episode (sum of rewards)"),
    (Field::Length, "length", "episode length (steps)"),
    (Field::Epsilon, "epsilon", "ε (probability of a random action)"),
    (Field::Alpha, "alpha", "α (step size)"),
    (Field::MeanAbsTd, "mean_abs_td", "mean |TD error| (reward units)"),
    (Field::GreedyValue, "greedy_value", "value of the greedy policy (expected return)"),
];

impl Field {
    fn row(self) -> &'static (Field, &'static str, &'static str) {
        // FIELDS lists every variant.
        FIELDS.iter().find(|r| r.0 == self).unwrap_or(&FIELDS[0])
    }
    /// The column name in metrics files.
    pub fn name(self) -> &'static str {
        self.row().1
    }
    /// The axis label, with units.
    pub fn axis_label(self) -> &'static str {
        self.row().2
    }
    /// The field named `name` (a metrics column).
    pub fn from_name(name: &str) -> Option<Field> {
        FIELDS.iter().find(|r| r.1 == name).map(|r| r.0)
    }
    /// Every field's name.
    pub fn names() -> impl Iterator<Item = &'static str> {
        FIELDS.iter().map(|r| r.1)
    }
    /// This field of `m` (`None` for a greedy value that was not computed).
    pub fn of(self, m: &EpisodeMetrics) -> Option<f64> {
        match self {
            Field::Return => Some(m.return_),
            Field::Length => Some(m.length as f64),
            Field::Epsilon => Some(m.epsilon),
            Field::Alpha => Some(m.alpha),
            Field::MeanAbsTd => Some(m.mean_abs_td),
            Field::GreedyValue => m.greedy_value,
        }
    }
}

/// The lower and upper edges of a band around a curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower edge, one value per point.
    pub lo: Vec<f64>,
    /// Upper edge, one value per point.
    pub hi: Vec<f64>,
}

/// A labelled line, y against episode, with an optional band.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The legend entry.
    pub label: String,
    /// Episode numbers (x).
    pub episodes: Vec<u64>,
    /// Values (y), one per episode.
    pub mean: Vec<f64>,
    /// A band, such as mean ± 95% CI across seeds.
    pub band: Option<Band>,
}

/// `1.96`: the normal quantile of a two-sided 95% interval, as the
/// evaluation's `ci95` uses.
pub const Z95: f64 = 1.96;

impl Curve {
    /// A curve of `values` at episodes 0, 1, 2...
    pub fn new(label: impl Into<String>, values: Vec<f64>) -> Curve {
        Curve { label: label.into(), episodes: (0..values.len() as u64).collect(), mean: values, band: None }
    }

    /// `field` of each episode of one run (episodes without a value are left out).
    pub fn of_field(label: impl Into<String>, metrics: &[EpisodeMetrics], field: Field) -> Curve {
        let (episodes, mean) = metrics.iter().filter_map(|m| field.of(m).map(|v| (m.episode, v))).unzip();
        Curve { label: label.into(), episodes, mean, band: None }
    }

    /// The same curve smoothed by a trailing mean of `window` points
    /// (the band, if any, is smoothed alike).
    pub fn rolling(&self, window: usize) -> Curve {
        Curve {
            label: self.label.clone(),
            episodes: self.episodes.clone(),
            mean: rolling_mean(&self.mean, window),
            band: self.band.as_ref().map(|b| Band { lo: rolling_mean(&b.lo, window), hi: rolling_mean(&b.hi, window) }),
        }
    }

    /// The mean across runs (seeds) of `field`, episode by episode over the
    /// episodes every run has; see [`Curve::across`].
    pub fn across_runs(label: impl Into<String>, runs: &[&[EpisodeMetrics]], field: Field) -> Curve {
        let curves: Vec<Curve> = runs.iter().map(|r| Curve::of_field("", r, field)).collect();
        Curve::across(label, &curves)
    }

    /// The mean of `curves` (seeds of one configuration), point by point
    /// over the points every curve has (episodes from the first), with a
    /// band of mean ± 1.96 standard errors (the sample standard deviation
    /// over `sqrt(n)`) when there are two or more.
    pub fn across(label: impl Into<String>, curves: &[Curve]) -> Curve {
        let len = curves.iter().map(|c| c.mean.len().min(c.episodes.len())).min().unwrap_or(0);
        let episodes = curves.first().map_or_else(Vec::new, |c| c.episodes[..len].to_vec());
        let mut c = Curve { label: label.into(), episodes, mean: Vec::with_capacity(len), band: None };
        let mut band = Band { lo: Vec::with_capacity(len), hi: Vec::with_capacity(len) };
        let k = curves.len() as f64;
        for i in 0..len {
            let mean = curves.iter().map(|c| c.mean[i]).sum::<f64>() / k;
            let half = if curves.len() > 1 {
                let var = curves.iter().map(|c| (c.mean[i] - mean).powi(2)).sum::<f64>() / (k - 1.0);
                Z95 * var.sqrt() / k.sqrt()
            } else {
                0.0
            };
            c.mean.push(mean);
            band.lo.push(mean - half);
            band.hi.push(mean + half);
        }
        if curves.len() > 1 {
            c.band = Some(band);
        }
        c
    }

    /// At most `max_points` points: consecutive points averaged in equal
    /// buckets (the episode is the bucket's middle one). Curves that are
    /// short enough come back unchanged.
    pub fn downsampled(&self, max_points: usize) -> Curve {
        let n = self.mean.len();
        if n <= max_points || max_points == 0 {
            return self.clone();
        }
        let bucket = |v: &[f64]| -> Vec<f64> {
            (0..max_points)
                .map(|b| {
                    let (lo, hi) = (b * n / max_points, ((b + 1) * n / max_points).max(b * n / max_points + 1));
                    v[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
                })
                .collect()
        };
        Curve {
            label: self.label.clone(),
            episodes: (0..max_points)
                .map(|b| {
                    let (lo, hi) = (b * n / max_points, ((b + 1) * n / max_points).max(b * n / max_points + 1));
                    self.episodes[(lo + hi - 1) / 2]
                })
                .collect(),
            mean: bucket(&self.mean),
            band: self.band.as_ref().map(|b| Band { lo: bucket(&b.lo), hi: bucket(&b.hi) }),
        }
    }

    /// Checks that every series has one value per episode.
    pub(crate) fn check(&self) -> Result<(), crate::error::PlotError> {
        let n = self.episodes.len();
        let lens = [("curve values", self.mean.len())]
            .into_iter()
            .chain(self.band.iter().flat_map(|b| [("band lower edge", b.lo.len()), ("band upper edge", b.hi.len())]));
        for (what, found) in lens {
            if found != n {
                return Err(crate::error::PlotError::Shape { what, expected: n, found });
            }
        }
        Ok(())
    }
}

/// The trailing mean of up to `window` values ending at each index
/// (`window` 0 or 1 returns the values).
pub fn rolling_mean(values: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (i, &v) in values.iter().enumerate() {
        sum += v;
        if i >= w {
            sum -= values[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// The default rolling window for a run of `episodes`: about a fiftieth of
/// the run, at least 1 and at most 500.
pub fn default_window(episodes: usize) -> usize {
    (episodes / 50).clamp(1, 500)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(episode: u64, ret: f64) -> EpisodeMetrics {
        EpisodeMetrics {
            episode,
            return_: ret,
            length: 1,
            epsilon: 0.1,
            alpha: 0.5,
            mean_abs_td: 0.0,
            terminated: true,
            truncated: false,
            greedy_value: None,
            first_action: None,
        }
    }

    #[test]
    fn rolling_mean_averages_the_trailing_window() {
        assert_eq!(rolling_mean(&[1.0, 3.0, 5.0, 7.0], 2), vec![1.0, 2.0, 4.0, 6.0]);
        assert_eq!(rolling_mean(&[1.0, 3.0], 0), vec![1.0, 3.0]);
    }

    #[test]
    fn across_runs_gives_the_mean_and_a_196_standard_error_band() {
        let a = [m(0, 0.0), m(1, 1.0), m(2, 9.0)];
        let b = [m(0, 2.0), m(1, 1.0)];
        let c = Curve::across_runs("q", &[&a, &b], Field::Return);
        assert_eq!(c.episodes, vec![0, 1]);
        assert_eq!(c.mean, vec![1.0, 1.0]);
        let band = c.band.unwrap();
        // sd of {0, 2} is sqrt(2); standard error 1
        assert!((band.hi[0] - (1.0 + Z95)).abs() < 1e-12 && (band.lo[0] - (1.0 - Z95)).abs() < 1e-12);
        assert_eq!((band.lo[1], band.hi[1]), (1.0, 1.0));
        assert!(Curve::across_runs("one", &[&a], Field::Return).band.is_none());
    }

    #[test]
    fn downsampling_keeps_the_bucket_means_and_short_curves_unchanged() {
        let c = Curve::new("x", (0..10).map(f64::from).collect());
        let d = c.downsampled(5);
        assert_eq!(d.mean, vec![0.5, 2.5, 4.5, 6.5, 8.5]);
        assert_eq!(d.episodes, vec![0, 2, 4, 6, 8]);
        assert_eq!(c.downsampled(10), c);
    }

    #[test]
    fn every_field_has_a_name_that_reads_back() {
        for name in Field::names() {
            assert_eq!(Field::from_name(name).map(Field::name), Some(name));
        }
    }
}
