//! `carrot plot`: learning curves (or schedules) of metrics files, as SVG or PNG.

use std::path::PathBuf;

use carrot_plot::compose::{self, YAxis};
use carrot_plot::read;
use carrot_plot::{render, PlotLimits};
use clap::Args;

use crate::error::{CliError, Result};

/// `carrot plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Metrics files (CSV or JSON lines with episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,
    /// greedy_value, one run each) or aggregated curves files (CSV with env,config,episode,n,mean,ci95).
    /// Files whose names differ only in a final `-seedN` are seeds of one run: drawn as their mean with a 95% band.
    #[arg(value_name = "METRICS-FILE", required = true)]
    pub files: Vec<PathBuf>,
    /// The picture to write: a .svg or .png file.
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
    /// What to plot against episodes: return, length, epsilon, alpha, mean_abs_td, greedy_value, or schedules
    /// (ε and α together).
    #[arg(long, value_name = "WHAT", default_value = "return")]
    pub y: String,
    /// Rolling-mean window, in episodes (default: a fiftieth of the longest run, 1 to 500; 1 draws the raw values).
    #[arg(long, value_name = "EPISODES")]
    pub window: Option<usize>,
    /// Legend labels, one per file in order (default: the file name without its extension and seed part).
    #[arg(long = "label", value_name = "LABEL")]
    pub labels: Vec<String>,
    /// The title.
    #[arg(long)]
    pub title: Option<String>,
    /// Width in pixels.
    #[arg(long, default_value_t = carrot_plot::figure::LINE_PLOT_SIZE.0)]
    pub width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = carrot_plot::figure::LINE_PLOT_SIZE.1)]
    pub height: u32,
}

pub fn run(args: PlotArgs) -> Result<()> {
    let format = CliError::image_format("--out", &args.out)?;
    carrot_formats::atomic::check_outputs(&[("--out", &args.out)])?;
    let max = PlotLimits::default().max_side;
    if !(1..=max).contains(&args.width) || !(1..=max).contains(&args.height) {
        return Err(CliError::usage(format!("--width and --height must be between 1 and {max} pixels")));
    }
    let y = YAxis::from_name(&args.y).ok_or_else(|| {
        let names: Vec<&str> = carrot_plot::Field::names().chain(["schedules"]).collect();
        CliError::usage(format!("--y {}: expected one of {}", args.y, names.join(", ")))
    })?;
    if !args.labels.is_empty() && args.labels.len() != args.files.len() {
        return Err(CliError::usage(format!(
            "{} labels for {} files: give one --label per file, or none",
            args.labels.len(),
            args.files.len()
        )));
    }
    if args.window == Some(0) {
        return Err(CliError::usage("--window must be at least 1"));
    }
    let mut files = Vec::with_capacity(args.files.len());
    for (i, path) in args.files.iter().enumerate() {
        let f = read::read_path(path)?;
        let label = args.labels.get(i).cloned().unwrap_or_else(|| compose::label_of_path(path));
        files.push((label, f));
    }
    let plot = compose::files_plot(files, y, args.window, args.title.as_deref());
    let bytes = render(&plot, format, Some((args.width, args.height)), &PlotLimits::default())
        .map_err(|e| CliError::draw(format!("cannot draw {}", args.out.display()), e))?;
    crate::error::written(carrot_formats::atomic::write_atomic(&args.out, &bytes))
}
