//! An α-vector policy graded honestly: run by a belief-tracking agent in the
//! one episode loop, and valued exactly on the beliefs it reaches.

use carrot_algos::driver::{Budget as Episodes, Run};
use carrot_algos::pomdp::{alpha_policy_value, AlphaSet, BeliefAgent, Budget, Hsvi, Pomdp};
use carrot_core::{EpisodeStats, Event, MdpEnv, Observe, Observer, TimeLimit};

fn tiger_mdp() -> carrot_core::Mdp {
    let path = format!("{}/../../examples/tiger.POMDP", env!("CARGO_MANIFEST_DIR"));
    carrot_formats::cassandra::parse(&std::fs::read_to_string(&path).unwrap(), "tiger.POMDP", &[]).unwrap()
}

fn hsvi_policy(p: &Pomdp, gap: f64) -> (AlphaSet, f64, f64) {
    let s = Hsvi { target_gap: gap, budget: Budget::default(), tolerance: 1e-10 }.solve(p);
    (s.lower, s.bounds.lower, s.bounds.upper)
}

#[derive(Default)]
struct Discounted(Vec<f64>);

impl Observer for Discounted {
    fn observe(&mut self, e: &Event) {
        if let Event::Episode(EpisodeStats { discounted_return, .. }) = e {
            self.0.push(*discounted_return);
        }
    }
}

#[test]
fn tigers_hsvi_policy_is_a_five_node_controller_worth_its_lower_bound_or_more() {
    let p = Pomdp::new(&tiger_mdp(), None).unwrap();
    let (alphas, lower, upper) = hsvi_policy(&p, 1e-4);
    let v = alpha_policy_value(&p, &alphas, 1 << 20, 1e-12, &mut || false).unwrap();
    // Listen at 1/2, 0.85 and 0.15; open at 0.97 and 0.03: five beliefs.
    assert!(v.closed, "{v:?}");
    assert_eq!(v.nodes, 5);
    assert!(v.width() < 1e-9, "{v:?}");
    // A lower bound made of backups is improvable: its greedy policy is worth at
    // least the bound, and no policy is worth more than the optimum's upper bound.
    assert!(v.lower >= lower - 1e-9 && v.upper <= upper + 1e-9, "{v:?} not in [{lower}, {upper}]");
    assert!((v.lower - 19.371_368_3).abs() < 1e-6, "{v:?}");
}

#[test]
fn listening_for_ever_is_worth_minus_twenty_and_a_capped_exploration_still_brackets_it() {
    let p = Pomdp::new(&tiger_mdp(), None).unwrap();
    let mut listen = AlphaSet::new(2);
    listen.push(0, &[-20.0, -20.0]);
    // The beliefs run to certainty, where they meet on the grid: a finite controller.
    let v = alpha_policy_value(&p, &listen, 1 << 20, 1e-12, &mut || false).unwrap();
    assert!(v.closed, "{v:?}");
    assert!((v.lower + 20.0).abs() < 1e-9 && (v.upper + 20.0).abs() < 1e-9, "{v:?}");
    // Twenty belief entries: ten beliefs, the others given the bounds of every value.
    let v = alpha_policy_value(&p, &listen, 20, 1e-12, &mut || false).unwrap();
    assert!(!v.closed && v.nodes < 20, "{v:?}");
    assert!(v.lower <= -20.0 && v.upper >= -20.0 && v.width() > 1.0, "{v:?}");
}

#[test]
fn the_belief_tracking_agent_earns_the_exact_value_in_the_episode_loop() {
    let mdp = tiger_mdp();
    let p = Pomdp::new(&mdp, None).unwrap();
    let (alphas, _, _) = hsvi_policy(&p, 1e-4);
    let exact = alpha_policy_value(&p, &alphas, 1 << 20, 1e-12, &mut || false).unwrap().lower;
    let mut agent = BeliefAgent::new(&p, &alphas).unwrap();
    // 0.95^400 * 4000 < 1e-5: the time limit costs nothing measurable.
    let mut env = TimeLimit::with_limit(MdpEnv::new(&mdp), Some(400));
    let run = Run::new(Episodes::Episodes(20_000)).observing(Observe::Percept).discounted(0.95);
    let (mut a, mut e) = (carrot_core::rng::seeded(7), carrot_core::rng::seeded(8));
    let mut seen = Discounted::default();
    carrot_algos::driver::run_episodes(&mut env, &mut agent, &run, &mut a, &mut e, &mut seen).unwrap();
    assert_eq!(agent.surprises(), 0);
    let n = seen.0.len() as f64;
    let mean = seen.0.iter().sum::<f64>() / n;
    let sd = (seen.0.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let z = (mean - exact) / (sd / n.sqrt());
    assert!(z.abs() < 4.0, "mean {mean} vs exact {exact}: z = {z}");
}

#[test]
fn a_policy_that_does_not_fit_the_model_is_refused() {
    let p = Pomdp::new(&tiger_mdp(), None).unwrap();
    assert!(BeliefAgent::new(&p, &AlphaSet::new(2)).is_err());
    let mut three = AlphaSet::new(3);
    three.push(0, &[0.0; 3]);
    assert!(alpha_policy_value(&p, &three, 100, 1e-9, &mut || false).is_err());
    let mut bad = AlphaSet::new(2);
    bad.push(7, &[0.0; 2]);
    assert!(BeliefAgent::new(&p, &bad).is_err());
}
