//! `carrot export`: write an environment's model to a file format (a row
//! of the format registry, named by `--format`).

use clap::ValueEnum;

use crate::app::ExportArgs;
use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

pub fn run(args: ExportArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let name = args.format.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
    let format = carrot_formats::registry::by_name(&name)
        .ok_or_else(|| CliError::usage(format!("--format {name}: no such format")))?;
    let bytes = carrot_formats::registry::to_bytes(&m, format, &args.env)?;
    match &args.out {
        Some(path) => crate::error::written(carrot_formats::qtable_io::write_atomic(path, &bytes)),
        None => output::print(&String::from_utf8_lossy(&bytes)),
    }
}
