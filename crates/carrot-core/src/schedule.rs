//! [`Schedule`]: a value that decays over time, such as ε in ε-greedy.

/// `value(t) = max(min, start * decay^t)`: the refresher's
/// `eps_t = max(eps_min, eps0 * decay^t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// ε0, the value at t = 0.
    pub start: f64,
    /// ε_min, the floor.
    pub min: f64,
    /// δ, the factor per unit of t.
    pub decay: f64,
}

impl Schedule {
    /// A schedule that never changes.
    pub fn constant(v: f64) -> Schedule {
        Schedule { start: v, min: v, decay: 1.0 }
    }
    /// The value at time `t`.
    #[inline]
    pub fn value(&self, t: u64) -> f64 {
        let decayed = if t <= i32::MAX as u64 { self.start * self.decay.powi(t as i32) } else { 0.0 };
        decayed.max(self.min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decays_to_the_floor() {
        let s = Schedule { start: 1.0, min: 0.05, decay: 0.99 };
        assert_eq!(s.value(0), 1.0);
        assert!((s.value(1) - 0.99).abs() < 1e-15);
        assert!((s.value(10) - 0.99f64.powi(10)).abs() < 1e-15);
        assert_eq!(s.value(1000), 0.05);
        assert_eq!(s.value(u64::MAX), 0.05);
    }
}
