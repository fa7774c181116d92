//! Ctrl-C and SIGTERM: what an interrupted command leaves behind.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run carrot")
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".carrot-partial-"))
        .collect()
}

/// Wait (at most 60 s) until a temporary file is being written in `dir`.
fn wait_for_partial(child: &mut Child, dir: &Path) {
    let start = Instant::now();
    while partials(dir).is_empty() {
        assert!(child.try_wait().unwrap().is_none(), "carrot ended before it started writing");
        assert!(start.elapsed() < Duration::from_secs(60), "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
}

/// Wait (at most 10 s) for the exit code.
fn exit_code(child: &mut Child) -> Option<i32> {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return st.code();
        }
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("carrot did not exit within 10 s of the signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn sigterm_while_sampling_exits_130_and_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let mut child = spawn(&["sample", "grid4x4", "--episodes", "100000000", "--out", out.to_str().unwrap()]);
    wait_for_partial(&mut child, dir.path());
    signal(&child, "TERM");
    assert_eq!(exit_code(&mut child), Some(130));
    assert_eq!(partials(dir.path()), Vec::<String>::new());
    assert!(!out.exists(), "an interrupted sample is not a finished file");
}

#[test]
fn a_second_interrupt_during_learning_exits_130_and_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("m.csv");
    let out = dir.path().join("q.csv");
    let mut child = spawn(&[
        "learn",
        // No terminal state and a long time limit: the episode in progress outlasts both signals.
        "personality",
        "--time-limit",
        "2000000000",
        "--episodes",
        "10",
        "--progress",
        "none",
        "--metrics",
        metrics.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    wait_for_partial(&mut child, dir.path());
    // The first stops the episode in progress (within 1,024 steps); the
    // second, sent at once, exits at once: either way, 130 and no partial file.
    signal(&child, "INT");
    signal(&child, "INT");
    let code = exit_code(&mut child);
    assert_eq!(code, Some(130));
    assert_eq!(partials(dir.path()), Vec::<String>::new());
    assert!(!out.exists() && !metrics.exists(), "an interrupted run writes neither file");
}

/// Every belief solver asks the interrupt at each step of its loops: the
/// first Ctrl-C stops it with the bounds it holds (printed, exit 130), and
/// the α-vectors it was asked for are not written.
#[test]
fn ctrl_c_stops_every_belief_solver_with_the_bounds_so_far() {
    let hallway = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/pomdp/hallway.POMDP");
    for method in ["hsvi", "pbvi", "exact"] {
        let dir = tempfile::tempdir().unwrap();
        let alpha = dir.path().join("h.alpha");
        let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
            .args(["solve", hallway, "--belief-method", method, "--gap", "1e-12"])
            .args(["--time-budget", "1000", "--max-iterations", "1000000000", "--alpha", alpha.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run carrot");
        // Long enough for the interrupt handler to be in place (set before the model is read).
        std::thread::sleep(Duration::from_millis(1500));
        assert!(child.try_wait().unwrap().is_none(), "{method}: carrot ended before the interrupt");
        signal(&child, "INT");
        assert_eq!(exit_code(&mut child), Some(130), "{method}");
        let out = child.wait_with_output().unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains("value at the start belief: between"), "{method}: {stdout}{stderr}");
        assert!(stderr.contains("interrupted after") && !stderr.contains("exiting now"), "{method}: {stderr}");
        assert!(!alpha.exists(), "{method}: an interrupted solve writes no α-vectors");
        assert_eq!(partials(dir.path()), Vec::<String>::new());
    }
}
