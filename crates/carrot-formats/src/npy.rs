//! NumPy `.npy` arrays: the array type, its header, its bytes, and the
//! reader (versions 1 to 3), with the `.npy` Q-table (an S x A float64
//! array, C order, little-endian, that `numpy.load` reads directly; it
//! carries no names: read back, states and actions are numbered).

use std::path::Path;

use carrot_core::QTable;

use crate::atomic::write_atomic;
use crate::error::{quoted, ErrorKind, FormatError};

/// An array for an `.npy` file or an `.npz` member: a shape and data in C order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyArray {
    /// float64 (`<f8`).
    F64 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<f64>,
    },
    /// int64 (`<i8`).
    I64 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<i64>,
    },
    /// uint32 (`<u4`).
    U32 {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<u32>,
    },
    /// bool (`|b1`).
    Bool {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<bool>,
    },
}

impl NpyArray {
    /// NumPy's type string (`<f8`, `<i8`, `<u4`, `|b1`).
    pub fn descr(&self) -> &'static str {
        match self {
            NpyArray::F64 { .. } => "<f8",
            NpyArray::I64 { .. } => "<i8",
            NpyArray::U32 { .. } => "<u4",
            NpyArray::Bool { .. } => "|b1",
        }
    }
    /// The shape.
    pub fn shape(&self) -> &[usize] {
        match self {
            NpyArray::F64 { shape, .. }
            | NpyArray::I64 { shape, .. }
            | NpyArray::U32 { shape, .. }
            | NpyArray::Bool { shape, .. } => shape,
        }
    }
    /// The values, little-endian, as an `.npy` file holds them, in chunks.
    pub(crate) fn put(&self, emit: &mut dyn FnMut(&[u8])) {
        match self {
            NpyArray::F64 { data, .. } => emit_values(emit, data.iter().copied(), f64::to_le_bytes),
            NpyArray::I64 { data, .. } => emit_values(emit, data.iter().copied(), i64::to_le_bytes),
            NpyArray::U32 { data, .. } => emit_values(emit, data.iter().copied(), u32::to_le_bytes),
            NpyArray::Bool { data, .. } => emit_values(emit, data.iter().map(|&b| b as u8), |b| [b]),
        }
    }
    pub(crate) fn len(&self) -> usize {
        match self {
            NpyArray::F64 { data, .. } => data.len(),
            NpyArray::I64 { data, .. } => data.len(),
            NpyArray::U32 { data, .. } => data.len(),
            NpyArray::Bool { data, .. } => data.len(),
        }
    }
}

/// Hand `values`, little-endian, to `emit` in chunks of about 64 KiB.
pub fn emit_values<T, const N: usize>(
    emit: &mut dyn FnMut(&[u8]),
    values: impl Iterator<Item = T>,
    to_le: impl Fn(T) -> [u8; N],
) {
    const CHUNK: usize = 1 << 16;
    let mut chunk = Vec::with_capacity(CHUNK);
    for v in values {
        chunk.extend_from_slice(&to_le(v));
        if chunk.len() + N > CHUNK {
            emit(&chunk);
            chunk.clear();
        }
    }
    if !chunk.is_empty() {
        emit(&chunk);
    }
}

/// The NPY v1.0 header (magic, version, length, dict padded with spaces and
/// a newline so that the data starts at a multiple of 64 bytes).
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims = match shape {
        [n] => format!("({n},)"),
        s => format!("({})", s.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {dims}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Why an array or an archive cannot be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ArrayError {
    /// The product of the shape's dimensions overflows.
    #[error("the array's shape overflows")]
    ShapeOverflow,
    /// The shape does not hold as many values as the array has.
    #[error("an array of shape {shape:?} needs {want} values, found {found}")]
    WrongLength {
        /// The shape.
        shape: Vec<usize>,
        /// The values it holds.
        want: usize,
        /// The values given.
        found: usize,
    },
    /// The header would be past NPY v1.0's 64 KiB.
    #[error("the array has too many dimensions for an NPY v1.0 header")]
    HeaderTooLong,
    /// An archive member past the zip format's 4 GiB.
    #[error("member {0:?} is larger than 4 GiB")]
    MemberTooLarge(String),
    /// An archive past the zip format's 4 GiB.
    #[error("the archive is larger than 4 GiB")]
    ArchiveTooLarge,
    /// More members than the zip format's 65535.
    #[error("too many members")]
    TooManyMembers,
    /// A member name past the zip format's 64 KiB.
    #[error("member name {0:?} is too long")]
    NameTooLong(String),
}

/// The bytes of an `.npy` file holding `arr`.
pub fn npy_bytes(arr: &NpyArray) -> Result<Vec<u8>, ArrayError> {
    let shape = arr.shape();
    let want = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or(ArrayError::ShapeOverflow)?;
    if want != arr.len() {
        return Err(ArrayError::WrongLength { shape: shape.to_vec(), want, found: arr.len() });
    }
    let header = npy_header(arr.descr(), shape);
    if header.len() > 65535 + 10 {
        return Err(ArrayError::HeaderTooLong);
    }
    let mut out = header;
    arr.put(&mut |chunk| out.extend_from_slice(chunk));
    Ok(out)
}

/// Writes an `.npy` file of float64.
pub fn write_npy_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<(), FormatError> {
    let arr = NpyArray::F64 { shape: shape.to_vec(), data: data.to_vec() };
    write_atomic(
        path,
        &npy_bytes(&arr).map_err(|m| FormatError::unsupported(&path.display().to_string(), m.to_string()))?,
    )
}

/// Writes an `.npy` file of uint32.
pub fn write_npy_u32(path: &Path, shape: &[usize], data: &[u32]) -> Result<(), FormatError> {
    let arr = NpyArray::U32 { shape: shape.to_vec(), data: data.to_vec() };
    write_atomic(
        path,
        &npy_bytes(&arr).map_err(|m| FormatError::unsupported(&path.display().to_string(), m.to_string()))?,
    )
}

/// Parses an `.npy` file (versions 1 to 3, little-endian or single-byte
/// types, C or Fortran order; Fortran order is transposed to C order).
pub fn parse_npy(bytes: &[u8], file: &str) -> Result<NpyArray, FormatError> {
    let bad = |m: String| FormatError::whole_file(ErrorKind::Syntax, file, m);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("expected an .npy file (starting with \\x93NUMPY), found other bytes".into()));
    }
    let (hlen, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(bad(format!("expected NPY version 1, 2 or 3, found {v}"))),
    };
    let end = start
        .checked_add(hlen)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| bad("the NPY header is cut short".into()))?;
    let header = std::str::from_utf8(&bytes[start..end]).map_err(|_| bad("the NPY header is not text".into()))?;
    let field = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))? + key.len() + 2;
        let rest = header[i..].trim_start().strip_prefix(':')?.trim_start();
        Some(rest)
    };
    let descr = field("descr")
        .and_then(|r| r.strip_prefix('\''))
        .and_then(|r| r.split('\'').next())
        .ok_or_else(|| bad(format!("expected 'descr' in the NPY header, found {}", quoted(header.trim()))))?;
    let fortran = match field("fortran_order") {
        Some(r) if r.starts_with("True") => true,
        Some(r) if r.starts_with("False") => false,
        _ => return Err(bad(format!("expected 'fortran_order' in the NPY header, found {}", quoted(header.trim())))),
    };
    let shape_text = field("shape")
        .and_then(|r| r.strip_prefix('('))
        .and_then(|r| r.split(')').next())
        .ok_or_else(|| bad(format!("expected 'shape' in the NPY header, found {}", quoted(header.trim()))))?;
    let mut shape = Vec::new();
    for d in shape_text.split(',').map(str::trim).filter(|d| !d.is_empty()) {
        shape.push(
            d.parse::<usize>()
                .map_err(|_| bad(format!("expected a dimension in the NPY shape, found {}", quoted(d))))?,
        );
    }
    let n =
        shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| bad("the NPY shape overflows".into()))?;
    let data = &bytes[end..];
    let size = match descr {
        "<f8" | "<i8" => 8,
        "<f4" | "<u4" | "<i4" => 4,
        "|b1" | "|u1" => 1,
        other => {
            return Err(bad(format!(
                "expected a dtype of <f8, <f4, <i8, <i4, <u4, |b1 or |u1, found {}",
                quoted(other)
            )))
        }
    };
    if n.checked_mul(size) != Some(data.len()) {
        return Err(bad(format!(
            "expected {} bytes of data for shape {shape:?}, found {}",
            n.saturating_mul(size),
            data.len()
        )));
    }
    let order = |i: usize| -> usize {
        if !fortran || shape.len() < 2 {
            return i;
        }
        // C index i -> Fortran offset
        let mut rem = i;
        let mut idx = vec![0; shape.len()];
        for k in (0..shape.len()).rev() {
            idx[k] = rem % shape[k];
            rem /= shape[k];
        }
        let mut off = 0;
        for k in (0..shape.len()).rev() {
            off = off * shape[k] + idx[k];
        }
        off
    };
    let chunk = |i: usize| &data[order(i) * size..order(i) * size + size];
    let arr = match descr {
        "<f8" => NpyArray::F64 {
            data: (0..n).map(|i| f64::from_le_bytes(chunk(i).try_into().unwrap_or([0; 8]))).collect(),
            shape,
        },
        "<f4" => NpyArray::F64 {
            data: (0..n).map(|i| f32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4])) as f64).collect(),
            shape,
        },
        "<i8" => NpyArray::I64 {
            data: (0..n).map(|i| i64::from_le_bytes(chunk(i).try_into().unwrap_or([0; 8]))).collect(),
            shape,
        },
        "<i4" => NpyArray::I64 {
            data: (0..n).map(|i| i32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4])) as i64).collect(),
            shape,
        },
        "<u4" => NpyArray::U32 {
            data: (0..n).map(|i| u32::from_le_bytes(chunk(i).try_into().unwrap_or([0; 4]))).collect(),
            shape,
        },
        "|b1" => NpyArray::Bool { data: (0..n).map(|i| chunk(i)[0] != 0).collect(), shape },
        _ => NpyArray::U32 { data: (0..n).map(|i| chunk(i)[0] as u32).collect(), shape },
    };
    Ok(arr)
}

/// Parses an `.npy` file holding an S x A array of float64 (or float32) as a
/// Q-table with numbered states and actions.
pub fn parse_qtable_npy(bytes: &[u8], file: &str) -> Result<QTable, FormatError> {
    let arr = parse_npy(bytes, file)?;
    let (shape, data) = match arr {
        NpyArray::F64 { shape, data } => (shape, data),
        other => {
            return Err(FormatError::whole_file(
                ErrorKind::Invalid,
                file,
                format!("expected an array of float64, found {}", other.descr()),
            ))
        }
    };
    let table = |rows: usize, cols: usize, data: Vec<f64>| {
        QTable::from_values(rows, cols, data, Vec::new(), Vec::new()).map_err(|e| FormatError::table(file, e))
    };
    match shape[..] {
        [rows, cols] => table(rows, cols, data),
        // A time-aware table: q[t, s, a], state s after t steps.
        [steps, states, cols] => {
            let horizon = u32::try_from(steps).ok().filter(|&h| h > 0).ok_or_else(|| {
                FormatError::whole_file(
                    ErrorKind::Invalid,
                    file,
                    format!("expected a time-aware table of 1 to {} steps, found shape {shape:?}", u32::MAX),
                )
            })?;
            table(steps * states, cols, data)?.with_horizon(horizon).map_err(|e| FormatError::table(file, e))
        }
        _ => Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!(
                "expected a 2-dimensional array (states x actions) or a 3-dimensional one (steps x states x actions), found shape {shape:?}"
            ),
        )),
    }
}

/// The array of a Q-table: `S x A`, or `H x S x A` for a time-aware one (`q[t, s, a]`).
pub fn qtable_array(q: &QTable) -> NpyArray {
    let shape = match q.horizon() {
        Some(h) => vec![h as usize, q.states(), q.actions()],
        None => vec![q.rows(), q.actions()],
    };
    NpyArray::F64 { shape, data: q.values().to_vec() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_bytes_are_exact() {
        let h = npy_header("<f8", &[9, 4]);
        let mut want = b"\x93NUMPY\x01\x00\x76\x00{'descr': '<f8', 'fortran_order': False, 'shape': (9, 4), }".to_vec();
        want.resize(127, b' ');
        want.push(b'\n');
        assert_eq!(h, want);
        assert_eq!(h.len() % 64, 0);
        assert!(npy_header("<u4", &[5]).windows(4).any(|w| w == b"(5,)"));
    }
}
