//! Every file carrot reads or writes. This is the only crate that parses.

pub mod cassandra;
pub mod gym_json;
pub mod transitions;
