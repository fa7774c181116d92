//! Hostile environment programs and servers: every cap and every deadline holds.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::thread;
use std::time::{Duration, Instant};

use carrot_core::Env;
use carrot_remote::{Limits, RemoteEnv, RemoteError};
use common::{program, within, TIMEOUT};

/// `f()` and how long it took (the time to drop what `f` used is not counted).
fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration) {
    let start = Instant::now();
    let v = f();
    (v, start.elapsed())
}

fn hostile(mode: &str) -> String {
    program("hostile_env.py", mode)
}

#[test]
fn a_spec_declaring_four_billion_states_is_refused_naming_the_cap_and_how_to_raise_it() {
    let e = RemoteEnv::spawn(&hostile("huge-states"), TIMEOUT).unwrap_err();
    assert!(matches!(e, RemoteError::Spec { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        r#"the request {"op":"spec"} got a spec that is refused: it declares 4000000000 states, more than the cap of 16777216 (max_states); raise it with --env-max-states: "{\"protocol\": 1, \"states\": 4000000000, \"actions\": 2}""#
    );
    // The cap is the reason: raised, the same spec is taken (and nothing is
    // allocated for it here; a learner sizes its table from it).
    let raised = Limits::with_max_states(5_000_000_000);
    let env = RemoteEnv::spawn_with(&hostile("huge-states"), TIMEOUT, raised).unwrap();
    assert_eq!(env.spec().states, Some(4_000_000_000));
}

#[test]
fn a_spec_whose_counts_pass_but_whose_q_table_is_too_large_is_refused() {
    let e = RemoteEnv::spawn(&hostile("huge-table"), TIMEOUT).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains(
            "it implies 16777216 rows × 65536 actions = 1099511627776 Q-table cells, more than the cap of \
             268435456 (max_cells); raise it with --env-max-states (it allows 16 cells per state)"
        ),
        "{msg}"
    );
}

#[test]
fn a_spec_name_with_a_terminal_escape_code_is_refused_and_the_error_is_escaped() {
    let e = RemoteEnv::spawn(&hostile("escape-names"), TIMEOUT).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(r#"`action_names[0]` contains a control character, which would reach the terminal raw: "\u{1b}[2J\u{1b}[31mleft""#), "{msg}");
    assert!(!msg.contains('\u{1b}'), "the error itself carries no escape code: {msg:?}");
}

#[test]
fn a_program_flooding_one_megabyte_replies_queues_at_most_one_reply() {
    let limits = Limits { max_reply_line: 2 << 20, ..Limits::default() };
    let mut env = RemoteEnv::spawn_with(&hostile("flood"), TIMEOUT, limits).unwrap();
    env.reset_seeded(None).unwrap();
    for _ in 0..3 {
        env.step_action(1).unwrap();
    }
    // Give a reader that ran ahead (the bug) time to queue the flood: 8 MB per request.
    thread::sleep(Duration::from_millis(300));
    env.step_action(1).unwrap();
    let peak = env.peak_queued_bytes();
    eprintln!("peak queued bytes under the flood: {peak}");
    assert!(peak >= 1 << 20, "the flood's replies came through the queue ({peak} bytes)");
    assert!(peak <= limits.max_reply_line, "at most one reply line is queued: {peak} bytes");
}

#[test]
fn a_program_trickling_its_reply_times_out_within_twice_the_timeout() {
    let mut env = RemoteEnv::spawn(&hostile("trickle"), TIMEOUT).unwrap();
    let timeout = Duration::from_millis(500);
    env.set_timeout(timeout);
    let ((e, took), _) = within(4 * timeout, move || timed(|| env.reset_seeded(None).unwrap_err()));
    assert!(matches!(e, RemoteError::Timeout { .. }), "{e}");
    eprintln!("a trickling program timed out after {took:?} (timeout {timeout:?})");
    assert!(took < 2 * timeout, "the deadline took {took:?}");
}

#[test]
fn a_tcp_server_trickling_a_byte_every_half_second_times_out_within_twice_the_timeout() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        s.write_all(b"{\"protocol\":1,\"states\":5,\"actions\":2}\n").unwrap();
        line.clear();
        r.read_line(&mut line).unwrap();
        for b in b"{\"state\": 0, \"info\": {\"slow\": true}}\n" {
            if s.write_all(&[*b]).is_err() {
                return;
            }
            thread::sleep(Duration::from_millis(500));
        }
    });
    let mut env = RemoteEnv::connect(&addr, TIMEOUT).unwrap();
    let timeout = Duration::from_secs(1);
    env.set_timeout(timeout);
    let ((e, took), _) = within(4 * timeout, move || timed(|| env.reset_seeded(Some(1)).unwrap_err()));
    assert_eq!(e.to_string(), r#"the request {"op":"reset","seed":1} got no reply within 1 s"#);
    eprintln!("a trickling server timed out after {took:?} (timeout {timeout:?})");
    assert!(took < 2 * timeout, "the deadline took {took:?}");
}

#[test]
fn a_program_that_stops_reading_its_stdin_gets_a_write_deadline_within_twice_the_timeout() {
    let mut env = RemoteEnv::spawn(&hostile("no-read"), TIMEOUT).unwrap();
    let timeout = Duration::from_millis(500);
    env.set_timeout(timeout);
    let ((e, took), _) = within(4 * timeout, move || timed(|| env.reset_seeded(None).unwrap_err()));
    assert_eq!(
        e.to_string(),
        r#"the request {"op":"reset"} could not be sent within 0.500 s: the environment is not reading its input"#
    );
    eprintln!("a program not reading its stdin timed out after {took:?} (timeout {timeout:?})");
    assert!(took < 2 * timeout, "the deadline took {took:?}");
}

fn alive(pid: u32) -> bool {
    // A zombie (state Z) is dead: it only waits to be reaped by its new parent.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| !rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

fn wait_dead(pid: u32, bound: Duration) -> bool {
    let deadline = Instant::now() + bound;
    while Instant::now() < deadline {
        if !alive(pid) {
            return true;
        }
        thread::sleep(Duration::from_millis(10));
    }
    !alive(pid)
}

/// Start a program through `bash -c` that leaves a `sleep` behind; its pid.
fn with_grandchild(tag: &str) -> (RemoteEnv, u32) {
    let pidfile = std::env::temp_dir().join(format!("carrot-grandchild-{}-{tag}.pid", std::process::id()));
    let cmd = format!("bash -c 'sleep 300 & echo $! > {}; exec {}'", pidfile.display(), program("fault_env.py", "ok"));
    let env = RemoteEnv::spawn(&cmd, TIMEOUT).unwrap();
    let pid: u32 = std::fs::read_to_string(&pidfile).unwrap().trim().parse().unwrap();
    let _ = std::fs::remove_file(&pidfile);
    assert!(alive(pid), "the grandchild runs");
    (env, pid)
}

#[test]
fn a_bash_grandchild_is_killed_with_the_programs_process_group() {
    let (env, pid) = with_grandchild("drop");
    drop(env);
    assert!(wait_dead(pid, Duration::from_secs(2)), "the grandchild {pid} outlived the environment");

    // Also when the program says goodbye and exits by itself.
    let (env, pid) = with_grandchild("close");
    env.close().unwrap();
    assert!(wait_dead(pid, Duration::from_secs(2)), "the grandchild {pid} outlived a closed environment");
}
