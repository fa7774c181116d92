//! Models as NumPy `.npz` archives: the arrays `carrot generate` writes,
//! read back by carrot and by `numpy.load`.
//!
//! With S states, A actions and T transitions (outcomes), the archive holds:
//!
//! | member | dtype | shape | meaning |
//! |---|---|---|---|
//! | `offsets` | int64 | (S*A+1,) | the outcomes of pair (s, a) are k in `offsets[s*A+a] .. offsets[s*A+a+1]` |
//! | `next` | uint32 | (T,) | next state of outcome k |
//! | `prob` | float64 | (T,) | probability of outcome k |
//! | `terminates` | bool | (T,) | whether outcome k ends the episode |
//! | `reward` | float64 | (S, A) | expected reward of (s, a) |
//! | `terminal` | bool | (S,) | terminal states (no action taken, value 0) |
//! | `start` | float64 | (S,) | start distribution |
//! | `discount` | float64 | () | the model's discount |
//!
//! In scipy: `P = scipy.sparse.csr_matrix((z['prob'], z['next'],
//! z['offsets']), shape=(S*A, S))`; pymdptoolbox's `P[a]` is `P[a::A]` and
//! its `R` is `z['reward']`.
//!
//! What the format carries: the transition structure, terminal states, the
//! start distribution, the discount and the *expected* reward of each pair.
//! Names, percepts, per-outcome rewards, output texts, reset states and the
//! time limit are not written; read back, states and actions are numbered and
//! every outcome of a pair pays the pair's expected reward (so planners give
//! the same values). An outcome that enters a terminal state terminates; one
//! may also terminate on its own (Taxi's drop-off), as `terminates` says; an
//! archive whose outcome enters a terminal state without terminating is
//! refused.
//!
//! Members are stored uncompressed, as `numpy.savez` writes them (not
//! `numpy.savez_compressed`, which the reader refuses with a clear error).
//! Only the eight members above are decoded; duplicate names and members
//! that overlap are refused ([`zip_members`]), so what is decoded is
//! bounded by the file's size (an "overlap bomb" is an error).
//! Reading costs about the file's size again (the arrays), plus the model;
//! writing costs a chunk of 64 KiB beside the model (each member is made
//! twice: once for its CRC, once to be written).

use carrot_core::Mdp;

use crate::error::{ErrorKind, FormatError};
use crate::qtable_io::{emit_values, parse_npy, NpyArray, NpzError, NpzWriter};

/// Write a model's archive to `out`, straight from the model's arrays, in
/// chunks: writing costs no more than a chunk beside the model. `file`
/// names it in errors.
pub fn write(m: &Mdp, out: &mut dyn std::io::Write, file: &str) -> Result<(), FormatError> {
    write_members(m, out).map_err(|e| match e {
        NpzError::Io(e) => FormatError::io(file, &e),
        NpzError::Array(e) => FormatError::unsupported(file, e.to_string()),
    })
}

fn write_members(m: &Mdp, out: &mut dyn std::io::Write) -> Result<(), NpzError> {
    let (ns, na, nt) = (m.num_states(), m.num_actions(), m.num_transitions());
    let pairs = ns * na;
    let mut npz = NpzWriter::new(out);
    npz.member("offsets", "<i8", &[pairs + 1], m.offsets().len(), |emit| {
        emit_values(emit, m.offsets().iter().map(|&o| o as i64), i64::to_le_bytes)
    })?;
    npz.member("next", "<u4", &[nt], nt, |emit| {
        emit_values(emit, m.raw_next().iter().map(|&w| w & Mdp::NEXT_MASK), u32::to_le_bytes)
    })?;
    npz.member("prob", "<f8", &[nt], nt, |emit| {
        emit_values(emit, m.probabilities().iter().copied(), f64::to_le_bytes)
    })?;
    npz.member("terminates", "|b1", &[nt], nt, |emit| {
        emit_values(emit, (0..nt).map(|k| m.terminates(k) as u8), |b| [b])
    })?;
    npz.member("reward", "<f8", &[ns, na], pairs, |emit| {
        emit_values(emit, m.expected_rewards().iter().copied(), f64::to_le_bytes)
    })?;
    npz.member("terminal", "|b1", &[ns], ns, |emit| {
        emit_values(emit, m.terminal_states().iter().map(|&t| t as u8), |b| [b])
    })?;
    let start = m.start_dense();
    npz.member("start", "<f8", &[ns], ns, |emit| emit_values(emit, start.iter().copied(), f64::to_le_bytes))?;
    npz.member("discount", "<f8", &[], 1, |emit| emit(&m.discount().to_le_bytes()))?;
    npz.finish()?;
    Ok(())
}

/// Whether `bytes` start like a zip archive.
pub fn sniff(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06")
}

fn le16(b: &[u8], at: usize) -> Option<usize> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?) as usize)
}

fn le32(b: &[u8], at: usize) -> Option<usize> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?) as usize)
}

/// The members of a stored (uncompressed) zip archive: `(name, data)`, each a
/// slice of `bytes` (nothing is copied), read from the central directory.
/// Two members with one name, or two members whose bytes (local header and
/// data) overlap, are refused: every byte of the file belongs to at most one
/// member, so what the members hold together is at most the file's size,
/// whatever the central directory says (an "overlap bomb" of 65,535 entries
/// pointing at one member is an error, not 65,535 decodings of it).
pub fn zip_members<'a>(bytes: &'a [u8], file: &str) -> Result<Vec<(String, &'a [u8])>, FormatError> {
    let bad =
        |m: &str| FormatError::whole_file(ErrorKind::Syntax, file, format!("expected an .npz (zip) archive: {m}"));
    // The end-of-central-directory record: 22 bytes, then a comment of at most 65535.
    let lowest = bytes.len().saturating_sub(22 + 65535);
    let eocd = (lowest..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| bytes[i..].starts_with(b"PK\x05\x06"))
        .ok_or_else(|| bad("no end of central directory"))?;
    let count = le16(bytes, eocd + 10).ok_or_else(|| bad("cut short"))?;
    let mut at = le32(bytes, eocd + 16).ok_or_else(|| bad("cut short"))?;
    let mut out = Vec::with_capacity(count.min(64));
    // (first byte, one past the last, index in `out`) of each member's local header and data
    let mut spans: Vec<(usize, usize, usize)> = Vec::with_capacity(count.min(64));
    for _ in 0..count {
        if !bytes.get(at..).is_some_and(|b| b.starts_with(b"PK\x01\x02")) {
            return Err(bad("a central directory entry is missing"));
        }
        let field = |off: usize, wide: bool| if wide { le32(bytes, at + off) } else { le16(bytes, at + off) };
        let (method, size, usize_) = (field(10, false), field(20, true), field(24, true));
        let (nlen, xlen, clen, local) = (field(28, false), field(30, false), field(32, false), field(42, true));
        let (Some(method), Some(size), Some(usize_), Some(nlen), Some(xlen), Some(clen), Some(local)) =
            (method, size, usize_, nlen, xlen, clen, local)
        else {
            return Err(bad("cut short"));
        };
        let name = bytes.get(at + 46..at + 46 + nlen).ok_or_else(|| bad("cut short"))?;
        let name = String::from_utf8_lossy(name).into_owned();
        if method != 0 || size != usize_ {
            return Err(FormatError::unsupported(
                file,
                format!(
                    "member {name:?} is compressed (numpy.savez_compressed); expected stored members, as numpy.savez \
                     and carrot write them"
                ),
            ));
        }
        let lnlen = le16(bytes, local + 26).ok_or_else(|| bad("cut short"))?;
        let lxlen = le16(bytes, local + 28).ok_or_else(|| bad("cut short"))?;
        if !bytes.get(local..).is_some_and(|b| b.starts_with(b"PK\x03\x04")) {
            return Err(bad("a local header is missing"));
        }
        let start = local + 30 + lnlen + lxlen;
        let data = start.checked_add(size).and_then(|end| bytes.get(start..end)).ok_or_else(|| bad("cut short"))?;
        spans.push((local, start + size, out.len()));
        out.push((name, data));
        at += 46 + nlen + xlen + clen;
    }
    let mut names: Vec<&str> = out.iter().map(|(n, _)| n.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(bad(&format!("two members are named {:?}", w[0])));
    }
    spans.sort_unstable();
    for w in spans.windows(2) {
        let ((_, end, a), (next, _, b)) = (w[0], w[1]);
        if next < end {
            return Err(bad(&format!("members {:?} and {:?} overlap", out[a].0, out[b].0)));
        }
    }
    Ok(out)
}

/// The members of a model archive, without `.npy`.
const MEMBERS: [&str; 8] = ["offsets", "next", "prob", "terminates", "reward", "terminal", "start", "discount"];

/// Reads a model archive (see the module documentation).
pub fn parse(bytes: &[u8], file: &str) -> Result<Mdp, FormatError> {
    let invalid = |m: String| FormatError::whole_file(ErrorKind::Invalid, file, m);
    let mut arrays: Vec<(String, NpyArray)> = Vec::new();
    // only the members a model holds are decoded; others are ignored
    for (name, data) in zip_members(bytes, file)? {
        let key = name.trim_end_matches(".npy");
        if !MEMBERS.contains(&key) {
            continue;
        }
        if arrays.iter().any(|(n, _)| n == key) {
            return Err(invalid(format!("member `{key}` is given twice (as {key} and {key}.npy)")));
        }
        let member = format!("{file}[{name}]");
        arrays.push((key.to_string(), parse_npy(data, &member)?));
    }
    let mut take = |key: &str| -> Result<NpyArray, FormatError> {
        let i = arrays.iter().position(|(n, _)| n == key).ok_or_else(|| {
            invalid(format!(
                "expected a member `{key}` (a model archive holds offsets, next, prob, terminates, reward, \
                 terminal, start and discount)"
            ))
        })?;
        Ok(arrays.swap_remove(i).1)
    };
    let wrong = |key: &str, want: &str, a: &NpyArray| {
        invalid(format!("member `{key}`: expected {want}, found {} of shape {:?}", a.descr(), a.shape()))
    };
    let (ns, na, reward) = match take("reward")? {
        NpyArray::F64 { shape, data } if shape.len() == 2 => (shape[0], shape[1], data),
        a => return Err(wrong("reward", "float64 of shape (S, A)", &a)),
    };
    let offsets = match take("offsets")? {
        NpyArray::I64 { data, .. } => data
            .into_iter()
            .map(|o| {
                u64::try_from(o).map_err(|_| invalid(format!("member `offsets`: expected offsets >= 0, found {o}")))
            })
            .collect::<Result<Vec<u64>, _>>()?,
        a => return Err(wrong("offsets", "int64", &a)),
    };
    let next = match take("next")? {
        NpyArray::U32 { data, .. } => data,
        a => return Err(wrong("next", "uint32", &a)),
    };
    let prob = match take("prob")? {
        NpyArray::F64 { data, .. } => data,
        a => return Err(wrong("prob", "float64", &a)),
    };
    let terminates = match take("terminates")? {
        NpyArray::Bool { data, .. } => data,
        a => return Err(wrong("terminates", "bool", &a)),
    };
    let terminal = match take("terminal")? {
        NpyArray::Bool { data, .. } => data,
        a => return Err(wrong("terminal", "bool", &a)),
    };
    let start = match take("start")? {
        NpyArray::F64 { data, .. } if data.len() == ns => data,
        a => return Err(wrong("start", "float64 of shape (S,)", &a)),
    };
    let discount = match take("discount")? {
        NpyArray::F64 { data, .. } if data.len() == 1 => data[0],
        a => return Err(wrong("discount", "one float64", &a)),
    };
    if terminates.len() != next.len() {
        return Err(invalid(format!(
            "member `terminates`: expected {} flags (one per outcome), found {}",
            next.len(),
            terminates.len()
        )));
    }
    let start: Vec<(u32, f64)> =
        start.into_iter().enumerate().filter(|&(_, p)| p != 0.0).map(|(s, p)| (s as u32, p)).collect();
    let name = crate::text::stem(file);
    let mut m = Mdp::from_csr(name, ns, na, offsets, next, prob, reward, terminal, start, discount)
        .map_err(|e| FormatError::model(file, None, e))?;
    m.set_terminates(&terminates).map_err(|e| FormatError::model(file, None, e))?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The archive's bytes, as the registry writes them.
    /// The archive of `m`; its rewards per outcome, which npz cannot say, dropped (the
    /// archive keeps their expectations per pair).
    fn to_bytes(m: &Mdp, file: &str) -> Result<Vec<u8>, FormatError> {
        let drop = [crate::registry::Field::OutcomeRewards];
        crate::registry::to_bytes_dropping(m, crate::registry::by_name("npz").unwrap(), file, &drop)
    }

    #[test]
    fn the_archive_written_from_the_model_is_byte_for_byte_the_one_built_from_copies_of_its_arrays() {
        use crate::qtable_io::npz_bytes;
        for m in [carrot_envs_free_model(), {
            let mut b = carrot_core::MdpBuilder::new(3, 2);
            for s in 0..2 {
                for a in 0..2 {
                    b.outcome(s, a, carrot_core::OutcomeSpec::new(s + 1, 0.25, 1.0 + a as f64)).outcome(
                        s,
                        a,
                        carrot_core::OutcomeSpec::new(0, 0.75, -2.0).terminates(a == 1),
                    );
                }
            }
            b.terminal(2).start(vec![(0, 0.5), (1, 0.5)]).discount(0.9);
            b.build().unwrap()
        }] {
            let (ns, na, nt) = (m.num_states(), m.num_actions(), m.num_transitions());
            let copies = vec![
                (
                    "offsets",
                    NpyArray::I64 { shape: vec![ns * na + 1], data: m.offsets().iter().map(|&o| o as i64).collect() },
                ),
                (
                    "next",
                    NpyArray::U32 { shape: vec![nt], data: m.raw_next().iter().map(|&w| w & Mdp::NEXT_MASK).collect() },
                ),
                ("prob", NpyArray::F64 { shape: vec![nt], data: m.probabilities().to_vec() }),
                ("terminates", NpyArray::Bool { shape: vec![nt], data: (0..nt).map(|k| m.terminates(k)).collect() }),
                ("reward", NpyArray::F64 { shape: vec![ns, na], data: m.expected_rewards().to_vec() }),
                ("terminal", NpyArray::Bool { shape: vec![ns], data: m.terminal_states().to_vec() }),
                ("start", NpyArray::F64 { shape: vec![ns], data: m.start_dense() }),
                ("discount", NpyArray::F64 { shape: vec![], data: vec![m.discount()] }),
            ];
            assert_eq!(to_bytes(&m, "m.npz").unwrap(), npz_bytes(&copies).unwrap());
        }
    }

    fn carrot_envs_free_model() -> Mdp {
        let mut b = carrot_core::MdpBuilder::new(1, 1);
        b.outcome(0, 0, carrot_core::OutcomeSpec::new(0, 1.0, 0.5));
        b.build().unwrap()
    }
    use carrot_core::{MdpBuilder, OutcomeSpec};

    fn model() -> Mdp {
        let mut b = MdpBuilder::new(3, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 0.25, 1.0)).outcome(0, 0, OutcomeSpec::new(2, 0.75, 3.0));
        b.outcome(0, 1, OutcomeSpec::new(0, 1.0, -1.0));
        b.outcome(1, 0, OutcomeSpec::new(2, 1.0, 0.5)).outcome(1, 1, OutcomeSpec::new(0, 1.0, 0.0));
        b.terminal(2).discount(0.9).start(vec![(0, 0.5), (1, 0.5)]);
        b.build().unwrap()
    }

    #[test]
    fn an_outcome_that_ends_the_episode_on_its_own_reads_back_so() {
        // Taxi's drop-off: it terminates, entering a state that is not terminal.
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 20.0).terminates(true)).outcome(1, 0, OutcomeSpec::new(0, 1.0, -1.0));
        b.start(vec![(0, 1.0)]);
        let m = b.build().unwrap();
        let back = parse(&to_bytes(&m, "t.npz").unwrap(), "t.npz").unwrap();
        assert!(back.terminates(0) && !back.terminates(1));
        assert_eq!(back.terminal_states(), [false, false]);
    }

    #[test]
    fn archives_read_back_with_the_same_structure_and_expected_rewards() {
        let m = model();
        let back = parse(&to_bytes(&m, "m.npz").unwrap(), "dir/m.npz").unwrap();
        assert_eq!((back.num_states(), back.num_actions(), back.num_transitions()), (3, 2, 5));
        assert_eq!(back.name(), "m");
        assert_eq!(back.offsets(), m.offsets());
        assert_eq!(back.probabilities(), m.probabilities());
        assert_eq!(back.expected_rewards(), m.expected_rewards());
        assert_eq!(back.terminal_states(), m.terminal_states());
        assert_eq!(back.start(), m.start());
        assert_eq!(back.discount(), 0.9);
        assert!(back.terminates(1) && !back.terminates(0));
        // written again, the same bytes
        assert_eq!(to_bytes(&back, "m.npz").unwrap(), to_bytes(&m, "m.npz").unwrap());
    }

    #[test]
    fn broken_archives_are_errors() {
        let m = model();
        let z = to_bytes(&m, "m.npz").unwrap();
        for cut in [0, 4, 30, z.len() / 2, z.len() - 1] {
            assert!(parse(&z[..cut], "m.npz").is_err(), "cut at {cut}");
        }
        let mut compressed = z.clone();
        // the method field of the first central directory entry
        let cd = le32(&z, z.len() - 22 + 16).unwrap();
        compressed[cd + 10] = 8;
        let e = parse(&compressed, "m.npz").unwrap_err();
        assert!(e.to_string().contains("is compressed (numpy.savez_compressed)"), "{e}");
        let only_q =
            crate::qtable_io::npz_bytes(&[("q", NpyArray::F64 { shape: vec![1, 1], data: vec![0.0] })]).unwrap();
        let e = parse(&only_q, "q.npz").unwrap_err();
        assert!(e.to_string().contains("expected a member `reward`"), "{e}");
    }

    /// An archive whose central directory has `count` entries, each a copy
    /// of the first entry of `z` (so each points at its first member) named
    /// by `name(i)`, a name as long as the first member's.
    fn bomb(z: &[u8], count: usize, name: impl Fn(usize) -> String) -> Vec<u8> {
        let cd = le32(z, z.len() - 22 + 16).unwrap();
        let nlen = le16(z, cd + 28).unwrap();
        let entry = &z[cd..cd + 46 + nlen];
        let mut out = z[..cd].to_vec();
        for i in 0..count {
            let n = name(i);
            assert_eq!(n.len(), nlen);
            out.extend_from_slice(&entry[..46]);
            out.extend_from_slice(n.as_bytes());
        }
        let cd_len = out.len() - cd;
        out.extend_from_slice(b"PK\x05\x06\0\0\0\0");
        out.extend_from_slice(&(count as u16).to_le_bytes());
        out.extend_from_slice(&(count as u16).to_le_bytes());
        out.extend_from_slice(&(cd_len as u32).to_le_bytes());
        out.extend_from_slice(&(cd as u32).to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out
    }

    #[test]
    fn an_overlap_bomb_is_refused_without_decoding_its_entries() {
        // 65,535 central directory entries, all pointing at one member
        let z = to_bytes(&model(), "m.npz").unwrap();
        let first = String::from_utf8(z[30..30 + le16(&z, 26).unwrap()].to_vec()).unwrap();
        assert_eq!(first, "offsets.npy");
        let b = bomb(&z, 65535, |i| format!("{i:05}_x.npy"));
        let e = parse(&b, "bomb.npz").unwrap_err();
        assert!(e.to_string().contains("members \"00000_x.npy\" and \"00001_x.npy\" overlap"), "{e}");
        // the same entries under the names a model needs: duplicates
        let b = bomb(&z, 65535, |_| "offsets.npy".into());
        let e = parse(&b, "bomb.npz").unwrap_err();
        assert!(e.to_string().contains("two members are named \"offsets.npy\""), "{e}");
        // two entries, one member: refused too
        let e = parse(&bomb(&z, 2, |i| format!("{i:05}_x.npy")), "bomb.npz").unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
    }

    #[test]
    fn members_a_model_does_not_hold_are_not_decoded() {
        // an extra member that is not an array at all: ignored, not read
        let m = model();
        let mut members: Vec<(&str, NpyArray)> = Vec::new();
        let z = to_bytes(&m, "m.npz").unwrap();
        for (name, data) in zip_members(&z, "m.npz").unwrap() {
            let arr = parse_npy(data, "m").unwrap();
            members.push((Box::leak(name.trim_end_matches(".npy").to_string().into_boxed_str()), arr));
        }
        members.push(("comment", NpyArray::U32 { shape: vec![1], data: vec![7] }));
        let mut with_extra = crate::qtable_io::npz_bytes(&members).unwrap();
        // spoil the extra member's NPY magic: a decoder that read it would fail
        let at = with_extra.windows(11).rposition(|w| w == b"comment.npy").unwrap();
        let local = with_extra[..at].windows(4).rposition(|w| w == b"PK\x03\x04").unwrap();
        let data = local + 30 + 11;
        with_extra[data] = b'X';
        let back = parse(&with_extra, "x.npz").unwrap();
        assert_eq!(back.offsets(), m.offsets());
    }

    proptest::proptest! {
        #[test]
        fn mutated_archives_never_panic(edits in proptest::collection::vec((0usize..2000, proptest::num::u8::ANY), 1..8)) {
            let mut z = to_bytes(&model(), "m.npz").unwrap();
            for (at, b) in edits {
                let n = z.len();
                z[at % n] = b;
            }
            let _ = parse(&z, "m.npz");
        }
    }
}
