//! [`Tabular`]: what every tabular learner keeps: the Q-table, γ, the
//! learning-rate schedule with its visit counts, the exploration strategy,
//! and the episode's TD-error statistics.

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::explore::{Exploration, Explorer};
use super::{LearnError, SettingError, Settings, Traces};
use crate::driver::Clock;
use crate::step_size::{StepSize, TdErrors};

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
    alpha: StepSize,
    initial: f64,
    td: TdErrors,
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
            return Err(SettingError::Gamma(gamma).into());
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
                observe.shared_names(spec).clone(),
                spec.action_names.clone(),
            ),
        };
        Ok(Tabular {
            gamma,
            actions: na,
            explorer: Explorer::new(settings.exploration, na),
            alpha: StepSize::new(settings.alpha, q.values().len()),
            initial: settings.initial_q,
            td: TdErrors::default(),
            q,
        })
    }

    /// The behaviour policy's action in `s`.
    #[inline(always)]
    pub fn choose<R: Rng + ?Sized>(&mut self, clock: &Clock, s: usize, rng: &mut R) -> usize {
        self.explorer.choose(self.q.row(s), s, clock, rng)
    }

    /// The behaviour policy's action in `s` for the step after the one of
    /// `clock` (a learner whose target needs the next action chooses it
    /// while learning from the current step).
    #[inline]
    pub fn choose_next<R: Rng + ?Sized>(&mut self, clock: &Clock, s: usize, rng: &mut R) -> usize {
        self.explorer.choose(self.q.row(s), s, &after(clock), rng)
    }

    /// `Σ_a π(a|s) Q(s, a)` under the behaviour policy as it will stand at
    /// the step after the one of `clock` (see [`Explorer::expected`]).
    #[inline]
    pub fn expected_next(&mut self, clock: &Clock, s: usize) -> f64 {
        self.explorer.expected(self.q.row(s), &after(clock))
    }

    /// The initial value of a new entry.
    pub fn initial(&self) -> f64 {
        self.initial
    }

    /// α for an update of the pair `sa` (`s * actions + a`), counting the visit when α is counted per visit.
    #[inline(always)]
    pub fn alpha(&mut self, clock: &Clock, sa: usize) -> f64 {
        self.alpha.next(clock, sa)
    }

    /// One TD error `delta` spread over the pairs with a trace, the visited
    /// pair `sa` first counted and its trace grown: `Q(p) += α(p) delta e(p)`
    /// and then `e(p) *= decay` for every traced pair `p`, where `α(p)` is
    /// the rate of `p` at its own visit count (the same α for all under a
    /// rate that is not counted per visit).
    #[inline]
    pub fn apply_traces(&mut self, clock: &Clock, traces: &mut Eligibility, sa: usize, delta: f64, decay: f64) {
        self.alpha(clock, sa);
        traces.visit(sa);
        let alpha = &self.alpha;
        traces.apply(self.q.values_mut(), |p| alpha.at(clock, p) * delta, decay);
        self.td(delta);
    }

    /// `Q(sa) += α(sa) * delta`, recording |delta| for the episode's statistics.
    #[inline(always)]
    pub fn apply(&mut self, clock: &Clock, sa: usize, delta: f64) {
        let alpha = self.alpha(clock, sa);
        self.q.values_mut()[sa] += alpha * delta;
        self.td(delta);
    }

    /// Record one TD error.
    #[inline(always)]
    pub fn td(&mut self, delta: f64) {
        self.td.record(delta);
    }

    /// `max_a Q(s, a)`.
    #[inline(always)]
    pub fn max(&self, s: usize) -> f64 {
        self.q.max(s)
    }

    /// Fill in the episode's ε, α and mean |TD error|, and start counting afresh.
    pub fn finish(&mut self, stats: &mut EpisodeStats) {
        stats.epsilon = self.explorer.last();
        stats.alpha = self.alpha.last();
        stats.mean_abs_td = self.td.take_mean();
    }

    /// Rows of the table.
    pub fn rows(&self) -> usize {
        self.q.rows()
    }

    /// Add a row for a new observation.
    pub fn add_row(&mut self, name: String) {
        self.q.push_row(name, self.initial);
        self.alpha.grow(self.q.values().len());
    }
}

/// The clock of the step after the one of `clock`.
#[inline]
pub fn after(clock: &Clock) -> Clock {
    Clock { t: clock.t + 1, total_steps: clock.total_steps + 1, ..*clock }
}

/// `(max_a row[a], how many actions reach it)`: the greedy policy, uniform over its ties.
#[inline]
pub fn max_ties(row: &[f64]) -> (f64, usize) {
    let mut best = f64::NEG_INFINITY;
    let mut ties = 0;
    for &v in row {
        if v > best {
            best = v;
            ties = 1;
        } else if v == best {
            ties += 1;
        }
    }
    (best, ties.max(1))
}

/// The checks every learner shares.
pub(crate) fn check(s: &Settings) -> Result<(), LearnError> {
    let (lo, hi) = s.alpha.range();
    // α = 0 is allowed: no update at all (the left edge of Sutton & Barto's Figure 7.2)
    if !(lo >= 0.0 && hi <= 1.0) {
        return Err(SettingError::Alpha { schedule: s.alpha, lo, hi }.into());
    }
    s.alpha.check("the learning rate alpha", 0.0, 1.0)?;
    match s.exploration {
        Exploration::EpsilonGreedy(e) => e.check("epsilon", 0.0, 1.0)?,
        Exploration::Softmax { temperature, floor } => {
            temperature.check("the temperature", 0.0, f64::MAX)?;
            if !(0.0..=1.0).contains(&floor) {
                return Err(SettingError::EpsilonFloor(floor).into());
            }
        }
        Exploration::Ucb(c) => {
            if !(c.is_finite() && c >= 0.0) {
                return Err(SettingError::UcbC(c).into());
            }
        }
    }
    if !s.initial_q.is_finite() {
        return Err(SettingError::InitialQ.into());
    }
    if s.n == 0 {
        return Err(SettingError::NZero.into());
    }
    if !(0.0..=1.0).contains(&s.lambda) {
        return Err(SettingError::Lambda(s.lambda).into());
    }
    Ok(())
}

/// A trace smaller than this is dropped from the list of active traces
/// (its pair stops receiving updates until it is visited again).
pub const TRACE_MIN: f64 = 1e-12;

/// Eligibility traces, kept as a list of the active ones: an update costs
/// the number of pairs with a trace, not `S x A`. The list and the slot of
/// each pair are sized from the table (one slot per entry).
#[derive(Debug, Clone)]
pub struct Eligibility {
    kind: Traces,
    /// `(pair, e(pair))` of every pair with a trace.
    active: Vec<(usize, f64)>,
    /// Each pair's place in `active` (`usize::MAX`: none).
    slot: Vec<usize>,
}

impl Eligibility {
    /// No traces, for a table of `pairs` entries.
    pub fn new(kind: Traces, pairs: usize) -> Eligibility {
        Eligibility { kind, active: Vec::new(), slot: vec![usize::MAX; pairs] }
    }

    /// `e(sa) <- 1` (replacing) or `e(sa) <- e(sa) + 1` (accumulating).
    #[inline]
    pub fn visit(&mut self, sa: usize) {
        match self.slot[sa] {
            usize::MAX => {
                self.slot[sa] = self.active.len();
                self.active.push((sa, 1.0));
            }
            i => {
                let e = &mut self.active[i].1;
                *e = match self.kind {
                    Traces::Replacing => 1.0,
                    Traces::Accumulating => *e + 1.0,
                };
            }
        }
    }

    /// `q(p) += step(p) * e(p)` and then `e(p) *= decay`, for every pair `p`
    /// with a trace; traces that fall below [`TRACE_MIN`] (all of them when
    /// `decay` is 0) are dropped.
    #[inline(always)]
    pub fn apply(&mut self, q: &mut [f64], step: impl Fn(usize) -> f64, decay: f64) {
        let mut i = 0;
        while i < self.active.len() {
            let (sa, e) = &mut self.active[i];
            q[*sa] += step(*sa) * *e;
            *e *= decay;
            if *e < TRACE_MIN {
                let gone = *sa;
                self.slot[gone] = usize::MAX;
                self.active.swap_remove(i);
                if let Some(&(moved, _)) = self.active.get(i) {
                    self.slot[moved] = i;
                }
            } else {
                i += 1;
            }
        }
    }

    /// Drop every trace (the end of an episode).
    #[inline]
    pub fn clear(&mut self) {
        for &(sa, _) in &self.active {
            self.slot[sa] = usize::MAX;
        }
        self.active.clear();
    }

    /// Make room for a table of `pairs` entries.
    pub fn grow(&mut self, pairs: usize) {
        self.slot.resize(pairs, usize::MAX);
    }

    /// How many pairs have a trace.
    pub fn len(&self) -> usize {
        self.active.len()
    }

    /// Whether no pair has a trace.
    pub fn is_empty(&self) -> bool {
        self.active.is_empty()
    }
}

/// The next action of an on-policy target: chosen in `update` from the
/// agent's stream (never at a terminated step) and taken by the next `act`,
/// so the action the target used is the action taken. SARSA, SARSA(λ),
/// n-step SARSA and Q(λ) keep one.
#[derive(Debug, Clone, Copy, Default)]
pub struct NextAction(Option<usize>);

impl NextAction {
    /// Forget the chosen action (an episode starts or ends).
    #[inline]
    pub fn clear(&mut self) {
        self.0 = None;
    }

    /// The action to take in `obs`: the one chosen for it by the last
    /// update, else the behaviour policy's choice now.
    #[inline]
    pub fn act<R: Rng + ?Sized>(&mut self, t: &mut Tabular, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        match self.0.take() {
            Some(a) => a,
            None => t.choose(clock, obs, rng),
        }
    }

    /// After the step `e`: the action the behaviour policy takes next in
    /// `e.next_obs`, chosen now and kept for the next `act`, or `None` when
    /// the step terminated (nothing is chosen, nothing is drawn).
    #[inline]
    pub fn choose_after<R: Rng + ?Sized>(
        &mut self,
        t: &mut Tabular,
        clock: &Clock,
        e: &Experience<'_>,
        rng: &mut R,
    ) -> Option<usize> {
        self.0 = if e.terminated { None } else { Some(t.choose_next(clock, e.next_obs, rng)) };
        self.0
    }

    /// SARSA's bootstrap after the step `e`: `γ Q(S', A')` with `A'` chosen
    /// now ([`NextAction::choose_after`]), 0 when the step terminated.
    #[inline]
    pub fn sarsa_bootstrap<R: Rng + ?Sized>(
        &mut self,
        t: &mut Tabular,
        clock: &Clock,
        e: &Experience<'_>,
        rng: &mut R,
    ) -> f64 {
        match self.choose_after(t, clock, e, rng) {
            Some(next) => t.gamma * t.q.values()[e.next_obs * t.actions + next],
            None => 0.0,
        }
    }
}

/// The `act` of a learner's `Agent` impl whose next action is its
/// [`NextAction`] field `next` and whose table is its `Tabular` field `t`.
macro_rules! next_action_act {
    () => {
        #[inline]
        fn act<R: rand::Rng + ?Sized>(&mut self, clock: &crate::driver::Clock, obs: usize, rng: &mut R) -> usize {
            self.next.act(&mut self.t, clock, obs, rng)
        }
    };
}
pub(crate) use next_action_act;

/// The `rows` and `add_row` of a learner's `Agent` impl whose table is its
/// `Tabular` field `t` and that keeps nothing else per row.
macro_rules! tabular_rows {
    () => {
        fn rows(&self) -> Option<usize> {
            Some(self.t.rows())
        }

        fn add_row(&mut self, name: String) {
            self.t.add_row(name);
        }
    };
}
pub(crate) use tabular_rows;

/// The `table` and `into_table` of a learner whose table is its `Tabular` field `t`.
macro_rules! tabular_table {
    () => {
        fn table(&self) -> carrot_core::QTable {
            self.t.q.clone()
        }
        fn into_table(self) -> carrot_core::QTable {
            self.t.q
        }
    };
}
pub(crate) use tabular_table;

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::Schedule;

    fn spec() -> EnvSpec {
        EnvSpec {
            states: Some(2),
            actions: 2,
            percepts: None,
            state_names: Vec::new().into(),
            action_names: Vec::new().into(),
            percept_names: Vec::new().into(),
            discount: 0.9,
            max_steps: None,
        }
    }

    #[test]
    fn a_rate_counted_per_visit_is_accepted_though_it_tends_to_zero() {
        // α = 0 is no update at all, a legitimate edge (Sutton & Barto's Figure 7.2)
        for alpha in ["visits:1", "visits:0.8", "visits:1:0.6", "visits:0", "0"] {
            let s = Settings { alpha: alpha.parse().unwrap(), ..Settings::default() };
            assert!(Tabular::new(&s, &spec(), Observe::State, None).is_ok(), "{alpha}");
        }
        for alpha in ["visits:2", "-0.1", "1.5"] {
            let s = Settings { alpha: alpha.parse().unwrap(), ..Settings::default() };
            assert!(Tabular::new(&s, &spec(), Observe::State, None).is_err(), "{alpha}");
        }
    }

    #[test]
    fn a_rate_counted_per_episode_is_the_schedules_value_at_the_episode_of_each_update() {
        for alpha in ["exp:0.5:0.99:0.01", "linear:0.5:0.1:7", "exp:0.5:0.99:0.01@step", "visits:1:0.6"] {
            let schedule: Schedule = alpha.parse().unwrap();
            let s = Settings { alpha: schedule, ..Settings::default() };
            let mut t = Tabular::new(&s, &spec(), Observe::State, None).unwrap();
            let mut visits = [0u64; 4];
            for (episode, total_steps, sa) in [(0, 0, 0), (0, 1, 1), (3, 9, 0), (3, 10, 0), (8, 40, 3), (8, 41, 1)] {
                let clock = Clock { episode, t: 0, total_steps };
                visits[sa] += 1;
                let want = schedule.at(episode, total_steps, visits[sa]);
                assert_eq!(t.alpha(&clock, sa).to_bits(), want.to_bits(), "{alpha} at episode {episode}");
                let mut stats = EpisodeStats {
                    episode,
                    steps: 1,
                    total_steps,
                    return_: 0.0,
                    discounted_return: 0.0,
                    epsilon: 0.0,
                    alpha: 0.0,
                    mean_abs_td: 0.0,
                    terminated: false,
                    truncated: false,
                    final_state: 0,
                    final_reward: 0.0,
                };
                t.finish(&mut stats);
                assert_eq!(stats.alpha.to_bits(), want.to_bits(), "{alpha}");
            }
        }
    }

    #[test]
    fn traces_decay_drop_below_the_floor_and_clear() {
        let mut e = Eligibility::new(Traces::Accumulating, 4);
        let mut q = [0.0; 4];
        e.visit(1);
        e.visit(1);
        e.visit(3);
        e.apply(&mut q, |_| 1.0, 0.5);
        assert_eq!(q, [0.0, 2.0, 0.0, 1.0]);
        e.apply(&mut q, |_| 1.0, 0.0);
        assert_eq!(q, [0.0, 3.0, 0.0, 1.5]);
        assert!(e.is_empty());
        let mut r = Eligibility::new(Traces::Replacing, 4);
        r.visit(2);
        r.visit(2);
        r.apply(&mut q, |_| 1.0, 1.0);
        assert_eq!(q[2], 1.0);
        r.clear();
        assert!(r.is_empty());
        r.apply(&mut q, |_| 1.0, 1.0);
        assert_eq!(q[2], 1.0);
    }
}
