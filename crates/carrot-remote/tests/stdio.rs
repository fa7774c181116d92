//! Driving environment programs over stdin/stdout.

use std::time::Duration;

use carrot_core::{seeded, Env, Mdp, MdpBuilder, MdpEnv, OutcomeSpec};
use carrot_remote::{RemoteEnv, RemoteError};

fn root() -> String {
    format!("{}/../..", env!("CARGO_MANIFEST_DIR"))
}

fn program(rel: &str) -> String {
    format!("python3 {}/{rel}", root())
}

fn fault(mode: &str) -> String {
    format!("python3 {}/tests/programs/fault_env.py {mode}", env!("CARGO_MANIFEST_DIR"))
}

/// The corridor of `python/examples/corridor_env.py`, built in Rust.
pub fn corridor(n: usize) -> Mdp {
    let mut b = MdpBuilder::new(n, 2);
    for s in 0..n - 1 {
        for (a, next) in [(0, s.saturating_sub(1)), (1, s + 1)] {
            let reward = if next == n - 1 { 10.0 } else { -1.0 };
            b.outcome(s, a, OutcomeSpec::new(next, 1.0, reward));
        }
    }
    b.terminal(n - 1)
        .discount(0.9)
        .state_names((0..n).map(|i| format!("c{i}")).collect())
        .action_names(vec!["left".into(), "right".into()]);
    b.build().unwrap()
}

const TIMEOUT: Duration = Duration::from_secs(10);

#[test]
fn a_python_program_gives_the_same_steps_as_the_model_in_process() {
    let mdp = corridor(5);
    let mut remote = RemoteEnv::spawn(&program("python/examples/corridor_env.py 5"), TIMEOUT).unwrap();
    assert_eq!(remote.spec(), MdpEnv::new(&mdp).spec());
    let mut local = MdpEnv::timed(&mdp);
    let (mut r1, mut r2) = (seeded(1), seeded(1));
    let script = [1, 0, 0, 1, 1, 1, 0, 1, 1];
    for _episode in 0..2 {
        assert_eq!(remote.reset(&mut r1).unwrap(), local.reset(&mut r2).unwrap());
        for &a in &script {
            let (x, y) = (remote.step(a, &mut r1).unwrap(), local.step(a, &mut r2).unwrap());
            assert_eq!(x, y);
            if x.terminated {
                break;
            }
        }
    }
    // Past the end of the episode the program refuses, with a documented code.
    match remote.step_action(1) {
        Err(RemoteError::Reply { code, request, .. }) => {
            assert_eq!(code, "episode_over");
            assert_eq!(request, r#"{"op":"step","action":1}"#);
        }
        other => panic!("{other:?}"),
    }
    let model = remote.model().unwrap().expect("the corridor has a model");
    for s in 0..4 {
        for a in 0..2 {
            let got: Vec<_> = model.outcomes(s, a).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
            let want: Vec<_> = mdp.outcomes(s, a).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
            assert_eq!(got, want, "({s}, {a})");
        }
    }
    remote.close().unwrap();
}

#[test]
fn the_python_personality_is_the_built_in_one() {
    let builtin = carrot_envs::personality::personality();
    let mut remote = RemoteEnv::spawn(&program("python/examples/personality_env.py"), TIMEOUT).unwrap();
    assert_eq!(remote.spec(), MdpEnv::new(&builtin).spec());
    let model = remote.model().unwrap().unwrap();
    for s in 0..4 {
        for a in 0..4 {
            let got: Vec<_> = model.outcomes(s, a).map(|o| (o.next, o.prob, o.reward)).collect();
            let want: Vec<_> = builtin.outcomes(s, a).map(|o| (o.next, o.prob, o.reward)).collect();
            assert_eq!(got, want, "({s}, {a})");
        }
    }
    let mut rng = seeded(3);
    let r = remote.reset(&mut rng).unwrap();
    assert_eq!((r.state, r.percept), (0, Some(0)));
    let s = remote.step(0, &mut rng).unwrap();
    let texts: Vec<&str> = builtin.outcomes(0, 0).map(|o| o.text).collect();
    assert!(texts.contains(&remote.text()), "{:?} is one of smile's texts", remote.text());
    assert!(s.percept.is_some());
}

#[test]
fn a_crash_mid_episode_names_the_request_the_status_and_the_stderr() {
    let mut env = RemoteEnv::spawn(&fault("crash"), TIMEOUT).unwrap();
    env.reset_seeded(Some(1)).unwrap();
    env.step_action(1).unwrap();
    let e = env.step_action(1).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, RemoteError::Exited { .. }), "{msg}");
    assert!(msg.contains(r#"before it answered the request {"op":"step","action":1}"#), "{msg}");
    assert!(msg.contains("exit status: 3"), "{msg}");
    assert!(msg.contains("ZeroDivisionError: division by zero"), "{msg}");
    // Every later call says the environment is unusable.
    assert!(matches!(env.reset_seeded(None), Err(RemoteError::Broken(_))));
}

#[test]
fn non_json_output_is_quoted() {
    let mut env = RemoteEnv::spawn(&fault("garbage"), TIMEOUT).unwrap();
    env.reset_seeded(None).unwrap();
    env.step_action(1).unwrap();
    let msg = env.step_action(1).unwrap_err().to_string();
    assert!(msg.starts_with(r#"the request {"op":"step","action":1} got a reply that is not JSON"#), "{msg}");
    assert!(msg.ends_with(r#": "Step 2: moving right!""#), "{msg}");
}

#[test]
fn a_hanging_program_times_out() {
    let mut env = RemoteEnv::spawn(&fault("hang"), TIMEOUT).unwrap();
    env.set_timeout(Duration::from_millis(300));
    env.reset_seeded(None).unwrap();
    env.step_action(1).unwrap();
    let msg = env.step_action(0).unwrap_err().to_string();
    assert_eq!(msg, r#"the request {"op":"step","action":0} got no reply within 0.300 s"#);
    // Dropping kills the hanging program instead of waiting for it.
}

#[test]
fn spec_violations_are_named() {
    let mut env = RemoteEnv::spawn(&fault("bad-state"), TIMEOUT).unwrap();
    assert_eq!(env.spec().states, Some(5), "unknown spec fields are ignored");
    env.reset_seeded(None).unwrap();
    env.step_action(1).unwrap();
    let msg = env.step_action(1).unwrap_err().to_string();
    assert!(msg.contains("state 99 is out of range: the spec has states 0..5"), "{msg}");
    assert!(msg.contains(r#""{\"state\": 99, "#), "the reply is quoted: {msg}");

    let mut env = RemoteEnv::spawn(&fault("no-reward"), TIMEOUT).unwrap();
    env.reset_seeded(None).unwrap();
    env.step_action(1).unwrap();
    let msg = env.step_action(1).unwrap_err().to_string();
    assert!(msg.contains("breaks the protocol: missing field `reward`"), "{msg}");

    let mut env = RemoteEnv::spawn(&fault("ok"), TIMEOUT).unwrap();
    env.reset_seeded(None).unwrap();
    let msg = env.step_action(2).unwrap_err().to_string();
    assert_eq!(msg, "action 2 is out of range: the environment's spec has actions 0..2");
    env.step_action(1).unwrap();
}

#[test]
fn a_missing_program_or_bad_command_is_reported() {
    let e = RemoteEnv::spawn("/nonexistent/env-program --x", TIMEOUT).unwrap_err();
    assert!(e.to_string().starts_with("cannot start the environment program `/nonexistent/env-program --x`"), "{e}");
    let e = RemoteEnv::spawn("python3 'unterminated", TIMEOUT).unwrap_err();
    assert!(matches!(e, RemoteError::BadCommand { .. }), "{e}");
    // A program that exits at once: the spec request names it.
    let e = RemoteEnv::spawn("python3 -c 'import sys; sys.exit(2)'", TIMEOUT).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(r#"exited (exit status: 2) before it answered the request {"op":"spec"}"#), "{msg}");
}

#[test]
fn an_environment_that_cannot_count_its_states_says_null() {
    let mut env = RemoteEnv::spawn(&fault("uncounted"), TIMEOUT).unwrap();
    assert_eq!(env.spec().states, None);
    assert_eq!(env.spec_reply().discount, None);
    assert_eq!(env.spec().discount, 1.0, "an absent discount is 1");
    env.reset_seeded(None).unwrap();
    assert_eq!(env.step_action(1).unwrap().state, 1);
}
