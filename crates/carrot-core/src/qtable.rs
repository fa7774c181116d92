//! [`QTable`]: the action-value function Q(S x A), one flat row per state.
//!
//! # Limits
//!
//! A table read from a file or sized from a log is built with
//! [`QTable::try_new`] or [`QTable::from_values`], which refuse shapes past
//! [`MAX_CELLS`] (`max(rows, 1) x actions`, so neither count alone can pass
//! it) and tables without actions. The cap is raised with the environment
//! variable [`MAX_CELLS_VAR`] (`CARROT_MAX_TABLE_CELLS=N`).

use rand::Rng;
use thiserror::Error;

use crate::names::Names;

/// The default cap on the cells of a table built from untrusted sizes:
/// `max(rows, 1) x actions`. 2^26 cells is 512 MiB of values.
pub const MAX_CELLS: usize = 1 << 26;

/// The environment variable that raises (or lowers) [`MAX_CELLS`].
pub const MAX_CELLS_VAR: &str = "CARROT_MAX_TABLE_CELLS";

/// The cap in force: [`MAX_CELLS_VAR`] when it holds a number, else [`MAX_CELLS`].
pub fn max_cells() -> usize {
    std::env::var(MAX_CELLS_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(MAX_CELLS)
}

/// A shape or contents that cannot make a [`QTable`].
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum TableError {
    /// No actions: no greedy action, no row to show.
    #[error("a Q-table needs at least one action, found {rows} states x 0 actions")]
    NoActions {
        /// Rows given.
        rows: usize,
    },
    /// Past the cap on cells.
    #[error(
        "{rows} states x {actions} actions is more than the cap of {cap} cells (MAX_CELLS); \
         raise it with {MAX_CELLS_VAR}=N"
    )]
    TooLarge {
        /// Rows given.
        rows: usize,
        /// Actions given.
        actions: usize,
        /// The cap in force.
        cap: usize,
    },
    /// The values do not fill the shape.
    #[error("{rows} states x {actions} actions needs {} values, found {found}", rows * actions)]
    Values {
        /// Rows given.
        rows: usize,
        /// Actions given.
        actions: usize,
        /// Values given.
        found: usize,
    },
    /// A horizon that does not divide the rows into whole layers.
    #[error("a time-aware table of {rows} rows cannot have a horizon of {horizon} steps (expected a horizon of at least 1 that divides the rows)")]
    Horizon {
        /// Rows given.
        rows: usize,
        /// The horizon given.
        horizon: u32,
    },
    /// A list of names that is neither empty nor one per row (or action).
    #[error("expected {expected} {what} names (or none), found {found}")]
    Names {
        /// `state` or `action`.
        what: &'static str,
        /// The count of rows or actions.
        expected: usize,
        /// Names given.
        found: usize,
    },
}

fn check_names(rows: usize, actions: usize, row_names: &[String], action_names: &[String]) -> Result<(), TableError> {
    for (what, expected, found) in [("state", rows, row_names.len()), ("action", actions, action_names.len())] {
        if found != 0 && found != expected {
            return Err(TableError::Names { what, expected, found });
        }
    }
    Ok(())
}

/// Checks a shape against [`max_cells`]: at least one action, and
/// `max(rows, 1) x actions` within the cap. Returns `rows x actions`.
pub fn check_shape(rows: usize, actions: usize) -> Result<usize, TableError> {
    if actions == 0 {
        return Err(TableError::NoActions { rows });
    }
    let cap = max_cells();
    match rows.max(1).checked_mul(actions) {
        Some(n) if n <= cap => Ok(rows * actions),
        _ => Err(TableError::TooLarge { rows, actions, cap }),
    }
}

/// Q(s, a) for `rows` observations and `actions` actions, row-major.
///
/// A *time-aware* table ([`QTable::with_horizon`]) holds one layer of
/// `rows / H` states per time step of a horizon `H`: row `t * S + s` is
/// `Q_t(s, ·)`, state `s` after `t` steps were taken (`H - t` steps left),
/// the layout the time-aware environment observes. Its greedy policy
/// ([`Policy`](crate::Policy)) reads the row of the step it is at.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    rows: usize,
    actions: usize,
    values: Vec<f64>,
    row_names: Names,
    action_names: Names,
    /// The horizon of a time-aware table (`None`: one row per state).
    horizon: Option<u32>,
}

impl QTable {
    /// A table filled with `init`, with names (numbers when a list is empty).
    ///
    /// For shapes taken from a model that is already built. A shape from a
    /// file, a log or a remote program goes through [`QTable::try_new`]:
    /// `new` allocates what it is asked for, and so aborts on a shape whose
    /// cells do not fit in memory.
    pub fn new(
        rows: usize,
        actions: usize,
        init: f64,
        row_names: impl Into<Names>,
        action_names: impl Into<Names>,
    ) -> QTable {
        QTable::named(rows, actions, vec![init; rows * actions], row_names, action_names)
    }
    /// A table filled with `init`, for a shape that is not trusted: checked
    /// by [`check_shape`] before anything is allocated. Name lists must be
    /// empty (numbered names) or one per row and per action.
    pub fn try_new(
        rows: usize,
        actions: usize,
        init: f64,
        row_names: impl Into<Names>,
        action_names: impl Into<Names>,
    ) -> Result<QTable, TableError> {
        let (row_names, action_names) = (row_names.into(), action_names.into());
        let cells = check_shape(rows, actions)?;
        check_names(rows, actions, &row_names, &action_names)?;
        let mut values = Vec::new();
        values.resize(cells, init);
        Ok(QTable::named(rows, actions, values, row_names, action_names))
    }

    fn named(
        rows: usize,
        actions: usize,
        values: Vec<f64>,
        row_names: impl Into<Names>,
        action_names: impl Into<Names>,
    ) -> QTable {
        let numbered = |n: usize| Names::new((0..n).map(|i| i.to_string()).collect());
        let (row_names, action_names) = (row_names.into(), action_names.into());
        let row_names = if row_names.len() == rows { row_names } else { numbered(rows) };
        let action_names = if action_names.len() == actions { action_names } else { numbered(actions) };
        QTable { rows, actions, values, row_names, action_names, horizon: None }
    }

    /// A table from row-major values, checked like [`QTable::try_new`]; an
    /// error when the values do not fill the shape.
    pub fn from_values(
        rows: usize,
        actions: usize,
        values: Vec<f64>,
        row_names: impl Into<Names>,
        action_names: impl Into<Names>,
    ) -> Result<QTable, TableError> {
        let (row_names, action_names) = (row_names.into(), action_names.into());
        let cells = check_shape(rows, actions)?;
        if values.len() != cells {
            return Err(TableError::Values { rows, actions, found: values.len() });
        }
        check_names(rows, actions, &row_names, &action_names)?;
        Ok(QTable::named(rows, actions, values, row_names, action_names))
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
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// All values, mutable.
    #[inline]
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
    #[inline(always)]
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.actions..(s + 1) * self.actions]
    }
    /// The row of `s`, mutable.
    #[inline]
    pub fn row_mut(&mut self, s: usize) -> &mut [f64] {
        &mut self.values[s * self.actions..(s + 1) * self.actions]
    }
    /// max_a Q(s, a).
    #[inline(always)]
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
    /// The table as a time-aware one of horizon `horizon`: `rows / horizon`
    /// states per layer, row `t * S + s` for state `s` after `t` steps
    /// (see [`QTable`]). An error unless the horizon is at least 1 and
    /// divides the rows.
    pub fn with_horizon(mut self, horizon: u32) -> Result<QTable, TableError> {
        let h = horizon as usize;
        if h == 0 || !self.rows.is_multiple_of(h) {
            return Err(TableError::Horizon { rows: self.rows, horizon });
        }
        self.horizon = Some(horizon);
        Ok(self)
    }
    /// The horizon of a time-aware table (`None`: one row per state).
    #[inline]
    pub fn horizon(&self) -> Option<u32> {
        self.horizon
    }
    /// The states of a layer: the rows of a table with no horizon.
    #[inline]
    pub fn states(&self) -> usize {
        match self.horizon {
            Some(h) => self.rows / h as usize,
            None => self.rows,
        }
    }
    /// The row of state `s` after `t` steps (past the horizon, the last
    /// layer's; with no horizon, `s`).
    #[inline]
    pub fn row_at(&self, t: usize, s: usize) -> usize {
        match self.horizon {
            Some(h) => t.min(h as usize - 1) * self.states() + s,
            None => s,
        }
    }
    /// Layer `t` (`Q_t`, state `s` after `t` steps) as a table of its own,
    /// named by the first layer's row names (the table itself when it has no horizon).
    pub fn layer(&self, t: usize) -> QTable {
        let n = self.states();
        let first = self.row_at(t, 0);
        let names: Vec<String> = self.row_names[..n].to_vec();
        QTable::named(
            n,
            self.actions,
            self.values[first * self.actions..(first + n) * self.actions].to_vec(),
            names,
            self.action_names.clone(),
        )
    }
    /// Append a row (for environments that cannot count their states).
    pub fn push_row(&mut self, name: String, init: f64) -> usize {
        debug_assert!(self.horizon.is_none(), "a time-aware table has a fixed shape");
        self.values.extend(std::iter::repeat_n(init, self.actions));
        std::sync::Arc::make_mut(&mut self.row_names).push(name);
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
#[inline(always)]
pub fn argmax_random_ties<R: Rng + ?Sized>(row: &[f64], rng: &mut R) -> usize {
    let mut best = first_number(row);
    let Some(&first) = row.get(best) else {
        return best;
    };
    let (mut m, mut ties) = (first, 1u32);
    for (i, &v) in row.iter().enumerate().skip(best + 1) {
        if v > m {
            (best, m, ties) = (i, v, 1);
        } else if v == m {
            ties += 1;
        }
    }
    if ties == 1 {
        return best;
    }
    pick_tie(row, best, m, ties, rng)
}

/// The tie of `argmax_random_ties`: one draw picks among the `ties` values
/// equal to `m` from index `best` (the first of them) on.
#[inline(never)]
fn pick_tie<R: Rng + ?Sized>(row: &[f64], best: usize, m: f64, ties: u32, rng: &mut R) -> usize {
    let mut pick = rng.random_range(0..ties);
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
    fn untrusted_shapes_are_errors_not_aborts() {
        assert_eq!(QTable::try_new(3, 0, 0.0, vec![], vec![]), Err(TableError::NoActions { rows: 3 }));
        assert!(matches!(QTable::try_new(0, usize::MAX, 0.0, vec![], vec![]), Err(TableError::TooLarge { .. })));
        assert!(matches!(QTable::try_new(usize::MAX, 2, 0.0, vec![], vec![]), Err(TableError::TooLarge { .. })));
        assert!(matches!(QTable::try_new(1_000_000_000, 1, 0.0, vec![], vec![]), Err(TableError::TooLarge { .. })));
        assert_eq!(
            QTable::from_values(1_000_000_000, 0, vec![], vec![], vec![]),
            Err(TableError::NoActions { rows: 1_000_000_000 })
        );
        assert_eq!(
            QTable::from_values(2, 2, vec![0.0; 3], vec![], vec![]),
            Err(TableError::Values { rows: 2, actions: 2, found: 3 })
        );
        assert_eq!(
            QTable::try_new(2, 1, 0.0, vec!["a".into()], vec![]),
            Err(TableError::Names { what: "state", expected: 2, found: 1 })
        );
        let q = QTable::try_new(0, 3, 0.0, vec![], vec![]).unwrap();
        assert_eq!((q.rows(), q.action_names().len()), (0, 3));
        let e = check_shape(MAX_CELLS, 2).unwrap_err().to_string();
        assert!(e.contains("(MAX_CELLS); raise it with CARROT_MAX_TABLE_CELLS=N"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn any_shape_is_a_table_or_an_error(rows in proptest::num::usize::ANY, actions in proptest::num::usize::ANY,
                                            small in 0usize..64, len in 0usize..8) {
            for (r, a) in [(rows, actions), (small, actions), (rows, small), (small, len)] {
                // (shapes that pass the cap but are large are checked, not allocated)
                if check_shape(r, a).map_or(true, |n| n <= 1 << 16) {
                    if let Ok(q) = QTable::try_new(r, a, 0.0, vec![], vec![]) {
                        proptest::prop_assert_eq!(q.values().len(), r * a);
                    }
                }
                let _ = QTable::from_values(r, a, vec![0.0; len], vec![], vec![]);
            }
        }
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
