//! Ctrl-C while native code runs: the work goes on another thread with the
//! GIL released, while the thread Python's signal handlers run on checks for
//! signals, and a signal stops the work through its observer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use carrot_core::Observer;
use pyo3::prelude::*;

use crate::error::{Error, Result};
use crate::pyenv::SIGNAL_CHECK_EVERY;

/// An observer that stops a run when a flag is raised (by the thread that watches for Ctrl-C).
pub struct StopFlag<'a>(pub &'a AtomicBool);

impl Observer for StopFlag<'_> {
    fn should_stop(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Run `work` on another thread with the GIL released, while this thread
/// (the one Python's signal handlers run on) checks for signals every
/// [`SIGNAL_CHECK_EVERY`]; a signal raises the flag `work` is given, and
/// its exception (KeyboardInterrupt) is returned once `work` has stopped.
pub fn watched<T: Send>(py: Python<'_>, work: impl FnOnce(&AtomicBool) -> T + Send) -> Result<T> {
    let stop = AtomicBool::new(false);
    let (value, raised) = py.detach(|| {
        let (done, results) = mpsc::channel();
        std::thread::scope(|scope| {
            let stop = &stop;
            scope.spawn(move || {
                let _ = done.send(work(stop));
            });
            let mut raised = None;
            loop {
                match results.recv_timeout(SIGNAL_CHECK_EVERY) {
                    Ok(v) => return (Some(v), raised),
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, raised),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        // Every Ctrl-C is taken, not only the first: the first raises
                        // the flag (the run stops within a second) and is the one
                        // returned; a later one, while the run stops, is taken too,
                        // so that it does not surface in the caller's next line.
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            stop.store(true, Ordering::Relaxed);
                            raised.get_or_insert(e);
                        }
                    }
                }
            }
        })
    });
    if let Some(e) = raised {
        return Err(Error::Python(e));
    }
    value.ok_or_else(|| Error::Argument("the run's thread panicked".into()))
}

/// Run `work` on a thread of its own with the GIL released, while this
/// thread checks for signals every [`SIGNAL_CHECK_EVERY`]; a signal returns
/// its exception (KeyboardInterrupt) at once, leaving `work` to end on its
/// own with its result dropped. For work no flag can stop: a system call
/// that waits, such as opening a FIFO that no process writes.
pub fn watched_detached<T: Send + 'static>(py: Python<'_>, work: impl FnOnce() -> T + Send + 'static) -> Result<T> {
    let (done, results) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = done.send(work());
    });
    let mut results = results;
    loop {
        // The receiver goes to the GIL-free wait and comes back (it is Send, not Sync).
        let (got, back) = py.detach(move || (results.recv_timeout(SIGNAL_CHECK_EVERY), results));
        results = back;
        match got {
            Ok(v) => return Ok(v),
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(Error::Argument("the work's thread panicked".into()))
            }
            Err(mpsc::RecvTimeoutError::Timeout) => py.check_signals().map_err(Error::Python)?,
        }
    }
}
