//! What one `carrot predict` run is: a policy's values estimated from
//! experience by a prediction rule (`carrot_algos::prediction`), beside the
//! exact `V^π` (policy evaluation), with the RMS error over the
//! non-terminal states every K episodes, averaged over R runs, for every
//! configuration of a sweep over α, n and λ.
//!
//! A sweep is one call: each configuration (every α with every n for
//! n-step TD, every λ for TD(λ)) runs `runs` times, run `r` with the seed
//! `seed + r` (the same seeds for every configuration), each through the
//! one episode loop exactly as it would run alone. The RMS error of run `r`
//! after episode `k` is `sqrt(mean_s (V_k(s) - V^π(s))^2)` over the
//! non-terminal states; a curve is its mean over the runs (Sutton &
//! Barto's Example 6.2 and Figure 7.2 average the same way).

use carrot_algos::driver::{Budget, Run};
use carrot_algos::learners::{Traces, Visits};
use carrot_algos::planners::evaluate_exact;
use carrot_algos::prediction::{
    run_predictor, with_predictor, PredictSettings, Predicted, Predictor, WithPredictor, PREDICTORS,
};
use carrot_core::{CarrotRng, EnvSpec, Event, Mdp, MdpEnv, Observer, QTable, Schedule, TimeLimit};
use serde_json::{json, Value};

use crate::error::LabError;
use crate::options::{rngs, RngKind};
use crate::policy::LoadedPolicy;

/// The most points (configurations x checkpoints) a sweep keeps.
pub const MAX_SWEEP_POINTS: u64 = 10_000_000;

/// The most runs per configuration.
pub const MAX_RUNS: u64 = 1_000_000;

/// The options of a prediction run or sweep (`carrot predict`'s flags).
#[derive(Debug, Clone, PartialEq)]
pub struct PredictOptions {
    /// The rule: a name of [`PREDICTORS`].
    pub algorithm: String,
    /// The step sizes to try (empty: 0.1).
    pub alpha: Vec<Schedule>,
    /// The n of n-step TD to try (empty: 4).
    pub n: Vec<usize>,
    /// The λ of TD(λ) to try (empty: 0.9).
    pub lambda: Vec<f64>,
    /// First-visit Monte Carlo (every-visit otherwise).
    pub first_visit: bool,
    /// How TD(λ)'s traces grow.
    pub traces: Traces,
    /// The initial value of every state.
    pub initial_v: f64,
    /// γ (`None`: the model's).
    pub gamma: Option<f64>,
    /// Episodes per run.
    pub episodes: u64,
    /// Runs per configuration, averaged.
    pub runs: u64,
    /// The RMS error every K episodes (0: only at the end).
    pub metrics_every: u64,
    /// The estimate every K episodes, kept whole (0: none; one configuration only).
    pub snapshot_every: u64,
    /// The first run's seed.
    pub seed: u64,
    /// The random streams' kind.
    pub rng: RngKind,
}

impl Default for PredictOptions {
    /// TD(0), α 0.1, V0 = 0, 100 episodes, one run, seed 0.
    fn default() -> PredictOptions {
        PredictOptions {
            algorithm: "td0".into(),
            alpha: Vec::new(),
            n: Vec::new(),
            lambda: Vec::new(),
            first_visit: false,
            traces: Traces::Accumulating,
            initial_v: 0.0,
            gamma: None,
            episodes: 100,
            runs: 1,
            metrics_every: 0,
            snapshot_every: 0,
            seed: 0,
            rng: RngKind::Carrot,
        }
    }
}

/// One configuration of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Its settings.
    pub settings: PredictSettings,
    /// Whether the rule reads n (the output shows it).
    pub shows_n: bool,
    /// Whether the rule reads λ.
    pub shows_lambda: bool,
}

/// What one configuration gave, over its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigResult {
    /// The configuration.
    pub config: Config,
    /// `(episodes done, mean RMS error over the runs)`, from 0 episodes (the initial values) on,
    /// every K episodes and at the end; empty without exact values.
    pub curve: Vec<(u64, f64)>,
    /// The mean of the curve after the first episode on (Figure 7.2's measure
    /// with K = 1 over its 10 episodes); `None` without exact values.
    pub mean_rms: Option<f64>,
    /// The estimate at the end, averaged over the runs (0 at terminal states).
    pub values: Vec<f64>,
}

/// The estimate every K episodes ([`PredictOptions::snapshot_every`]), averaged over the runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshots {
    /// The episodes done at each snapshot: 0 (the initial values), K, 2K, ...
    pub episodes: Vec<u64>,
    /// `values[k * S + s]`: V(s) at snapshot k (0 at terminal states).
    pub values: Vec<f64>,
}

/// What a prediction run or sweep produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The estimate every K episodes, when asked for.
    pub snapshots: Option<Snapshots>,
    /// `V^π`, exactly (`None` for a time-dependent policy).
    pub exact: Option<Vec<f64>>,
    /// One per configuration, in the order α, then n, then λ.
    pub results: Vec<ConfigResult>,
    /// Episodes per run.
    pub episodes: u64,
    /// Runs per configuration.
    pub runs: u64,
}

impl Prediction {
    /// The result as JSON (what `carrot predict --json` prints, with the model's names).
    pub fn json(&self, m: &Mdp, algorithm: &str) -> Value {
        let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
        let configs: Vec<Value> = self
            .results
            .iter()
            .map(|r| {
                let mut c = json!({
                    "alpha": alpha_text(&r.config.settings.alpha),
                    "mean_rms": r.mean_rms.map_or(Value::Null, finite),
                    "final_rms": r.curve.last().map_or(Value::Null, |&(_, x)| finite(x)),
                    "values": r.values.iter().map(|&x| finite(x)).collect::<Vec<_>>(),
                });
                if r.config.shows_n {
                    c["n"] = json!(r.config.settings.n);
                }
                if r.config.shows_lambda {
                    c["lambda"] = json!(r.config.settings.lambda);
                }
                c
            })
            .collect();
        json!({
            "algorithm": algorithm,
            "episodes": self.episodes,
            "runs": self.runs,
            "states": m.state_names(),
            "exact": self.exact.as_ref().map(|v| v.iter().map(|&x| finite(x)).collect::<Vec<_>>()),
            "configs": configs,
        })
    }

    /// The curves as rows under [`CURVE_HEADER`] (what `--metrics` writes).
    pub fn rows(&self, algorithm: &str) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        for r in &self.results {
            let s = &r.config.settings;
            let n = if r.config.shows_n { s.n.to_string() } else { String::new() };
            let lambda = if r.config.shows_lambda { s.lambda.to_string() } else { String::new() };
            for &(episodes, rms) in &r.curve {
                rows.push(vec![
                    algorithm.to_string(),
                    alpha_text(&s.alpha),
                    n.clone(),
                    lambda.clone(),
                    episodes.to_string(),
                    self.runs.to_string(),
                    rms.to_string(),
                ]);
            }
        }
        rows
    }
}

/// A step size as the output shows it: a constant as its number, any other schedule as written.
pub fn alpha_text(a: &Schedule) -> String {
    match a.curve {
        carrot_core::Curve::Constant(v) => v.to_string(),
        _ => a.to_string(),
    }
}

/// The columns of a prediction metrics file: one row per configuration and checkpoint.
pub const CURVE_HEADER: [&str; 7] = ["algorithm", "alpha", "n", "lambda", "episodes", "runs", "rms"];

/// The configurations `opts` asks for, checked against what the rule reads.
pub fn configs(opts: &PredictOptions) -> Result<Vec<Config>, LabError> {
    let known: Vec<&'static str> = PREDICTORS.iter().map(|p| p.name).collect();
    let info = PREDICTORS.iter().find(|p| p.name == opts.algorithm).ok_or_else(|| LabError::UnknownAlgorithm {
        name: opts.algorithm.clone(),
        hint: carrot_core::suggest::did_you_mean(&opts.algorithm, &known),
        known: known.clone(),
    })?;
    let reads = |s: &str| info.settings.contains(&s);
    let not_read = |flag| LabError::NotRead { flag, algorithm: opts.algorithm.clone() };
    if !opts.n.is_empty() && !reads("n") {
        return Err(not_read("n"));
    }
    if !opts.lambda.is_empty() && !reads("lambda") {
        return Err(not_read("lambda"));
    }
    if opts.first_visit && !reads("visits") {
        return Err(not_read("first-visit"));
    }
    let d = PredictSettings::default();
    let alphas = if opts.alpha.is_empty() { vec![d.alpha] } else { opts.alpha.clone() };
    let ns = if opts.n.is_empty() { vec![d.n] } else { opts.n.clone() };
    let lambdas = if opts.lambda.is_empty() { vec![d.lambda] } else { opts.lambda.clone() };
    let mut out = Vec::new();
    for &alpha in &alphas {
        for &n in &ns {
            for &lambda in &lambdas {
                out.push(Config {
                    settings: PredictSettings {
                        alpha,
                        gamma: opts.gamma,
                        initial_v: opts.initial_v,
                        n,
                        lambda,
                        traces: opts.traces,
                        visits: if opts.first_visit { Visits::First } else { Visits::Every },
                    },
                    shows_n: reads("n"),
                    shows_lambda: reads("lambda"),
                });
            }
        }
    }
    Ok(out)
}

/// `sqrt(mean (v - exact)^2)` over the states where `counted`.
pub fn rms(v: &[f64], exact: &[f64], counted: &[bool]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for ((&a, &b), &c) in v.iter().zip(exact).zip(counted) {
        if c {
            sum += (a - b) * (a - b);
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Adds each checkpoint's RMS error into its slot; stops when the caller's observer says so.
struct Checkpoints<'a, O: ?Sized> {
    snap_every: u64,
    snaps: &'a mut [f64],
    exact: Option<&'a [f64]>,
    counted: &'a [bool],
    every: u64,
    last: u64,
    sums: &'a mut [f64],
    inner: &'a mut O,
}

impl<O: Observer + ?Sized> Checkpoints<'_, O> {
    fn slot(&self, episode: u64) -> Option<usize> {
        let done = episode + 1;
        self.exact?;
        if self.every > 0 && done.is_multiple_of(self.every) {
            return Some((done / self.every) as usize);
        }
        (done == self.last).then(|| self.sums.len() - 1)
    }
}

impl<O: Observer + ?Sized> Observer for Checkpoints<'_, O> {
    fn observe(&mut self, event: &Event) {
        self.inner.observe(event);
    }
    fn should_stop(&self) -> bool {
        self.inner.should_stop()
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.slot(episode).is_some() || (self.snap_every > 0 && (episode + 1).is_multiple_of(self.snap_every))
    }
    fn table(&mut self, episode: u64, q: &QTable) {
        if self.snap_every > 0 && (episode + 1).is_multiple_of(self.snap_every) {
            let (k, n) = (((episode + 1) / self.snap_every) as usize, q.rows());
            if let Some(row) = self.snaps.get_mut(k * n..(k + 1) * n) {
                for (x, v) in row.iter_mut().zip(q.values()) {
                    *x += v;
                }
            }
        }
        if let (Some(exact), Some(k)) = (self.exact, self.slot(episode)) {
            self.sums[k] += rms(q.values(), exact, self.counted);
        }
    }
}

/// The episodes done at each checkpoint: 0, K, 2K, ... and the last episode.
fn checkpoints(episodes: u64, every: u64) -> Vec<u64> {
    let mut at = vec![0];
    if let Some(k) = episodes.checked_div(every) {
        at.extend((1..=k).map(|k| k * every));
    }
    if at.last() != Some(&episodes) {
        at.push(episodes);
    }
    at
}

struct One<'a, 'm, O: ?Sized> {
    policy: &'a LoadedPolicy,
    env: &'a mut TimeLimit<MdpEnv<'m>>,
    run: &'a Run,
    rngs: (CarrotRng, CarrotRng),
    observer: Checkpoints<'a, O>,
}

impl<O: Observer + ?Sized> WithPredictor for One<'_, '_, O> {
    type Output = Result<Predicted, carrot_algos::prediction::PredictError>;
    fn run<L: Predictor>(mut self, p: L) -> Self::Output {
        let (a, e) = &mut self.rngs;
        run_predictor(p, self.policy, self.env, self.run, a, e, &mut self.observer)
    }
}

/// Estimate the values of `policy` in `m` under a time limit of `limit`
/// steps, for every configuration of `opts`; `observer` sees every
/// event and can stop the sweep (an interrupted sweep is
/// [`LabError::Interrupted`]).
pub fn predict<O: Observer + ?Sized>(
    m: &Mdp,
    policy: &LoadedPolicy,
    opts: &PredictOptions,
    limit: Option<u32>,
    observer: &mut O,
) -> Result<Prediction, LabError> {
    if opts.episodes == 0 || opts.runs == 0 {
        return Err(LabError::EmptyBudget);
    }
    if opts.runs > MAX_RUNS {
        return Err(LabError::TooManyRuns { runs: opts.runs, max: MAX_RUNS });
    }
    let configs = configs(opts)?;
    let at = checkpoints(opts.episodes, opts.metrics_every);
    let points = configs.len() as u64 * at.len() as u64;
    if points > MAX_SWEEP_POINTS {
        return Err(LabError::SweepTooLarge {
            configs: configs.len(),
            checkpoints: at.len() as u64,
            max: MAX_SWEEP_POINTS,
        });
    }
    let snap_count = opts.episodes.checked_div(opts.snapshot_every).map(|k| k + 1);
    if let Some(k) = snap_count {
        if configs.len() > 1 {
            return Err(LabError::SnapshotsOfASweep { configs: configs.len() });
        }
        if k.saturating_mul(m.num_states() as u64) > carrot_core::qtable::MAX_CELLS as u64 {
            let max = carrot_core::qtable::MAX_CELLS as u64;
            return Err(LabError::SnapshotsTooLarge { snapshots: k, states: m.num_states(), max });
        }
    }
    let mut snaps = vec![0.0; snap_count.unwrap_or(0) as usize * m.num_states()];
    let exact = match policy.stationary() {
        Some(p) => Some(evaluate_exact(m, p, opts.gamma)?.values),
        None => None,
    };
    let counted: Vec<bool> = (0..m.num_states()).map(|s| !m.is_terminal(s)).collect();
    let spec = EnvSpec::of(m);
    let run = Run::new(Budget::Episodes(opts.episodes));
    let mut results = Vec::with_capacity(configs.len());
    for config in configs {
        let mut sums = vec![0.0; at.len()];
        let mut values = vec![0.0; m.num_states()];
        for r in 0..opts.runs {
            let mut env = TimeLimit::with_limit(MdpEnv::new(m), limit);
            let one = One {
                policy,
                env: &mut env,
                run: &run,
                rngs: rngs(opts.seed.wrapping_add(r), opts.rng),
                observer: Checkpoints {
                    snap_every: opts.snapshot_every,
                    snaps: &mut snaps,
                    exact: exact.as_deref(),
                    counted: &counted,
                    every: opts.metrics_every,
                    last: opts.episodes,
                    sums: &mut sums,
                    inner: observer,
                },
            };
            let out = with_predictor(&opts.algorithm, &config.settings, &spec, one)
                .and_then(|r| r)
                .map_err(LabError::Predict)?;
            if out.summary.stop == carrot_algos::driver::Stop::Observer {
                return Err(LabError::Interrupted {
                    episodes: out.summary.episodes,
                    steps: out.summary.steps,
                    asked: Vec::new(),
                    kept: Vec::new(),
                });
            }
            for (s, v) in values.iter_mut().zip(&out.values) {
                *s += v;
            }
        }
        let runs = opts.runs as f64;
        let curve = match &exact {
            Some(exact) => {
                sums[0] = runs * rms(&vec![opts.initial_v; m.num_states()], exact, &counted);
                at.iter().zip(&sums).map(|(&e, &s)| (e, s / runs)).collect::<Vec<_>>()
            }
            None => Vec::new(),
        };
        let after: Vec<f64> = curve.iter().filter(|(e, _)| *e > 0).map(|&(_, x)| x).collect();
        let mean_rms = (!after.is_empty()).then(|| after.iter().sum::<f64>() / after.len() as f64);
        // A terminal state is worth 0; its entry is never read, so it keeps its initial value: show 0.
        for (s, v) in values.iter_mut().enumerate() {
            *v = if counted[s] { *v / runs } else { 0.0 };
        }
        results.push(ConfigResult { config, curve, mean_rms, values });
    }
    let snapshots = snap_count.map(|k| {
        let n = m.num_states();
        for (i, x) in snaps.iter_mut().enumerate() {
            let s = i % n;
            // the initial values were never snapshotted: row 0 is them; a terminal state is worth 0
            *x = if !counted[s] {
                0.0
            } else if i < n {
                opts.initial_v
            } else {
                *x / opts.runs as f64
            };
        }
        Snapshots { episodes: (0..k).map(|j| j * opts.snapshot_every).collect(), values: snaps }
    });
    Ok(Prediction { snapshots, exact, results, episodes: opts.episodes, runs: opts.runs })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_every_k_episodes_from_zero_and_the_last_one() {
        assert_eq!(checkpoints(10, 1), (0..=10).collect::<Vec<_>>());
        assert_eq!(checkpoints(10, 4), vec![0, 4, 8, 10]);
        assert_eq!(checkpoints(10, 0), vec![0, 10]);
    }

    #[test]
    fn example_6_2_td0_from_one_half_gets_closer_to_the_true_values_and_the_sweep_is_reproducible() {
        let m = carrot_envs::make("random-walk").unwrap();
        let p = LoadedPolicy::uniform(7, 2).unwrap();
        let opts = PredictOptions {
            alpha: vec![Schedule::constant(0.1), Schedule::constant(0.05)],
            initial_v: 0.5,
            episodes: 100,
            runs: 20,
            metrics_every: 10,
            ..PredictOptions::default()
        };
        let out = predict(&m, &p, &opts, None, &mut ()).unwrap();
        let exact = out.exact.as_ref().unwrap();
        for (k, v) in exact.iter().enumerate().take(6).skip(1) {
            assert!((v - k as f64 / 6.0).abs() < 1e-12);
        }
        assert_eq!(out.results.len(), 2);
        let c = &out.results[0].curve;
        assert_eq!(c.len(), 11);
        // The initial values 0.5 are off by sqrt((4+1+0+1+4)/36/5) = 0.2357.
        assert!((c[0].1 - (10.0f64 / 180.0).sqrt()).abs() < 1e-12, "{c:?}");
        assert!(c[10].1 < 0.15, "{c:?}");
        assert_eq!(out, predict(&m, &p, &opts, None, &mut ()).unwrap());
        let e = predict(&m, &p, &PredictOptions { n: vec![2], ..opts.clone() }, None, &mut ()).unwrap_err();
        assert!(matches!(e, LabError::NotRead { flag: "n", .. }), "{e}");
    }
}
