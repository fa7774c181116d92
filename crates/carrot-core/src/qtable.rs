//! [`QTable`]: the action-value function Q(S x A), one flat row per state.

use rand::Rng;

/// Q(s, a) for `rows` observations and `actions` actions, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    rows: usize,
    actions: usize,
    values: Vec<f64>,
    row_names: Vec<String>,
    action_names: Vec<String>,
}

impl QTable {
    /// A table filled with `init`, with names (numbers when a list is empty).
    pub fn new(rows: usize, actions: usize, init: f64, row_names: Vec<String>, action_names: Vec<String>) -> QTable {
        let row_names = if row_names.len() == rows { row_names } else { (0..rows).map(|i| i.to_string()).collect() };
        let action_names =
            if action_names.len() == actions { action_names } else { (0..actions).map(|i| i.to_string()).collect() };
        QTable { rows, actions, values: vec![init; rows * actions], row_names, action_names }
    }
    /// A table from row-major values; `None` if the length is wrong.
    pub fn from_values(
        rows: usize,
        actions: usize,
        values: Vec<f64>,
        row_names: Vec<String>,
        action_names: Vec<String>,
    ) -> Option<QTable> {
        if values.len() != rows.checked_mul(actions)? {
            return None;
        }
        let mut q = QTable::new(rows, actions, 0.0, row_names, action_names);
        q.values = values;
        Some(q)
    }
    /// Number of rows (states or percepts).
    #[inline]
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of actions.
    #[inline]
    pub fn actions(&self) -> usize {
        self.actions
    }
    /// Row names.
    pub fn row_names(&self) -> &[String] {
        &self.row_names
    }
    /// Action names.
    pub fn action_names(&self) -> &[String] {
        &self.action_names
    }
    /// All values, row-major.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// All values, mutable.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
    /// Q(s, a).
    #[inline]
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.actions + a]
    }
    /// Set Q(s, a).
    #[inline]
    pub fn set(&mut self, s: usize, a: usize, v: f64) {
        self.values[s * self.actions + a] = v;
    }
    /// The row of `s`.
    #[inline]
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.actions..(s + 1) * self.actions]
    }
    /// The row of `s`, mutable.
    #[inline]
    pub fn row_mut(&mut self, s: usize) -> &mut [f64] {
        &mut self.values[s * self.actions..(s + 1) * self.actions]
    }
    /// max_a Q(s, a).
    #[inline]
    pub fn max(&self, s: usize) -> f64 {
        self.row(s).iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
    /// The greedy action, ties broken uniformly at random from `rng`. No
    /// random number is drawn when the maximum is unique.
    #[inline]
    pub fn greedy<R: Rng + ?Sized>(&self, s: usize, rng: &mut R) -> usize {
        argmax_random_ties(self.row(s), rng)
    }
    /// The greedy action, ties going to the lowest index.
    pub fn greedy_first(&self, s: usize) -> usize {
        argmax_first(self.row(s))
    }
    /// Append a row (for environments that cannot count their states).
    pub fn push_row(&mut self, name: String, init: f64) -> usize {
        self.values.extend(std::iter::repeat_n(init, self.actions));
        self.row_names.push(name);
        self.rows += 1;
        self.rows - 1
    }
}

/// The first index whose value is not NaN (0 if every value is NaN): the
/// starting point of the argmax scans, so that NaN never wins against a number.
#[inline]
fn first_number(row: &[f64]) -> usize {
    row.iter().position(|v| !v.is_nan()).unwrap_or(0)
}

/// Index of the largest value, lowest index on ties. NaN values are never
/// chosen unless every value is NaN (then 0).
pub fn argmax_first(row: &[f64]) -> usize {
    let mut best = first_number(row);
    for (i, &v) in row.iter().enumerate().skip(best + 1) {
        if v > row[best] {
            best = i;
        }
    }
    best
}

/// Index of the largest value, ties broken uniformly at random. Draws one
/// number only when there is a tie. NaN values are never chosen unless every
/// value is NaN (then 0).
#[inline]
pub fn argmax_random_ties<R: Rng + ?Sized>(row: &[f64], rng: &mut R) -> usize {
    let mut best = first_number(row);
    let mut ties = 1u32;
    for (i, &v) in row.iter().enumerate().skip(best + 1) {
        if v > row[best] {
            best = i;
            ties = 1;
        } else if v == row[best] {
            ties += 1;
        }
    }
    if ties == 1 {
        return best;
    }
    let mut pick = rng.random_range(0..ties);
    let m = row[best];
    for (i, &v) in row.iter().enumerate().skip(best) {
        if v == m {
            if pick == 0 {
                return i;
            }
            pick -= 1;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn ties_are_broken_at_random_and_uniques_are_not() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let mut counts = [0usize; 4];
        for _ in 0..4000 {
            counts[argmax_random_ties(&[1.0, 3.0, 0.0, 3.0], &mut rng)] += 1;
        }
        assert_eq!(counts[0] + counts[2], 0);
        assert!(counts[1] > 1800 && counts[3] > 1800, "{counts:?}");
        assert_eq!(argmax_random_ties(&[0.0, 2.0, 1.0], &mut rng), 1);
        assert_eq!(argmax_first(&[1.0, 3.0, 3.0]), 1);
    }

    #[test]
    fn nan_never_beats_a_number() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        assert_eq!(argmax_first(&[f64::NAN, 1.0, 2.0]), 2);
        assert_eq!(argmax_first(&[f64::NAN, f64::NAN]), 0);
        assert_eq!(argmax_first(&[]), 0);
        for _ in 0..50 {
            assert_eq!(argmax_random_ties(&[f64::NAN, 1.0, 2.0, f64::NAN], &mut rng), 2);
            assert_ne!(argmax_random_ties(&[f64::NAN, 4.0, 0.0, 4.0], &mut rng), 0);
        }
        assert_eq!(argmax_random_ties(&[f64::NAN, f64::NAN], &mut rng), 0);
    }
}
