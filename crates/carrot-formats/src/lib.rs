//! Every file carrot reads or writes. This is the only crate that parses.
//!
//! A model format is a row of [`FORMATS`]: found by extension or by content
//! ([`detect()`]), read into a [`carrot_core::Mdp`] ([`load_model`], or
//! [`load::parse_model`] from text) and written back ([`registry::write_model`],
//! atomically, or [`registry::to_bytes`]). A parse error says where and what:
//!
//! ```
//! use carrot_formats::{load::parse_model, registry};
//!
//! let map = "name: corridor\nS . . G\n";
//! let grid = registry::by_name("grid").unwrap();
//! let m = parse_model(map, "corridor.map", grid)?;
//! assert_eq!((m.num_states(), m.num_actions()), (4, 4));
//!
//! // the same model as TOML, which reads back to the same bytes
//! let toml = registry::by_name("toml").unwrap();
//! let text = registry::to_bytes(&m, toml, "corridor.toml")?;
//! assert_eq!(registry::detect_bytes(&text).map(|f| f.name), Some("toml"));
//! let again = parse_model(std::str::from_utf8(&text)?, "corridor.toml", toml)?;
//! assert_eq!(registry::to_bytes(&again, toml, "corridor.toml")?, text);
//!
//! // a bad cell names its line and column
//! let e = parse_model("S . ? G\n", "bad.map", grid).unwrap_err();
//! assert_eq!((e.file.as_str(), e.line, e.column), ("bad.map", Some(1), Some(5)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod alpha;
pub mod atomic;
pub mod cassandra;
pub mod course;
pub mod detect;
pub mod error;
pub mod grid;
pub mod gym_json;
pub mod limits;
pub mod load;
pub mod metrics;
mod npy;
pub mod npz;
mod npz_writer;
pub mod policy_io;
mod policy_text;
mod qtable_csv;
pub mod qtable_io;
mod qtable_json;
pub mod read;
pub mod registry;
mod text;
pub mod toml_format;
pub mod transitions;
pub mod values;

pub use error::{ErrorKind, FormatError};
pub use load::{load_model, load_model_pair, load_model_pair_with, load_model_with, ReadOptions};
pub use registry::{detect, Format, ModelFormat, FORMATS};
