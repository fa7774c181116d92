//! Socket reads and writes with an overall deadline.
//!
//! A per-call socket timeout does not bound a request: a peer that sends (or
//! takes) one byte just before each timeout keeps every call alive. Here the
//! deadline is a point in time; each system call waits at most until it, or
//! at most one `tick` so that the caller can look at a stop flag.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// A socket whose reads fail with `TimedOut` once the deadline has passed,
/// and with `WouldBlock` after a tick without data (for the caller to look
/// around and read again).
#[derive(Debug)]
pub(crate) struct DeadlineStream {
    stream: TcpStream,
    deadline: Instant,
    tick: Duration,
}

impl DeadlineStream {
    /// A stream with no deadline yet (every read fails until one is set).
    pub(crate) fn new(stream: TcpStream) -> DeadlineStream {
        DeadlineStream { stream, deadline: Instant::now(), tick: Duration::from_secs(1) }
    }

    /// Reads fail after `deadline`; each waits at most `tick`.
    pub(crate) fn set_deadline(&mut self, deadline: Instant, tick: Duration) {
        self.deadline = deadline;
        self.tick = tick;
    }
}

fn time_left(deadline: Instant) -> io::Result<Duration> {
    let left = deadline.saturating_duration_since(Instant::now());
    if left.is_zero() {
        Err(io::Error::new(io::ErrorKind::TimedOut, "the deadline has passed"))
    } else {
        Ok(left)
    }
}

impl Read for DeadlineStream {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let wait = time_left(self.deadline)?.min(self.tick).max(Duration::from_millis(1));
        self.stream.set_read_timeout(Some(wait))?;
        (&self.stream).read(buf)
    }
}

/// Write all of `bytes` before `deadline`, each system call waiting at most
/// `tick`; `stop` is asked between calls and ends the write with
/// `ConnectionAborted` when it says so.
pub(crate) fn write_all_until(
    stream: &TcpStream,
    mut bytes: &[u8],
    deadline: Instant,
    tick: Duration,
    stop: &dyn Fn() -> bool,
) -> io::Result<()> {
    while !bytes.is_empty() {
        if stop() {
            return Err(io::Error::new(io::ErrorKind::ConnectionAborted, "the connection is being closed"));
        }
        let wait = time_left(deadline)?.min(tick).max(Duration::from_millis(1));
        stream.set_write_timeout(Some(wait))?;
        match (&*stream).write(bytes) {
            Ok(0) => return Err(io::Error::new(io::ErrorKind::WriteZero, "the connection took no more bytes")),
            Ok(n) => bytes = &bytes[n..],
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {}
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
