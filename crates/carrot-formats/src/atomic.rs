//! Writing a file whole or not at all.
//!
//! Every file carrot writes goes through [`AtomicFile`]: the bytes go to a
//! temporary file named `.carrot-partial-*` in the destination's directory,
//! which is flushed, `fsync`ed and renamed over the destination, and the
//! directory is `fsync`ed after the rename. A reader sees the old file or the
//! new one, never half of one, and a crash after [`AtomicFile::commit`]
//! returns cannot lose the file.
//!
//! What the destination becomes, compared with `cp` and `install`:
//!
//! | destination | carrot | `cp` | `install` |
//! |---|---|---|---|
//! | does not exist | a new file, mode 0666 less the umask | same | mode 0755 |
//! | an existing file | replaced; **keeps its permission bits** | same (it rewrites in place) | mode 0755 |
//! | a symbolic link | the link is followed and its **target** replaced; the link stays | same | the link itself is replaced |
//! | has other hard links | the name gets the new file; other links keep the old content | all links see the new content | same as carrot |
//!
//! The owner of a replaced file is the user who writes it, as with
//! `install`. A destination in a directory that cannot be written to fails
//! before anything is written.
//!
//! Temporary files are removed on every exit path: an error, a panic that
//! unwinds, dropping an unfinished writer, and, through
//! [`remove_partials`], a signal handler that exits the process (the CLI
//! calls it when a second Ctrl-C or SIGTERM exits at once). Only a process
//! killed with SIGKILL, or a machine that loses power, can leave a
//! `.carrot-partial-*` file behind; it is never mistaken for the
//! destination and can be deleted.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::FormatError;

/// The prefix of every temporary file carrot writes.
pub const PARTIAL_PREFIX: &str = ".carrot-partial-";

/// The temporary files being written now, for [`remove_partials`].
static PENDING: Pending = Pending(Mutex::new(Vec::new()));

/// A list of temporary files being written.
#[derive(Debug)]
struct Pending(Mutex<Vec<PathBuf>>);

impl Pending {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<PathBuf>> {
        // A panic while the list was held cannot leave it inconsistent: use it as it is.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
    fn add(&self, partial: &Path) {
        self.lock().push(partial.to_path_buf());
    }
    fn remove(&self, partial: &Path) {
        let mut pending = self.lock();
        if let Some(i) = pending.iter().position(|p| p == partial) {
            pending.swap_remove(i);
        }
    }
    fn delete_all(&self) {
        for p in self.lock().drain(..) {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// The most symbolic links followed from a destination to the file it
/// names (the kernel's own limit for a path, `MAXSYMLINKS`, is 40).
const MAX_LINKS: usize = 40;

/// A file being written: bytes go to a temporary file beside the
/// destination, which becomes the destination on [`commit`](AtomicFile::commit).
/// Dropped without a commit, it removes the temporary file and leaves the
/// destination as it was.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: Option<tempfile::NamedTempFile>,
    pending: &'static Pending,
    /// The file that the temporary file replaces (symbolic links followed).
    target: PathBuf,
    /// The destination as the user named it, for messages.
    name: String,
}

impl AtomicFile {
    /// Start writing `path`.
    pub fn create(path: &Path) -> Result<AtomicFile, FormatError> {
        AtomicFile::create_in(path, &PENDING)
    }

    fn create_in(path: &Path, pending: &'static Pending) -> Result<AtomicFile, FormatError> {
        let name = path.display().to_string();
        let io = |e: std::io::Error| FormatError::io(&name, &e);
        let target = follow_links(path).map_err(io)?;
        let tmp = temp_beside(&target).map_err(io)?;
        // An existing file keeps its permission bits, as `cp` keeps them.
        if let Ok(meta) = std::fs::metadata(&target) {
            if meta.is_file() {
                tmp.as_file().set_permissions(meta.permissions()).map_err(io)?;
            }
        }
        pending.add(tmp.path());
        Ok(AtomicFile { tmp: Some(tmp), pending, target, name })
    }

    /// The destination as it was named, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn file(&mut self) -> &mut File {
        self.tmp.as_mut().expect("an AtomicFile holds its file until commit").as_file_mut()
    }

    /// Flush, `fsync`, rename over the destination and `fsync` its directory.
    pub fn commit(mut self) -> Result<(), FormatError> {
        let name = self.name.clone();
        let io = |e: &std::io::Error| FormatError::io(&name, e);
        let tmp = self.tmp.take().expect("an AtomicFile holds its file until commit");
        let partial = tmp.path().to_path_buf();
        let result = (|| {
            let mut f = tmp.as_file();
            f.flush().map_err(|e| io(&e))?;
            f.sync_all().map_err(|e| io(&e))?;
            tmp.persist(&self.target).map_err(|e| io(&e.error))?;
            // The rename itself is durable only once the directory is synced.
            if let Ok(dir) = File::open(parent_of(&self.target)) {
                let _ = dir.sync_all();
            }
            Ok(())
        })();
        self.pending.remove(&partial);
        result
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file().write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.file().write_all(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file().flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let partial = tmp.path().to_path_buf();
            drop(tmp); // removes the file
            self.pending.remove(&partial);
        }
    }
}

/// Writes `bytes` to `path` whole or not at all (see the [module](self)).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes).map_err(|e| FormatError::io(f.name(), &e))?;
    f.commit()
}

/// Remove every temporary file being written now. For a signal handler
/// that is about to end the process without unwinding (destructors do not
/// run on `std::process::exit`); the writers it interrupts fail, which is
/// what a process about to exit wants.
pub fn remove_partials() {
    PENDING.delete_all();
}

fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The file `path` names once its symbolic links are followed (a dangling
/// link names the file it would point to).
fn follow_links(path: &Path) -> std::io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&p)?;
                p = if to.is_absolute() { to } else { parent_of(&p).join(to) };
            }
            _ => return Ok(p),
        }
    }
    Err(std::io::Error::other(format!("more than {MAX_LINKS} symbolic links from {}", path.display())))
}

/// A temporary file in `path`'s directory, to be renamed over `path`. Its
/// mode is the usual 0666 less the umask (not tempfile's private 0600), so
/// the file it becomes is like any other the user creates.
fn temp_beside(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let mut b = tempfile::Builder::new();
    b.prefix(PARTIAL_PREFIX);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(parent_of(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[cfg(unix)]
    fn mode(p: &Path) -> u32 {
        use std::os::unix::fs::PermissionsExt;
        std::fs::metadata(p).unwrap().permissions().mode() & 0o777
    }

    #[cfg(unix)]
    #[test]
    fn a_new_file_gets_the_mode_of_an_ordinary_new_file() {
        let dir = tempfile::tempdir().unwrap();
        let ordinary = dir.path().join("ordinary");
        std::fs::write(&ordinary, b"x").unwrap();
        let ours = dir.path().join("q.csv");
        write_atomic(&ours, b"x").unwrap();
        assert_eq!(mode(&ours), mode(&ordinary));
        assert_eq!(entries(dir.path()), ["ordinary", "q.csv"]);
    }

    #[cfg(unix)]
    #[test]
    fn overwriting_a_private_file_keeps_it_private() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("secret.csv");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(mode(&p), 0o600);
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
    }

    #[cfg(unix)]
    #[test]
    fn writing_through_a_symlink_replaces_its_target_and_keeps_the_link() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.csv");
        std::fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert_eq!(entries(dir.path()), ["link.csv", "real.csv"]);
    }

    #[test]
    fn an_unfinished_write_leaves_the_old_file_and_no_partial() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.csv");
        std::fs::write(&p, b"old").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"half of the n").unwrap();
            assert_eq!(entries(dir.path()).len(), 2, "the partial file exists while writing");
        }
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(dir.path()), ["q.csv"]);
    }

    #[test]
    fn remove_partials_deletes_the_files_being_written() {
        // A list of its own: the process-wide one holds other tests' files.
        let pending: &'static Pending = Box::leak(Box::new(Pending(Mutex::new(Vec::new()))));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.csv");
        let mut f = AtomicFile::create_in(&p, pending).unwrap();
        f.write_all(b"x").unwrap();
        pending.delete_all();
        assert_eq!(entries(dir.path()), Vec::<String>::new());
        // The interrupted writer fails rather than writing a file.
        assert!(f.commit().is_err());
        assert!(!p.exists());
    }

    #[test]
    fn a_missing_directory_fails_before_writing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/q.csv");
        let e = AtomicFile::create(&p).unwrap_err();
        assert_eq!(e.kind, crate::ErrorKind::Io);
    }
}
