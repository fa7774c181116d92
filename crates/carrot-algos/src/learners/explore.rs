//! How a learner chooses its actions: ε-greedy, softmax (Boltzmann) with a
//! temperature, or a UCB-style count bonus. Optimistic initial values are
//! the fourth strategy, and need nothing here: start the table high
//! ([`super::Settings::initial_q`]) and act greedily.
//!
//! Every strategy breaks ties between equal values uniformly at random,
//! drawing from the agent's stream only when there is a tie.

use carrot_core::{argmax_random_ties, EpisodeValue, Schedule};
use rand::Rng;

use crate::driver::Clock;

/// An exploration strategy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exploration {
    /// With probability ε a uniform action, else a greedy one. One uniform
    /// draw per decision, then one more for the random action or a tie.
    EpsilonGreedy(Schedule),
    /// `P(a) ∝ exp(Q(s, a) / τ)` with the temperature τ from the schedule,
    /// mixed with a uniform floor: `(1 − floor) P(a) + floor / |A|` (0: none).
    Softmax {
        /// The temperature τ.
        temperature: Schedule,
        /// The probability of a uniform action, an ε under softmax.
        floor: f64,
    },
    /// `argmax_a Q(s, a) + c sqrt(ln N(s) / N(s, a))`, every untried action first.
    Ucb(f64),
}

impl Exploration {
    /// The CLI's name.
    pub fn name(&self) -> &'static str {
        match self {
            Exploration::EpsilonGreedy(_) => "epsilon-greedy",
            Exploration::Softmax { .. } => "softmax",
            Exploration::Ucb(_) => "ucb",
        }
    }
}

/// An [`Exploration`] at work: its counts and the value in force.
#[derive(Debug, Clone)]
pub struct Explorer {
    kind: Exploration,
    actions: usize,
    /// Per-pair action counts (UCB), or per-state visit counts (a schedule counted per visit).
    counts: Vec<u64>,
    /// ε or τ at the last decision (the bonus weight c for UCB).
    last: f64,
    /// A schedule counted per episode, at the episode in hand.
    per_episode: EpisodeValue,
    buf: Vec<f64>,
}

impl Explorer {
    /// The strategy over `actions` actions.
    pub fn new(kind: Exploration, actions: usize) -> Explorer {
        let (last, schedule) = match kind {
            Exploration::EpsilonGreedy(s) | Exploration::Softmax { temperature: s, .. } => (s.value(0), s),
            Exploration::Ucb(c) => (c, Schedule::constant(c)),
        };
        let per_episode = EpisodeValue::new(&schedule);
        Explorer { kind, actions, counts: Vec::new(), last, per_episode, buf: vec![0.0; actions] }
    }

    /// The strategy.
    pub fn kind(&self) -> &Exploration {
        &self.kind
    }

    /// ε (or τ, or c) at the last decision.
    pub fn last(&self) -> f64 {
        self.last
    }

    fn per_visit(&self) -> bool {
        match self.kind {
            Exploration::EpsilonGreedy(s) | Exploration::Softmax { temperature: s, .. } => s.counts_visits(),
            Exploration::Ucb(_) => true,
        }
    }

    /// Count a decision in `s` (with action `a`, for UCB) and return the count the schedule sees.
    #[inline]
    fn count(&mut self, s: usize, a: Option<usize>) -> u64 {
        if !self.per_visit() {
            return 0;
        }
        let i = match a {
            Some(a) => s * self.actions + a,
            None => s,
        };
        if i >= self.counts.len() {
            self.counts.resize(i + 1, 0);
        }
        self.counts[i] += 1;
        self.counts[i]
    }

    /// The schedule's value for a decision in `s`.
    #[inline(always)]
    fn param(&mut self, schedule: Schedule, clock: &Clock, s: usize) -> f64 {
        if schedule.per == carrot_core::Per::Episode {
            self.last = self.per_episode.at(&schedule, clock.episode);
            return self.last;
        }
        let visits = if schedule.counts_visits() { self.count(s, None) } else { 0 };
        let v = schedule.at(clock.episode, clock.total_steps, visits);
        self.last = v;
        v
    }

    /// Choose an action in state `s`, whose values are `row`.
    #[inline(always)]
    pub fn choose<R: Rng + ?Sized>(&mut self, row: &[f64], s: usize, clock: &Clock, rng: &mut R) -> usize {
        match self.kind {
            Exploration::EpsilonGreedy(schedule) => {
                let eps = self.param(schedule, clock, s);
                let z: f64 = rng.random();
                if z < eps {
                    rng.random_range(0..self.actions)
                } else {
                    argmax_random_ties(row, rng)
                }
            }
            Exploration::Softmax { temperature, floor } => self.softmax(temperature, floor, row, s, clock, rng),
            Exploration::Ucb(c) => self.ucb(c, row, s, rng),
        }
    }

    /// Softmax's choice: `P(a) ∝ exp(Q(s, a) / τ)` (with its floor), one uniform draw.
    #[inline(never)]
    fn softmax<R: Rng + ?Sized>(
        &mut self,
        schedule: Schedule,
        floor: f64,
        row: &[f64],
        s: usize,
        clock: &Clock,
        rng: &mut R,
    ) -> usize {
        let tau = self.param(schedule, clock, s);
        softmax_into(row, tau, &mut self.buf);
        with_floor(&mut self.buf, floor);
        let u: f64 = rng.random();
        sample(&self.buf, u)
    }

    /// UCB's choice: the largest `Q(s, a) + c sqrt(ln N(s) / N(s, a))`, untried actions first.
    #[inline(never)]
    fn ucb<R: Rng + ?Sized>(&mut self, c: f64, row: &[f64], s: usize, rng: &mut R) -> usize {
        let base = s * self.actions;
        if base + self.actions > self.counts.len() {
            self.counts.resize(base + self.actions, 0);
        }
        let n_s: u64 = self.counts[base..base + self.actions].iter().sum();
        let ln = ((n_s + 1) as f64).ln();
        for (a, b) in self.buf.iter_mut().enumerate() {
            let n = self.counts[base + a];
            *b = if n == 0 { f64::INFINITY } else { row[a] + c * (ln / n as f64).sqrt() };
        }
        let a = argmax_random_ties(&self.buf, rng);
        self.count(s, Some(a));
        a
    }

    /// `Σ_a π(a|s) Q(s, a)` under the strategy as it stands (the expectation
    /// of Expected SARSA); UCB's policy counts as greedy here.
    #[inline]
    pub fn expected(&mut self, row: &[f64], clock: &Clock) -> f64 {
        let greedy = |row: &[f64]| row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        match self.kind {
            Exploration::EpsilonGreedy(schedule) => {
                let eps = schedule.at(clock.episode, clock.total_steps, 1);
                let n = row.len() as f64;
                let mean = row.iter().sum::<f64>() / n;
                eps * mean + (1.0 - eps) * greedy(row)
            }
            Exploration::Softmax { temperature, floor } => {
                let tau = temperature.at(clock.episode, clock.total_steps, 1);
                softmax_into(row, tau, &mut self.buf);
                with_floor(&mut self.buf, floor);
                self.buf.iter().zip(row).map(|(p, q)| p * q).sum()
            }
            Exploration::Ucb(_) => greedy(row),
        }
    }

    /// Whether `a` is greedy in `row` (its value ties the maximum).
    #[inline]
    pub fn is_greedy(row: &[f64], a: usize) -> bool {
        row[a] >= row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Mix the distribution `p` with the uniform one: `(1 − floor) p + floor / |A|`
/// (a floor of 0 leaves it as it is, bit for bit).
#[inline]
fn with_floor(p: &mut [f64], floor: f64) {
    if floor > 0.0 {
        let uniform = floor / p.len() as f64;
        for x in p.iter_mut() {
            *x = (1.0 - floor) * *x + uniform;
        }
    }
}

/// `out[a] = exp((row[a] - max) / tau) / Σ` (τ <= 0 is greedy, uniform over ties).
#[inline]
pub fn softmax_into(row: &[f64], tau: f64, out: &mut [f64]) {
    let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if tau <= 0.0 || !max.is_finite() {
        let ties = row.iter().filter(|&&v| v >= max).count().max(1) as f64;
        for (o, &v) in out.iter_mut().zip(row) {
            *o = if v >= max { 1.0 / ties } else { 0.0 };
        }
        return;
    }
    let mut sum = 0.0;
    for (o, &v) in out.iter_mut().zip(row) {
        *o = ((v - max) / tau).exp();
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
}

/// The index whose cumulative probability first exceeds `u`.
#[inline]
fn sample(p: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (i, &x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.iter().rposition(|&x| x > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::seeded;

    #[test]
    fn softmax_prefers_higher_values_and_zero_temperature_is_greedy() {
        let mut p = [0.0; 3];
        softmax_into(&[0.0, 1.0, 0.0], 1.0, &mut p);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p[1] > p[0] && (p[0] - p[2]).abs() < 1e-15);
        softmax_into(&[0.0, 1.0, 1.0], 0.0, &mut p);
        assert_eq!(p, [0.0, 0.5, 0.5]);
    }

    #[test]
    fn ucb_tries_every_action_before_repeating_one() {
        let mut e = Explorer::new(Exploration::Ucb(1.0), 4);
        let mut rng = seeded(3);
        let mut seen = [false; 4];
        for _ in 0..4 {
            seen[e.choose(&[5.0, 0.0, 0.0, 0.0], 0, &Clock::default(), &mut rng)] = true;
        }
        assert_eq!(seen, [true; 4]);
    }

    #[test]
    fn the_expected_value_of_epsilon_greedy_mixes_mean_and_max() {
        let mut e = Explorer::new(Exploration::EpsilonGreedy(Schedule::constant(0.5)), 2);
        assert_eq!(e.expected(&[0.0, 2.0], &Clock::default()), 0.5 * 1.0 + 0.5 * 2.0);
    }

    #[test]
    fn the_softmax_floor_mixes_in_the_uniform_policy() {
        // τ = 0 is greedy; a floor of 0.5 makes it ε-greedy with ε = 0.5: 0.5·2 + 0.5·mean
        let greedy = Schedule::constant(0.0);
        let mut e = Explorer::new(Exploration::Softmax { temperature: greedy, floor: 0.5 }, 2);
        assert_eq!(e.expected(&[0.0, 2.0], &Clock::default()), 0.5 * 2.0 + 0.5 * 1.0);
        // a floor of 1 is uniform: both actions come up although one is far better
        let mut e = Explorer::new(Exploration::Softmax { temperature: greedy, floor: 1.0 }, 2);
        let mut rng = seeded(5);
        let mut seen = [0u32; 2];
        for _ in 0..200 {
            seen[e.choose(&[0.0, 100.0], 0, &Clock::default(), &mut rng)] += 1;
        }
        assert!(seen[0] > 50 && seen[1] > 50, "{seen:?}");
        // no floor: greedy
        let mut e = Explorer::new(Exploration::Softmax { temperature: greedy, floor: 0.0 }, 2);
        assert!((0..50).all(|_| e.choose(&[0.0, 100.0], 0, &Clock::default(), &mut rng) == 1));
    }
}
