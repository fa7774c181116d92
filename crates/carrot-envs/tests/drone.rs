//! The drone environment: the explicit model, the simulator, and what the
//! optimal policy does in the small preset.

use std::collections::HashMap;

use carrot_core::{seeded, Env, Mdp, MdpEnv};
use carrot_envs::drone::{self, action, Drone, DroneState, Event, Outcomes};
use carrot_envs::registry::{make_env, Made, NoModel, SimEnv};
use carrot_envs::{make, EnvsError, Options};
use rand::Rng;

fn drone_of(options: &str) -> Drone {
    drone::from_options(&Options::parse("drone", options).unwrap()).unwrap()
}

fn model_of(options: &str) -> Mdp {
    let spec = if options.is_empty() { "drone".to_string() } else { format!("drone:{options}") };
    make(&spec).unwrap()
}

#[test]
fn state_counts_are_the_product_of_the_digit_sizes_for_every_preset() {
    for (preset, states) in [("small", 23_328usize), ("medium", 829_440), ("large", 39_813_120)] {
        let d = drone_of(&format!("preset={preset}"));
        assert_eq!(d.num_states(), states, "{preset}");
        assert_eq!(d.radix().iter().product::<usize>(), states, "{preset}");
    }
    // fixed weather has one weather value, no drones one phase
    assert_eq!(drone_of("weather=calm").num_states(), 23_328 / 3);
    assert_eq!(drone_of("preset=medium,drones=0").num_states(), 829_440 / 4);
}

#[test]
fn state_indices_round_trip_through_their_digits() {
    let d = drone_of("preset=medium");
    let mut rng = seeded(3);
    for _ in 0..1000 {
        let s = rng.random_range(0..d.num_states());
        assert_eq!(d.encode(&d.decode(s)), s);
    }
    let r = d.radix();
    let last = DroneState {
        x: r[0] - 1,
        y: r[1] - 1,
        z: r[2] - 1,
        heading: r[3] - 1,
        speed: r[4] - 1,
        battery: r[5] - 1,
        weather: r[6] - 1,
        phase: r[7] - 1,
        dest: r[8] - 1,
    };
    assert_eq!(d.encode(&last), d.num_states() - 1);
    assert_eq!(d.encode(&DroneState { x: 1, ..d.decode(0) }), 1);
    assert_eq!(d.encode(&DroneState { y: 1, ..d.decode(0) }), r[0]);
}

#[test]
fn the_small_presets_model_has_rows_that_sum_to_one() {
    let m = model_of("");
    assert_eq!(m.num_states(), 23_328);
    assert_eq!(m.action_names(), drone::ACTIONS);
    let mut pairs = 0;
    for s in 0..m.num_states() {
        if m.is_terminal(s) {
            assert_eq!(m.range(s, 0).len(), 0);
            continue;
        }
        for a in 0..m.num_actions() {
            let sum: f64 = m.outcomes(s, a).map(|o| o.prob).sum();
            assert!((sum - 1.0).abs() < 1e-12, "({s}, {a}) sums to {sum}");
            assert!(m.outcomes(s, a).all(|o| o.prob > 0.0));
            pairs += 1;
        }
    }
    assert!(pairs > 10_000, "{pairs} pairs with outcomes");
    m.validate().unwrap();
}

/// The Wilson-Hilferty approximation of the chi-square quantile for `df`
/// degrees of freedom at the standard normal quantile `z`.
fn chi_square_quantile(df: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * df);
    df * (1.0 - a + z * a.sqrt()).powi(3)
}

#[test]
fn the_simulators_sampled_frequencies_match_the_models_probabilities() {
    let d = drone_of("");
    let m = model_of("");
    let mut sim = d.clone().simulator();
    let mut rng = seeded(11);
    let n = 10_000u32;
    let mut tested = 0;
    let mut widest = 0;
    for s in (0..d.num_states()).step_by(331).filter(|&s| !d.is_terminal(s)) {
        for a in [action::FORWARD, action::ASCEND, action::HOVER] {
            // group the model's outcomes by what an agent sees: next state, reward, end
            let mut expected: HashMap<(usize, u64, bool), f64> = HashMap::new();
            for o in m.outcomes(s, a) {
                *expected.entry((o.next, o.reward.to_bits(), o.terminated)).or_default() += o.prob;
            }
            if expected.len() < 2 {
                continue;
            }
            let mut counts: HashMap<(usize, u64, bool), u32> = HashMap::new();
            for _ in 0..n {
                sim.set_state(s).unwrap();
                let step = sim.step(a, &mut rng).unwrap();
                let key = (step.state, step.reward.to_bits(), step.terminated);
                assert!(expected.contains_key(&key), "({s}, {a}): the simulator gave an outcome the model lacks");
                *counts.entry(key).or_default() += 1;
            }
            let chi2: f64 = expected
                .iter()
                .map(|(k, &p)| {
                    let e = p * f64::from(n);
                    let o = f64::from(counts.get(k).copied().unwrap_or(0));
                    (o - e).powi(2) / e
                })
                .sum();
            let df = (expected.len() - 1) as f64;
            // 1 - 1e-4 quantile: a sampler that is off fails, a right one passes (the seed is fixed)
            assert!(chi2 < chi_square_quantile(df, 3.719), "({s}, {a}): chi-square {chi2} with {df} df");
            widest = widest.max(expected.len());
            tested += 1;
        }
    }
    assert!(tested >= 50, "only {tested} pairs had more than one outcome");
    assert!(widest >= 9, "no pair with gusts, weather and battery outcomes (widest {widest})");
}

/// A city with another drone, 8 headings, three speeds and bouncing
/// collisions: every branch of the transition function.
const BUSY: &str = "map=D...../..T.3./.....a/patrol 1:1:1 2:1:1 3:1:1 2:1:1,headings=8,speeds=3,crash=bounce";

#[test]
fn a_model_with_patrols_eight_headings_and_bounces_has_rows_that_sum_to_one() {
    let m = model_of(BUSY);
    assert_eq!(m.num_states(), 18 * 3 * 8 * 3 * 4 * 3 * 4);
    for s in (0..m.num_states()).filter(|&s| !m.is_terminal(s)) {
        for a in 0..m.num_actions() {
            let sum: f64 = m.outcomes(s, a).map(|o| o.prob).sum();
            assert!((sum - 1.0).abs() < 1e-12, "({s}, {a}) sums to {sum}");
        }
    }
    m.validate().unwrap();
}

#[test]
fn the_simulator_and_the_model_take_the_same_steps_with_the_same_seed() {
    for options in ["crash=bounce", BUSY] {
        same_steps(options);
    }
}

fn same_steps(options: &str) {
    let d = drone_of(options);
    let m = model_of(options);
    let mut sim = d.simulator();
    let mut env = MdpEnv::new(&m);
    let (mut rs, mut rm) = (seeded(5), seeded(5));
    let mut pick = seeded(6);
    let mut steps = 0;
    for _ in 0..200 {
        assert_eq!(sim.reset(&mut rs).unwrap(), env.reset(&mut rm).unwrap());
        loop {
            let a = pick.random_range(0..7);
            let (x, y) = (sim.step(a, &mut rs).unwrap(), env.step(a, &mut rm).unwrap());
            assert_eq!(x, y);
            assert_eq!(sim.text(), env.text());
            steps += 1;
            if x.terminated {
                break;
            }
        }
    }
    assert!(steps > 1000);
}

fn state(d: &Drone, x: usize, y: usize, z: usize, heading: usize, speed: usize, battery: usize) -> usize {
    d.encode(&DroneState { x, y, z, heading, speed, battery, weather: 0, phase: 0, dest: 0 })
}

#[test]
fn a_collision_pays_minus_ten_and_ends_the_episode_or_bounces() {
    for (crash, ends) in [("end", true), ("bounce", false)] {
        let d = drone_of(&format!("weather=calm,crash={crash},reward_battery=0"));
        // at (3, 3), altitude 1, heading east at speed 1: the building at (4, 3) is ahead
        let s = state(&d, 3, 3, 1, 1, 1, 3);
        let mut out = Outcomes::default();
        d.outcomes(s, action::FORWARD, &mut out);
        for o in out.as_slice() {
            assert_eq!(o.event, Event::Collision);
            assert_eq!(o.reward, -1.0 - 10.0);
            assert_eq!(o.terminates, ends);
            let n = d.decode(o.next);
            assert_eq!((n.x, n.y, n.z, n.speed), (3, 3, 1, 0), "stopped in the last free cell");
        }
    }
}

#[test]
fn landing_at_the_address_delivers_and_the_texts_rewards_add_up() {
    let d = drone_of("weather=calm");
    // above the address (7, 4) at altitude 1, speed 1
    let s = state(&d, 7, 4, 1, 1, 1, 3);
    let mut out = Outcomes::default();
    d.outcomes(s, action::DESCEND, &mut out);
    assert_eq!(out.as_slice().len(), 2, "the battery keeps its level or drops one");
    let level = 100.0 / 3.0;
    // base drain 1% of a level of 33.3%: 0.03 chance of a one-level drop
    for (o, (used, p)) in out.as_slice().iter().zip([(0.0, 0.97), (level, 0.03)]) {
        assert_eq!(o.event, Event::Delivered);
        assert!(o.terminates);
        assert!((o.prob - p).abs() < 1e-12, "{}", o.prob);
        assert!((o.reward - (100.0 - 1.0 - 0.1 * used)).abs() < 1e-12, "{}", o.reward);
    }
}

#[test]
fn an_empty_battery_ends_the_episode() {
    let d = drone_of("weather=calm");
    let s = state(&d, 2, 2, 1, 0, 0, 1);
    let mut out = Outcomes::default();
    d.outcomes(s, action::HOVER, &mut out);
    let exhausted: Vec<_> = out.as_slice().iter().filter(|o| o.event == Event::Exhausted).collect();
    assert_eq!(exhausted.len(), 1);
    assert!(exhausted[0].terminates && d.is_terminal(exhausted[0].next));
    // hovering drains base 1% + hover 1% of a 33.3% level
    assert!((exhausted[0].prob - 0.06).abs() < 1e-12);
}

#[test]
fn gusts_push_sideways_and_a_push_into_a_building_is_a_collision() {
    let d = drone_of("weather=windy,gust=0.2");
    // at (3, 4), altitude 1, heading east at speed 1: the next cell is the gap, walls north and south
    let s = state(&d, 3, 4, 1, 1, 1, 3);
    let mut out = Outcomes::default();
    d.outcomes(s, action::FORWARD, &mut out);
    let mut collided = 0.0;
    let mut through = 0.0;
    for o in out.as_slice() {
        if o.event == Event::Collision {
            collided += o.prob;
            assert!(o.terminates);
        } else {
            let n = d.decode(o.next);
            assert_eq!((n.x, n.y), (4, 4));
            through += o.prob;
        }
    }
    assert!((collided - 0.2).abs() < 1e-12 && (through - 0.8).abs() < 1e-12, "{collided} {through}");
}

#[test]
fn other_drones_on_their_loops_are_obstacles_at_their_phase() {
    let d = drone_of("map=D..../...../....a/patrol 2:1:1 2:2:1,weather=calm");
    assert_eq!(d.radix()[7], 2);
    // At (1, 1), altitude 1, heading east at speed 1. The other drone is at
    // (2, 1) at phase 0 and at (2, 2) at phase 1; a step from phase p ends at p + 1.
    let at = |phase| {
        d.encode(&DroneState { x: 1, y: 1, z: 1, heading: 1, speed: 1, battery: 3, weather: 0, phase, dest: 0 })
    };
    let mut out = Outcomes::default();
    d.outcomes(at(0), action::FORWARD, &mut out);
    assert!(out.as_slice().iter().all(|o| o.event == Event::None), "(2, 1) is free at phase 1");
    d.outcomes(at(1), action::FORWARD, &mut out);
    assert!(out.as_slice().iter().all(|o| o.event == Event::Collision), "(2, 1) is taken at phase 0");
}

#[test]
fn a_model_over_the_cap_is_a_simulator_and_make_says_how_to_get_the_model() {
    // over the lower bound (99,288), under the count: the count decides
    let e = make("drone:max_transitions=500000").unwrap_err();
    match &e {
        EnvsError::NoModel { env, why: NoModel::OverCap { transitions, exact: true, cap: 500_000 } } => {
            assert_eq!(env, "drone:max_transitions=500000");
            assert_eq!(*transitions, 945_984);
        }
        other => panic!("{other:?}"),
    }
    // under the lower bound: no count
    let e = make("drone:max_transitions=1000").unwrap_err();
    assert!(matches!(e, EnvsError::NoModel { why: NoModel::OverCap { transitions: 99_288, exact: false, .. }, .. }));
    assert!(e.to_string().contains("max_transitions=N raises it"), "{e}");
    match make_env("drone:max_transitions=1000").unwrap() {
        Made::Simulator(sim) => {
            assert_eq!(sim.spec().states, Some(23_328));
            assert!(matches!(sim.env, SimEnv::Drone(_)));
        }
        Made::Model(_) => panic!("a model over its cap"),
    }
    // when both exist, the model wins
    assert!(matches!(make_env("drone:max_transitions=945984").unwrap(), Made::Model(_)));
}

#[test]
fn the_large_city_is_a_simulator_decided_from_the_lower_bound_without_enumerating_it() {
    let started = std::time::Instant::now();
    let Made::Simulator(sim) = make_env("drone:preset=large").unwrap() else { panic!("large is a model") };
    match sim.why() {
        NoModel::OverCap { transitions, exact: false, cap } => {
            assert!(*transitions > *cap, "{transitions} <= {cap}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(sim.spec().states, Some(39_813_120));
    // the bound is a bound: on the small city, the live states times the
    // actions are at most the transitions, which are at most 18 times as many
    let d = carrot_envs::drone::from_spec("drone").unwrap().unwrap();
    let live = (0..d.num_states()).filter(|&s| !d.is_terminal(s)).count() as u64;
    assert_eq!(d.count_live_states(), live);
    assert!(d.transitions_at_least() <= d.count_transitions());
    assert!(started.elapsed().as_secs() < 60);
}

#[test]
fn the_continuous_drone_is_a_simulator_only() {
    let Made::Simulator(sim) = make_env("drone-continuous:weather=calm").unwrap() else { panic!() };
    assert_eq!(sim.why(), &NoModel::Continuous);
    assert!(matches!(sim.env, SimEnv::ContinuousDrone(_)));
    let e = make("drone-continuous").unwrap_err();
    assert!(e.to_string().starts_with("drone-continuous has no explicit model: its state is real-valued"), "{e}");
    assert!(make_env("drone-continuous:presett=small").unwrap_err().to_string().contains("did you mean `preset`"));
}

#[test]
fn bad_options_and_maps_are_clear_errors() {
    let msg = |spec: &str| make(spec).unwrap_err().to_string();
    assert_eq!(msg("drone:preset=huge"), "drone: option `preset=huge`: expected one of small, medium, large");
    assert_eq!(msg("drone:headings=6"), "drone: headings: expected 4 or 8, found 6");
    assert!(msg("drone:map=D.?/..a").contains("row 0, column 2: expected one of . T 1-9 D a-z, found '?'"));
    assert!(
        msg("drone:map=D9./99./..a").contains("cannot be reached from the depot"),
        "{}",
        msg("drone:map=D9./99./..a")
    );
    assert!(msg("drone:map=D.D/..a").contains("exactly one depot"));
    assert!(msg("drone:drones=3").contains("drones: expected at most the number of patrol loops"));
    assert!(msg("drone:map=D.a/patrol 9:9:1").contains("outside the map"));
    assert_eq!(msg("drone:speeds=00"), "drone: speeds: expected at least 1 speed level, found 0");
    assert!(msg("drone:weather=foggy").contains("expected one of markov, calm, windy, rain"));
}

#[test]
fn a_seed_generates_the_city_and_the_same_seed_the_same_city() {
    let a = drone_of("seed=4");
    let b = drone_of("seed=4");
    let c = drone_of("seed=5");
    assert_eq!(a.city(), b.city());
    assert_ne!(a.city(), c.city());
    assert_ne!(a.city().to_text(), drone::SMALL_MAP);
    let medium = drone_of("preset=medium");
    assert_eq!(medium.city().patrols.len(), 2);
    assert_eq!(medium.city().addresses.len(), 2);
}

/// The model as the builder makes it from the outcomes given one by one
/// (what `Drone::model` did before it handed the builder columns).
fn model_staged_one_by_one(d: &Drone) -> Mdp {
    let (ns, na) = (d.num_states(), drone::ACTIONS.len());
    let mut b = carrot_core::MdpBuilder::new(ns, na);
    let mut out = Outcomes::default();
    for s in 0..ns {
        if d.is_terminal(s) {
            b.terminal(s);
            continue;
        }
        for a in 0..na {
            d.outcomes(s, a, &mut out);
            for o in out.as_slice() {
                let spec = carrot_core::OutcomeSpec::new(o.next, o.prob, o.reward);
                b.outcome(s, a, spec.terminates(o.terminates).text(o.event.text()));
            }
        }
    }
    b.name(drone::NAME)
        .action_names(drone::ACTIONS.iter().map(|a| a.to_string()).collect())
        .start(d.start())
        .discount(d.config().discount)
        .max_steps(d.config().max_steps);
    if ns <= 100_000 {
        b.state_names((0..ns).map(|s| d.state_name(s)).collect());
    }
    b.build().unwrap()
}

#[test]
fn the_model_built_from_columns_is_the_model_staged_outcome_by_outcome() {
    for options in ["preset=small", BUSY, "preset=small,weather=calm"] {
        let d = drone_of(options);
        assert_eq!(d.model().unwrap(), model_staged_one_by_one(&d), "{options}");
    }
}
