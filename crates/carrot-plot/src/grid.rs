//! What each cell of a grid shows: one classification of cells for the
//! pictures and the coloured terminal maps.
//!
//! The arrow of a cell comes from [`carrot_report::policy_grid`], the one
//! place a policy becomes arrows; this module adds what kind of cell it is.

use carrot_core::GridLayout;

use crate::error::PlotError;

/// What kind of cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Not a state.
    Wall,
    /// A terminal cell that is not a hazard.
    Goal,
    /// A hazard (`X`, or a FrozenLake hole `H`).
    Hazard,
    /// A start cell.
    Start,
    /// Any other cell.
    Open,
}

/// Map letters with a kind of their own; other terminal cells are goals.
const LETTERS: [(char, Kind); 5] =
    [('#', Kind::Wall), ('G', Kind::Goal), ('X', Kind::Hazard), ('H', Kind::Hazard), ('S', Kind::Start)];

/// One cell of a drawn grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mark {
    /// Its kind.
    pub kind: Kind,
    /// Its map letter.
    pub letter: char,
    /// Its state (`None` for walls).
    pub state: Option<usize>,
    /// The policy's symbol (an arrow, or the action's initial), for cells
    /// that act; `None` for walls, terminal cells, hazards and when there
    /// is no policy.
    pub symbol: Option<char>,
}

/// A policy to draw: one action per state, and the action names.
#[derive(Debug, Clone, Copy)]
pub struct PolicyView<'a> {
    /// The action of each state.
    pub actions: &'a [usize],
    /// Action names.
    pub action_names: &'a [String],
}

/// The number of states a layout refers to (one more than its largest).
fn states_of(layout: &GridLayout) -> usize {
    layout.cell_state.iter().flatten().map(|&s| s as usize + 1).max().unwrap_or(0)
}

/// Check that the layout is consistent and that per-state inputs cover its states.
pub(crate) fn check(
    layout: &GridLayout,
    per_state: &[(&'static str, usize)],
    max_cells: usize,
) -> Result<(), PlotError> {
    let cells = layout.rows.saturating_mul(layout.cols);
    if cells > max_cells {
        return Err(PlotError::OverLimit {
            what: "grid cells",
            found: cells,
            max: max_cells,
            setting: "PlotLimits::max_grid_cells",
        });
    }
    for (what, found) in [("layout cells", layout.cells.len()), ("layout cell states", layout.cell_state.len())] {
        if found != cells {
            return Err(PlotError::Shape { what, expected: cells, found });
        }
    }
    let n = states_of(layout);
    for &(what, found) in per_state {
        if found < n {
            return Err(PlotError::Shape { what, expected: n, found });
        }
    }
    Ok(())
}

/// The marks of every cell, row-major. `terminal` and the policy's actions
/// must cover the layout's states, or the result is a [`PlotError::Shape`].
pub fn marks(
    layout: &GridLayout,
    terminal: &[bool],
    policy: Option<PolicyView<'_>>,
    max_cells: usize,
) -> Result<Vec<Mark>, PlotError> {
    let mut lens = vec![("terminal flags", terminal.len())];
    if let Some(p) = policy {
        lens.push(("policy actions", p.actions.len()));
    }
    check(layout, &lens, max_cells)?;
    let symbols: Option<Vec<char>> = policy.map(|p| {
        carrot_report::policy_grid(layout, p.actions, terminal, p.action_names)
            .lines()
            .flat_map(|l| l.chars().step_by(2).collect::<Vec<_>>())
            .collect()
    });
    Ok((0..layout.cells.len())
        .map(|i| {
            let letter = layout.cells[i];
            let state = layout.cell_state[i].map(|s| s as usize);
            let is_terminal = state.is_some_and(|s| terminal[s]);
            let kind = match (state, LETTERS.iter().find(|l| l.0 == letter).map(|l| l.1)) {
                (None, _) => Kind::Wall,
                (Some(_), Some(Kind::Hazard)) => Kind::Hazard,
                (Some(_), _) if is_terminal => Kind::Goal,
                (Some(_), Some(Kind::Start)) => Kind::Start,
                _ => Kind::Open,
            };
            let acts = matches!(kind, Kind::Start | Kind::Open);
            let symbol = symbols.as_ref().and_then(|s| s.get(i).copied()).filter(|_| acts);
            Mark { kind, letter, state, symbol }
        })
        .collect())
}
