//! [`ShutdownHandle`]: the flag that stops a server and the programs it drives.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::error::RemoteError;

/// Stops a running [`crate::Server`] (and the environment programs its
/// sessions drive). Cheap to clone.
#[derive(Debug, Clone, Default)]
pub struct ShutdownHandle(Arc<AtomicBool>);

impl ShutdownHandle {
    /// Ask the server to stop.
    pub fn shutdown(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// Whether a stop was asked for.
    pub fn is_shut_down(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
    /// Stop on SIGINT or SIGTERM (and SIGHUP). A process can install this once.
    pub fn on_signals(&self) -> Result<(), RemoteError> {
        let me = self.clone();
        ctrlc::set_handler(move || me.shutdown()).map_err(|e| RemoteError::Signal(e.to_string()))
    }
}
