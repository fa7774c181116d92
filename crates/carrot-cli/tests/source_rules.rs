//! Rules of the code base that a reader should not have to check by hand.

mod modgraph;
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

/// The `src/` files of `crate_dir`, as (path relative to `src/`, text).
fn crate_sources(crate_dir: &Path) -> Vec<(String, String)> {
    let src = crate_dir.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let rel = f.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
            (rel, std::fs::read_to_string(&f).unwrap())
        })
        .collect()
}

fn show(circle: &[modgraph::Edge]) -> String {
    circle.iter().map(|e| format!("{} -> {} ({})", e.from, e.to, e.via)).collect::<Vec<_>>().join(", ")
}

#[test]
fn no_crate_has_a_circle_between_its_modules_even_through_re_exports() {
    let mut crates: Vec<PathBuf> =
        std::fs::read_dir(util::repo().join("crates")).unwrap().map(|e| e.unwrap().path()).collect();
    crates.sort();
    assert!(crates.len() >= 10, "found the crates");
    let mut found = Vec::new();
    for dir in &crates {
        let graph = modgraph::Graph::of(&crate_sources(dir));
        assert!(!graph.edges().is_empty() || dir.ends_with("carrot-report"), "{} has edges", dir.display());
        for circle in graph.circles() {
            found.push(format!("{}: {}", dir.file_name().unwrap().to_string_lossy(), show(&circle)));
        }
    }
    assert!(found.is_empty(), "circles between modules:\n{}", found.join("\n"));
}

fn fixture(files: &[(&str, &str)]) -> modgraph::Graph {
    modgraph::Graph::of(&files.iter().map(|(p, t)| (p.to_string(), t.to_string())).collect::<Vec<_>>())
}

#[test]
fn a_circle_through_a_crate_re_export_is_found() {
    // error.rs names drone's error; drone names `crate::EnvsError`, which
    // lib.rs re-exports from registry.rs, which re-exports it from error.rs
    let graph = fixture(&[
        ("lib.rs", "pub mod drone; pub mod error; pub mod registry;\npub use registry::{make, EnvsError};"),
        ("registry.rs", "pub use crate::error::EnvsError;\npub fn make() {}"),
        ("error.rs", "pub enum EnvsError { Drone(crate::drone::DroneError) }"),
        (
            "drone/mod.rs",
            "pub mod city;\npub use city::City;\npub enum DroneError {}\n\
                          pub fn from(o: &str) -> Result<(), crate::EnvsError> { todo!() }",
        ),
        ("drone/city.rs", "use super::DroneError; // a child naming its parent is no circle\npub struct City;"),
    ]);
    let circles = graph.circles();
    assert_eq!(circles.len(), 1, "{circles:?}");
    assert_eq!(
        show(&circles[0]),
        "drone/mod.rs -> error.rs (crate::EnvsError), error.rs -> drone/mod.rs (crate::drone::DroneError)"
    );
    // the same names defined where nothing loops: no circle
    let graph = fixture(&[
        ("lib.rs", "pub mod drone; pub mod error; pub mod registry;\npub use registry::{make, EnvsError};"),
        ("registry.rs", "pub use crate::error::EnvsError;\npub fn make() {}"),
        ("error.rs", "pub enum EnvsError { Drone(crate::drone::DroneError) }"),
        (
            "drone/mod.rs",
            "pub mod error;\npub use error::DroneError;\n\
                          pub fn from(o: &str) -> Result<(), crate::EnvsError> { todo!() }",
        ),
        ("drone/error.rs", "/* crate::EnvsError in a comment */ pub enum DroneError {}"),
    ]);
    assert_eq!(graph.circles(), Vec::<Vec<modgraph::Edge>>::new(), "{:?}", graph.edges());
}

#[test]
fn a_circle_through_a_glob_and_an_inline_module_is_found() {
    let graph = fixture(&[
        ("lib.rs", "pub mod a; pub mod b;"),
        ("a.rs", "pub mod inner { pub use crate::b::*; }\npub fn f() { inner::g(); }\npub struct A;"),
        ("b.rs", "pub fn g() {}\n#[cfg(test)]\nmod tests { use crate::a::A; }\nfn h() -> crate::a::A { todo!() }"),
    ]);
    let circles = graph.circles();
    assert_eq!(circles.len(), 1, "{circles:?}");
    assert_eq!(show(&circles[0]), "a.rs -> b.rs (inner::g), b.rs -> a.rs (crate::a::A)");
}
