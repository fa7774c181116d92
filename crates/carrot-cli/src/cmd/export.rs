//! `carrot export`: write an environment's model to a file format (a row
//! of the format registry, named by `--format`).

use crate::flags::ModelOpts;
use carrot_formats::registry::Field;
use clap::Args;
use std::path::PathBuf;

use clap::builder::PossibleValue;

use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

/// The values of `--format`: every row of the registry that has a writer,
/// with its aliases.
pub fn format_values() -> clap::builder::PossibleValuesParser {
    let rows = carrot_formats::FORMATS.iter().filter(|f| f.write.is_some());
    clap::builder::PossibleValuesParser::new(
        rows.map(|f| PossibleValue::new(f.name).aliases(f.aliases.iter().copied()).help(f.summary)),
    )
}

/// The values of `--drop`: the fields a format may be told to leave out.
fn field_values() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(Field::ALL.iter().map(|f| PossibleValue::new(f.name())))
}

pub fn run(args: ExportArgs) -> Result<()> {
    if let Some(path) = &args.out {
        // before the model is built: a refused output costs nothing
        carrot_formats::atomic::check_outputs(&[("--out", path)])?;
    }
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let format = carrot_formats::registry::by_name(&args.format)
        .ok_or_else(|| CliError::usage(format!("--format {}: no such format", args.format)))?;
    let drop: Vec<Field> = args.drop.iter().filter_map(|d| Field::from_name(d)).collect();
    if let Some(path) = &args.out {
        // Written as the format goes (an npz in chunks). A failed write is a runtime failure; a
        // model the format cannot say is refused as invalid input, and leaves no file.
        return match carrot_formats::registry::write_model_dropping(&m, format, path, &drop) {
            Err(e) if e.kind == carrot_formats::ErrorKind::Io => crate::error::written(Err(e)),
            r => Ok(r?),
        };
    }
    let bytes = carrot_formats::registry::to_bytes_dropping(&m, format, &args.env, &drop)?;
    match String::from_utf8(bytes) {
        Ok(text) => output::print(&text),
        Err(_) => Err(CliError::usage(format!("the {} format is binary: give --out FILE to write it", format.name))),
    }
}

const EXPORT_EXAMPLES: &str = "\
Examples:
  carrot export personality --format course
  carrot export delivery-grid --format toml --out delivery.toml
  carrot export FrozenLake-v1 --format gymnasium-json --drop names,time-limit --out frozen.json

A format that cannot say a field the model has (its discount, names, percepts, output texts,
time limit, reward convention, rewards per outcome) is refused, naming the field and the formats
that can; --drop FIELD,... writes the model without those fields.
  carrot export examples/tiger.POMDP --format cassandra";

/// `carrot export`.
#[derive(Debug, Args)]
#[command(after_help = EXPORT_EXAMPLES)]
pub struct ExportArgs {
    /// The environment.
    #[arg(value_name = "ENV")]
    pub env: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// The format.
    #[arg(long, short, value_parser = format_values())]
    pub format: String,
    /// Write here instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Leave out these fields where the format cannot say them (else such a model is refused).
    #[arg(long, value_name = "FIELD", value_delimiter = ',', value_parser = field_values())]
    pub drop: Vec<String>,
}
