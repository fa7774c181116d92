//! Caps are checked before anything is staged: a built-in asked for more
//! pairs than the cap, or for more memory than the process may use (under
//! an address-space limit), is refused with a clear error, never an abort.

mod util;

use std::process::Command;

use util::fails;

#[test]
fn forest_past_the_pairs_cap_is_refused_before_its_names_are_made() {
    fails(&["check", "forest:states=200000000"], 2, "is more than the cap of 134217728 pairs (MAX_PAIRS)");
}

#[test]
fn a_random_model_of_no_states_says_so() {
    fails(&["check", "random:states=0"], 2, "a model needs at least one state and one action (found 0 states");
}

/// `carrot args` under `prlimit --as=2000000000` (2 GB of address space).
fn under_two_gigabytes(args: &[&str]) -> std::process::Output {
    Command::new("prlimit")
        .arg("--as=2000000000")
        .arg(env!("CARGO_BIN_EXE_carrot"))
        .args(args)
        .output()
        .expect("prlimit (util-linux) runs")
}

#[test]
fn a_model_at_the_pairs_cap_is_refused_under_an_address_space_limit() {
    for spec in ["random:states=134217728,actions=1,successors=1", "forest:states=60000000"] {
        let o = under_two_gigabytes(&["check", spec]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{spec}: {err}");
        assert!(err.contains("of memory, and the process may use"), "{spec}: {err}");
    }
}
