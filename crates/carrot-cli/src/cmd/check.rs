//! `carrot check`: validate a model file and summarise it.

use clap::Args;

use crate::flags::ModelOpts;

use serde_json::json;

use crate::envarg;
use crate::error::Result;
use crate::output;

pub fn run(args: CheckArgs) -> Result<()> {
    let m = envarg::load_model(&args.file, &args.env_opts.to_env_opts())?;
    let terminals = m.terminal_states().iter().filter(|&&t| t).count();
    let (lo, hi) = m.reward_range();
    let starts: Vec<&str> = m.start().iter().map(|&(s, _)| m.state_names()[s as usize].as_str()).collect();
    if args.json {
        let v = json!({
            "file": args.file, "name": m.name(), "states": m.num_states(), "actions": m.num_actions(),
            "percepts": m.num_percepts(), "transitions": m.num_transitions(), "terminal_states": terminals,
            "reward_min": lo, "reward_max": hi, "discount": m.discount(), "time_limit": m.max_steps(),
            "start_states": starts, "reward_paid": m.reward_timing().name(), "valid": true,
        });
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let show = |names: &[String]| {
        if names.len() <= 12 {
            format!(" ({})", names.join(", "))
        } else {
            String::new()
        }
    };
    let mut out = format!("{}: valid\n", args.file);
    out.push_str(&format!("  states       {}{}\n", m.num_states(), show(m.state_names())));
    out.push_str(&format!("  actions      {}{}\n", m.num_actions(), show(m.action_names())));
    if let Some(p) = m.num_percepts() {
        out.push_str(&format!("  percepts     {p}{}\n", show(m.percept_names())));
    }
    out.push_str(&format!("  transitions  {}\n", m.num_transitions()));
    out.push_str(&format!("  terminals    {terminals}\n"));
    out.push_str(&format!("  rewards      {lo} .. {hi}\n"));
    out.push_str(&format!("  discount     {}\n", m.discount()));
    if m.reward_timing() != carrot_core::RewardTiming::OnEntering {
        out.push_str(&format!("  convention   {}\n", m.reward_timing().describe()));
    }
    if let Some(t) = m.max_steps() {
        out.push_str(&format!("  time limit   {t} steps\n"));
    }
    let more = if starts.len() > 8 { format!(" ... ({} states)", starts.len()) } else { String::new() };
    out.push_str(&format!("  start        {}{more}\n", starts.iter().take(8).copied().collect::<Vec<_>>().join(", ")));
    output::print(&out)
}

const CHECK_EXAMPLES: &str = "\
Examples:
  carrot check examples/personality.course
  carrot check transitions.txt --rewards rewards.txt
  carrot check maze.grid --json";

/// `carrot check`.
#[derive(Debug, Args)]
#[command(after_help = CHECK_EXAMPLES)]
pub struct CheckArgs {
    /// The model file.
    #[arg(value_name = "FILE")]
    pub file: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}
