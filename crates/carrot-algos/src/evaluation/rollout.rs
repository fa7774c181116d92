//! Grading by execution: run a policy in an environment and add up the
//! reward it collects ("the reward given", in the course text).
//!
//! The loop is the one every simulator follows: no action is taken in a
//! terminal state; `return += r`, `discounted += d * r; d *= gamma`.

use carrot_core::{Env, EnvError, Observe, Policy};
use rand::Rng;

/// Statistics of an evaluation run. Field names are the JSON keys.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalReport {
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// Sample standard deviation of the return.
    pub std_return: f64,
    /// Half-width of the normal-approximation 95% confidence interval of the mean.
    pub ci95: f64,
    /// Mean discounted return, with the environment's discount.
    pub mean_discounted_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Share of episodes that ended in a goal.
    pub goal_rate: f64,
    /// Number of episodes.
    pub episodes: u64,
}

/// Run `policy` for `episodes` episodes, each at most `max_steps` steps
/// (on top of the environment's own time limit). `is_goal(state, reward)`
/// says whether a terminating transition into `state` paying `reward`
/// reached a goal.
#[allow(clippy::too_many_arguments)]
pub fn evaluate<E, P, R, G>(
    env: &mut E,
    policy: &P,
    observe: Observe,
    episodes: u64,
    max_steps: u64,
    agent_rng: &mut R,
    env_rng: &mut R,
    is_goal: G,
) -> Result<EvalReport, EnvError>
where
    E: Env,
    P: Policy,
    R: Rng,
    G: Fn(usize, f64) -> bool,
{
    let gamma = env.spec().discount;
    let (mut sum, mut sum_disc, mut sum_len, mut goals) = (0.0, 0.0, 0.0, 0u64);
    // Welford's update keeps the variance exact for long runs.
    let mut mean = 0.0;
    let mut m2 = 0.0;
    for e in 0..episodes {
        let start = env.reset(env_rng)?;
        let mut obs = observe.of_reset(&start);
        let (mut ret, mut disc, mut d) = (0.0, 0.0, 1.0);
        let mut t = 0u64;
        while t < max_steps {
            let a = policy.action(obs, t as usize, agent_rng);
            let step = env.step(a, env_rng)?;
            t += 1;
            ret += step.reward;
            disc += d * step.reward;
            d *= gamma;
            obs = observe.of_step(&step);
            if step.terminated {
                goals += is_goal(step.state, step.reward) as u64;
            }
            if step.terminated || step.truncated {
                break;
            }
        }
        sum += ret;
        sum_disc += disc;
        sum_len += t as f64;
        let delta = ret - mean;
        mean += delta / (e + 1) as f64;
        m2 += delta * (ret - mean);
    }
    let n = episodes.max(1) as f64;
    let std = if episodes > 1 { (m2 / (n - 1.0)).sqrt() } else { 0.0 };
    Ok(EvalReport {
        mean_return: sum / n,
        std_return: std,
        ci95: 1.96 * std / n.sqrt(),
        mean_discounted_return: sum_disc / n,
        mean_length: sum_len / n,
        goal_rate: goals as f64 / n,
        episodes,
    })
}
