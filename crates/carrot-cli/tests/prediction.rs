//! `carrot predict` end to end: Sutton & Barto's Example 6.2 and Figure
//! 7.2, each from one run of the binary, against the book's shape and an
//! independent numpy implementation (`tests/peers/random_walk_prediction.py`).
//!
//! The peer runs under CARROT_TEST_PYTHON (CI points it at a venv with
//! numpy). When it is set, or under CI=true, a missing numpy fails the test;
//! elsewhere the comparison with numpy is skipped with a message, and the
//! book's numbers are still checked.

mod util;

use serde_json::Value;
use util::*;

/// The interpreter with numpy, or `None` (only outside CI and without CARROT_TEST_PYTHON).
fn numpy_python() -> Option<String> {
    let chosen = std::env::var("CARROT_TEST_PYTHON").ok();
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let python = chosen.clone().unwrap_or_else(|| "python3".into());
    let ok =
        std::process::Command::new(&python).args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            chosen.is_none() && !ci,
            "{python} has no numpy (CARROT_TEST_PYTHON or CI=true asks for the numpy peer)"
        );
        eprintln!("numpy not available to {python}: the comparison with numpy is skipped (set CARROT_TEST_PYTHON)");
        return None;
    }
    Some(python)
}

/// The numpy peer's curves for `cfg`: `(n, alpha) -> RMS after 0..=E episodes`.
fn peer(python: &str, cfg: Value) -> Vec<(Option<u64>, f64, Vec<f64>)> {
    let script = repo().join("crates/carrot-cli/tests/peers/random_walk_prediction.py");
    let out = std::process::Command::new(python).arg(script).arg(cfg.to_string()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let curve = c[2].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            (c[0].as_u64(), c[1].as_f64().unwrap(), curve)
        })
        .collect()
}

/// carrot's curves from a metrics file: `(n, alpha) -> RMS after 0..=E episodes`.
fn curves(metrics: &str) -> Vec<(Option<u64>, f64, Vec<f64>)> {
    let text = std::fs::read_to_string(metrics).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("algorithm,alpha,n,lambda,episodes,runs,rms"));
    let mut out: Vec<(Option<u64>, f64, Vec<f64>)> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let (alpha, n): (f64, Option<u64>) = (f[1].parse().unwrap(), f[2].parse().ok());
        let (episodes, rms): (usize, f64) = (f[4].parse().unwrap(), f[6].parse().unwrap());
        match out.last_mut() {
            Some(c) if c.0 == n && c.1 == alpha => {
                assert_eq!(c.2.len(), episodes, "{line}");
                c.2.push(rms)
            }
            _ => {
                assert_eq!(episodes, 0, "a curve starts from the initial values: {line}");
                out.push((n, alpha, vec![rms]))
            }
        }
    }
    out
}

/// Every curve of `ours` is within `tol` of the peer's, as means over bins of `bin` episodes.
fn agree(ours: &[(Option<u64>, f64, Vec<f64>)], theirs: &[(Option<u64>, f64, Vec<f64>)], bin: usize, tol: f64) {
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(theirs) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        assert_eq!(a.2.len(), b.2.len());
        for (k, (x, y)) in a.2[1..].chunks(bin).zip(b.2[1..].chunks(bin)).enumerate() {
            let (mx, my) = (x.iter().sum::<f64>() / x.len() as f64, y.iter().sum::<f64>() / y.len() as f64);
            assert!((mx - my).abs() < tol, "n {:?} alpha {}: bin {k}: carrot {mx:.4}, numpy {my:.4}", a.0, a.1);
        }
    }
}

fn final_rms(c: &(Option<u64>, f64, Vec<f64>)) -> f64 {
    *c.2.last().unwrap()
}

#[test]
fn example_6_2_td0_learns_faster_than_constant_alpha_mc_as_in_the_book_and_as_numpy_does() {
    let dir = tmp();
    let (td_file, mc_file) = (path(&dir, "td.csv"), path(&dir, "mc.csv"));
    let common = ["--initial-v", "0.5", "--episodes", "100", "--runs", "100", "--metrics-every", "1"];
    let run = |alg: &str, alphas: &str, file: &str| {
        let mut args = vec!["predict", "random-walk", "uniform", "--algorithm", alg, "--alpha", alphas];
        args.extend(common);
        args.extend(["--metrics", file, "--json"]);
        json(&args)
    };
    let td = run("td0", "0.05,0.1,0.15", &td_file);
    let _mc = run("mc", "0.01,0.02,0.03,0.04", &mc_file);
    // The true values 1/6 .. 5/6, exactly, beside the estimate.
    let exact: Vec<f64> = td["exact"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    for (k, v) in exact.iter().enumerate().take(6).skip(1) {
        assert!((v - k as f64 / 6.0).abs() < 1e-12, "{exact:?}");
    }
    let (td, mc) = (curves(&td_file), curves(&mc_file));
    assert_eq!((td.len(), mc.len(), td[0].2.len()), (3, 4, 101));
    // Both start from the initial values' error, sqrt(10/180).
    for c in td.iter().chain(&mc) {
        assert!((c.2[0] - (10.0f64 / 180.0).sqrt()).abs() < 1e-12);
    }
    // The book's figure: after 100 episodes every TD curve is below every MC curve, the best TD
    // (alpha 0.05) well below the best MC, and MC's best is near 0.1.
    let best_mc = mc.iter().map(final_rms).fold(f64::INFINITY, f64::min);
    for c in &td {
        assert!(final_rms(c) < best_mc, "TD alpha {} ends at {} above MC's best {best_mc}", c.1, final_rms(c));
    }
    assert!(final_rms(&td[0]) < 0.6 * best_mc, "{} vs {best_mc}", final_rms(&td[0]));
    assert!((0.07..0.13).contains(&best_mc), "{best_mc}");
    if let Some(python) = numpy_python() {
        for (alg, alphas, ours) in
            [("nstep-td", [0.05, 0.1, 0.15].as_slice(), &td), ("mc", &[0.01, 0.02, 0.03, 0.04], &mc)]
        {
            let theirs = peer(
                &python,
                serde_json::json!({"states": 5, "left": 0, "algorithm": alg, "n": [1], "alpha": alphas,
                    "initial_v": 0.5, "episodes": 100, "runs": 1000, "seed": 7}),
            );
            // TD(0) is one-step TD: the peer labels it n = 1, carrot's td0 shows no n
            let theirs: Vec<_> = theirs.into_iter().map(|(_, a, c)| (None, a, c)).collect();
            agree(ours, &theirs, 10, 0.015);
        }
    }
}

#[test]
fn figure_7_2_n_step_td_on_the_19_state_walk_is_best_at_n_4_near_0_26_and_matches_numpy() {
    let dir = tmp();
    let file = path(&dir, "fig72.csv");
    let out = ok(&[
        "predict",
        "random-walk:states=19,left=-1",
        "uniform",
        "--algorithm",
        "nstep-td",
        "--n",
        "1,2,4,8,16,32",
        "--alpha",
        "0,0.2,0.4,0.6,0.8,1",
        "--episodes",
        "10",
        "--runs",
        "100",
        "--metrics-every",
        "1",
        "--metrics",
        &file,
    ]);
    assert!(out.contains("least mean RMS"), "{out}");
    let ours = curves(&file);
    assert_eq!(ours.len(), 5 * 6, "alpha 0 is skipped");
    let mean = |c: &(Option<u64>, f64, Vec<f64>)| c.2[1..].iter().sum::<f64>() / 10.0;
    let best = ours.iter().min_by(|a, b| mean(a).total_cmp(&mean(b))).unwrap();
    assert_eq!((best.0, best.1), (Some(4), 0.4), "the book's best n and alpha");
    assert!((0.25..0.3).contains(&mean(best)), "{}", mean(best));
    // The figure's other shapes: n = 1 is best at the largest alpha, n = 32 at the smallest.
    let best_alpha = |n: u64| {
        ours.iter().filter(|c| c.0 == Some(n)).min_by(|a, b| mean(a).total_cmp(&mean(b))).map(|c| c.1).unwrap()
    };
    assert!(best_alpha(1) >= 0.8 && best_alpha(32) == 0.2, "{} {}", best_alpha(1), best_alpha(32));
    if let Some(python) = numpy_python() {
        let theirs = peer(
            &python,
            serde_json::json!({"states": 19, "left": -1, "algorithm": "nstep-td", "n": [1, 2, 4, 8, 16, 32],
                "alpha": [0.2, 0.4, 0.6, 0.8, 1.0], "initial_v": 0, "episodes": 10, "runs": 1000, "seed": 3}),
        );
        // carrot sweeps alpha then n; the peer n then alpha
        let mut theirs = theirs;
        theirs.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        agree(&ours, &theirs, 10, 0.03);
    }
}

#[test]
fn a_deterministic_policy_file_a_time_dependent_one_and_bad_options() {
    let dir = tmp();
    let right = path(&dir, "right.csv");
    std::fs::write(&right, "state,action\nA,right\nB,right\nC,right\nD,right\nE,right\n").unwrap();
    let v = json(&[
        "predict",
        "random-walk",
        &right,
        "--algorithm",
        "mc",
        "--alpha",
        "visits:1",
        "--episodes",
        "3",
        "--json",
    ]);
    // walking right from C: C, D and E are worth 1, A and B never seen
    let values: Vec<f64> = v["configs"][0]["values"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(values, [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0]);
    assert_eq!(v["exact"][1], 1.0);
    let timed = path(&dir, "timed.csv");
    std::fs::write(&timed, "state,t0,t1\nA,left,left\nB,left,left\nC,left,right\nD,left,right\nE,right,right\n")
        .unwrap();
    let out = ok(&["predict", "random-walk", &timed, "--episodes", "5"]);
    assert!(out.contains("no stationary V^pi"), "{out}");
    let est = path(&dir, "v.csv");
    ok(&["predict", "random-walk", "uniform", "--algorithm", "td-lambda", "--lambda", "0.5", "--out", &est]);
    assert!(std::fs::read_to_string(&est).unwrap().starts_with("state,value\n"));
    fails(&["predict", "random-walk", "uniform", "--algorithm", "td0", "--n", "2"], 2, "--n does not apply");
    fails(&["predict", "random-walk", "uniform", "--alpha", "0.1,0.2", "--out", &est], 2, "one estimate");
    fails(&["predict", "random-walk", "uniform", "--alpha", "0"], 2, "learns nothing");
    fails(&["predict", "random-walk", "uniform", "--alpha", "2"], 2, "alpha");
    fails(&["predict", "random-walk", "uniform", "--episodes", "0"], 2, "at least 1");
    let bad = path(&dir, "bad.csv");
    std::fs::write(&bad, "state,action\nZ,right\n").unwrap();
    let o = carrot(&["predict", "random-walk", &bad]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
}

#[test]
fn snapshots_keep_the_estimate_every_k_episodes_as_numpy_reads_them() {
    let dir = tmp();
    let snaps = path(&dir, "v.npz");
    let args = ["predict", "random-walk", "uniform", "--initial-v", "0.5", "--episodes", "10", "--runs", "3"];
    let v = json(&[&args[..], &["--snapshot-every", "5", "--snapshots", &snaps, "--json"]].concat());
    let last: Vec<f64> = v["configs"][0]["values"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    fails(
        &[&args[..], &["--alpha", "0.1,0.2", "--snapshot-every", "5", "--snapshots", &snaps]].concat(),
        2,
        "one combination",
    );
    fails(&[&args[..], &["--snapshot-every", "5"]].concat(), 2, "--snapshots");
    let Some(python) = numpy_python() else { return };
    let script = format!(
        "import numpy as np, json\nz = np.load({snaps:?})\nassert z['v'].shape == (3, 7), z['v'].shape\n\
         assert z['episodes'].tolist() == [0, 5, 10]\nassert (z['v'][0, 1:6] == 0.5).all()\n\
         print(json.dumps(z['v'][2].tolist()))\n"
    );
    let out = std::process::Command::new(&python).args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read: Vec<f64> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(read, last, "the last snapshot is the final estimate");
}
