//! pomdp-solve's `.alpha` format: a value function as α-vectors.
//!
//! ```text
//! 0
//! -81.59 3.01
//!
//! 1
//! 3.01 -81.59
//! ```
//!
//! Each vector is its action's 0-based index, then the vector's `S`
//! values; blank lines separate vectors (any whitespace does, as
//! pomdp-solve reads it). carrot writes every value with the shortest
//! decimal that reads back to the same `f64`, so a written file reads back
//! bit for bit. A file is read for a model: every vector must have the
//! model's number of states and an action it has; a file past
//! [`MAX_ALPHA_BYTES`] is refused before it is read.

use std::fmt::Write as _;
use std::io::Read as _;
use std::path::Path;

use crate::atomic::write_atomic;
use crate::error::{ErrorKind, FormatError};

/// Largest `.alpha` file carrot reads (1 GiB).
pub const MAX_ALPHA_BYTES: u64 = 1 << 30;

/// A set of α-vectors as a file holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaVectors {
    /// Entries per vector.
    pub states: usize,
    /// The action of each vector.
    pub actions: Vec<u32>,
    /// The vectors, flat (`actions.len() x states`).
    pub values: Vec<f64>,
}

/// The text of `v` in the `.alpha` format.
pub fn to_string(v: &AlphaVectors) -> String {
    let mut out = String::with_capacity(v.values.len() * 20 + v.actions.len() * 8);
    for (i, a) in v.actions.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let _ = writeln!(out, "{a}");
        let row = &v.values[i * v.states..(i + 1) * v.states];
        for (k, x) in row.iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{x:?}");
        }
        out.push('\n');
    }
    out
}

/// Write `v` to `path`, whole or not at all.
pub fn write_alpha(path: &Path, v: &AlphaVectors) -> Result<(), FormatError> {
    write_atomic(path, to_string(v).as_bytes())
}

/// Read the vectors of `text` for a model of `states` states and `actions` actions.
pub fn parse(text: &str, file: &str, states: usize, actions: usize) -> Result<AlphaVectors, FormatError> {
    let mut out = AlphaVectors { states, actions: Vec::new(), values: Vec::new() };
    let mut line_no;
    let mut words = text.lines().enumerate().flat_map(|(i, line)| {
        let base = line.as_ptr() as usize;
        line.split_whitespace().map(move |w| (i + 1, w.as_ptr() as usize - base + 1, w))
    });
    while let Some((line, col, word)) = words.next() {
        line_no = line;
        let a: u32 = word
            .parse()
            .map_err(|_| FormatError::expected(file, line, col, "an action number", &format!("\"{word}\"")))?;
        if a as usize >= actions {
            return Err(FormatError::invalid(
                file,
                line,
                col,
                format!("action {a} does not exist: the model has {actions} actions (0..{actions})"),
            ));
        }
        out.actions.push(a);
        for k in 0..states {
            let Some((line, col, word)) = words.next() else {
                return Err(FormatError::syntax(
                    file,
                    line_no,
                    1,
                    format!(
                        "vector {} has {k} values, expected {states} (one per state of the model)",
                        out.actions.len()
                    ),
                ));
            };
            line_no = line;
            match word.parse::<f64>() {
                Ok(x) if x.is_finite() => out.values.push(x),
                _ => return Err(FormatError::expected(file, line, col, "a finite number", &format!("\"{word}\""))),
            }
        }
    }
    if out.actions.is_empty() {
        return Err(FormatError::whole_file(ErrorKind::Invalid, file, "the file holds no α-vector"));
    }
    Ok(out)
}

/// Read an `.alpha` file for a model of `states` states and `actions` actions.
pub fn read_alpha(path: &Path, states: usize, actions: usize) -> Result<AlphaVectors, FormatError> {
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| FormatError::io(&name, &e))?;
    let mut bytes = Vec::new();
    f.take(MAX_ALPHA_BYTES + 1).read_to_end(&mut bytes).map_err(|e| FormatError::io(&name, &e))?;
    if bytes.len() as u64 > MAX_ALPHA_BYTES {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            &name,
            format!("the file is larger than the {MAX_ALPHA_BYTES} bytes an .alpha file may have (MAX_ALPHA_BYTES)"),
        ));
    }
    let text = crate::text::text_of(&bytes, &name)?;
    parse(text, &name, states, actions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_vectors_read_back_bit_for_bit() {
        let v = AlphaVectors { states: 2, actions: vec![0, 2], values: vec![-81.59748, 0.1 + 0.2, 1e-300, -0.0] };
        let text = to_string(&v);
        assert_eq!(text, "0\n-81.59748 0.30000000000000004\n\n2\n1e-300 -0.0\n");
        assert_eq!(parse(&text, "t.alpha", 2, 3).unwrap(), v);
    }

    #[test]
    fn pomdp_solves_layout_reads() {
        let text = "0\n-81.5975 3.01448 \n\n1\n 3.01448 -81.5975\n";
        let v = parse(text, "t.alpha", 2, 3).unwrap();
        assert_eq!(v.actions, vec![0, 1]);
        assert_eq!(v.values, vec![-81.5975, 3.01448, 3.01448, -81.5975]);
    }

    #[test]
    fn bad_files_are_located_errors() {
        let e = parse("0\n1.0\n", "t.alpha", 2, 3).unwrap_err();
        assert!(e.to_string().contains("vector 1 has 1 values, expected 2"), "{e}");
        let e = parse("5\n1 2\n", "t.alpha", 2, 3).unwrap_err();
        assert!(e.to_string().starts_with("t.alpha:1:1:"), "{e}");
        let e = parse("0\n1 nan\n", "t.alpha", 2, 3).unwrap_err();
        assert!(e.to_string().starts_with("t.alpha:2:3:"), "{e}");
        assert!(parse("  \n", "t.alpha", 2, 3).is_err());
    }
}
