//! Ctrl-C for long runs: the first interrupt asks the run to stop at the
//! end of the episode in progress (the episode loop asks its observer
//! between episodes), so that what was finished is kept and reported; a
//! second interrupt exits at once with code 130.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Catch Ctrl-C (and SIGTERM) from now on. Only the first call installs the handler.
pub fn install() {
    static INSTALLED: AtomicBool = AtomicBool::new(false);
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return;
    }
    let _ = ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            crate::output::eprint_line("interrupted again: exiting now");
            std::process::exit(crate::error::EXIT_INTERRUPTED);
        }
        crate::output::eprint_line("interrupted: stopping after the episode in progress (Ctrl-C again to exit now)");
    });
}

/// Whether an interrupt asked the run to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
