//! `carrot show`: a Q-table and its greedy policy.

use crate::flags::ColorKind;
use clap::Args;
use std::path::PathBuf;

use carrot_core::Observe;

use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

pub fn run(args: ShowArgs) -> Result<()> {
    let timed = carrot_formats::qtable_io::read_qtable(&args.qfile)?;
    // A time-aware table is shown one layer at a time: the first step's unless --steps-left says.
    let (q, layer) = match (timed.horizon(), args.steps_left) {
        (None, None) => (timed, None),
        (None, Some(_)) => {
            return Err(CliError::usage(format!(
                "--steps-left: {} is not a time-aware table (it has one row per state)",
                args.qfile.display()
            )))
        }
        (Some(h), k) => {
            let k = k.unwrap_or(h);
            if k == 0 || k > h {
                return Err(CliError::usage(format!(
                    "--steps-left {k}: {} is time-aware over {h} steps (expected 1 to {h})",
                    args.qfile.display()
                )));
            }
            (timed.layer((h - k) as usize), Some((k, h)))
        }
    };
    let model = match &args.env {
        Some(e) => Some(envarg::load_model(e, &Default::default())?),
        None => None,
    };
    if let Some(m) = &model {
        carrot_lab::grading::check_fit(
            &q,
            &carrot_core::EnvSpec::of(m),
            Observe::State,
            &args.qfile.display().to_string(),
        )?;
    }
    let choice = match args.color {
        crate::flags::ColorKind::Auto => carrot_plot::term::ColorChoice::Auto,
        crate::flags::ColorKind::Always => carrot_plot::term::ColorChoice::Always,
        crate::flags::ColorKind::Never => carrot_plot::term::ColorChoice::Never,
    };
    let no_color = std::env::var_os("NO_COLOR");
    if carrot_plot::term::use_colour(choice, std::io::IsTerminal::is_terminal(&std::io::stdout()), no_color.as_deref())
    {
        // Coloured: greedy actions highlighted, the policy beside the map, values coloured per cell.
        let paint = carrot_plot::term::Paint::new(true);
        let head = layer.map_or(String::new(), |(k, h)| format!("Time-aware table: {k} of {h} steps left\n"));
        return output::print(&(head + &carrot_plot::term::show(&q, model.as_ref(), args.precision, paint)));
    }
    let mut out = layer.map_or(String::new(), |(k, h)| {
        format!("Time-aware table: the layer with {k} of {h} steps left (--steps-left N shows another)\n")
    });
    out.push_str(&carrot_report::qtable(&q, args.precision));
    out.push_str("\nGreedy policy (ties to the first action)\n");
    out.push_str(&carrot_report::greedy_policy(&q, model.as_ref(), Observe::State));
    output::print(&out)
}

const SHOW_EXAMPLES: &str = "\
Examples:
  carrot show q.csv
  carrot show q.csv --env delivery-grid
  carrot show q.npy --env frozen-lake:map=8x8 --steps-left 5   (a time-aware table: 5 steps left)

The policy draws each state's first maximal action. When a state's maximum is tied, a list
headed \"Tied maxima\" follows the map: each such state with all its tied actions (terminal and
reset states left out). Grading (eval's exact grade, evaluate-policy, learn's report) takes tied
actions with equal probability, as a greedy agent breaks ties at random, so a tied state scores
the average of its tied actions.";

/// `carrot show`.
#[derive(Debug, Args)]
#[command(after_help = SHOW_EXAMPLES)]
pub struct ShowArgs {
    /// The Q-table file.
    #[arg(value_name = "Q-FILE")]
    pub qfile: PathBuf,
    /// The environment, to draw the policy on its grid.
    #[arg(long, value_name = "ENV")]
    pub env: Option<String>,
    /// A time-aware table (learn --time-aware): show the layer with this many steps left
    /// [default: all of them, the first step].
    #[arg(long, value_name = "N")]
    pub steps_left: Option<u32>,
    /// Digits after the decimal point.
    #[arg(long, default_value_t = 3)]
    pub precision: usize,
    /// Colour the greedy actions, the map and the values: auto (a terminal, unless NO_COLOR is set), always, never.
    #[arg(long, value_enum, default_value_t)]
    pub color: ColorKind,
}
