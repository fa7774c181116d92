//! `carrot export`: write an environment's model to a file format.

use crate::app::{ExportArgs, ExportFormat};
use crate::envarg;
use crate::error::Result;
use crate::output;

pub fn run(args: ExportArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let text = match args.format {
        ExportFormat::Course => carrot_formats::course::write_course(&m)?,
        ExportFormat::Toml => carrot_formats::toml_format::write_toml(&m),
        ExportFormat::GymnasiumJson => carrot_formats::gym_json::to_string(&m),
        ExportFormat::Cassandra => carrot_formats::cassandra::to_string(&m, &args.env)?,
    };
    match &args.out {
        Some(path) => crate::error::written(carrot_formats::qtable_io::write_atomic(path, text.as_bytes())),
        None => output::print(&text),
    }
}
