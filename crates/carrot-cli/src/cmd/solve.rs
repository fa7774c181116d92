//! `carrot solve`: plan V*, Q* and an optimal policy on an explicit model,
//! by value iteration (Jacobi or Gauss-Seidel), policy iteration, modified
//! policy iteration, or backward induction under a finite horizon.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use carrot_algos::planners::{FiniteHorizon, Planner, Stop, StoppingRule};
use carrot_core::{Mdp, QTable, RewardTiming};
use serde_json::{json, Map, Value};

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::{choice, ModelOpts, ProgressKind};
use crate::horizon::{parse_horizon, HorizonArg};
use crate::output::{self, Progress};
use carrot_lab::grading::finite;
use carrot_lab::planning::{Criterion, PlanMethod as Method, PlanSettings};
use carrot_lab::pomdp::BeliefMethod;

const SOLVE_EXAMPLES: &str = "\
Examples:
  carrot solve delivery-grid                          V*, Q* and the optimal policy on the grid
  carrot solve delivery-grid --method pi --out q_star.csv --values v.csv --policy policy.csv
  carrot solve FrozenLake-v1 --horizon 100 --json     the optimum within the 100-step time limit
  carrot solve FrozenLake8x8-v1 --horizon limit       the same, with the environment's own time limit
  carrot solve model.npz.toml --method gs --tolerance 1e-10 --progress json
  carrot solve forest:states=3 --method pi
  carrot solve examples/tiger.POMDP --alpha tiger.alpha   plan over beliefs: bounds at the start belief
  carrot solve examples/tiger.POMDP --fully-observed      the MDP's answer, an upper bound

A model whose outcomes carry percepts (a .POMDP file with observations, a course file with percepts)
is solved over beliefs: the agent senses percepts, not the state. --belief-method hsvi (the
default) refines a lower bound (α-vectors) and an upper bound (sawtooth over the fast informed
bound) until their gap at the start belief is at most --gap, or --time-budget or --max-iterations
ends (then exit code 5 unless --allow-unconverged); pbvi, exact (incremental pruning), fib and qmdp
are the others. The report gives both bounds, the gap and why it stopped; --alpha writes the lower
bound's vectors (the policy) in pomdp-solve's .alpha format. See docs/pomdp.md.

Methods: auto (the default: vi, or span on a model of 100,000 states or more with 0 < γ < 1 whose
episodes never end; the report says so), vi (value iteration, Jacobi sweeps, parallel), gs (value
iteration, Gauss-Seidel sweeps), pi (policy iteration, exact evaluation), mpi (modified policy
iteration, --sweeps partial sweeps), span (value iteration stopped by the span rule, Puterman
6.6.3: when the span of a sweep's change, max - min, is below T (1-γ)/γ, MacQueen's bounds put V*
within T/2 of their midpoint, which span reports; 0 < γ < 1 only). With 0 < γ < 1, vi/gs/mpi stop
on the first sweep with residual < T (1-γ)/(2γ), which guarantees ||V - V*|| <= T/2. Both rules
give that guarantee; the span rule gets there in far fewer sweeps where values rise together (29
sweeps instead of 427 on a random 1M-state model at γ = 0.95): use it on large models. With γ = 1
there is no such bound: they stop when the residual is below T and the estimated distance still to
go, residual·ρ/(1-ρ) with ρ the ratio of the last two residuals, is below T too (an estimate; the
residual alone stops 40x T away from V* on FrozenLake-v1). The report says which rule was used. A
model whose values diverge (γ = 1 and a reward cycle that never ends) is an error (exit code 1),
never an endless loop. A run that reaches --max-iterations before its stopping rule writes its
results, says \"stopped at the iteration limit\" with the residual and the bound on ||V - V*|| it
gives (γ/(1-γ)·residual), and exits with code 5 unless --allow-unconverged. See
docs/algorithms.md.

Values are reported in the model's own reward convention: V(s) = max_a Σ P(s'|s,a) [R(s') + γ V(s')]
when rewards are paid on entering a state (the default), Russell & Norvig's utilities
U(s) = R(s) + γ V(s) when the model declares `reward_paid: for_being_in` (robot-nav does). Q is the
same number in both: Q(s,a) = Σ P(s'|s,a) [R(s') + γ V(s')] = Σ P(s'|s,a) U(s').

Without --horizon the problem is the infinite-horizon one: a time limit is ignored (it truncates,
it does not change the dynamics). With --horizon H the optimum is over the first H steps, by
backward induction, and the optimal policy depends on the time step t = 0..H-1; then --out and
--values write Q_0 and V_0 (the whole horizon ahead), and --policy writes one column per time
step: CSV `state,t0,t1,...` (the action name to take in each state after t steps), or JSON
{\"state\": [action at t0, action at t1, ...]}.

Files by extension. --out: .csv (state,<actions>), .json (with metadata) or .npy (S x A float64).
--values: .csv (state,value), .json ({\"states\": [...], \"values\": [...]}) or .npy (S float64).
--policy: .csv (state,action) or .json ({\"state\": \"action\"}), in state order.

--criterion average plans for the long-run average reward per step of a continuing model (no
terminal state, no outcome that ends an episode): relative value iteration with the aperiodicity
transformation (τ = 1/2, so periodic models converge too) reports the gain ρ (the optimal average
reward, the same from every state of a unichain model) and the bias h, relative to the start state
(h(start) = 0: h(s) is the extra total reward of starting in s), with Q(s,a) = r(s,a) + Σ P h - ρ
and its greedy policy. It stops when the bounds on the gain are within T (the gain is then within
T/2). --method pi is policy iteration for the average reward instead (exact evaluation of each
policy's gain and bias, greedy improvement; every policy it meets must be unichain). A model with
two sets of states that no action leaves is multichain, an error; so is one whose bounds stop
closing. `carrot solve forest --criterion average` gives pymdptoolbox's 3.24.";

/// `carrot solve`.
#[derive(Debug, clap::Args)]
#[command(after_help = SOLVE_EXAMPLES)]
pub struct SolveArgs {
    /// The environment (an explicit model: a built-in or a model file).
    #[arg(value_name = "ENV")]
    pub env: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// The planner.
    #[arg(long, value_parser = choice(Method::ALL), default_value_t)]
    pub method: Method,
    /// What to optimise: the discounted return, or the average reward per step (gain and bias).
    #[arg(long, value_parser = choice(Criterion::ALL), default_value_t)]
    pub criterion: Criterion,
    /// ε: with γ < 1 the result is guaranteed within ε of V* (vi, gs, mpi).
    #[arg(long, value_name = "T", default_value_t = carrot_algos::planners::DEFAULT_TOLERANCE, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Budget of sweeps (vi, gs, mpi) or improvement steps (pi); on a model with percepts, of the
    /// belief solver's trials (hsvi), rounds (pbvi) or epochs (exact).
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<u64>,
    /// Exit 0 when the budget runs out before the stopping rule (otherwise exit code 5).
    #[arg(long)]
    pub allow_unconverged: bool,
    /// Partial evaluation sweeps per step of modified policy iteration.
    #[arg(long, value_name = "M", default_value_t = carrot_algos::planners::DEFAULT_MPI_SWEEPS)]
    pub sweeps: u32,
    /// Plan over the first H steps by backward induction (`limit`: the environment's time limit).
    #[arg(long, value_name = "H", value_parser = parse_horizon)]
    pub horizon: Option<HorizonArg>,
    /// Discount γ in [0, 1] [default: the environment's].
    #[arg(long, visible_alias = "gamma", value_name = "G", allow_negative_numbers = true)]
    pub discount: Option<f64>,
    /// Write Q* here (.csv, .json or .npy); Q_0 with --horizon.
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write V* here (.csv, .json or .npy); V_0 with --horizon.
    #[arg(long, value_name = "FILE")]
    pub values: Option<PathBuf>,
    /// Write the optimal policy here, state names to action names (.csv or .json).
    #[arg(long, value_name = "FILE")]
    pub policy: Option<PathBuf>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Progress reporting on stderr (one line per sweep with `json`).
    #[arg(long, value_enum, default_value_t)]
    pub progress: ProgressKind,
    /// Digits after the decimal point in the report.
    #[arg(long, default_value_t = 3)]
    pub precision: usize,
    /// On a model with percepts, plan as if the agent saw the state: the MDP's answer, an upper
    /// bound on the value over beliefs.
    #[arg(long)]
    pub fully_observed: bool,
    /// The belief solver, on a model with percepts.
    #[arg(long, value_name = "METHOD", value_parser = choice(BeliefMethod::ALL), default_value_t)]
    pub belief_method: BeliefMethod,
    /// On a model with percepts: stop when the upper minus the lower bound at the start belief is at most G.
    #[arg(long, value_name = "G", default_value_t = carrot_lab::pomdp::DEFAULT_GAP)]
    pub gap: f64,
    /// On a model with percepts: the belief solver's time budget.
    #[arg(long, value_name = "SECONDS", default_value_t = carrot_lab::pomdp::DEFAULT_SECONDS)]
    pub time_budget: f64,
    /// On a model with percepts: write the lower bound's α-vectors (the policy) here, in pomdp-solve's
    /// .alpha format.
    #[arg(long, value_name = "FILE")]
    pub alpha: Option<PathBuf>,
}

/// Largest model whose tables the text report prints in full.
const PRINT_LIMIT: usize = 100;

/// What a solve produced, whatever the planner.
struct Planned {
    method: String,
    discount: f64,
    horizon: Option<u32>,
    values: Vec<f64>,
    q: QTable,
    /// Why `--method auto` chose what it did, when it was not plain vi.
    chosen: Option<String>,
    /// Stationary policy, or the policy at t = 0 under a horizon.
    policy: Vec<usize>,
    /// `actions[t][s]` under a horizon.
    timed: Option<Vec<Vec<usize>>>,
    iterations: u64,
    residual: Option<f64>,
    termination: &'static str,
    start_value: f64,
    /// The gain under the average-reward criterion (`values` is then the bias).
    gain: Option<f64>,
}

fn termination(t: Stop) -> &'static str {
    match t {
        Stop::Converged(_) => "converged",
        Stop::MaxIterations => "max-iterations",
        Stop::Exact => "exact",
    }
}

pub fn run(args: SolveArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    if m.num_percepts().is_some() && !args.fully_observed {
        return solve_beliefs(&args, &m);
    }
    if !(args.tolerance > 0.0 && args.tolerance.is_finite()) {
        return Err(CliError::usage(format!("--tolerance must be positive, found {}", args.tolerance)));
    }
    let horizon = args.horizon.and_then(|h| h.resolve(&m));
    carrot_lab::grading::check_horizon(&m, horizon).map_err(carrot_lab::LabError::from)?;
    // Refuse unwritable file names before the work, not after it.
    if let Some(p) = &args.out {
        crate::error::written(carrot_formats::qtable_io::table_format(p))?;
    }
    for (p, exts) in [(&args.values, &["csv", "json", "npy"][..]), (&args.policy, &["csv", "json"][..])] {
        if let Some(p) = p {
            if !exts.contains(&extension(p).as_str()) {
                return Err(CliError::usage(format!(
                    "{}: expected a file name ending in .{}",
                    p.display(),
                    exts.join(", .")
                )));
            }
        }
    }
    let outputs: Vec<(&str, &std::path::Path)> =
        [("--out", &args.out), ("--values", &args.values), ("--policy", &args.policy)]
            .into_iter()
            .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
            .collect();
    carrot_formats::atomic::check_outputs(&outputs)?;
    if args.horizon == Some(HorizonArg::Limit) && horizon.is_none() {
        eprintln!("note: {} has no time limit; solving the infinite-horizon problem", args.env);
    }
    if args.criterion == Criterion::Average {
        for (given, flag) in [(horizon.is_some(), "--horizon"), (args.discount.is_some(), "--discount")] {
            if given {
                return Err(CliError::usage(format!(
                    "{flag} does not apply to --criterion average (the long-run average: no discount, no horizon)"
                )));
            }
        }
    }
    let (method, mut chosen) = args.method.resolve(&m, args.discount.unwrap_or(m.discount()));
    let args = SolveArgs { method, ..args };
    let progress_kind =
        if args.json && args.progress == ProgressKind::Auto { ProgressKind::None } else { args.progress };
    let started = Instant::now();
    let planned = match horizon {
        Some(h) => {
            let fh = FiniteHorizon { horizon: h, discount: args.discount, keep_all_q: false }
                .solve(&m, &mut ())
                .map_err(|e| CliError::plan(&args.env, e))?;
            let start_value = fh.start_value(&m);
            Planned {
                method: "backward induction".into(),
                chosen: None,
                discount: fh.discount,
                horizon: Some(h),
                policy: fh.policy.0,
                timed: fh.timed.map(|t| t.policy.0),
                values: fh.values,
                q: fh.q,
                iterations: fh.iterations,
                residual: None,
                termination: termination(fh.stop),
                start_value,
                gain: None,
            }
        }
        None => {
            let mut progress = Progress::new(progress_kind, args.max_iterations, "sweeps");
            let settings = PlanSettings {
                tolerance: Some(args.tolerance),
                max_iterations: args.max_iterations,
                sweeps: Some(args.sweeps),
                discount: args.discount,
            };
            let (name, result) = match args.criterion {
                Criterion::Average => (
                    carrot_lab::planning::average_title(args.method),
                    carrot_lab::planning::solve_average(&m, args.method, &settings, &mut progress),
                ),
                Criterion::Discounted => (args.method.title(), args.method.solve(&m, &settings, &mut progress)),
            };
            progress.finish();
            let sol = result.map_err(|e| CliError::plan(&args.env, e))?;
            let start_value = sol.start_value(&m);
            Planned {
                method: name.into(),
                chosen: chosen.take(),
                discount: sol.discount,
                horizon: None,
                policy: sol.policy.0,
                timed: None,
                values: sol.values,
                q: sol.q,
                iterations: sol.iterations,
                residual: Some(sol.residual),
                termination: termination(sol.stop),
                start_value,
                gain: sol.gain,
            }
        }
    };
    let secs = started.elapsed().as_secs_f64();
    // Report V in the model's own convention (U = R + γV when rewards are paid for being in a state).
    let mut planned = planned;
    if planned.gain.is_none() {
        planned.values = m.values_in_convention(planned.discount, &planned.values);
    }
    planned.start_value = carrot_algos::planners::start_value(&m, &planned.values);
    let unconverged = (planned.termination == "max-iterations").then(|| stop_text(&args, &planned));
    if let (Some(t), true) = (&unconverged, args.allow_unconverged) {
        eprintln!("warning: {}: {t} (--allow-unconverged)", args.env);
    }
    let meta = metadata(&args, &m, &planned);
    if let Some(p) = &args.out {
        crate::error::written(carrot_formats::qtable_io::write_qtable(p, &planned.q, &meta))?;
    }
    if let Some(p) = &args.values {
        crate::error::written(carrot_formats::values::write_values(p, m.state_names(), &planned.values, &meta))?;
    }
    if let Some(p) = &args.policy {
        match &planned.timed {
            Some(t) => write_timed_policy(p, m.state_names(), m.action_names(), t)?,
            None => {
                let names: Vec<String> = planned.policy.iter().map(|&a| m.action_names()[a].clone()).collect();
                crate::error::written(carrot_formats::qtable_io::write_policy(p, m.state_names(), &names))?;
            }
        }
    }
    if args.json {
        let mut v = Value::Object(meta);
        if m.num_percepts().is_some() {
            v["fully_observed"] = json!(true);
            v["start_value_is"] = json!("an upper bound on the value over beliefs");
        }
        v["seconds"] = json!(secs);
        v["start_value"] = finite(planned.start_value);
        v["states"] = json!(m.state_names());
        v["actions"] = json!(m.action_names());
        v["values"] = Value::Array(planned.values.iter().map(|&x| finite(x)).collect());
        v["q"] = Value::Array(
            (0..planned.q.rows())
                .map(|s| Value::Array(planned.q.row(s).iter().map(|&x| finite(x)).collect()))
                .collect(),
        );
        v["policy"] = json!(planned.policy.iter().map(|&a| m.action_names()[a].as_str()).collect::<Vec<_>>());
        if let Some(t) = &planned.timed {
            v["timed_policy"] = json!(t
                .iter()
                .map(|row| row.iter().map(|&a| m.action_names()[a].as_str()).collect::<Vec<_>>())
                .collect::<Vec<_>>());
        }
        output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()))?;
    } else {
        output::print(&report(&m, &args, &planned, secs))?;
    }
    match unconverged {
        Some(t) if !args.allow_unconverged => Err(CliError::unconverged(format!(
            "{}: {t}; the results above are not converged (raise --max-iterations, or pass --allow-unconverged \
             to accept them)",
            args.env
        ))),
        _ => Ok(()),
    }
}

/// The stopping rule of `args.method` at discount `gamma`, as the report and the JSON say it.
fn stopping_rule(args: &SolveArgs, gamma: f64) -> String {
    if args.criterion == Criterion::Average && args.method == Method::Pi {
        return "exact evaluation of each policy's gain and bias; stops when no action changes".to_string();
    }
    if args.criterion == Criterion::Average {
        return format!(
            "bounds on the gain within ε = {:.1e} (span of a sweep's change < τε, τ = 1/2), so |ρ - gain| < ε/2",
            args.tolerance
        );
    }
    match args.method {
        Method::Span => format!(
            "span of the change < ε(1-γ)/γ = {:.2e}; V is MacQueen's midpoint, so ||V - V*|| < ε/2 = {:.1e}",
            args.tolerance * (1.0 - gamma) / gamma,
            args.tolerance / 2.0
        ),
        _ => StoppingRule::describe(args.tolerance, gamma),
    }
}

/// "stopped at the iteration limit (50 sweeps), residual 8.1e-2, bound ||V - V*|| <= 1.5e0".
fn stop_text(args: &SolveArgs, p: &Planned) -> String {
    let what = if args.method == Method::Pi { "improvement steps" } else { "sweeps" };
    let residual = p.residual.unwrap_or(f64::NAN);
    let bound = match (args.method, StoppingRule::error_bound(p.discount, residual)) {
        (Method::Pi, _) => "the policy was still changing".to_string(),
        (_, Some(b)) => format!("bound ||V - V*|| <= γ/(1-γ)·residual = {b:.1e}"),
        (_, None) => "no bound on ||V - V*|| at γ = 1".to_string(),
    };
    format!("stopped at the iteration limit ({} {what}), residual {residual:.1e}, {bound}", p.iterations)
}

fn metadata(args: &SolveArgs, model: &Mdp, p: &Planned) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("carrot_version".into(), json!(env!("CARGO_PKG_VERSION")));
    m.insert("env".into(), json!(args.env));
    let method = match (p.horizon, args.method) {
        (None, Method::Pi) if p.gain.is_some() => "policy-iteration-average",
        _ if p.gain.is_some() => "relative-value-iteration",
        (Some(_), _) => "backward-induction",
        (None, Method::Auto) => Method::Vi.name(),
        (None, method) => method.name(),
    };
    m.insert("algorithm".into(), json!(method));
    m.insert("discount".into(), json!(p.discount));
    if let Some(g) = p.gain {
        m.insert("criterion".into(), json!(Criterion::Average.name()));
        m.insert("gain".into(), finite(g));
    }
    if let Some(why) = &p.chosen {
        m.insert("method_chosen".into(), json!(why));
    }
    m.insert("horizon".into(), json!(p.horizon));
    if p.horizon.is_none() {
        m.insert("tolerance".into(), json!(args.tolerance));
        if args.method != Method::Pi {
            m.insert("stopping_rule".into(), json!(stopping_rule(args, p.discount)));
            let bound = p.residual.and_then(|r| StoppingRule::error_bound(p.discount, r));
            m.insert("error_bound".into(), bound.map_or(Value::Null, finite));
        }
    }
    m.insert("iterations".into(), json!(p.iterations));
    m.insert("residual".into(), p.residual.map_or(Value::Null, finite));
    m.insert("termination".into(), json!(p.termination));
    m.insert("reward_paid".into(), json!(model.reward_timing().name()));
    m
}

fn report(m: &Mdp, args: &SolveArgs, p: &Planned, secs: f64) -> String {
    let mut out = String::new();
    let prec = args.precision;
    let _ = write!(out, "carrot solve {}: {}, discount {}", args.env, p.method, p.discount);
    match p.horizon {
        Some(h) => {
            let _ = writeln!(out, ", horizon {h} steps (exact) in {secs:.3} s");
        }
        None if p.termination == "max-iterations" => {
            let _ = writeln!(out, ", {} in {secs:.3} s", stop_text(args, p));
        }
        None => {
            let what = if args.method == Method::Pi { "improvement steps" } else { "sweeps" };
            let _ = writeln!(
                out,
                ", {} after {} {what} (residual {:.3e}) in {secs:.3} s",
                p.termination,
                p.iterations,
                p.residual.unwrap_or(0.0)
            );
        }
    }
    if p.horizon.is_none() && args.method != Method::Pi {
        let _ = writeln!(out, "stopping rule: {}", stopping_rule(args, p.discount));
    }
    if let Some(why) = &p.chosen {
        let _ = writeln!(out, "{why}");
    }
    let utilities = m.reward_timing() == RewardTiming::ForBeingIn;
    if utilities {
        let _ = writeln!(
            out,
            "rewards are paid for being in a state (reward_paid: for_being_in): values are the utilities \
             U(s) = R(s) + γ max_a Q(s,a), with Q(s,a) = Σ P(s'|s,a) U(s')"
        );
    }
    let horizon_note = match (p.horizon, m.max_steps()) {
        (None, Some(t)) => {
            format!(" (infinite horizon; the environment's time limit is {t} steps: `--horizon limit` plans within it)")
        }
        (Some(h), _) => format!(" (V_0: the first {h} steps)"),
        _ => String::new(),
    };
    match p.gain {
        Some(g) => {
            let _ = writeln!(
                out,
                "gain ρ = {g:.9} (the optimal average reward per step); values are the bias h, h(start) = 0"
            );
        }
        None => {
            let _ = writeln!(out, "start value {:.6}{horizon_note}", p.start_value);
        }
    }
    if let Some(n) = m.num_percepts() {
        let _ = writeln!(
            out,
            "fully observed (--fully-observed): the agent is taken to see the state, not its {n} percepts, so this is \
             an upper bound on the value over beliefs (without --fully-observed, `carrot solve` plans over beliefs)"
        );
    }
    if m.num_states() <= PRINT_LIMIT {
        let label = match (p.horizon.is_some(), utilities) {
            _ if p.gain.is_some() => "h (bias, relative to the start state)",
            (true, false) => "V_0",
            (true, true) => "U_0",
            (false, false) => "V*",
            (false, true) => "U* (utilities, Russell & Norvig's convention)",
        };
        let _ = writeln!(out, "\n{label}");
        let w = m.state_names().iter().map(|n| n.chars().count()).max().unwrap_or(0).max(5);
        let _ = writeln!(out, "{:<w$}  value", "state");
        for (n, v) in m.state_names().iter().zip(&p.values) {
            let _ = writeln!(out, "{n:<w$}  {v:.prec$}");
        }
        let q_label = match (p.horizon, p.gain) {
            (Some(_), _) => "Q_0",
            (None, Some(_)) => "Q(s,a) = r(s,a) + Σ P(s'|s,a) h(s') - ρ",
            (None, None) => "Q*",
        };
        let _ = writeln!(out, "\n{q_label}");
        out.push_str(&carrot_report::qtable(&p.q, prec));
        let title = if p.horizon.is_some() { "Optimal policy at t = 0" } else { "Optimal policy" };
        let _ = writeln!(out, "\n{title} (ties to the first action)");
        out.push_str(&match m.layout() {
            Some(l) => carrot_report::policy_grid(l, &p.policy, m.terminal_states(), m.action_names()),
            None => carrot_report::policy_list(m.state_names(), &p.policy, m.terminal_states(), m.action_names()),
        });
    } else {
        let _ = writeln!(
            out,
            "\n({} states: the tables are not printed; write them with --out, --values and --policy)",
            m.num_states()
        );
    }
    for (flag, p) in [("Q", &args.out), ("V", &args.values), ("policy", &args.policy)] {
        if let Some(p) = p {
            let _ = writeln!(out, "wrote {flag} to {}", p.display());
        }
    }
    out
}

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

/// Write a time-dependent policy: CSV `state,t0,...,t{H-1}` with one action
/// name per cell, or JSON `{"state": [action at t0, ...]}` in state order.
pub fn write_timed_policy(path: &Path, states: &[String], actions: &[String], timed: &[Vec<usize>]) -> Result<()> {
    let name = |a: usize| actions.get(a).map_or("?", |n| n.as_str());
    let text = match extension(path).as_str() {
        "csv" => {
            let mut o = String::from("state");
            for t in 0..timed.len() {
                let _ = write!(o, ",t{t}");
            }
            o.push('\n');
            for (s, sn) in states.iter().enumerate() {
                o.push_str(&carrot_formats::values::csv_field(sn));
                for row in timed {
                    o.push(',');
                    o.push_str(&carrot_formats::values::csv_field(name(row[s])));
                }
                o.push('\n');
            }
            o
        }
        "json" => {
            let items: Vec<String> = states
                .iter()
                .enumerate()
                .map(|(s, sn)| {
                    let acts: Vec<String> = timed.iter().map(|row| json!(name(row[s])).to_string()).collect();
                    format!("  {}: [{}]", json!(sn), acts.join(", "))
                })
                .collect();
            format!("{{\n{}\n}}\n", items.join(",\n"))
        }
        other => {
            return Err(CliError::usage(format!(
                "{}: expected a policy file ending in .csv or .json, found {}",
                path.display(),
                if other.is_empty() { "no extension".to_string() } else { format!("\".{other}\"") }
            )))
        }
    };
    crate::error::written(carrot_formats::qtable_io::write_atomic(path, text.as_bytes()))
}

/// `carrot solve` on a model with percepts: a belief solver's bounds at the start belief.
fn solve_beliefs(args: &SolveArgs, m: &Mdp) -> Result<()> {
    if args.horizon.is_some() {
        return Err(CliError::usage(format!(
            "{}: --horizon on a model with percepts: the belief solvers plan over the infinite horizon (pass \
             --fully-observed for the finite-horizon MDP answer)",
            args.env
        )));
    }
    for (flag, given) in
        [("--out", args.out.is_some()), ("--values", args.values.is_some()), ("--policy", args.policy.is_some())]
    {
        if given {
            return Err(CliError::usage(format!(
                "{}: {flag} writes the fully observed answer (over states), and the model has percepts: pass \
                 --fully-observed for it, or --alpha for the policy over beliefs",
                args.env
            )));
        }
    }
    if args.method != Method::Auto {
        return Err(CliError::usage(format!(
            "{}: --method chooses an MDP planner, and the model has percepts: pass --fully-observed to use it, or \
             --belief-method to choose the belief solver",
            args.env
        )));
    }
    if args.criterion == Criterion::Average {
        return Err(CliError::usage(format!(
            "{}: --criterion average plans over states, and the model has percepts: pass --fully-observed for the \
             average reward of the fully observed model (the belief solvers plan for the discounted return)",
            args.env
        )));
    }
    for (flag, v) in [("--gap", args.gap), ("--time-budget", args.time_budget)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(CliError::usage(format!("{flag} must be positive, found {v}")));
        }
    }
    let settings = carrot_lab::pomdp::BeliefSettings {
        method: args.belief_method,
        gap: args.gap,
        seconds: args.time_budget,
        max_iterations: args.max_iterations,
        discount: args.discount,
        tolerance: args.tolerance,
    };
    // The first Ctrl-C stops the solver within a step, with the bounds it holds.
    crate::interrupt::install();
    let r = carrot_lab::pomdp::solve_interruptible(m, &settings, Some(crate::interrupt::flag()))?;
    let interrupted = r.stop == carrot_algos::pomdp::PomdpStop::Interrupted;
    if let (Some(p), false) = (&args.alpha, interrupted) {
        crate::error::written(carrot_formats::alpha::write_alpha(p, &r.alpha_vectors()))?;
    }
    if args.json {
        let mut v = r.to_json();
        v["env"] = json!(args.env);
        v["carrot_version"] = json!(env!("CARGO_PKG_VERSION"));
        output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()))?;
    } else {
        let mut text = r.text(&args.env, args.precision);
        if let (Some(p), false) = (&args.alpha, interrupted) {
            let _ = writeln!(text, "wrote α-vectors to {}", p.display());
        }
        output::print(&text)?;
    }
    if interrupted {
        let kept = args.alpha.as_ref().map_or(String::new(), |p| format!("; {} was not written", p.display()));
        return Err(CliError::interrupted(format!("{}: {}{kept}", args.env, r.stop_text())));
    }
    if r.unconverged() && !args.allow_unconverged {
        return Err(CliError::unconverged(format!(
            "{}: {}; the bounds above hold but are wider than --gap (raise --time-budget or --max-iterations, or pass \
             --allow-unconverged to accept them)",
            args.env,
            r.stop_text()
        )));
    }
    Ok(())
}
