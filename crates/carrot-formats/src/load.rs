//! [`load_model`]: read a model file of any supported format.

use std::path::Path;

use carrot_core::Mdp;

use crate::course::stem;
use crate::detect::{detect, ModelFormat};
use crate::error::{ErrorKind, FormatError};

/// The UTF-8 byte-order mark some editors put at the start of a file.
const BOM: char = '\u{feff}';

/// Parses `text` as a model in `format`; `file` names it in errors. A leading
/// byte-order mark is ignored.
pub fn parse_model(text: &str, file: &str, format: ModelFormat) -> Result<Mdp, FormatError> {
    let text = text.strip_prefix(BOM).unwrap_or(text);
    match format {
        ModelFormat::Course => crate::course::parse_course(text, file),
        ModelFormat::Toml => crate::toml_format::parse_toml(text, file),
        ModelFormat::Grid => crate::grid::parse_grid(text, file),
        ModelFormat::Cassandra => parse_cassandra(text, file),
        ModelFormat::GymJson => parse_gym_json(text, file),
    }
}

fn parse_cassandra(text: &str, file: &str) -> Result<Mdp, FormatError> {
    let mut m = crate::cassandra::parse(text, file, &[])?;
    m.set_name(stem(file));
    Ok(m)
}

fn parse_gym_json(text: &str, file: &str) -> Result<Mdp, FormatError> {
    let mut m = crate::gym_json::parse(text, file)?;
    m.set_name(stem(file));
    Ok(m)
}

/// Reads a text file for any parser of this crate: the text without a
/// leading UTF-8 byte-order mark, and the file's name for errors. Bytes that
/// are not UTF-8 are an error at the `file:line:column` of the first one.
pub(crate) fn read_text(path: &Path) -> Result<(String, String), FormatError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(&name, &e))?;
    match String::from_utf8(bytes) {
        Ok(mut t) => {
            if t.starts_with(BOM) {
                t.drain(..BOM.len_utf8());
            }
            Ok((t, name))
        }
        Err(e) => {
            let (line, col) = crate::error::line_col(
                std::str::from_utf8(&e.as_bytes()[..e.utf8_error().valid_up_to()]).unwrap_or(""),
                usize::MAX,
            );
            Err(FormatError::expected(&name, line, col, "UTF-8 text", "a byte that is not UTF-8"))
        }
    }
}

/// Reads a model file, detecting its format by extension, then by content
/// ([`detect`]). Models without a declared name are named after the file's stem.
pub fn load_model(path: &Path) -> Result<Mdp, FormatError> {
    let (text, name) = read_text(path)?;
    let format = detect(path, &text).ok_or_else(|| {
        FormatError::whole_file(
            ErrorKind::Unsupported,
            &name,
            "expected a model file (.course, .toml, .grid, .map, .pomdp, .mdp or .json, or content of one of \
             those formats), found content of no known format",
        )
    })?;
    parse_model(&text, &name, format)
}

/// Reads a model in the course format given as two files: transition rows
/// and reward rows ([`crate::course::parse_course_files`]).
pub fn load_model_pair(transitions: &Path, rewards: &Path) -> Result<Mdp, FormatError> {
    let (t, tn) = read_text(transitions)?;
    let (r, rn) = read_text(rewards)?;
    crate::course::parse_course_files(&t, &tn, &r, &rn)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = load_model(&write("x.txt", "hello world\n")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Unsupported);
        let e = load_model(&dir.path().join("none.course")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
        let e = load_model(&write("bad.course", "0 0 0 0 1\n0 1\n\u{0}")).unwrap_err();
        assert!(e.to_string().contains("bad.course:3:1: expected a reward row"), "{e}");
        // a byte-order mark is not part of the first line
        let m = load_model(&write("bom.txt", "\u{feff}states: a\n0 0 0 0 1\n")).unwrap();
        assert_eq!(m.state_names(), ["a"]);
        let m = parse_model("\u{feff}S.G\n", "bom.grid", ModelFormat::Grid).unwrap();
        assert_eq!(m.num_states(), 3);
        let p = dir.path().join("bin.course");
        std::fs::write(&p, b"0 0 0 0 1\n\xff").unwrap();
        assert!(load_model(&p)
            .unwrap_err()
            .to_string()
            .ends_with("bin.course:2:1: expected UTF-8 text, found a byte that is not UTF-8"));
    }
}
