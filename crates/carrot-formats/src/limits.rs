//! Caps on what a file may make carrot allocate.
//!
//! Every reader sizes its allocations from counts it has checked: against
//! the length of the file (so memory stays proportional to the input), or,
//! where a short file can describe a large model (`T: * uniform` in
//! Cassandra's format, a Q-table's declared shape), against one of the caps
//! below. Each cap is a named constant, raised (or lowered) by the
//! environment variable it names; an error says which cap was passed and
//! how to raise it.
//!
//! Every file is read through [`crate::read::read_capped`] under one of
//! the byte caps, which reads at most the cap + 1 bytes whatever the file
//! is (a pipe, a FIFO, a device): the length its metadata gives is never
//! trusted.
//!
//! | cap | default | variable | what it bounds |
//! |---|---|---|---|
//! | [`MAX_OUTCOMES`] | 4,194,304 | `CARROT_MAX_OUTCOMES` | outcomes a Cassandra file expands to |
//! | [`MAX_ENTRY_UPDATES`] | 20,000,000 | `CARROT_MAX_ENTRY_UPDATES` | T/O/R cells a Cassandra file's wildcards touch (or 2 per cell of the model's dense T and O, up to 10^9, if more), and entries its rows hold |
//! | [`MAX_COURSE_BYTES`] | 256 MiB | `CARROT_MAX_COURSE_BYTES` | the text of one course file (its reader keeps 28 bytes per transition row, about 1 per byte; at most [`COURSE_BYTES_CEILING`]) |
//! | [`MAX_TOML_BYTES`] | 16 MiB | `CARROT_MAX_TOML_BYTES` | the text of a TOML model (its parser takes ~27 bytes per byte) |
//! | [`MAX_FILE_BYTES`] | 1 GiB | `CARROT_MAX_FILE_BYTES` | bytes read from one model file of a format without a cap of its own (.npz, .json, .POMDP, a map), a Q-table, a policy |
//! | [`MAX_EXPERIMENT_BYTES`] | 16 MiB | `CARROT_MAX_EXPERIMENT_BYTES` | the text of an experiment file (`carrot compare`) |
//! | [`MAX_METRICS_BYTES`] | 1 GiB | `CARROT_MAX_METRICS_BYTES` | bytes read from one metrics or curves file |
//! | [`MAX_METRICS_ROWS`] | 10,000,000 | `CARROT_MAX_METRICS_ROWS` | rows read from one metrics or curves file |
//! | [`carrot_core::qtable::MAX_CELLS`] | 67,108,864 | `CARROT_MAX_TABLE_CELLS` | cells of a Q-table read from a file or sized from a log |

use crate::error::FormatError;
pub use crate::error::LimitError;

/// A cap: its name, default, the variable that overrides it and what it counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cap {
    /// The constant's name, as errors and docs give it.
    pub name: &'static str,
    /// The default value.
    pub default: usize,
    /// The environment variable that overrides the default.
    pub var: &'static str,
    /// What is counted, plural (`outcomes`).
    pub what: &'static str,
}

/// Outcomes (nonzero `T x O` products) a Cassandra file may expand to.
/// Building costs about 120 bytes per outcome, so the default is about
/// 500 MB; a 4-line file (`states: 2828`, `T: * uniform`, 8 million
/// outcomes) is refused before anything is built.
pub const MAX_OUTCOMES: Cap = Cap {
    name: "MAX_OUTCOMES",
    default: 1 << 22,
    var: "CARROT_MAX_OUTCOMES",
    what: "outcomes (nonzero T x O entries)",
};

/// Cells of T, O and R that the entries of a Cassandra file may touch in
/// all (a wildcard entry touches one cell per matching row): a bound on
/// the reader's time. For a model whose dense T and O have more cells, the
/// bound scales with them ([`crate::cassandra::ENTRY_UPDATES_PER_CELL`] per
/// cell, up to [`crate::cassandra::ENTRY_UPDATES_CEILING`]), so every file
/// whose model fits reads. The entries the sparse rows hold (memory, 16 bytes
/// each) stay within this cap whatever the model's size.
pub const MAX_ENTRY_UPDATES: Cap = Cap {
    name: "MAX_ENTRY_UPDATES",
    default: 20_000_000,
    var: "CARROT_MAX_ENTRY_UPDATES",
    what: "entry updates (cells touched by T, O and R entries)",
};

/// Bytes of one course file ([`crate::course`]). The reader stages 28
/// bytes per transition row (32 with percepts; a row is written in 10 bytes
/// or more, 26 in a typical large file) and the model keeps about 24 more,
/// so a read costs about 3 bytes per byte of text besides the text itself:
/// the default (256 MiB, about 10 million rows) keeps it under 1 GB. The
/// value in force is at most [`COURSE_BYTES_CEILING`], whatever the
/// variable says.
pub const MAX_COURSE_BYTES: Cap = Cap {
    name: "MAX_COURSE_BYTES",
    default: 256 << 20,
    var: "CARROT_MAX_COURSE_BYTES",
    what: "bytes of a course file",
};

/// The most bytes a course file can have, whatever [`MAX_COURSE_BYTES`]
/// says: the reader numbers lines, rows and names in 32 bits (and names with
/// one bit of those 32 set apart), so a text stays below 2 GiB.
pub const COURSE_BYTES_CEILING: usize = (1 << 31) - 1;

/// Bytes of a TOML model. The TOML parser builds a document tree of about
/// 27 bytes per byte of text (3 KB per transition) before carrot sees it, so
/// the default (16 MiB, about 140,000 transitions) keeps a read under
/// 500 MB; `.npz` and `.json` carry large models for a fraction of that.
pub const MAX_TOML_BYTES: Cap = Cap {
    name: "MAX_TOML_BYTES",
    default: 16 << 20,
    var: "CARROT_MAX_TOML_BYTES",
    what: "bytes of TOML (write large models as .npz or .json)",
};

/// Bytes read from one file of a format without a byte cap of its own: a
/// model as `.npz`, gymnasium-json, Cassandra or a map (whose readers then
/// bound what they build by their own caps), a Q-table or a policy. The
/// largest Q-table ([`carrot_core::qtable::MAX_CELLS`] cells) takes 512 MiB
/// as `.npy` (about 1.3 GB as CSV: raise the cap for such a file).
pub const MAX_FILE_BYTES: Cap =
    Cap { name: "MAX_FILE_BYTES", default: 1 << 30, var: "CARROT_MAX_FILE_BYTES", what: "bytes of a file" };

/// Bytes of an experiment file (`carrot compare`, TOML: its parser builds
/// about 27 bytes of document per byte of text).
pub const MAX_EXPERIMENT_BYTES: Cap = Cap {
    name: "MAX_EXPERIMENT_BYTES",
    default: 16 << 20,
    var: "CARROT_MAX_EXPERIMENT_BYTES",
    what: "bytes of an experiment file",
};

/// Bytes read from one metrics or curves file ([`crate::metrics::read_metrics_file`]).
pub const MAX_METRICS_BYTES: Cap = Cap {
    name: "MAX_METRICS_BYTES",
    default: 1 << 30,
    var: "CARROT_MAX_METRICS_BYTES",
    what: "bytes of a metrics file",
};

/// Rows (episodes, or curve points) read from one metrics or curves file:
/// each costs about 72 bytes once read, so the default is about 720 MB.
pub const MAX_METRICS_ROWS: Cap = Cap {
    name: "MAX_METRICS_ROWS",
    default: 10_000_000,
    var: "CARROT_MAX_METRICS_ROWS",
    what: "rows of a metrics file",
};

/// Every cap of this crate, for docs and tests.
pub const CAPS: &[Cap] = &[
    MAX_OUTCOMES,
    MAX_ENTRY_UPDATES,
    MAX_COURSE_BYTES,
    MAX_TOML_BYTES,
    MAX_FILE_BYTES,
    MAX_EXPERIMENT_BYTES,
    MAX_METRICS_BYTES,
    MAX_METRICS_ROWS,
];

/// Which byte cap a model format's files are read under (a row of
/// [`crate::registry::FORMATS`] says).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteCap {
    /// [`MAX_COURSE_BYTES`].
    Course,
    /// [`MAX_TOML_BYTES`].
    Toml,
    /// [`MAX_FILE_BYTES`].
    File,
}

/// The caps in force for one read: the defaults, or what the environment
/// variables say ([`Limits::from_env`]), or what a caller sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// [`MAX_OUTCOMES`].
    pub outcomes: usize,
    /// [`MAX_ENTRY_UPDATES`].
    pub entry_updates: usize,
    /// [`MAX_TOML_BYTES`].
    pub toml_bytes: usize,
    /// [`MAX_COURSE_BYTES`].
    pub course_bytes: usize,
    /// [`MAX_FILE_BYTES`].
    pub file_bytes: usize,
}

impl Default for Limits {
    /// The defaults of the constants, whatever the environment says.
    fn default() -> Limits {
        Limits {
            outcomes: MAX_OUTCOMES.default,
            entry_updates: MAX_ENTRY_UPDATES.default,
            toml_bytes: MAX_TOML_BYTES.default,
            course_bytes: MAX_COURSE_BYTES.default,
            file_bytes: MAX_FILE_BYTES.default,
        }
    }
}

impl Limits {
    /// The byte cap of a format, and its value in force; a file whose
    /// format is not known before it is read (`None`) is read under
    /// [`MAX_FILE_BYTES`], and then its format's own cap applies to its text.
    pub fn bytes_for(&self, cap: Option<ByteCap>) -> (Cap, usize) {
        match cap {
            Some(ByteCap::Course) => (MAX_COURSE_BYTES, self.course_bytes.min(COURSE_BYTES_CEILING)),
            Some(ByteCap::Toml) => (MAX_TOML_BYTES, self.toml_bytes),
            Some(ByteCap::File) | None => (MAX_FILE_BYTES, self.file_bytes),
        }
    }

    /// The defaults, overridden by the environment variables that are set.
    pub fn from_env() -> Limits {
        Limits {
            outcomes: MAX_OUTCOMES.value(),
            entry_updates: MAX_ENTRY_UPDATES.value(),
            toml_bytes: MAX_TOML_BYTES.value(),
            course_bytes: MAX_COURSE_BYTES.value(),
            file_bytes: MAX_FILE_BYTES.value(),
        }
    }
}

impl Cap {
    /// The value in force: the variable when it holds a number, else the default.
    pub fn value(&self) -> usize {
        std::env::var(self.var).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(self.default)
    }

    /// `found` if within the cap, else the error for `file`.
    pub fn check(&self, found: usize, file: &str) -> Result<usize, FormatError> {
        self.check_against(found, self.value(), file)
    }

    /// [`Cap::check`] against a value already read.
    pub fn check_against(&self, found: usize, limit: usize, file: &str) -> Result<usize, FormatError> {
        if found <= limit {
            return Ok(found);
        }
        Err(FormatError::limit(file, LimitError { name: self.name, what: self.what, limit, found, var: self.var }))
    }
}

/// What a read may be told beyond the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// States to treat as terminal (`--terminal`): names or indices. Only
    /// formats whose row says [`crate::registry::Expresses::terminal_option`] take them.
    pub terminal: Vec<String>,
    /// The caps in force.
    pub limits: Limits,
}

impl Default for ReadOptions {
    /// No terminal states, the caps of [`Limits::from_env`].
    fn default() -> ReadOptions {
        ReadOptions { terminal: Vec::new(), limits: Limits::from_env() }
    }
}
