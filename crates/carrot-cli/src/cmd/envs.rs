//! `carrot envs`: the built-in environments, one line each.

use clap::Args;

use serde_json::json;

use crate::error::Result;
use crate::output;

pub fn run(args: EnvsArgs) -> Result<()> {
    let list = carrot_envs::registry::builtins();
    if args.json {
        let v: Vec<_> =
            list.iter().map(|e| json!({"name": e.name, "summary": e.summary, "options": e.options})).collect();
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let w = list.iter().map(|e| e.name.len()).max().unwrap_or(0);
    let mut out = String::new();
    for e in &list {
        out.push_str(&format!("{:<w$}  {}\n", e.name, e.summary));
    }
    out.push_str(
        "\nOptions go after a colon: NAME:key=value,key=value (see `carrot envs --json` for each one's keys).\n",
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
