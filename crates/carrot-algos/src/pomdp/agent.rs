//! An agent that tracks its belief and acts by a set of α-vectors: the
//! policy of a belief solver, run in the one episode loop
//! ([`crate::driver::run_episodes`], observing percepts).
//!
//! ```text
//! start:   b <- b0                      (the model's start belief; the reset's observation is not a percept)
//! act:     the action of argmax_i b · α_i   (ties: the first vector)
//! update:  b <- τ(b, a, o)              (after each step that does not end the episode)
//! ```
//!
//! The percepts come from the model the belief is updated with, so each
//! has positive probability under the tracked belief; a percept that has
//! none (the belief's mass underflowed to zero, or a model other than the
//! one the percepts come from) leaves the belief as it was, and is counted
//! ([`BeliefAgent::surprises`]).

use rand::Rng;

use super::{AlphaSet, Belief, Pomdp, PomdpError, Successors};
use crate::driver::{Agent, Clock};
use carrot_core::Experience;

/// Tracks its belief, acts as the best α-vector at it.
#[derive(Debug, Clone)]
pub struct BeliefAgent<'a> {
    pomdp: &'a Pomdp,
    alphas: &'a AlphaSet,
    belief: Belief,
    next: Belief,
    succ: Successors,
    surprises: u64,
}

impl<'a> BeliefAgent<'a> {
    /// The agent of `alphas` on `pomdp`; the set must be non-empty and fit the model.
    pub fn new(pomdp: &'a Pomdp, alphas: &'a AlphaSet) -> Result<BeliefAgent<'a>, PomdpError> {
        check_fit(pomdp, alphas)?;
        Ok(BeliefAgent {
            pomdp,
            alphas,
            belief: pomdp.start().clone(),
            next: Belief::default(),
            succ: Successors::new(pomdp),
            surprises: 0,
        })
    }
    /// The belief it holds.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }
    /// Percepts that had no probability under the tracked belief (see the module documentation).
    pub fn surprises(&self) -> u64 {
        self.surprises
    }
}

/// Check that `alphas` is a non-empty set of vectors over the model's states and actions.
pub fn check_fit(pomdp: &Pomdp, alphas: &AlphaSet) -> Result<(), PomdpError> {
    if alphas.num_states() != pomdp.num_states() {
        return Err(PomdpError::AlphaShape { found: alphas.num_states(), states: pomdp.num_states() });
    }
    if alphas.is_empty() {
        return Err(PomdpError::NoAlphas);
    }
    if let Some(&a) = alphas.actions().iter().find(|&&a| a as usize >= pomdp.num_actions()) {
        return Err(PomdpError::AlphaAction { action: a as usize, actions: pomdp.num_actions() });
    }
    Ok(())
}

impl Agent for BeliefAgent<'_> {
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.belief.clone_from(self.pomdp.start());
    }
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) -> usize {
        self.alphas.action(self.alphas.value(&self.belief).1)
    }
    fn update<R: Rng + ?Sized>(&mut self, _clock: &Clock, exp: &Experience<'_>, _rng: &mut R) {
        if exp.terminated || exp.truncated {
            return;
        }
        let Some(o) = exp.percept else { return };
        self.succ.expand(self.pomdp, &self.belief, exp.action);
        self.succ.belief(o, &mut self.next);
        if self.next.states().is_empty() {
            self.surprises += 1;
        } else {
            std::mem::swap(&mut self.belief, &mut self.next);
        }
    }
}
