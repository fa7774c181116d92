//! [`PlotError`]: why a picture, a report or a metrics file failed.

use std::error::Error as StdError;

/// Why drawing, encoding or reading failed.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing library failed (a backend error, carried as the source).
    #[error("drawing failed: {0}")]
    Draw(#[source] Box<dyn StdError + Send + Sync + 'static>),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// The picture would be larger than a limit.
    #[error("a {width}x{height} picture is larger than the limit of {max} pixels a side (PlotLimits::max_side)")]
    TooLarge {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The limit.
        max: u32,
    },
    /// More of something than a limit allows.
    #[error("{what}: {found} is more than the limit of {max} ({setting})")]
    OverLimit {
        /// What was counted.
        what: &'static str,
        /// How many there were.
        found: usize,
        /// The limit.
        max: usize,
        /// The setting that raises it.
        setting: &'static str,
    },
    /// Nothing to draw.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
    /// Inputs whose lengths disagree.
    #[error("{what}: expected {expected} values, found {found}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
}

impl PlotError {
    /// Wrap a drawing-library error.
    pub(crate) fn draw<E: StdError + Send + Sync + 'static>(e: E) -> PlotError {
        PlotError::Draw(Box::new(e))
    }
}

/// Why a metrics or curves file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Reading failed.
    #[error("reading failed: {0}")]
    Io(#[from] std::io::Error),
    /// A CSV record is malformed (the csv error carries the line).
    #[error("bad CSV: {0}")]
    Csv(#[from] csv::Error),
    /// A JSON line is malformed.
    #[error("line {line}: bad JSON: {source}")]
    Json {
        /// 1-based line number.
        line: u64,
        /// The parse error.
        #[source]
        source: serde_json::Error,
    },
    /// The CSV header lacks a column.
    #[error("the header has no column `{0}`")]
    MissingColumn(&'static str),
    /// A field could not be parsed.
    #[error("line {line}: column `{column}`: cannot read {value:?} as {expected}")]
    Field {
        /// 1-based line number.
        line: u64,
        /// The column.
        column: &'static str,
        /// The text found.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// More data than a limit allows.
    #[error("{what}: more than the limit of {max} ({setting})")]
    OverLimit {
        /// What was counted.
        what: &'static str,
        /// The limit.
        max: u64,
        /// The setting that raises it.
        setting: &'static str,
    },
    /// The format of a file could not be told from its name.
    #[error("cannot tell the format of {0:?}: name it .csv or .jsonl")]
    UnknownFormat(String),
}
