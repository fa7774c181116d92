//! Built-in environments and the registry of their names.

pub mod generate;
pub mod gym;
