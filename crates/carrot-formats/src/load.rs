//! [`load_model`]: read a model file of any supported format (the rows of
//! [`crate::registry::FORMATS`]).

use std::path::Path;

use carrot_core::Mdp;

use crate::error::FormatError;
use crate::registry::ModelFormat;
pub use crate::registry::{load_model, load_model_with, ReadOptions};
use crate::text::read_text;

/// Parses `text` as a model in `format`; `file` names it in errors. A leading
/// byte-order mark is ignored.
pub fn parse_model(text: &str, file: &str, format: ModelFormat) -> Result<Mdp, FormatError> {
    crate::registry::parse_bytes(text.as_bytes(), file, format, &ReadOptions::default())
}

/// Reads a model in the course format given as two files: transition rows
/// and reward rows ([`crate::course::parse_course_files`]).
pub fn load_model_pair(transitions: &Path, rewards: &Path) -> Result<Mdp, FormatError> {
    load_model_pair_with(transitions, rewards, &ReadOptions::default())
}

/// [`load_model_pair`] with options: `--terminal` states are read as the
/// pair's `terminal:` declaration.
pub fn load_model_pair_with(transitions: &Path, rewards: &Path, opts: &ReadOptions) -> Result<Mdp, FormatError> {
    let (cap, limit) = opts.limits.bytes_for(Some(crate::limits::ByteCap::Course));
    let (t, tn) = read_text(transitions, &cap, limit)?;
    let (r, rn) = read_text(rewards, &cap, limit)?;
    crate::course::parse_course_files_with(&t, &tn, &r, &rn, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    #[test]
    fn loads_by_extension_and_content_and_names_by_stem() {
        let dir = tempfile::tempdir().unwrap();
        let write = |n: &str, t: &str| {
            let p = dir.path().join(n);
            std::fs::write(&p, t).unwrap();
            p
        };
        let m = load_model(&write("chain.txt", "0 0 1 0 1 go\nterminal: 1\n1 5\n")).unwrap();
        assert_eq!((m.name(), m.num_states()), ("chain", 2));
        let m = load_model(&write("maze.map", "S.G\n")).unwrap();
        assert_eq!((m.name(), m.num_states()), ("maze", 3));
        let m = load_model(&write("t.toml", "states = [\"a\", \"b\"]\nactions = [\"x\"]\nterminal = [\"b\"]\n[[transition]]\nfrom = \"a\"\naction = \"x\"\nto = \"b\"\n")).unwrap();
        assert_eq!(m.name(), "t");
        let m = load_model_pair(&write("p.course", "0 0 0 0 1\n"), &write("p.rewards", "0 3\n")).unwrap();
        assert_eq!(m.expected_reward(0, 0), 3.0);
        // --terminal, for the pair too
        let opts = ReadOptions { terminal: vec!["1".into()], ..ReadOptions::default() };
        let m = load_model_pair_with(&write("q.course", "0 0 1 0 1\n"), &write("q.rewards", "1 3\n"), &opts).unwrap();
        assert!(m.is_terminal(1));
        let e = load_model(&write("x.txt", "hello world\n")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Unsupported);
        let e = load_model(&dir.path().join("none.course")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
        let e = load_model(&write("bad.course", "0 0 0 0 1\n0 1\n\u{0}")).unwrap_err();
        assert!(e.to_string().contains("bad.course:3:1: expected a reward row"), "{e}");
        // a byte-order mark is not part of the first line
        let m = load_model(&write("bom.txt", "\u{feff}states: a\n0 0 0 0 1\n")).unwrap();
        assert_eq!(m.state_names(), ["a"]);
        let m = parse_model("\u{feff}S.G\n", "bom.grid", crate::registry::by_name("grid").unwrap()).unwrap();
        assert_eq!(m.num_states(), 3);
        let p = dir.path().join("bin.course");
        std::fs::write(&p, b"0 0 0 0 1\n\xff").unwrap();
        assert!(load_model(&p)
            .unwrap_err()
            .to_string()
            .ends_with("bin.course:2:1: expected UTF-8 text, found a byte that is not UTF-8"));
    }
}
