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

/// Calls that write a file's bytes other than through
/// `carrot_formats::atomic` (matched on the end of a path in code).
const DIRECT_WRITES: [&str; 8] = [
    "fs::write",
    "File::create",
    "File::create_new",
    "File::options",
    "OpenOptions::new",
    "fs::copy",
    "fs::rename",
    "fs::hard_link",
];

/// Where a file may be written directly, and why.
const DIRECT_WRITE_ALLOWED: [(&str, &str); 1] =
    [("crates/carrot-formats/src/atomic.rs", "AtomicFile itself: the temporary file, its fsync and the rename")];

#[test]
fn every_file_is_written_through_atomic_file() {
    let repo = util::repo();
    let mut files = Vec::new();
    rust_files(&repo.join("crates"), &mut files);
    let mut found = Vec::new();
    let mut checked = 0;
    for f in files {
        let rel = f.strip_prefix(&repo).unwrap().to_string_lossy().replace('\\', "/");
        // what carrot writes: the crates' sources (tests, benches and examples write their own scratch files)
        if !rel.contains("/src/") || DIRECT_WRITE_ALLOWED.iter().any(|(a, _)| *a == rel) {
            continue;
        }
        checked += 1;
        for p in modgraph::code_paths(&std::fs::read_to_string(&f).unwrap()) {
            if DIRECT_WRITES.iter().any(|w| p == *w || p.ends_with(&format!("::{w}"))) {
                found.push(format!("{rel}: {p}"));
            }
        }
    }
    assert!(checked > 100, "read the sources ({checked} files)");
    assert!(found.is_empty(), "files written around carrot_formats::atomic:\n{}", found.join("\n"));
}

#[test]
fn a_direct_write_is_found_in_code_but_not_in_tests_or_comments() {
    let paths = |t: &str| modgraph::code_paths(t).into_iter().filter(|p| p.ends_with("fs::write")).count();
    assert_eq!(paths("fn f() { std::fs::write(\"x\", b\"y\").unwrap(); }"), 1);
    assert_eq!(paths("use std::fs; fn f() { fs::write(p, b).ok(); }"), 1);
    assert_eq!(paths("// std::fs::write(p, b)\n#[cfg(test)]\nmod tests { fn t() { std::fs::write(p, b); } }"), 0);
}

/// The environment variables the core reads: every `env::var` call of
/// carrot-core takes a `..._VAR` constant; their values.
fn core_env_vars() -> std::collections::BTreeSet<String> {
    let src = util::repo().join("crates/carrot-core/src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut consts = std::collections::BTreeMap::new();
    let mut read = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for line in text.lines() {
            // pub const NAME_VAR: &str = "CARROT_...";
            if let Some(rest) = line.trim().strip_prefix("pub const ") {
                if let Some((name, value)) = rest.split_once(": &str = \"") {
                    if name.ends_with("_VAR") {
                        consts.insert(name.to_string(), value.trim_end_matches("\";").to_string());
                    }
                }
            }
        }
        let t = modgraph::code_tokens(&text);
        for (i, w) in t.iter().enumerate() {
            if (w == "var" || w == "var_os" || w == "vars" || w == "vars_os")
                && i >= 2
                && t[i - 1] == "::"
                && t[i - 2] == "env"
            {
                let arg = t.get(i + 2).cloned().unwrap_or_default();
                assert!(
                    t.get(i + 1).map(String::as_str) == Some("(") && arg.ends_with("_VAR"),
                    "{}: env::{w} without a ..._VAR constant",
                    f.display()
                );
                read.push(arg);
            }
        }
    }
    read.iter()
        .map(|name| consts.get(name).unwrap_or_else(|| panic!("{name} is no pub const of carrot-core")).clone())
        .collect()
}

#[test]
fn the_environment_variables_the_core_reads_are_the_ones_architecture_md_names() {
    let read = core_env_vars();
    assert!(!read.is_empty(), "found the core's reads");
    let doc = std::fs::read_to_string(util::repo().join("ARCHITECTURE.md")).unwrap();
    let core = doc.split("### `crates/carrot-core`").nth(1).unwrap().split("\n### ").next().unwrap();
    let named: std::collections::BTreeSet<String> = core
        .split('`')
        .filter(|w| w.starts_with("CARROT_") && w.chars().all(|c| c.is_ascii_uppercase() || c == '_'))
        .map(str::to_string)
        .collect();
    assert_eq!(read, named, "the variables carrot-core reads, and those ARCHITECTURE.md's carrot-core section names");
}
