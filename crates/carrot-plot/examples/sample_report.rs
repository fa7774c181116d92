//! Learns FrozenLake8x8-v1 with Q-learning (two step sizes, three seeds
//! each) and writes a sample report and pictures into a folder:
//!
//! ```text
//! cargo run -p carrot-plot --example sample_report -- OUT-DIR
//! ```
//!
//! Writes `report.html` (one section per configuration, with a summary),
//! `curve.png`, `curve.svg`, `value.png`, `qtable.png`, `visits.png`, the
//! seed-0 Q-table of each configuration `q-<alpha>.csv`, and
//! `metrics-<alpha>-seed<seed>.csv`, and prints how long each picture took.

use std::path::PathBuf;
use std::time::Instant;

use carrot_algos::evaluation::grade::{default_horizon, grade_q_table};
use carrot_algos::learners::{QLearning, Settings, Simulation};
use carrot_core::{seeded, MdpEnv, Schedule};
use carrot_formats::transitions::TransitionFormat;
use carrot_plot::compose::{self, SectionInput};
use carrot_plot::html::Report;
use carrot_plot::{render, Field, GridHeatmap, ImageFormat, MetricsRecorder, PlotLimits, TableHeatmap, VisitCounter};

type Error = Box<dyn std::error::Error>;

fn timed<T>(what: &str, f: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
    let t = Instant::now();
    let out = f()?;
    println!("{what}: {:.1} ms", t.elapsed().as_secs_f64() * 1000.0);
    Ok(out)
}

fn main() -> Result<(), Error> {
    let out = PathBuf::from(std::env::args().nth(1).ok_or("usage: sample_report OUT-DIR")?);
    std::fs::create_dir_all(&out)?;
    let mdp = carrot_envs::make("FrozenLake8x8-v1")?;
    let limits = PlotLimits::default();
    let episodes = 3000;
    let mut sections = Vec::new();
    let mut all_runs = Vec::new();
    let mut last = None;
    for alpha in [0.1, 0.5] {
        let label = format!("α = {alpha}");
        let settings = Settings { alpha: Schedule::constant(alpha), gamma: Some(0.99), ..Settings::default() };
        let mut runs = Vec::new();
        let mut q = None;
        let mut visits = VisitCounter::new(mdp.num_states(), mdp.num_actions());
        for seed in 0..3u64 {
            let mut obs = (MetricsRecorder::default(), std::mem::replace(&mut visits, VisitCounter::new(0, 0)));
            let outcome = Simulation::new(MdpEnv::new(&mdp))
                .streams(seeded(seed), seeded(seed + 1000))
                .episodes(episodes)
                .observer(carrot_core::Also(&mut obs))
                .learn::<QLearning>(&settings)?;
            let (rec, v) = obs;
            visits = v;
            let file = std::fs::File::create(out.join(format!("metrics-{alpha}-seed{seed}.csv")))?;
            carrot_plot::read::write_metrics(std::io::BufWriter::new(file), &rec.episodes, TransitionFormat::Csv)?;
            runs.push(compose::Run { label: label.clone(), metrics: rec.episodes });
            q.get_or_insert(outcome.q);
        }
        let q = q.ok_or("no run")?;
        carrot_formats::qtable_io::write_qtable(&out.join(format!("q-{alpha}.csv")), &q, &Default::default())?;
        let grade = grade_q_table(&mdp, &q, default_horizon(&mdp))?;
        let ratio = grade.ratio.map_or_else(|| "n/a".to_string(), |r| format!("{r:.3}"));
        let section = timed(&format!("report section {label} (4 SVG figures)"), || {
            Ok(compose::section(
                SectionInput {
                    title: format!("Q-learning, {label}"),
                    mdp: Some(&mdp),
                    q: Some(&q),
                    runs: runs.clone(),
                    hyperparameters: vec![
                        ("learner".into(), "q-learning".into()),
                        ("α".into(), alpha.to_string()),
                        ("γ".into(), "0.99".into()),
                        ("ε".into(), "max(0.05, 0.99^episode)".into()),
                        ("episodes".into(), episodes.to_string()),
                        ("seeds".into(), "0, 1, 2".into()),
                    ],
                    evaluation: vec![(
                        "mean return over the last 100 episodes (seed 0)".into(),
                        format!(
                            "{:.3}",
                            runs[0].metrics.iter().rev().take(100).map(|m| m.return_).sum::<f64>() / 100.0
                        ),
                    )],
                    grade: vec![
                        ("value of the greedy policy".into(), format!("{:.4}", grade.policy_value)),
                        ("optimal value".into(), format!("{:.4}", grade.optimal_value)),
                        ("ratio".into(), ratio.clone()),
                        ("optimal actions".into(), format!("{:.1}%", 100.0 * grade.optimal_action_share)),
                    ],
                    summary: vec![("env".into(), mdp.name().to_string()), ("grade (ratio)".into(), ratio)],
                    ..SectionInput::default()
                },
                &limits,
            )?)
        })?;
        sections.push(section);
        all_runs.extend(runs);
        last = Some((q, visits));
    }
    let report = Report {
        title: "carrot: sample report".into(),
        subtitle: "Q-learning on FrozenLake8x8-v1, two step sizes, three seeds each".into(),
        sections,
    };
    std::fs::write(out.join("report.html"), report.to_html())?;

    let plot = compose::curves_plot("FrozenLake8x8-v1: Q-learning", &all_runs, Field::Return, Some(100));
    for format in [ImageFormat::Png, ImageFormat::Svg] {
        let ext = if format == ImageFormat::Png { "png" } else { "svg" };
        let bytes = timed(&format!("learning curves {ext}"), || Ok(render(&plot, format, None, &limits)?))?;
        std::fs::write(out.join(format!("curve.{ext}")), bytes)?;
    }
    let (q, visits) = last.ok_or("no run")?;
    let (policy, values) = compose::greedy(&q);
    let heat = compose::value_heatmap(&mdp, &q, &policy, &values).ok_or("not a grid")?;
    let bytes = timed("value heatmap png", || Ok(render(&heat, ImageFormat::Png, None, &limits)?))?;
    std::fs::write(out.join("value.png"), bytes)?;
    let table = TableHeatmap::q_table(&q, "FrozenLake8x8-v1: Q-table");
    let bytes = timed("Q-table heatmap png", || Ok(render(&table, ImageFormat::Png, None, &limits)?))?;
    std::fs::write(out.join("qtable.png"), bytes)?;
    let counts = visits.state_values();
    let visit_map = GridHeatmap {
        title: "FrozenLake8x8-v1: state visits (α = 0.5, 3 seeds)".into(),
        value_label: "visits (steps in the state)".into(),
        policy: None,
        values: &counts,
        precision: Some(0),
        ..heat.clone()
    };
    let bytes = timed("visit heatmap png", || Ok(render(&visit_map, ImageFormat::Png, None, &limits)?))?;
    std::fs::write(out.join("visits.png"), bytes)?;
    Ok(())
}
