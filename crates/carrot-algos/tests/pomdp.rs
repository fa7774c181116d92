//! Belief solvers on the problems carrot ships: tiger (γ = 0.95) and 1d.

use carrot_algos::pomdp::{
    blind_lower_bound, fast_informed_bound, qmdp, update, Backup, Belief, Budget, Hsvi, IncrementalPruning, Pbvi,
    Pomdp, PomdpError, PomdpStop,
};
use carrot_core::Mdp;

fn load(name: &str) -> Mdp {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    carrot_formats::cassandra::parse(&text, name, &[]).unwrap()
}

fn tiger() -> Pomdp {
    Pomdp::new(&load("tiger.POMDP"), None).unwrap()
}

/// Tiger's optimal value at the uniform belief: carrot's incremental pruning
/// gives 19.3713683 within 5e-8 (HSVI brackets it within 1e-6, below); the
/// published figure is "about 19.37" (docs/pomdp.md).
const TIGER_VALUE: f64 = 19.371_368_3;

/// The exact solution, once for all the tests.
fn exact_tiger() -> &'static carrot_algos::pomdp::ExactSolution {
    static SOL: std::sync::OnceLock<carrot_algos::pomdp::ExactSolution> = std::sync::OnceLock::new();
    SOL.get_or_init(|| exact(&tiger(), 1e-7))
}

fn exact(p: &Pomdp, gap: f64) -> carrot_algos::pomdp::ExactSolution {
    let start = Hsvi { target_gap: gap.max(1e-4), budget: Budget::default(), tolerance: 1e-10 }.solve(p).lower;
    IncrementalPruning { target_gap: gap, budget: Budget::default(), tolerance: 1e-12, initial: Some(start) }
        .solve(p)
        .unwrap()
}

#[test]
fn tiger_belief_update_is_the_textbook_one() {
    // Listening at the uniform belief and hearing the tiger on the left: 0.85.
    let p = tiger();
    let (b, prob) = update(&p, p.start(), 0, 0).unwrap();
    assert!((prob - 0.5).abs() < 1e-12);
    assert!((b.dense(2)[0] - 0.85).abs() < 1e-12, "{b:?}");
    // Twice: 0.85^2 / (0.85^2 + 0.15^2).
    let (b2, prob2) = update(&p, &b, 0, 0).unwrap();
    let want = 0.85f64.powi(2) / (0.85f64.powi(2) + 0.15f64.powi(2));
    assert!((b2.dense(2)[0] - want).abs() < 1e-12);
    assert!((prob2 - (0.85 * 0.85 + 0.15 * 0.15)).abs() < 1e-12);
    // Opening a door resets the tiger: the belief is uniform whatever is heard.
    let (b3, _) = update(&p, &b2, 1, 1).unwrap();
    assert_eq!(b3.dense(2), vec![0.5, 0.5]);
}

#[test]
fn tiger_exact_value_is_the_optimum_within_its_bound() {
    let sol = exact_tiger();
    assert_eq!(sol.bounds.stop, PomdpStop::Converged);
    assert!(sol.error_bound < 1e-7, "{}", sol.error_bound);
    assert!((sol.value - TIGER_VALUE).abs() < 1e-6, "exact value {}", sol.value);
    assert!((sol.value - 19.37).abs() < 5e-3);
    // Every vector of the pruned set is the best somewhere on the belief line.
    let mut used = vec![false; sol.alphas.len()];
    for i in 0..=20_000 {
        let x = i as f64 / 20_000.0;
        used[sol.alphas.value(&Belief::from_dense(&[x, 1.0 - x]).unwrap()).1] = true;
    }
    assert!(used.iter().all(|&u| u), "{used:?}");
}

#[test]
fn tiger_quick_bounds_are_ordered_around_the_optimum() {
    let p = tiger();
    let v = exact_tiger().value;
    let b0 = p.start();
    let fib = fast_informed_bound(&p, 1e-10).value(b0);
    let q = qmdp(&p, 1e-10).value(b0);
    let blind = blind_lower_bound(&p, 1e-10).value(b0).0;
    assert!(blind <= v && v <= fib && fib <= q, "{blind} {v} {fib} {q}");
    // QMDP on tiger: listening is worthless when the state is revealed next step,
    // so QMDP = max(10, -100) mixed at 1/2 each = -45 opening, or listen then know.
    assert!(q > 90.0, "{q}");
}

#[test]
fn tiger_hsvi_brackets_the_exact_value_within_the_target() {
    let p = tiger();
    let v = exact_tiger().value;
    for gap in [1.0, 1e-2, 1e-4] {
        let s = Hsvi { target_gap: gap, budget: Budget::default(), tolerance: 1e-10 }.solve(&p);
        assert_eq!(s.bounds.stop, PomdpStop::Converged);
        assert!(s.bounds.gap() <= gap, "{:?}", s.bounds);
        assert!(s.bounds.lower <= v + 1e-9 && v <= s.bounds.upper + 1e-9, "{:?} vs {v}", s.bounds);
    }
}

#[test]
fn tiger_pbvi_is_a_lower_bound_close_to_the_optimum() {
    let p = tiger();
    let v = exact_tiger().value;
    let budget = Budget { max_iterations: Some(12), ..Budget::default() };
    let s = Pbvi { max_beliefs: 64, budget, ..Pbvi::default() }.solve(&p);
    assert!(s.bounds.lower <= v + 1e-9, "{:?}", s.bounds);
    // twelve rounds over at most 64 beliefs come within 0.5 of the optimum (19.02 against 19.37)
    assert!(v - s.bounds.lower < 0.5, "{:?} vs {v}", s.bounds);
    assert!(s.bounds.upper >= v);
}

#[test]
fn pbvi_gives_the_same_bits_on_any_thread_count() {
    let p = tiger();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let budget = Budget { max_iterations: Some(6), ..Budget::default() };
        pool.install(|| Pbvi { max_beliefs: 32, budget, ..Pbvi::default() }.solve(&p))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.lower, b.lower);
    assert_eq!(a.bounds, b.bounds);
}

#[test]
fn one_d_bounds_bracket_the_exact_value() {
    let p = Pomdp::new(&load("1d.POMDP"), None).unwrap();
    let v = exact(&p, 1e-6).value;
    let s = Hsvi { target_gap: 1e-4, budget: Budget::default(), tolerance: 1e-10 }.solve(&p);
    assert_eq!(s.bounds.stop, PomdpStop::Converged);
    assert!(s.bounds.lower <= v + 1e-9 && v <= s.bounds.upper + 1e-9, "{:?} vs {v}", s.bounds);
}

#[test]
fn backups_of_lower_bounds_stay_below_the_optimum() {
    let p = tiger();
    let v = &exact_tiger().alphas;
    let mut set = blind_lower_bound(&p, 1e-10);
    let mut w = Backup::new(&p);
    let probe: Vec<Belief> =
        (0..=10).map(|i| Belief::from_dense(&[i as f64 / 10.0, 1.0 - i as f64 / 10.0]).unwrap()).collect();
    for _ in 0..30 {
        for b in &probe {
            let (a, _) = w.backup(&p, b, &set);
            set.push(a, w.vector());
        }
    }
    for b in &probe {
        assert!(set.value(b).0 <= v.value(b).0 + 1e-9);
    }
}

#[test]
fn iteration_budget_is_reported_as_the_reason() {
    let p = tiger();
    let s =
        Hsvi { target_gap: 1e-9, budget: Budget { max_iterations: Some(3), ..Budget::default() }, tolerance: 1e-10 }
            .solve(&p);
    assert_eq!(s.bounds.stop, PomdpStop::IterationBudget);
    assert_eq!(s.bounds.iterations, 3);
    assert!(s.bounds.lower <= s.bounds.upper);
}

#[test]
fn fully_observed_models_and_undiscounted_ones_are_refused() {
    let mdp = carrot_envs::registry::make("delivery-grid").unwrap();
    assert_eq!(Pomdp::new(&mdp, None).unwrap_err(), PomdpError::NoPercepts);
    assert!(matches!(Pomdp::new(&load("tiger.POMDP"), Some(1.0)), Err(PomdpError::Discount(_))));
}

#[test]
fn successors_are_beliefs_and_their_probabilities_sum_to_one() {
    // 1d: every successor is a distribution and P(o | b, a) sums to one over o
    // (no outcome of 1d ends the episode).
    let p = Pomdp::new(&load("1d.POMDP"), None).unwrap();
    let mut succ = carrot_algos::pomdp::Successors::new(&p);
    let mut child = Belief::default();
    let beliefs = [p.start().clone(), Belief::from_dense(&[0.1, 0.2, 0.3, 0.4]).unwrap()];
    for b in &beliefs {
        for a in 0..p.num_actions() {
            succ.expand(&p, b, a);
            let total: f64 = (0..p.num_percepts()).map(|o| succ.prob(o)).sum();
            assert!((total - 1.0).abs() < 1e-12, "{total}");
            for o in 0..p.num_percepts() {
                succ.belief(o, &mut child);
                if succ.prob(o) > 0.0 {
                    assert!((child.probs().iter().sum::<f64>() - 1.0).abs() < 1e-12);
                    assert!(child.states().windows(2).all(|w| w[0] < w[1]));
                    assert_eq!(update(&p, b, a, o).unwrap().0, child);
                }
            }
        }
    }
}

#[test]
fn hsvi_gives_the_same_bits_twice() {
    let p = tiger();
    let run = || Hsvi { target_gap: 1e-3, budget: Budget::default(), tolerance: 1e-10 }.solve(&p);
    let (a, b) = (run(), run());
    assert_eq!(a.lower, b.lower);
    assert_eq!(a.bounds, b.bounds);
    assert_eq!(a.upper_points, b.upper_points);
}

#[test]
fn tigers_hsvi_policy_is_its_five_classic_vectors() {
    // From the uniform start the optimal policy listens until it has heard the
    // tiger on one side twice more than on the other: the pruned lower bound
    // is open-left, open-right and one listening vector for each of the
    // beliefs after -1, 0 and +1 net percepts.
    let s = Hsvi { target_gap: 1e-3, budget: Budget::default(), tolerance: 1e-10 }.solve(&tiger());
    let mut actions = s.lower.actions().to_vec();
    actions.sort();
    assert_eq!(actions, vec![0, 0, 0, 1, 2], "{:?}", s.lower);
}

#[test]
fn a_raised_interrupt_stops_every_solver_at_once_with_bounds_that_hold() {
    let p = tiger();
    let flag = std::sync::atomic::AtomicBool::new(true);
    let budget = Budget { interrupt: Some(&flag), ..Budget::default() };
    let h = Hsvi { target_gap: 1e-9, budget, tolerance: 1e-10 }.solve(&p).bounds;
    let b = Pbvi { target_gap: 1e-9, budget, ..Pbvi::default() }.solve(&p).bounds;
    let e = IncrementalPruning { target_gap: 1e-9, budget, tolerance: 1e-10, initial: None }.solve(&p).unwrap().bounds;
    for (name, r) in [("hsvi", h), ("pbvi", b), ("exact", e)] {
        assert_eq!(r.stop, PomdpStop::Interrupted, "{name}");
        assert_eq!(r.iterations, 0, "{name}");
        assert!(r.lower <= TIGER_VALUE && TIGER_VALUE <= r.upper, "{name}: {r:?}");
    }
}
