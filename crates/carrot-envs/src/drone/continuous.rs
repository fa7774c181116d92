//! [`ContinuousDrone`]: the drone beyond tabular, a generative simulator
//! with a real-valued position, speed and battery and a continuous wind.
//!
//! The same city, the same seven actions, the same reward terms with the
//! same weights and the same episode ends as [`Drone`] (docs/drone.md).
//! What is continuous:
//!
//! * **Position** `(x, y)` is a point of `[0, W) x [0, H)` (cell `(i, j)`
//!   is `[i, i + 1) x [j, j + 1)`); the episode starts at the centre of the
//!   depot's cell. Altitude stays a whole level `z` (ascend and descend
//!   move one level), heading one of the 4 or 8 compass points.
//! * **Speed** changes by [`ACCEL`] (half a cell per step) per `forward` or
//!   `backward`, between 0 and the top speed k.
//! * **Wind** `w = (wx, wy)`, in cells per step, follows a first-order
//!   autoregressive process whose noise depends on the weather:
//!   `w' = clamp(rho w + sigma(weather) (n1, n2), WIND_MAX)` with `n1, n2`
//!   standard normals (Box-Muller from two uniform draws), [`Wind`].
//! * **Battery** is a percentage: a step uses exactly the drain of
//!   docs/drone.md (`base + per_speed * speed + climb + hover + weather`
//!   percent), paid at `reward_battery` per percent; none left ends the
//!   episode.
//!
//! # One step
//!
//! 1. The action changes speed, heading or altitude, as in [`Drone`]; a
//!    climb or descent into an obstacle or another drone is a collision.
//!    Landed, the speed is 0 and the drone does not drift.
//! 2. The wind moves (one step of its process), and the weather along its
//!    Markov chain (one uniform draw, the chain of the [`DroneConfig`]).
//! 3. Airborne and not collided, the drone moves by `speed * dir(heading) +
//!    w` along a straight segment, checked every [`SUBSTEP`] of a cell: the
//!    map's edge, an obstacle or another drone's cell (at the new phase) is
//!    a collision, which stops the drone at the last free point with speed 0
//!    (the wind still blows).
//! 4. Landing at the destination's cell delivers; rewards and ends exactly
//!    as [`Drone`]'s (`crash=end|bounce`).
//!
//! A step draws exactly three uniform numbers from the environment's
//! stream (two for the wind, one for the weather), a reset one (the
//! destination), whatever happens: the same seed gives the same episode.
//!
//! # Observations
//!
//! The index a step returns is the *discretized* state: the state of
//! [`Drone`] whose cell holds the point, speed and battery rounded to the
//! nearest level (halves up), so a tabular learner runs here on the same
//! index space as on the discrete drone. The feature vector
//! ([`carrot_core::Env::features`]) is `x, y, z, heading, speed, weather,
//! destination`, each with its natural unit (a cell, a level, a compass
//! point, [`ACCEL`]): what the drone's instruments tell it. The battery
//! and the wind drive the dynamics and the rewards but are not shown.

use carrot_core::{Env, EnvError, EnvSpec, FeatureSpace, Reset, Step};
use rand::Rng;

use super::{action, Crash, Drone, DroneConfig, DroneState, Event, WeatherMode, ACTIONS};

/// The registry name of the continuous variant.
pub const NAME: &str = "drone-continuous";

/// The change of speed of one `forward` or `backward`, in cells per step.
pub const ACCEL: f64 = 0.5;
/// The longest piece of a move checked for collisions, in cells.
pub const SUBSTEP: f64 = 0.25;
/// The strongest wind, in cells per step (each component).
pub const WIND_MAX: f64 = 0.5;

/// The wind's process: `w' = clamp(persistence w + sigma[weather] n, WIND_MAX)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wind {
    /// How much of the last step's wind remains (0.6).
    pub persistence: f64,
    /// The noise by weather, calm, windy, rain, in cells per step ((0, 0.1, 0.05): rain half of windy, as the gusts).
    pub sigma: [f64; 3],
}

impl Default for Wind {
    fn default() -> Self {
        Wind { persistence: 0.6, sigma: [0.0, 0.1, 0.05] }
    }
}

/// Where the drone is, continuously.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousState {
    /// East, in cells, in `[0, W)`.
    pub x: f64,
    /// South, in cells, in `[0, H)`.
    pub y: f64,
    /// Altitude level (0: landed).
    pub z: usize,
    /// Heading, a compass point.
    pub heading: usize,
    /// Forward speed, cells per step, in `[0, k]`.
    pub speed: f64,
    /// Battery, percent of full.
    pub battery: f64,
    /// Weather index (as [`DroneState::weather`]).
    pub weather: usize,
    /// The wind, cells per step.
    pub wind: (f64, f64),
    /// Patrol phase.
    pub phase: usize,
    /// Destination address.
    pub dest: usize,
}

/// The continuous drone (see the [module documentation](self)). Wrap it in
/// a [`carrot_core::TimeLimit`] for the configured time limit.
#[derive(Debug, Clone)]
pub struct ContinuousDrone {
    drone: Drone,
    wind: Wind,
    spec: EnvSpec,
    space: FeatureSpace,
    st: ContinuousState,
    running: bool,
    last: Event,
}

impl ContinuousDrone {
    /// The continuous variant of `drone` (its city, actions, rewards, ends, weather chain and time limit).
    pub fn new(drone: Drone) -> ContinuousDrone {
        ContinuousDrone::with_wind(drone, Wind::default())
    }

    /// With the wind process `wind`.
    pub fn with_wind(drone: Drone, wind: Wind) -> ContinuousDrone {
        let c = drone.config();
        let spec = EnvSpec {
            states: Some(drone.num_states()),
            actions: ACTIONS.len(),
            percepts: None,
            state_names: Vec::new().into(),
            action_names: ACTIONS.iter().map(|a| a.to_string()).collect::<Vec<_>>().into(),
            percept_names: Vec::new().into(),
            discount: c.discount,
            max_steps: c.max_steps,
        };
        let r = drone.radix();
        let top = |n: usize| n.saturating_sub(1) as f64;
        let space = FeatureSpace {
            names: ["x", "y", "z", "heading", "speed", "weather", "destination"].map(String::from).to_vec(),
            low: vec![0.0; 7],
            high: vec![r[0] as f64, r[1] as f64, top(r[2]), top(r[3]), c.max_speed as f64, top(r[6]), top(r[8])],
            unit: vec![1.0, 1.0, 1.0, 1.0, ACCEL, 1.0, 1.0],
        };
        let st = ContinuousDrone::start_state(&drone, 0);
        ContinuousDrone { drone, wind, spec, space, st, running: false, last: Event::None }
    }

    fn start_state(drone: &Drone, dest: usize) -> ContinuousState {
        let (x, y) = drone.city().depot;
        ContinuousState {
            x: x as f64 + 0.5,
            y: y as f64 + 0.5,
            z: 0,
            heading: 0,
            speed: 0.0,
            battery: 100.0,
            weather: 0,
            wind: (0.0, 0.0),
            phase: 0,
            dest,
        }
    }

    /// The discrete environment this one is the continuous variant of.
    pub fn drone(&self) -> &Drone {
        &self.drone
    }

    /// The current state.
    pub fn state(&self) -> &ContinuousState {
        &self.st
    }

    /// What the last step did.
    pub fn last_event(&self) -> Event {
        self.last
    }

    /// The discretized index of `st`: the [`Drone`] state whose cell holds
    /// the point, speed and battery rounded to the nearest level (halves up).
    pub fn discretize(&self, st: &ContinuousState) -> usize {
        let c = self.drone.config();
        let city = self.drone.city();
        let cell = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        let levels = c.battery_levels - 1;
        let battery = ((st.battery / self.drone.level_percent).round().max(0.0) as usize).min(levels);
        // A point whose battery rounds to empty but is not: the lowest level with charge.
        let battery = if battery == 0 && st.battery > 0.0 { 1 } else { battery };
        self.drone.encode(&DroneState {
            x: cell(st.x, city.width),
            y: cell(st.y, city.height),
            z: st.z,
            heading: st.heading,
            speed: (st.speed.round() as usize).min(c.max_speed),
            battery,
            weather: st.weather,
            phase: st.phase,
            dest: st.dest,
        })
    }

    /// Whether the point `(x, y)` at level `z` is on the map and free at phase `p`.
    fn free_at(&self, x: f64, y: f64, z: usize, p: usize) -> bool {
        x >= 0.0 && y >= 0.0 && self.drone.free(x.floor() as isize, y.floor() as isize, z, p)
    }

    /// One move of the drone (steps 1 to 4 of the module documentation),
    /// given the step's three uniform draws; returns the reward and the event.
    fn advance(&mut self, a: usize, u: [f64; 3]) -> (f64, Event, bool) {
        let c: &DroneConfig = self.drone.config();
        let (crash, weights, drain, levels, hd, k) =
            (c.crash, c.weights, c.drain, c.city.levels, c.headings, c.max_speed as f64);
        let dest_cell = c.city.addresses[self.st.dest];
        let next_weather = match c.weather {
            WeatherMode::Markov(m) => {
                let row = m[self.st.weather];
                if u[2] < row[0] {
                    0
                } else if u[2] < row[0] + row[1] {
                    1
                } else {
                    2
                }
            }
            WeatherMode::Fixed(_) => 0,
        };
        let weather = self.drone.weather_of(self.st.weather) as usize;
        let mut st = self.st;
        let p2 = (st.phase + 1) % self.drone.radix()[7];
        match a {
            action::FORWARD => st.speed = (st.speed + ACCEL).min(k),
            action::BACKWARD => st.speed = (st.speed - ACCEL).max(0.0),
            action::TURN_LEFT => st.heading = (st.heading + hd - 1) % hd,
            action::TURN_RIGHT => st.heading = (st.heading + 1) % hd,
            action::HOVER => st.speed = 0.0,
            _ => {}
        }
        let mut collided = false;
        let mut climbed = false;
        let target = match a {
            action::ASCEND if st.z + 1 < levels => st.z + 1,
            action::DESCEND => st.z.saturating_sub(1),
            _ => st.z,
        };
        if target != st.z {
            if self.free_at(st.x, st.y, target, p2) {
                climbed = target > st.z;
                st.z = target;
            } else {
                collided = true;
                st.speed = 0.0;
            }
        }
        // The wind: Box-Muller normals from the first two draws.
        let radius = (-2.0 * (1.0 - u[0]).ln()).sqrt();
        let angle = std::f64::consts::TAU * u[1];
        let sigma = self.wind.sigma[weather];
        let blow = |w: f64, n: f64| (self.wind.persistence * w + sigma * n).clamp(-WIND_MAX, WIND_MAX);
        st.wind = (blow(st.wind.0, radius * angle.cos()), blow(st.wind.1, radius * angle.sin()));
        if st.z == 0 {
            st.speed = 0.0;
        } else if !collided {
            let (dx, dy) = self.drone.dir(st.heading);
            let (mx, my) = (st.speed * dx as f64 + st.wind.0, st.speed * dy as f64 + st.wind.1);
            let pieces = ((mx.abs().max(my.abs())) / SUBSTEP).ceil().max(1.0) as usize;
            let (sx, sy) = (mx / pieces as f64, my / pieces as f64);
            for _ in 0..pieces {
                let (nx, ny) = (st.x + sx, st.y + sy);
                if self.free_at(nx, ny, st.z, p2) {
                    (st.x, st.y) = (nx, ny);
                } else {
                    collided = true;
                    st.speed = 0.0;
                    break;
                }
            }
        }
        let hovering = a == action::HOVER && st.z > 0;
        let percent = drain.base
            + drain.weather[weather]
            + if climbed { drain.climb } else { 0.0 }
            + if hovering { drain.hover } else { 0.0 }
            + drain.per_speed * st.speed;
        let used = percent.min(st.battery);
        st.battery -= used;
        let at = (st.x.floor() as usize, st.y.floor() as usize);
        let delivered = st.z == 0 && at == dest_cell && !collided;
        let exhausted = st.battery <= 0.0 && !delivered;
        let mut reward = weights.step + weights.battery * used;
        if delivered {
            reward += weights.delivery;
        }
        if collided {
            reward += weights.collision;
        }
        st.weather = next_weather;
        st.phase = p2;
        self.st = st;
        let event = match (delivered, collided, exhausted) {
            (true, _, _) => Event::Delivered,
            (_, true, true) => Event::CollisionExhausted,
            (_, true, false) => Event::Collision,
            (_, false, true) => Event::Exhausted,
            _ => Event::None,
        };
        (reward, event, delivered || exhausted || (collided && crash == Crash::End))
    }
}

impl Env for ContinuousDrone {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        let u: f64 = rng.random();
        let n = self.drone.city().addresses.len();
        let dest = ((u * n as f64) as usize).min(n - 1);
        self.st = ContinuousDrone::start_state(&self.drone, dest);
        self.running = true;
        self.last = Event::None;
        Ok(Reset { state: self.discretize(&self.st), percept: None })
    }

    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::new("step called before reset or after the episode ended"));
        }
        if action >= ACTIONS.len() {
            return Err(EnvError::new(format!(
                "action {action} is out of range: the environment has actions 0..{}",
                ACTIONS.len()
            )));
        }
        let u = [rng.random(), rng.random(), rng.random()];
        let (reward, event, terminated) = self.advance(action, u);
        self.running = !terminated;
        self.last = event;
        Ok(Step { state: self.discretize(&self.st), percept: None, reward, terminated, truncated: false })
    }

    fn text(&self) -> &str {
        self.last.text()
    }

    fn feature_space(&self) -> Option<&FeatureSpace> {
        Some(&self.space)
    }

    #[inline]
    fn features(&self, out: &mut [f64]) {
        let s = &self.st;
        let v = [s.x, s.y, s.z as f64, s.heading as f64, s.speed, s.weather as f64, s.dest as f64];
        out.copy_from_slice(&v);
    }
}

/// The continuous variant of a `drone` spec's options (`preset=small,weather=calm`).
///
/// ```
/// use carrot_core::{seeded, Env};
/// use carrot_envs::drone::{action, continuous};
/// let mut env = continuous::simulator("preset=small").unwrap();
/// assert_eq!(env.feature_space().unwrap().dims(), 7);
/// env.reset(&mut seeded(0)).unwrap();
/// let step = env.step(action::ASCEND, &mut seeded(1)).unwrap();
/// assert_eq!(env.state().z, 1);
/// assert!((step.reward - (-1.0 - 0.1 * 3.0)).abs() < 1e-12); // a second and 3% of battery (base 1, climb 2)
/// ```
pub fn simulator(options: &str) -> Result<ContinuousDrone, crate::error::EnvsError> {
    Ok(ContinuousDrone::new(super::from_options(&crate::options::Options::parse(super::NAME, options)?)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::seeded;

    fn small(options: &str) -> ContinuousDrone {
        simulator(options).unwrap()
    }

    /// Fly `actions` from a reset and return the rewards and the last step.
    fn fly(env: &mut ContinuousDrone, actions: &[usize], seed: u64) -> (Vec<f64>, Step) {
        let mut rng = seeded(seed);
        env.reset(&mut rng).unwrap();
        let mut rewards = Vec::new();
        let mut last = None;
        for &a in actions {
            let s = env.step(a, &mut rng).unwrap();
            rewards.push(s.reward);
            last = Some(s);
            if s.terminated {
                break;
            }
        }
        (rewards, last.unwrap())
    }

    #[test]
    fn in_calm_air_the_straight_route_through_the_gap_delivers_with_the_discrete_rewards() {
        // Depot (1, 4), address (7, 4), the gap at (4, 4): ascend, turn east, speed 1, six cells, stop, land.
        use action::*;
        let mut env = small("weather=calm");
        let route = [ASCEND, TURN_RIGHT, FORWARD, FORWARD, FORWARD, FORWARD, FORWARD, FORWARD, HOVER, DESCEND];
        let (rewards, last) = fly(&mut env, &route, 0);
        assert!(last.terminated);
        assert_eq!(env.last_event(), Event::Delivered);
        let st = env.state();
        assert_eq!((st.x.floor(), st.y.floor(), st.z), (7.0, 4.0, 0));
        // Speed 0.5 after the first forward, then 1: 0.5 + 5 x 1 = 5.5 cells east of 1.5.
        assert!((st.x - 7.0).abs() < 1e-12, "{}", st.x);
        // The discrete terms: -1 a step, -0.1 per percent, +100 on delivery.
        assert!((rewards[0] - (-1.0 - 0.3)).abs() < 1e-12);
        assert!((rewards[2] - (-1.0 - 0.1 * 1.5)).abs() < 1e-12);
        assert!((rewards.last().unwrap() - (100.0 - 1.0 - 0.1)).abs() < 1e-12);
        // The index is the discrete drone's state: landed at the address, a terminal state there.
        assert!(env.drone().is_terminal(last.state));
    }

    #[test]
    fn flying_into_a_building_is_a_collision_that_ends_the_episode_and_bounce_goes_on() {
        use action::*;
        // From the depot north-east: turn east at row 3 and hit the building at (4, 3).
        let route = [ASCEND, FORWARD, FORWARD, TURN_RIGHT, FORWARD, FORWARD, FORWARD, FORWARD];
        let mut env = small("weather=calm");
        let (rewards, last) = fly(&mut env, &route, 0);
        assert!(last.terminated);
        assert_eq!(env.last_event(), Event::Collision);
        assert!(*rewards.last().unwrap() < -10.0);
        assert!(env.state().x < 4.0 && env.state().speed == 0.0);
        let mut bounce = small("weather=calm,crash=bounce");
        let (_, last) = fly(&mut bounce, &route, 0);
        assert!(!last.terminated);
        assert_eq!(bounce.last_event(), Event::Collision);
    }

    #[test]
    fn the_same_seed_gives_the_same_windy_flight_and_another_seed_another() {
        use action::*;
        let route = [ASCEND, TURN_RIGHT, FORWARD, HOVER, HOVER, HOVER, HOVER, HOVER];
        let at = |seed| {
            let mut env = small("weather=windy");
            fly(&mut env, &route, seed);
            (env.state().x.to_bits(), env.state().y.to_bits())
        };
        assert_eq!(at(3), at(3));
        assert_ne!(at(3), at(4));
        // and the wind stays within its bound
        let mut env = small("weather=windy,crash=bounce,max_steps=none");
        let mut rng = seeded(9);
        env.reset(&mut rng).unwrap();
        env.step(ASCEND, &mut rng).unwrap();
        for _ in 0..20 {
            env.step(HOVER, &mut rng).unwrap();
            let (wx, wy) = env.state().wind;
            assert!(wx.abs() <= WIND_MAX && wy.abs() <= WIND_MAX);
        }
    }

    #[test]
    fn an_empty_battery_ends_the_episode() {
        use action::*;
        let mut env = small("weather=rain,crash=bounce");
        let mut rng = seeded(0);
        env.reset(&mut rng).unwrap();
        env.step(ASCEND, &mut rng).unwrap();
        let mut steps = 1;
        loop {
            let s = env.step(HOVER, &mut rng).unwrap();
            steps += 1;
            if s.terminated {
                break;
            }
            assert!(steps < 100);
        }
        // 5% to climb in rain (1 + 2 + 2), then 1 + 1 (hover) + 2 (rain) = 4% a step: 95% lasts 24 steps.
        assert_eq!(steps, 25);
        assert!(matches!(env.last_event(), Event::Exhausted | Event::CollisionExhausted));
    }

    #[test]
    fn features_stay_in_the_declared_space_and_the_index_is_a_state_of_the_discrete_drone_on_random_flights() {
        use rand::Rng;
        for options in ["preset=small", "preset=medium,crash=bounce", "preset=small,weather=windy,crash=bounce"] {
            let mut env = small(options);
            let space = env.feature_space().unwrap().clone();
            space.check().unwrap();
            let mut x = vec![0.0; space.dims()];
            let (mut rng, mut agent) = (seeded(5), seeded(6));
            for _ in 0..50 {
                let mut s = env.reset(&mut rng).unwrap().state;
                for _ in 0..60 {
                    env.features(&mut x);
                    for (j, v) in x.iter().enumerate() {
                        assert!(
                            (space.low[j]..=space.high[j]).contains(v),
                            "{options}: {} = {v} outside [{}, {}]",
                            space.names[j],
                            space.low[j],
                            space.high[j]
                        );
                    }
                    assert!(s < env.drone().num_states());
                    let step = env.step(agent.random_range(0..ACTIONS.len()), &mut rng).unwrap();
                    s = step.state;
                    if step.terminated {
                        break;
                    }
                }
            }
        }
    }
}
