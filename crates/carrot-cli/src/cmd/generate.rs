//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct GenerateArgs {}

pub fn run(_args: GenerateArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
