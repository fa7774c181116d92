//! `carrot play` on the drone (docs/drone.md): the city with the route as
//! text, and the first episode's route and altitude profile as pictures.

mod util;

use util::{fails, ok, path, tmp};

#[test]
fn play_drone_small_traces_each_step_draws_the_city_with_the_route_and_writes_both_pictures() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "drone:preset=small,weather=calm", "--episodes", "5000", "--out", &q, "--progress", "none"]);
    let (route, profile) = (path(&d, "route.png"), path(&d, "profile.svg"));
    let args = ["play", "drone:preset=small,weather=calm", &q, "--seed", "0", "--route", &route, "--profile", &profile];
    let out = ok(&args);
    // Traced (stdout is not a terminal): a line per step from the depot, landed, heading north ...
    assert!(out.contains("episode 0 step 0: x1 y4 z0 N v0 b3 calm p0 ->a --"), "{out}");
    // ... then the city: the two buildings of the wall (#), the depot and the address, the route (o), the drone.
    let map: Vec<&str> = out.lines().filter(|l| l.len() == 17 && !l.contains("step")).collect();
    assert_eq!(map.len(), 9, "{out}");
    assert_eq!((map[3], map[5]), (". . . . # . . . .", ". . . . # . . . ."), "{out}");
    assert!(map[4].starts_with(". D o"), "{out}");
    assert!(map.iter().any(|l| l.contains('@') || l.contains('^')), "{out}");
    assert!(out.contains("episode 0: return"), "{out}");
    // The same seed gives the same bytes.
    assert_eq!(ok(&args), out);
    // The pictures: a PNG of the route's size and an SVG.
    let png = std::fs::read(&route).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let (w, h) =
        (u32::from_be_bytes(png[16..20].try_into().unwrap()), u32::from_be_bytes(png[20..24].try_into().unwrap()));
    assert_eq!((w, h), (62 * 9 + 150, 62 * 9 + 70));
    let svg = std::fs::read_to_string(&profile).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("altitude (levels)"), "{}", &svg[..200.min(svg.len())]);
}

#[test]
fn route_pictures_of_an_environment_that_is_not_a_drone_are_a_usage_error() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "delivery-grid", "--out", &q]);
    fails(&["play", "delivery-grid", &q, "--route", &path(&d, "r.png")], 2, "is not a drone environment");
    fails(&["play", "drone", &q, "--route", &path(&d, "r.gif")], 2, "name a .svg or .png file");
}
