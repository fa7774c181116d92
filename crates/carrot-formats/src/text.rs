//! Text helpers every reader shares: a file's bytes as text, a file's stem,
//! a list of extensions.

use std::path::Path;

use crate::error::FormatError;
use crate::limits::Cap;

/// The UTF-8 byte-order mark some editors put at the start of a file.
const BOM: char = '\u{feff}';

/// `bytes` as text without a leading byte-order mark; bytes that are not
/// UTF-8 are an error at the `file:line:column` of the first one.
pub(crate) fn text_of<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, FormatError> {
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(t.strip_prefix(BOM).unwrap_or(t)),
        Err(e) => {
            let valid = std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or("");
            let (line, col) = crate::error::line_col(valid, usize::MAX);
            Err(FormatError::expected(file, line, col, "UTF-8 text", "a byte that is not UTF-8"))
        }
    }
}

/// Reads a text file for any parser of this crate, at most `limit` bytes
/// of it ([`crate::read::read_capped`], `cap` naming the limit): the text
/// without a leading UTF-8 byte-order mark, and the file's name for errors.
/// Bytes that are not UTF-8 are an error at the `file:line:column` of the
/// first one.
pub(crate) fn read_text(path: &Path, cap: &Cap, limit: usize) -> Result<(String, String), FormatError> {
    let name = path.display().to_string();
    let mut bytes = crate::read::read_capped(path, cap, limit)?;
    text_of(&bytes, &name)?;
    if bytes.starts_with(BOM_BYTES) {
        bytes.drain(..BOM_BYTES.len());
    }
    // text_of checked the bytes
    let text = String::from_utf8(bytes).map_err(|e| FormatError::io(&name, &std::io::Error::other(e)))?;
    Ok((text, name))
}

/// [`BOM`] as UTF-8 bytes.
const BOM_BYTES: &[u8] = "\u{feff}".as_bytes();

/// The stem of a file name (`personality` for `examples/personality.course`).
pub(crate) fn stem(file: &str) -> String {
    Path::new(file).file_stem().map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned())
}

/// `.a, .b or .c` for a list of extensions.
pub(crate) fn extension_list(exts: &[&str]) -> String {
    let dotted: Vec<String> = exts.iter().map(|e| format!(".{e}")).collect();
    match dotted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => dotted.join(""),
    }
}
