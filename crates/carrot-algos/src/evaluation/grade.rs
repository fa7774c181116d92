//! Exact grading: a Q-table (or a policy) set beside the optimum, with no sampling.
//!
//! The graded policy is the Q-table's greedy policy with ties broken
//! uniformly at random, exactly as rollouts break them; exact grading
//! therefore evaluates the stochastic policy that is uniform over each row's
//! set of maxima (exact ties only).
//!
//! * Without a horizon the values are expected discounted returns with the
//!   model's discount (total return when it is 1), computed by exact policy
//!   evaluation; the optimum comes from value iteration polished by policy
//!   iteration, so it is exact up to the linear solver's accuracy.
//! * With a horizon `H` (an environment with a time limit) both values are
//!   the expected return of the first `H` steps: the optimum by backward
//!   induction (which may use a clock-dependent policy), the graded
//!   stationary policy by `H` exact backups. `Q*` is then `Q*_0`, the optimal
//!   action values with the whole horizon ahead.
//!
//! Build an [`Optimum`] once and grade many Q-tables against it (a class's
//! submissions); [`grade_q_table`] does both in one call.
//!
//! A grade is taken twice ([`GradeFrom`]): from the model's start
//! distribution, which says how well the policy does where it is started,
//! and from all reachable states (a uniform start over the non-terminal
//! states reachable from the start distribution), which says whether it is
//! right everywhere it can be. A table that is optimal along the path from
//! the start and wrong elsewhere gets ratio 1 from the start and less from
//! all states.
//!
//! Values are those of the rewards as the agent receives them step by step
//! (paid on entering a state). For a model whose rewards are paid for being
//! in a state ([`carrot_core::RewardTiming::ForBeingIn`]) the utilities
//! `U = R + γV` would add the same `R(s)` to the policy's value and the
//! optimum, which changes nothing the policy chose; grades stay on `V`.

use carrot_core::{Mdp, QTable, RewardTiming};

use crate::planners::{
    argmax_set, evaluate_exact, evaluate_finite_horizon, evaluate_time_aware, start_value, FiniteHorizon, PlanError,
    Planner, PolicyIteration, PolicyRef, StochasticPolicy, Sweep, ValueIteration,
};

/// Relative tolerance within which an action counts as optimal.
pub const OPTIMAL_ACTION_TOLERANCE: f64 = 1e-9;

/// Where a grade's values are taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum GradeFrom {
    /// The model's start distribution (the default).
    #[default]
    Start,
    /// A uniform start over the non-terminal states reachable from the start distribution.
    All,
}

impl GradeFrom {
    /// `start` or `all`.
    pub fn name(self) -> &'static str {
        match self {
            GradeFrom::Start => "start",
            GradeFrom::All => "all",
        }
    }

    /// In words, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            GradeFrom::Start => "from the start distribution",
            GradeFrom::All => "from all reachable states (uniform)",
        }
    }
}

/// The values of a grade from one start distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FromValues {
    /// Exact value of the graded policy.
    pub policy_value: f64,
    /// The optimal value.
    pub optimal_value: f64,
    /// `1 - regret / |optimal_value|` (see [`Grade::ratio`]).
    pub ratio: Option<f64>,
    /// `optimal_value - policy_value`.
    pub regret: f64,
}

impl FromValues {
    fn new(policy_value: f64, optimal_value: f64) -> FromValues {
        let regret = optimal_value - policy_value;
        let ratio = if optimal_value != 0.0 {
            Some(1.0 - regret / optimal_value.abs())
        } else if regret.abs() <= 1e-12 {
            Some(1.0)
        } else {
            None
        };
        FromValues { policy_value, optimal_value, ratio, regret }
    }
}

/// The grade of one Q-table or policy. Plain data, for the CLI to serialize.
#[derive(Debug, Clone, PartialEq)]
pub struct Grade {
    /// Exact value of the graded policy under the start distribution.
    pub policy_value: f64,
    /// The optimal value under the start distribution.
    pub optimal_value: f64,
    /// `1 - regret / |optimal_value|`: equal to `policy_value / optimal_value`
    /// when the optimum is positive, and still 1 for an optimal policy and
    /// lower for worse ones when the optimum is negative. When the optimum is
    /// 0 it is 1 if the regret is 0 (within 1e-12) and `None` otherwise.
    pub ratio: Option<f64>,
    /// `optimal_value - policy_value` (never negative up to rounding).
    pub regret: f64,
    /// Share of the non-terminal states reachable from the start
    /// distribution (under any actions) where the greedy action is optimal,
    /// i.e. its `Q*` is within 1e-9 (relative) of `V*`. A state with tied
    /// greedy actions counts the share of them that are optimal.
    pub optimal_action_share: f64,
    /// `max |Q(s, a) - Q*(s, a)|` over the reachable pairs: non-terminal
    /// states reachable from the start distribution, every action with
    /// outcomes (`None` when a policy, not a Q-table, was graded).
    pub max_q_error: Option<f64>,
    /// `max |Q(s, a) - Q*(s, a)|` over the greedy actions (every tied
    /// maximum of the table's row) of the reachable non-terminal states:
    /// the error in the values the policy acts on (`None` for a policy).
    pub max_q_error_greedy: Option<f64>,
    /// The grade from all reachable states: a uniform start over the
    /// non-terminal states reachable from the start distribution (the
    /// fields above are from the start distribution).
    pub all_states: FromValues,
    /// The horizon used (`None`: infinite).
    pub horizon: Option<u32>,
    /// The discount used.
    pub discount: f64,
    /// How many non-terminal states are reachable from the start distribution.
    pub reachable_states: usize,
    /// The model's reward convention. Grades are on the values of the
    /// rewards as received (on entering) whatever it is; reports say so
    /// when the model reports utilities `U = R + γV` instead.
    pub reward_timing: RewardTiming,
}

impl Grade {
    /// The values of the grade taken `from` the start distribution or all reachable states.
    pub fn from(&self, from: GradeFrom) -> FromValues {
        match from {
            GradeFrom::Start => FromValues {
                policy_value: self.policy_value,
                optimal_value: self.optimal_value,
                ratio: self.ratio,
                regret: self.regret,
            },
            GradeFrom::All => self.all_states,
        }
    }
}

/// The optimum of a model, computed once for many grades.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// `V*` (`V*_0` under a horizon).
    pub values: Vec<f64>,
    /// `Q*` (`Q*_0` under a horizon).
    pub q: QTable,
    /// `Σ_s start(s) V*(s)`.
    pub value: f64,
    /// The horizon used (`None`: infinite).
    pub horizon: Option<u32>,
    /// The discount used (the model's).
    pub discount: f64,
    reachable: Vec<bool>,
}

/// The horizon an environment is graded under: its time limit, if any.
pub fn default_horizon(mdp: &Mdp) -> Option<u32> {
    mdp.max_steps()
}

impl Optimum {
    /// The optimum under `horizon` (`None`: infinite horizon) with the model's discount.
    pub fn compute(mdp: &Mdp, horizon: Option<u32>) -> Result<Optimum, PlanError> {
        let discount = mdp.discount();
        let (values, q) = match horizon {
            Some(h) => {
                let fh = FiniteHorizon { horizon: h, discount: None, keep_all_q: false }.solve(mdp, &mut ())?;
                (fh.values, fh.q)
            }
            None => {
                let vi = ValueIteration {
                    tolerance: 1e-9,
                    max_iterations: 100_000,
                    sweep: Sweep::Jacobi,
                    ..Default::default()
                }
                .solve(mdp, &mut ())?;
                let pi = PolicyIteration { initial: Some(vi.policy), ..Default::default() }.solve(mdp, &mut ())?;
                (pi.values, pi.q)
            }
        };
        let reachable = mdp.reachable();
        Ok(Optimum { value: start_value(mdp, &values), values, q, horizon, discount, reachable })
    }

    /// The optimal value graded against `from` the start distribution or all
    /// reachable states (the mean of `V*` over them).
    pub fn value_from(&self, mdp: &Mdp, from: GradeFrom) -> f64 {
        match from {
            GradeFrom::Start => self.value,
            GradeFrom::All => self.mean_over_reachable(mdp, &self.values).unwrap_or(self.value),
        }
    }

    /// The mean of `values` over the non-terminal reachable states (`None` if there is none).
    fn mean_over_reachable(&self, mdp: &Mdp, values: &[f64]) -> Option<f64> {
        let (n, sum) = (0..mdp.num_states())
            .filter(|&s| self.reachable[s] && !mdp.is_terminal(s))
            .fold((0usize, 0.0), |(n, sum), s| (n + 1, sum + values[s]));
        (n > 0).then(|| sum / n as f64)
    }

    /// Grade the greedy policy of `q` (uniform over tied maxima). A
    /// time-aware table ([`QTable::with_horizon`]) is graded as the
    /// non-stationary policy it is, by backward induction over the
    /// optimum's horizon ([`evaluate_time_aware`]); its first layer `Q_0`
    /// is what the optimal-action share and the Q errors compare with `Q*_0`.
    pub fn grade_q_table(&self, mdp: &Mdp, q: &QTable) -> Result<Grade, PlanError> {
        if q.states() != mdp.num_states() || q.actions() != mdp.num_actions() {
            return Err(PlanError::InvalidPolicy(format!(
                "the Q-table has {} {} x {} actions, the model has {} states x {} actions",
                q.states(),
                if q.horizon().is_some() { "states per step" } else { "rows" },
                q.actions(),
                mdp.num_states(),
                mdp.num_actions()
            )));
        }
        let layered;
        let first = match q.horizon() {
            Some(_) => {
                layered = q.layer(0);
                &layered
            }
            None => q,
        };
        let policy = StochasticPolicy::uniform_greedy(first, 0.0);
        let mut grade = match (q.horizon(), self.horizon) {
            (None, _) => self.grade_policy(mdp, &policy)?,
            (Some(_), Some(h)) => {
                self.check_shape(mdp)?;
                let values = evaluate_time_aware(mdp, q, h, None)?;
                self.grade_values(mdp, &values, PolicyRef::Stochastic(&policy))
            }
            (Some(h), None) => {
                return Err(PlanError::InvalidPolicy(format!(
                "the Q-table is time-aware (a horizon of {h} steps) and the model has no time limit to grade it under"
            )))
            }
        };
        let q = first;
        let (mut all, mut greedy) = (0.0f64, 0.0f64);
        let worst = |e: f64, d: f64| if d.is_nan() { f64::INFINITY } else { e.max(d) };
        for s in 0..mdp.num_states() {
            if mdp.is_terminal(s) || !self.reachable[s] {
                continue;
            }
            for (a, (&x, &y)) in q.row(s).iter().zip(self.q.row(s)).enumerate() {
                if mdp.has_outcomes(s, a) {
                    all = worst(all, (x - y).abs());
                }
            }
            for (a, _) in policy.row(s) {
                greedy = worst(greedy, (q.get(s, a) - self.q.get(s, a)).abs());
            }
        }
        grade.max_q_error = Some(all);
        grade.max_q_error_greedy = Some(greedy);
        Ok(grade)
    }

    /// Grade a stationary policy (deterministic or stochastic).
    pub fn grade_policy<'a>(&self, mdp: &Mdp, policy: impl Into<PolicyRef<'a>>) -> Result<Grade, PlanError> {
        let policy = policy.into();
        self.check_shape(mdp)?;
        let values = match self.horizon {
            Some(h) => evaluate_finite_horizon(mdp, policy, h, None)?,
            None => evaluate_exact(mdp, policy, None)?.values,
        };
        Ok(self.grade_values(mdp, &values, policy))
    }

    /// The optimum was computed for `mdp`'s shape.
    fn check_shape(&self, mdp: &Mdp) -> Result<(), PlanError> {
        if mdp.num_states() != self.values.len() || mdp.num_actions() != self.q.actions() {
            return Err(PlanError::InvalidSetting(format!(
                "the optimum was computed for {} states x {} actions, the model has {} x {}",
                self.values.len(),
                self.q.actions(),
                mdp.num_states(),
                mdp.num_actions()
            )));
        }
        Ok(())
    }

    /// The grade of a policy whose exact values are `values`; `policy`
    /// (its first step's, for a time-dependent one) is what the
    /// optimal-action share counts.
    fn grade_values(&self, mdp: &Mdp, values: &[f64], policy: PolicyRef<'_>) -> Grade {
        let start = FromValues::new(start_value(mdp, values), self.value);
        let all_states = match (self.mean_over_reachable(mdp, values), self.mean_over_reachable(mdp, &self.values)) {
            (Some(p), Some(o)) => FromValues::new(p, o),
            _ => start,
        };
        let mut counted = 0usize;
        let mut optimal = 0.0;
        for s in 0..mdp.num_states() {
            if !self.reachable[s] || mdp.is_terminal(s) {
                continue;
            }
            counted += 1;
            let best = self.values[s];
            let slack = OPTIMAL_ACTION_TOLERANCE * best.abs().max(1.0);
            policy.for_each(s, |a, w| {
                if self.q.get(s, a) >= best - slack {
                    optimal += w;
                }
            });
        }
        let optimal_action_share = if counted == 0 { 1.0 } else { optimal / counted as f64 };
        Grade {
            policy_value: start.policy_value,
            optimal_value: start.optimal_value,
            ratio: start.ratio,
            regret: start.regret,
            optimal_action_share,
            max_q_error: None,
            max_q_error_greedy: None,
            all_states,
            horizon: self.horizon,
            discount: self.discount,
            reachable_states: counted,
            reward_timing: mdp.reward_timing(),
        }
    }
}

/// Grade `q` on `mdp` under `horizon` (`None`: infinite; pass
/// [`default_horizon`] to use the environment's time limit).
pub fn grade_q_table(mdp: &Mdp, q: &QTable, horizon: Option<u32>) -> Result<Grade, PlanError> {
    Optimum::compute(mdp, horizon)?.grade_q_table(mdp, q)
}

/// Grade a policy on `mdp` under `horizon`.
pub fn grade_policy<'a>(mdp: &Mdp, policy: impl Into<PolicyRef<'a>>, horizon: Option<u32>) -> Result<Grade, PlanError> {
    Optimum::compute(mdp, horizon)?.grade_policy(mdp, policy)
}

/// The share of the argmax set of each row that is optimal (exposed for reports).
pub fn greedy_optimal_share(q_row: &[f64], q_star_row: &[f64], v_star: f64) -> f64 {
    let set = argmax_set(q_row, 0.0);
    let slack = OPTIMAL_ACTION_TOLERANCE * v_star.abs().max(1.0);
    set.iter().filter(|&&a| q_star_row[a] >= v_star - slack).count() as f64 / set.len() as f64
}
