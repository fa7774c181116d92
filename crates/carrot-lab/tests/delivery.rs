//! The drone's stated baseline and the delivery rates `carrot eval`
//! reports where no model exists.

use carrot_core::MdpEnv;
use carrot_envs::drone::{self, Baseline};
use carrot_lab::delivery::baseline_in;
use carrot_lab::grading::EvalOptions;

fn opts(episodes: u64) -> EvalOptions {
    EvalOptions { episodes, ..EvalOptions::default() }
}

#[test]
fn the_baseline_delivers_every_package_in_calm_air_and_its_route_is_the_shortest() {
    let d = drone::from_spec("drone:weather=calm").unwrap().unwrap();
    let b = Baseline::new(&d);
    // the small map: depot (1, 4), address (7, 4), the gap in the wall at (4, 4); top level 2
    assert_eq!(b.cruise_level(0), 2);
    assert_eq!(b.distance(0, 1, 4), Some(6));
    assert_eq!(b.distance(0, 4, 3), None, "the wall is a wall");
    let r = baseline_in(d.clone().simulator(), &d, "drone:weather=calm", &opts(50)).unwrap();
    // no gust, no collision; the battery drops at random, and sometimes runs out
    assert_eq!((r.episodes, r.crashed), (50, 0), "{r:?}");
    assert_eq!(r.delivered + r.exhausted, 50, "{r:?}");
    assert!(r.delivered >= 45, "{r:?}");
    assert!(r.mean_battery_used() > 0.0 && r.mean_battery_used() < 100.0, "{r:?}");
    // the same rule on the explicit model flies the same episodes
    let m = d.model().unwrap();
    let on_model = baseline_in(MdpEnv::new(&m), &d, "drone:weather=calm", &opts(50)).unwrap();
    assert_eq!(on_model, r);
}

#[test]
fn in_gusts_the_baseline_crashes_sometimes_and_the_rates_add_up() {
    let d = drone::from_spec("drone").unwrap().unwrap();
    let r = baseline_in(d.clone().simulator(), &d, "drone", &opts(400)).unwrap();
    assert_eq!(r.episodes, 400);
    assert!(r.delivered + r.crashed + r.exhausted <= 400 + r.crashed.min(r.exhausted), "{r:?}");
    assert!(r.delivery_rate() > 0.5 && r.crash_rate() > 0.0, "{r:?}");
}

#[test]
fn the_baseline_flies_the_medium_and_large_cities_on_their_simulators() {
    for spec in ["drone:preset=medium", "drone:preset=large"] {
        let d = drone::from_spec(spec).unwrap().unwrap();
        let r = baseline_in(d.clone().simulator(), &d, spec, &opts(100)).unwrap();
        assert!(r.delivered > 0, "{spec}: {r:?}");
        eprintln!("{spec}: {}", r.line());
    }
}
