//! [`Schedule`]: a value that changes over time, such as ε in ε-greedy, the
//! learning rate α, or a softmax temperature.
//!
//! A schedule is a curve over a count `t` and the unit that `t` counts
//! ([`Per`]): episodes finished, steps taken, or visits to the
//! (state, action) pair being updated. The curves:
//!
//! | written | value at `t` |
//! |---|---|
//! | `0.1` or `const:0.1` | `0.1` |
//! | `exp:START:DECAY:MIN` | `max(MIN, START * DECAY^t)` (the texts' `eps_t = max(eps_min, eps0 * decay^t)`) |
//! | `linear:START:END:T` | `START + (END - START) * min(t / T, 1)` |
//! | `poly:START:POWER:MIN` | `max(MIN, START / (1 + t)^POWER)` |
//! | `visits:SCALE` or `visits:SCALE:POWER` | `SCALE / n^POWER`, `n` the visits of the pair (POWER 1: the 1/n rule) |
//!
//! A written schedule may end in `@episode`, `@step` or `@visit` to choose
//! what `t` counts; `visits:` always counts visits, the others count
//! episodes unless told otherwise.

use std::fmt;
use std::str::FromStr;

/// What `t` in a schedule counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Per {
    /// Episodes finished (the default).
    #[default]
    Episode,
    /// Steps taken in the whole run.
    Step,
    /// Updates of the (state, action) pair, counting this one (`n >= 1`).
    Visit,
}

impl Per {
    /// The name used in written schedules and metadata.
    pub fn name(self) -> &'static str {
        match self {
            Per::Episode => "episode",
            Per::Step => "step",
            Per::Visit => "visit",
        }
    }
}

/// The shape of a schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curve {
    /// Always `value`.
    Constant(f64),
    /// `max(min, start * decay^t)`.
    Exponential {
        /// The value at t = 0.
        start: f64,
        /// The factor per unit of t.
        decay: f64,
        /// The floor.
        min: f64,
    },
    /// From `start` to `end` in `steps` units of t, then `end`.
    Linear {
        /// The value at t = 0.
        start: f64,
        /// The value from t = `steps` on.
        end: f64,
        /// How many units of t the ramp lasts (at least 1).
        steps: u64,
    },
    /// `max(min, start / (1 + t)^power)`.
    Polynomial {
        /// The value at t = 0.
        start: f64,
        /// The exponent.
        power: f64,
        /// The floor.
        min: f64,
    },
    /// `scale / n^power` with `n >= 1` the visit count.
    Visits {
        /// The value at the first visit.
        scale: f64,
        /// The exponent (1 gives the 1/n rule).
        power: f64,
    },
}

/// A curve and what its `t` counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// The curve.
    pub curve: Curve,
    /// What `t` counts.
    pub per: Per,
}

impl Schedule {
    /// A schedule that never changes.
    pub const fn constant(v: f64) -> Schedule {
        Schedule { curve: Curve::Constant(v), per: Per::Episode }
    }
    /// The texts' `max(min, start * decay^t)`, with t counting episodes.
    pub const fn exponential(start: f64, decay: f64, min: f64) -> Schedule {
        Schedule { curve: Curve::Exponential { start, decay, min }, per: Per::Episode }
    }
    /// `scale / n`, with `n` the visits of the pair (the sample average when `scale` is 1).
    pub const fn visits(scale: f64) -> Schedule {
        Schedule { curve: Curve::Visits { scale, power: 1.0 }, per: Per::Visit }
    }
    /// The same curve, counting `per`.
    pub const fn per(mut self, per: Per) -> Schedule {
        self.per = per;
        self
    }

    /// The value at time `t` (for [`Per::Visit`], `t` is the visit count, from 1).
    #[inline]
    pub fn value(&self, t: u64) -> f64 {
        match self.curve {
            Curve::Constant(v) => v,
            Curve::Exponential { start, decay, min } => {
                let decayed = if t <= i32::MAX as u64 { start * decay.powi(t as i32) } else { 0.0 };
                decayed.max(min)
            }
            Curve::Linear { start, end, steps } => {
                let f = (t as f64 / steps.max(1) as f64).min(1.0);
                start + (end - start) * f
            }
            Curve::Polynomial { start, power, min } => (start / (1.0 + t as f64).powf(power)).max(min),
            Curve::Visits { scale, power } => scale / (t.max(1) as f64).powf(power),
        }
    }

    /// A `t` from which [`Schedule::value`] is the floor for good, when the
    /// curve provably settles there: an exponential with `0 <= decay <= 1`,
    /// `start >= 0` and `min > 0`. Past it, a caller may use the value at
    /// `t` for every later `t` without computing `decay^t` again: the same
    /// bits. (`powi` is within 1e-14 of the true power for every exponent
    /// it is called with; a computed value below `min (1 - 1e-12)` has a
    /// true value below `min (1 - 1e-12 + 2e-14)`, which later, smaller,
    /// true values keep, so their computed values stay below `min`.)
    pub fn settles_at(&self) -> Option<u64> {
        let Curve::Exponential { start, decay, min } = self.curve else { return None };
        if !((0.0..=1.0).contains(&decay) && start >= 0.0 && min > 0.0 && min.is_normal()) {
            return None;
        }
        let below = |t: u64| t > i32::MAX as u64 || start * decay.powi(t as i32) < min * (1.0 - 1e-12);
        let (mut lo, mut hi) = (0u64, i32::MAX as u64 + 1);
        if below(0) {
            return Some(0);
        }
        // Invariant: !below(lo) and below(hi).
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if below(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    }

    /// The value given the run's clock and the visits of the pair in hand.
    #[inline]
    pub fn at(&self, episode: u64, steps: u64, visits: u64) -> f64 {
        self.value(match self.per {
            Per::Episode => episode,
            Per::Step => steps,
            Per::Visit => visits,
        })
    }

    /// Whether the value depends on the pair's visit count (a learner then counts visits).
    pub fn counts_visits(&self) -> bool {
        self.per == Per::Visit
    }

    /// The smallest and largest value the schedule takes.
    pub fn range(&self) -> (f64, f64) {
        let (a, b) = match self.curve {
            Curve::Constant(v) => (v, v),
            Curve::Exponential { start, min, .. } | Curve::Polynomial { start, min, .. } => {
                (min.min(start), start.max(min))
            }
            Curve::Linear { start, end, .. } => (start.min(end), start.max(end)),
            Curve::Visits { scale, power } => {
                if power >= 0.0 {
                    (0.0, scale)
                } else {
                    (scale, f64::INFINITY)
                }
            }
        };
        (a, b)
    }

    /// Whether every value is above 0 (a learning rate must be).
    pub fn positive(&self) -> bool {
        match self.curve {
            Curve::Constant(v) => v > 0.0,
            Curve::Exponential { start, decay, min } => min > 0.0 || (start > 0.0 && decay > 0.0),
            Curve::Linear { start, end, .. } => start > 0.0 && end > 0.0,
            Curve::Polynomial { start, min, .. } => min > 0.0 || start > 0.0,
            Curve::Visits { scale, .. } => scale > 0.0,
        }
    }

    /// Check that every value lies in `[lo, hi]` (and every parameter is finite):
    /// `Err` says what is wrong, in words, naming the schedule as `what`.
    pub fn check(&self, what: &str, lo: f64, hi: f64) -> Result<(), ScheduleError> {
        let finite = match self.curve {
            Curve::Constant(v) => v.is_finite(),
            Curve::Exponential { start, decay, min } => start.is_finite() && decay.is_finite() && min.is_finite(),
            Curve::Linear { start, end, .. } => start.is_finite() && end.is_finite(),
            Curve::Polynomial { start, power, min } => start.is_finite() && power.is_finite() && min.is_finite(),
            Curve::Visits { scale, power } => scale.is_finite() && power.is_finite(),
        };
        if let Curve::Exponential { decay, .. } = self.curve {
            if !(0.0..=1.0).contains(&decay) {
                return Err(ScheduleError::new(format!("{what}: the decay must be in [0, 1], found {decay}")));
            }
        }
        if let Curve::Visits { power, .. } | Curve::Polynomial { power, .. } = self.curve {
            if power < 0.0 {
                return Err(ScheduleError::new(format!("{what}: the power must be >= 0, found {power}")));
            }
        }
        let points: &[f64] = match self.curve {
            Curve::Constant(v) => &[v],
            Curve::Exponential { start, min, .. } | Curve::Polynomial { start, min, .. } => &[start, min],
            Curve::Linear { start, end, .. } => &[start, end],
            Curve::Visits { scale, .. } => &[scale],
        };
        if let Some(x) = points.iter().find(|x| !(lo..=hi).contains(*x)) {
            return Err(ScheduleError::new(format!("{what} must be in [{lo}, {hi}], found {x}")));
        }
        let (a, b) = self.range();
        if !finite || a < lo || b > hi || a.is_nan() || b.is_nan() {
            return Err(ScheduleError::new(format!(
                "{what} must stay in [{lo}, {hi}], but {self} ranges over [{a}, {b}]"
            )));
        }
        Ok(())
    }
}

impl Default for Schedule {
    /// A constant 0.
    fn default() -> Schedule {
        Schedule::constant(0.0)
    }
}

impl fmt::Display for Schedule {
    /// The written form, which [`Schedule::from_str`] reads back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.curve {
            Curve::Constant(v) => write!(f, "const:{v}")?,
            Curve::Exponential { start, decay, min } => write!(f, "exp:{start}:{decay}:{min}")?,
            Curve::Linear { start, end, steps } => write!(f, "linear:{start}:{end}:{steps}")?,
            Curve::Polynomial { start, power, min } => write!(f, "poly:{start}:{power}:{min}")?,
            Curve::Visits { scale, power } => return write!(f, "visits:{scale}:{power}"),
        }
        if self.per != Per::Episode {
            write!(f, "@{}", self.per.name())?;
        }
        Ok(())
    }
}

/// A schedule that cannot be read or is out of range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ScheduleError(String);

impl ScheduleError {
    fn new(m: String) -> ScheduleError {
        ScheduleError(m)
    }
}

/// The forms a written schedule may take, for error messages and help.
pub const SCHEDULE_FORMS: &str =
    "a number, const:V, exp:START:DECAY:MIN, linear:START:END:T, poly:START:POWER:MIN or visits:SCALE[:POWER], \
optionally followed by @episode, @step or @visit";

impl FromStr for Schedule {
    type Err = ScheduleError;

    /// Read a written schedule (see the module documentation).
    fn from_str(text: &str) -> Result<Schedule, ScheduleError> {
        let bad = |why: String| ScheduleError::new(format!("bad schedule '{text}': {why}; expected {SCHEDULE_FORMS}"));
        let (body, per) = match text.trim().rsplit_once('@') {
            Some((b, p)) => {
                let per = match p.trim() {
                    "episode" | "episodes" => Per::Episode,
                    "step" | "steps" => Per::Step,
                    "visit" | "visits" => Per::Visit,
                    other => return Err(bad(format!("'{other}' is not episode, step or visit"))),
                };
                (b.trim(), Some(per))
            }
            None => (text.trim(), None),
        };
        let mut parts = body.split(':').map(str::trim);
        let kind = parts.next().unwrap_or("");
        let args: Vec<&str> = parts.collect();
        let num = |s: &str| -> Result<f64, ScheduleError> {
            s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| bad(format!("'{s}' is not a finite number")))
        };
        let want = |n: usize| -> Result<(), ScheduleError> {
            if args.len() == n {
                Ok(())
            } else {
                Err(bad(format!("{kind} takes {n} numbers, found {}", args.len())))
            }
        };
        let curve = match kind {
            "const" | "constant" => {
                want(1)?;
                Curve::Constant(num(args[0])?)
            }
            "exp" | "exponential" => {
                want(3)?;
                Curve::Exponential { start: num(args[0])?, decay: num(args[1])?, min: num(args[2])? }
            }
            "linear" => {
                want(3)?;
                let steps = args[2].parse::<u64>().ok().filter(|&n| n > 0);
                let steps = steps.ok_or_else(|| bad(format!("'{}' is not a positive whole number", args[2])))?;
                Curve::Linear { start: num(args[0])?, end: num(args[1])?, steps }
            }
            "poly" | "polynomial" => {
                want(3)?;
                Curve::Polynomial { start: num(args[0])?, power: num(args[1])?, min: num(args[2])? }
            }
            "visits" | "1/n" => match args.len() {
                1 => Curve::Visits { scale: num(args[0])?, power: 1.0 },
                2 => Curve::Visits { scale: num(args[0])?, power: num(args[1])? },
                n => return Err(bad(format!("visits takes 1 or 2 numbers, found {n}"))),
            },
            _ if args.is_empty() => Curve::Constant(num(kind)?),
            other => return Err(bad(format!("unknown kind '{other}'"))),
        };
        let default_per = if matches!(curve, Curve::Visits { .. }) { Per::Visit } else { Per::Episode };
        Ok(Schedule { curve, per: per.unwrap_or(default_per) })
    }
}

/// A schedule counted per episode, at the episode in hand: computed once
/// per episode rather than once per step, and not again once the schedule
/// has settled at its floor ([`Schedule::settles_at`]). The same bits as
/// [`Schedule::value`] at every episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeValue {
    episode: Option<u64>,
    value: f64,
    settled: u64,
}

impl EpisodeValue {
    /// Nothing computed yet, for `schedule`.
    pub fn new(schedule: &Schedule) -> EpisodeValue {
        EpisodeValue { episode: None, value: 0.0, settled: schedule.settles_at().unwrap_or(u64::MAX) }
    }

    /// `schedule.value(episode)`, with `schedule` the one this was made for.
    #[inline(always)]
    pub fn at(&mut self, schedule: &Schedule, episode: u64) -> f64 {
        if self.episode != Some(episode) {
            // Past the floor, the value in hand is the floor's.
            let floored = episode >= self.settled && self.episode.is_some_and(|e| e >= self.settled);
            if !floored {
                self.value = schedule.value(episode);
            }
            self.episode = Some(episode);
        }
        self.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn past_where_an_exponential_settles_every_value_is_its_floor_bit_for_bit() {
        for &(start, decay, min) in &[(1.0, 0.999, 0.01), (1.0, 0.99, 0.05), (0.5, 0.9999, 0.001), (1.0, 0.0, 0.1)] {
            let s = Schedule::exponential(start, decay, min);
            let t0 = s.settles_at().unwrap();
            if decay > 0.0 {
                // Not much past where start * decay^t crosses the floor.
                assert!((t0 as f64) <= (min / start).ln() / decay.ln() + 2.0, "{start} {decay} {min}: {t0}");
            }
            for t in t0..t0 + 20_000 {
                assert_eq!(s.value(t).to_bits(), min.to_bits(), "{start} {decay} {min} at {t}");
            }
        }
        assert_eq!(Schedule::exponential(1.0, 1.0, 0.1).settles_at(), Some(i32::MAX as u64 + 1));
        assert_eq!(Schedule::exponential(1.0, 1.01, 0.1).settles_at(), None);
        assert_eq!(Schedule::exponential(1.0, 0.9, 0.0).settles_at(), None);
        assert_eq!(Schedule::constant(0.1).settles_at(), None);
        let s = Schedule::exponential(1.0, 0.999, 0.01);
        let mut cached = EpisodeValue::new(&s);
        for t in (0..20_000).chain(5..9).chain(19_990..30_000) {
            assert_eq!(cached.at(&s, t).to_bits(), s.value(t).to_bits(), "at {t}");
        }
    }

    #[test]
    fn decays_to_the_floor() {
        let s = Schedule::exponential(1.0, 0.99, 0.05);
        assert_eq!(s.value(0), 1.0);
        assert!((s.value(1) - 0.99).abs() < 1e-15);
        assert!((s.value(10) - 0.99f64.powi(10)).abs() < 1e-15);
        assert_eq!(s.value(1000), 0.05);
        assert_eq!(s.value(u64::MAX), 0.05);
    }

    #[test]
    fn written_schedules_read_back_to_the_same_curve() {
        for text in ["const:0.1", "exp:1:0.99:0.01", "linear:1:0.1:500@step", "poly:1:0.5:0.01", "visits:0.8:1"] {
            let s: Schedule = text.parse().unwrap();
            assert_eq!(s.to_string().parse::<Schedule>().unwrap(), s, "{text}");
        }
        assert_eq!("0.3".parse::<Schedule>().unwrap(), Schedule::constant(0.3));
        assert_eq!("exp:1.0:0.99:0.01".parse::<Schedule>().unwrap(), Schedule::exponential(1.0, 0.99, 0.01));
        assert_eq!("visits:0.8".parse::<Schedule>().unwrap().per, Per::Visit);
        assert_eq!("exp:1:0.9:0@step".parse::<Schedule>().unwrap().per, Per::Step);
    }

    #[test]
    fn each_curve_has_its_documented_values() {
        let lin: Schedule = "linear:1:0:4".parse().unwrap();
        assert_eq!([lin.value(0), lin.value(2), lin.value(4), lin.value(9)], [1.0, 0.5, 0.0, 0.0]);
        let poly: Schedule = "poly:1:1:0.1".parse().unwrap();
        assert_eq!([poly.value(0), poly.value(1), poly.value(100)], [1.0, 0.5, 0.1]);
        let n: Schedule = "visits:1".parse().unwrap();
        assert_eq!([n.value(1), n.value(2), n.value(4)], [1.0, 0.5, 0.25]);
        assert_eq!(n.at(7, 9, 5), 0.2);
    }

    #[test]
    fn bad_schedules_say_what_was_expected() {
        for text in ["", "exp:1:0.9", "exp:a:b:c", "linear:1:0:0", "sine:1", "0.1@hour", "visits:1:2:3"] {
            let e = text.parse::<Schedule>().unwrap_err().to_string();
            assert!(e.contains("expected a number"), "{text}: {e}");
        }
        let e = "exp:1:1.5:0".parse::<Schedule>().unwrap().check("epsilon", 0.0, 1.0).unwrap_err();
        assert!(e.to_string().contains("decay"), "{e}");
        let e = Schedule::constant(2.0).check("epsilon", 0.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "epsilon must be in [0, 1], found 2");
        let e = Schedule::exponential(-1.0, 0.9, 0.05).check("epsilon", 0.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "epsilon must be in [0, 1], found -1");
    }
}
