//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct SampleArgs {}

pub fn run(_args: SampleArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
