//! Ctrl-C and SIGTERM: the one stop rule.
//!
//! Every command catches them from the start ([`catch`]): by default an
//! interrupt kills the environment programs the command runs (their whole
//! process groups), removes the files being written (`.carrot-partial-*`,
//! see `carrot_formats::atomic`) and exits at once with code 130. Long runs
//! ([`install`]: `learn`, `compare`, `sample`, `solve` on a model with
//! percepts) instead ask the run to stop
//! within a second, whatever it is doing: the episode loop asks its
//! observer between episodes and every 1,024 steps inside one, and a
//! request waiting on a silent environment program gives up within 50 ms
//! (`carrot_remote::client::stop_requests_on`). What the run completed is
//! kept and reported, and nothing it did not complete replaces an earlier
//! file. A second interrupt then exits at once, as above. A server
//! ([`on_interrupt`]: `serve`) is told to stop and closes its connections itself.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use carrot_remote::ShutdownHandle;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static GRACEFUL: AtomicBool = AtomicBool::new(false);
type Stop = Box<dyn Fn() + Send + Sync>;
static ON_INTERRUPT: OnceLock<Stop> = OnceLock::new();
/// Shut down on the first interrupt of a long run: every request to an environment program gives up.
static REQUESTS: OnceLock<ShutdownHandle> = OnceLock::new();

/// Catch Ctrl-C (and SIGTERM) for the rest of the process. Called once, first thing.
pub fn catch() {
    let requests = REQUESTS.get_or_init(ShutdownHandle::default).clone();
    carrot_remote::client::stop_requests_on(requests.clone());
    let _ = ctrlc::set_handler(move || {
        if !GRACEFUL.load(Ordering::SeqCst) || REQUESTED.swap(true, Ordering::SeqCst) {
            let again = if REQUESTED.load(Ordering::SeqCst) { " again" } else { "" };
            say(&format!("interrupted{again}: exiting now"));
            // Exiting runs no destructors: kill the programs and remove the files being written first.
            carrot_remote::client::kill_all_programs();
            carrot_formats::atomic::remove_partials();
            std::process::exit(crate::error::EXIT_INTERRUPTED);
        }
        if let Some(stop) = ON_INTERRUPT.get() {
            return stop();
        }
        requests.shutdown();
        say("interrupted: stopping the run (Ctrl-C again to exit now)");
    });
}

/// From now on, the first interrupt asks the run to stop within a second.
pub fn install() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// From now on, the first interrupt calls `stop` (and the second exits at once).
pub fn on_interrupt(stop: impl Fn() + Send + Sync + 'static) {
    let _ = ON_INTERRUPT.set(Box::new(stop));
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// The flag an interrupt raises, for a run that asks it inside its loops
/// (the belief solvers: `carrot_algos::pomdp::Budget::interrupt`).
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}

/// Whether an interrupt asked the run to stop.
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// A line on stderr from the handler's thread: a closed stderr is no reason to fail.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}
