//! [`PlotError`]: why a picture or a report failed.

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
    /// A file name whose extension names no picture format (the name as given).
    #[error("{0}: name a .svg or .png file")]
    UnknownImageFormat(String),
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
