//! Pictures of carrot's results.
//!
//! * [`figure`]: learning curves, schedules, value and visit heatmaps on
//!   grids and Q-table heatmaps, drawn with plotters as SVG or PNG.
//! * [`term`]: coloured terminal renderings (Q-tables with the greedy
//!   action highlighted, policy maps, values per cell) that follow
//!   `NO_COLOR` and `--color auto|always|never`.
//! * [`drone`]: a drone's route over its city (coloured by battery), its
//!   altitude profile, and the city with the drone as terminal text.
//! * [`html`]: a self-contained HTML report (inline SVG and CSS, nothing
//!   fetched) with a summary row per submission.
//! * [`read`]: metrics files and aggregated curves files (read by carrot-formats) as curves.
//! * [`data`]: the plain data drawn: per-episode metrics and curves.
//!
//! Nothing here prints or touches files except [`read::read_path`]; the
//! caller decides where bytes go.

pub mod colour;
pub mod compose;
pub mod data;
pub mod drone;
pub mod error;
pub mod figure;
pub mod grid;
pub mod html;
pub mod read;
pub mod record;
pub mod term;

pub use data::{Band, Curve, EpisodeMetrics, Field};
pub use error::PlotError;
pub use figure::{render, Figure, GridHeatmap, ImageFormat, LinePlot, PlotLimits, TableHeatmap};
pub use grid::PolicyView;
pub use record::{MetricsRecorder, VisitCounter};
