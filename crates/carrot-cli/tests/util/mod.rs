//! Helpers shared by the end-to-end tests: run the binary, read its output,
//! make scratch files.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `carrot` with `args`.
pub fn carrot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_carrot")).args(args).output().expect("run carrot")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Run `carrot`, require success, return its standard output.
pub fn ok(args: &[&str]) -> String {
    let o = carrot(args);
    assert!(o.status.success(), "carrot {args:?} failed: {}", stderr(&o));
    stdout(&o)
}

/// Run `carrot`, require success, parse its standard output as JSON.
pub fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(args)).expect("JSON output")
}

/// Run `carrot`, require exit code `code` and `says` in standard error, and no panic.
pub fn fails(args: &[&str], code: i32, says: &str) {
    let o = carrot(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "carrot {args:?}: {err}");
    assert!(err.contains(says), "carrot {args:?}: expected {says:?} in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scratch directory, removed when dropped.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// A file name inside a scratch directory.
pub fn path(dir: &tempfile::TempDir, name: &str) -> String {
    dir.path().join(name).display().to_string()
}
