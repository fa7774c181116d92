//! The one read rule: a file is read through [`read_capped`], which reads at
//! most `limit + 1` bytes, whatever the file is (a regular file, a pipe, a
//! FIFO, `/dev/zero`), and never trusts the length the file's metadata
//! gives (0 for a pipe, anything for a device). A file past its cap is the
//! cap's [`LimitError`]; memory for the bytes is reserved as they arrive,
//! and a reservation the process cannot make (an address-space limit, a
//! cgroup) is an error, not an abort.

use std::io::Read;
use std::path::Path;

use crate::error::{FormatError, LimitError};
use crate::limits::Cap;

/// Bytes asked of the reader at a time.
const CHUNK: usize = 1 << 16;

/// Why [`read_capped_from`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// More than the cap's bytes.
    #[error(transparent)]
    Limit(#[from] LimitError),
    /// The read failed, or the bytes read so far could not be held.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl ReadError {
    /// The error for `file`.
    pub fn into_format_error(self, file: &str) -> FormatError {
        match self {
            ReadError::Limit(e) => FormatError::limit(file, e),
            ReadError::Io(e) => FormatError::io(file, &e),
        }
    }
}

impl From<ReadError> for std::io::Error {
    /// A cap passed is an I/O error of kind `FileTooLarge` carrying the
    /// [`LimitError`], for callers whose errors hold an `io::Error`.
    fn from(e: ReadError) -> std::io::Error {
        match e {
            ReadError::Limit(l) => std::io::Error::new(std::io::ErrorKind::FileTooLarge, l),
            ReadError::Io(e) => e,
        }
    }
}

/// Every byte of `r`, at most `limit`; `cap` names the limit in the error.
/// At most `limit + 1` bytes are read.
pub fn read_capped_from<R: Read>(r: R, cap: &Cap, limit: usize) -> Result<Vec<u8>, ReadError> {
    let mut r = r.take((limit as u64).saturating_add(1));
    let mut out: Vec<u8> = Vec::new();
    let mut buf = vec![0u8; CHUNK];
    loop {
        let n = match r.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.into()),
        };
        if out.len() + n > limit {
            let found = out.len() + n;
            return Err(LimitError { name: cap.name, what: cap.what, limit, found, var: cap.var }.into());
        }
        out.try_reserve(n).map_err(|_| {
            std::io::Error::new(
                std::io::ErrorKind::OutOfMemory,
                format!("not enough memory to hold more than {} bytes of the file", out.len()),
            )
        })?;
        out.extend_from_slice(&buf[..n]);
    }
    Ok(out)
}

/// The bytes of the file at `path`, at most `limit` ([`read_capped_from`]).
pub fn read_capped(path: &Path, cap: &Cap, limit: usize) -> Result<Vec<u8>, FormatError> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| FormatError::io(&name, &e))?;
    read_capped_from(file, cap, limit).map_err(|e| e.into_format_error(&name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use crate::limits::MAX_FILE_BYTES;

    #[test]
    fn an_endless_device_stops_at_its_cap() {
        let e = read_capped(Path::new("/dev/zero"), &MAX_FILE_BYTES, 1000).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_FILE_BYTES" && l.limit == 1000), "{e}");
        assert!(e.to_string().starts_with("/dev/zero: expected at most 1000 bytes"), "{e}");
    }

    #[test]
    fn a_pipe_whose_metadata_says_nothing_is_read_to_its_cap() {
        // a reader that never ends, as `<(yes ...)` is
        let e = read_capped_from(std::io::repeat(b'y'), &MAX_FILE_BYTES, 100_000).unwrap_err();
        assert!(matches!(&e, ReadError::Limit(l) if l.found > 100_000 && l.found <= 100_000 + CHUNK), "{e}");
        assert_eq!(read_capped_from(&b"abc"[..], &MAX_FILE_BYTES, 3).unwrap(), b"abc");
        assert!(read_capped_from(&b"abcd"[..], &MAX_FILE_BYTES, 3).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_read_through_its_cap() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        let writer = {
            let fifo = fifo.clone();
            std::thread::spawn(move || {
                use std::io::Write;
                let mut f = std::fs::OpenOptions::new().write(true).open(fifo).unwrap();
                // the reader stops at its cap; the write then fails with EPIPE
                let chunk = [b'x'; 4096];
                while f.write_all(&chunk).is_ok() {}
            })
        };
        let e = read_capped(&fifo, &MAX_FILE_BYTES, 50_000).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(_)), "{e}");
        writer.join().unwrap();
    }

    #[test]
    fn a_cap_passed_is_an_io_error_that_carries_the_cap() {
        let e: std::io::Error = read_capped_from(std::io::repeat(0), &MAX_FILE_BYTES, 10).unwrap_err().into();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert!(e.to_string().contains("MAX_FILE_BYTES"), "{e}");
    }
}
