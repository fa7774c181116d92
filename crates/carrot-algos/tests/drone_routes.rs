//! What the optimal policy does in the drone's small preset: value
//! iteration flies a shortest collision-free route in calm air and keeps a
//! margin from buildings in gusts.

use std::collections::{HashMap, VecDeque};

use carrot_algos::planners::ValueIteration;
use carrot_core::{seeded, Env, Mdp, MdpEnv};
use carrot_envs::drone::{self, Drone, DroneState, Event, Outcomes};
use carrot_envs::{make, Options};

fn drone_of(options: &str) -> Drone {
    drone::from_options(&Options::parse("drone", options).unwrap()).unwrap()
}

fn model_of(options: &str) -> Mdp {
    let spec = if options.is_empty() { "drone".to_string() } else { format!("drone:{options}") };
    make(&spec).unwrap()
}

fn solve(m: &Mdp) -> Vec<usize> {
    let vi = ValueIteration { tolerance: 1e-6, ..Default::default() };
    vi.solve(m, &mut ()).unwrap().policy.0
}

/// The greedy action of `policy` followed along the most likely outcome
/// (the first of equals) from the start state, until the episode ends:
/// the states visited and the events.
fn most_likely_route(d: &Drone, policy: &[usize], limit: usize) -> Vec<(usize, Event)> {
    let mut s = d.start()[0].0;
    let mut route = vec![(s, Event::None)];
    let mut out = Outcomes::default();
    for _ in 0..limit {
        d.outcomes(s, policy[s], &mut out);
        let best = out.as_slice().iter().fold(None::<&drone::DroneOutcome>, |b, o| match b {
            Some(b) if b.prob >= o.prob => Some(b),
            _ => Some(o),
        });
        let o = best.unwrap();
        route.push((o.next, o.event));
        s = o.next;
        if o.terminates || d.is_terminal(s) {
            break;
        }
    }
    route
}

/// Fewest steps from the start to a delivery over collision-free moves, by
/// breadth-first search over the drone's position, altitude, heading and
/// speed (weather fixed, no other drones, battery held full).
fn bfs_steps_to_delivery(d: &Drone) -> usize {
    let start = d.start()[0].0;
    let full = d.decode(start).battery;
    let mut dist = HashMap::from([(start, 0usize)]);
    let mut queue = VecDeque::from([start]);
    let mut out = Outcomes::default();
    while let Some(s) = queue.pop_front() {
        for a in 0..d.num_actions() {
            d.outcomes(s, a, &mut out);
            for o in out.as_slice() {
                match o.event {
                    Event::Delivered => return dist[&s] + 1,
                    Event::None => {
                        let next = d.encode(&DroneState { battery: full, ..d.decode(o.next) });
                        if !dist.contains_key(&next) {
                            dist.insert(next, dist[&s] + 1);
                            queue.push_back(next);
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    panic!("no route to the address")
}

#[test]
fn in_calm_weather_without_drones_value_iteration_flies_a_shortest_collision_free_route() {
    // The battery term is off so that the fastest route is the optimal one.
    let options = "weather=calm,drones=0,reward_battery=0";
    let (d, m) = (drone_of(options), model_of(options));
    let policy = solve(&m);
    let shortest = bfs_steps_to_delivery(&d);
    assert!(shortest >= 8, "the address is 6 cells away, plus take-off and landing: {shortest}");
    // every episode, whatever the battery does, delivers in the fewest steps
    let mut env = MdpEnv::new(&m);
    let mut rng = seeded(7);
    for _ in 0..20 {
        let mut s = env.reset(&mut rng).unwrap().state;
        let mut steps = 0;
        loop {
            let st = d.decode(s);
            assert!(!d.city().blocked(st.x, st.y, st.z), "the route enters an obstacle at {}", d.state_name(s));
            let step = env.step(policy[s], &mut rng).unwrap();
            steps += 1;
            assert_ne!(env.text(), "collision");
            s = step.state;
            if step.terminated {
                assert_eq!(env.text(), "delivered");
                break;
            }
            assert!(steps < 100);
        }
        assert_eq!(steps, shortest);
    }
}

/// Whether a gust at `s` (one cell left or right of the heading) would hit
/// the map's edge or an obstacle.
fn gust_could_hit(d: &Drone, s: usize) -> bool {
    let st = d.decode(s);
    let c = d.city();
    let h = d.config().headings;
    let dirs8 = [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];
    [h - h / 4, h / 4].iter().any(|&side| {
        let (dx, dy) = dirs8[((st.heading + side) % h) * (8 / h)];
        let (x, y) = (st.x as isize + dx, st.y as isize + dy);
        x < 0 || y < 0 || x >= c.width as isize || y >= c.height as isize || c.blocked(x as usize, y as usize, st.z)
    })
}

#[test]
fn with_gusts_value_iteration_keeps_a_margin_from_buildings() {
    // In calm air the optimal route threads the one-cell gap in the wall...
    let calm = drone_of("weather=calm,drones=0");
    let route = most_likely_route(&calm, &solve(&model_of("weather=calm,drones=0")), 100);
    assert_eq!(route.last().unwrap().1, Event::Delivered);
    let airborne = |d: &Drone, s: usize| d.decode(s).z > 0;
    assert!(route.iter().any(|&(s, _)| airborne(&calm, s) && gust_could_hit(&calm, s)), "the calm route keeps clear");
    // ...in gusts it flies where no gust can push it into a building or off the map.
    let windy = drone_of("weather=windy,drones=0");
    let route = most_likely_route(&windy, &solve(&model_of("weather=windy,drones=0")), 100);
    assert_eq!(route.last().unwrap().1, Event::Delivered);
    for &(s, _) in &route {
        assert!(!(airborne(&windy, s) && gust_could_hit(&windy, s)), "no margin at {}", windy.state_name(s));
    }
}
