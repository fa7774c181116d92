//! [`detect`]: which model format a file is in, by extension and then by content.
//!
//! | extension | format |
//! |---|---|
//! | `.course` | [`ModelFormat::Course`] |
//! | `.toml` | [`ModelFormat::Toml`] |
//! | `.grid`, `.map` | [`ModelFormat::Grid`] |
//! | `.pomdp`, `.mdp` | [`ModelFormat::Cassandra`] |
//! | `.json` | [`ModelFormat::GymJson`] |
//!
//! Any other extension (`.txt`, none) is decided by the content, looking at
//! the lines that are not blank and not comments:
//!
//! 1. a first character `{`: Gym JSON;
//! 2. a Cassandra entry (`T:`, `O:`, `R:`, `E:`, `values:`, `observations:`): Cassandra;
//! 3. a TOML table header (`[[transition]]`) or a `key = value` line: TOML;
//! 4. a grid header key (`step_reward:`, `goal_reward:`, `hazard_reward:`,
//!    `hazard:`, `slip:`, `move:`, `slip_each_side:`, `legend:`) or a `//`
//!    comment: grid;
//! 5. otherwise the first line that is not a `key: value` header: a row of
//!    numbers is the course format, a row of map cells (`S . # G X`) a grid.

use std::path::Path;

/// A model file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelFormat {
    /// The course format ([`crate::course`]).
    Course,
    /// The TOML format ([`crate::toml_format`]).
    Toml,
    /// ASCII grid maps ([`crate::grid`]).
    Grid,
    /// Cassandra's `.pomdp`/`.mdp` format ([`crate::cassandra`]).
    Cassandra,
    /// Gymnasium's `P[s][a]` table as JSON ([`crate::gym_json`]).
    GymJson,
}

impl ModelFormat {
    /// A short lower-case name (`course`, `toml`, `grid`, `cassandra`, `gym-json`).
    pub fn name(self) -> &'static str {
        match self {
            ModelFormat::Course => "course",
            ModelFormat::Toml => "toml",
            ModelFormat::Grid => "grid",
            ModelFormat::Cassandra => "cassandra",
            ModelFormat::GymJson => "gym-json",
        }
    }
}

/// The format given by a path's extension alone.
pub fn format_of_extension(path: &Path) -> Option<ModelFormat> {
    let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
    match ext.as_str() {
        "course" => Some(ModelFormat::Course),
        "toml" => Some(ModelFormat::Toml),
        "grid" | "map" => Some(ModelFormat::Grid),
        "pomdp" | "mdp" => Some(ModelFormat::Cassandra),
        "json" => Some(ModelFormat::GymJson),
        _ => None,
    }
}

/// The format of a file: by extension first, then by content. `None` when
/// neither tells.
pub fn detect(path: &Path, text: &str) -> Option<ModelFormat> {
    format_of_extension(path).or_else(|| detect_content(text))
}

const GRID_KEYS: [&str; 8] =
    ["step_reward", "goal_reward", "hazard_reward", "hazard", "slip", "move", "slip_each_side", "legend"];
const CASSANDRA_KEYS: [&str; 6] = ["T", "O", "R", "E", "values", "observations"];

fn key_before(line: &str, sep: char) -> Option<&str> {
    let t = line.trim_start();
    let end = t.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-')).unwrap_or(t.len());
    if end == 0 {
        return None;
    }
    t[end..].trim_start().starts_with(sep).then(|| &t[..end])
}

fn is_cell_row(line: &str) -> bool {
    line.chars().all(|c| c.is_whitespace() || matches!(c, 'S' | '.' | '#' | 'G' | 'X') || c.is_alphabetic())
        && line.chars().any(|c| matches!(c, 'S' | '.' | '#' | 'G' | 'X'))
}

/// The format suggested by the text alone.
pub fn detect_content(text: &str) -> Option<ModelFormat> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim_start().starts_with('{') {
        return Some(ModelFormat::GymJson);
    }
    let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    let hash_comment = |l: &str| l.starts_with('#') && !l.chars().all(|c| c.is_whitespace() || "S.#GX".contains(c));
    let content = || lines.iter().copied().filter(|l| !l.starts_with("//") && !hash_comment(l));
    if content().any(|l| key_before(l, ':').is_some_and(|k| CASSANDRA_KEYS.contains(&k))) {
        return Some(ModelFormat::Cassandra);
    }
    if content().any(|l| l.starts_with('[') || key_before(l, '=').is_some()) {
        return Some(ModelFormat::Toml);
    }
    if lines.iter().any(|l| l.starts_with("//"))
        || content().any(|l| key_before(l, ':').is_some_and(|k| GRID_KEYS.contains(&k)))
    {
        return Some(ModelFormat::Grid);
    }
    if let Some(row) = content().find(|l| key_before(l, ':').is_none()) {
        if row.split_whitespace().next().is_some_and(|f| f.bytes().all(|b| b.is_ascii_digit())) {
            return Some(ModelFormat::Course);
        }
        if is_cell_row(row) {
            return Some(ModelFormat::Grid);
        }
    }
    if content().any(|l| key_before(l, ':').is_some_and(|k| k == "percepts" || k == "terminal")) {
        return Some(ModelFormat::Course);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_extension_then_content() {
        let p = |s: &str| Path::new(s).to_path_buf();
        assert_eq!(detect(&p("a.course"), "{"), Some(ModelFormat::Course));
        assert_eq!(detect(&p("a.MAP"), ""), Some(ModelFormat::Grid));
        assert_eq!(detect(&p("a.pomdp"), ""), Some(ModelFormat::Cassandra));
        let cases: &[(&str, Option<ModelFormat>)] = &[
            (
                "# personality\nstates: happy sad\n0 0 0 0 0.8 It makes me happy when you smile\n",
                Some(ModelFormat::Course),
            ),
            ("0 10\n1 -10\n", Some(ModelFormat::Course)),
            ("states: a b\npercepts: x\n", Some(ModelFormat::Course)),
            ("name = \"x\"\nstates = [\"a\"]\n", Some(ModelFormat::Toml)),
            ("# model\n[[transition]]\nfrom = \"a\"\n", Some(ModelFormat::Toml)),
            ("slip: 0.1\nS.G\n", Some(ModelFormat::Grid)),
            ("#####\n#S.G#\n#####\n", Some(ModelFormat::Grid)),
            ("// map\n#####\n", Some(ModelFormat::Grid)),
            ("discount: 0.9\nactions: up\nS . G\n", Some(ModelFormat::Grid)),
            ("discount: 0.95\nvalues: reward\nstates: 2\nactions: 2\nT: 0 identity\n", Some(ModelFormat::Cassandra)),
            ("discount: 0.9\nstates: 3\nT : 0 : 1 : 2 1.0\n", Some(ModelFormat::Cassandra)),
            ("  {\"P\": {}}", Some(ModelFormat::GymJson)),
            ("hello world\n", None),
            ("", None),
        ];
        for (text, want) in cases {
            assert_eq!(detect(&p("model.txt"), text), *want, "for {text:?}");
        }
    }
}
