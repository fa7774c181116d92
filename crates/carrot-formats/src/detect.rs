//! The content sniffers: which model format a file's bytes suggest
//! ([`crate::registry::detect`] asks them after the extension).
//!
//! The extensions and the content sniffers are rows of
//! [`crate::registry::FORMATS`]. Any extension that no row claims (`.txt`,
//! none) is decided by the content, the sniffers asked in the table's order
//! and looking at the lines that are not blank and not comments:
//!
//! 1. the bytes of a zip archive (`PK\x03\x04`): npz;
//! 2. a first character `{`: gym-json;
//! 3. a Cassandra entry (`T:`, `O:`, `R:`, `E:`, `values:`, `observations:`): Cassandra;
//! 4. a TOML table header (`[[transition]]`) or a `key = value` line: TOML;
//! 5. a grid header key (`step_reward:`, `goal_reward:`, `hazard_reward:`,
//!    `hazard:`, `slip:`, `move:`,
//!    `slip_each_side:`, `legend:`), a `//` comment, or a first line that is
//!    not a `key: value` header and is a row of map cells (`S . # G X`): grid;
//! 6. a first line that is not a `key: value` header and is a row of numbers,
//!    or a `percepts:` or `terminal:` declaration: the course format.

/// What a sniffer looks at: the bytes, and the text when they are UTF-8.
pub struct Content<'a> {
    /// The file's bytes.
    pub bytes: &'a [u8],
    /// The text, without a byte-order mark, when the bytes are UTF-8.
    pub text: Option<&'a str>,
    lines: Vec<&'a str>,
}

impl<'a> Content<'a> {
    /// The content of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Content<'a> {
        let text = std::str::from_utf8(bytes).ok().map(|t| t.strip_prefix('\u{feff}').unwrap_or(t));
        let lines = text.map_or_else(Vec::new, |t| t.lines().map(str::trim).filter(|l| !l.is_empty()).collect());
        Content { bytes, text, lines }
    }
    /// The lines that are not blank, trimmed.
    pub fn lines(&self) -> impl Iterator<Item = &'a str> + '_ {
        self.lines.iter().copied()
    }
    /// The lines that are neither blank nor comments (`//`, or `#` not followed by a row of map cells).
    pub fn content(&self) -> impl Iterator<Item = &'a str> + '_ {
        let hash_comment = |l: &str| l.starts_with('#') && !l.chars().all(|c| c.is_whitespace() || "S.#GX".contains(c));
        self.lines().filter(move |l| !l.starts_with("//") && !hash_comment(l))
    }
    /// The first content line that is not a `key: value` header.
    pub fn first_row(&self) -> Option<&'a str> {
        self.content().find(|l| key_before(l, ':').is_none())
    }
}

const GRID_KEYS: [&str; 8] =
    ["step_reward", "goal_reward", "hazard_reward", "hazard", "slip", "move", "slip_each_side", "legend"];
const CASSANDRA_KEYS: [&str; 6] = ["T", "O", "R", "E", "values", "observations"];

/// The key of a `key: value` (or `key = value`) line.
pub fn key_before(line: &str, sep: char) -> Option<&str> {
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

fn starts_with_brace(c: &Content<'_>) -> bool {
    c.text.is_some_and(|t| t.trim_start().starts_with('{'))
}

/// gym-json: a JSON object.
pub fn sniff_gym_json(c: &Content<'_>) -> bool {
    starts_with_brace(c)
}

/// Cassandra: a `T:`, `O:`, `R:`, `E:`, `values:` or `observations:` line (and not JSON).
pub fn sniff_cassandra(c: &Content<'_>) -> bool {
    !starts_with_brace(c) && c.content().any(|l| key_before(l, ':').is_some_and(|k| CASSANDRA_KEYS.contains(&k)))
}

/// TOML: a table header or a `key = value` line.
pub fn sniff_toml(c: &Content<'_>) -> bool {
    c.content().any(|l| l.starts_with('[') || key_before(l, '=').is_some())
}

/// Grid: a `//` comment, a grid header key, or a first row of map cells.
pub fn sniff_grid(c: &Content<'_>) -> bool {
    c.lines().any(|l| l.starts_with("//"))
        || c.content().any(|l| key_before(l, ':').is_some_and(|k| GRID_KEYS.contains(&k)))
        || c.first_row().is_some_and(is_cell_row)
}

/// Course: a first row of numbers, or a `percepts:` or `terminal:` declaration.
pub fn sniff_course(c: &Content<'_>) -> bool {
    c.first_row()
        .is_some_and(|row| row.split_whitespace().next().is_some_and(|f| f.bytes().all(|b| b.is_ascii_digit())))
        || c.content().any(|l| key_before(l, ':').is_some_and(|k| k == "percepts" || k == "terminal"))
}
