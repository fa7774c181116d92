//! `drone`: the refresher's drone-delivery MDP (Question 1): a drone
//! delivers a package in a 3D city with buildings, trees, other drones,
//! a battery and weather.
//!
//! The environment comes in two forms built on **one** transition function,
//! [`Drone::outcomes`], which lists the outcomes of a (state, action) pair:
//!
//! * a generative simulator, [`DroneSim`], an [`Env`](carrot_core::Env)
//!   whose step computes the outcome list on the stack (no allocation) and
//!   draws one of them, by the same rule as [`carrot_core::MdpEnv`];
//! * an explicit [`Mdp`], [`Drone::model`], for value iteration and exact
//!   grading, built by enumerating the same lists for every state, when the
//!   number of transitions is at most [`DroneConfig::max_transitions`]
//!   (default [`MODEL_MAX_TRANSITIONS`]).
//!
//! With the same seed the two give the same trajectories, outcome for outcome.
//!
//! # State
//!
//! A state is the mixed-radix number (x varies fastest)
//!
//! ```text
//! s = x + W (y + H (z + Z (h + Hd (v + V (b + B (w + Wn (p + P d)))))))
//! ```
//!
//! | digit | range        | meaning                                                    |
//! |-------|--------------|------------------------------------------------------------|
//! | x, y  | 0..W, 0..H   | the cell; y = 0 is the north edge                          |
//! | z     | 0..Z         | altitude level; 0 is the ground (landed)                   |
//! | h     | 0..Hd        | heading, 4 or 8 compass points clockwise from north        |
//! | v     | 0..V         | forward speed, V = k + 1 levels, in cells per step         |
//! | b     | 0..B         | battery level; B - 1 is full, 0 is empty                   |
//! | w     | 0..Wn        | weather: calm, windy, rain (Wn = 3), or one fixed weather  |
//! | p     | 0..P         | the phase of the other drones' patrol loops                |
//! | d     | 0..D         | the destination: which address the package goes to         |
//!
//! so there are exactly `W H Z Hd V B Wn P D` states ([`Drone::num_states`]).
//! States that can never be occupied (inside an obstacle, moving while
//! landed, battery empty, landed at the destination) are terminal: no action
//! is taken there, and an outcome that enters one ends the episode.
//!
//! # Actions
//!
//! The texts' seven: `forward` (speed + 1, at most k), `backward` (speed - 1,
//! at least 0), `ascend`, `descend`, `turn-left`, `turn-right` (one compass
//! point), `hover` (speed 0, hold position and altitude).
//!
//! # One step
//!
//! 1. The action changes speed, heading or altitude. A climb or descent into
//!    an obstacle (or another drone) is a collision. Landed (z = 0) the speed
//!    is 0: a drone on the ground only turns, waits or takes off.
//! 2. Airborne, the drone moves `v` cells along its heading, one at a time;
//!    the map's edge, an obstacle or another drone's cell is a collision.
//! 3. Airborne and not collided, a gust may push it one cell to the left or
//!    the right of its heading (probability [`DroneConfig::gust`] of the
//!    weather, half each way); a push into an obstacle is a collision.
//! 4. A collision stops the drone in the last free cell with speed 0 and
//!    pays the collision reward; with `crash=end` it also ends the episode.
//! 5. Landing at the destination delivers the package and ends the episode.
//! 6. The battery drains `base + per_speed v + climb (ascending) + hover
//!    (hovering airborne) + weather` percent; with levels of `L = 100 / (B -
//!    1)` percent it drops `floor(e)` or `floor(e) + 1` levels, `e = drain /
//!    L`, with the probabilities that make the mean drop `e`. An empty
//!    battery ends the episode.
//! 7. The weather moves along its Markov chain, the patrol phase advances.
//!
//! Outcomes are listed weather first (next weather in order), then the
//! gust (none, left, right), then the battery drop (fewer levels first).
//!
//! # Rewards
//!
//! Exactly the texts' terms, each with its weight (options in brackets):
//! `+100` for a delivery (`reward_delivery`), `-1` per step, a second of
//! flight (`reward_step`), `-10` per collision (`reward_collision`), `-0.1`
//! per percent of battery used (`reward_battery`).
//!
//! # Presets
//!
//! | preset   | city                     | Z | Hd | k | B | weather | drones (period) | addresses | states      |
//! |----------|--------------------------|---|----|---|---|---------|-----------------|-----------|-------------|
//! | `small`  | fixed 9x9 map, [`SMALL_MAP`] | 3 | 4 | 1 | 4 | Markov  | 0               | 1         | 23,328      |
//! | `medium` | generated 12x12          | 4 | 4  | 2 | 5 | Markov  | 2 (4)           | 2         | 829,440     |
//! | `large`  | generated 32x32          | 5 | 8  | 2 | 6 | Markov  | 3 (6)           | 3         | 39,813,120  |
//!
//! See `docs/drone.md` for sizes of the explicit models.

pub mod baseline;
pub mod city;
pub mod continuous;
pub mod sim;

use carrot_core::{Mdp, MdpBuilder, OutcomeColumns, MAX_STATES};

pub use crate::error::DroneError;
pub use baseline::Baseline;
pub use city::City;
pub use continuous::ContinuousDrone;
pub use sim::DroneSim;

/// The registry name.
pub const NAME: &str = "drone";

/// Most transitions an explicit model may have unless
/// [`DroneConfig::max_transitions`] raises it: staging in the builder takes
/// 40 bytes per transition and the model 24 more (about 1.6 GB at the cap).
pub const MODEL_MAX_TRANSITIONS: u64 = 25_000_000;

/// Most outcomes one (state, action) pair can have: 3 weathers x 3 gusts x 2 battery drops.
pub const MAX_OUTCOMES: usize = 18;

/// Most speed levels (k + 1).
pub const MAX_SPEEDS: usize = 8;
/// Most battery levels.
pub const MAX_BATTERY: usize = 101;

/// The action names, in index order.
pub const ACTIONS: [&str; 7] = ["forward", "backward", "ascend", "descend", "turn-left", "turn-right", "hover"];

/// Action indices.
pub mod action {
    /// Speed + 1.
    pub const FORWARD: usize = 0;
    /// Speed - 1.
    pub const BACKWARD: usize = 1;
    /// Altitude + 1.
    pub const ASCEND: usize = 2;
    /// Altitude - 1.
    pub const DESCEND: usize = 3;
    /// Heading one point counter-clockwise.
    pub const TURN_LEFT: usize = 4;
    /// Heading one point clockwise.
    pub const TURN_RIGHT: usize = 5;
    /// Speed 0.
    pub const HOVER: usize = 6;
}

/// The map of the `small` preset: a wall of two full-height buildings with
/// a one-cell gap between the depot `D` and the address `a`. In calm air
/// the shortest route goes through the gap; in gusts the gap is a risk.
pub const SMALL_MAP: &str = "\
.........
.........
.........
....9....
.D.....a.
....9....
.........
.........
.........
";

/// The weather.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weather {
    /// No gusts, no extra drain.
    Calm,
    /// Gusts, more drain.
    Windy,
    /// Some gusts, most drain.
    Rain,
}

impl Weather {
    /// All three, in index order.
    pub const ALL: [Weather; 3] = [Weather::Calm, Weather::Windy, Weather::Rain];
    /// `calm`, `windy`, `rain`.
    pub fn name(self) -> &'static str {
        ["calm", "windy", "rain"][self as usize]
    }
}

/// How the weather evolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WeatherMode {
    /// A Markov chain over calm, windy and rain (rows: from; columns: to),
    /// starting calm. The state has 3 weather values.
    Markov([[f64; 3]; 3]),
    /// Always this weather. The state has 1 weather value.
    Fixed(Weather),
}

/// The default chain: calm stays calm 90%; windy stays 70%, turning calm or rainy 15% each; rain stays 80%.
pub const DEFAULT_CHAIN: [[f64; 3]; 3] = [[0.9, 0.1, 0.0], [0.15, 0.7, 0.15], [0.0, 0.2, 0.8]];

/// What a collision does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crash {
    /// The episode ends.
    End,
    /// The drone stops in the last free cell and goes on.
    Bounce,
}

/// The reward of each term (the texts' values by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Paid on delivery (+100).
    pub delivery: f64,
    /// Paid every step, a second of flight (-1).
    pub step: f64,
    /// Paid per collision (-10).
    pub collision: f64,
    /// Paid per percent of battery used (-0.1).
    pub battery: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { delivery: 100.0, step: -1.0, collision: -10.0, battery: -0.1 }
    }
}

/// Battery drain per step, in percent of a full battery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drain {
    /// Every step (1).
    pub base: f64,
    /// Per speed level (1).
    pub per_speed: f64,
    /// When climbing (2).
    pub climb: f64,
    /// When hovering in the air (1).
    pub hover: f64,
    /// Extra by weather: calm, windy, rain (0, 1, 2).
    pub weather: [f64; 3],
}

impl Default for Drain {
    fn default() -> Self {
        Drain { base: 1.0, per_speed: 1.0, climb: 2.0, hover: 1.0, weather: [0.0, 1.0, 2.0] }
    }
}

/// Everything that defines a drone environment.
#[derive(Debug, Clone, PartialEq)]
pub struct DroneConfig {
    /// The city.
    pub city: City,
    /// 4 or 8 headings.
    pub headings: usize,
    /// The top speed k (speeds 0..=k).
    pub max_speed: usize,
    /// Battery levels B (at least 2).
    pub battery_levels: usize,
    /// The weather.
    pub weather: WeatherMode,
    /// Probability of a gust per step, by weather (calm, windy, rain).
    pub gust: [f64; 3],
    /// Battery drain.
    pub drain: Drain,
    /// How many of the city's patrol loops are flown.
    pub drones: usize,
    /// What a collision does.
    pub crash: Crash,
    /// The rewards.
    pub weights: Weights,
    /// Discount γ.
    pub discount: f64,
    /// Time limit.
    pub max_steps: Option<u32>,
    /// Cap on the transitions of an explicit model ([`MODEL_MAX_TRANSITIONS`]).
    pub max_transitions: u64,
}

/// A named preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// About 10^4 states: a fixed 9x9 map.
    Small,
    /// About 10^6 states: a generated 12x12 city.
    Medium,
    /// About 10^7 states and more: a generated 32x32 city.
    Large,
}

impl Preset {
    /// `small`, `medium`, `large`.
    pub const NAMES: [&'static str; 3] = ["small", "medium", "large"];

    /// The preset named `name`.
    pub fn from_name(name: &str) -> Option<Preset> {
        [Preset::Small, Preset::Medium, Preset::Large].into_iter().find(|p| p.name() == name)
    }
    /// Its name.
    pub fn name(self) -> &'static str {
        Preset::NAMES[self as usize]
    }

    /// The preset's configuration; `seed` generates the city (for `small`,
    /// `None` keeps the fixed map [`SMALL_MAP`]).
    pub fn config(self, seed: Option<u64>) -> Result<DroneConfig, DroneError> {
        // (width, height, levels, headings, k, battery, patrols, period, addresses, max_steps)
        let (w, h, levels, headings, k, battery, patrols, period, addresses, steps) = match self {
            Preset::Small => (9, 9, 3, 4, 1, 4, 0, 2, 1, 100),
            Preset::Medium => (12, 12, 4, 4, 2, 5, 2, 4, 2, 200),
            Preset::Large => (32, 32, 5, 8, 2, 6, 3, 6, 3, 400),
        };
        let city = match (self, seed) {
            (Preset::Small, None) => City::parse(SMALL_MAP, levels)?,
            (_, seed) => City::generate(w, h, levels, addresses, patrols, period, seed.unwrap_or(0))?,
        };
        let drones = city.patrols.len();
        Ok(DroneConfig {
            city,
            headings,
            max_speed: k,
            battery_levels: battery,
            weather: WeatherMode::Markov(DEFAULT_CHAIN),
            gust: [0.0, 0.2, 0.1],
            drain: Drain::default(),
            drones,
            crash: Crash::End,
            weights: Weights::default(),
            discount: 0.99,
            max_steps: Some(steps),
            max_transitions: MODEL_MAX_TRANSITIONS,
        })
    }
}

/// One outcome of a (state, action) pair.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DroneOutcome {
    /// The next state.
    pub next: usize,
    /// Its probability.
    pub prob: f64,
    /// The reward.
    pub reward: f64,
    /// Whether the episode ends.
    pub terminates: bool,
    /// What happened.
    pub event: Event,
}

/// What an outcome did, beyond moving.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Event {
    /// Nothing special.
    #[default]
    None,
    /// The package was delivered.
    Delivered,
    /// The drone hit something.
    Collision,
    /// The battery ran out.
    Exhausted,
    /// The drone hit something and the battery ran out.
    CollisionExhausted,
}

/// Every [`Event`], in the order of their numbers (`EVENTS[e as usize] == e`).
const EVENTS: [Event; 5] =
    [Event::None, Event::Delivered, Event::Collision, Event::Exhausted, Event::CollisionExhausted];

impl Event {
    /// The output text of an outcome ("" for nothing special).
    pub fn text(self) -> &'static str {
        ["", "delivered", "collision", "battery exhausted", "collision, battery exhausted"][self as usize]
    }
    /// The event whose [`Event::text`] is `text` (`None` for a text that is
    /// none of them): how an observer that sees a step's output text knows
    /// what the drone did.
    pub fn from_text(text: &str) -> Option<Event> {
        [Event::None, Event::Delivered, Event::Collision, Event::Exhausted, Event::CollisionExhausted]
            .into_iter()
            .find(|e| e.text() == text)
    }
    /// Whether the battery ran out.
    pub fn exhausted(self) -> bool {
        matches!(self, Event::Exhausted | Event::CollisionExhausted)
    }
    /// Whether the drone hit something.
    pub fn collided(self) -> bool {
        matches!(self, Event::Collision | Event::CollisionExhausted)
    }
}

/// The outcome list of one pair, on the stack.
#[derive(Debug, Clone, Copy)]
pub struct Outcomes {
    len: usize,
    items: [DroneOutcome; MAX_OUTCOMES],
}

impl Default for Outcomes {
    fn default() -> Self {
        Outcomes { len: 0, items: [DroneOutcome::default(); MAX_OUTCOMES] }
    }
}

impl Outcomes {
    /// The outcomes, in order.
    pub fn as_slice(&self) -> &[DroneOutcome] {
        &self.items[..self.len]
    }
    /// The outcome a uniform draw `u` in [0, 1) selects: the first whose
    /// cumulative probability exceeds `u` (the rule of [`Mdp::sample_index`]).
    #[inline]
    pub fn sample(&self, u: f64) -> &DroneOutcome {
        let mut acc = 0.0;
        for o in self.as_slice() {
            acc += o.prob;
            if acc > u {
                return o;
            }
        }
        &self.items[0]
    }
    #[inline]
    fn push(&mut self, o: DroneOutcome) {
        self.items[self.len] = o;
        self.len += 1;
    }
}

/// A state taken apart into its digits (see the [module documentation](self#state)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DroneState {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
    /// Altitude level.
    pub z: usize,
    /// Heading.
    pub heading: usize,
    /// Speed.
    pub speed: usize,
    /// Battery level.
    pub battery: usize,
    /// Weather index (into [`Weather::ALL`] with a Markov chain; 0 for fixed weather).
    pub weather: usize,
    /// Patrol phase.
    pub phase: usize,
    /// Destination (index of the address).
    pub dest: usize,
}

/// Compass steps `(dx, dy)` of the 8 headings, clockwise from north.
const DIRS8: [(isize, isize); 8] = [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];

/// A drone environment, checked and ready: its configuration, the sizes of
/// the state digits, and the cells the other drones occupy at each phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Drone {
    config: DroneConfig,
    /// Sizes of the digits x, y, z, h, v, b, w, p, d.
    radix: [usize; 9],
    num_states: usize,
    level_percent: f64,
    /// `others[p * drones + j]`: the cell `(x, y, z)` of drone `j` at phase `p`
    /// (at most [`city::MAX_PERIOD`] x [`city::MAX_PATROLS`] cells).
    others: Vec<(usize, usize, usize)>,
}

fn bad(what: &'static str, expected: &'static str, found: impl ToString) -> DroneError {
    DroneError::BadSetting { what, expected, found: found.to_string() }
}

fn is_probability(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

impl Drone {
    /// Check `config` and prepare the environment.
    pub fn new(config: DroneConfig) -> Result<Drone, DroneError> {
        let c = &config;
        if c.headings != 4 && c.headings != 8 {
            return Err(bad("headings", "4 or 8", c.headings));
        }
        if c.max_speed + 1 > MAX_SPEEDS {
            return Err(bad("speeds", "1 to 8 speed levels", c.max_speed + 1));
        }
        if !(2..=MAX_BATTERY).contains(&c.battery_levels) {
            return Err(bad("battery", "2 to 101 battery levels", c.battery_levels));
        }
        if c.drones > c.city.patrols.len() {
            return Err(bad("drones", "at most the number of patrol loops of the city", c.drones));
        }
        if !c.gust.iter().all(|&g| is_probability(g)) {
            return Err(bad("gust", "probabilities in [0, 1]", format!("{:?}", c.gust)));
        }
        let d = &c.drain;
        if ![d.base, d.per_speed, d.climb, d.hover].iter().chain(&d.weather).all(|&x| x.is_finite() && x >= 0.0) {
            return Err(bad("drain", "finite non-negative percentages", format!("{d:?}")));
        }
        if let WeatherMode::Markov(m) = c.weather {
            if !m
                .iter()
                .all(|row| row.iter().all(|&p| is_probability(p)) && (row.iter().sum::<f64>() - 1.0).abs() < 1e-9)
            {
                return Err(bad("weather chain", "rows of probabilities summing to 1", format!("{m:?}")));
            }
        }
        let w = &c.weights;
        if ![w.delivery, w.step, w.collision, w.battery].iter().all(|x| x.is_finite()) {
            return Err(bad("rewards", "finite numbers", format!("{w:?}")));
        }
        if !is_probability(c.discount) {
            return Err(bad("discount", "a number in [0, 1]", c.discount));
        }
        let city = &c.city;
        let weathers = match c.weather {
            WeatherMode::Markov(_) => 3,
            WeatherMode::Fixed(_) => 1,
        };
        let period = city.period(c.drones);
        let radix = [
            city.width,
            city.height,
            city.levels,
            c.headings,
            c.max_speed + 1,
            c.battery_levels,
            weathers,
            period,
            city.addresses.len(),
        ];
        let states: u128 = radix.iter().map(|&r| r as u128).product();
        if states > MAX_STATES as u128 {
            return Err(DroneError::TooManyStates { states, max: MAX_STATES });
        }
        let others =
            (0..period).flat_map(|p| city.patrols.iter().take(c.drones).map(move |lp| lp[p % lp.len()])).collect();
        Ok(Drone {
            level_percent: 100.0 / (c.battery_levels - 1) as f64,
            radix,
            num_states: states as usize,
            others,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DroneConfig {
        &self.config
    }
    /// The city.
    pub fn city(&self) -> &City {
        &self.config.city
    }
    /// Exactly how many states there are: the product of the digit sizes.
    pub fn num_states(&self) -> usize {
        self.num_states
    }
    /// The sizes of the digits x, y, z, heading, speed, battery, weather, phase, destination.
    pub fn radix(&self) -> [usize; 9] {
        self.radix
    }
    /// Number of actions (7).
    pub fn num_actions(&self) -> usize {
        ACTIONS.len()
    }
    /// The weather of weather index `w`.
    pub fn weather_of(&self, w: usize) -> Weather {
        match self.config.weather {
            WeatherMode::Markov(_) => Weather::ALL[w],
            WeatherMode::Fixed(f) => f,
        }
    }

    /// The state index of `st`.
    pub fn encode(&self, st: &DroneState) -> usize {
        let digits = [st.x, st.y, st.z, st.heading, st.speed, st.battery, st.weather, st.phase, st.dest];
        digits.iter().zip(&self.radix).rev().fold(0, |acc, (&d, &r)| acc * r + d)
    }

    /// The digits of state `s`.
    pub fn decode(&self, s: usize) -> DroneState {
        let mut d = [0usize; 9];
        let mut rest = s;
        for (slot, &r) in d.iter_mut().zip(&self.radix) {
            *slot = rest % r;
            rest /= r;
        }
        DroneState {
            x: d[0],
            y: d[1],
            z: d[2],
            heading: d[3],
            speed: d[4],
            battery: d[5],
            weather: d[6],
            phase: d[7],
            dest: d[8],
        }
    }

    /// A readable name: `x3 y4 z1 E v1 b3 calm p0 ->a`.
    pub fn state_name(&self, s: usize) -> String {
        let st = self.decode(s);
        let compass = ["N", "NE", "E", "SE", "S", "SW", "W", "NW"];
        let h = compass[st.heading * (8 / self.config.headings)];
        format!(
            "x{} y{} z{} {h} v{} b{} {} p{} ->{}",
            st.x,
            st.y,
            st.z,
            st.speed,
            st.battery,
            self.weather_of(st.weather).name(),
            st.phase,
            (b'a' + st.dest as u8) as char
        )
    }

    /// The start states: at the depot, landed, heading north, speed 0, full
    /// battery, calm (or the fixed weather), phase 0; the destination
    /// uniform over the addresses.
    pub fn start(&self) -> Vec<(usize, f64)> {
        let n = self.radix[8];
        (0..n)
            .map(|dest| {
                let (x, y) = self.city().depot;
                let st = DroneState {
                    x,
                    y,
                    z: 0,
                    heading: 0,
                    speed: 0,
                    battery: self.config.battery_levels - 1,
                    weather: 0,
                    phase: 0,
                    dest,
                };
                (self.encode(&st), 1.0 / n as f64)
            })
            .collect()
    }

    /// Whether no action is taken in `s`: inside an obstacle, moving while
    /// landed, battery empty, or landed at the destination.
    pub fn is_terminal(&self, s: usize) -> bool {
        let st = self.decode(s);
        st.battery == 0
            || self.city().blocked(st.x, st.y, st.z)
            || (st.z == 0 && st.speed > 0)
            || (st.z == 0 && (st.x, st.y) == self.city().addresses[st.dest])
    }

    /// Whether `(x, y, z)` is inside the map, clear of obstacles and of the
    /// other drones at phase `p`.
    #[inline]
    fn free(&self, x: isize, y: isize, z: usize, p: usize) -> bool {
        let c = self.city();
        if x < 0 || y < 0 || x >= c.width as isize || y >= c.height as isize {
            return false;
        }
        let (x, y) = (x as usize, y as usize);
        let n = self.config.drones;
        !c.blocked(x, y, z) && !self.others[p * n..(p + 1) * n].contains(&(x, y, z))
    }

    /// The step direction of heading `h`.
    #[inline]
    fn dir(&self, h: usize) -> (isize, isize) {
        DIRS8[h * (8 / self.config.headings)]
    }

    /// The outcomes of taking `action` in state `s`, written into `out`
    /// (see the [module documentation](self#one-step)): the one transition
    /// function behind both the simulator and the explicit model.
    /// `action` must be below 7 and `s` below [`Drone::num_states`].
    pub fn outcomes(&self, s: usize, action: usize, out: &mut Outcomes) {
        out.len = 0;
        let c = &self.config;
        let st = self.decode(s);
        let p2 = (st.phase + 1) % self.radix[7];
        let (mut heading, mut v, mut z) = (st.heading, st.speed, st.z);
        let (mut x, mut y) = (st.x as isize, st.y as isize);
        let hd = c.headings;
        match action {
            action::FORWARD => v = (v + 1).min(c.max_speed),
            action::BACKWARD => v = v.saturating_sub(1),
            action::TURN_LEFT => heading = (heading + hd - 1) % hd,
            action::TURN_RIGHT => heading = (heading + 1) % hd,
            action::HOVER => v = 0,
            _ => {}
        }
        let mut collided = false;
        let mut climbed = false;
        let target = match action {
            action::ASCEND if z + 1 < c.city.levels => z + 1,
            action::DESCEND => z.saturating_sub(1),
            _ => z,
        };
        if target != z {
            if self.free(x, y, target, p2) {
                climbed = target > z;
                z = target;
            } else {
                collided = true;
                v = 0;
            }
        }
        if z == 0 {
            v = 0;
        } else if !collided {
            let (dx, dy) = self.dir(heading);
            for _ in 0..v {
                if self.free(x + dx, y + dy, z, p2) {
                    x += dx;
                    y += dy;
                } else {
                    collided = true;
                    v = 0;
                    break;
                }
            }
        }
        // The gust variants: (probability, x, y, speed, collided).
        let weather = self.weather_of(st.weather);
        let g = if z > 0 && !collided { c.gust[weather as usize] } else { 0.0 };
        let mut moves = [(1.0 - g, x, y, v, collided); 3];
        let mut n_moves = 1;
        if g > 0.0 {
            let quarter = hd / 4;
            for side in [hd - quarter, quarter] {
                let (dx, dy) = self.dir((heading + side) % hd);
                moves[n_moves] = if self.free(x + dx, y + dy, z, p2) {
                    (g / 2.0, x + dx, y + dy, v, false)
                } else {
                    (g / 2.0, x, y, 0, true)
                };
                n_moves += 1;
            }
        }
        let d = &c.drain;
        let hovering = action == action::HOVER && z > 0;
        let percent_base = d.base
            + d.weather[weather as usize]
            + if climbed { d.climb } else { 0.0 }
            + if hovering { d.hover } else { 0.0 };
        let dest = c.city.addresses[st.dest];
        let w = &c.weights;
        let next_weathers: [(usize, f64); 3] = match c.weather {
            WeatherMode::Markov(m) => [(0, m[st.weather][0]), (1, m[st.weather][1]), (2, m[st.weather][2])],
            WeatherMode::Fixed(_) => [(0, 1.0), (0, 0.0), (0, 0.0)],
        };
        for &(w2, pw) in next_weathers.iter().filter(|(_, p)| *p > 0.0) {
            for &(pm, mx, my, mv, hit) in &moves[..n_moves] {
                if pm <= 0.0 {
                    continue;
                }
                let (mx, my) = (mx as usize, my as usize);
                let delivered = z == 0 && (mx, my) == dest && !hit;
                let expected = (percent_base + d.per_speed * mv as f64) / self.level_percent;
                let lo = expected.floor();
                let frac = expected - lo;
                for (drop, pd) in [(lo as usize, 1.0 - frac), (lo as usize + 1, frac)] {
                    if pd <= 0.0 {
                        continue;
                    }
                    let used = drop.min(st.battery);
                    let battery = st.battery - used;
                    let exhausted = battery == 0 && !delivered;
                    let next = self.encode(&DroneState {
                        x: mx,
                        y: my,
                        z,
                        heading,
                        speed: mv,
                        battery,
                        weather: w2,
                        phase: p2,
                        dest: st.dest,
                    });
                    let mut reward = w.step + w.battery * used as f64 * self.level_percent;
                    if delivered {
                        reward += w.delivery;
                    }
                    if hit {
                        reward += w.collision;
                    }
                    let event = match (delivered, hit, exhausted) {
                        (true, _, _) => Event::Delivered,
                        (_, true, true) => Event::CollisionExhausted,
                        (_, true, false) => Event::Collision,
                        (_, false, true) => Event::Exhausted,
                        _ => Event::None,
                    };
                    out.push(DroneOutcome {
                        next,
                        prob: pw * pm * pd,
                        reward,
                        terminates: delivered || exhausted || (hit && c.crash == Crash::End),
                        event,
                    });
                }
            }
        }
    }

    /// The number of transitions of the explicit model (one pass of the
    /// transition function over every non-terminal state).
    pub fn count_transitions(&self) -> u64 {
        let mut out = Outcomes::default();
        let mut n = 0u64;
        for s in (0..self.num_states).filter(|&s| !self.is_terminal(s)) {
            for a in 0..ACTIONS.len() {
                self.outcomes(s, a, &mut out);
                n += out.len as u64;
            }
        }
        n
    }

    /// The number of non-terminal states, counted from the city in
    /// `O(W H Z D)` without enumerating the states (see
    /// [`Drone::is_terminal`]).
    pub fn count_live_states(&self) -> u64 {
        let [_, _, _, hd, v, b, wn, p, d] = self.radix.map(|n| n as u64);
        let c = self.city();
        let mut live = 0u64;
        for y in 0..c.height {
            for x in 0..c.width {
                // landed (z = 0): speed 0 only, and not at the destination
                if !c.blocked(x, y, 0) {
                    let here = c.addresses.iter().filter(|&&a| a == (x, y)).count() as u64;
                    live += hd * (b - 1) * wn * p * (d - here);
                }
                // airborne: every heading and speed
                live += (1..c.levels).filter(|&l| !c.blocked(x, y, l)).count() as u64 * hd * v * (b - 1) * wn * p * d;
            }
        }
        live
    }

    /// The battery left in state `s`, in percent of a full battery (its
    /// level times the percent a level holds).
    pub fn battery_percent(&self, s: usize) -> f64 {
        self.decode(s).battery as f64 * self.level_percent
    }

    /// A lower bound on the transitions of the explicit model, computed in
    /// `O(W H Z D)`: every action of a non-terminal state has at least one
    /// outcome. When it is over [`DroneConfig::max_transitions`], no model
    /// is built and none needs counting.
    pub fn transitions_at_least(&self) -> u64 {
        self.count_live_states().saturating_mul(ACTIONS.len() as u64)
    }

    /// The explicit model, when it has at most
    /// [`DroneConfig::max_transitions`] transitions. States are named (see
    /// [`Drone::state_name`]) up to 100,000 states, numbered beyond.
    pub fn model(&self) -> Result<Mdp, DroneError> {
        let transitions = self.count_transitions();
        if transitions > self.config.max_transitions {
            return Err(DroneError::TooManyTransitions { transitions, cap: self.config.max_transitions });
        }
        let (ns, na) = (self.num_states, ACTIONS.len());
        let mut b = MdpBuilder::new(ns, na);
        let columns = self.columns(transitions as usize, &mut b);
        b.name(NAME)
            .action_names(ACTIONS.iter().map(|a| a.to_string()).collect())
            .start(self.start())
            .discount(self.config.discount)
            .max_steps(self.config.max_steps);
        if ns <= 100_000 {
            b.state_names((0..ns).map(|s| self.state_name(s)).collect());
        }
        b.build_from_columns(columns).map_err(DroneError::Model)
    }

    /// The model's outcomes as columns in pair order, each column allocated
    /// once at the `transitions` counted before (no staging of one record
    /// per outcome, no doubling growth: building the model peaks near the
    /// model's own size), and the terminal states marked on `b`.
    fn columns(&self, transitions: usize, b: &mut MdpBuilder) -> OutcomeColumns {
        let (ns, na) = (self.num_states, ACTIONS.len());
        let mut c = OutcomeColumns {
            offsets: Vec::with_capacity(ns * na + 1),
            next: Vec::with_capacity(transitions),
            prob: Vec::with_capacity(transitions),
            reward: Some(Vec::with_capacity(transitions)),
            percept: None,
            text: Some(Vec::with_capacity(transitions)),
            texts: EVENTS.iter().map(|e| e.text().to_string()).collect(),
            terminates: Some(Vec::with_capacity(transitions)),
        };
        let (reward, text, terminates) =
            (c.reward.get_or_insert_default(), c.text.get_or_insert_default(), c.terminates.get_or_insert_default());
        let mut out = Outcomes::default();
        c.offsets.push(0);
        for s in 0..ns {
            let terminal = self.is_terminal(s);
            if terminal {
                b.terminal(s);
            }
            for a in 0..na {
                if !terminal {
                    self.outcomes(s, a, &mut out);
                    for o in out.as_slice() {
                        c.next.push(o.next as u32);
                        c.prob.push(o.prob);
                        reward.push(o.reward);
                        text.push(o.event as u32);
                        terminates.push(o.terminates);
                    }
                }
                c.offsets.push(c.next.len() as u64);
            }
        }
        // As the builder stages them: no text column when no outcome has a text, no
        // terminating column when none terminates.
        if text.iter().all(|&t| t == 0) {
            c.text = None;
        }
        if !terminates.contains(&true) {
            c.terminates = None;
        }
        c
    }

    /// The generative simulator of this environment.
    pub fn simulator(self) -> DroneSim {
        DroneSim::new(self)
    }
}

/// The option keys of the `drone` spec.
pub const OPTION_KEYS: &[&str] = &[
    "preset",
    "seed",
    "map",
    "levels",
    "headings",
    "speeds",
    "battery",
    "weather",
    "gust",
    "drones",
    "crash",
    "reward_delivery",
    "reward_step",
    "reward_collision",
    "reward_battery",
    "discount",
    "max_steps",
    "max_transitions",
];

/// The environment a `drone` spec's options describe (see `docs/drone.md`):
/// the preset's configuration with the options given on top.
pub fn from_options(o: &crate::options::Options) -> Result<Drone, crate::error::EnvsError> {
    let env = o.env();
    let wrap = |error: DroneError| crate::error::EnvsError::Drone { env: env.to_string(), error };
    let preset = Preset::from_name(o.choice_or("preset", &Preset::NAMES, "small")?).unwrap_or(Preset::Small);
    let seed = o.get("seed").map(|_| o.u64_or("seed", 0)).transpose()?;
    let mut c = preset.config(seed).map_err(wrap)?;
    let levels = o.usize_or("levels", c.city.levels)?;
    if let Some(rows) = o.get("map") {
        c.city = City::parse(&rows.replace('/', "\n"), levels).map_err(wrap)?;
        c.drones = c.city.patrols.len();
    } else if levels != c.city.levels {
        c.city = match (preset, seed) {
            (Preset::Small, None) => City::parse(SMALL_MAP, levels),
            _ => {
                let cc = &c.city;
                City::generate(
                    cc.width,
                    cc.height,
                    levels,
                    cc.addresses.len(),
                    cc.patrols.len(),
                    c.city.period(cc.patrols.len()).max(2),
                    seed.unwrap_or(0),
                )
            }
        }
        .map_err(wrap)?;
    }
    c.headings = o.usize_or("headings", c.headings)?;
    let speeds = o.usize_or("speeds", c.max_speed + 1)?;
    if speeds == 0 {
        return Err(wrap(bad("speeds", "at least 1 speed level", 0)));
    }
    c.max_speed = speeds - 1;
    c.battery_levels = o.usize_or("battery", c.battery_levels)?;
    c.weather = match o.choice_or("weather", &["markov", "calm", "windy", "rain"], "markov")? {
        "calm" => WeatherMode::Fixed(Weather::Calm),
        "windy" => WeatherMode::Fixed(Weather::Windy),
        "rain" => WeatherMode::Fixed(Weather::Rain),
        _ => c.weather,
    };
    let g = o.probability_or("gust", c.gust[1])?;
    c.gust = [0.0, g, g / 2.0];
    c.drones = o.usize_or("drones", c.drones)?;
    c.crash = match o.choice_or("crash", &["end", "bounce"], "end")? {
        "bounce" => Crash::Bounce,
        _ => Crash::End,
    };
    c.weights = Weights {
        delivery: o.f64_or("reward_delivery", c.weights.delivery)?,
        step: o.f64_or("reward_step", c.weights.step)?,
        collision: o.f64_or("reward_collision", c.weights.collision)?,
        battery: o.f64_or("reward_battery", c.weights.battery)?,
    };
    c.discount = o.probability_or("discount", c.discount)?;
    c.max_steps = match o.get("max_steps") {
        Some("none") => None,
        Some(_) => Some(u32::try_from(o.u64_or("max_steps", 0)?).unwrap_or(u32::MAX)),
        None => c.max_steps,
    };
    c.max_transitions = o.u64_or("max_transitions", c.max_transitions)?;
    Drone::new(c).map_err(wrap)
}

/// The simulator of a `drone` spec's options (`preset=large,seed=3`): the
/// way to run presets whose explicit model is over the cap.
///
/// ```
/// use carrot_core::{seeded, Env};
/// let mut sim = carrot_envs::drone::simulator("preset=medium").unwrap();
/// assert_eq!(sim.spec().states, Some(829_440));
/// sim.reset(&mut seeded(0)).unwrap();
/// assert!(sim.step(carrot_envs::drone::action::ASCEND, &mut seeded(1)).is_ok());
/// ```
pub fn simulator(options: &str) -> Result<DroneSim, crate::error::EnvsError> {
    Ok(from_options(&crate::options::Options::parse(NAME, options)?)?.simulator())
}

/// The drone environment an ENV spec names (`drone`, `drone:preset=small`),
/// or `None` when the spec names something else: how a command that draws
/// the city (`carrot play`) finds it.
///
/// ```
/// assert!(carrot_envs::drone::from_spec("drone:preset=small").unwrap().is_ok());
/// assert!(carrot_envs::drone::from_spec("delivery-grid").is_none());
/// ```
pub fn from_spec(spec: &str) -> Option<Result<Drone, crate::error::EnvsError>> {
    let (name, options) = crate::options::split_spec(spec);
    (name == NAME).then(|| crate::options::Options::parse(NAME, options).and_then(|o| from_options(&o)))
}
