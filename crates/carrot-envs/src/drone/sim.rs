//! [`DroneSim`]: the drone environment as a generative simulator.
//!
//! A step computes the outcome list of the current (state, action) pair
//! with [`Drone::outcomes`], on the stack, and draws one outcome from one
//! uniform number by the rule of [`carrot_core::MdpEnv`]; a reset draws the
//! start state the same way. With the same random stream, the simulator
//! and [`carrot_core::MdpEnv`] over [`Drone::model`] take the same steps.
//! Nothing is allocated per step, and no table over the states is kept, so
//! presets too large for an explicit model run here.

use carrot_core::{Env, EnvError, EnvSpec, FeatureSpace, Reset, Step};
use rand::Rng;

use super::{Drone, Event, Outcomes, ACTIONS};

/// The drone environment as a simulator. Wrap it in a
/// [`carrot_core::TimeLimit`] for the configured time limit.
#[derive(Debug, Clone)]
pub struct DroneSim {
    drone: Drone,
    spec: EnvSpec,
    space: FeatureSpace,
    start: Vec<(usize, f64)>,
    state: usize,
    running: bool,
    last: Event,
    buf: Outcomes,
}

impl DroneSim {
    /// Simulate `drone`.
    pub fn new(drone: Drone) -> DroneSim {
        let spec = EnvSpec {
            states: Some(drone.num_states()),
            actions: ACTIONS.len(),
            percepts: None,
            state_names: Vec::new().into(),
            action_names: ACTIONS.iter().map(|a| a.to_string()).collect::<Vec<_>>().into(),
            percept_names: Vec::new().into(),
            discount: drone.config().discount,
            max_steps: drone.config().max_steps,
        };
        let start = drone.start();
        let space = DroneSim::feature_space_of(&drone);
        DroneSim { drone, spec, space, start, state: 0, running: false, last: Event::None, buf: Outcomes::default() }
    }

    /// The features the simulator shows: `x, y, z, heading, speed, weather,
    /// destination`, each in its own unit (a cell, a level, a compass point,
    /// a speed level), the coordinates of the continuous drone's; the
    /// battery and the patrol phase are left out, as there.
    fn feature_space_of(drone: &Drone) -> FeatureSpace {
        let r = drone.radix();
        let top = |n: usize| n.saturating_sub(1) as f64;
        FeatureSpace {
            names: ["x", "y", "z", "heading", "speed", "weather", "destination"].map(String::from).to_vec(),
            low: vec![0.0; 7],
            high: vec![top(r[0]), top(r[1]), top(r[2]), top(r[3]), top(r[4]), top(r[6]), top(r[8])],
            unit: vec![1.0; 7],
        }
    }

    /// The environment simulated.
    pub fn drone(&self) -> &Drone {
        &self.drone
    }

    /// The current state.
    pub fn state(&self) -> usize {
        self.state
    }

    /// What the last step did.
    pub fn last_event(&self) -> Event {
        self.last
    }

    /// Put the simulator in state `s` (for tests and scripted examples); an
    /// error if `s` is out of range or terminal.
    pub fn set_state(&mut self, s: usize) -> Result<(), EnvError> {
        if s >= self.drone.num_states() || self.drone.is_terminal(s) {
            return Err(EnvError::new(format!("state {s} is out of range or terminal")));
        }
        self.state = s;
        self.running = true;
        Ok(())
    }
}

impl Env for DroneSim {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        self.state = self.start[0].0;
        for &(s, p) in &self.start {
            acc += p;
            if acc > u {
                self.state = s;
                break;
            }
        }
        self.running = true;
        self.last = Event::None;
        Ok(Reset { state: self.state, percept: None })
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
        self.drone.outcomes(self.state, action, &mut self.buf);
        let u: f64 = rng.random();
        let o = *self.buf.sample(u);
        let terminated = o.terminates || self.drone.is_terminal(o.next);
        self.state = o.next;
        self.running = !terminated;
        self.last = o.event;
        Ok(Step { state: o.next, percept: None, reward: o.reward, terminated, truncated: false })
    }

    fn text(&self) -> &str {
        self.last.text()
    }

    fn feature_space(&self) -> Option<&FeatureSpace> {
        Some(&self.space)
    }

    #[inline]
    fn features(&self, out: &mut [f64]) {
        let st = self.drone.decode(self.state);
        let v = [st.x, st.y, st.z, st.heading, st.speed, st.weather, st.dest].map(|n| n as f64);
        out.copy_from_slice(&v);
    }
}
