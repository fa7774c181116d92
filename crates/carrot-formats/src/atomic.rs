//! Writing a file whole or not at all: the one write rule of every output.
//!
//! Every file carrot writes goes through [`AtomicFile`]: the bytes go to a
//! temporary file named `.carrot-partial-*` in the destination's directory,
//! which is flushed, `fsync`ed and renamed over the destination, and the
//! directory is `fsync`ed after the rename. A reader sees the old file or the
//! new one, never half of one, and a crash after [`AtomicFile::commit`]
//! returns cannot lose the file. An output that a run streams (metrics,
//! transitions) is the same temporary file, committed only when the run
//! completes; a run that stops early drops it, leaving the destination as it
//! was, or keeps it under the destination's partial name
//! ([`partial_path`]: `m.csv` becomes `m.partial.csv`) when asked to
//! ([`AtomicFile::commit_partial`]).
//!
//! What the destination becomes, compared with `cp` and `install`:
//!
//! | destination | carrot | `cp` | `install` |
//! |---|---|---|---|
//! | does not exist | a new file, mode 0666 less the umask | same | mode 0755 |
//! | an existing file | replaced; **keeps its permission bits** | same (it rewrites in place) | mode 0755 |
//! | a file that cannot be opened for writing | **refused**, before anything is written | refused | replaced |
//! | a file with no write permission bit (0444), as root | **refused** | rewritten (root may write anything) | replaced |
//! | a symbolic link | the link is followed and its **target** written; the link stays | same | the link itself is replaced |
//! | a character device or a FIFO (or a link to one) | **written in place**, as the bytes come; a FIFO no process reads is refused | written in place (waits for a reader) | replaced by a file |
//! | a block device, a directory, a socket | **refused** | a block device is written in place | replaced |
//! | has other hard links | the name gets the new file; other links keep the old content | all links see the new content | same as carrot |
//!
//! Why in place for devices and FIFOs: `--out /dev/null`, `--metrics
//! /dev/stdout` and a FIFO read by another program are asked for on
//! purpose, and replacing the node with a regular file (what a rename does)
//! would destroy it (a real `/dev/full` as root). A device or a FIFO gets the
//! bytes as they are written, so an interrupted run leaves there what was
//! sent; a device that refuses them (`/dev/full`) fails the write with its
//! error. A FIFO with no reader is refused instead of waited for (a wait
//! with no deadline). A block device is a disk: carrot refuses to write one.
//! Why refuse a 0444 file even as root: its mode says it is not to be
//! replaced, and a rename (unlike `cp`'s write) would replace it silently.
//!
//! The owner of a replaced file is the user who writes it, as with
//! `install`. Before a run starts, [`check_outputs`] checks every output it
//! will write: the destination is one of the kinds above that carrot writes,
//! its directory exists and takes a new file (a read-only directory is found
//! before the run, not after it), and no two outputs name one file (by name,
//! or through links to one target).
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

/// Where the bytes of an [`AtomicFile`] go.
#[derive(Debug)]
enum Sink {
    /// A temporary file beside the destination, renamed over it on commit.
    Temp(tempfile::NamedTempFile),
    /// The destination itself: a character device or a FIFO, written in place.
    InPlace(File),
}

/// What a destination is, once its symbolic links are followed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Destination {
    /// Nothing there yet: a new file.
    New,
    /// A regular file, replaced.
    File,
    /// A character device or a FIFO, written in place.
    InPlace,
}

/// Why an output cannot be written, found before anything is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OutputError {
    /// Two outputs of one run name the same file.
    #[error("{first} and {second} both name {} (the same file{}): give each output its own file", .path.display(), resolved_tail(.path, .target))]
    SameFile {
        /// The first output (a flag or a file's role).
        first: String,
        /// The second.
        second: String,
        /// The file as the first was given.
        path: PathBuf,
        /// The file both resolve to.
        target: PathBuf,
    },
    /// An output whose directory does not exist.
    #[error("cannot write {}: No such file or directory (checked before the run: there is no directory {})", .path.display(), .dir.display())]
    NoDirectory {
        /// The output.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
    },
    /// An output whose directory takes no new file.
    #[error("cannot write {}: {reason} (checked before the run: the directory {} takes no new file)", .path.display(), .dir.display())]
    DirectoryNotWritable {
        /// The output.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// A destination carrot does not write.
    #[error("cannot write {}: {reason}", .path.display())]
    Refused {
        /// The output.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

fn resolved_tail(path: &Path, target: &Path) -> String {
    if path == target {
        String::new()
    } else {
        format!(", {}", target.display())
    }
}

/// A file being written: bytes go to a temporary file beside the
/// destination, which becomes the destination on [`commit`](AtomicFile::commit)
/// (a device or a FIFO is written in place, see the [module](self)).
/// Dropped without a commit, it removes the temporary file and leaves the
/// destination as it was.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: Option<Sink>,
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
        let refused = |e: OutputError| FormatError::io(&name, &std::io::Error::other(reason_of(&e)));
        if destination(path, &target).map_err(refused)? == Destination::InPlace {
            let file = open_in_place(&target).map_err(|e| refused(special_refusal(path, &e)))?;
            return Ok(AtomicFile { tmp: Some(Sink::InPlace(file)), pending, target, name });
        }
        let tmp = temp_beside(&target).map_err(io)?;
        // An existing file keeps its permission bits, as `cp` keeps them.
        if let Ok(meta) = std::fs::metadata(&target) {
            if meta.is_file() {
                tmp.as_file().set_permissions(meta.permissions()).map_err(io)?;
            }
        }
        pending.add(tmp.path());
        Ok(AtomicFile { tmp: Some(Sink::Temp(tmp)), pending, target, name })
    }

    /// The destination as it was named, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether the bytes go straight to the destination (a device or a FIFO).
    pub fn in_place(&self) -> bool {
        matches!(self.tmp, Some(Sink::InPlace(_)))
    }

    fn file(&mut self) -> &mut File {
        match self.tmp.as_mut().expect("an AtomicFile holds its file until commit") {
            Sink::Temp(t) => t.as_file_mut(),
            Sink::InPlace(f) => f,
        }
    }

    /// Flush, `fsync`, rename over the destination and `fsync` its directory
    /// (a device or a FIFO is only flushed).
    pub fn commit(mut self) -> Result<(), FormatError> {
        let target = self.target.clone();
        self.commit_to(&target).map(|_| ())
    }

    /// Commit the bytes written so far under the destination's partial name
    /// ([`partial_path`] of the file the destination names), leaving the
    /// destination as it was; returns the file written. A device or a FIFO,
    /// which got the bytes as they came, is only flushed (and returned).
    pub fn commit_partial(mut self) -> Result<PathBuf, FormatError> {
        let target = if self.in_place() { self.target.clone() } else { partial_path(&self.target) };
        self.commit_to(&target)
    }

    fn commit_to(&mut self, to: &Path) -> Result<PathBuf, FormatError> {
        let name = self.name.clone();
        let io = |e: &std::io::Error| FormatError::io(&name, e);
        let tmp = match self.tmp.take().expect("an AtomicFile holds its file until commit") {
            Sink::InPlace(mut f) => {
                f.flush().map_err(|e| io(&e))?;
                return Ok(self.target.clone());
            }
            Sink::Temp(t) => t,
        };
        let partial = tmp.path().to_path_buf();
        let result = (|| {
            let mut f = tmp.as_file();
            f.flush().map_err(|e| io(&e))?;
            f.sync_all().map_err(|e| io(&e))?;
            tmp.persist(to).map_err(|e| io(&e.error))?;
            // The rename itself is durable only once the directory is synced.
            if let Ok(dir) = File::open(parent_of(to)) {
                let _ = dir.sync_all();
            }
            Ok(to.to_path_buf())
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
        if let Some(Sink::Temp(tmp)) = self.tmp.take() {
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

/// The name under which an output stopped part-way is kept when a run is
/// asked to keep it: `partial` before the extension (`m.csv` ->
/// `m.partial.csv`, `q` -> `q.partial`), in the same directory.
pub fn partial_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.partial.{}", ext.to_string_lossy()),
        None => format!("{stem}.partial"),
    };
    path.with_file_name(name)
}

/// Check, before a run, every output it will write: `outputs` are the
/// outputs' roles (the flags that name them, for messages) and paths. Each
/// destination must be one carrot writes (see the [module](self)), its
/// directory must exist and take a new file, and no two may name one file,
/// by name or through symbolic links. Nothing is written (a probe file is
/// created and removed in each directory that gets a new file).
pub fn check_outputs(outputs: &[(&str, &Path)]) -> Result<(), OutputError> {
    let mut seen: Vec<(Identity, usize, PathBuf)> = Vec::with_capacity(outputs.len());
    let mut probed: Vec<PathBuf> = Vec::new();
    for (i, &(_, path)) in outputs.iter().enumerate() {
        let target =
            follow_links(path).map_err(|e| OutputError::Refused { path: path.to_path_buf(), reason: e.to_string() })?;
        let kind = destination(path, &target)?;
        let dir = parent_of(&target).to_path_buf();
        if kind != Destination::InPlace && !probed.contains(&dir) {
            probe_directory(path, &dir)?;
            probed.push(dir);
        }
        seen.push((identity(&target), i, target));
    }
    seen.sort();
    for w in seen.windows(2) {
        if w[0].0 == w[1].0 {
            let (a, b) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
            return Err(OutputError::SameFile {
                first: outputs[a].0.to_string(),
                second: outputs[b].0.to_string(),
                path: outputs[a].1.to_path_buf(),
                target: w[0].2.clone(),
            });
        }
    }
    Ok(())
}

/// What makes two names one file: its device and inode when it exists, else
/// its directory's canonical path and its name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Identity {
    Node(u64, u64),
    Name(PathBuf),
}

fn identity(target: &Path) -> Identity {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(target) {
        use std::os::unix::fs::MetadataExt;
        return Identity::Node(m.dev(), m.ino());
    }
    let dir = std::fs::canonicalize(parent_of(target)).unwrap_or_else(|_| parent_of(target).to_path_buf());
    Identity::Name(dir.join(target.file_name().unwrap_or_default()))
}

/// Whether the directory `dir` of the output `path` takes a new file: it
/// exists and a probe file can be created there (and is removed at once).
fn probe_directory(path: &Path, dir: &Path) -> Result<(), OutputError> {
    if !dir.is_dir() {
        return Err(OutputError::NoDirectory { path: path.to_path_buf(), dir: dir.to_path_buf() });
    }
    tempfile::Builder::new().prefix(".carrot-probe-").tempfile_in(dir).map(drop).map_err(|e| {
        OutputError::DirectoryNotWritable { path: path.to_path_buf(), dir: dir.to_path_buf(), reason: os_reason(&e) }
    })
}

/// The system's reason for `e`, without the path tempfile appends to it.
fn os_reason(e: &std::io::Error) -> String {
    let text = e.to_string();
    text.split(" at path \"").next().unwrap_or(&text).to_string()
}

fn reason_of(e: &OutputError) -> String {
    match e {
        OutputError::Refused { reason, .. } => reason.clone(),
        other => other.to_string(),
    }
}

/// What the destination `target` (the file `path` names) is, or why carrot does not write it.
fn destination(path: &Path, target: &Path) -> Result<Destination, OutputError> {
    let refuse = |reason: String| OutputError::Refused { path: path.to_path_buf(), reason };
    let meta = match std::fs::metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Destination::New),
        Err(e) => return Err(refuse(e.to_string())),
    };
    let ft = meta.file_type();
    if ft.is_dir() {
        return Err(refuse("it is a directory: name a file".into()));
    }
    if ft.is_file() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = meta.permissions().mode() & 0o7777;
            if mode & 0o222 == 0 {
                return Err(refuse(format!(
                    "the file is read-only (mode {mode:04o}): carrot does not replace it; make it writable or remove it first"
                )));
            }
        }
        // The kernel's own answer to whether the user may write it, as `cp` asks.
        return match std::fs::OpenOptions::new().write(true).open(target) {
            Ok(_) => Ok(Destination::File),
            Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => Err(refuse(format!(
                "{}: carrot does not replace a file it could not write into, as `cp` does not",
                os_reason(&e)
            ))),
            // Busy text files and the like: the rename decides.
            Err(_) => Ok(Destination::File),
        };
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() || ft.is_fifo() {
            return Ok(Destination::InPlace);
        }
        if ft.is_block_device() {
            return Err(refuse("it is a block device (a disk): carrot does not write one; name a file".into()));
        }
        if ft.is_socket() {
            return Err(refuse("it is a socket: name a file".into()));
        }
    }
    Err(refuse("it is not a regular file, a character device or a FIFO".into()))
}

/// Open a device or a FIFO to write into it. A FIFO is opened without
/// waiting: one that no process reads is refused (ENXIO) rather than waited
/// for; once open, writes block as a pipe's do.
fn open_in_place(target: &Path) -> std::io::Result<File> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        use std::os::unix::io::AsRawFd;
        let f = std::fs::OpenOptions::new().write(true).custom_flags(libc::O_NONBLOCK).open(target)?;
        // SAFETY: fcntl on a descriptor this function owns; no memory is passed.
        unsafe {
            let fd = f.as_raw_fd();
            let flags = libc::fcntl(fd, libc::F_GETFL);
            if flags >= 0 {
                libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
            }
        }
        Ok(f)
    }
    #[cfg(not(unix))]
    std::fs::OpenOptions::new().write(true).open(target)
}

/// The refusal of a device or FIFO that could not be opened.
fn special_refusal(path: &Path, e: &std::io::Error) -> OutputError {
    #[cfg(unix)]
    if e.raw_os_error() == Some(libc::ENXIO) {
        return OutputError::Refused {
            path: path.to_path_buf(),
            reason: "it is a FIFO that no process reads: start its reader first (carrot does not wait for one)".into(),
        };
    }
    OutputError::Refused { path: path.to_path_buf(), reason: os_reason(e) }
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

    #[cfg(unix)]
    fn mknod(path: &Path, kind: libc::mode_t, dev: libc::dev_t) -> bool {
        use std::os::unix::ffi::OsStrExt;
        let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
        // SAFETY: a NUL-terminated path; mknod(2) reads nothing else.
        unsafe { libc::mknod(c.as_ptr(), kind | 0o666, dev) == 0 }
    }

    #[cfg(unix)]
    fn is_char_device(p: &Path) -> bool {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata(p).unwrap().file_type().is_char_device()
    }

    /// Running as root (the CI's containers): mknod works there only.
    #[cfg(unix)]
    fn root() -> bool {
        // SAFETY: geteuid has no preconditions.
        unsafe { libc::geteuid() == 0 }
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_to_a_device_is_written_into_and_stays_a_device() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("devs")).unwrap();
        let null = dir.path().join("devs/mynull");
        if !mknod(&null, libc::S_IFCHR, libc::makedev(1, 3)) {
            assert!(!root(), "root can make a device node");
            return; // an unprivileged user cannot make one: /dev/null below is the same test
        }
        let link = dir.path().join("null.csv");
        std::os::unix::fs::symlink("devs/mynull", &link).unwrap();
        check_outputs(&[("--out", &link)]).unwrap();
        write_atomic(&link, b"state,a\ns,1\n").unwrap();
        assert!(is_char_device(&null), "the node is still a device");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(entries(&dir.path().join("devs")), ["mynull"]);
    }

    #[cfg(unix)]
    #[test]
    fn dev_null_is_written_into_and_stays_a_device() {
        write_atomic(Path::new("/dev/null"), b"x").unwrap();
        assert!(is_char_device(Path::new("/dev/null")));
    }

    #[cfg(unix)]
    #[test]
    fn a_full_device_fails_the_write_and_stays_a_device() {
        let dir = tempfile::tempdir().unwrap();
        let full = dir.path().join("full");
        if !mknod(&full, libc::S_IFCHR, libc::makedev(1, 7)) {
            assert!(!root(), "root can make a device node");
            return;
        }
        let mut f = AtomicFile::create(&full).unwrap();
        let e = f.write_all(&[b'x'; 1 << 16]).and_then(|_| f.flush()).unwrap_err();
        assert_eq!(e.raw_os_error(), Some(libc::ENOSPC));
        drop(f);
        assert!(is_char_device(&full));
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_with_a_reader_gets_the_bytes_and_one_without_is_refused_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo.csv");
        assert!(mknod(&fifo, libc::S_IFIFO, 0));
        let e = write_atomic(&fifo, b"x").unwrap_err();
        assert!(e.message.contains("FIFO that no process reads"), "{e}");
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        // The reader's open may come after ours: retry until it is there.
        let started = std::time::Instant::now();
        loop {
            match write_atomic(&fifo, b"state,a\n") {
                Ok(()) => break,
                Err(_) if started.elapsed() < std::time::Duration::from_secs(10) => {
                    std::thread::sleep(std::time::Duration::from_millis(10))
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(reader.join().unwrap(), b"state,a\n");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO is still a FIFO");
    }

    #[cfg(unix)]
    #[test]
    fn a_read_only_destination_is_refused_and_kept() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.csv");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o444)).unwrap();
        let e = write_atomic(&p, b"new").unwrap_err();
        assert!(e.message.contains("read-only (mode 0444)"), "{e}");
        assert!(matches!(check_outputs(&[("--out", &p)]), Err(OutputError::Refused { .. })));
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(mode(&p), 0o444);
        assert_eq!(entries(dir.path()), ["q.csv"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_block_device_a_directory_and_a_socket_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let sock = dir.path().join("s.csv");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        assert!(write_atomic(&sock, b"x").unwrap_err().message.contains("socket"));
        assert!(write_atomic(dir.path(), b"x").unwrap_err().message.contains("directory"));
        let disk = dir.path().join("disk");
        if mknod(&disk, libc::S_IFBLK, libc::makedev(7, 0)) {
            assert!(write_atomic(&disk, b"x").unwrap_err().message.contains("block device"));
        }
    }

    #[cfg(unix)]
    #[test]
    fn two_outputs_naming_one_file_are_refused_by_name_or_through_links() {
        let dir = tempfile::tempdir().unwrap();
        let x = dir.path().join("x.csv");
        let e = check_outputs(&[("--out", &x), ("--metrics", &x)]).unwrap_err();
        assert!(matches!(e, OutputError::SameFile { .. }), "{e}");
        assert!(e.to_string().starts_with("--out and --metrics both name"), "{e}");
        // The same new file through a link to its directory, and an existing file through a link.
        std::os::unix::fs::symlink(dir.path(), dir.path().join("here")).unwrap();
        let via = dir.path().join("here/x.csv");
        assert!(check_outputs(&[("--out", &x), ("--metrics", &via)]).is_err());
        std::fs::write(dir.path().join("real.csv"), b"").unwrap();
        std::os::unix::fs::symlink("real.csv", dir.path().join("a.csv")).unwrap();
        std::os::unix::fs::symlink("real.csv", dir.path().join("b.csv")).unwrap();
        let e = check_outputs(&[("--out", &dir.path().join("a.csv")), ("--plot", &dir.path().join("b.csv"))]);
        assert!(matches!(e, Err(OutputError::SameFile { .. })));
        check_outputs(&[("--out", &x), ("--metrics", &dir.path().join("m.csv"))]).unwrap();
        assert_eq!(entries(dir.path()), ["a.csv", "b.csv", "here", "real.csv"], "the checks write nothing");
    }

    #[test]
    fn a_directory_that_takes_no_file_is_found_before_the_run() {
        // /proc refuses new files even to root, as a read-only directory refuses a user.
        if Path::new("/proc/self").is_dir() {
            let e = check_outputs(&[("--out", Path::new("/proc/q.csv"))]).unwrap_err();
            assert!(matches!(e, OutputError::DirectoryNotWritable { .. }), "{e}");
            assert!(e.to_string().contains("checked before the run"), "{e}");
        }
        let dir = tempfile::tempdir().unwrap();
        let e = check_outputs(&[("--out", &dir.path().join("no/q.csv"))]).unwrap_err();
        assert!(matches!(e, OutputError::NoDirectory { .. }), "{e}");
    }

    #[test]
    fn a_partial_commit_keeps_the_destination_and_names_the_partial_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.csv");
        std::fs::write(&p, b"complete").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
        let kept = f.commit_partial().unwrap();
        assert_eq!(kept, dir.path().join("m.partial.csv"));
        assert_eq!(std::fs::read(&p).unwrap(), b"complete");
        assert_eq!(std::fs::read(&kept).unwrap(), b"half");
        assert_eq!(partial_path(Path::new("d/q")), Path::new("d/q.partial"));
    }
}
