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
//!
//! A learning curve, its rolling mean over 10 episodes, as SVG (PNG is the
//! same call with [`ImageFormat::Png`]):
//!
//! ```
//! use carrot_plot::{render, Curve, ImageFormat, LinePlot, PlotLimits};
//!
//! let returns: Vec<f64> = (0..200).map(|e| -10.0 + 10.0 * (1.0 - (-(e as f64) / 40.0).exp())).collect();
//! let curve = Curve::new("q-learning", returns).rolling(10);
//! let plot = LinePlot::new("corridor", "return per episode (sum of rewards)", vec![curve]);
//! let svg = String::from_utf8(render(&plot, ImageFormat::Svg, None, &PlotLimits::default())?)?;
//! assert!(svg.starts_with("<svg") && svg.contains("q-learning") && svg.contains("corridor"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `crates/carrot-plot/examples/sample_report.rs` draws every kind of
//! picture and the HTML report from a few runs on FrozenLake
//! (`cargo run -p carrot-plot --example sample_report -- OUT-DIR`; CI opens
//! the report in a browser).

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
