//! `carrot`: learn, plan, grade and show tabular reinforcement learning.

mod app;
mod cmd;
mod envarg;
mod error;
mod flags;
mod horizon;
mod interrupt;
mod learner_opts;
mod output;

use clap::Parser;

fn main() {
    interrupt::catch();
    carrot_lab::memory::set_core_budget();
    let cli = app::Cli::parse();
    let code = match cmd::run(cli) {
        Ok(()) => error::EXIT_OK,
        Err(e) if e.is_broken_pipe() => error::EXIT_OK,
        // A run an interrupt stopped (a request to a program given up, say) is interrupted, whatever failed.
        Err(e) if interrupt::requested() && e.code() != error::EXIT_INTERRUPTED => {
            output::eprint_line(&format!("interrupted: {e}"));
            error::EXIT_INTERRUPTED
        }
        Err(e) => {
            output::eprint_line(&format!("error: {e}"));
            if let Some(advice) = e.advice() {
                output::eprint_line(&format!("hint: {advice}"));
            }
            e.code()
        }
    };
    std::process::exit(code);
}
