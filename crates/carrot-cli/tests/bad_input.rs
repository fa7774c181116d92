//! Bad input through the binary: each gives a clear error with its
//! documented exit code, never a panic, and writes nothing.

mod util;

use std::process::{Command, Stdio};

use util::{carrot, fails, ok, path, stderr};

#[test]
fn an_unbounded_env_timeout_is_a_usage_error_not_a_panic() {
    for t in ["inf", "1e300", "0", "NaN"] {
        fails(&["learn", "--env-cmd", "python3 -c pass", "--env-timeout", t], 2, "--env-timeout must be");
    }
}

#[test]
fn a_horizon_too_large_for_memory_is_a_usage_error_not_an_abort() {
    fails(&["solve", "FrozenLake-v1", "--horizon", "4000000000"], 2, "needs about");
    fails(&["grade", "FrozenLake-v1", "q.csv", "--horizon", "4000000000"], 2, "needs about");
}

#[test]
fn a_nan_in_a_q_table_is_an_invalid_input_naming_the_entry() {
    let d = tempfile::tempdir().unwrap();
    let q = d.path().join("nan.csv");
    let mut csv = String::from("state,up,down,left,right\ns1,NaN,0,0,0\n");
    for s in 2..=9 {
        csv.push_str(&format!("s{s},0,0,0,0\n"));
    }
    std::fs::write(&q, csv).unwrap();
    let q = q.display().to_string();
    fails(&["eval", "delivery-grid", &q], 3, "Q(s1, up) is NaN");
    fails(&["evaluate-policy", "delivery-grid", &q], 3, "Q(s1, up) is NaN");
}

#[test]
fn zero_steps_and_zero_evaluation_episodes_are_usage_errors() {
    fails(&["learn", "--steps", "0"], 2, "at least 1");
    fails(&["eval", "delivery-grid", "q.csv", "--episodes", "0"], 2, "at least 1");
}

#[test]
fn zero_episodes_learn_nothing_and_alpha_zero_changes_nothing() {
    // a zero-episode baseline: the initial table, graded
    let out = ok(&["learn", "delivery-grid", "--episodes", "0", "--initial-q", "0.5", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stats"]["episodes"], 0, "{out}");
    // alpha 0 (Figure 7.2's left edge): every update leaves Q as it was
    let d = tempfile::tempdir().unwrap();
    let q = d.path().join("q.csv").display().to_string();
    ok(&["learn", "delivery-grid", "--alpha", "0", "--initial-q", "0.5", "--episodes", "20", "--out", &q]);
    let text = std::fs::read_to_string(&q).unwrap();
    assert!(text.lines().skip(1).all(|l| l.split(',').skip(1).all(|x| x.parse::<f64>() == Ok(0.5))), "{text}");
}

#[test]
fn an_output_in_a_missing_directory_is_a_runtime_error_and_a_bad_extension_a_usage_error_before_the_run() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("no-such-dir/q.csv").display().to_string();
    let o = carrot(&["learn", "--out", &missing]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("cannot write {missing}: No such file")), "{}", stderr(&o));
    assert!(!stderr(&o).contains(".carrot-partial"), "{}", stderr(&o));
    let txt = d.path().join("q.txt").display().to_string();
    fails(&["learn", "--out", &txt], 2, "expected a file name ending in .csv, .json or .npy");
    // the learner did not run: nothing on stdout
    assert!(carrot(&["learn", "--out", &txt]).stdout.is_empty());
    fails(&["solve", "delivery-grid", "--out", &missing], 1, "cannot write");
    let q = d.path().join("q.csv").display().to_string();
    fails(&["solve", "delivery-grid", "--out", &q, "--values", &txt], 2, "expected a file name ending in .csv");
    assert!(!std::path::Path::new(&q).exists(), "--out was written before --values was refused");
}

#[test]
fn negative_rates_reach_the_learners_own_check() {
    fails(&["learn", "--epsilon", "-1"], 2, "must be in [0, 1], found -1");
}

#[test]
fn json_progress_into_a_closed_pipe_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["learn", "grid4x4", "--progress", "json", "--eval-episodes", "0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
}

#[test]
fn a_closed_stdout_pipe_exits_zero() {
    // The reader is gone before carrot writes: every write to stdout is a broken pipe.
    for args in [&["learn", "grid4x4", "--progress", "none"][..], &["solve", "delivery-grid"], &["envs"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(out.stderr.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn a_play_trace_into_a_closed_pipe_exits_zero() {
    let d = tempfile::tempdir().unwrap();
    let q = d.path().join("q.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["learn", "delivery-grid", "--out", q.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["play", "delivery-grid", q.to_str().unwrap(), "--episodes", "50"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn every_drawing_command_exits_2_for_a_picture_named_neither_svg_nor_png_and_1_for_a_figure_it_cannot_draw() {
    let d = tempfile::tempdir().unwrap();
    let q = path(&d, "q.csv");
    let metrics = path(&d, "m.csv");
    ok(&["learn", "grid4x4", "--episodes", "20", "--eval-episodes", "0", "--out", &q, "--metrics", &metrics]);
    let gif = path(&d, "x.gif");
    fails(&["plot", &metrics, "--out", &gif], 2, "name a .svg or .png file");
    fails(&["learn", "grid4x4", "--episodes", "5", "--plot", &gif], 2, "name a .svg or .png file");
    fails(&["play", "drone", &q, "--route", &gif], 2, "name a .svg or .png file");
    fails(&["play", "drone", &q, "--profile", &gif], 2, "name a .svg or .png file");
    // 33 runs are more curves than one plot draws (PlotLimits::max_curves): the figure cannot be drawn.
    let runs: Vec<String> = (0..33)
        .map(|i| {
            let run = path(&d, &format!("run{i}.csv"));
            std::fs::copy(&metrics, &run).unwrap();
            run
        })
        .collect();
    let mut plot = vec!["plot".to_string(), "--out".into(), path(&d, "curves.svg")];
    plot.extend(runs.iter().cloned());
    fails(&plot.iter().map(String::as_str).collect::<Vec<_>>(), 1, "cannot draw");
    let mut report = vec!["report".to_string(), "grid4x4".into(), "--out".into(), path(&d, "r.html")];
    report.extend(runs.iter().flat_map(|r| ["--metrics".to_string(), r.clone()]));
    fails(&report.iter().map(String::as_str).collect::<Vec<_>>(), 1, "cannot draw the learning curves");
}

#[test]
fn plot_and_report_write_atomically_and_a_missing_directory_is_a_runtime_error() {
    let d = tempfile::tempdir().unwrap();
    let q = path(&d, "q.csv");
    let metrics = path(&d, "m.csv");
    ok(&["learn", "grid4x4", "--episodes", "20", "--eval-episodes", "0", "--out", &q, "--metrics", &metrics]);
    let missing = d.path().join("no-such-dir/x.svg").display().to_string();
    fails(&["plot", &metrics, "--out", &missing], 1, &format!("cannot write {missing}: No such file"));
    let missing = d.path().join("no-such-dir/r.html").display().to_string();
    fails(&["report", "grid4x4", &q, "--out", &missing], 1, &format!("cannot write {missing}: No such file"));
    // written whole: the page and the picture replace what was there, and leave no temporary file
    let (svg, html) = (path(&d, "c.svg"), path(&d, "r.html"));
    std::fs::write(&svg, "old").unwrap();
    std::fs::write(&html, "old").unwrap();
    ok(&["plot", &metrics, "--out", &svg]);
    ok(&["report", "grid4x4", &q, "--out", &html, "--eval-episodes", "10"]);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    assert!(std::fs::read_to_string(&html).unwrap().contains("<html"));
    let names: Vec<String> =
        std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.contains("partial")), "{names:?}");
}

#[test]
fn a_small_course_file_declaring_billions_of_pairs_is_invalid_input_not_an_abort() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("huge.course");
    let names = |p: &str| (0..200_000).map(|i| format!("{p}{i}")).collect::<Vec<_>>().join(" ");
    std::fs::write(&f, format!("states: {}\nactions: {}\nterminal: {}\n", names("s"), names("a"), names("s"))).unwrap();
    fails(&["check", f.to_str().unwrap()], 3, "more than the cap of 134217728 pairs (MAX_PAIRS)");
}
