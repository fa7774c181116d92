//! [`Tabular`]: what every tabular learner keeps: the Q-table, γ, the
//! learning-rate schedule with its visit counts, the exploration strategy,
//! and the episode's TD-error statistics.

use carrot_core::{EnvSpec, EpisodeStats, Observe, QTable, Schedule};
use rand::Rng;

use super::explore::{Exploration, Explorer};
use super::{LearnError, Settings};
use crate::driver::Clock;

/// The table and the settings every update rule shares.
#[derive(Debug, Clone)]
pub struct Tabular {
    /// Q(S x A).
    pub q: QTable,
    /// γ in force.
    pub gamma: f64,
    /// Number of actions.
    pub actions: usize,
    /// How actions are chosen.
    pub explorer: Explorer,
    alpha: Schedule,
    visits: Vec<u64>,
    initial: f64,
    last_alpha: f64,
    td_sum: f64,
    td_count: u64,
}

impl Tabular {
    /// Check `settings` and build the table for `spec` seen through
    /// `observe`, from `initial` or filled with the initial value.
    pub fn new(
        settings: &Settings,
        spec: &EnvSpec,
        observe: Observe,
        initial: Option<QTable>,
    ) -> Result<Tabular, LearnError> {
        check(settings)?;
        let na = spec.actions;
        if na == 0 {
            return Err(LearnError::Run(crate::driver::RunError::NoActions));
        }
        let gamma = settings.gamma.unwrap_or(spec.discount);
        if !(0.0..=1.0).contains(&gamma) {
            return Err(LearnError::Config(format!("the discount gamma must be in [0, 1], found {gamma}")));
        }
        let known = observe.count(spec);
        let q = match initial {
            Some(q) => {
                let need = known.unwrap_or(q.rows());
                if q.actions() != na || q.rows() != need {
                    return Err(LearnError::Shape {
                        rows: q.rows(),
                        actions: q.actions(),
                        need_rows: need,
                        need_actions: na,
                    });
                }
                q
            }
            None => QTable::new(
                known.unwrap_or(0),
                na,
                settings.initial_q,
                observe.names(spec).to_vec(),
                spec.action_names.clone(),
            ),
        };
        let visits = if settings.alpha.counts_visits() { vec![0; q.values().len()] } else { Vec::new() };
        Ok(Tabular {
            gamma,
            actions: na,
            explorer: Explorer::new(settings.exploration, na),
            alpha: settings.alpha,
            last_alpha: settings.alpha.value(1),
            visits,
            initial: settings.initial_q,
            td_sum: 0.0,
            td_count: 0,
            q,
        })
    }

    /// The behaviour policy's action in `s`.
    #[inline]
    pub fn choose<R: Rng + ?Sized>(&mut self, clock: &Clock, s: usize, rng: &mut R) -> usize {
        self.explorer.choose(self.q.row(s), s, clock, rng)
    }

    /// α for an update of the pair `sa` (`s * actions + a`), counting the visit when α is counted per visit.
    #[inline]
    pub fn alpha(&mut self, clock: &Clock, sa: usize) -> f64 {
        let n = match self.visits.get_mut(sa) {
            Some(n) => {
                *n += 1;
                *n
            }
            None => 0,
        };
        let a = self.alpha.at(clock.episode, clock.total_steps, n);
        self.last_alpha = a;
        a
    }

    /// `Q(sa) += α(sa) * delta`, recording |delta| for the episode's statistics.
    #[inline]
    pub fn apply(&mut self, clock: &Clock, sa: usize, delta: f64) {
        let alpha = self.alpha(clock, sa);
        self.q.values_mut()[sa] += alpha * delta;
        self.td(delta);
    }

    /// Record one TD error.
    #[inline]
    pub fn td(&mut self, delta: f64) {
        self.td_sum += delta.abs();
        self.td_count += 1;
    }

    /// `max_a Q(s, a)`.
    #[inline]
    pub fn max(&self, s: usize) -> f64 {
        self.q.max(s)
    }

    /// Fill in the episode's ε, α and mean |TD error|, and start counting afresh.
    pub fn finish(&mut self, stats: &mut EpisodeStats) {
        stats.epsilon = self.explorer.last();
        stats.alpha = self.last_alpha;
        stats.mean_abs_td = if self.td_count == 0 { 0.0 } else { self.td_sum / self.td_count as f64 };
        self.td_sum = 0.0;
        self.td_count = 0;
    }

    /// Rows of the table.
    pub fn rows(&self) -> usize {
        self.q.rows()
    }

    /// Add a row for a new observation.
    pub fn add_row(&mut self, name: String) {
        self.q.push_row(name, self.initial);
        if !self.visits.is_empty() || self.alpha.counts_visits() {
            self.visits.resize(self.q.values().len(), 0);
        }
    }
}

/// The checks every learner shares.
fn check(s: &Settings) -> Result<(), LearnError> {
    let (lo, hi) = s.alpha.range();
    if !(s.alpha.positive() && lo >= 0.0 && hi <= 1.0) {
        let found = if lo == hi { format!("{lo}") } else { format!("{} (from {lo} to {hi})", s.alpha) };
        return Err(LearnError::Config(format!("the learning rate alpha must be in (0, 1], found {found}")));
    }
    s.alpha.check("the learning rate alpha", 0.0, 1.0)?;
    match s.exploration {
        Exploration::EpsilonGreedy(e) => e.check("epsilon", 0.0, 1.0)?,
        Exploration::Softmax(t) => t.check("the temperature", 0.0, f64::MAX)?,
        Exploration::Ucb(c) => {
            if !(c.is_finite() && c >= 0.0) {
                return Err(LearnError::Config(format!("the UCB bonus weight c must be >= 0, found {c}")));
            }
        }
    }
    if !s.initial_q.is_finite() {
        return Err(LearnError::Config("the initial Q value must be finite".into()));
    }
    if s.n == 0 {
        return Err(LearnError::Config("n (--n) must be at least 1".into()));
    }
    if !(0.0..=1.0).contains(&s.lambda) {
        return Err(LearnError::Config(format!("lambda must be in [0, 1], found {}", s.lambda)));
    }
    Ok(())
}
