//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct EvaluatePolicyArgs {}

pub fn run(_args: EvaluatePolicyArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
