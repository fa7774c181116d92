//! Ctrl-C and SIGTERM.
//!
//! Every command catches them from the start ([`catch`]): by default an
//! interrupt removes the files being written (`.carrot-partial-*`, see
//! `carrot_formats::atomic`) and exits at once with code 130. Long runs
//! ([`install`]: `learn`, `compare`) instead ask the run to stop at the end
//! of the episode in progress (the episode loop asks its observer between
//! episodes), so that what was finished is kept and reported; a second
//! interrupt then exits at once, as above. A server ([`on_interrupt`]:
//! `serve`) is told to stop and closes its connections itself.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static GRACEFUL: AtomicBool = AtomicBool::new(false);
type Stop = Box<dyn Fn() + Send + Sync>;
static ON_INTERRUPT: OnceLock<Stop> = OnceLock::new();

/// Catch Ctrl-C (and SIGTERM) for the rest of the process. Called once, first thing.
pub fn catch() {
    let _ = ctrlc::set_handler(|| {
        if !GRACEFUL.load(Ordering::SeqCst) || REQUESTED.swap(true, Ordering::SeqCst) {
            let again = if REQUESTED.load(Ordering::SeqCst) { " again" } else { "" };
            say(&format!("interrupted{again}: exiting now"));
            // Exiting runs no destructors: remove the files being written first.
            carrot_formats::atomic::remove_partials();
            std::process::exit(crate::error::EXIT_INTERRUPTED);
        }
        if let Some(stop) = ON_INTERRUPT.get() {
            return stop();
        }
        say("interrupted: stopping after the episode in progress (Ctrl-C again to exit now)");
    });
}

/// From now on, the first interrupt asks the run to stop after the episode in progress.
pub fn install() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// From now on, the first interrupt calls `stop` (and the second exits at once).
pub fn on_interrupt(stop: impl Fn() + Send + Sync + 'static) {
    let _ = ON_INTERRUPT.set(Box::new(stop));
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// Whether an interrupt asked the run to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// A line on stderr from the handler's thread: a closed stderr is no reason to fail.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}
