//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct GradeArgs {}

pub fn run(_args: GradeArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
