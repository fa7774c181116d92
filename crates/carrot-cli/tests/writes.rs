//! The one write rule and the one stop rule, end to end: what each output
//! becomes, what is checked before a run, and what an interrupt or a
//! failure leaves behind (each claim of docs/outputs.md).

mod util;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use util::{carrot, fails, ok, path, stderr, tmp};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run carrot")
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
}

/// Wait (at most 10 s) for the end; the exit code and standard error.
fn finish(mut child: Child) -> (Option<i32>, String) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("carrot did not exit within 10 s of the signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Wait (at most 60 s) until `cond` holds, while `child` runs.
fn wait_until(child: &mut Child, what: &str, cond: impl Fn() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(child.try_wait().unwrap().is_none(), "carrot ended before {what}");
        assert!(start.elapsed() < Duration::from_secs(60), "{what} did not happen");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn has_partial(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().any(|e| e.unwrap().file_name().to_string_lossy().starts_with(".carrot-partial-"))
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[cfg(unix)]
fn mknod(path: &Path, kind: libc::mode_t, dev: libc::dev_t) -> bool {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a NUL-terminated path; mknod(2) reads nothing else.
    unsafe { libc::mknod(c.as_ptr(), kind | 0o666, dev) == 0 }
}

#[cfg(unix)]
fn root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

#[cfg(unix)]
#[test]
fn out_through_a_symlink_to_a_device_writes_into_the_device_and_keeps_the_node() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tmp();
    std::fs::create_dir(dir.path().join("devs")).unwrap();
    let node = dir.path().join("devs/mynull");
    if !mknod(&node, libc::S_IFCHR, libc::makedev(1, 3)) {
        assert!(!root(), "root can make a device node");
        return;
    }
    let link = dir.path().join("null.csv");
    std::os::unix::fs::symlink("devs/mynull", &link).unwrap();
    ok(&["learn", "--quiet", "--episodes", "20", "--out", &path(&dir, "null.csv")]);
    assert!(std::fs::metadata(&node).unwrap().file_type().is_char_device(), "still a device");
    assert_eq!(names(&dir.path().join("devs")), ["mynull"]);
}

#[cfg(unix)]
#[test]
fn a_fifo_with_no_reader_is_refused_with_the_reason_and_stays_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tmp();
    let fifo = dir.path().join("q.csv");
    assert!(mknod(&fifo, libc::S_IFIFO, 0));
    fails(&["learn", "--quiet", "--episodes", "5", "--out", &path(&dir, "q.csv")], 1, "a FIFO that no process reads");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn two_outputs_naming_one_file_are_refused_before_the_run() {
    let dir = tmp();
    let x = path(&dir, "x.csv");
    fails(&["learn", "--quiet", "--out", &x, "--metrics", &x], 2, "--out and --metrics both name");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("x.csv", dir.path().join("y.csv")).unwrap();
        fails(&["learn", "--quiet", "--out", &x, "--metrics", &path(&dir, "y.csv")], 2, "both name");
    }
    fails(&["solve", "delivery-grid", "--out", &x, "--values", &x], 2, "--out and --values both name");
    // With --seeds, the per-seed names count.
    fails(&["learn", "--quiet", "--seeds", "0..2", "--out", &x, "--metrics", &x], 2, "both name");
    assert_eq!(names(dir.path()).iter().filter(|n| n.ends_with(".csv") && *n != "y.csv").count(), 0, "nothing written");
}

#[cfg(unix)]
#[test]
fn a_read_only_destination_is_refused_before_the_run_and_kept() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tmp();
    let q = dir.path().join("q.csv");
    std::fs::write(&q, "old").unwrap();
    std::fs::set_permissions(&q, std::fs::Permissions::from_mode(0o444)).unwrap();
    let started = Instant::now();
    fails(&["learn", "--quiet", "--episodes", "100000000", "--out", &path(&dir, "q.csv")], 1, "read-only (mode 0444)");
    assert!(started.elapsed() < Duration::from_secs(60), "refused before 10^8 episodes, not after");
    assert_eq!(std::fs::read_to_string(&q).unwrap(), "old");
}

#[test]
fn a_directory_that_takes_no_new_file_is_found_before_the_run() {
    if Path::new("/proc/self").is_dir() {
        // /proc takes no new file, even from root: 10^8 episodes are never run.
        fails(&["learn", "--quiet", "--episodes", "100000000", "--out", "/proc/q.csv"], 1, "checked before the run");
    }
}

#[test]
fn threads_past_the_cap_are_refused_before_any_is_created() {
    fails(&["learn", "--quiet", "--seeds", "0..2", "--threads", "100000"], 2, "at most");
    fails(&["learn", "--quiet", "--seeds", "0..2", "--threads", "0"], 2, "at least 1");
}

#[cfg(unix)]
#[test]
fn enospc_on_a_seed_leaves_the_curve_over_seeds_as_it_was() {
    let dir = tmp();
    let m = path(&dir, "m.csv");
    ok(&["learn", "--quiet", "--episodes", "30", "--seeds", "0..2", "--metrics", &m]);
    let curve = dir.path().join("m.curve.csv");
    let before = std::fs::read(&curve).unwrap();
    assert!(before.len() > 100);
    // Seed 1's metrics go to a full device: that seed fails with ENOSPC.
    let full = dir.path().join("full");
    if !mknod(&full, libc::S_IFCHR, libc::makedev(1, 7)) {
        assert!(!root(), "root can make a device node");
        return;
    }
    std::fs::remove_file(dir.path().join("m.seed1.csv")).unwrap();
    std::os::unix::fs::symlink("full", dir.path().join("m.seed1.csv")).unwrap();
    let o = carrot(&["learn", "--quiet", "--episodes", "30", "--seeds", "0..2", "--metrics", &m]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("No space left on device"), "{}", stderr(&o));
    assert!(stderr(&o).contains("m.curve.csv not written (not every seed completed)"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&curve).unwrap(), before, "the complete curve is intact");
}

#[test]
fn an_interrupted_rerun_leaves_every_earlier_complete_output_intact_and_says_so() {
    let dir = tmp();
    let (q, m) = (path(&dir, "q.csv"), path(&dir, "m.csv"));
    ok(&["learn", "--quiet", "--episodes", "50", "--out", &q, "--metrics", &m]);
    let before = (std::fs::read(&q).unwrap(), std::fs::read(&m).unwrap());
    let mut child =
        spawn(&["learn", "--quiet", "--seed", "5", "--episodes", "100000000", "--out", &q, "--metrics", &m]);
    wait_until(&mut child, "writing", || has_partial(dir.path()));
    signal(&child, "INT");
    let (code, err) = finish(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains(&format!("{q} and {m} not written (as they were before the run")), "{err}");
    assert_eq!((std::fs::read(&q).unwrap(), std::fs::read(&m).unwrap()), before);
    assert_eq!(names(dir.path()), ["m.csv", "q.csv"], "no partial file is left");
}

#[test]
fn keep_partial_keeps_an_interrupted_run_under_partial_names_and_names_them() {
    let dir = tmp();
    let (q, m) = (path(&dir, "q.csv"), path(&dir, "m.csv"));
    // No terminal state and no time limit: one endless episode, stopped inside.
    let mut child = spawn(&[
        "learn",
        "personality",
        "--time-limit",
        "0",
        "--steps",
        "100000000000",
        "--quiet",
        "--keep-partial",
        "--out",
        &q,
        "--metrics",
        &m,
    ]);
    wait_until(&mut child, "writing", || has_partial(dir.path()));
    signal(&child, "TERM");
    let (code, err) = finish(child);
    assert_eq!(code, Some(130), "{err}");
    let (qp, mp) = (path(&dir, "q.partial.csv"), path(&dir, "m.partial.csv"));
    assert!(err.contains(&format!("wrote what the run had to {mp} and {qp} (--keep-partial)")), "{err}");
    assert_eq!(names(dir.path()), ["m.partial.csv", "q.partial.csv"]);
    assert!(std::fs::read_to_string(&qp).unwrap().starts_with("state,"));
}

#[test]
fn sample_keep_partial_keeps_what_was_sampled_on_ctrl_c() {
    let dir = tmp();
    let t = path(&dir, "t.csv");
    let mut child = spawn(&["sample", "grid4x4", "--episodes", "100000000", "--keep-partial", "--out", &t]);
    wait_until(&mut child, "writing", || has_partial(dir.path()));
    std::thread::sleep(Duration::from_millis(200));
    signal(&child, "INT");
    let (code, err) = finish(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("transitions sampled to"), "{err}");
    assert_eq!(names(dir.path()), ["t.partial.csv"]);
    let rows = std::fs::read_to_string(path(&dir, "t.partial.csv")).unwrap();
    assert!(rows.starts_with("episode,t,state,action") && rows.lines().count() > 1, "{rows}");
}

/// A program that writes its pid to `pid_file` and then never answers.
fn silent_program(dir: &Path) -> (String, std::path::PathBuf) {
    let pid_file = dir.join("pid");
    let script = dir.join("silent.sh");
    std::fs::write(&script, format!("#!/bin/sh\necho $$ > {}\nexec sleep 300\n", pid_file.display())).unwrap();
    (format!("sh {}", script.display()), pid_file)
}

fn alive(pid: &str) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
        && !std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default().contains(") Z ")
}

#[test]
fn an_interrupt_stops_a_wait_on_a_silent_program_and_kills_its_group() {
    for (cmd, graceful) in [("learn", true), ("eval", false)] {
        let dir = tmp();
        let (program, pid_file) = silent_program(dir.path());
        let q = path(&dir, "q.csv");
        std::fs::write(&q, "state,0\n0,0\n").unwrap();
        let args: Vec<&str> = match cmd {
            "learn" => vec!["learn", "--env-cmd", &program, "--env-timeout", "600", "--quiet"],
            _ => vec!["eval", &q, "--env-cmd", &program, "--env-timeout", "600"],
        };
        let mut child = spawn(&args);
        wait_until(&mut child, "the program started", || {
            std::fs::read_to_string(&pid_file).is_ok_and(|s| s.ends_with('\n'))
        });
        let pid = std::fs::read_to_string(&pid_file).unwrap().trim().to_string();
        assert!(alive(&pid));
        signal(&child, "INT");
        let (code, err) = finish(child);
        assert_eq!(code, Some(130), "{cmd}: {err}");
        if graceful {
            assert!(err.contains("interrupted"), "{cmd}: {err}");
        }
        let start = Instant::now();
        while alive(&pid) && start.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(!alive(&pid), "{cmd}: the environment program {pid} was left running");
    }
}

#[test]
fn compare_on_sigterm_never_empties_curves_and_summary() {
    let dir = tmp();
    let exp = dir.path().join("e.toml");
    let write = |episodes: u64| {
        std::fs::write(
            &exp,
            format!("envs = [\"delivery-grid\"]\nseeds = [0, 1]\nepisodes = {episodes}\n[[config]]\nalgorithm = \"q-learning\"\n"),
        )
        .unwrap()
    };
    write(30);
    let out = path(&dir, "out");
    ok(&["compare", exp.to_str().unwrap(), "--out", &out, "--progress", "none"]);
    let read = |f: &str| std::fs::read(Path::new(&out).join(f)).unwrap();
    let before = (read("curves.csv"), read("summary.csv"));
    write(100_000_000);
    let mut child = spawn(&["compare", exp.to_str().unwrap(), "--out", &out, "--progress", "none"]);
    let run_dir = Path::new(&out).join("runs/delivery-grid/q-learning");
    wait_until(&mut child, "the runs started", || has_partial(&run_dir));
    signal(&child, "TERM");
    let (code, err) = finish(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("stopped or not started (their files are as they were)"), "{err}");
    assert_eq!((read("curves.csv"), read("summary.csv")), before, "rewritten from the complete runs: the same bytes");
}

#[test]
fn every_command_that_writes_checks_its_output_before_its_work() {
    // A directory that does not exist is found before the model is built,
    // solved or graded, whatever the command.
    let dir = tmp();
    let q = path(&dir, "q.csv");
    ok(&["learn", "--quiet", "--episodes", "5", "--out", &q]);
    let metrics = path(&dir, "m.csv");
    ok(&["learn", "--quiet", "--episodes", "5", "--metrics", &metrics]);
    let gone = |name: &str| path(&dir, &format!("no-such-dir/{name}"));
    let cases: Vec<Vec<String>> = vec![
        vec!["export".into(), "delivery-grid".into(), "--format".into(), "toml".into(), "--out".into(), gone("m.toml")],
        vec!["generate".into(), "random".into(), "--states".into(), "10".into(), "--out".into(), gone("r.npz")],
        vec!["generate".into(), "forest".into(), "--states".into(), "3".into(), "--out".into(), gone("f.json")],
        vec!["grade".into(), "delivery-grid".into(), q.clone(), "--out".into(), gone("g.txt")],
        vec!["evaluate-policy".into(), "delivery-grid".into(), q.clone(), "--out".into(), gone("v.csv")],
        vec!["plot".into(), metrics.clone(), "--out".into(), gone("p.svg")],
        vec!["report".into(), "delivery-grid".into(), q.clone(), "--out".into(), gone("r.html")],
    ];
    for args in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = carrot(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("checked before the run: there is no directory"), "{args:?}: {err}");
    }
    assert!(!dir.path().join("no-such-dir").exists());
}

#[cfg(unix)]
#[test]
fn a_q_table_given_as_a_policy_through_a_fifo_is_read_once() {
    // evaluate-policy tells a Q-table from a policy by its content, and
    // then parses it from the same bytes: a FIFO gives its bytes only once.
    let dir = tmp();
    let q = path(&dir, "q.csv");
    ok(&["learn", "--quiet", "--episodes", "50", "--out", &q]);
    let from_file = ok(&["evaluate-policy", "delivery-grid", &q]);
    let fifo = dir.path().join("fifo.csv");
    assert!(mknod(&fifo, libc::S_IFIFO, 0));
    let bytes = std::fs::read(&q).unwrap();
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().write(true).open(fifo).unwrap();
            f.write_all(&bytes).unwrap();
        })
    };
    let from_fifo = ok(&["evaluate-policy", "delivery-grid", fifo.to_str().unwrap()]);
    writer.join().unwrap();
    // the same values; only the file's name differs
    assert_eq!(from_fifo.replace("fifo.csv", "q.csv"), from_file);
}
