//! (in progress)

use crate::error::{CliError, Result};

/// Arguments.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {}

pub fn run(_args: ServeArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
