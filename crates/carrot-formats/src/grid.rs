//! ASCII grid maps: a header of `key: value` lines, then the map.
//!
//! ```text
//! // the robot-navigation example
//! name: robot-nav
//! actions: forward back left right
//! step_reward: -1
//! legend: m=-5 c=2
//! S . . m
//! . # . .
//! c . X G
//! ```
//!
//! # Cells
//!
//! | symbol | cell | reward on entering |
//! |---|---|---|
//! | `S` | a start (the start distribution is uniform over them) | `step_reward` |
//! | `.` | open | `step_reward` |
//! | `#` | wall: not a state; moving into it keeps you in place | — |
//! | `G` | goal: entering it ends the episode | `goal_reward` |
//! | `X` | hazard: entering it ends the episode or restarts it (`hazard:`) | `hazard_reward` |
//! | a letter from `legend:` | open | the legend's reward |
//!
//! Every non-blank character of a map line is a cell, so cells may be
//! written together (`S..G`) or apart (`S . . G`). All rows have as many
//! cells. Because `#` is a wall, comments are lines starting with `//`.
//!
//! # Header keys (each optional, at most once, before the map)
//!
//! | key | value | default |
//! |---|---|---|
//! | `name:` | the rest of the line | the file's stem |
//! | `actions:` | names of the moves up, down, left, right, in that order | `up down left right` |
//! | `step_reward:` | reward for entering an open or start cell | -1 |
//! | `goal_reward:` | reward for entering a goal | 10 |
//! | `hazard_reward:` | reward for entering a hazard | -10 |
//! | `hazard:` | `end` or `reset` (back to the start) | `end` |
//! | `move:` | probability of moving as intended; the rest is split evenly between the two perpendicular directions | 1 |
//! | `slip_each_side:` | probability of moving to *each* perpendicular direction (at most 0.5); the intended move gets the rest | 0 |
//! | `reward_paid:` | `on_entering` or `for_being_in` (Russell & Norvig's R(s)); see below | `on_entering` |
//! | `discount:` | γ in [0, 1] | 0.9 |
//! | `max_steps:` | a time limit | none |
//! | `legend:` | `a=-5 b=2`: letters standing for open cells with that reward | none |
//! | `states:` | names of the non-wall cells in row-major order | `r<row>c<col>` |
//!
//! Movement is [`carrot_core::GridWorld`]'s: walking into a wall or the edge
//! keeps you in place and pays the reward of your own cell.
//!
//! # Slip
//!
//! The textbooks' robot "moves as intended with probability 0.8 and at right
//! angles with probability 0.1 to each side" is `move: 0.8` or, equally,
//! `slip_each_side: 0.1`; give at most one of the two. The bare `slip:` of
//! earlier versions meant the *total* probability of slipping (`slip: 0.1`
//! was 0.9 / 0.05 / 0.05), which reads the other way to anyone who learned
//! it from a textbook. A silent reading would be wrong for half of the
//! files, so `slip:` with a value other than 0 (where both readings agree)
//! is refused, with both readings in the message; old files need one line
//! changed. `slip_each_side:` is exact in binary (`0.1` gives exactly the
//! probabilities 0.8, 0.1, 0.1 that the same numbers written by hand give);
//! `move: 0.8` gives each side `(1 - 0.8) / 2`, within 3e-17 of 0.1.
//!
//! # When rewards are paid
//!
//! `reward_paid: on_entering` (the default) pays a cell's reward to the move
//! that enters it, and `carrot solve` reports `V(s) = max_a Σ P(s'|s,a)
//! [R(s') + γ V(s')]`. `reward_paid: for_being_in` is Russell & Norvig's
//! convention, `U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s')`: the moves and the
//! rewards an agent receives are the same, and values are reported as
//! `U(s) = R(s) + γ V(s)` (see [`carrot_core::RewardTiming`]).
//!
//! # Size
//!
//! A grid may have at most [`MAX_GRID_CELLS`] cells (walls included), a
//! limit that [`GridLimits`] raises; the check is made row by row while the
//! map is read, before anything per state is built. Reading costs memory
//! proportional to the file: the reader keeps nothing per cell but the cell
//! (16 bytes), and the model keeps up to 12 outcomes per state, which its
//! builder stages at 40 bytes each. Measured peaks (`carrot check`, 500 x 500
//! open cells): 124 MB without slip, 241 MB with it, about 460 and 930
//! bytes per cell; so the default cap bounds a grid file at about 240 MB.

use std::collections::HashMap;
use std::fmt::Write as _;

use carrot_core::{Cell, CellKind, Direction, GridWorld, HazardMode, Mdp, RewardTiming};

use crate::error::{quoted, FormatError};

/// Default reward for entering an open or start cell.
pub const DEFAULT_STEP_REWARD: f64 = -1.0;
/// Default reward for entering a goal.
pub const DEFAULT_GOAL_REWARD: f64 = 10.0;
/// Default reward for entering a hazard.
pub const DEFAULT_HAZARD_REWARD: f64 = -10.0;
/// Default discount of a grid file.
pub const DEFAULT_DISCOUNT: f64 = 0.9;

/// Largest number of cells (walls included) a grid file may have unless
/// [`GridLimits::max_cells`] raises it: a 500 x 500 map, which reads in at
/// most about 240 MB (see the [module documentation](self#size)).
pub const MAX_GRID_CELLS: usize = 250_000;

/// Limits on what a grid file may make the reader allocate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridLimits {
    /// Largest number of cells, walls included ([`MAX_GRID_CELLS`]).
    pub max_cells: usize,
}

impl Default for GridLimits {
    fn default() -> Self {
        GridLimits { max_cells: MAX_GRID_CELLS }
    }
}

const KEYS: &str = "name, actions, step_reward, goal_reward, hazard_reward, hazard, move, slip_each_side, \
                    reward_paid, discount, max_steps, legend, states";
const DIRS: [Direction; 4] = [Direction::Up, Direction::Down, Direction::Left, Direction::Right];

/// Parses a grid map into a model; the header's `name:` or the file's stem names it.
pub fn parse_grid(text: &str, file: &str) -> Result<Mdp, FormatError> {
    parse_grid_with(text, file, &GridLimits::default())
}

/// [`parse_grid`] under explicit [`GridLimits`].
pub fn parse_grid_with(text: &str, file: &str, limits: &GridLimits) -> Result<Mdp, FormatError> {
    let (world, name) = read(text, file, limits)?;
    let name = name.unwrap_or_else(|| crate::text::stem(file));
    world.build(&name).map_err(|e| FormatError::model(file, None, e))
}

/// Parses a grid map into its [`GridWorld`] description (the header's `name:` is dropped).
pub fn parse_grid_world(text: &str, file: &str) -> Result<GridWorld, FormatError> {
    read(text, file, &GridLimits::default()).map(|(w, _)| w)
}

struct Header {
    seen: HashMap<String, usize>,
    name: Option<String>,
    actions: Option<Vec<String>>,
    step: f64,
    goal: f64,
    hazard_reward: f64,
    hazard: HazardMode,
    /// The total probability of slipping, and the line that set it.
    slip: Option<(f64, usize)>,
    reward_timing: RewardTiming,
    discount: f64,
    max_steps: Option<u32>,
    legend: HashMap<char, f64>,
    states: Option<(Vec<String>, usize)>,
}

fn header_key(line: &str) -> Option<(&str, usize)> {
    let t = line.trim_start();
    let lead = line.len() - t.len();
    let end = t.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))?;
    if end == 0 || !t[end..].trim_start().starts_with(':') {
        return None;
    }
    let colon = lead + end + (t[end..].len() - t[end..].trim_start().len());
    Some((&t[..end], colon + 1))
}

/// The fields of `line[from..]` with their 1-based character columns in `line`.
fn value_fields(line: &str, from: usize) -> Vec<(&str, usize)> {
    let base = line[..from].chars().count();
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    let rest = &line[from..];
    for (ci, (bi, c)) in rest.char_indices().enumerate() {
        if c.is_whitespace() {
            if let Some((b, col)) = start.take() {
                out.push((&rest[b..bi], base + col + 1));
            }
        } else if start.is_none() {
            start = Some((bi, ci));
        }
    }
    if let Some((b, col)) = start {
        out.push((&rest[b..], base + col + 1));
    }
    out
}

fn read(text: &str, file: &str, limits: &GridLimits) -> Result<(GridWorld, Option<String>), FormatError> {
    let mut h = Header {
        seen: HashMap::new(),
        name: None,
        actions: None,
        step: DEFAULT_STEP_REWARD,
        goal: DEFAULT_GOAL_REWARD,
        hazard_reward: DEFAULT_HAZARD_REWARD,
        hazard: HazardMode::End,
        slip: None,
        reward_timing: RewardTiming::OnEntering,
        discount: DEFAULT_DISCOUNT,
        max_steps: None,
        legend: HashMap::new(),
        states: None,
    };
    // The cells are read straight into the world's own vector, one line at a
    // time: nothing per cell is kept but the cell.
    let mut cells: Vec<Cell> = Vec::new();
    // (line number of the first row, cells per row, rows)
    let mut shape: Option<(usize, usize, usize)> = None;
    for (i, raw) in text.split('\n').enumerate() {
        let ln = i + 1;
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        let t = line.trim_start();
        if t.is_empty() || t.starts_with("//") {
            continue;
        }
        if let Some((key, after)) = header_key(line) {
            let key_col = line[..line.len() - t.len()].chars().count() + 1;
            if shape.is_some() {
                return Err(FormatError::expected(
                    file,
                    ln,
                    key_col,
                    "a map row (header lines come before the map)",
                    &quoted(&format!("{key}:")),
                ));
            }
            header_line(&mut h, file, line, ln, key, key_col, after)?;
            continue;
        }
        let cells_here = || line.chars().enumerate().filter(|(_, c)| !c.is_whitespace()).map(|(i, c)| (c, i + 1));
        let n = cells_here().count();
        let (first_line, cols, rows) = shape.get_or_insert((ln, n, 0));
        if n != *cols {
            let col = if n > *cols {
                cells_here().nth(*cols).map_or(1, |c| c.1)
            } else {
                cells_here().last().map_or(1, |c| c.1 + 1)
            };
            return Err(FormatError::invalid(
                file,
                ln,
                col,
                format!("expected {cols} cells in every row, as in the first (line {first_line}), found {n}"),
            ));
        }
        if cells.len() + n > limits.max_cells {
            return Err(FormatError::invalid(
                file,
                ln,
                1,
                format!(
                    "the map has more than {} cells (the grid reader's limit, MAX_GRID_CELLS; \
                     GridLimits::max_cells raises it)",
                    limits.max_cells
                ),
            ));
        }
        *rows += 1;
        cells.reserve(n);
        for (c, col) in cells_here() {
            let cell = match c {
                'S' => Cell { kind: CellKind::Start, reward: h.step },
                '.' => Cell { kind: CellKind::Open, reward: h.step },
                '#' => Cell { kind: CellKind::Wall, reward: 0.0 },
                'G' => Cell { kind: CellKind::Goal, reward: h.goal },
                'X' => Cell { kind: CellKind::Hazard, reward: h.hazard_reward },
                c => match h.legend.get(&c) {
                    Some(&r) => Cell { kind: CellKind::Open, reward: r },
                    None => {
                        return Err(FormatError::expected(
                            file,
                            ln,
                            col,
                            "a cell (S start, . open, # wall, G goal, X hazard, or a letter of `legend:`)",
                            &format!("{c:?}"),
                        ))
                    }
                },
            };
            cells.push(cell);
        }
    }
    let Some((first_line, cols, rows)) = shape else {
        let ln = text.split('\n').count();
        return Err(FormatError::expected(file, ln, 1, "a map (rows of S . # G X cells)", "the end of the file"));
    };
    if !cells.iter().any(|c| c.kind == CellKind::Start) {
        return Err(FormatError::expected(file, first_line, 1, "a start cell `S` in the map", "none"));
    }
    let states_count = cells.iter().filter(|c| c.kind != CellKind::Wall).count();
    if let Some((names, ln)) = &h.states {
        if names.len() != states_count {
            return Err(FormatError::invalid(
                file,
                *ln,
                1,
                format!("expected {states_count} state names (one per cell that is not a wall), found {}", names.len()),
            ));
        }
    }
    let actions = match &h.actions {
        Some(n) => n.iter().cloned().zip(DIRS).collect(),
        None => GridWorld::compass_actions(),
    };
    let world = GridWorld {
        rows,
        cols,
        cells,
        slip: h.slip.map_or(0.0, |(p, _)| p),
        hazard: h.hazard,
        discount: h.discount,
        actions,
        state_names: h.states.map(|(n, _)| n),
        max_steps: h.max_steps,
        reward_timing: h.reward_timing,
    };
    Ok((world, h.name))
}

/// Both readings of a bare `slip: p`, for the message that refuses it.
fn slip_readings(p: f64) -> String {
    let total = format!(
        "as the total probability of slipping: intended {}, each side {}",
        fmt_prob(1.0 - p),
        fmt_prob(p / 2.0)
    );
    let each = if p <= 0.5 {
        format!("as the probability of each side: intended {}, each side {}", fmt_prob(1.0 - 2.0 * p), fmt_prob(p))
    } else {
        "as the probability of each side it is more than 0.5, which cannot be".to_string()
    };
    format!(
        "`slip: {p}` is ambiguous: read {total} (`move: {}`); read {each} (`slip_each_side: {p}`). \
         Write `move:` (the intended-move probability) or `slip_each_side:` instead",
        fmt_prob(1.0 - p)
    )
}

/// A probability rounded to 12 significant digits, for messages (0.8, not 0.8000000000000000444).
fn fmt_prob(p: f64) -> String {
    let r: f64 = format!("{p:.12}").parse().unwrap_or(p);
    format!("{r}")
}

fn header_line(
    h: &mut Header,
    file: &str,
    line: &str,
    ln: usize,
    key: &str,
    key_col: usize,
    after: usize,
) -> Result<(), FormatError> {
    if let Some(prev) = h.seen.insert(key.to_string(), ln) {
        return Err(FormatError::invalid(file, ln, key_col, format!("`{key}:` is given twice (first on line {prev})")));
    }
    let vals = value_fields(line, after);
    let end_col = line.chars().count() + 1;
    let one = |what: &str| -> Result<(&str, usize), FormatError> {
        match vals.as_slice() {
            [] => Err(FormatError::expected(file, ln, end_col, what, "the end of the line")),
            [v] => Ok(*v),
            [_, (extra, col), ..] => Err(FormatError::expected(file, ln, *col, "the end of the line", &quoted(extra))),
        }
    };
    let number = |what: &str| -> Result<f64, FormatError> {
        let (v, col) = one(what)?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(FormatError::expected(file, ln, col, what, &quoted(v))),
        }
    };
    match key {
        "name" => {
            let v = line[after..].trim();
            if v.is_empty() {
                return Err(FormatError::expected(file, ln, end_col, "a model name", "the end of the line"));
            }
            h.name = Some(v.to_string());
        }
        "actions" => {
            if vals.len() != 4 {
                let col = vals.get(4).map_or(end_col, |v| v.1);
                return Err(FormatError::expected(
                    file,
                    ln,
                    col,
                    "4 action names (for up, down, left, right)",
                    &format!("{}", vals.len()),
                ));
            }
            h.actions = Some(vals.iter().map(|(v, _)| v.to_string()).collect());
        }
        "step_reward" => h.step = number("a finite reward")?,
        "goal_reward" => h.goal = number("a finite reward")?,
        "hazard_reward" => h.hazard_reward = number("a finite reward")?,
        "hazard" => {
            let (v, col) = one("`end` or `reset`")?;
            h.hazard = match v {
                "end" => HazardMode::End,
                "reset" => HazardMode::Reset,
                _ => return Err(FormatError::expected(file, ln, col, "`end` or `reset`", &quoted(v))),
            };
        }
        "slip" | "move" | "slip_each_side" => {
            let (what, hi) = match key {
                "slip_each_side" => ("a probability in [0, 0.5] for each side", 0.5),
                "move" => ("an intended-move probability in [0, 1]", 1.0),
                _ => ("0 (`slip:` is refused otherwise; write `move:` or `slip_each_side:`)", 0.0),
            };
            let x = number(what)?;
            let col = vals[0].1;
            if key == "slip" && (0.0..=1.0).contains(&x) && x != 0.0 {
                return Err(FormatError::invalid(file, ln, col, slip_readings(x)));
            }
            if !(0.0..=hi).contains(&x) {
                return Err(FormatError::expected(file, ln, col, what, &quoted(vals[0].0)));
            }
            if let Some((_, prev)) = h.slip {
                return Err(FormatError::invalid(
                    file,
                    ln,
                    key_col,
                    format!("the slip is already given on line {prev}; give one of `move:` and `slip_each_side:`"),
                ));
            }
            let total = match key {
                "move" => 1.0 - x,
                "slip_each_side" => 2.0 * x,
                _ => 0.0,
            };
            h.slip = Some((total, ln));
        }
        "reward_paid" => {
            let want = "`on_entering` or `for_being_in`";
            let (v, col) = one(want)?;
            h.reward_timing =
                RewardTiming::from_name(v).ok_or_else(|| FormatError::expected(file, ln, col, want, &quoted(v)))?;
        }
        "discount" => {
            let x = number("a discount in [0, 1]")?;
            if !(0.0..=1.0).contains(&x) {
                return Err(FormatError::expected(file, ln, vals[0].1, "a discount in [0, 1]", &quoted(vals[0].0)));
            }
            h.discount = x;
        }
        "max_steps" => {
            let (v, col) = one("a positive number of steps")?;
            match v.parse::<u32>() {
                Ok(n) if n > 0 => h.max_steps = Some(n),
                _ => return Err(FormatError::expected(file, ln, col, "a positive number of steps", &quoted(v))),
            }
        }
        "legend" => {
            if vals.is_empty() {
                return Err(FormatError::expected(
                    file,
                    ln,
                    end_col,
                    "legend entries like `a=-5`",
                    "the end of the line",
                ));
            }
            for (v, col) in &vals {
                let mut chars = v.chars();
                let letter = chars.next().unwrap_or(' ');
                let rest = chars.as_str();
                let ok_letter = letter.is_alphabetic() && !matches!(letter, 'S' | 'G' | 'X');
                let Some(num) = rest.strip_prefix('=').filter(|_| ok_letter) else {
                    return Err(FormatError::expected(
                        file,
                        ln,
                        *col,
                        "a legend entry `letter=reward` (a letter other than S, G, X)",
                        &quoted(v),
                    ));
                };
                match num.parse::<f64>() {
                    Ok(r) if r.is_finite() => {
                        if h.legend.insert(letter, r).is_some() {
                            return Err(FormatError::invalid(
                                file,
                                ln,
                                *col,
                                format!("legend letter {letter:?} is defined twice"),
                            ));
                        }
                    }
                    _ => {
                        return Err(FormatError::expected(file, ln, col + 2, "a finite reward", &quoted(num)));
                    }
                }
            }
        }
        "states" => {
            if vals.is_empty() {
                return Err(FormatError::expected(file, ln, end_col, "state names", "the end of the line"));
            }
            h.states = Some((vals.iter().map(|(v, _)| v.to_string()).collect(), ln));
        }
        other => {
            return Err(FormatError::expected(
                file,
                ln,
                key_col,
                &format!("a header key ({KEYS}) or a map row"),
                &quoted(&format!("{other}:")),
            ))
        }
    }
    Ok(())
}

/// Writes a grid world as a map file. Fails, saying why, when the world
/// cannot be written: actions other than the four moves in the order up,
/// down, left, right; start cells whose reward differs from the first
/// start's (which becomes `step_reward`); goals or hazards of differing
/// rewards; more distinct open-cell rewards than there are legend letters;
/// names with spaces. Walls' rewards are not written (walls are not states).
pub fn write_grid(world: &GridWorld) -> Result<String, FormatError> {
    let fail = |m: String| FormatError::unsupported("grid map", m);
    if world.rows.checked_mul(world.cols) != Some(world.cells.len()) || world.cells.is_empty() {
        return Err(fail(format!(
            "a {}x{} grid needs {} cells, found {}",
            world.rows,
            world.cols,
            world.rows.saturating_mul(world.cols),
            world.cells.len()
        )));
    }
    if world.actions.len() != 4 || world.actions.iter().zip(DIRS).any(|((_, d), want)| *d != want) {
        return Err(fail("a grid map's actions are the four moves up, down, left, right, in that order".into()));
    }
    let first = |k: CellKind| world.cells.iter().find(|c| c.kind == k).map(|c| c.reward);
    let step = first(CellKind::Start).ok_or_else(|| fail("the grid has no start cell".into()))?;
    let goal = first(CellKind::Goal).unwrap_or(DEFAULT_GOAL_REWARD);
    let hazard = first(CellKind::Hazard).unwrap_or(DEFAULT_HAZARD_REWARD);
    let mut legend: Vec<(char, f64)> = Vec::new();
    let letters: Vec<char> = ('a'..='z').chain(('A'..='Z').filter(|c| !matches!(c, 'S' | 'G' | 'X'))).collect();
    let mut map = String::new();
    for r in 0..world.rows {
        for c in 0..world.cols {
            let cell = world.cells[r * world.cols + c];
            let sym = match cell.kind {
                CellKind::Wall => '#',
                CellKind::Start | CellKind::Goal | CellKind::Hazard => {
                    let want = match cell.kind {
                        CellKind::Start => step,
                        CellKind::Goal => goal,
                        _ => hazard,
                    };
                    if cell.reward.to_bits() != want.to_bits() {
                        return Err(fail(format!(
                            "cell ({r}, {c}) pays {} but the other {:?} cells pay {want}; a map gives all of them one reward",
                            cell.reward, cell.kind
                        )));
                    }
                    cell.kind.symbol()
                }
                CellKind::Open if cell.reward.to_bits() == step.to_bits() => '.',
                CellKind::Open => match legend.iter().find(|(_, x)| x.to_bits() == cell.reward.to_bits()) {
                    Some(&(l, _)) => l,
                    None => {
                        let l = *letters
                            .get(legend.len())
                            .ok_or_else(|| fail("too many distinct cell rewards for the legend".into()))?;
                        legend.push((l, cell.reward));
                        l
                    }
                },
            };
            if c > 0 {
                map.push(' ');
            }
            map.push(sym);
        }
        map.push('\n');
    }
    let mut o = String::new();
    let names: Vec<&str> = world.actions.iter().map(|(n, _)| n.as_str()).collect();
    if names != ["up", "down", "left", "right"] {
        for n in &names {
            if n.is_empty() || n.chars().any(char::is_whitespace) {
                return Err(fail(format!("action name {} cannot be written in a map header", quoted(n))));
            }
        }
        let _ = writeln!(o, "actions: {}", names.join(" "));
    }
    if let Some(names) = &world.state_names {
        for n in names {
            if n.is_empty() || n.chars().any(char::is_whitespace) {
                return Err(fail(format!("state name {} cannot be written in a map header", quoted(n))));
            }
        }
        let _ = writeln!(o, "states: {}", names.join(" "));
    }
    let _ = writeln!(o, "step_reward: {step}");
    let _ = writeln!(o, "goal_reward: {goal}");
    let _ = writeln!(o, "hazard_reward: {hazard}");
    let _ = writeln!(o, "hazard: {}", if world.hazard == HazardMode::Reset { "reset" } else { "end" });
    let _ = writeln!(o, "slip_each_side: {}", world.slip / 2.0);
    if world.reward_timing != RewardTiming::OnEntering {
        let _ = writeln!(o, "reward_paid: {}", world.reward_timing.name());
    }
    let _ = writeln!(o, "discount: {}", world.discount);
    if let Some(n) = world.max_steps {
        let _ = writeln!(o, "max_steps: {n}");
    }
    if !legend.is_empty() {
        let parts: Vec<String> = legend.iter().map(|(l, r)| format!("{l}={r}")).collect();
        let _ = writeln!(o, "legend: {}", parts.join(" "));
    }
    o.push_str(&map);
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The refresher's delivery grid: s5 a hazard that sends you back, s9 the goal.
    const DELIVERY: &str = "\
// delivery grid
name: delivery
actions: a1 a2 a3 a4
states: s1 s2 s3 s4 s5 s6 s7 s8 s9
hazard: reset
S . .
. X .
. . G
";

    fn err(text: &str) -> String {
        parse_grid(text, "m.grid").unwrap_err().to_string()
    }

    #[test]
    fn parses_the_delivery_grid() {
        let m = parse_grid(DELIVERY, "d.grid").unwrap();
        assert_eq!((m.name(), m.num_states(), m.num_actions(), m.discount()), ("delivery", 9, 4, 0.9));
        assert_eq!(m.action_names(), ["a1", "a2", "a3", "a4"]);
        assert_eq!(m.state_names()[8], "s9");
        // s1 right -> s2, -1; s2 down -> hazard s5 -> back to s1 with -10
        let o: Vec<_> = m.outcomes(0, 3).map(|o| (o.next, o.reward)).collect();
        assert_eq!(o, vec![(1, -1.0)]);
        let o: Vec<_> = m.outcomes(1, 1).map(|o| (o.next, o.reward)).collect();
        assert_eq!(o, vec![(0, -10.0)]);
        // s1 up: the edge keeps you in place, still -1
        let o: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.reward)).collect();
        assert_eq!(o, vec![(0, -1.0)]);
        assert!(m.is_terminal(8));
        assert!(m.layout().is_some());
    }

    #[test]
    fn cells_together_or_apart_legend_and_slip() {
        let a = parse_grid_world("legend: m=-5\nslip_each_side: 0.1\nS#m\n..G\n", "m").unwrap();
        let b = parse_grid_world("legend: m=-5\nslip_each_side: 0.1\nS # m\n. . G\n", "m").unwrap();
        assert_eq!(a, b);
        assert_eq!((a.rows, a.cols, a.slip), (2, 3, 0.2));
        assert_eq!(a.cells[2], Cell { kind: CellKind::Open, reward: -5.0 });
        let m = parse_grid("slip_each_side: 0.1\nS.G\n", "m").unwrap();
        let o: Vec<_> = m.outcomes(0, 3).map(|o| (o.next, o.prob)).collect();
        assert_eq!(o, vec![(1, 0.8), (0, 0.1), (0, 0.1)]);
    }

    #[test]
    fn round_trips() {
        for text in [DELIVERY, "legend: m=-5 c=2\nmax_steps: 50\ndiscount: 1\nS.m#\nc.XG\n"] {
            let w = parse_grid_world(text, "m").unwrap();
            let out = write_grid(&w).unwrap();
            assert_eq!(parse_grid_world(&out, "m").unwrap(), w, "{out}");
        }
        let out = write_grid(&parse_grid_world("legend: m=-5\nS.m#\n..XG\n", "m").unwrap()).unwrap();
        assert_eq!(out, "step_reward: -1\ngoal_reward: 10\nhazard_reward: -10\nhazard: end\nslip_each_side: 0\ndiscount: 0.9\nlegend: a=-5\nS . a #\n. . X G\n");
        for text in ["slip_each_side: 0.1\nreward_paid: for_being_in\nS.G\n", "move: 0.7\nS.G\n"] {
            let w = parse_grid_world(text, "m").unwrap();
            let out = write_grid(&w).unwrap();
            assert_eq!(parse_grid_world(&out, "m").unwrap(), w, "{out}");
        }
    }

    #[test]
    fn textbook_slip_keys_give_point_eight_and_point_one_to_each_side() {
        for key in ["move: 0.8", "slip_each_side: 0.1"] {
            let m = parse_grid(&format!("{key}\nS.G\n"), "m").unwrap();
            let o: Vec<_> = m.outcomes(0, 3).map(|o| (o.next, o.prob)).collect();
            assert_eq!(o.len(), 3, "{key}");
            for ((next, p), (want_next, want_p)) in o.into_iter().zip([(1, 0.8), (0, 0.1), (0, 0.1)]) {
                assert_eq!(next, want_next, "{key}");
                assert!((p - want_p).abs() < 1e-16, "{key}: {p} vs {want_p}");
            }
        }
        // slip_each_side is exact
        let m = parse_grid("slip_each_side: 0.1\nS.G\n", "m").unwrap();
        let o: Vec<_> = m.outcomes(0, 3).map(|o| o.prob).collect();
        assert_eq!(o, [0.8, 0.1, 0.1]);
    }

    #[test]
    fn ambiguous_slip_is_refused_with_both_readings() {
        let e = err("slip: 0.1\nS.G\n");
        assert_eq!(
            e,
            "m.grid:1:7: `slip: 0.1` is ambiguous: read as the total probability of slipping: intended 0.9, \
             each side 0.05 (`move: 0.9`); read as the probability of each side: intended 0.8, each side 0.1 \
             (`slip_each_side: 0.1`). Write `move:` (the intended-move probability) or `slip_each_side:` instead"
        );
        assert!(err("slip: 0.8\nS.G\n").contains("more than 0.5, which cannot be"));
        // 0 reads the same either way, so files written with `slip: 0` still load
        assert_eq!(parse_grid_world("slip: 0\nS.G\n", "m").unwrap().slip, 0.0);
    }

    #[test]
    fn reward_paid_declares_the_convention() {
        let m = parse_grid("reward_paid: for_being_in\nS.G\n", "m").unwrap();
        assert_eq!(m.reward_timing(), RewardTiming::ForBeingIn);
        assert_eq!(parse_grid("S.G\n", "m").unwrap().reward_timing(), RewardTiming::OnEntering);
    }

    #[test]
    fn grids_past_the_cell_limit_are_refused_while_reading() {
        let limits = GridLimits { max_cells: 6 };
        assert!(parse_grid_with("S.G\n...\n", "m.grid", &limits).is_ok());
        let e = parse_grid_with("S.G\n...\n...\n", "m.grid", &limits).unwrap_err().to_string();
        assert_eq!(
            e,
            "m.grid:3:1: the map has more than 6 cells (the grid reader's limit, MAX_GRID_CELLS; \
             GridLimits::max_cells raises it)"
        );
    }

    #[test]
    fn errors_say_what_and_where() {
        let cases: &[(&str, &str)] = &[
            ("S.q\n", "m.grid:1:3: expected a cell (S start, . open, # wall, G goal, X hazard, or a letter of `legend:`), found 'q'"),
            ("S..\n..\n", "m.grid:2:3: expected 3 cells in every row, as in the first (line 1), found 2"),
            ("S.\n. . G\n", "m.grid:2:5: expected 2 cells in every row, as in the first (line 1), found 3"),
            ("...\n.G.\n", "m.grid:1:1: expected a start cell `S` in the map, found none"),
            ("// nothing\n", "m.grid:2:1: expected a map (rows of S . # G X cells), found the end of the file"),
            ("slip: 2\nS.G\n", "m.grid:1:7: expected 0 (`slip:` is refused otherwise; write `move:` or `slip_each_side:`), found \"2\""),
            ("move: x\nS.G\n", "m.grid:1:7: expected an intended-move probability in [0, 1], found \"x\""),
            ("move: 1.5\nS.G\n", "m.grid:1:7: expected an intended-move probability in [0, 1], found \"1.5\""),
            ("slip_each_side: 0.6\nS.G\n", "m.grid:1:17: expected a probability in [0, 0.5] for each side, found \"0.6\""),
            ("move: 0.8\nslip_each_side: 0.1\nS.G\n", "m.grid:2:1: the slip is already given on line 1; give one of `move:` and `slip_each_side:`"),
            ("reward_paid: later\nS.G\n", "m.grid:1:14: expected `on_entering` or `for_being_in`, found \"later\""),
            ("discount: 0.9 1\nS.G\n", "m.grid:1:15: expected the end of the line, found \"1\""),
            ("hazard: maybe\nS.G\n", "m.grid:1:9: expected `end` or `reset`, found \"maybe\""),
            ("step_reward:\nS.G\n", "m.grid:1:13: expected a finite reward, found the end of the line"),
            ("goal_reward: nan\nS.G\n", "m.grid:1:14: expected a finite reward, found \"nan\""),
            ("max_steps: -1\nS.G\n", "m.grid:1:12: expected a positive number of steps, found \"-1\""),
            ("actions: f b l\nS.G\n", "m.grid:1:15: expected 4 action names (for up, down, left, right), found 3"),
            ("legend: S=1\nS.G\n", "m.grid:1:9: expected a legend entry `letter=reward` (a letter other than S, G, X), found \"S=1\""),
            ("legend: a=x\nS.G\n", "m.grid:1:11: expected a finite reward, found \"x\""),
            ("legend: a=1 a=2\nS.G\n", "m.grid:1:13: legend letter 'a' is defined twice"),
            ("move: 1\nmove: 0.9\nS.G\n", "m.grid:2:1: `move:` is given twice (first on line 1)"),
            ("colour: red\nS.G\n", "m.grid:1:1: expected a header key (name, actions, step_reward, goal_reward, hazard_reward, hazard, move, slip_each_side, reward_paid, discount, max_steps, legend, states) or a map row, found \"colour:\""),
            ("S.G\nmove: 0.9\n", "m.grid:2:1: expected a map row (header lines come before the map), found \"move:\""),
            ("states: a b\nS.G\n", "m.grid:1:1: expected 3 state names (one per cell that is not a wall), found 2"),
            ("states: a a b\nS.G\n", "m.grid: state name \"a\" is used twice"),
        ];
        for (text, want) in cases {
            assert_eq!(&err(text), want, "for {text:?}");
        }
    }
}
