//! Coloured terminal renderings: a Q-table with the greedy action
//! highlighted, a policy beside its map, and the value of each cell
//! coloured by value.
//!
//! Colour is decided once by [`use_colour`] (`--color auto|always|never`
//! and `NO_COLOR`) and carried as a [`Paint`]; with colour off the output is
//! plain text that still marks everything (a `*` after greedy values, the
//! map letters beside the arrows).

use std::ffi::OsStr;
use std::fmt::Write;

use carrot_core::{GridLayout, QTable};

use crate::colour::{self, Rgb};
use crate::error::PlotError;
use crate::grid::{self, Kind, PolicyView};

/// When to colour: `--color auto|always|never`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorChoice {
    /// When writing to a terminal and `NO_COLOR` is unset or empty.
    #[default]
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// One row per [`ColorChoice`]: its name on the command line.
const CHOICES: [(ColorChoice, &str); 3] =
    [(ColorChoice::Auto, "auto"), (ColorChoice::Always, "always"), (ColorChoice::Never, "never")];

impl ColorChoice {
    /// The choice named `name` (`auto`, `always` or `never`).
    pub fn from_name(name: &str) -> Option<ColorChoice> {
        CHOICES.iter().find(|c| c.1 == name).map(|c| c.0)
    }
    /// Its name.
    pub fn name(self) -> &'static str {
        CHOICES.iter().find(|c| c.0 == self).map_or("auto", |c| c.1)
    }
    /// Every name.
    pub fn names() -> [&'static str; 3] {
        CHOICES.map(|c| c.1)
    }
}

/// Whether to colour: `Always` and `Never` decide; `Auto` colours a
/// terminal unless `no_color` (the value of `NO_COLOR`) is set and not
/// empty, as <https://no-color.org> asks. The caller (the CLI) says
/// whether the output is a terminal and passes `NO_COLOR`: this crate
/// reads neither.
pub fn use_colour(choice: ColorChoice, is_terminal: bool, no_color: Option<&OsStr>) -> bool {
    match choice {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => is_terminal && no_color.is_none_or(OsStr::is_empty),
    }
}

/// Writes text with or without ANSI colours (xterm 256 colours).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Paint {
    /// Colour on.
    pub on: bool,
}

impl Paint {
    /// Colour on or off.
    pub fn new(on: bool) -> Paint {
        Paint { on }
    }
    /// `text` in bold, foreground `fg`.
    pub fn strong(self, text: &str, fg: Rgb) -> String {
        if self.on {
            format!("\x1b[1;38;5;{}m{text}\x1b[0m", colour::xterm256(fg))
        } else {
            text.to_string()
        }
    }
    /// `text` on background `bg`, in the ink that reads on it.
    pub fn on_bg(self, text: &str, bg: Rgb) -> String {
        if self.on {
            let fg = colour::ink_on(bg);
            format!("\x1b[38;5;{};48;5;{}m{text}\x1b[0m", colour::xterm256(fg), colour::xterm256(bg))
        } else {
            text.to_string()
        }
    }
}

const GREEDY: Rgb = Rgb(40, 200, 60);

/// A Q-table as an aligned table: a header of action names, one named row
/// per state; each greedy value (every tied maximum) is followed by `*` and,
/// with colour, bold green.
pub fn qtable(q: &QTable, precision: usize, paint: Paint) -> String {
    carrot_report::qtable_marked(q, precision, &|text, greedy| {
        if greedy {
            paint.strong(&format!("{text}*"), GREEDY)
        } else {
            format!("{text} ")
        }
    })
}

fn kind_colour(kind: Kind) -> Option<Rgb> {
    match kind {
        Kind::Wall => Some(colour::WALL),
        Kind::Goal => Some(colour::GOAL),
        Kind::Hazard => Some(colour::HAZARD),
        Kind::Start => Some(colour::START),
        Kind::Open => None,
    }
}

fn cell(paint: Paint, text: &str, bg: Option<Rgb>) -> String {
    match bg {
        Some(bg) => paint.on_bg(text, bg),
        None => text.to_string(),
    }
}

/// A policy on its grid, beside the map: the map's letters on the left
/// (`S` start, `G` goals, `X`/`H` hazards, `#` walls), the policy's arrows
/// on the right (terminal cells keep their letter). With colour, walls,
/// goals, hazards and the start are shaded on both sides.
pub fn policy_map(
    layout: &GridLayout,
    terminal: &[bool],
    policy: PolicyView<'_>,
    paint: Paint,
    max_cells: usize,
) -> Result<String, PlotError> {
    let marks = grid::marks(layout, terminal, Some(policy), max_cells)?;
    let side = 2 * layout.cols.saturating_sub(1) + 1;
    let mut out = format!("{:<side$}   policy\n", "map");
    for r in 0..layout.rows {
        let row = &marks[r * layout.cols..(r + 1) * layout.cols];
        let map: Vec<String> = row.iter().map(|m| cell(paint, &m.letter.to_string(), kind_colour(m.kind))).collect();
        let arrows: Vec<String> = row
            .iter()
            .map(|m| {
                let ch = m.symbol.unwrap_or(m.letter);
                cell(paint, &ch.to_string(), kind_colour(m.kind))
            })
            .collect();
        let _ = writeln!(out, "{}   {}", map.join(" "), arrows.join(" "));
    }
    Ok(out)
}

/// The value of each cell, aligned, `#` for walls and the letter of
/// terminal cells; with colour, each value on the value scale's colour
/// (low purple to high yellow) and special cells shaded as in
/// [`policy_map`].
pub fn value_grid(
    layout: &GridLayout,
    values: &[f64],
    terminal: &[bool],
    precision: usize,
    paint: Paint,
    max_cells: usize,
) -> Result<String, PlotError> {
    let marks = grid::marks(layout, terminal, None, max_cells)?;
    grid::check(layout, &[("values", values.len())], max_cells)?;
    let shown = |m: &grid::Mark| match (m.kind, m.state) {
        (Kind::Wall, _) | (_, None) => None,
        (Kind::Goal, _) => None,
        (Kind::Hazard, Some(s)) if terminal[s] => None,
        (_, Some(s)) => Some(values[s]),
    };
    let (lo, hi) = colour::finite_range(marks.iter().filter_map(shown));
    let texts: Vec<String> =
        marks.iter().map(|m| shown(m).map_or_else(|| m.letter.to_string(), |v| format!("{v:.precision$}"))).collect();
    let w = texts.iter().map(|t| t.chars().count()).max().unwrap_or(1);
    let mut out = String::new();
    for r in 0..layout.rows {
        let line: Vec<String> = (r * layout.cols..(r + 1) * layout.cols)
            .map(|i| {
                let padded = format!("{:>w$}", texts[i]);
                let bg = match shown(&marks[i]) {
                    Some(v) => Some(colour::scale(colour::unit(v, lo, hi))),
                    None => kind_colour(marks[i].kind),
                };
                cell(paint, &padded, bg)
            })
            .collect();
        let _ = writeln!(out, "{}", line.join(" "));
    }
    Ok(out)
}

/// The map with the agent's cell shown as `@` (reverse video with colour),
/// for `carrot play`'s frames: `agent` is the agent's state.
pub fn agent_map(
    layout: &GridLayout,
    terminal: &[bool],
    agent: usize,
    paint: Paint,
    max_cells: usize,
) -> Result<String, PlotError> {
    let marks = grid::marks(layout, terminal, None, max_cells)?;
    let mut out = String::new();
    for r in 0..layout.rows {
        let line: Vec<String> = marks[r * layout.cols..(r + 1) * layout.cols]
            .iter()
            .map(|m| {
                if m.state == Some(agent) {
                    if paint.on {
                        "\x1b[7;1m@\x1b[0m".to_string()
                    } else {
                        "@".to_string()
                    }
                } else {
                    cell(paint, &m.letter.to_string(), kind_colour(m.kind))
                }
            })
            .collect();
        let _ = writeln!(out, "{}", line.join(" "));
    }
    Ok(out)
}

/// One step of an episode as a line of a trace:
/// `episode 0 step 3: r2c1 --right--> r2c2  reward -0.04  "text"`, with
/// `(terminated)` or `(truncated)` at the end of the episode. Names past
/// the lists are written as numbers.
pub fn step_line(state_names: &[String], action_names: &[String], e: &carrot_core::Experience<'_>) -> String {
    let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
    step_line_named(|s| name(state_names, s), action_names, e)
}

/// [`step_line`] with the states named by `state_name` (an environment
/// that names its states without a list of them, such as a simulator).
pub fn step_line_named(
    state_name: impl Fn(usize) -> String,
    action_names: &[String],
    e: &carrot_core::Experience<'_>,
) -> String {
    let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
    let mut line = format!(
        "episode {} step {}: {} --{}--> {}  reward {}",
        e.episode,
        e.t,
        state_name(e.state),
        name(action_names, e.action),
        state_name(e.next_state),
        e.reward
    );
    if !e.text.is_empty() {
        let _ = write!(line, "  {:?}", e.text);
    }
    if e.terminated {
        line.push_str("  (terminated)");
    } else if e.truncated {
        line.push_str("  (truncated)");
    }
    line
}

/// What `carrot show` prints: the Q-table with its greedy values marked,
/// then the greedy policy (ties to the first action) beside the map and the
/// value of each cell when `mdp` is a grid whose states are the table's
/// rows, else the policy as one line per state.
pub fn show(q: &QTable, mdp: Option<&carrot_core::Mdp>, precision: usize, paint: Paint) -> String {
    let mut out = qtable(q, precision, paint);
    let actions: Vec<usize> = (0..q.rows()).map(|s| q.greedy_first(s)).collect();
    out.push_str("\nGreedy policy (ties to the first action)\n");
    let grid = mdp.filter(|m| m.num_states() == q.rows()).and_then(|m| m.layout().map(|l| (m, l)));
    if let Some((m, layout)) = grid {
        let view = PolicyView { actions: &actions, action_names: q.action_names() };
        let values: Vec<f64> = (0..q.rows()).map(|s| q.max(s)).collect();
        let drawn = policy_map(layout, m.terminal_states(), view, paint, crate::figure::MAX_GRID_CELLS).and_then(|p| {
            value_grid(layout, &values, m.terminal_states(), precision.min(3), paint, crate::figure::MAX_GRID_CELLS)
                .map(|v| format!("{p}\nValue max_a Q(s, a)\n{v}"))
        });
        if let Ok(text) = drawn {
            out.push_str(&text);
            out.push_str(&carrot_report::tied_maxima(q, mdp, carrot_core::Observe::State));
            return out;
        }
    }
    let terminal = match mdp {
        Some(m) if m.num_states() == q.rows() => m.terminal_states().to_vec(),
        _ => vec![false; q.rows()],
    };
    out.push_str(&carrot_report::policy_list(q.row_names(), &actions, &terminal, q.action_names()));
    out.push_str(&carrot_report::tied_maxima(q, mdp, carrot_core::Observe::State));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_color_turns_auto_off_but_not_always() {
        let set = Some(OsStr::new("1"));
        assert!(!use_colour(ColorChoice::Auto, true, set));
        assert!(use_colour(ColorChoice::Auto, true, Some(OsStr::new(""))));
        assert!(use_colour(ColorChoice::Auto, true, None));
        assert!(!use_colour(ColorChoice::Auto, false, None));
        assert!(use_colour(ColorChoice::Always, false, set));
        assert!(!use_colour(ColorChoice::Never, true, None));
        for n in ColorChoice::names() {
            assert_eq!(ColorChoice::from_name(n).map(ColorChoice::name), Some(n));
        }
    }

    #[test]
    fn colour_wraps_text_in_ansi_codes_only_when_on() {
        assert_eq!(Paint::new(false).strong("x", GREEDY), "x");
        let on = Paint::new(true).on_bg("x", colour::HAZARD);
        assert!(on.starts_with("\x1b[") && on.ends_with("\x1b[0m") && on.contains('x'), "{on:?}");
    }
}
