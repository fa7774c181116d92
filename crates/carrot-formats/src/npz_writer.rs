//! `.npz` archives written as they go: a zip of `<name>.npy` members,
//! stored uncompressed, as `numpy.savez` writes them.

use std::path::Path;

use crate::atomic::write_atomic;
use crate::error::FormatError;
use crate::npy::{npy_header, ArrayError, NpyArray};

/// CRC-32 (IEEE, as zip uses), fed in pieces.
struct Crc32(u32);

impl Crc32 {
    fn new() -> Crc32 {
        Crc32(!0)
    }
    fn update(&mut self, bytes: &[u8]) {
        static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| {
            let mut t = [0u32; 256];
            for (i, e) in t.iter_mut().enumerate() {
                let mut c = i as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                }
                *e = c;
            }
            t
        });
        let mut c = self.0;
        for &b in bytes {
            c = table[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
        }
        self.0 = c;
    }
    fn finish(&self) -> u32 {
        !self.0
    }
}

#[cfg(test)]
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = Crc32::new();
    c.update(bytes);
    c.finish()
}

/// Why an archive could not be written: its shape, or the writer.
#[derive(Debug, thiserror::Error)]
pub enum NpzError {
    /// An array or the archive breaks a limit of the formats.
    #[error(transparent)]
    Array(#[from] ArrayError),
    /// The writer failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// An `.npz` archive written as it goes: a zip of `<name>.npy` members,
/// stored uncompressed, as `numpy.savez` writes. A member's bytes are made
/// twice, in chunks, by the `fill` it is given: once for its CRC and size,
/// which the local header needs first, and once to be written. Nothing the
/// size of an array is held.
pub struct NpzWriter<W: std::io::Write> {
    out: W,
    written: usize,
    central: Vec<u8>,
    count: usize,
}

/// 1980-01-01, so archives are byte-identical across runs.
const DOS_DATE: u16 = (1 << 5) | 1;

impl<W: std::io::Write> NpzWriter<W> {
    /// An empty archive written to `out`.
    pub fn new(out: W) -> NpzWriter<W> {
        NpzWriter { out, written: 0, central: Vec::new(), count: 0 }
    }

    fn put(&mut self, bytes: &[u8]) -> Result<(), NpzError> {
        self.out.write_all(bytes)?;
        self.written += bytes.len();
        Ok(())
    }

    /// Append the member `name.npy`: an array of type `descr` (`<f8`,
    /// `<i8`, `<u4`, `|b1`), shape `shape` and `len` values, whose
    /// little-endian bytes `fill` hands, chunk by chunk, to the function it
    /// is given (twice: see the type's documentation).
    pub fn member(
        &mut self,
        name: &str,
        descr: &str,
        shape: &[usize],
        len: usize,
        fill: impl Fn(&mut dyn FnMut(&[u8])),
    ) -> Result<(), NpzError> {
        let want = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or(ArrayError::ShapeOverflow)?;
        if want != len {
            return Err(ArrayError::WrongLength { shape: shape.to_vec(), want, found: len }.into());
        }
        let header = npy_header(descr, shape);
        if header.len() > 65535 + 10 {
            return Err(ArrayError::HeaderTooLong.into());
        }
        let fname = format!("{name}.npy");
        let nlen = u16::try_from(fname.len()).map_err(|_| ArrayError::NameTooLong(name.to_string()))?;
        let offset = u32::try_from(self.written).map_err(|_| ArrayError::ArchiveTooLarge)?;
        // The first pass: the CRC and the size of the member's data.
        let mut crc = Crc32::new();
        crc.update(&header);
        let mut size = header.len();
        fill(&mut |chunk| {
            crc.update(chunk);
            size += chunk.len();
        });
        let size = u32::try_from(size).map_err(|_| ArrayError::MemberTooLarge(name.to_string()))?;
        let mut fields = Vec::with_capacity(26);
        common_fields(&mut fields, crc.finish(), size, nlen);
        self.put(&0x0403_4b50u32.to_le_bytes())?;
        self.put(&fields)?;
        self.put(fname.as_bytes())?;
        self.put(&header)?;
        // The second pass: the data itself.
        let mut failed = None;
        let mut written = 0usize;
        let out = &mut self.out;
        fill(&mut |chunk| {
            if failed.is_none() {
                match out.write_all(chunk) {
                    Ok(()) => written += chunk.len(),
                    Err(e) => failed = Some(e),
                }
            }
        });
        if let Some(e) = failed {
            return Err(e.into());
        }
        self.written += written;
        self.central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        self.central.extend_from_slice(&20u16.to_le_bytes()); // version made by
        self.central.extend_from_slice(&fields);
        self.central.extend_from_slice(&0u16.to_le_bytes()); // comment
        self.central.extend_from_slice(&0u16.to_le_bytes()); // disk
        self.central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        self.central.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        self.central.extend_from_slice(&offset.to_le_bytes());
        self.central.extend_from_slice(fname.as_bytes());
        self.count += 1;
        Ok(())
    }

    /// Append `arr` as the member `name.npy`.
    pub fn array(&mut self, name: &str, arr: &NpyArray) -> Result<(), NpzError> {
        self.member(name, arr.descr(), arr.shape(), arr.len(), |emit| arr.put(emit))
    }

    /// Write the central directory; the writer is handed back.
    pub fn finish(mut self) -> Result<W, NpzError> {
        let count = u16::try_from(self.count).map_err(|_| ArrayError::TooManyMembers)?;
        let cd_offset = u32::try_from(self.written).map_err(|_| ArrayError::ArchiveTooLarge)?;
        let central = std::mem::take(&mut self.central);
        let mut end = Vec::with_capacity(22);
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        end.extend_from_slice(&count.to_le_bytes());
        end.extend_from_slice(&count.to_le_bytes());
        end.extend_from_slice(&(central.len() as u32).to_le_bytes());
        end.extend_from_slice(&cd_offset.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        self.put(&central)?;
        self.put(&end)?;
        Ok(self.out)
    }
}

/// The fields a zip member's local header and its central directory entry share.
fn common_fields(v: &mut Vec<u8>, crc: u32, size: u32, nlen: u16) {
    v.extend_from_slice(&20u16.to_le_bytes()); // version needed
    v.extend_from_slice(&0u16.to_le_bytes()); // flags
    v.extend_from_slice(&0u16.to_le_bytes()); // stored
    v.extend_from_slice(&0u16.to_le_bytes()); // time
    v.extend_from_slice(&DOS_DATE.to_le_bytes());
    v.extend_from_slice(&crc.to_le_bytes());
    v.extend_from_slice(&size.to_le_bytes());
    v.extend_from_slice(&size.to_le_bytes());
    v.extend_from_slice(&nlen.to_le_bytes());
    v.extend_from_slice(&0u16.to_le_bytes()); // extra
}

/// The bytes of an `.npz` archive of named arrays ([`NpzWriter`]).
pub fn npz_bytes(members: &[(&str, NpyArray)]) -> Result<Vec<u8>, NpzError> {
    let mut npz = NpzWriter::new(Vec::new());
    for (name, arr) in members {
        npz.array(name, arr)?;
    }
    npz.finish()
}

/// Writes an `.npz` archive of named arrays (`numpy.load(path)[name]`).
pub fn write_npz(path: &Path, members: &[(&str, NpyArray)]) -> Result<(), FormatError> {
    write_atomic(
        path,
        &npz_bytes(members).map_err(|m| FormatError::unsupported(&path.display().to_string(), m.to_string()))?,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::npy::parse_npy;

    #[test]
    fn npz_is_a_stored_zip_with_valid_crcs() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        let z = npz_bytes(&[
            ("q", NpyArray::F64 { shape: vec![1, 2], data: vec![1.5, -2.0] }),
            ("counts", NpyArray::U32 { shape: vec![2], data: vec![3, 4] }),
        ])
        .unwrap();
        assert_eq!(&z[..4], b"PK\x03\x04");
        assert_eq!(&z[z.len() - 22..z.len() - 18], b"PK\x05\x06");
        assert_eq!(u16::from_le_bytes([z[z.len() - 12], z[z.len() - 11]]), 2);
        // the first member's data parses back
        let name_len = u16::from_le_bytes([z[26], z[27]]) as usize;
        let size = u32::from_le_bytes([z[18], z[19], z[20], z[21]]) as usize;
        let data = &z[30 + name_len..30 + name_len + size];
        assert_eq!(parse_npy(data, "q.npy").unwrap(), NpyArray::F64 { shape: vec![1, 2], data: vec![1.5, -2.0] });
    }
}
