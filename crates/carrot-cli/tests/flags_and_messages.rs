//! Flags that take negative numbers, and messages that name what a user can change.

mod util;

use util::{carrot, stderr, tmp};

#[test]
fn a_negative_discount_is_read_as_a_value_and_refused_by_its_range_check() {
    for args in [
        vec!["solve", "delivery-grid", "--discount", "-0.5"],
        vec!["learn", "delivery-grid", "--gamma", "-0.5", "--episodes", "1"],
    ] {
        let o = carrot(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: read as a flag: {err}");
        assert!(err.contains("-0.5"), "{args:?}: {err}");
    }
}

#[test]
fn a_cap_no_flag_raises_is_named_by_the_environment_variable_that_raises_it() {
    let dir = tmp();
    let program = dir.path().join("wide.py");
    std::fs::write(
        &program,
        "import json, sys\nfor line in sys.stdin:\n    op = json.loads(line)['op']\n    out = {'protocol': 1, 'states': 2, 'actions': 70000} if op == 'spec' else {'state': 0}\n    sys.stdout.write(json.dumps(out) + '\\n'); sys.stdout.flush()\n",
    )
    .unwrap();
    let cmd = format!("python3 {}", program.display());
    let o = carrot(&["learn", "--env-cmd", &cmd, "--episodes", "1"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("raise it with the environment variable CARROT_ENV_MAX_ACTIONS"), "{err}");
    assert!(!err.contains("Limits::"), "{err}");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["learn", "--env-cmd", &cmd, "--episodes", "1"])
        .env("CARROT_ENV_MAX_ACTIONS", "100000")
        .output()
        .unwrap();
    assert!(!stderr(&o).contains("CARROT_ENV_MAX_ACTIONS"), "raised by the variable: {}", stderr(&o));
}

#[test]
fn a_learner_flag_the_run_does_not_read_is_refused_with_the_reason() {
    for (args, says) in [
        (vec!["--lambda", "0.8"], "--lambda is read only by sarsa-lambda, q-lambda, not by q-learning"),
        (vec!["--epsilon", "exp:1:0.9:0.1", "--epsilon-decay", "0.5"], "epsilon exp:1:0.9:0.1 is a whole schedule"),
        (vec!["--exploration", "ucb", "--temperature", "0.5"], "--temperature is read only when exploring by softmax"),
        (
            vec!["--algorithm", "sarsa", "--planning-steps", "3"],
            "--planning-steps is read only by dyna-q, not by sarsa",
        ),
    ] {
        let o = carrot(&[&["learn", "delivery-grid", "--episodes", "1"][..], &args].concat());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    // a bare number with a decay is the decay's eps0, as before
    let o = carrot(&["learn", "delivery-grid", "--episodes", "1", "--epsilon", "0.5", "--epsilon-decay", "0.9"]);
    assert!(o.status.success(), "{}", stderr(&o));
}
