//! `carrot envs`: the built-in environments, one line each.

use clap::Args;

use serde_json::json;

use crate::error::Result;
use crate::output;

pub fn run(args: EnvsArgs) -> Result<()> {
    let list = carrot_envs::registry::builtins();
    if args.json {
        let v: Vec<_> = list
            .iter()
            .map(|e| json!({"name": e.name, "summary": e.summary, "options": e.options, "forms": e.forms.name()}))
            .collect();
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let w = list.iter().map(|e| e.name.len()).max().unwrap_or(0);
    let mut out = String::new();
    let f = list.iter().map(|e| e.forms.name().len()).max().unwrap_or(0);
    for e in &list {
        out.push_str(&format!("{:<w$}  {:<f$}  {}\n", e.name, e.forms.name(), e.summary));
    }
    out.push_str(
        "\nOptions go after a colon: NAME:key=value,key=value (see `carrot envs --json` for each one's keys).\n\
         The second column says what a name builds: an explicit model, a simulator (no model: learn, eval,\n\
         play, sample and serve run on it; solve and exact grading need a model), or a model when\n\
         it fits its cap (drone: max_transitions=N, 25,000,000 by default) and the simulator past it\n\
         (drone:preset=medium and preset=large are simulators by default).\n",
    );
    output::print(&out)
}

const ENVS_EXAMPLES: &str = "\
Examples:
  carrot envs
  carrot envs --json";

/// `carrot envs`.
#[derive(Debug, Args)]
#[command(after_help = ENVS_EXAMPLES)]
pub struct EnvsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
