//! Every file carrot reads or writes. This is the only crate that parses.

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
