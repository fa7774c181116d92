//! Terminal output: progress bars for people, JSON lines for programs.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use carrot_core::{Event, Observer, ReturnCurve};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::flags::ProgressKind;

/// Write `text` to standard output, mapping a closed pipe to success.
pub fn print(text: &str) -> crate::error::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// Write one line to standard error, ignoring failures: progress lines and
/// warnings must not stop a run (or panic) when stderr is a closed pipe.
pub fn eprint_line(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(line.as_bytes()).and_then(|_| err.write_all(b"\n"));
}

/// Reports learner episodes and planner sweeps on stderr.
pub struct Progress {
    kind: ProgressKind,
    bar: ProgressBar,
    started: Instant,
    visible: bool,
    /// The returns so far: the last-100 mean shown.
    returns: ReturnCurve,
}

impl Progress {
    /// A reporter for a run of `total` units (episodes, steps or sweeps).
    pub fn new(kind: ProgressKind, total: Option<u64>, unit: &str) -> Progress {
        let bar = match total {
            Some(t) => ProgressBar::with_draw_target(Some(t), ProgressDrawTarget::hidden()),
            None => ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden()),
        };
        let template = format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress { kind, bar, started: Instant::now(), visible: false, returns: ReturnCurve::new() }
    }

    fn maybe_show(&mut self) {
        if !self.visible
            && self.kind == ProgressKind::Auto
            && self.started.elapsed() > Duration::from_secs(1)
            && std::io::stderr().is_terminal()
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.visible = true;
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// An observer for one of several runs sharing this bar: each episode
    /// moves the bar by one (the bar counts the episodes of all runs).
    pub fn ticker(&self) -> Ticker {
        Ticker { bar: self.bar.clone(), kind: self.kind }
    }

    /// Show the bar now, when stderr is a terminal (runs that report through tickers).
    pub fn show(&mut self) {
        if !self.visible && self.kind == ProgressKind::Auto && std::io::stderr().is_terminal() {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.visible = true;
        }
    }
}

/// Moves a shared progress bar by one episode at a time; stops the run on Ctrl-C.
pub struct Ticker {
    bar: ProgressBar,
    kind: ProgressKind,
}

impl Observer for Ticker {
    fn observe(&mut self, event: &Event) {
        if let (Event::Episode(_), ProgressKind::Auto) = (event, self.kind) {
            self.bar.inc(1);
        }
    }
    fn should_stop(&self) -> bool {
        crate::interrupt::requested()
    }
}

impl Observer for Progress {
    fn should_stop(&self) -> bool {
        crate::interrupt::requested()
    }

    fn observe(&mut self, event: &Event) {
        match *event {
            Event::Episode(st) => {
                if self.kind != ProgressKind::None {
                    self.returns.push(st.return_);
                }
                match self.kind {
                    ProgressKind::None => {}
                    ProgressKind::Json => {
                        eprint_line(
                            &serde_json::json!({"event":"episode","episode":st.episode,"steps":st.steps,
                                "total_steps":st.total_steps,"return":st.return_,"epsilon":st.epsilon,
                                "mean_return_100":self.returns.mean_last(),"terminated":st.terminated,"truncated":st.truncated})
                            .to_string(),
                        );
                    }
                    ProgressKind::Auto => {
                        if st.episode % 64 == 0 {
                            self.maybe_show();
                            if self.visible {
                                let mean = self.returns.mean_last();
                                self.bar.set_message(format!("mean return {mean:.3}  eps {:.3}", st.epsilon));
                            }
                        }
                        self.bar.set_position(st.episode + 1);
                    }
                }
            }
            Event::Sweep { iteration, residual } => match self.kind {
                ProgressKind::None => {}
                ProgressKind::Json => eprint_line(
                    &serde_json::json!({"event":"sweep","iteration":iteration,"residual":residual}).to_string(),
                ),
                ProgressKind::Auto => {
                    self.maybe_show();
                    self.bar.set_position(iteration);
                    if self.visible {
                        self.bar.set_message(format!("residual {residual:.3e}"));
                    }
                }
            },
        }
    }
}
