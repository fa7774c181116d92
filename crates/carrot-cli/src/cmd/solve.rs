//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {}

pub fn run(_args: SolveArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
