//! Known numbers, cross-checks between planners, and failure modes.

use carrot_core::{Event, Mdp, MdpBuilder, OutcomeSpec, QTable, TabularPolicy, TimedPolicy};
use carrot_envs::generate::{forest, random};
use proptest::prelude::*;

use super::*;
use crate::evaluation::grade::{grade_q_table, Optimum};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The refresher's Bellman-expectation exercise: s -> s' (0.4, reward 10),
/// s -> s'' (0.6, reward 2), v(s') = 5, v(s'') = 3, γ = 0.5. The values of
/// s' and s'' are fixed by one rewarded step into an absorbing terminal.
fn bellman_exercise() -> Mdp {
    let mut b = MdpBuilder::new(4, 1);
    b.outcome(0, 0, OutcomeSpec::new(1, 0.4, 10.0))
        .outcome(0, 0, OutcomeSpec::new(2, 0.6, 2.0))
        .outcome(1, 0, OutcomeSpec::new(3, 1.0, 5.0))
        .outcome(2, 0, OutcomeSpec::new(3, 1.0, 3.0))
        .terminal(3)
        .discount(0.5);
    b.build().unwrap()
}

#[test]
fn bellman_exercise_gives_7_1() {
    let m = bellman_exercise();
    let pi = TabularPolicy(vec![0; 4]);
    let v = evaluate_exact(&m, &pi, None).unwrap().values;
    assert!(close(v[1], 5.0, 1e-12) && close(v[2], 3.0, 1e-12));
    assert!(close(v[0], 7.1, 1e-12), "{v:?}");
    let it = IterativeEvaluation::default().evaluate(&m, &pi, &mut ()).unwrap();
    assert!(close(it.values[0], 7.1, 1e-8));
    let vi = ValueIteration::default().solve(&m, &mut ()).unwrap();
    assert!(close(vi.values[0], 7.1, 1e-8));
    assert_eq!(vi.values[3], 0.0);
}

/// The refresher's 3x3 delivery grid, built by hand: states s1..s9
/// row-major, actions up/down/left/right; entering a state -1, bumping an
/// edge stays and costs -1, entering s5 gives -10 and sends the robot to
/// s1, entering s9 gives +10 and ends.
fn delivery_grid(discount: f64) -> Mdp {
    let mut b = MdpBuilder::new(9, 4);
    for s in 0..9 {
        if s == 8 {
            continue;
        }
        let (r, c) = (s / 3, s % 3);
        for (a, (dr, dc)) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)].into_iter().enumerate() {
            let (nr, nc) = (r as i32 + dr, c as i32 + dc);
            let target = if (0..3).contains(&nr) && (0..3).contains(&nc) { (nr * 3 + nc) as usize } else { s };
            let o = match target {
                4 => OutcomeSpec::new(0, 1.0, -10.0),
                8 => OutcomeSpec::new(8, 1.0, 10.0),
                t => OutcomeSpec::new(t, 1.0, -1.0),
            };
            b.outcome(s, a, o);
        }
    }
    b.state_names((1..=9).map(|i| format!("s{i}")).collect())
        .action_names(["up", "down", "left", "right"].map(String::from).to_vec())
        .terminal(8)
        .discount(discount);
    b.build().unwrap()
}

#[test]
fn delivery_grid_optimum_is_4_58() {
    let m = delivery_grid(0.9);
    for sweep in [Sweep::Jacobi, Sweep::GaussSeidel] {
        let vi = ValueIteration { sweep, ..Default::default() }.solve(&m, &mut ()).unwrap();
        assert_eq!(vi.stop, Stop::Converged(Converged::Bound));
        assert!(close(vi.values[0], 4.58, 1e-6), "{:?}", vi.values);
        assert!(close(vi.q.get(0, 3), 4.58, 1e-6));
    }
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    assert!(close(pi.values[0], 4.58, 1e-12) && close(pi.q.get(0, 3), 4.58, 1e-12));
    let mpi = ModifiedPolicyIteration::default().solve(&m, &mut ()).unwrap();
    assert!(close(mpi.values[0], 4.58, 1e-6));
    // the greedy policy goes around the hazard and reaches the goal in 4 steps
    let v = evaluate_exact(&m, &pi.policy, None).unwrap();
    assert!(close(v.values[0], 4.58, 1e-12));
}

#[test]
fn discount_one_on_an_episodic_problem() {
    // With γ = 1 the optimum is -3 + 10 = 7 (the mean return of the optimal policy).
    let m = delivery_grid(1.0);
    let vi = ValueIteration::default().solve(&m, &mut ()).unwrap();
    assert!(matches!(vi.stop, Stop::Converged(_)), "{:?}", vi.stop);
    assert!(close(vi.values[0], 7.0, 1e-8));
    // Policy iteration starts from a policy that bumps into a wall forever
    // (value -inf) and improves out of it.
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    assert_eq!(pi.values[0], 7.0);
    let always_up = TabularPolicy(vec![0; 9]);
    let v = evaluate_exact(&m, &always_up, None).unwrap().values;
    assert_eq!(v[0], f64::NEG_INFINITY);
    assert_eq!(v[8], 0.0);
    let mpi = ModifiedPolicyIteration::default().solve(&m, &mut ()).unwrap();
    assert!(close(mpi.values[0], 7.0, 1e-8));
}

fn positive_cycle() -> Mdp {
    // state 0: "stay" earns 1 forever; "quit" ends with 0. γ = 1 diverges.
    let mut b = MdpBuilder::new(2, 2);
    b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0))
        .outcome(0, 1, OutcomeSpec::new(1, 1.0, 0.0))
        .terminal(1)
        .discount(1.0);
    b.build().unwrap()
}

#[test]
fn diverging_values_are_a_clear_error() {
    let m = positive_cycle();
    for sweep in [Sweep::Jacobi, Sweep::GaussSeidel] {
        match (ValueIteration { sweep, ..Default::default() }).solve(&m, &mut ()) {
            Err(PlanError::Diverged { iteration, state: 0, value, discount }) => {
                assert_eq!(discount, 1.0);
                assert!(iteration > 1000 && iteration < 1100, "{iteration}");
                assert_eq!(value, iteration as f64);
            }
            other => panic!("{other:?}"),
        }
    }
    let e = ValueIteration::default().solve(&m, &mut ()).unwrap_err();
    assert!(e.to_string().starts_with("values diverge: after 1001 iterations V(0) = 1001"), "{e}");
    assert!(matches!(PolicyIteration::default().solve(&m, &mut ()), Err(PlanError::Diverged { state: 0, .. })));
    assert!(matches!(ModifiedPolicyIteration::default().solve(&m, &mut ()), Err(PlanError::Diverged { .. })));
    let stay = TabularPolicy(vec![0, 0]);
    assert_eq!(evaluate_exact(&m, &stay, None).unwrap_err(), PlanError::UnboundedValue { state: 0, reward: 1.0 });
    // with a discount the same problem is fine: V(0) = 1 / (1 - 0.9)
    let vi = ValueIteration { discount: Some(0.9), ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert!(close(vi.values[0], 10.0, 1e-8));
    // and a budget stops a run that has not converged
    let short =
        ValueIteration { discount: Some(0.9), max_iterations: 3, ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert_eq!(short.stop, Stop::MaxIterations);
    assert_eq!(short.iterations, 3);
}

#[test]
fn sweeps_are_reported_to_the_observer() {
    let m = delivery_grid(0.9);
    let mut seen = Vec::new();
    let sol = ValueIteration::default()
        .solve(&m, &mut |e: &Event| {
            if let Event::Sweep { iteration, residual } = *e {
                seen.push((iteration, residual));
            }
        })
        .unwrap();
    assert_eq!(seen.len() as u64, sol.iterations);
    assert_eq!(seen.first().map(|x| x.0), Some(1));
    assert_eq!(seen.last().map(|x| x.1), Some(sol.residual));
    assert!(sol.residual < ValueIteration::threshold(1e-8, 0.9));
}

/// Stops after `after` sweeps, as the Python package's Ctrl-C does.
struct StopAfter {
    after: u64,
    seen: u64,
}

impl carrot_core::Observer for StopAfter {
    fn observe(&mut self, e: &Event) {
        if let Event::Sweep { .. } = e {
            self.seen += 1;
        }
    }
    fn should_stop(&self) -> bool {
        self.seen >= self.after
    }
}

#[test]
fn every_planner_stops_at_the_sweep_its_observer_asks_it_to() {
    let m = delivery_grid(0.9);
    type Run = fn(&Mdp, &mut StopAfter) -> Result<Solution, PlanError>;
    let planners: [(&str, Run); 6] = [
        ("pi", |m, o| PolicyIteration::default().solve(m, o)),
        ("vi", |m, o| ValueIteration::default().solve(m, o)),
        ("gs", |m, o| ValueIteration { sweep: Sweep::GaussSeidel, ..Default::default() }.solve(m, o)),
        ("span", |m, o| SpanValueIteration(ValueIteration::default()).solve(m, o)),
        ("mpi", |m, o| ModifiedPolicyIteration::default().solve(m, o)),
        ("horizon", |m, o| FiniteHorizon { horizon: 50, discount: None, keep_all_q: false }.solve(m, o)),
    ];
    for (name, run) in planners {
        let mut o = StopAfter { after: 2, seen: 0 };
        match run(&m, &mut o) {
            Err(PlanError::Stopped { iterations: 2 }) => {}
            other => panic!("{name}: expected a stop after 2 sweeps, got {other:?}"),
        }
        assert_eq!(o.seen, 2, "{name} swept on after it was asked to stop");
    }
}

#[test]
fn forest_matches_pymdptoolbox_docs() {
    let m = forest(3, 4.0, 2.0, 0.1).unwrap();
    // PolicyIteration(P, R, 0.9): V = (26.244, 29.484, 33.484), policy (0, 0, 0)
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    for (v, e) in pi.values.iter().zip([26.244, 29.484, 33.484]) {
        assert!(close(*v, e, 1e-9), "{:?}", pi.values);
    }
    assert_eq!(pi.policy.0, vec![0, 0, 0]);
    // ValueIteration(P, R, 0.96) stops after 4 sweeps by its own rule with
    // V = (5.93215488, 9.38815488, 13.38815488); four Jacobi sweeps from 0 give the same.
    let vi4 =
        ValueIteration { discount: Some(0.96), max_iterations: 4, ..Default::default() }.solve(&m, &mut ()).unwrap();
    for (v, e) in vi4.values.iter().zip([5.93215488, 9.38815488, 13.38815488]) {
        assert!(close(*v, e, 1e-12), "{:?}", vi4.values);
    }
    assert_eq!(vi4.policy.0, vec![0, 0, 0]);
    let vi = ValueIteration { discount: Some(0.96), ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert_eq!(vi.policy.0, vec![0, 0, 0]);
    // FiniteHorizon(P, R, 0.9, 3): V[:, 0] = (2.6973, 5.9373, 9.9373), policy rows per stage
    let fh = FiniteHorizon { horizon: 3, ..Default::default() }.solve(&m, &mut ()).unwrap();
    let expect = [[2.6973, 5.9373, 9.9373], [0.81, 3.24, 7.24], [0.0, 1.0, 4.0], [0.0, 0.0, 0.0]];
    let timed = fh.timed.as_ref().unwrap();
    for (got, want) in timed.values.iter().zip(&expect) {
        for (g, w) in got.iter().zip(want) {
            assert!(close(*g, *w, 1e-12), "{:?}", timed.values);
        }
    }
    assert_eq!(timed.policy, TimedPolicy(vec![vec![0, 0, 0], vec![0, 0, 0], vec![0, 1, 0]]));
    assert_eq!(fh.values, timed.values[0]);
    assert_eq!(fh.stop, Stop::Exact);
    assert!(close(fh.start_value(&m), 2.6973, 1e-12));
}

/// FrozenLake 4x4, slippery, by hand: S F F F / F H F H / F F F H / H F F G.
fn frozen_lake() -> Mdp {
    let map = b"SFFFFHFHFFFHHFFG";
    let mut b = MdpBuilder::new(16, 4);
    // actions 0 left 1 down 2 right 3 up
    let step = |s: usize, a: usize| -> usize {
        let (r, c) = (s / 4, s % 4);
        match a {
            0 => r * 4 + c.saturating_sub(1),
            1 => (r + 1).min(3) * 4 + c,
            2 => r * 4 + (c + 1).min(3),
            _ => r.saturating_sub(1) * 4 + c,
        }
    };
    for s in 0..16 {
        if map[s] == b'H' || map[s] == b'G' {
            b.terminal(s);
            continue;
        }
        for a in 0..4 {
            for d in [(a + 3) % 4, a, (a + 1) % 4] {
                let t = step(s, d);
                b.outcome(s, a, OutcomeSpec::new(t, 1.0 / 3.0, if map[t] == b'G' { 1.0 } else { 0.0 }));
            }
        }
    }
    b.discount(1.0).max_steps(Some(100));
    b.build().unwrap()
}

#[test]
fn frozen_lake_optimum_with_and_without_time_limit() {
    let m = frozen_lake();
    let fh = FiniteHorizon { horizon: 100, ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert!(close(fh.start_value(&m), 0.744, 5e-4), "{}", fh.start_value(&m));
    // Without a time limit the optimal success probability is 14/17 = 0.8235...
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    assert!(close(pi.values[0], 14.0 / 17.0, 1e-9), "{}", pi.values[0]);
    let vi = ValueIteration { tolerance: 1e-10, ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert!(close(vi.values[0], 14.0 / 17.0, 1e-8));
    // grading the optimal stationary policy under the time limit
    let opt = Optimum::compute(&m, m.max_steps()).unwrap();
    let g = opt.grade_q_table(&m, &pi.q).unwrap();
    assert_eq!(g.horizon, Some(100));
    assert!(g.policy_value <= g.optimal_value + 1e-12 && g.ratio.unwrap() > 0.99);
}

#[test]
fn grading_the_optimum_and_worse_tables() {
    let m = delivery_grid(0.9);
    let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    let g = grade_q_table(&m, &pi.q, None).unwrap();
    assert!(close(g.optimal_value, 4.58, 1e-12) && close(g.policy_value, 4.58, 1e-12));
    assert!(close(g.ratio.unwrap(), 1.0, 1e-12) && g.regret.abs() < 1e-12);
    assert_eq!(g.optimal_action_share, 1.0);
    assert!(g.max_q_error.unwrap() < 1e-12);
    // s5 is never occupied (entering it sends the robot to s1), s9 is terminal
    assert_eq!((g.horizon, g.discount, g.reachable_states), (None, 0.9, 7));

    // all zeros: every action tied, so the graded policy is uniformly random
    let zeros = QTable::new(9, 4, 0.0, vec![], vec![]);
    let g0 = grade_q_table(&m, &zeros, None).unwrap();
    let uniform = StochasticPolicy::from_rows(&vec![vec![(0, 0.25), (1, 0.25), (2, 0.25), (3, 0.25)]; 9], 4).unwrap();
    let exact = evaluate_exact(&m, &uniform, None).unwrap();
    assert!(close(g0.policy_value, exact.values[0], 1e-12));
    assert!(g0.ratio.unwrap() < 0.0 && g0.regret > 4.58);
    // max_q_error counts only the reachable pairs: not s5, never occupied, nor the terminal s9
    let reachable = m.reachable();
    let reachable_max = (0..9)
        .filter(|&s| reachable[s] && !m.is_terminal(s))
        .flat_map(|s| pi.q.row(s).to_vec())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(!reachable[4]);
    assert!(close(g0.max_q_error.unwrap(), reachable_max, 1e-12));
    // every action is greedy in a row of zeros
    assert_eq!(g0.max_q_error_greedy, g0.max_q_error);
    assert!(g0.optimal_action_share > 0.0 && g0.optimal_action_share < 1.0);

    let wrong = QTable::new(3, 4, 0.0, vec![], vec![]);
    assert_eq!(
        grade_q_table(&m, &wrong, None).unwrap_err().to_string(),
        "invalid policy: the Q-table has 3 rows x 4 actions, the model has 9 states x 4 actions"
    );
}

#[test]
fn jacobi_sweeps_and_the_extracted_q_and_policy_are_bit_identical_across_thread_counts() {
    let m = random(20_000, 4, 6, 11).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let vi = ValueIteration { max_iterations: 5, ..Default::default() }.solve(&m, &mut ()).unwrap();
            // the values, and Q and the policy extracted from them in parallel
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (bits(&vi.values), bits(vi.q.values()), vi.policy)
        })
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(2), run(3));
}

#[test]
fn the_prefetching_jacobi_sweep_gives_the_bits_of_one_backup_per_state() {
    // several chunks of states, a last chunk cut short, terminal states and terminating outcomes
    for m in [random(3 * CHUNK + 123, 4, 6, 3).unwrap(), bellman_exercise(), delivery_grid(0.9)] {
        let raw = Raw::new(&m);
        let gamma = m.discount();
        let mut v: Vec<f64> =
            (0..m.num_states()).map(|s| if m.is_terminal(s) { 0.0 } else { (s % 7) as f64 - 2.5 }).collect();
        let mut out = vec![0.0; v.len()];
        for _ in 0..3 {
            let residual = value_iteration::jacobi_sweep(&m, gamma, &v, &mut out);
            let plain: Vec<f64> = (0..v.len()).map(|s| raw.backup(s, gamma, &v).0).collect();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out), bits(&plain));
            let r = plain.iter().zip(&v).fold(0.0f64, |r, (a, b)| r.max((a - b).abs()));
            assert_eq!(residual.to_bits(), r.to_bits());
            std::mem::swap(&mut v, &mut out);
        }
    }
}

#[test]
fn large_exact_evaluation_uses_the_iterative_solver() {
    let m = random(3000, 3, 4, 5).unwrap();
    let pol = TabularPolicy((0..3000).map(|s| s % 3).collect());
    let exact = evaluate_exact(&m, &pol, None).unwrap();
    assert!(exact.iterations > 0, "iterative path");
    let it = IterativeEvaluation { tolerance: 1e-11, ..Default::default() }.evaluate(&m, &pol, &mut ()).unwrap();
    let err = exact.values.iter().zip(&it.values).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(err < 1e-11, "{err}");
}

#[test]
fn invalid_policies_and_settings_are_rejected() {
    let m = delivery_grid(0.9);
    let short = TabularPolicy(vec![0; 3]);
    assert!(matches!(evaluate_exact(&m, &short, None), Err(PlanError::InvalidPolicy(_))));
    let bad = TabularPolicy(vec![7; 9]);
    assert!(evaluate_exact(&m, &bad, None).unwrap_err().to_string().contains("action 7 does not exist"));
    assert!(StochasticPolicy::from_rows(&[vec![(0, 0.5)]], 4).is_err());
    assert!(ValueIteration { tolerance: 0.0, ..Default::default() }.solve(&m, &mut ()).is_err());
    assert!(ValueIteration { discount: Some(1.5), ..Default::default() }.solve(&m, &mut ()).is_err());
    assert!(FiniteHorizon::default().solve(&m, &mut ()).is_err());
}

#[test]
fn iterative_evaluation_rejects_a_tolerance_that_can_never_be_met() {
    let m = delivery_grid(0.9);
    let pol = TabularPolicy(vec![3; 9]);
    for tolerance in [f64::NAN, 0.0, -1.0] {
        let e = IterativeEvaluation { tolerance, ..Default::default() }.evaluate(&m, &pol, &mut ()).unwrap_err();
        assert!(e.to_string().contains("the tolerance must be positive"), "{e}");
    }
}

#[test]
fn value_iteration_rejects_initial_values_that_are_not_numbers() {
    let m = delivery_grid(0.9);
    let mut init = vec![0.0; 9];
    init[2] = f64::NAN;
    let e = ValueIteration { initial: Some(init), ..Default::default() }.solve(&m, &mut ()).unwrap_err();
    assert_eq!(e.to_string(), "invalid setting: initial value of state 2 is NaN, not a finite number");
}

#[test]
fn an_action_past_u32_is_out_of_range_not_wrapped() {
    let m = delivery_grid(0.9);
    // 2^32 + 3 would wrap to action 3, a valid one.
    let wide = TabularPolicy(vec![(1usize << 32) + 3; 9]);
    let p = StochasticPolicy::from_deterministic(&wide);
    assert!(matches!(evaluate_exact(&m, &p, None), Err(PlanError::InvalidPolicy(_))));
}

#[test]
fn infinite_maxima_tie_like_finite_ones() {
    let inf = f64::INFINITY;
    assert_eq!(argmax_set(&[-inf, -inf, -inf], 0.0), vec![0, 1, 2]);
    assert_eq!(argmax_set(&[inf, 1.0, inf], 0.0), vec![0, 2]);
    assert_eq!(argmax_set(&[-inf, -inf], 1e-9), vec![0, 1]);
    assert_eq!(argmax_set(&[1.0, 1.0 - 1e-12, 0.5], 1e-9), vec![0, 1]);
}

#[test]
fn an_optimum_refuses_a_model_of_another_shape() {
    let m = delivery_grid(0.9);
    let opt = Optimum::compute(&m, None).unwrap();
    let other = bellman_exercise();
    let e = opt.grade_policy(&other, &TabularPolicy(vec![0; 4])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid setting: the optimum was computed for 9 states x 4 actions, the model has 4 x 1"
    );
}

/// Value of a time-dependent policy by forward propagation of the state distribution.
fn forward_value(m: &Mdp, policy: &[Vec<usize>], gamma: f64) -> f64 {
    let mut dist = m.start_dense();
    let mut total = 0.0;
    let mut disc = 1.0;
    for row in policy {
        let mut next = vec![0.0; m.num_states()];
        for s in 0..m.num_states() {
            if dist[s] == 0.0 || m.is_terminal(s) {
                continue;
            }
            total += disc * dist[s] * m.expected_reward(s, row[s]);
            for o in m.outcomes(s, row[s]) {
                if !o.terminated {
                    next[o.next] += dist[s] * o.prob;
                }
            }
        }
        dist = next;
        disc *= gamma;
    }
    total
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn planners_agree_on_random_models(
        states in 2usize..9, actions in 1usize..4, k in 1usize..4, seed in 0u64..1000,
        gamma in prop::sample::select(vec![0.0, 0.5, 0.9, 0.99]),
    ) {
        let k = k.min(states);
        let mut m = random(states, actions, k, seed).unwrap();
        m.set_discount(gamma);
        let eps = 1e-7;
        let jac = ValueIteration { tolerance: eps, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let gs = ValueIteration { tolerance: eps, sweep: Sweep::GaussSeidel, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let pi = PolicyIteration::default().solve(&m, &mut ()).unwrap();
        let mpi = ModifiedPolicyIteration { tolerance: eps, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let mpi_gs = ModifiedPolicyIteration { tolerance: eps, sweep: Sweep::GaussSeidel, sweeps: 3, ..Default::default() }
            .solve(&m, &mut ()).unwrap();
        prop_assert_eq!(pi.stop, Stop::Converged(Converged::PolicyStable));
        for s in 0..states {
            let v = pi.values[s];
            prop_assert!(close(jac.values[s], v, eps), "jacobi {} vs {}", jac.values[s], v);
            prop_assert!(close(gs.values[s], v, eps), "gauss-seidel {} vs {}", gs.values[s], v);
            prop_assert!(close(mpi.values[s], v, eps), "mpi {} vs {}", mpi.values[s], v);
            prop_assert!(close(mpi_gs.values[s], v, eps));
        }
        // the greedy policy of value iteration is ε-optimal, evaluated exactly
        let ev = evaluate_exact(&m, &jac.policy, None).unwrap();
        let ev_it = IterativeEvaluation { tolerance: 1e-10, ..Default::default() }.evaluate(&m, &jac.policy, &mut ()).unwrap();
        for s in 0..states {
            prop_assert!(ev.values[s] <= pi.values[s] + 1e-9);
            prop_assert!(ev.values[s] >= pi.values[s] - eps);
            prop_assert!(close(ev.values[s], ev_it.values[s], 1e-9));
        }
    }

    #[test]
    fn finite_horizon_equals_brute_force(
        states in 2usize..4, k in 1usize..3, seed in 0u64..1000, horizon in 1u32..4,
        gamma in prop::sample::select(vec![0.5, 1.0]),
    ) {
        let k = k.min(states);
        let mut m = random(states, 2, k, seed).unwrap();
        m.set_discount(gamma);
        let fh = FiniteHorizon { horizon, keep_all_q: true, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let fh_timed = fh.timed.clone().unwrap();
        prop_assert_eq!(fh_timed.q.len(), horizon as usize);
        // every Markov deterministic time-dependent policy: (2^S)^H of them
        let per_step = 1usize << states;
        let total = per_step.pow(horizon);
        let mut best = f64::NEG_INFINITY;
        for code in 0..total {
            let mut c = code;
            let policy: Vec<Vec<usize>> = (0..horizon).map(|_| {
                let row = c % per_step;
                c /= per_step;
                (0..states).map(|s| (row >> s) & 1).collect()
            }).collect();
            best = best.max(forward_value(&m, &policy, gamma));
        }
        prop_assert!(close(fh.start_value(&m), best, 1e-9), "{} vs {}", fh.start_value(&m), best);
        let timed = finite_horizon::evaluate_timed(&m, &fh_timed.policy, horizon, None).unwrap();
        prop_assert!(close(start_value(&m, &timed), best, 1e-9));
        prop_assert!(close(forward_value(&m, &fh_timed.policy.0, gamma), best, 1e-9));
    }
}

#[test]
fn divergence_at_a_discount_below_one_does_not_blame_discount_one() {
    // rewards near the top of f64: values pass the guard's limit at γ = 0.9
    let mut b = MdpBuilder::new(2, 1);
    b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1e308)).outcome(1, 0, OutcomeSpec::new(1, 1.0, 0.0)).discount(0.9);
    let m = b.build().unwrap();
    let e = ValueIteration::default().solve(&m, &mut ()).unwrap_err();
    assert!(matches!(e, PlanError::Diverged { discount: 0.9, .. }), "{e:?}");
    let text = e.to_string();
    assert!(!text.contains("discount 1"), "{text}");
    assert!(text.contains("with discount 0.9"), "{text}");
}

#[test]
fn value_iteration_at_discount_one_stops_within_tolerance_of_v_star_on_frozen_lake() {
    let m = frozen_lake();
    let exact = PolicyIteration::default().solve(&m, &mut ()).unwrap();
    let vi = ValueIteration { tolerance: 1e-8, ..Default::default() }.solve(&m, &mut ()).unwrap();
    assert!(matches!(vi.stop, Stop::Converged(_)), "{:?}", vi.stop);
    let dist = vi.values.iter().zip(&exact.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // a stop on the residual alone (< 1e-8) leaves about 2e-7 to go here
    assert!(dist < 1e-8, "||V - V*|| = {dist:e} after {} sweeps", vi.iterations);
}

/// From state 0, `go` ends the episode with +1 and `detour` leads to state 1,
/// which offers the same choice (`go`: +1 and the end; `stay`: 0, and stay).
fn detour() -> Mdp {
    let mut b = MdpBuilder::new(3, 2);
    b.outcome(0, 0, OutcomeSpec::new(2, 1.0, 1.0))
        .outcome(0, 1, OutcomeSpec::new(1, 1.0, 0.0))
        .outcome(1, 0, OutcomeSpec::new(2, 1.0, 1.0))
        .outcome(1, 1, OutcomeSpec::new(1, 1.0, 0.0))
        .terminal(2)
        .discount(0.9);
    b.build().unwrap()
}

#[test]
fn a_table_optimal_from_the_start_but_wrong_elsewhere_gets_two_different_grades() {
    let m = detour();
    // right in state 0 (go), wrong in state 1 (stay for ever), which only a detour reaches
    let q = QTable::from_values(3, 2, vec![1.0, 0.9, 0.5, 0.95, 0.0, 0.0], vec![], vec![]).unwrap();
    let g = grade_q_table(&m, &q, None).unwrap();
    use crate::evaluation::grade::GradeFrom;
    let start = g.from(GradeFrom::Start);
    assert!(close(start.ratio.unwrap(), 1.0, 1e-12) && start.regret.abs() < 1e-12, "{g:?}");
    // from all reachable states, uniform over {0, 1}: the policy gets (1 + 0) / 2, the optimum 1
    let all = g.from(GradeFrom::All);
    assert!(close(all.policy_value, 0.5, 1e-12) && close(all.optimal_value, 1.0, 1e-12), "{g:?}");
    assert!(close(all.ratio.unwrap(), 0.5, 1e-12));
    assert_eq!((g.optimal_action_share, g.reachable_states), (0.5, 2));
    // the worst pair is (1, go), 0.5 off; of the actions the policy takes, (1, stay), 0.05 off
    assert!(close(g.max_q_error.unwrap(), 0.5, 1e-12));
    assert!(close(g.max_q_error_greedy.unwrap(), 0.05, 1e-12));
}

/// Run `planner` through the [`Planner`] trait, counting the sweeps it reports.
fn solve_counting<P: Planner>(planner: &P, m: &Mdp) -> (Solution, u64) {
    let mut sweeps = 0u64;
    let mut last = 0u64;
    let mut count = |e: &Event| {
        if let Event::Sweep { iteration, .. } = e {
            sweeps += 1;
            last = *iteration;
        }
    };
    let sol = planner.solve(m, &mut count).unwrap();
    assert_eq!(last, sweeps, "sweeps are numbered from 1 in order");
    (sol, sweeps)
}

#[test]
fn every_planner_through_the_trait_agrees_on_v_star_of_delivery_grid_and_reports_its_sweeps() {
    let m = carrot_envs::delivery::delivery_grid();
    assert_eq!(m.discount(), 0.9);
    let (vi, vi_sweeps) = solve_counting(&ValueIteration::default(), &m);
    let (gs, gs_sweeps) = solve_counting(&ValueIteration { sweep: Sweep::GaussSeidel, ..Default::default() }, &m);
    let (pi, pi_sweeps) = solve_counting(&PolicyIteration::default(), &m);
    let (mpi, mpi_sweeps) = solve_counting(&ModifiedPolicyIteration::default(), &m);
    let (fh, fh_sweeps) = solve_counting(&FiniteHorizon { horizon: 400, ..Default::default() }, &m);
    let (ev, _) = solve_counting(&PolicyEvaluation::new(&pi.policy), &m);
    // every iterative planner reports exactly the sweeps it counts; backward induction one per step
    for (sol, sweeps) in [(&vi, vi_sweeps), (&gs, gs_sweeps), (&pi, pi_sweeps), (&mpi, mpi_sweeps), (&fh, fh_sweeps)] {
        assert!(sweeps > 0);
        assert_eq!(sol.iterations, sweeps);
    }
    assert_eq!(fh_sweeps, 400);
    // why each stopped is data
    assert_eq!(vi.stop, Stop::Converged(Converged::Bound));
    assert_eq!(gs.stop, Stop::Converged(Converged::Bound));
    assert_eq!(mpi.stop, Stop::Converged(Converged::Bound));
    assert_eq!(pi.stop, Stop::Converged(Converged::PolicyStable));
    assert_eq!(fh.stop, Stop::Exact);
    assert_eq!(ev.stop, Stop::Exact);
    assert!(vi.timed.is_none() && pi.timed.is_none() && ev.timed.is_none());
    let timed = fh.timed.as_ref().unwrap();
    assert_eq!((timed.horizon, timed.values.len(), timed.policy.0.len()), (400, 401, 400));
    // they agree on V* (γ^400 ≈ 5e-19, so 400 steps are the infinite horizon to rounding)
    for sol in [&vi, &gs, &mpi, &fh, &ev] {
        let dist = sol.values.iter().zip(&pi.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(dist < 1e-6, "{:?} vs {:?}", sol.values, pi.values);
        assert_eq!(sol.values.len(), m.num_states());
        assert!(close(sol.start_value(&m), 4.58, 1e-6), "{}", sol.start_value(&m));
    }
    // and on the optimal actions at the start
    for sol in [&vi, &gs, &mpi, &fh, &ev] {
        assert_eq!(sol.policy.0[0], pi.policy.0[0]);
    }
}

#[test]
fn the_span_rule_keeps_the_residual_rules_guarantee_in_fewer_sweeps() {
    // Against V* to 1e-13 (the residual rule with a tiny ε) and the exact value of the policy.
    let cases = [
        (random(3000, 4, 6, 1).unwrap(), None),
        (random(500, 3, 2, 7).unwrap(), None),
        (forest(3, 4.0, 2.0, 0.1).unwrap(), Some(0.9)),
    ];
    for (m, discount) in cases {
        let tight = ValueIteration { tolerance: 1e-13, discount, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let residual = ValueIteration { discount, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let span = SpanValueIteration(ValueIteration { discount, ..Default::default() }).solve(&m, &mut ()).unwrap();
        assert_eq!(span.stop, Stop::Converged(Converged::Span), "{}", m.name());
        assert!(span.iterations < residual.iterations, "{}: {} vs {}", m.name(), span.iterations, residual.iterations);
        let gap = span.values.iter().zip(&tight.values).fold(0.0f64, |g, (a, b)| g.max((a - b).abs()));
        assert!(gap < 0.5e-8, "{}: ||V - V*|| = {gap:e}", m.name());
        assert_eq!(span.policy, tight.policy, "{}", m.name());
        let exact = evaluate_exact(&m, &span.policy, discount).unwrap();
        let off = span.values.iter().zip(&exact.values).fold(0.0f64, |g, (a, b)| g.max((a - b).abs()));
        assert!(off < 1e-8, "{}: {off:e}", m.name());
    }
    // pymdptoolbox's forest under PolicyIteration(P, R, 0.9): V = (26.244, 29.484, 33.484)
    let m = forest(3, 4.0, 2.0, 0.1).unwrap();
    let span =
        SpanValueIteration(ValueIteration { discount: Some(0.9), ..Default::default() }).solve(&m, &mut ()).unwrap();
    for (v, e) in span.values.iter().zip([26.244, 29.484, 33.484]) {
        assert!(close(*v, e, 1e-8), "{:?}", span.values);
    }
}

#[test]
fn the_span_rule_counts_the_absorbing_zero_of_terminating_models_and_keeps_its_guarantee() {
    // Terminal states (the Bellman exercise, FrozenLake) and outcomes that terminate into an
    // ordinary state (Taxi's drop-off): the span takes in the absorbing state's change of 0.
    let lake = carrot_envs::gym::make("FrozenLake-v1").unwrap().unwrap();
    let taxi = carrot_envs::gym::make("Taxi-v3").unwrap().unwrap();
    for (m, discount) in [(bellman_exercise(), None), (lake, Some(0.95)), (taxi, Some(0.9))] {
        let tight = ValueIteration { tolerance: 1e-13, discount, ..Default::default() }.solve(&m, &mut ()).unwrap();
        let span = SpanValueIteration(ValueIteration { discount, ..Default::default() }).solve(&m, &mut ()).unwrap();
        assert_eq!(span.stop, Stop::Converged(Converged::Span), "{}", m.name());
        let gap = span.values.iter().zip(&tight.values).fold(0.0f64, |g, (a, b)| g.max((a - b).abs()));
        assert!(gap < 0.5e-8, "{}: ||V - V*|| = {gap:e}", m.name());
        for s in (0..m.num_states()).filter(|&s| m.is_terminal(s)) {
            assert_eq!(span.values[s], 0.0, "{}", m.name());
        }
    }
    assert!(close(
        SpanValueIteration(ValueIteration::default()).solve(&bellman_exercise(), &mut ()).unwrap().values[0],
        7.1,
        1e-8
    ));
}

#[test]
fn the_span_rule_refuses_gauss_seidel_and_discounts_outside_zero_one() {
    let refused = |m: &Mdp, vi: ValueIteration| {
        matches!(SpanValueIteration(vi).solve(m, &mut ()), Err(PlanError::InvalidSetting(_)))
    };
    let m = random(50, 2, 3, 1).unwrap();
    assert!(refused(&m, ValueIteration { sweep: Sweep::GaussSeidel, ..Default::default() }));
    assert!(refused(&m, ValueIteration { discount: Some(1.0), ..Default::default() }));
    assert!(refused(&m, ValueIteration { discount: Some(0.0), ..Default::default() }));
    assert!(SpanValueIteration(ValueIteration::default()).solve(&m, &mut ()).is_ok());
}

/// In `x`, `safe` pays 0.5 and stays, `risky` pays 0.6 and ends; two steps.
/// Safe then risky is worth 1.1; no stationary policy gets more than 1.0.
fn last_step() -> Mdp {
    let mut b = MdpBuilder::new(2, 2);
    b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 0.5)).outcome(0, 1, OutcomeSpec::new(1, 1.0, 0.6));
    b.terminal(1).discount(1.0).max_steps(Some(2));
    b.build().unwrap()
}

#[test]
fn a_time_aware_table_is_graded_as_the_non_stationary_policy_it_is() {
    let m = last_step();
    let opt = Optimum::compute(&m, Some(2)).unwrap();
    assert!((opt.value - 1.1).abs() < 1e-12);
    // Q_0 prefers safe, Q_1 risky: the time-limited optimum
    let timed = QTable::from_values(4, 2, vec![1.1, 0.6, 0.0, 0.0, 0.5, 0.6, 0.0, 0.0], vec![], vec![])
        .unwrap()
        .with_horizon(2)
        .unwrap();
    assert_eq!(evaluate_time_aware(&m, &timed, 2, None).unwrap()[0], 1.1);
    let g = opt.grade_q_table(&m, &timed).unwrap();
    assert!((g.policy_value - 1.1).abs() < 1e-12 && g.ratio == Some(1.0), "{g:?}");
    // the same layers swapped: risky at once, 0.6; one layer (stationary safe): 1.0
    let swapped = QTable::from_values(4, 2, vec![0.5, 0.6, 0.0, 0.0, 1.1, 0.6, 0.0, 0.0], vec![], vec![])
        .unwrap()
        .with_horizon(2)
        .unwrap();
    assert!((opt.grade_q_table(&m, &swapped).unwrap().policy_value - 0.6).abs() < 1e-12);
    let stationary = timed.layer(0);
    assert!((opt.grade_q_table(&m, &stationary).unwrap().policy_value - 1.0).abs() < 1e-12);
    // a tie is the mean of its actions at that step: (0.5 + 0.6) / 2 + ... at step 0
    let tied = QTable::from_values(4, 2, vec![1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], vec![], vec![])
        .unwrap()
        .with_horizon(2)
        .unwrap();
    assert!((evaluate_time_aware(&m, &tied, 2, None).unwrap()[0] - (0.5 * (0.5 + 0.6) + 0.5 * 0.6)).abs() < 1e-12);
}
