//! Rules of the code base that a reader should not have to check by hand.

mod util;

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_command_module_imports_another() {
    let mut files = Vec::new();
    rust_files(&util::repo().join("crates/carrot-cli/src/cmd"), &mut files);
    assert!(files.len() > 10, "found the command modules");
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(!text.contains("crate::cmd::"), "{} uses another command's module", f.display());
    }
}

#[test]
fn no_function_returns_a_string_as_its_error() {
    let mut files = Vec::new();
    rust_files(&util::repo().join("crates"), &mut files);
    let pattern = [", ", "String>"].concat();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (i, line) in text.lines().enumerate() {
            if line.contains("Result<") && line.contains(&pattern) {
                panic!("{}:{}: a Result with a String error: {line}", f.display(), i + 1);
            }
        }
    }
}
