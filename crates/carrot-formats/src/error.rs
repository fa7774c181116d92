//! [`FormatError`]: every failure to read or write a file, with its location.
//!
//! A file error reads `file:line:column: message`, where the message says
//! what was expected and what was found (`expected a probability, found
//! "0.8x"`). Lines and columns are 1-based; columns count characters, not
//! bytes. Errors that belong to a whole file (a missing pair of a model, an
//! I/O failure) have no line and read `file: message`. A file that is well
//! formed but does not fit the model it is read for (a policy naming a state
//! the model lacks) reads `file does not fit the environment:` followed by
//! its first ten problems, one a line.
//!
//! Errors found by [`carrot_core::MdpBuilder`] validation are wrapped with the
//! file name, and with the line when the parser knows which line caused them.

use std::fmt;

use carrot_core::{ModelError, TableError};

use thiserror::Error;

/// What kind of failure a [`FormatError`] is.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorKind {
    /// The file could not be read or written.
    Io,
    /// The text is malformed: a token, a field count, a number that does not parse.
    Syntax,
    /// The text is well formed but means something invalid: an unknown name,
    /// an index out of range, a duplicate, probabilities that do not sum to 1.
    Invalid,
    /// The model built from the file breaks an invariant of [`carrot_core::Mdp`]
    /// (boxed, to keep errors small).
    Model(Box<ModelError>),
    /// The format is not recognised or not supported, or the model cannot be
    /// written in the requested format.
    Unsupported,
    /// The file's Q-table has a shape no table can have, or one past the cap
    /// on cells ([`carrot_core::qtable::MAX_CELLS`]) (boxed, to keep errors small).
    Table(Box<TableError>),
    /// The file asks for more than a cap of [`crate::limits`] allows (boxed).
    Limit(Box<LimitError>),
    /// The file is well formed but does not fit the model it is read for:
    /// every problem found, one per entry (a state or action the model does
    /// not have, a state given twice, a non-terminal state left out). Built
    /// by [`FormatError::does_not_fit`].
    DoesNotFit(Vec<String>),
}

/// How many problems of a [`ErrorKind::DoesNotFit`] its message shows.
const SHOWN_PROBLEMS: usize = 10;

/// A failure to read or write a file, located at `file:line:column`.
#[derive(Debug, Clone, PartialEq, Error)]
pub struct FormatError {
    /// What kind of failure.
    pub kind: ErrorKind,
    /// The file name as given by the caller.
    pub file: String,
    /// The 1-based line, when known.
    pub line: Option<usize>,
    /// The 1-based column (in characters), when known.
    pub column: Option<usize>,
    /// What was expected and what was found.
    pub message: String,
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let ErrorKind::DoesNotFit(_) = self.kind {
            // a sentence about the file: `file does not fit the environment:`
            return write!(f, " {}", self.message);
        }
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        write!(f, ": {}", self.message)
    }
}

impl FormatError {
    /// An error of `kind` at `file:line:column`.
    pub fn new(kind: ErrorKind, file: &str, line: usize, column: usize, message: impl Into<String>) -> FormatError {
        FormatError { kind, file: file.to_string(), line: Some(line), column: Some(column), message: message.into() }
    }

    /// A malformed-text error at `file:line:column`.
    pub fn syntax(file: &str, line: usize, column: usize, message: impl Into<String>) -> FormatError {
        FormatError::new(ErrorKind::Syntax, file, line, column, message)
    }

    /// A syntax error saying `expected {expected}, found {found}`.
    pub fn expected(file: &str, line: usize, column: usize, expected: &str, found: &str) -> FormatError {
        FormatError::syntax(file, line, column, format!("expected {expected}, found {found}"))
    }

    /// A semantic error at `file:line:column`.
    pub fn invalid(file: &str, line: usize, column: usize, message: impl Into<String>) -> FormatError {
        FormatError::new(ErrorKind::Invalid, file, line, column, message)
    }

    /// An error of `kind` about the whole file (no line).
    pub fn whole_file(kind: ErrorKind, file: &str, message: impl Into<String>) -> FormatError {
        FormatError { kind, file: file.to_string(), line: None, column: None, message: message.into() }
    }

    /// A model error found while building the model of `file`, at `line` if known.
    pub fn model(file: &str, line: Option<usize>, err: ModelError) -> FormatError {
        FormatError {
            message: err.to_string(),
            kind: ErrorKind::Model(Box::new(err)),
            file: file.to_string(),
            line,
            column: None,
        }
    }

    /// A Q-table that cannot be built from `file`.
    pub fn table(file: &str, err: TableError) -> FormatError {
        FormatError::whole_file(ErrorKind::Table(Box::new(err.clone())), file, err.to_string())
    }

    /// A cap passed by `file`.
    pub fn limit(file: &str, err: LimitError) -> FormatError {
        FormatError::whole_file(ErrorKind::Limit(Box::new(err.clone())), file, err.to_string())
    }

    /// An I/O failure on `file`.
    pub fn io(file: &str, err: &std::io::Error) -> FormatError {
        FormatError::whole_file(ErrorKind::Io, file, err.to_string())
    }

    /// A model that cannot be written in a format, or a format not supported.
    pub fn unsupported(file: &str, message: impl Into<String>) -> FormatError {
        FormatError::whole_file(ErrorKind::Unsupported, file, message)
    }

    /// A file that does not fit the model it is read for, for the `problems`
    /// found (at least one); `part` names the part of the file that does not,
    /// as in `p.csv (time step 2) does not fit the environment:`.
    pub fn does_not_fit(file: &str, part: Option<&str>, problems: Vec<String>) -> FormatError {
        let mut message = part.map_or(String::new(), |p| format!("({p}) "));
        message.push_str("does not fit the environment:");
        for p in problems.iter().take(SHOWN_PROBLEMS) {
            message.push_str("\n  ");
            message.push_str(p);
        }
        if problems.len() > SHOWN_PROBLEMS {
            message.push_str(&format!("\n  ... and {} more", problems.len() - SHOWN_PROBLEMS));
        }
        FormatError::whole_file(ErrorKind::DoesNotFit(problems), file, message)
    }

    /// The same error with its location set, for errors built without one.
    pub fn at(mut self, line: usize, column: usize) -> FormatError {
        self.line = Some(line);
        self.column = Some(column);
        self
    }

    /// The location as `file:line:column` (or `file:line`, or `file`).
    pub fn location(&self) -> String {
        match (self.line, self.column) {
            (Some(l), Some(c)) => format!("{}:{l}:{c}", self.file),
            (Some(l), None) => format!("{}:{l}", self.file),
            _ => self.file.clone(),
        }
    }
}

/// Converts a byte offset in `text` to a 1-based (line, column), the column
/// counted in characters. Offsets past the end give the position after the
/// last character; offsets inside a character point at that character.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Most characters of the input a message quotes.
pub(crate) const QUOTED_CHARS: usize = 40;

/// A found value for a message, unquoted (a JSON value, a number as
/// written), shortened to [`QUOTED_CHARS`] characters and `...` when longer:
/// an error never echoes more than a line's worth of the input.
pub(crate) fn shown(v: &dyn fmt::Display) -> String {
    let s = v.to_string();
    if s.chars().count() > QUOTED_CHARS {
        let short: String = s.chars().take(QUOTED_CHARS).collect();
        format!("{short}...")
    } else {
        s
    }
}

/// Quotes a found token for a message: `"text"`, shortened when long.
pub(crate) fn quoted(s: &str) -> String {
    const MAX: usize = QUOTED_CHARS;
    if s.chars().count() > MAX {
        let short: String = s.chars().take(MAX).collect();
        format!("{short:?}...")
    } else {
        format!("{s:?}")
    }
}

/// A count past a cap.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("expected at most {limit} {what}, found {found} (the cap {name}; raise it with {var}=N)")]
pub struct LimitError {
    /// The cap's name.
    pub name: &'static str,
    /// What is counted.
    pub what: &'static str,
    /// The cap in force.
    pub limit: usize,
    /// The count found (at least `limit + 1`; counting may stop there).
    pub found: usize,
    /// The variable that raises it.
    pub var: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displays_file_line_column() {
        let e = FormatError::expected("m.course", 3, 9, "a probability", "\"x\"");
        assert_eq!(e.to_string(), "m.course:3:9: expected a probability, found \"x\"");
        assert_eq!(e.location(), "m.course:3:9");
        let e = FormatError::model("m.course", None, ModelError::Discount(2.0));
        assert_eq!(e.to_string(), "m.course: the discount must be in [0, 1], found 2");
        let e = FormatError::model("m.course", Some(4), ModelError::Discount(2.0));
        assert_eq!(e.to_string(), "m.course:4: the discount must be in [0, 1], found 2");
    }

    #[test]
    fn a_file_that_does_not_fit_reads_as_a_sentence_and_shows_ten_problems() {
        let problems: Vec<String> = (1..=12).map(|i| format!("problem {i}")).collect();
        let e = FormatError::does_not_fit("p.csv", None, problems[..2].to_vec());
        assert_eq!(e.to_string(), "p.csv does not fit the environment:\n  problem 1\n  problem 2");
        assert_eq!(e.location(), "p.csv");
        let e = FormatError::does_not_fit("p.csv", Some("time step 3"), problems.clone());
        let text = e.to_string();
        assert!(text.starts_with("p.csv (time step 3) does not fit the environment:\n  problem 1\n"), "{text}");
        assert!(text.ends_with("\n  problem 10\n  ... and 2 more"), "{text}");
        assert_eq!(e.kind, ErrorKind::DoesNotFit(problems));
    }

    #[test]
    fn byte_offsets_become_character_columns() {
        let t = "ab\néé x\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 3), (2, 1));
        assert_eq!(line_col(t, 8), (2, 4)); // 'x' after two 2-byte chars and a space
        assert_eq!(line_col(t, 4), (2, 1)); // inside the first 'é'
        assert_eq!(line_col(t, 999), (3, 1));
    }
}
