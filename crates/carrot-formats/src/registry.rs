//! [`FORMATS`]: every model format carrot reads or writes, one row each.
//!
//! A row holds the format's name, its extensions, its content sniffer, its
//! reader and writer, what it can express, and what writing it costs in
//! memory. [`detect()`], [`load_model`],
//! [`write_model`], `carrot export`, `carrot generate --out` and the
//! no-panic property tests all read this table, so a new format is one
//! module and one row.
//!
//! | name | extensions | reads | writes |
//! |---|---|---|---|
//! | `cassandra` | `.pomdp`, `.mdp` | yes | yes |
//! | `npz` | `.npz` | yes | yes |
//! | `gym-json` (`gymnasium-json`) | `.json` | yes | yes |
//! | `toml` | `.toml` | yes | yes |
//! | `grid` | `.grid`, `.map` | yes | no (models are not grids) |
//! | `course` | `.course` | yes | yes |
//!
//! Sniffers are asked in the table's order when the extension names no
//! format (see [`mod@crate::detect`]).

use std::fmt;
use std::path::Path;

use carrot_core::Mdp;

use crate::detect::{self, Content};
use crate::error::{ErrorKind, FormatError};
use crate::limits::ByteCap;
pub use crate::limits::ReadOptions;
use crate::text::{extension_list, stem, text_of};

/// A format's reader: of text (UTF-8, the byte-order mark removed) or of bytes.
#[derive(Clone, Copy)]
pub enum Reader {
    /// Reads text; `file` names it in errors.
    Text(fn(text: &str, file: &str, opts: &ReadOptions) -> Result<Mdp, FormatError>),
    /// Reads bytes; `file` names it in errors.
    Bytes(fn(bytes: &[u8], file: &str, opts: &ReadOptions) -> Result<Mdp, FormatError>),
}

/// A format's writer: the file's bytes written to `out`, `file` naming it in errors.
pub type Writer = fn(mdp: &Mdp, out: &mut dyn std::io::Write, file: &str) -> Result<(), FormatError>;

/// `bytes` written to `out` (the text formats build their text, then write it).
fn put(out: &mut dyn std::io::Write, file: &str, bytes: &[u8]) -> Result<(), FormatError> {
    out.write_all(bytes).map_err(|e| FormatError::io(file, &e))
}

/// What a format can express. What it cannot takes a default on reading;
/// on writing, a model that has it is refused ([`check_fields`]) unless the
/// caller chose to drop it. Reset states are the exception: a format
/// without them gets the outcomes they expand into, the same dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Expresses {
    /// Terminal states.
    pub terminal_states: bool,
    /// Terminal states given by the reader's caller (`--terminal`), for
    /// formats that have none of their own or may leave them out.
    pub terminal_option: bool,
    /// Percepts (observations).
    pub percepts: bool,
    /// A reward per outcome (else one per pair, or per state entered).
    pub outcome_rewards: bool,
    /// Names of states and actions.
    pub names: bool,
    /// Output texts of transitions.
    pub texts: bool,
    /// The discount.
    pub discount: bool,
    /// A time limit.
    pub time_limit: bool,
    /// Reset states.
    pub reset_states: bool,
    /// A reward convention other than the default (rewards paid for being
    /// in a state, [`carrot_core::RewardTiming::ForBeingIn`]).
    pub reward_convention: bool,
    /// Rewards per state entered (so outcomes of one pair may pay
    /// differently when they enter different states); the writer refuses
    /// rewards per outcome that are not of this form.
    pub entry_rewards: bool,
}

/// Bytes of working memory per transition and per (state, action) pair
/// while writing, the model included: what `carrot generate` checks against
/// the memory available before it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteCost {
    /// Per transition.
    pub per_transition: u64,
    /// Per pair.
    pub per_pair: u64,
}

/// One model format.
pub struct Format {
    /// Short lower-case name.
    pub name: &'static str,
    /// Other names (`gymnasium-json`).
    pub aliases: &'static [&'static str],
    /// One line saying what the format is (for help texts).
    pub summary: &'static str,
    /// Extensions, lower case, without the dot.
    pub extensions: &'static [&'static str],
    /// Whether content looks like this format (for files whose extension names none).
    pub sniff: fn(&Content<'_>) -> bool,
    /// The reader.
    pub read: Reader,
    /// The writer, if the format can be written.
    pub write: Option<Writer>,
    /// What the format can express.
    pub expresses: Expresses,
    /// Memory while writing.
    pub write_cost: WriteCost,
    /// The most transitions the format can hold, if bounded.
    pub max_transitions: Option<u64>,
    /// The cap on the bytes read from one file of the format.
    pub byte_cap: ByteCap,
}

impl fmt::Debug for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Format({})", self.name)
    }
}

impl PartialEq for Format {
    fn eq(&self, other: &Format) -> bool {
        self.name == other.name
    }
}

impl Eq for Format {}

impl Format {
    /// The short name.
    pub fn name(&self) -> &'static str {
        self.name
    }
}

const TEXT_COST: WriteCost = WriteCost { per_transition: 12 + 120, per_pair: 16 };

fn named_by_stem(mut m: Mdp, file: &str) -> Mdp {
    m.set_name(stem(file));
    m
}

/// Every model format. The order is the order sniffers are asked in.
pub static FORMATS: &[Format] = &[
    Format {
        name: "cassandra",
        summary: "Cassandra's .POMDP/.MDP format (pomdp-solve)",
        aliases: &[],
        extensions: &["pomdp", "mdp"],
        sniff: detect::sniff_cassandra,
        read: Reader::Text(|t, f, o| {
            crate::cassandra::parse_with(t, f, &o.terminal, &o.limits).map(|m| named_by_stem(m, f))
        }),
        write: Some(|m, out, f| put(out, f, crate::cassandra::to_string(m, f)?.as_bytes())),
        expresses: Expresses {
            terminal_states: true,
            terminal_option: true,
            percepts: true,
            outcome_rewards: true,
            names: true,
            texts: false,
            discount: true,
            time_limit: false,
            reset_states: false,
            reward_convention: false,
            entry_rewards: false,
        },
        write_cost: TEXT_COST,
        max_transitions: None,
        byte_cap: ByteCap::File,
    },
    Format {
        name: "npz",
        summary: "NumPy arrays: CSR transitions, expected rewards per pair (numpy.load, scipy)",
        aliases: &[],
        extensions: &["npz"],
        sniff: |c| crate::npz::sniff(c.bytes),
        read: Reader::Bytes(|b, f, _| crate::npz::parse(b, f)),
        write: Some(crate::npz::write),
        expresses: Expresses {
            terminal_states: true,
            terminal_option: false,
            percepts: false,
            outcome_rewards: false,
            names: false,
            texts: false,
            discount: true,
            time_limit: false,
            reset_states: false,
            reward_convention: false,
            entry_rewards: false,
        },
        // the model, the arrays copied, the archive built in memory
        write_cost: WriteCost { per_transition: 12 + 13 + 13, per_pair: 16 + 16 + 16 },
        // each member stays under 4 GiB: 8 bytes per transition
        max_transitions: Some((1 << 29) - 1),
        byte_cap: ByteCap::File,
    },
    Format {
        name: "gym-json",
        summary: "One JSON object {\"states\",\"actions\",\"P\",\"initial\"} with P[s][a] = [[prob, next, reward, terminated]...]",
        aliases: &["gymnasium-json"],
        extensions: &["json"],
        sniff: detect::sniff_gym_json,
        read: Reader::Text(|t, f, _| crate::gym_json::parse(t, f).map(|m| named_by_stem(m, f))),
        write: Some(|m, out, f| {
            crate::gym_json::check_writable(m, f)?;
            put(out, f, crate::gym_json::to_string(m).as_bytes())
        }),
        expresses: Expresses {
            terminal_states: true,
            terminal_option: false,
            percepts: false,
            outcome_rewards: true,
            names: false,
            texts: false,
            discount: false,
            time_limit: false,
            reset_states: false,
            reward_convention: false,
            entry_rewards: false,
        },
        write_cost: TEXT_COST,
        max_transitions: None,
        byte_cap: ByteCap::File,
    },
    Format {
        name: "toml",
        summary: "carrot's self-describing TOML",
        aliases: &[],
        extensions: &["toml"],
        sniff: detect::sniff_toml,
        read: Reader::Text(|t, f, o| {
            crate::limits::MAX_TOML_BYTES.check_against(t.len(), o.limits.toml_bytes, f)?;
            crate::toml_format::parse_toml(t, f)
        }),
        write: Some(|m, out, f| put(out, f, crate::toml_format::write_toml(m).as_bytes())),
        expresses: Expresses {
            terminal_states: true,
            terminal_option: false,
            percepts: true,
            outcome_rewards: true,
            names: true,
            texts: true,
            discount: true,
            time_limit: true,
            reset_states: true,
            reward_convention: true,
            entry_rewards: true,
        },
        write_cost: TEXT_COST,
        max_transitions: None,
        byte_cap: ByteCap::Toml,
    },
    Format {
        name: "grid",
        summary: "ASCII grid maps",
        aliases: &[],
        extensions: &["grid", "map"],
        sniff: detect::sniff_grid,
        read: Reader::Text(|t, f, _| crate::grid::parse_grid(t, f)),
        write: None,
        expresses: Expresses {
            terminal_states: true,
            terminal_option: false,
            percepts: false,
            outcome_rewards: false,
            names: false,
            texts: false,
            discount: true,
            time_limit: true,
            reset_states: true,
            reward_convention: false,
            entry_rewards: false,
        },
        write_cost: TEXT_COST,
        max_transitions: None,
        byte_cap: ByteCap::File,
    },
    Format {
        name: "course",
        summary: "The course format: `state action next-state percept probability output` and `state reward` rows",
        aliases: &[],
        extensions: &["course"],
        sniff: detect::sniff_course,
        read: Reader::Text(crate::course::parse_course_with),
        write: Some(|m, out, f| put(out, f, crate::course::write_course(m)?.as_bytes())),
        expresses: Expresses {
            terminal_states: true,
            terminal_option: true,
            percepts: true,
            outcome_rewards: false,
            names: true,
            texts: true,
            discount: true,
            time_limit: true,
            reset_states: true,
            reward_convention: true,
            entry_rewards: true,
        },
        write_cost: TEXT_COST,
        max_transitions: None,
        byte_cap: ByteCap::Course,
    },
];

/// The format called `name` (or one of its aliases).
pub fn by_name(name: &str) -> Option<&'static Format> {
    FORMATS.iter().find(|f| f.name == name || f.aliases.contains(&name))
}

/// A model file format: a row of [`FORMATS`].
pub type ModelFormat = &'static Format;

/// The format given by a path's extension alone.
pub fn format_of_extension(path: &Path) -> Option<ModelFormat> {
    let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
    FORMATS.iter().find(|f| f.extensions.contains(&ext.as_str()))
}

/// The format of a file: by extension first, then by content. `None` when
/// neither tells.
pub fn detect(path: &Path, bytes: &[u8]) -> Option<ModelFormat> {
    format_of_extension(path).or_else(|| detect_bytes(bytes))
}

/// The format suggested by the bytes alone.
pub fn detect_bytes(bytes: &[u8]) -> Option<ModelFormat> {
    let c = Content::new(bytes);
    FORMATS.iter().find(|f| (f.sniff)(&c))
}

/// The format suggested by the text alone.
pub fn detect_content(text: &str) -> Option<ModelFormat> {
    detect_bytes(text.as_bytes())
}

/// The format that writes files named like `path`, by extension.
pub fn writer_for(path: &Path) -> Result<&'static Format, FormatError> {
    let found = format_of_extension(path).filter(|f| f.write.is_some());
    found.ok_or_else(|| {
        let exts: Vec<&str> =
            FORMATS.iter().filter(|f| f.write.is_some()).flat_map(|f| f.extensions.iter().copied()).collect();
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        FormatError::unsupported(
            &path.display().to_string(),
            format!(
                "expected a file name ending in {}, found {}",
                extension_list(&exts),
                ext.map_or("no extension".to_string(), |e| format!("\".{e}\""))
            ),
        )
    })
}

/// A field of a model that some formats cannot say: what [`check_fields`]
/// refuses to drop silently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// A discount other than 1 (what a format without one reads back).
    Discount,
    /// State or action names other than their indices.
    Names,
    /// Percepts.
    Percepts,
    /// Output texts of transitions.
    Texts,
    /// A time limit.
    TimeLimit,
    /// Rewards paid for being in a state (Russell & Norvig's `R(s)`).
    RewardConvention,
    /// Outcomes of one pair that pay different rewards.
    OutcomeRewards,
}

impl Field {
    /// Every field, in the order messages list them.
    pub const ALL: [Field; 7] = [
        Field::Discount,
        Field::Names,
        Field::Percepts,
        Field::Texts,
        Field::TimeLimit,
        Field::RewardConvention,
        Field::OutcomeRewards,
    ];

    /// The name used in messages and in `--drop` (`time-limit`).
    pub fn name(self) -> &'static str {
        match self {
            Field::Discount => "discount",
            Field::Names => "names",
            Field::Percepts => "percepts",
            Field::Texts => "texts",
            Field::TimeLimit => "time-limit",
            Field::RewardConvention => "reward-convention",
            Field::OutcomeRewards => "outcome-rewards",
        }
    }

    /// The field called `name` (`_` may stand for `-`).
    pub fn from_name(name: &str) -> Option<Field> {
        let name = name.replace('_', "-");
        Field::ALL.into_iter().find(|f| f.name() == name)
    }

    /// What the field is, for messages.
    fn describe(self, mdp: &Mdp) -> String {
        match self {
            Field::Discount => format!("discount {}", mdp.discount()),
            Field::Names => "state and action names".to_string(),
            Field::Percepts => "percepts".to_string(),
            Field::Texts => "output texts".to_string(),
            Field::TimeLimit => format!("time limit {}", mdp.max_steps().unwrap_or(0)),
            Field::RewardConvention => format!("reward convention {}", mdp.reward_timing().name()),
            Field::OutcomeRewards => "rewards per outcome".to_string(),
        }
    }

    /// Whether `mdp` has the field (a value the format's default would not give back).
    pub fn held_by(self, mdp: &Mdp) -> bool {
        let indexed = |names: &[String]| names.iter().enumerate().all(|(i, n)| n.parse::<usize>() == Ok(i));
        match self {
            Field::Discount => mdp.discount() != 1.0,
            Field::Names => !indexed(mdp.state_names()) || !indexed(mdp.action_names()),
            Field::Percepts => mdp.num_percepts().is_some(),
            Field::Texts => mdp.has_texts(),
            Field::TimeLimit => mdp.max_steps().is_some(),
            Field::RewardConvention => mdp.reward_timing() != carrot_core::RewardTiming::OnEntering,
            Field::OutcomeRewards => (0..mdp.num_states() * mdp.num_actions()).any(|sa| {
                let (s, a) = (sa / mdp.num_actions(), sa % mdp.num_actions());
                let r = mdp.range(s, a);
                r.clone().any(|k| mdp.reward(sa, k) != mdp.reward(sa, r.start))
            }),
        }
    }

    /// Whether a format that expresses `e` can say the field.
    pub fn expressed_by(self, e: &Expresses) -> bool {
        match self {
            Field::Discount => e.discount,
            Field::Names => e.names,
            Field::Percepts => e.percepts,
            Field::Texts => e.texts,
            Field::TimeLimit => e.time_limit,
            Field::RewardConvention => e.reward_convention,
            // a format of rewards per state entered writes those, and its writer refuses the rest
            Field::OutcomeRewards => e.outcome_rewards || e.entry_rewards,
        }
    }
}

/// The fields `mdp` has that `format` cannot say.
pub fn unexpressed(mdp: &Mdp, format: &Format) -> Vec<Field> {
    Field::ALL.into_iter().filter(|f| !f.expressed_by(&format.expresses) && f.held_by(mdp)).collect()
}

/// Refuses to write `mdp` in `format` when the model has a field the format
/// cannot say and `drop` does not name it: the error names each field and
/// the writable formats that can say them all. Every writer goes through
/// this one check ([`to_bytes`], [`write_model_as`]), so no writer drops a
/// field without being told to.
pub fn check_fields(mdp: &Mdp, format: &Format, file: &str, drop: &[Field]) -> Result<(), FormatError> {
    let lost: Vec<Field> = unexpressed(mdp, format).into_iter().filter(|f| !drop.contains(f)).collect();
    if lost.is_empty() {
        return Ok(());
    }
    let can: Vec<&str> = FORMATS
        .iter()
        .filter(|f| f.write.is_some() && lost.iter().all(|l| l.expressed_by(&f.expresses)))
        .map(|f| f.name)
        .collect();
    let what: Vec<String> = lost.iter().map(|f| f.describe(mdp)).collect();
    let names: Vec<&str> = lost.iter().map(|f| f.name()).collect();
    Err(FormatError::unsupported(
        file,
        format!(
            "the {} format cannot say the model's {}; write {} instead, or drop {} explicitly ({})",
            format.name,
            what.join(", "),
            if can.is_empty() { "no format".to_string() } else { can.join(" or ") },
            if lost.len() == 1 { "it" } else { "them" },
            names.join(",")
        ),
    ))
}

/// The bytes of `mdp` in `format`; `file` names it in errors. A field the
/// format cannot say is refused ([`check_fields`]).
pub fn to_bytes(mdp: &Mdp, format: &Format, file: &str) -> Result<Vec<u8>, FormatError> {
    to_bytes_dropping(mdp, format, file, &[])
}

/// [`to_bytes`], leaving out the fields in `drop` where the format cannot say them.
pub fn to_bytes_dropping(mdp: &Mdp, format: &Format, file: &str, drop: &[Field]) -> Result<Vec<u8>, FormatError> {
    let write = writer_of(format, file)?;
    check_fields(mdp, format, file, drop)?;
    let mut bytes = Vec::new();
    write(mdp, &mut bytes, file)?;
    Ok(bytes)
}

fn writer_of(format: &Format, file: &str) -> Result<Writer, FormatError> {
    format
        .write
        .ok_or_else(|| FormatError::unsupported(file, format!("the {} format is read, not written", format.name)))
}

/// Writes `mdp` to `path` atomically, in the format of its extension.
pub fn write_model(mdp: &Mdp, path: &Path) -> Result<(), FormatError> {
    write_model_as(mdp, writer_for(path)?, path)
}

/// Writes `mdp` to `path` atomically in `format`, as the format writes it:
/// the npz archive goes out in chunks, so no copy of the model is held. A
/// field the format cannot say is refused before the file is created
/// ([`check_fields`]).
pub fn write_model_as(mdp: &Mdp, format: &Format, path: &Path) -> Result<(), FormatError> {
    write_model_dropping(mdp, format, path, &[])
}

/// [`write_model_as`], leaving out the fields in `drop` where the format cannot say them.
pub fn write_model_dropping(mdp: &Mdp, format: &Format, path: &Path, drop: &[Field]) -> Result<(), FormatError> {
    let name = path.display().to_string();
    let write = writer_of(format, &name)?;
    check_fields(mdp, format, &name, drop)?;
    let mut file = crate::atomic::AtomicFile::create(path)?;
    write(mdp, &mut file, &name)?;
    file.commit()
}

/// Reads `bytes` as a model in `format`; `file` names it in errors.
pub fn parse_bytes(bytes: &[u8], file: &str, format: &Format, opts: &ReadOptions) -> Result<Mdp, FormatError> {
    if !opts.terminal.is_empty() && !format.expresses.terminal_option {
        let takers: Vec<&str> = FORMATS.iter().filter(|f| f.expresses.terminal_option).map(|f| f.name).collect();
        return Err(FormatError::unsupported(
            file,
            format!(
                "--terminal applies to the {} formats; this file is {}, which declares its own terminal states",
                takers.join(" and "),
                format.name
            ),
        ));
    }
    match format.read {
        Reader::Text(read) => read(text_of(bytes, file)?, file, opts),
        Reader::Bytes(read) => read(bytes, file, opts),
    }
}

/// Reads a model file, detecting its format by extension, then by content
/// ([`detect()`]).
pub fn load_model_with(path: &Path, opts: &ReadOptions) -> Result<Mdp, FormatError> {
    let name = path.display().to_string();
    let (cap, limit) = opts.limits.bytes_for(format_of_extension(path).map(|f| f.byte_cap));
    let bytes = crate::read::read_capped(path, &cap, limit)?;
    let format = detect(path, &bytes).ok_or_else(|| {
        let exts: Vec<&str> = FORMATS.iter().flat_map(|f| f.extensions.iter().copied()).collect();
        FormatError::whole_file(
            ErrorKind::Unsupported,
            &name,
            format!(
                "expected a model file ({}, or content of one of those formats), found content of no known format",
                extension_list(&exts)
            ),
        )
    })?;
    parse_bytes(&bytes, &name, format, opts)
}

/// Reads a model file under the default options.
pub fn load_model(path: &Path) -> Result<Mdp, FormatError> {
    load_model_with(path, &ReadOptions::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_detected_by_extension_then_content() {
        let p = |s: &str| Path::new(s).to_path_buf();
        let f = |n: &str| Some(by_name(n).unwrap());
        assert_eq!(detect(&p("a.course"), b"{"), f("course"));
        assert_eq!(detect(&p("a.MAP"), b""), f("grid"));
        assert_eq!(detect(&p("a.pomdp"), b""), f("cassandra"));
        assert_eq!(detect(&p("a.npz"), b""), f("npz"));
        let cases: &[(&str, Option<ModelFormat>)] = &[
            ("# personality\nstates: happy sad\n0 0 0 0 0.8 It makes me happy when you smile\n", f("course")),
            ("0 10\n1 -10\n", f("course")),
            ("states: a b\npercepts: x\n", f("course")),
            ("name = \"x\"\nstates = [\"a\"]\n", f("toml")),
            ("# model\n[[transition]]\nfrom = \"a\"\n", f("toml")),
            ("slip: 0.1\nS.G\n", f("grid")),
            ("#####\n#S.G#\n#####\n", f("grid")),
            ("// map\n#####\n", f("grid")),
            ("discount: 0.9\nactions: up\nS . G\n", f("grid")),
            ("discount: 0.95\nvalues: reward\nstates: 2\nactions: 2\nT: 0 identity\n", f("cassandra")),
            ("discount: 0.9\nstates: 3\nT : 0 : 1 : 2 1.0\n", f("cassandra")),
            ("  {\"P\": {}}", f("gym-json")),
            ("{\nvalues: 1\n", f("gym-json")),
            ("hello world\n", None),
            ("", None),
        ];
        for (text, want) in cases {
            assert_eq!(detect(&p("model.txt"), text.as_bytes()), *want, "for {text:?}");
        }
        assert_eq!(detect(&p("model.bin"), b"PK\x03\x04\x14\x00"), f("npz"));
    }

    #[test]
    fn names_and_extensions_are_unique_and_every_writer_reads_back() {
        let (mut names, mut exts) = (std::collections::HashSet::new(), std::collections::HashSet::new());
        for f in FORMATS {
            for n in std::iter::once(f.name).chain(f.aliases.iter().copied()) {
                assert!(names.insert(n), "name {n} twice");
            }
            for e in f.extensions {
                assert!(exts.insert(*e), "extension {e} twice");
            }
        }
        let m = carrot_envs_free_model();
        for f in FORMATS.iter().filter(|f| f.write.is_some()) {
            let file = format!("m.{}", f.extensions[0]);
            let bytes = to_bytes_dropping(&m, f, &file, &unexpressed(&m, f)).unwrap();
            let back = parse_bytes(&bytes, &file, f, &ReadOptions::default()).unwrap();
            assert_eq!((back.num_states(), back.num_actions()), (m.num_states(), m.num_actions()), "{}", f.name);
            assert_eq!(detect(Path::new(&file), &bytes), Some(f));
            assert_eq!(back.expected_rewards(), m.expected_rewards(), "{}", f.name);
        }
    }

    /// A model that has `field` and nothing else a format might not say.
    fn model_with(field: Field) -> Mdp {
        let mut b = carrot_core::MdpBuilder::new(2, 2);
        let text = |o: carrot_core::OutcomeSpec| if field == Field::Texts { o.text("hello") } else { o };
        let percept = |o: carrot_core::OutcomeSpec| if field == Field::Percepts { o.percept(0) } else { o };
        let r = 1.0;
        b.outcome(0, 0, percept(text(carrot_core::OutcomeSpec::new(1, 1.0, 0.0))));
        if field == Field::OutcomeRewards {
            b.outcome(0, 1, carrot_core::OutcomeSpec::new(0, 0.5, 0.0));
            b.outcome(0, 1, carrot_core::OutcomeSpec::new(1, 0.5, r));
        } else {
            b.outcome(0, 1, percept(carrot_core::OutcomeSpec::new(0, 1.0, 0.0)));
        }
        b.terminal(1).start(vec![(0, 1.0)]);
        if field == Field::Percepts {
            b.percept_names(vec!["p".into()]);
        }
        match field {
            Field::Discount => {
                b.discount(0.5);
            }
            Field::Names => {
                b.state_names(vec!["a".into(), "b".into()]);
            }
            Field::TimeLimit => {
                b.max_steps(Some(7));
            }
            Field::RewardConvention => {
                b.state_rewards(vec![0.0, 1.0]).reward_timing(carrot_core::RewardTiming::ForBeingIn);
            }
            _ => {}
        }
        if field != Field::Discount {
            b.discount(1.0);
        }
        b.build().unwrap()
    }

    #[test]
    fn every_writer_writes_every_field_the_model_has_or_refuses_naming_it() {
        for field in Field::ALL {
            let m = model_with(field);
            assert_eq!(Field::ALL.iter().filter(|f| f.held_by(&m)).collect::<Vec<_>>(), [&field], "{field:?}");
            for f in FORMATS.iter().filter(|f| f.write.is_some()) {
                let file = format!("m.{}", f.extensions[0]);
                match to_bytes(&m, f, &file) {
                    Ok(bytes) => {
                        assert!(field.expressed_by(&f.expresses), "{} wrote a model with {field:?}", f.name);
                        let back = parse_bytes(&bytes, &file, f, &ReadOptions::default()).unwrap();
                        assert!(field.held_by(&back), "{} lost {field:?}", f.name);
                    }
                    Err(e) => {
                        let text = e.to_string();
                        // a format that can say the field may still refuse the model for another reason
                        // (the course format and a reward per outcome); one that cannot names the field
                        if !field.expressed_by(&f.expresses) {
                            assert!(text.contains(field.name()), "{}: {text}", f.name);
                            assert!(text.contains("toml"), "{}: {text}", f.name);
                            let dropped = to_bytes_dropping(&m, f, &file, &[field]).unwrap();
                            let back = parse_bytes(&dropped, &file, f, &ReadOptions::default()).unwrap();
                            assert!(!field.held_by(&back), "{}", f.name);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_refusal_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("carrot-refusal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        let e = write_model(&model_with(Field::Discount), &path).unwrap_err();
        assert!(e.to_string().contains("discount 0.5"), "{e}");
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn carrot_envs_free_model() -> Mdp {
        let mut b = carrot_core::MdpBuilder::new(2, 2);
        b.outcome(0, 0, carrot_core::OutcomeSpec::new(1, 1.0, 1.0));
        b.outcome(0, 1, carrot_core::OutcomeSpec::new(0, 0.5, 0.0)).outcome(
            0,
            1,
            carrot_core::OutcomeSpec::new(1, 0.5, 1.0),
        );
        b.terminal(1).discount(0.9);
        b.build().unwrap()
    }

    #[test]
    fn unwritable_extensions_list_the_writable_ones() {
        let e = writer_for(Path::new("f.txt")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.txt: expected a file name ending in .pomdp, .mdp, .npz, .json, .toml or .course, found \".txt\""
        );
        assert!(writer_for(Path::new("m.grid")).is_err());
    }

    #[test]
    fn toml_past_its_byte_cap_is_refused_before_parsing() {
        let opts = ReadOptions {
            limits: crate::limits::Limits { toml_bytes: 10, ..crate::limits::Limits::default() },
            ..ReadOptions::default()
        };
        let e = parse_bytes(b"states = [\"a\", \"b\"]\n", "t.toml", by_name("toml").unwrap(), &opts).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: expected at most 10 bytes of TOML (write large models as .npz or .json), found 20 \
             (the cap MAX_TOML_BYTES; raise it with CARROT_MAX_TOML_BYTES=N)"
        );
    }

    #[test]
    fn terminal_states_are_refused_by_formats_that_declare_their_own() {
        let opts = ReadOptions { terminal: vec!["1".into()], ..ReadOptions::default() };
        let e = parse_bytes(b"states = [\"a\"]\n", "t.toml", by_name("toml").unwrap(), &opts).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: --terminal applies to the cassandra and course formats; this file is toml, which declares \
             its own terminal states"
        );
    }
}
