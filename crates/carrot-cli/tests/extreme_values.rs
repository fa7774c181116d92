//! Numbers at the edge of f64 in the files `plot` and `report` read: a
//! metrics or curves file holding +1e308 and -1e308 (whose difference is
//! infinite) is drawn, with the values at the edge of the axis, instead of
//! an axis that never finishes its ticks.

mod util;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use util::{path, tmp};

const METRICS: &str = "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value\n\
                       0,1e308,1,0.1,0.1,0,true,false,\n1,-1e308,1,0.1,0.1,0,true,false,\n2,1e308,1,0.1,0.1,0,true,false,\n";
const CURVES: &str = "env,config,episode,n,mean,ci95\ne,c,0,2,1e308,0\ne,c,1,2,-1e308,1e308\ne,c,2,2,1e308,0\n";

/// `carrot args` succeeds within a minute (a hang is a failure, not a wait).
fn finishes(args: &[&str]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "carrot {args:?}: {status}");
            return;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("carrot {args:?} did not finish");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn plot_and_report_draw_metrics_of_plus_and_minus_1e308() {
    let d = tmp();
    let (m, c) = (path(&d, "m.csv"), path(&d, "curves.csv"));
    std::fs::write(&m, METRICS).unwrap();
    std::fs::write(&c, CURVES).unwrap();
    for f in [&m, &c] {
        let svg = path(&d, "p.svg");
        finishes(&["plot", f, "--out", &svg]);
        assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
        finishes(&["report", "delivery-grid", "--metrics", f, "--out", &path(&d, "r.html")]);
    }
}
