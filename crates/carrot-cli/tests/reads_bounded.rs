//! The read rule, end to end: every file carrot reads (a model, a rewards
//! file, a Q-table, a policy, a training log, an experiment, a metrics
//! file) is read through its byte cap, whatever the file is. `/dev/zero`,
//! an endless FIFO and a pipe are refused at the cap (exit code 3, the cap
//! named), never read until memory runs out.

mod util;

use std::process::{Command, Output};

use util::{path, tmp};

/// `carrot args` with every byte cap lowered to 1 MB, so that a refusal is quick.
fn capped(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(args)
        .env("CARROT_MAX_FILE_BYTES", "1000000")
        .env("CARROT_MAX_COURSE_BYTES", "1000000")
        .env("CARROT_MAX_TOML_BYTES", "1000000")
        .env("CARROT_MAX_EXPERIMENT_BYTES", "1000000")
        .env("CARROT_MAX_METRICS_BYTES", "1000000")
        .output()
        .unwrap()
}

fn refused_at_cap(args: &[&str], cap: &str) {
    let o = capped(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "carrot {args:?}: {err}");
    assert!(err.contains(&format!("the cap {cap}")), "carrot {args:?}: {err}");
    assert!(err.contains("found 1000001"), "carrot {args:?} read past its cap: {err}");
    assert!(err.len() < 400, "{err}");
}

/// `name` in `d`, a symlink to `/dev/zero`.
fn zero(d: &tempfile::TempDir, name: &str) -> String {
    let p = path(d, name);
    std::os::unix::fs::symlink("/dev/zero", &p).unwrap();
    p
}

#[test]
fn every_reader_stops_at_its_cap_on_dev_zero() {
    let d = tmp();
    refused_at_cap(&["check", "/dev/zero"], "MAX_FILE_BYTES");
    refused_at_cap(&["check", &zero(&d, "m.npz")], "MAX_FILE_BYTES");
    refused_at_cap(&["check", &zero(&d, "m.pomdp")], "MAX_FILE_BYTES");
    refused_at_cap(&["check", &zero(&d, "m.course")], "MAX_COURSE_BYTES");
    refused_at_cap(&["check", &zero(&d, "m.toml")], "MAX_TOML_BYTES");
    let t = path(&d, "t.course");
    std::fs::write(&t, "0 0 1 0 1\n").unwrap();
    refused_at_cap(&["check", &t, "--rewards", &zero(&d, "r.rewards")], "MAX_COURSE_BYTES");
    for q in ["q.csv", "q.json", "q.npy"] {
        refused_at_cap(&["show", &zero(&d, q)], "MAX_FILE_BYTES");
    }
    refused_at_cap(&["evaluate-policy", "delivery-grid", &zero(&d, "pi.csv")], "MAX_FILE_BYTES");
    refused_at_cap(&["learn", "--from", &zero(&d, "log.csv"), "--offline", "batch"], "MAX_FILE_BYTES");
    refused_at_cap(&["compare", &zero(&d, "e.toml")], "MAX_EXPERIMENT_BYTES");
    refused_at_cap(&["plot", &zero(&d, "metrics.csv"), "--out", &path(&d, "p.svg")], "MAX_METRICS_BYTES");
}

#[test]
fn a_model_from_an_endless_fifo_stops_at_its_cap() {
    let d = tmp();
    let fifo = path(&d, "fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().write(true).open(fifo).unwrap();
            let line = b"0 0 0 0 1\n".repeat(400);
            // the reader stops at its cap, then this write fails (EPIPE)
            while f.write_all(&line).is_ok() {}
        })
    };
    refused_at_cap(&["check", &fifo], "MAX_FILE_BYTES");
    writer.join().unwrap();
}

#[test]
fn a_model_from_a_pipe_stops_at_its_cap() {
    // `carrot check <(yes ...)`: the file is a pipe, whose length says 0
    let mut yes = Command::new("yes").arg("0 0 0 0 1").stdout(std::process::Stdio::piped()).spawn().unwrap();
    // carrot's standard input is the pipe's read end, read as the file /dev/stdin
    let o = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["check", "/dev/stdin"])
        .env("CARROT_MAX_FILE_BYTES", "1000000")
        .stdin(yes.stdout.take().unwrap())
        .output()
        .unwrap();
    let _ = yes.kill();
    let _ = yes.wait();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("the cap MAX_FILE_BYTES") && err.contains("found 1000001"), "{err}");
}

#[test]
fn a_policy_csv_with_a_byte_order_mark_reads_as_a_policy() {
    let d = tmp();
    let pi = path(&d, "pi.csv");
    let o = util::carrot(&["solve", "grid4x4", "--policy", &pi]);
    assert!(o.status.success(), "{}", util::stderr(&o));
    let text = std::fs::read_to_string(&pi).unwrap();
    let plain = util::ok(&["evaluate-policy", "grid4x4", &pi]);
    std::fs::write(&pi, format!("\u{feff}{text}")).unwrap();
    // with the mark, the file is still a policy (not a Q-table), with the same values
    assert_eq!(util::ok(&["evaluate-policy", "grid4x4", &pi]), plain);
}
