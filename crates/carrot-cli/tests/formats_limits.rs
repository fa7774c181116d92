//! Tiny files that describe huge or empty tables, models and logs: each is
//! a clear error with its exit code (3, an invalid input), never a panic or
//! an abort, and formats read back what carrot writes.

mod util;

use util::{fails, path, tmp};

/// A well-formed `.npy` header of float64 and `shape`, padded to 128 bytes, with no data.
fn npy(shape: &str) -> Vec<u8> {
    let mut dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    v.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    v.extend_from_slice(dict.as_bytes());
    v
}

#[test]
fn show_refuses_an_npy_table_without_actions() {
    let d = tmp();
    let f = path(&d, "q.npy");
    std::fs::write(&f, npy("(4, 0)")).unwrap();
    fails(&["show", &f], 3, "a Q-table needs at least one action, found 4 states x 0 actions");
}

#[test]
fn show_refuses_a_json_table_with_an_empty_action_list() {
    let d = tmp();
    let f = path(&d, "q.json");
    std::fs::write(&f, "{\"states\": [\"a\"], \"actions\": [], \"q\": [[]]}").unwrap();
    fails(&["show", &f], 3, "a Q-table needs at least one action");
}

#[test]
fn show_refuses_an_npy_shaped_zero_by_u64_max_without_overflowing() {
    let d = tmp();
    let f = path(&d, "q.npy");
    std::fs::write(&f, npy("(0, 18446744073709551615)")).unwrap();
    fails(&["show", &f], 3, "raise it with CARROT_MAX_TABLE_CELLS=N");
}

#[test]
fn show_refuses_a_128_byte_npy_shaped_a_billion_by_zero_without_allocating() {
    let d = tmp();
    let f = path(&d, "q.npy");
    let bytes = npy("(1000000000, 0)");
    assert_eq!(bytes.len(), 128);
    std::fs::write(&f, bytes).unwrap();
    fails(&["show", &f], 3, "found 1000000000 states x 0 actions");
}

#[test]
fn learn_from_a_log_naming_state_two_billion_is_refused_before_sizing_tables() {
    let d = tmp();
    let log = path(&d, "log.csv");
    std::fs::write(
        &log,
        "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n\
         0,0,2000000000,0,1,0,,true,false,\n",
    )
    .unwrap();
    let out = path(&d, "q.csv");
    for method in ["batch", "model"] {
        fails(&["learn", "--from", &log, "--offline", method, "--out", &out], 3, "too large a table");
    }
    assert!(!std::path::Path::new(&out).exists());
}
