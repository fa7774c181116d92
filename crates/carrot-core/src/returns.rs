//! [`ReturnCurve`]: the returns of a run's episodes in memory that does not
//! grow with the number of episodes.
//!
//! A learning run reports three things about its returns: how many
//! episodes it ran, the mean of the last [`LAST`] (the "last-100 mean"),
//! and a learning curve (the report's sparkline, the curves across seeds).
//! The curve keeps at most [`CURVE_BINS`] bins: while a run has at most
//! that many episodes each bin is one episode, exactly; past it, adjacent
//! bins are merged in pairs, so that a bin holds `2^k` consecutive
//! episodes (the last one fewer while it fills). The layout depends only
//! on the number of episodes, so runs of the same length have the same
//! bins and can be averaged bin by bin. Memory: at most
//! `CURVE_BINS * 24 + LAST * 8` bytes (about 100 KB) for any run.

/// How many of the latest returns the last-N mean averages.
pub const LAST: usize = 100;

/// The most bins a [`ReturnCurve`] keeps (even, so bins merge in pairs).
/// Runs of at most this many episodes keep every episode's return.
pub const CURVE_BINS: usize = 4096;

/// Consecutive episodes of a run: the first, how many, and the sum of their returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bin {
    /// The first episode of the bin, from 0.
    pub first: u64,
    /// The number of episodes in it.
    pub episodes: u64,
    /// The sum of their returns.
    pub sum: f64,
}

impl Bin {
    /// The mean return of the bin's episodes.
    pub fn mean(&self) -> f64 {
        self.sum / self.episodes as f64
    }
}

/// The returns of a run's episodes: their count, the last [`LAST`], and a
/// learning curve of at most [`CURVE_BINS`] bins.
#[derive(Debug, Clone, PartialEq)]
pub struct ReturnCurve {
    episodes: u64,
    /// The latest returns, a ring once full: `next` is the oldest.
    last: Vec<f64>,
    next: usize,
    bins: Vec<Bin>,
    /// Episodes per full bin, a power of two.
    width: u64,
}

impl Default for ReturnCurve {
    fn default() -> Self {
        ReturnCurve::new()
    }
}

impl ReturnCurve {
    /// No episodes yet.
    pub fn new() -> ReturnCurve {
        ReturnCurve { episodes: 0, last: Vec::new(), next: 0, bins: Vec::new(), width: 1 }
    }

    /// The curve of `returns`, in order.
    pub fn of(returns: impl IntoIterator<Item = f64>) -> ReturnCurve {
        let mut c = ReturnCurve::new();
        returns.into_iter().for_each(|r| c.push(r));
        c
    }

    /// One more episode, which returned `r`.
    pub fn push(&mut self, r: f64) {
        if self.last.len() < LAST {
            self.last.push(r);
        } else {
            self.last[self.next] = r;
            self.next = if self.next + 1 == LAST { 0 } else { self.next + 1 };
        }
        match self.bins.last_mut() {
            Some(b) if b.episodes < self.width => {
                b.sum += r;
                b.episodes += 1;
            }
            _ => {
                if self.bins.len() == CURVE_BINS {
                    self.merge();
                }
                self.bins.push(Bin { first: self.episodes, episodes: 1, sum: r });
            }
        }
        self.episodes += 1;
    }

    /// Halve the bins: each pair becomes one of twice the width.
    fn merge(&mut self) {
        let half = self.bins.len() / 2;
        for i in 0..half {
            let (a, b) = (self.bins[2 * i], self.bins[2 * i + 1]);
            self.bins[i] = Bin { first: a.first, episodes: a.episodes + b.episodes, sum: a.sum + b.sum };
        }
        self.bins.truncate(half);
        self.width *= 2;
    }

    /// The number of episodes.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Whether no episode has been counted.
    pub fn is_empty(&self) -> bool {
        self.episodes == 0
    }

    /// The latest (at most [`LAST`]) returns, oldest first.
    pub fn latest(&self) -> impl Iterator<Item = f64> + '_ {
        self.last[self.next..].iter().chain(&self.last[..self.next]).copied()
    }

    /// The mean of the latest (at most [`LAST`]) returns, added oldest
    /// first; 0 when there are none.
    pub fn mean_last(&self) -> f64 {
        if self.last.is_empty() {
            0.0
        } else {
            self.latest().sum::<f64>() / self.last.len() as f64
        }
    }

    /// The curve's bins, in order. Each is one episode while the run has at
    /// most [`CURVE_BINS`]; see the module documentation.
    pub fn bins(&self) -> &[Bin] {
        &self.bins
    }

    /// Episodes per full bin (1 while every episode has its own).
    pub fn width(&self) -> u64 {
        self.width
    }

    /// The bins, merged to `width` episodes each (a power of two at least
    /// [`ReturnCurve::width`]): what a curve of this run shares with a longer
    /// run's, bin for bin.
    pub fn bins_of_width(&self, width: u64) -> Vec<Bin> {
        let mut out: Vec<Bin> = Vec::with_capacity(self.bins.len());
        for b in &self.bins {
            match out.last_mut() {
                Some(o) if o.first / width == b.first / width => {
                    o.sum += b.sum;
                    o.episodes += b.episodes;
                }
                _ => out.push(*b),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_run_keeps_every_return_and_the_last_mean_adds_oldest_first() {
        let r: Vec<f64> = (0..250).map(|i| (i as f64) * 0.1).collect();
        let c = ReturnCurve::of(r.iter().copied());
        assert_eq!(c.episodes(), 250);
        assert_eq!(c.width(), 1);
        assert!(c.bins().iter().zip(&r).all(|(b, &x)| b.episodes == 1 && b.sum == x));
        let tail = &r[150..];
        assert_eq!(c.mean_last(), tail.iter().sum::<f64>() / 100.0);
        assert!(c.latest().eq(tail.iter().copied()));
        assert_eq!(ReturnCurve::new().mean_last(), 0.0);
    }

    #[test]
    fn a_long_run_stays_within_its_bins_and_every_episode_is_counted_once() {
        let n = 3 * CURVE_BINS as u64 + 17;
        let c = ReturnCurve::of((0..n).map(|i| (i % 7) as f64));
        assert!(c.bins().len() <= CURVE_BINS);
        assert_eq!(c.width(), 4);
        assert_eq!(c.bins().iter().map(|b| b.episodes).sum::<u64>(), n);
        let mut next = 0;
        for b in c.bins() {
            assert_eq!(b.first, next);
            next += b.episodes;
        }
        let total: f64 = (0..n).map(|i| (i % 7) as f64).sum();
        assert_eq!(c.bins().iter().map(|b| b.sum).sum::<f64>(), total);
    }

    #[test]
    fn merged_to_a_longer_runs_width_the_bins_line_up() {
        let short = ReturnCurve::of((0..CURVE_BINS as u64 + 5).map(|i| i as f64));
        let long = ReturnCurve::of((0..4 * CURVE_BINS as u64).map(|i| i as f64));
        let w = long.width();
        let merged = short.bins_of_width(w);
        assert!(merged.iter().zip(long.bins()).all(|(a, b)| a.first == b.first));
        assert_eq!(merged.iter().map(|b| b.episodes).sum::<u64>(), short.episodes());
        assert_eq!(short.bins_of_width(short.width()), short.bins());
    }
}
