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

#[test]
fn check_with_rewards_honours_terminal() {
    let d = tmp();
    let (t, r) = (path(&d, "trans.txt"), path(&d, "r.txt"));
    // three states in a chain; state 2 has no rows, so it must be terminal
    std::fs::write(&t, "0 0 1 0 1\n1 0 2 0 1\n").unwrap();
    std::fs::write(&r, "0 0\n1 0\n2 10\n").unwrap();
    fails(&["check", &t, "--rewards", &r], 3, "expected transition rows for every (state, action)");
    let v = util::json(&["check", &t, "--rewards", &r, "--terminal", "2", "--json"]);
    assert_eq!(v["terminal_states"], 1, "{v}");
    let out = util::ok(&["check", &t, "--rewards", &r, "--terminal", "2"]);
    assert!(out.contains("terminals    1\n"), "{out}");
    // a file that declares its own terminal states as well: the declaration is given twice
    std::fs::write(&t, "terminal: 2\n0 0 1 0 1\n1 0 2 0 1\n").unwrap();
    fails(&["check", &t, "--rewards", &r, "--terminal", "2"], 3, "`terminal:` is declared twice");
}

#[test]
fn terminal_is_refused_for_formats_that_declare_their_own() {
    let d = tmp();
    let f = path(&d, "m.toml");
    std::fs::write(&f, "states = [\"a\"]\nactions = [\"x\"]\nterminal = [\"a\"]\n").unwrap();
    fails(&["check", &f, "--terminal", "a"], 2, "--terminal applies to the cassandra and course formats");
}

#[test]
fn generated_npz_models_check_and_solve_like_their_toml_twins() {
    let d = tmp();
    let (z, t) = (path(&d, "big.npz"), path(&d, "big.toml"));
    let gen = ["generate", "random", "--states", "50", "--actions", "3", "--successors", "4", "--seed", "2"];
    util::ok(&[&gen[..], &["--out", &z]].concat());
    util::ok(&[&gen[..], &["--out", &t]].concat());
    let c = util::json(&["check", &z, "--json"]);
    assert_eq!(
        (c["states"].as_u64(), c["actions"].as_u64(), c["transitions"].as_u64()),
        (Some(50), Some(3), Some(600))
    );
    assert_eq!(c["discount"], 0.95);
    let a = util::json(&["solve", &z, "--json"]);
    let b = util::json(&["solve", &t, "--json"]);
    assert_eq!(a["values"], b["values"]);
    // a compressed archive is a clear error
    let mut bytes = std::fs::read(&z).unwrap();
    let n = bytes.len();
    let cd = u32::from_le_bytes(bytes[n - 6..n - 2].try_into().unwrap()) as usize;
    bytes[cd + 10] = 8;
    std::fs::write(&z, bytes).unwrap();
    fails(&["check", &z], 3, "is compressed (numpy.savez_compressed)");
}

#[test]
fn export_writes_every_registry_writer_that_reads_back() {
    let d = tmp();
    let formats =
        [("course", "course"), ("toml", "toml"), ("gymnasium-json", "json"), ("cassandra", "mdp"), ("npz", "npz")];
    for (format, ext) in formats {
        let f = path(&d, &format!("m.{ext}"));
        // the formats that cannot say the grid's discount or names are told to leave them out
        util::ok(&["export", "delivery-grid", "--format", format, "--drop", "discount,names", "--out", &f]);
        let c = util::json(&["check", &f, "--json"]);
        assert_eq!(c["states"], 9, "{format}: {c}");
    }
}

#[test]
fn learn_from_logs_with_absurd_indices_in_any_column_fails_cleanly() {
    let d = tmp();
    let out = path(&d, "q.csv");
    let header = "episode,t,state,action,reward,next_state,percept,terminated,truncated,text\n";
    let rows = [
        "0,0,0,2000000000,1,0,,true,false,\n",
        "0,0,0,0,1,2000000000,,true,false,\n",
        "0,0,4294967294,0,1,0,,true,false,\n",
        "0,0,70000,1000,1,0,,true,false,\n",
    ];
    for (i, row) in rows.iter().enumerate() {
        let log = path(&d, &format!("log{i}.csv"));
        std::fs::write(&log, format!("{header}{row}")).unwrap();
        for method in ["batch", "model"] {
            fails(&["learn", "--from", &log, "--offline", method, "--out", &out], 3, "too large a table");
        }
    }
    assert!(!std::path::Path::new(&out).exists());
}

#[test]
fn export_of_a_binary_format_to_standard_output_is_a_usage_error() {
    fails(
        &["export", "delivery-grid", "--format", "npz", "--drop", "names"],
        2,
        "the npz format is binary: give --out FILE",
    );
}
