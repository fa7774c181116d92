//! Grading a drone policy where no model exists to grade against: how
//! often it delivers, how often it crashes, how much battery it uses, side
//! by side with the stated baseline, the shortest route flown by a fixed
//! rule ([`carrot_envs::drone::Baseline`]).
//!
//! Both are run through the one episode loop with the same time limit and
//! the same seeds as `carrot eval`'s rollouts: the greedy policy by
//! [`crate::grading::evaluate_in_observed`], the baseline as an
//! [`Agent`] that acts by the rule. A [`Tally`] watches every step: the
//! step's output text says what the drone did ([`Event::from_text`]), the
//! last state of an episode its battery.

use carrot_algos::driver::{run_episodes, Agent, Budget, Clock, Run};
use carrot_core::{Env, Experience, Observer, QTable, TimeLimit};
use carrot_envs::drone::{Baseline, Drone, Event};
use rand::Rng;
use serde_json::{json, Value};

use crate::error::LabError;
use crate::grading::{evaluate_in_observed, EvalOptions, Evaluation};
use crate::recipes::{recipe_for, time_limit};

/// What a policy did over a number of episodes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rates {
    /// Episodes run.
    pub episodes: u64,
    /// Episodes that delivered the package.
    pub delivered: u64,
    /// Episodes with a collision.
    pub crashed: u64,
    /// Episodes whose battery ran out.
    pub exhausted: u64,
    /// Battery used, summed over the episodes, in percent of a full battery.
    pub battery_used: f64,
    /// Rewards, summed over the episodes (undiscounted).
    pub total_return: f64,
}

impl Rates {
    fn share(&self, n: u64) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            n as f64 / self.episodes as f64
        }
    }
    /// The share of episodes that delivered.
    pub fn delivery_rate(&self) -> f64 {
        self.share(self.delivered)
    }
    /// The share of episodes with a collision.
    pub fn crash_rate(&self) -> f64 {
        self.share(self.crashed)
    }
    /// The share of episodes whose battery ran out.
    pub fn exhaustion_rate(&self) -> f64 {
        self.share(self.exhausted)
    }
    /// The mean battery used per episode, in percent.
    pub fn mean_battery_used(&self) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            self.battery_used / self.episodes as f64
        }
    }
    /// The mean return per episode.
    pub fn mean_return(&self) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            self.total_return / self.episodes as f64
        }
    }
    /// As JSON: `episodes`, `delivery_rate`, `crash_rate`, `exhaustion_rate`,
    /// `mean_battery_used` (percent), `mean_return`.
    pub fn json(&self) -> Value {
        json!({
            "episodes": self.episodes,
            "delivery_rate": self.delivery_rate(),
            "crash_rate": self.crash_rate(),
            "exhaustion_rate": self.exhaustion_rate(),
            "mean_battery_used": self.mean_battery_used(),
            "mean_return": self.mean_return(),
        })
    }
    /// One line: `delivered 93.0%, crashed 2.0%, battery ran out 5.0%, battery used 61.2% per episode, mean return 71.3`.
    pub fn line(&self) -> String {
        format!(
            "delivered {:.1}%, crashed {:.1}%, battery ran out {:.1}%, battery used {:.1}% per episode, mean return {:.3}",
            100.0 * self.delivery_rate(),
            100.0 * self.crash_rate(),
            100.0 * self.exhaustion_rate(),
            self.mean_battery_used(),
            self.mean_return()
        )
    }
}

/// An observer that counts what the drone does, episode by episode.
#[derive(Debug)]
pub struct Tally<'d> {
    drone: &'d Drone,
    full: f64,
    rates: Rates,
    crashed: bool,
}

impl<'d> Tally<'d> {
    /// A tally for episodes of `drone`, each starting with a full battery.
    pub fn new(drone: &'d Drone) -> Tally<'d> {
        let full = drone.start().first().map_or(100.0, |&(s, _)| drone.battery_percent(s));
        Tally { drone, full, rates: Rates::default(), crashed: false }
    }
    /// What was counted.
    pub fn rates(&self) -> Rates {
        self.rates
    }
}

impl Observer for Tally<'_> {
    fn step(&mut self, e: &Experience<'_>) {
        let event = Event::from_text(e.text).unwrap_or_default();
        self.rates.total_return += e.reward;
        self.crashed |= event.collided();
        if e.terminated || e.truncated {
            let r = &mut self.rates;
            r.episodes += 1;
            r.delivered += u64::from(event == Event::Delivered);
            r.exhausted += u64::from(event.exhausted());
            r.crashed += u64::from(self.crashed);
            r.battery_used += (self.full - self.drone.battery_percent(e.next_state)).max(0.0);
            self.crashed = false;
        }
    }
}

/// The baseline as an agent of the episode loop.
struct Rule<'b>(&'b Baseline);

impl Agent for Rule<'_> {
    fn act<R: Rng + ?Sized>(&mut self, _clock: &Clock, obs: usize, _rng: &mut R) -> usize {
        self.0.action(obs)
    }
}

/// A drone policy's grade where no model exists: the greedy policy's
/// rates and the baseline's, over the same episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeliveryGrade {
    /// The greedy policy of the table.
    pub policy: Rates,
    /// The baseline ([`Baseline`]).
    pub baseline: Rates,
}

impl DeliveryGrade {
    /// As JSON: `{"policy": .., "baseline": .., "baseline_rule": ..}` with [`Rates::json`]'s keys.
    pub fn json(&self) -> Value {
        json!({
            "policy": self.policy.json(),
            "baseline": self.baseline.json(),
            "baseline_rule": BASELINE_RULE,
        })
    }
    /// The report's lines.
    pub fn text(&self) -> String {
        format!(
            "\nDelivery, {} episodes\n  greedy policy  {}\n  baseline       {}\n  (baseline: {BASELINE_RULE})\n",
            self.policy.episodes,
            self.policy.line(),
            self.baseline.line()
        )
    }
}

/// The baseline's rule in words.
pub const BASELINE_RULE: &str =
    "the shortest route at the highest level that reaches the address, flown by a fixed rule; docs/drone.md";

/// Run the baseline in `env` (a drone environment: its simulator, its
/// model or the continuous drone) with `opts`'s episodes, seed and time
/// limit, as `carrot eval` runs a table.
pub fn baseline_in<E: Env>(env: E, drone: &Drone, name: &str, opts: &EvalOptions) -> Result<Rates, LabError> {
    if opts.episodes == 0 {
        return Err(LabError::NoEvaluationEpisodes);
    }
    let baseline = Baseline::new(drone);
    let (limit, _) = time_limit(opts.time_limit, env.spec(), &recipe_for(name, None));
    let mut env = TimeLimit::with_limit(env, limit);
    let (mut a, mut e) = crate::options::rngs(opts.seed, opts.rng);
    let run = Run::new(Budget::Episodes(opts.episodes));
    let mut tally = Tally::new(drone);
    run_episodes(&mut env, &mut Rule(&baseline), &run, &mut a, &mut e, &mut tally)?;
    Ok(tally.rates())
}

/// Evaluate `q`'s greedy policy in a drone environment `env` as
/// [`crate::grading::evaluate_in`] does, and grade it against the baseline
/// over as many episodes with the same seeds.
pub fn evaluate_drone<E: Env + Clone>(
    env: &E,
    drone: &Drone,
    name: &str,
    q: &QTable,
    table: &str,
    opts: &EvalOptions,
) -> Result<(Evaluation, DeliveryGrade), LabError> {
    let mut tally = Tally::new(drone);
    let ev = evaluate_in_observed(env.clone(), None, name, q, table, opts, &mut tally)?;
    let baseline = baseline_in(env.clone(), drone, name, opts)?;
    Ok((ev, DeliveryGrade { policy: tally.rates(), baseline }))
}
