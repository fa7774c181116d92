//! Text renderings of carrot's results: Q-tables as aligned tables, policies
//! as arrows on the grid, learning curves as sparklines.
//!
//! Everything here returns a `String`; the CLI decides where it goes.
//! Nothing here panics on a table without actions or a policy shorter than
//! its states: a missing action is drawn `?` and listed `(no action)`.
//!
//! ```
//! use carrot_core::QTable;
//!
//! // a corridor a -> b -> goal: "right" is worth more in a and b
//! let names = |v: &[&str]| v.iter().map(|n| n.to_string()).collect::<Vec<_>>();
//! let mut q = QTable::new(3, 2, 0.0, names(&["a", "b", "goal"]), names(&["left", "right"]));
//! q.row_mut(0).copy_from_slice(&[0.5, 0.9]);
//! q.row_mut(1).copy_from_slice(&[0.4, 1.0]);
//! assert_eq!(
//!     carrot_report::qtable(&q, 2),
//!     "state  left  right\n\
//!      a      0.50   0.90\n\
//!      b      0.40   1.00\n\
//!      goal   0.00   0.00\n"
//! );
//!
//! let greedy: Vec<usize> = (0..3).map(|s| q.greedy_first(s)).collect();
//! let policy = carrot_report::policy_list(q.row_names(), &greedy, &[false, false, true], q.action_names());
//! assert_eq!(policy, "a     right\nb     right\ngoal  (terminal)\n");
//! ```

use std::fmt::Write;

use carrot_core::{GridLayout, Mdp, Observe, QTable, ReturnCurve};

/// A Q-table as an aligned text table, shaped like the refresher's slide:
/// a header of action names, one named row per state.
pub fn qtable(q: &QTable, precision: usize) -> String {
    aligned(q, precision, None)
}

/// [`qtable`] with a mark after each value: every column keeps one
/// character after its values, and `mark(text, greedy)` writes a value
/// with its mark (`greedy` for each tied maximum of its row), as the text
/// followed by one character (`*`, or a space). Trailing spaces of a row
/// are dropped. The terminal's table (`carrot_plot::term::qtable`) is this
/// layout with the greedy values starred and painted.
pub fn qtable_marked(q: &QTable, precision: usize, mark: Mark<'_>) -> String {
    aligned(q, precision, Some(mark))
}

/// How a value is written with its mark: `(text, greedy)` to the text and one character.
pub type Mark<'a> = &'a dyn Fn(&str, bool) -> String;

/// The one aligned layout of a Q-table ([`qtable`], [`qtable_marked`]).
fn aligned(q: &QTable, precision: usize, mark: Option<Mark<'_>>) -> String {
    let cells: Vec<Vec<(String, bool)>> = (0..q.rows())
        .map(|s| {
            let max = q.max(s);
            q.row(s).iter().map(|v| (format!("{v:.precision$}"), *v == max)).collect()
        })
        .collect();
    let extra = usize::from(mark.is_some());
    let name_w = q.row_names().iter().map(|n| n.chars().count()).max().unwrap_or(0).max("state".len());
    let widths: Vec<usize> = (0..q.actions())
        .map(|a| {
            let data = cells.iter().map(|r| r[a].0.len() + extra).max().unwrap_or(0);
            data.max(q.action_names()[a].chars().count())
        })
        .collect();
    let mut out = String::new();
    let _ = write!(out, "{:<name_w$}", "state");
    for (a, w) in widths.iter().enumerate() {
        let _ = write!(out, "  {:>w$}", q.action_names()[a]);
    }
    out.push('\n');
    for (s, row) in cells.iter().enumerate() {
        let _ = write!(out, "{:<name_w$}", q.row_names()[s]);
        for ((text, greedy), w) in row.iter().zip(&widths) {
            match mark {
                None => {
                    let _ = write!(out, "  {text:>w$}");
                }
                Some(mark) => {
                    let pad = " ".repeat(w.saturating_sub(text.len() + 1));
                    let _ = write!(out, "  {pad}{}", mark(text, *greedy));
                }
            }
        }
        if mark.is_some() {
            out.truncate(out.trim_end_matches(' ').len());
        }
        out.push('\n');
    }
    out
}

/// A policy drawn on its grid: an arrow per cell for the action taken,
/// `#` for walls, the cell's letter (`G`, `H`...) for terminal cells and for
/// hazards (`X`, which may send the agent back to the start instead), and
/// the action's initial when it does not move.
pub fn policy_grid(layout: &GridLayout, actions: &[usize], terminal: &[bool], action_names: &[String]) -> String {
    let mut out = String::new();
    for r in 0..layout.rows {
        for c in 0..layout.cols {
            let i = r * layout.cols + c;
            let ch = match layout.cell_state[i] {
                None => '#',
                Some(s) if terminal.get(s as usize).copied().unwrap_or(false) || layout.cells[i] == 'X' => {
                    layout.cells[i]
                }
                Some(s) => match actions.get(s as usize) {
                    Some(&a) => match layout.action_dirs.get(a).copied().flatten() {
                        Some(d) => d.arrow(),
                        None => action_names.get(a).and_then(|n| n.chars().next()).unwrap_or('?'),
                    },
                    None => '?',
                },
            };
            if c > 0 {
                out.push(' ');
            }
            out.push(ch);
        }
        out.push('\n');
    }
    out
}

/// A policy as one `state -> action` line per state.
pub fn policy_list(state_names: &[String], actions: &[usize], terminal: &[bool], action_names: &[String]) -> String {
    let w = state_names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    let mut out = String::new();
    for (s, name) in state_names.iter().enumerate() {
        if terminal.get(s).copied().unwrap_or(false) {
            let _ = writeln!(out, "{name:<w$}  (terminal)");
        } else {
            let action = actions.get(s).and_then(|&a| action_names.get(a)).map_or("(no action)", String::as_str);
            let _ = writeln!(out, "{name:<w$}  {action}");
        }
    }
    out
}

/// A sparkline of a run's learning curve: its bins averaged into `width` buckets.
pub fn sparkline(returns: &ReturnCurve, width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let bins = returns.bins();
    if bins.is_empty() || width == 0 {
        return String::new();
    }
    let buckets = width.min(bins.len());
    let means: Vec<f64> = (0..buckets)
        .map(|b| {
            let lo = b * bins.len() / buckets;
            let hi = ((b + 1) * bins.len() / buckets).max(lo + 1);
            let episodes: u64 = bins[lo..hi].iter().map(|x| x.episodes).sum();
            bins[lo..hi].iter().map(|x| x.sum).sum::<f64>() / episodes as f64
        })
        .collect();
    let (min, max) = means.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    means
        .iter()
        .map(|&v| if max > min { BARS[(((v - min) / (max - min)) * 7.0).round() as usize] } else { BARS[3] })
        .collect()
}

/// The greedy policy of `q` (ties to the first action): arrows on the grid
/// when the model has a layout, else one line per state; followed, when
/// some state's maximum is tied, by [`tied_maxima`]'s list of them.
pub fn greedy_policy(q: &QTable, model: Option<&Mdp>, observe: Observe) -> String {
    let actions: Vec<usize> = (0..q.rows()).map(|s| q.greedy_first(s)).collect();
    let mut out = greedy_map(q, model, observe, &actions);
    out.push_str(&tied_maxima(q, model, observe));
    out
}

/// The heading of [`tied_maxima`]'s list.
pub const TIED_MAXIMA_LEGEND: &str =
    "Tied maxima (drawn as the first; graded as uniformly random among them, as a greedy agent breaks ties):";

/// The states of `q` whose maximum is tied, with their tied actions: the
/// actions of `carrot_algos::planners::argmax_set(row, 0.0)`, the set a
/// grade's greedy policy (`StochasticPolicy::uniform_greedy(q, 0.0)`)
/// draws from uniformly. Terminal and reset states of `model` (when `q` is
/// its state table) are left out: nothing is chosen there. Empty when no
/// maximum is tied; else [`TIED_MAXIMA_LEGEND`] and one `state  a, b` line per such state.
pub fn tied_maxima(q: &QTable, model: Option<&Mdp>, observe: Observe) -> String {
    let model = model.filter(|m| observe == Observe::State && q.rows() == m.num_states());
    let acted_in = |s: usize| model.is_none_or(|m| !m.terminal_states()[s] && !m.is_reset_state(s));
    let tied: Vec<(usize, Vec<usize>)> = (0..q.rows())
        .filter(|&s| acted_in(s))
        .map(|s| (s, carrot_algos::planners::argmax_set(q.row(s), 0.0)))
        .filter(|(_, set)| set.len() > 1)
        .collect();
    if tied.is_empty() {
        return String::new();
    }
    let w = tied.iter().map(|(s, _)| q.row_names()[*s].chars().count()).max().unwrap_or(0);
    let mut out = format!("{TIED_MAXIMA_LEGEND}\n");
    for (s, set) in tied {
        let names: Vec<&str> = set.iter().map(|&a| q.action_names()[a].as_str()).collect();
        let _ = writeln!(out, "  {:<w$}  {}", q.row_names()[s], names.join(", "));
    }
    out
}

fn greedy_map(q: &QTable, model: Option<&Mdp>, observe: Observe, actions: &[usize]) -> String {
    match model {
        Some(m) if observe == Observe::State && q.rows() == m.num_states() => {
            let terminal = m.terminal_states();
            match m.layout() {
                Some(l) => policy_grid(l, actions, terminal, q.action_names()),
                None => policy_list(q.row_names(), actions, terminal, q.action_names()),
            }
        }
        _ => policy_list(q.row_names(), actions, &[], q.action_names()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::Direction;

    #[test]
    fn draws_arrows_walls_and_terminals() {
        let layout = GridLayout {
            rows: 1,
            cols: 3,
            cells: vec!['S', '#', 'G'],
            cell_state: vec![Some(0), None, Some(1)],
            action_dirs: vec![Some(Direction::Up), Some(Direction::Right)],
        };
        let names = vec!["up".to_string(), "right".to_string()];
        assert_eq!(policy_grid(&layout, &[1, 0], &[false, true], &names), "→ # G\n");
    }

    #[test]
    fn a_tied_maximum_is_listed_with_its_tied_actions_and_an_untied_table_draws_as_before() {
        let names = || {
            (vec!["s1".to_string(), "s2".into(), "s10".into()], vec!["up".to_string(), "right".into(), "down".into()])
        };
        let (states, actions) = names();
        let untied =
            QTable::from_values(3, 3, vec![1.0, 0.0, 0.5, 0.0, 2.0, 1.0, -1.0, -2.0, -3.0], states, actions).unwrap();
        assert_eq!(greedy_policy(&untied, None, Observe::State), "s1   up\ns2   right\ns10  up\n");
        assert_eq!(tied_maxima(&untied, None, Observe::State), "");
        let (states, actions) = names();
        let tied =
            QTable::from_values(3, 3, vec![1.0, 0.0, 1.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0], states, actions).unwrap();
        assert_eq!(
            greedy_policy(&tied, None, Observe::State),
            format!("s1   up\ns2   right\ns10  up\n{TIED_MAXIMA_LEGEND}\n  s1   up, down\n  s10  up, right, down\n")
        );
    }

    #[test]
    fn tables_align_under_action_names() {
        let q = QTable::from_values(
            2,
            2,
            vec![-0.1, 0.0, 4.58, -1.0],
            vec!["s1".into(), "s2".into()],
            vec!["up".into(), "right".into()],
        )
        .unwrap();
        assert_eq!(qtable(&q, 2), "state     up  right\ns1     -0.10   0.00\ns2      4.58  -1.00\n");
    }

    #[test]
    fn tables_without_actions_render_without_panicking() {
        let q = QTable::try_new(2, 1, 0.0, vec![], vec![]).unwrap();
        assert_eq!(qtable(&q, 1), "state    0\n0      0.0\n1      0.0\n");
        let names = vec!["a".to_string(), "b".to_string()];
        assert_eq!(policy_list(&names, &[0, 0], &[], &[]), "a  (no action)\nb  (no action)\n");
        assert_eq!(policy_list(&names, &[], &[], &[]), "a  (no action)\nb  (no action)\n");
        let layout = GridLayout {
            rows: 1,
            cols: 2,
            cells: vec!['S', 'G'],
            cell_state: vec![Some(0), Some(1)],
            action_dirs: vec![],
        };
        assert_eq!(policy_grid(&layout, &[], &[], &[]), "? ?\n");
    }

    #[test]
    fn sparkline_spans_min_to_max() {
        let of = |v: &[f64]| ReturnCurve::of(v.iter().copied());
        assert_eq!(sparkline(&of(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]), 8), "▁▂▃▄▅▆▇█");
        assert_eq!(sparkline(&of(&[]), 8), "");
        assert_eq!(sparkline(&of(&[0.0, 0.0, 7.0, 7.0]), 2), "▁█");
    }
}
