//! The course format: an environment as rows of numbers, as the course
//! project defines it ("Define S x A x S x P with probabilities and output
//! string", "Define S x [-10, 10]").
//!
//! ```text
//! # Agent_with_Personality
//! states: happy sad mad bored
//! actions: smile hit tell-joke tickle
//! percepts: smile cry glare snore
//! 0 0 0 0 0.8 It makes me happy when you smile
//! 0 0 2 2 0.2 Argh! Quit smiling at me!!!
//! 0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me
//! 0 1 2 2 0.6 HEY!!! Quit hitting me
//! 0 1 1 1 0.3 Boo hoo, dont be hitting me
//! 0 10
//! 1 -10
//! 2 -5
//! 3 0
//! ```
//!
//! # Rows
//!
//! * A **transition row** is `state action next-state percept probability
//!   output...`: five fields, then the output string, which is the rest of
//!   the line with the whitespace around it trimmed. It may be empty, and its
//!   inner text is kept byte for byte. The percept may be `-` in every row of
//!   a file, for models without percepts.
//! * A **reward row** is `state reward`: the reward received on *entering* the
//!   state. The course asks for rewards in [-10, 10]; any finite number is
//!   accepted. A state without a reward row pays 0.
//!
//! States, actions and percepts are 0-based integer indices, as in the
//! course text. Once declared (below), they may also be written by name: a
//! field made only of digits is always an index, anything else is a name.
//!
//! The rows may come in one file, or in two ([`parse_course_files`]): one of
//! transition rows and one of reward rows.
//!
//! # Declarations and comments
//!
//! Optional lines of the form `key: value`, anywhere in a file, each at most
//! once:
//!
//! | key | value | default |
//! |---|---|---|
//! | `states:` | one name per state, in index order | `0 1 2 ...`, as many as the largest index + 1 |
//! | `actions:` | one name per action | likewise |
//! | `percepts:` | one name per percept | likewise |
//! | `terminal:` | states (indices or names) in which no action is taken | none |
//! | `reset:` | reset states (indices or names); see below | none |
//! | `start:` | `s` (certain), `s t u` (uniform) or `s=0.5 t=0.5` | `0` |
//! | `discount:` | γ in [0, 1] | [`DEFAULT_DISCOUNT`] (0.9) |
//! | `max_steps:` | a time limit, a positive integer | none |
//! | `reward_paid:` | `on_entering`, or `for_being_in` (Russell & Norvig's R(s): values are reported as U(s) = R(s) + γ V(s), see [`carrot_core::RewardTiming`]) | `on_entering` |
//! | `name:` | the rest of the line | the file's stem |
//!
//! ## Reset states
//!
//! `reset:` is an extension of the course text's format, and optional: a
//! file without it means what the course text says. Entering a state listed
//! in `reset:` pays its reward row and sends the agent back to the start
//! distribution at once; the episode goes on (the hazard s5 of the delivery
//! grid). Rows say that a move *enters* the reset state, and the model sends
//! the agent on to the start states (see [`carrot_core::mdp`]):
//!
//! ```text
//! # s2 (state 1), down: enters s5 (state 4), which pays -10; the robot is
//! # then back at the start, s1 (state 0)
//! reset: 4
//! 1 1 4 - 1
//! 4 -10
//! ```
//!
//! A reset state cannot be terminal. [`write_course`] writes `reset:` for
//! models that have reset states, and the rows into them as they were given.
//!
//! ## Comments
//!
//! A line whose first non-blank character is `#` is a comment. Only whole
//! lines are comments: output strings may contain `#` (`I'm #1!`).
//!
//! # Validation
//!
//! The rows of each (state, action) must sum to 1 within 1e-9 (the error gives
//! the sum and the lines of the rows); every (state, action) must have rows
//! unless its state is declared terminal, and a terminal state has none (the
//! error lists every missing pair); numbers must be finite; indices must be in
//! range of the declarations; a state has at most one reward row.
//!
//! # Limits
//!
//! A file may be at most [`crate::limits::MAX_COURSE_BYTES`] long (256 MiB,
//! raised by `CARROT_MAX_COURSE_BYTES`, never past
//! [`crate::limits::COURSE_BYTES_CEILING`]). The reader sizes its staging
//! once, from the file's line count: 28 bytes per transition row (32 with
//! percepts), the names and output texts interned, so a file that repeats a
//! few output texts holds each once. When the rows come in pair order the
//! staged columns become the model's arrays without a copy.

use std::collections::HashMap;
use std::fmt::Write as _;

use carrot_core::{Mdp, MdpBuilder, OutcomeColumns, RewardTiming, MAX_STATES};

use crate::error::{quoted, ErrorKind, FormatError};
use crate::limits::ReadOptions;
use crate::limits::{Limits, COURSE_BYTES_CEILING, MAX_COURSE_BYTES};
use crate::text::stem;

/// The discount of a course file that declares none.
pub const DEFAULT_DISCOUNT: f64 = 0.9;

/// The most percepts a file may use without declaring them.
const MAX_UNDECLARED_PERCEPTS: usize = 1 << 20;

/// The most missing pairs named in an error message.
pub(crate) const MAX_LISTED_PAIRS: usize = 200;

/// Parses one file holding declarations, transition rows and reward rows.
/// `name` is the file name used in error messages; its stem names the model
/// unless the file declares `name:`.
pub fn parse_course(text: &str, name: &str) -> Result<Mdp, FormatError> {
    parse_course_with(text, name, &ReadOptions::default())
}

/// The name errors give to the states of `--terminal`, read as a declaration.
pub const TERMINAL_OPTION: &str = "--terminal";

/// [`parse_course`], with the caps of `opts` (a text longer than
/// [`MAX_COURSE_BYTES`] is refused) and its `terminal` states (names or
/// indices, from `--terminal`) read as a `terminal:` declaration of their
/// own: a file that declares `terminal:` too is an error (the declaration is
/// given twice).
pub fn parse_course_with(text: &str, name: &str, opts: &ReadOptions) -> Result<Mdp, FormatError> {
    let terminal = terminal_text(&opts.terminal);
    let mut st = Staging::new(&opts.limits);
    st.read(0, name, text, Allow::Both)?;
    if let Some(t) = &terminal {
        st.read(1, TERMINAL_OPTION, t, Allow::Both)?;
    }
    st.finish()
}

/// Parses a model given as two files: transition rows (and declarations) in
/// the first, reward rows (and declarations) in the second. A declaration may
/// appear in either file, but only once.
pub fn parse_course_files(
    transitions_text: &str,
    transitions_name: &str,
    rewards_text: &str,
    rewards_name: &str,
) -> Result<Mdp, FormatError> {
    parse_course_files_with(transitions_text, transitions_name, rewards_text, rewards_name, &ReadOptions::default())
}

/// [`parse_course_files`], with the caps and `terminal` states of `opts`, as in [`parse_course_with`].
pub fn parse_course_files_with(
    transitions_text: &str,
    transitions_name: &str,
    rewards_text: &str,
    rewards_name: &str,
    opts: &ReadOptions,
) -> Result<Mdp, FormatError> {
    let terminal = terminal_text(&opts.terminal);
    let mut st = Staging::new(&opts.limits);
    st.read(0, transitions_name, transitions_text, Allow::Transitions)?;
    st.read(1, rewards_name, rewards_text, Allow::Rewards)?;
    if let Some(t) = &terminal {
        st.read(2, TERMINAL_OPTION, t, Allow::Both)?;
    }
    st.finish()
}

#[derive(Clone, Copy, PartialEq)]
enum Allow {
    Both,
    Transitions,
    Rewards,
}

/// Where something was written: file index, line, column.
#[derive(Clone, Copy, Debug)]
struct Loc {
    file: usize,
    line: usize,
    col: usize,
}

/// A state, action or percept as staged, in a `u32`: an index (below
/// [`MAX_STATES`], which is below `2^31`), or, with [`NAME_BIT`] set, the
/// number of a name in [`Staging::symbols`] (names may be declared after
/// they are used, so they are resolved at the end).
type RefId = u32;

/// The bit of a [`RefId`] that makes it a name.
const NAME_BIT: u32 = 1 << 31;

/// A name not declared for the kind looked up.
const UNDECLARED: u32 = u32::MAX;

/// A reference in a declaration (`terminal:`, `reset:`, `start:`), as written.
#[derive(Clone, Copy, Debug)]
struct Ref<'a> {
    id: RefId,
    text: &'a str,
    loc: Loc,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    State,
    Action,
    Percept,
}

impl Kind {
    fn word(self) -> &'static str {
        match self {
            Kind::State => "state",
            Kind::Action => "action",
            Kind::Percept => "percept",
        }
    }
    fn key(self) -> &'static str {
        match self {
            Kind::State => "states",
            Kind::Action => "actions",
            Kind::Percept => "percepts",
        }
    }
}

/// The transition rows, one column per field: 28 bytes a row (32 with
/// percepts), no allocation of its own. Where a field was written (its
/// column, its text) is found again from the line when an error needs it.
#[derive(Default)]
struct Rows {
    state: Vec<RefId>,
    action: Vec<RefId>,
    next: Vec<RefId>,
    /// Empty when the rows give `-` for the percept.
    percept: Vec<RefId>,
    prob: Vec<f64>,
    /// The output text, an index into [`Staging::texts`].
    text: Vec<u32>,
    line: Vec<u32>,
}

/// The kinds of the references of a transition row, in field order.
const ROW_KINDS: [Kind; 4] = [Kind::State, Kind::Action, Kind::State, Kind::Percept];

impl Rows {
    /// The columns of references, in field order ([`ROW_KINDS`]).
    fn refs(&self) -> [&Vec<RefId>; 4] {
        [&self.state, &self.action, &self.next, &self.percept]
    }
    fn refs_mut(&mut self) -> [&mut Vec<RefId>; 4] {
        [&mut self.state, &mut self.action, &mut self.next, &mut self.percept]
    }
    fn len(&self) -> usize {
        self.state.len()
    }
    fn reserve(&mut self, n: usize) {
        self.state.reserve(n);
        self.action.reserve(n);
        self.next.reserve(n);
        self.prob.reserve(n);
        self.text.reserve(n);
        self.line.reserve(n);
    }
}

/// The fields of a transition row (`state action next-state percept probability`).
const ROW_FIELDS: usize = 5;

struct RewardRow {
    state: RefId,
    reward: f64,
    file: u32,
    line: u32,
}

struct Decl<T> {
    value: T,
    loc: Loc,
}

/// Start states as written, each with its probability if one was given.
type StartList<'a> = Vec<(Ref<'a>, Option<f64>)>;

/// Strings staged once each, numbered in the order first seen.
struct Interned<'a> {
    list: Vec<&'a str>,
    index: HashMap<&'a str, u32>,
}

impl<'a> Interned<'a> {
    fn new(first: &[&'a str]) -> Interned<'a> {
        let mut t = Interned { list: Vec::new(), index: HashMap::new() };
        for s in first {
            t.id(s);
        }
        t
    }
    fn id(&mut self, s: &'a str) -> u32 {
        if let Some(&i) = self.index.get(s) {
            return i;
        }
        let i = self.list.len() as u32;
        self.list.push(s);
        self.index.insert(s, i);
        i
    }
}

struct Staging<'a> {
    /// [`MAX_COURSE_BYTES`] in force.
    max_bytes: usize,
    names: [Option<Decl<Vec<String>>>; 3],
    terminal: Option<Decl<Vec<Ref<'a>>>>,
    reset: Option<Decl<Vec<Ref<'a>>>>,
    start: Option<Decl<StartList<'a>>>,
    discount: Option<Decl<f64>>,
    max_steps: Option<Decl<u32>>,
    reward_paid: Option<Decl<RewardTiming>>,
    model_name: Option<Decl<String>>,
    rows: Rows,
    rewards: Vec<RewardRow>,
    /// The names of the files read so far, their texts, and the first row of each.
    files: Vec<&'a str>,
    sources: Vec<&'a str>,
    first_row: Vec<usize>,
    /// The names written in rows and declarations.
    symbols: Interned<'a>,
    /// The output texts, `""` first; the last one seen, to skip the lookup
    /// for rows that repeat it.
    texts: Interned<'a>,
    last_text: (&'a str, u32),
    /// The largest index written, per kind.
    max_index: [Option<u32>; 3],
    /// Whether rows give percepts (`Some(true)`), `-` (`Some(false)`), or no row yet.
    with_percepts: Option<bool>,
}

/// One whitespace-separated field of a line.
#[derive(Clone, Copy, Default)]
struct Field<'a> {
    text: &'a str,
    col: usize,
    end: usize,
}

fn fields(line: &str) -> Vec<Field<'_>> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    for (col, (i, c)) in line.char_indices().enumerate() {
        if c.is_whitespace() {
            if let Some((b, sc)) = start.take() {
                out.push(Field { text: &line[b..i], col: sc + 1, end: i });
            }
        } else if start.is_none() {
            start = Some((i, col));
        }
    }
    if let Some((b, sc)) = start {
        out.push(Field { text: &line[b..], col: sc + 1, end: line.len() });
    }
    out
}

/// The first fields of a row, split without allocating: the byte scanner
/// behind [`fields`] for the common line, whose fields are ASCII.
struct RowFields<'a> {
    fields: [Field<'a>; ROW_FIELDS],
    /// How many: 2 is a whole line of 2 fields, [`ROW_FIELDS`] is at least as many.
    count: usize,
}

/// [`fields`], up to the fifth, for a line whose first fields are ASCII
/// (`None` for any other: [`fields`] splits it as Unicode says). Columns
/// are then byte offsets.
fn row_fields(line: &str) -> Option<RowFields<'_>> {
    // `char::is_whitespace` on ASCII: tab, line feed, vertical tab, form feed, carriage return, space.
    let space = |b: u8| b == b' ' || (b'\t'..=b'\r').contains(&b);
    let b = line.as_bytes();
    let mut out = RowFields { fields: [Field::default(); ROW_FIELDS], count: 0 };
    let mut i = 0;
    loop {
        while i < b.len() && space(b[i]) {
            i += 1;
        }
        if i == b.len() || out.count == ROW_FIELDS {
            return Some(out);
        }
        let start = i;
        while i < b.len() && !space(b[i]) {
            if !b[i].is_ascii() {
                return None;
            }
            i += 1;
        }
        out.fields[out.count] = Field { text: &line[start..i], col: start + 1, end: i };
        out.count += 1;
    }
}

/// The declaration key of a line (`states` in `states: a b`), and the byte
/// offset just after its colon.
fn declaration_key(line: &str) -> Option<(&str, usize)> {
    let t = line.trim_start();
    let lead = line.len() - t.len();
    let first = t.chars().next()?;
    if !(first.is_ascii_alphabetic() || first == '_') {
        return None;
    }
    let end = t.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))?;
    let key = &t[..end];
    let rest = &t[end..];
    let after_space = rest.trim_start();
    if !after_space.starts_with(':') {
        return None;
    }
    let colon = lead + end + (rest.len() - after_space.len());
    Some((key, colon + 1))
}

fn col_of(line: &str, byte: usize) -> usize {
    line[..byte.min(line.len())].chars().count() + 1
}

fn parse_number(f: &Field<'_>, file: &str, line: usize, what: &str) -> Result<f64, FormatError> {
    match f.text.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(FormatError::expected(file, line, f.col, &format!("a finite {what}"), &quoted(f.text))),
        Err(_) => Err(FormatError::expected(file, line, f.col, &format!("a {what} (a number)"), &quoted(f.text))),
    }
}

/// Why a reference names no state (action, percept) of the model.
#[derive(Clone, Copy)]
enum Unresolved {
    /// An index past the count.
    OutOfRange,
    /// A name the kind's declaration does not list.
    Unknown,
    /// A name, and the kind has no declaration.
    Undeclared,
}

/// What references resolve against: the count of each kind, and, per
/// declared kind, the index of each staged name ([`UNDECLARED`] if none).
struct Resolver {
    counts: [usize; 3],
    lookups: [Option<Vec<u32>>; 3],
    decl_lines: [usize; 3],
}

impl Resolver {
    fn index(&self, id: RefId, k: Kind) -> Result<u32, Unresolved> {
        let k = k as usize;
        if id & NAME_BIT == 0 {
            return if (id as usize) < self.counts[k] { Ok(id) } else { Err(Unresolved::OutOfRange) };
        }
        match &self.lookups[k] {
            Some(v) => match v[(id & !NAME_BIT) as usize] {
                UNDECLARED => Err(Unresolved::Unknown),
                i => Ok(i),
            },
            None => Err(Unresolved::Undeclared),
        }
    }

    /// The error for a reference written `text` at `file:line:col`.
    fn error(&self, u: Unresolved, k: Kind, file: &str, line: usize, col: usize, text: &str) -> FormatError {
        match u {
            Unresolved::OutOfRange => FormatError::invalid(
                file,
                line,
                col,
                format!(
                    "expected a {} index in 0..{} ({} {} declared on line {}), found {}",
                    k.word(),
                    self.counts[k as usize],
                    self.counts[k as usize],
                    k.key(),
                    self.decl_lines[k as usize],
                    crate::error::shown(&text),
                ),
            ),
            Unresolved::Unknown => FormatError::invalid(
                file,
                line,
                col,
                format!("expected a {} index or a name declared in `{}:`, found {}", k.word(), k.key(), quoted(text)),
            ),
            Unresolved::Undeclared => FormatError::expected(
                file,
                line,
                col,
                &format!("a {} index (a 0-based integer; names need a `{}:` declaration)", k.word(), k.key()),
                &quoted(text),
            ),
        }
    }

    /// A reference of a declaration, resolved.
    fn resolve(&self, r: &Ref<'_>, k: Kind, files: &[&str]) -> Result<usize, FormatError> {
        self.index(r.id, k)
            .map(|i| i as usize)
            .map_err(|u| self.error(u, k, files[r.loc.file], r.loc.line, r.loc.col, r.text))
    }
}

/// A staged column in pair order: `column` itself when `order` is `None`
/// (the rows were in pair order), else its entries in `order`.
fn in_order<T: Copy>(mut column: Vec<T>, order: Option<&[u32]>) -> Vec<T> {
    match order {
        None => {
            column.shrink_to_fit();
            column
        }
        Some(order) => order.iter().map(|&i| column[i as usize]).collect(),
    }
}

/// The text of a file for [`Staging::read`] that declares `--terminal`.
fn terminal_text(terminal: &[String]) -> Option<String> {
    (!terminal.is_empty()).then(|| format!("terminal: {}\n", terminal.join(" ")))
}

impl<'a> Staging<'a> {
    fn new(limits: &Limits) -> Staging<'a> {
        Staging {
            max_bytes: limits.course_bytes,
            names: [None, None, None],
            terminal: None,
            reset: None,
            start: None,
            discount: None,
            max_steps: None,
            reward_paid: None,
            model_name: None,
            rows: Rows::default(),
            rewards: Vec::new(),
            files: Vec::new(),
            sources: Vec::new(),
            first_row: Vec::new(),
            symbols: Interned::new(&[]),
            texts: Interned::new(&[""]),
            last_text: ("", 0),
            max_index: [None; 3],
            with_percepts: None,
        }
    }

    /// A state, action or percept field: an index (a field made only of
    /// digits), or a name, numbered among the names staged.
    fn reference(&mut self, f: &Field<'a>, file: &str, line: usize, what: Kind) -> Result<RefId, FormatError> {
        let mut index = 0usize;
        for &c in f.text.as_bytes() {
            if !c.is_ascii_digit() {
                return Ok(NAME_BIT | self.symbols.id(f.text));
            }
            index = index.saturating_mul(10).saturating_add(usize::from(c - b'0'));
        }
        if index >= MAX_STATES {
            return Err(FormatError::expected(
                file,
                line,
                f.col,
                &format!("a {} index below {MAX_STATES}", what.word()),
                &quoted(f.text),
            ));
        }
        let id = index as u32;
        let m = &mut self.max_index[what as usize];
        *m = Some(m.map_or(id, |m| m.max(id)));
        Ok(id)
    }

    fn declared(&mut self, f: &Field<'a>, file_index: usize, file: &str, line: usize) -> Result<Ref<'a>, FormatError> {
        let id = self.reference(f, file, line, Kind::State)?;
        Ok(Ref { id, text: f.text, loc: Loc { file: file_index, line, col: f.col } })
    }

    fn read(&mut self, file: usize, name: &'a str, text: &'a str, allow: Allow) -> Result<(), FormatError> {
        MAX_COURSE_BYTES.check_against(text.len(), self.max_bytes.min(COURSE_BYTES_CEILING), name)?;
        self.files.push(name);
        self.sources.push(text);
        self.first_row.push(self.rows.len());
        if allow != Allow::Rewards {
            // At most one row a line: the columns are sized once.
            self.rows.reserve(text.bytes().filter(|&b| b == b'\n').count() + 1);
        }
        for (i, raw) in text.split('\n').enumerate() {
            let line_no = i + 1;
            let line = raw.strip_suffix('\r').unwrap_or(raw);
            let trimmed = line.trim_start();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            if let Some((key, after)) = declaration_key(line) {
                self.declaration(file, name, line, line_no, key, after)?;
                continue;
            }
            let split = row_fields(line);
            let all;
            let fs: &[Field<'a>] = match &split {
                Some(r) => &r.fields[..r.count],
                None => {
                    all = fields(line);
                    &all
                }
            };
            match fs.len() {
                2 if allow != Allow::Transitions => {
                    let state = self.reference(&fs[0], name, line_no, Kind::State)?;
                    let reward = parse_number(&fs[1], name, line_no, "reward")?;
                    self.rewards.push(RewardRow { state, reward, file: file as u32, line: line_no as u32 });
                }
                n if n >= ROW_FIELDS && allow != Allow::Rewards => {
                    self.transition(name, line, line_no, &fs[..ROW_FIELDS])?
                }
                _ => {
                    let all = fields(line);
                    let n = all.len();
                    let expected = match allow {
                        Allow::Both => {
                            "a reward row `state reward` (2 fields) or a transition row \
                                        `state action next-state percept probability output` (at least 5 fields)"
                        }
                        Allow::Transitions => {
                            "a transition row `state action next-state percept probability output` (at least 5 fields)"
                        }
                        Allow::Rewards => "a reward row `state reward` (2 fields)",
                    };
                    let col = all.first().map_or(1, |f| f.col);
                    return Err(FormatError::expected(
                        name,
                        line_no,
                        col,
                        expected,
                        &format!("{n} field{}", if n == 1 { "" } else { "s" }),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Stages the transition row `line`, whose first fields are `fs`.
    fn transition(&mut self, name: &str, line: &'a str, line_no: usize, fs: &[Field<'a>]) -> Result<(), FormatError> {
        let state = self.reference(&fs[0], name, line_no, Kind::State)?;
        let action = self.reference(&fs[1], name, line_no, Kind::Action)?;
        let next = self.reference(&fs[2], name, line_no, Kind::State)?;
        let has = fs[3].text != "-";
        match self.with_percepts {
            Some(prev) if prev != has => {
                let (e, f) = if prev {
                    ("a percept, as in the rows before", quoted(fs[3].text))
                } else {
                    ("\"-\" (no percept), as in the rows before", quoted(fs[3].text))
                };
                return Err(FormatError::expected(name, line_no, fs[3].col, e, &f));
            }
            Some(_) => {}
            None => {
                self.with_percepts = Some(has);
                if has {
                    self.rows.percept.reserve(self.rows.state.capacity());
                }
            }
        }
        if has {
            let p = self.reference(&fs[3], name, line_no, Kind::Percept)?;
            self.rows.percept.push(p);
        }
        let prob = match fs[4].text.parse::<f64>() {
            Ok(p) if (0.0..=1.0).contains(&p) => p,
            _ => {
                return Err(FormatError::expected(
                    name,
                    line_no,
                    fs[4].col,
                    "a probability (a number in [0, 1])",
                    &quoted(fs[4].text),
                ))
            }
        };
        let text = line[fs[4].end..].trim();
        let text = match text {
            "" => 0,
            t if t == self.last_text.0 => self.last_text.1,
            t => {
                let id = self.texts.id(t);
                self.last_text = (t, id);
                id
            }
        };
        let rows = &mut self.rows;
        rows.state.push(state);
        rows.action.push(action);
        rows.next.push(next);
        rows.prob.push(prob);
        rows.text.push(text);
        rows.line.push(line_no as u32);
        Ok(())
    }

    /// The line `line` of file `file`, as [`Staging::read`] split it.
    fn line_of(&self, file: usize, line: u32) -> &'a str {
        let raw = self.sources[file].split('\n').nth(line as usize - 1).unwrap_or("");
        raw.strip_suffix('\r').unwrap_or(raw)
    }

    /// Field `field` of transition row `i`, as written: its file, line, column and text.
    fn row_field(&self, i: usize, field: usize) -> (usize, usize, usize, &'a str) {
        let file = self.first_row.partition_point(|&f| f <= i) - 1;
        let line = self.rows.line[i];
        let f = fields(self.line_of(file, line)).get(field).copied().unwrap_or_default();
        (file, line as usize, f.col, f.text)
    }

    /// The state of reward row `r`, as written: its file, line, column and text.
    fn reward_field(&self, r: &RewardRow) -> (usize, usize, usize, &'a str) {
        let f = fields(self.line_of(r.file as usize, r.line)).first().copied().unwrap_or_default();
        (r.file as usize, r.line as usize, f.col, f.text)
    }

    fn declaration(
        &mut self,
        file: usize,
        name: &str,
        line: &'a str,
        line_no: usize,
        key: &str,
        after: usize,
    ) -> Result<(), FormatError> {
        let key_col = col_of(line, line.len() - line.trim_start().len());
        let loc = Loc { file, line: line_no, col: key_col };
        let value = &line[after..];
        let value_fields: Vec<Field<'_>> = fields(value)
            .into_iter()
            .map(|f| Field { text: f.text, col: f.col + col_of(line, after) - 1, end: f.end + after })
            .collect();
        let end_col = col_of(line, line.len());
        let files = self.files.clone();
        let duplicate = |prev: Option<Loc>| -> Result<(), FormatError> {
            match prev {
                Some(p) => Err(FormatError::invalid(
                    name,
                    line_no,
                    key_col,
                    format!(
                        "`{key}:` is declared twice (first on line {} of {})",
                        p.line,
                        files.get(p.file).copied().unwrap_or(name)
                    ),
                )),
                None => Ok(()),
            }
        };
        let need_some = |what: &str| -> Result<(), FormatError> {
            if value_fields.is_empty() {
                Err(FormatError::expected(name, line_no, end_col, what, "the end of the line"))
            } else {
                Ok(())
            }
        };
        let single = |what: &str| -> Result<&Field<'_>, FormatError> {
            need_some(what)?;
            if let Some(extra) = value_fields.get(1) {
                return Err(FormatError::expected(
                    name,
                    line_no,
                    extra.col,
                    "the end of the line",
                    &quoted(extra.text),
                ));
            }
            Ok(&value_fields[0])
        };
        match key {
            "states" | "actions" | "percepts" => {
                let k = match key {
                    "states" => Kind::State,
                    "actions" => Kind::Action,
                    _ => Kind::Percept,
                };
                let slot = k as usize;
                duplicate(self.names[slot].as_ref().map(|d| d.loc))?;
                need_some(&format!("{} names", k.word()))?;
                let mut seen: HashMap<&str, usize> = HashMap::new();
                for f in &value_fields {
                    if seen.insert(f.text, f.col).is_some() {
                        return Err(FormatError::invalid(
                            name,
                            line_no,
                            f.col,
                            format!("{} name {} is used twice", k.word(), quoted(f.text)),
                        ));
                    }
                }
                self.names[slot] = Some(Decl { value: value_fields.iter().map(|f| f.text.to_string()).collect(), loc });
            }
            "terminal" => {
                duplicate(self.terminal.as_ref().map(|d| d.loc))?;
                need_some("terminal states")?;
                let refs = value_fields
                    .iter()
                    .map(|f| self.declared(f, file, name, line_no))
                    .collect::<Result<Vec<_>, _>>()?;
                self.terminal = Some(Decl { value: refs, loc });
            }
            "reset" => {
                duplicate(self.reset.as_ref().map(|d| d.loc))?;
                need_some("reset states")?;
                let refs = value_fields
                    .iter()
                    .map(|f| self.declared(f, file, name, line_no))
                    .collect::<Result<Vec<_>, _>>()?;
                self.reset = Some(Decl { value: refs, loc });
            }
            "start" => {
                duplicate(self.start.as_ref().map(|d| d.loc))?;
                need_some("start states (`s`, `s t`, or `s=0.5 t=0.5`)")?;
                let mut dist = Vec::new();
                let mut weighted = None;
                for f in &value_fields {
                    let (state_text, prob) = match f.text.split_once('=') {
                        Some((s, p)) => (s, Some(p)),
                        None => (f.text, None),
                    };
                    if weighted.is_some_and(|w| w != prob.is_some()) {
                        return Err(FormatError::expected(
                            name,
                            line_no,
                            f.col,
                            "every start state with a probability (`s=0.5`) or none",
                            &quoted(f.text),
                        ));
                    }
                    weighted = Some(prob.is_some());
                    let sf = Field { text: state_text, col: f.col, end: f.end };
                    let r = self.declared(&sf, file, name, line_no)?;
                    let p = match prob {
                        None => None,
                        Some(p) => {
                            let pcol = f.col + state_text.chars().count() + 1;
                            match p.parse::<f64>() {
                                Ok(x) if (0.0..=1.0).contains(&x) => Some(x),
                                _ => {
                                    return Err(FormatError::expected(
                                        name,
                                        line_no,
                                        pcol,
                                        "a start probability (a number in [0, 1])",
                                        &quoted(p),
                                    ))
                                }
                            }
                        }
                    };
                    dist.push((r, p));
                }
                self.start = Some(Decl { value: dist, loc });
            }
            "discount" => {
                duplicate(self.discount.as_ref().map(|d| d.loc))?;
                let f = single("a discount in [0, 1]")?;
                match f.text.parse::<f64>() {
                    Ok(g) if (0.0..=1.0).contains(&g) => self.discount = Some(Decl { value: g, loc }),
                    _ => {
                        return Err(FormatError::expected(
                            name,
                            line_no,
                            f.col,
                            "a discount in [0, 1]",
                            &quoted(f.text),
                        ))
                    }
                }
            }
            "max_steps" => {
                duplicate(self.max_steps.as_ref().map(|d| d.loc))?;
                let f = single("a positive number of steps")?;
                match f.text.parse::<u32>() {
                    Ok(n) if n > 0 => self.max_steps = Some(Decl { value: n, loc }),
                    _ => {
                        return Err(FormatError::expected(
                            name,
                            line_no,
                            f.col,
                            "a positive number of steps (at most 4294967295)",
                            &quoted(f.text),
                        ))
                    }
                }
            }
            "reward_paid" => {
                duplicate(self.reward_paid.as_ref().map(|d| d.loc))?;
                let want = "`on_entering` or `for_being_in`";
                let f = single(want)?;
                match RewardTiming::from_name(f.text) {
                    Some(t) => self.reward_paid = Some(Decl { value: t, loc }),
                    None => return Err(FormatError::expected(name, line_no, f.col, want, &quoted(f.text))),
                }
            }
            "name" => {
                duplicate(self.model_name.as_ref().map(|d| d.loc))?;
                need_some("a model name")?;
                self.model_name = Some(Decl { value: value.trim().to_string(), loc });
            }
            other => return Err(FormatError::expected(
                name,
                line_no,
                key_col,
                "a declaration (states, actions, percepts, terminal, reset, start, discount, max_steps, reward_paid, name) or a row",
                &quoted(&format!("{other}:")),
            )),
        }
        Ok(())
    }

    /// The error of row `i`'s field `field` (0 state, 1 action, 2 next state, 3 percept).
    fn row_error(&self, res: &Resolver, u: Unresolved, k: Kind, i: usize, field: usize) -> FormatError {
        let (file, line, col, text) = self.row_field(i, field);
        res.error(u, k, self.files[file], line, col, text)
    }

    fn finish(mut self) -> Result<Mdp, FormatError> {
        let kinds = [Kind::State, Kind::Action, Kind::Percept];
        let counts = kinds.map(|k| match &self.names[k as usize] {
            Some(d) => d.value.len(),
            None => self.max_index[k as usize].map_or(0, |m| m as usize + 1),
        });
        let lookups = kinds.map(|k| {
            self.names[k as usize].as_ref().map(|d| {
                let map: HashMap<&str, u32> = d.value.iter().enumerate().map(|(i, n)| (n.as_str(), i as u32)).collect();
                self.symbols.list.iter().map(|s| map.get(s).copied().unwrap_or(UNDECLARED)).collect()
            })
        });
        let decl_lines = kinds.map(|k| self.names[k as usize].as_ref().map_or(0, |d| d.loc.line));
        let res = Resolver { counts, lookups, decl_lines };
        let files = self.files.clone();
        if self.names[Kind::Percept as usize].is_none() && counts[2] > MAX_UNDECLARED_PERCEPTS {
            // the last row that gives the largest percept
            let max = self.max_index[Kind::Percept as usize].unwrap_or(0);
            if let Some(i) = self.rows.percept.iter().rposition(|&p| p == max) {
                let (file, line, col, text) = self.row_field(i, 3);
                return Err(FormatError::expected(
                    files[file],
                    line,
                    col,
                    &format!("a percept index below {MAX_UNDECLARED_PERCEPTS} (or a `percepts:` declaration)"),
                    &quoted(text),
                ));
            }
        }

        let (ns, na) = (counts[0], counts[1]);
        // Terminal states.
        // where each terminal state is declared: `line L`, or `by --terminal`
        let mut terminal_line: HashMap<usize, String> = HashMap::new();
        if let Some(d) = &self.terminal {
            for r in &d.value {
                let s = res.resolve(r, Kind::State, &files)?;
                let at = if files[r.loc.file] == TERMINAL_OPTION {
                    format!("by {TERMINAL_OPTION}")
                } else {
                    format!("line {}", r.loc.line)
                };
                terminal_line.insert(s, at);
            }
        }
        // Reset states.
        let mut reset_states = Vec::new();
        if let Some(d) = &self.reset {
            for r in &d.value {
                let s = res.resolve(r, Kind::State, &files)?;
                if let Some(l) = terminal_line.get(&s) {
                    return Err(FormatError::invalid(
                        files[r.loc.file],
                        r.loc.line,
                        r.loc.col,
                        format!(
                            "state {} is declared terminal ({l}); a reset state sends the agent back to the \
                             start and the episode goes on, so it cannot be terminal",
                            r.text
                        ),
                    ));
                }
                reset_states.push(s);
            }
        }
        // Transition rows, resolved in file order, in place.
        let n = self.rows.len();
        let with_percepts = !self.rows.percept.is_empty();
        let refs = if with_percepts { ROW_KINDS.len() } else { ROW_KINDS.len() - 1 };
        for i in 0..n {
            let mut got = [0u32; ROW_KINDS.len()];
            for (f, &k) in ROW_KINDS.iter().enumerate().take(refs) {
                got[f] = res.index(self.rows.refs()[f][i], k).map_err(|u| self.row_error(&res, u, k, i, f))?;
            }
            if let Some(l) = terminal_line.get(&(got[0] as usize)) {
                let (file, line, col, text) = self.row_field(i, 0);
                return Err(FormatError::invalid(
                    files[file],
                    line,
                    col,
                    format!(
                        "state {text} is declared terminal ({l}), so no action is taken there; \
                         expected no transition row from it"
                    ),
                ));
            }
            for (column, v) in self.rows.refs_mut().into_iter().zip(got).take(refs) {
                column[i] = v;
            }
        }
        // The rows in pair order (stable: a pair's rows keep their file order).
        let rows = &self.rows;
        let sa = |i: usize| u64::from(rows.state[i]) * na as u64 + u64::from(rows.action[i]);
        let order: Option<Vec<u32>> = (!(1..n).all(|i| sa(i - 1) <= sa(i))).then(|| {
            let mut v: Vec<u32> = (0..n as u32).collect();
            v.sort_by_key(|&i| sa(i as usize));
            v
        });
        let at = |k: usize| order.as_ref().map_or(k, |v| v[k] as usize);
        // Sums: the error is the first pair, in the order pairs first appear, whose sum is off.
        let mut present = 0usize;
        let mut bad: Option<(usize, std::ops::Range<usize>, f64)> = None;
        let mut k = 0;
        while k < n {
            let (k0, key) = (k, sa(at(k)));
            while k < n && sa(at(k)) == key {
                k += 1;
            }
            present += 1;
            let sum: f64 = (k0..k).map(|j| rows.prob[at(j)]).sum();
            if (sum - 1.0).abs() > carrot_core::PROBABILITY_TOLERANCE && bad.as_ref().is_none_or(|b| at(k0) < b.0) {
                bad = Some((at(k0), k0..k, sum));
            }
        }
        if let Some((first, run, sum)) = bad {
            let (file, line, col, _) = self.row_field(first, 4);
            let lines: Vec<String> = run.map(|j| rows.line[at(j)].to_string()).collect();
            return Err(FormatError::invalid(
                files[file],
                line,
                col,
                format!(
                    "the rows of state {}, action {} have probabilities summing to {sum}, expected 1 \
                     (within 1e-9); the rows are on line{} {}",
                    self.label(Kind::State, rows.state[first] as usize),
                    self.label(Kind::Action, rows.action[first] as usize),
                    if lines.len() == 1 { "" } else { "s" },
                    lines.join(", ")
                ),
            ));
        }
        // Missing pairs.
        let nonterminal = ns - terminal_line.len();
        let missing_total = (nonterminal as u128 * na as u128).saturating_sub(present as u128);
        if missing_total > 0 {
            let mut keys: Vec<u64> = (0..n).map(|j| sa(at(j))).collect();
            keys.dedup();
            let mut listed = Vec::new();
            'outer: for s in 0..ns {
                if terminal_line.contains_key(&s) {
                    continue;
                }
                for a in 0..na {
                    if keys.binary_search(&(s as u64 * na as u64 + a as u64)).is_err() {
                        listed.push(format!("({}, {})", self.label(Kind::State, s), self.label(Kind::Action, a)));
                        if listed.len() >= MAX_LISTED_PAIRS {
                            break 'outer;
                        }
                    }
                }
            }
            let more = if missing_total > listed.len() as u128 {
                format!(" and {} more", missing_total - listed.len() as u128)
            } else {
                String::new()
            };
            return Err(FormatError::whole_file(
                ErrorKind::Invalid,
                files[0],
                format!(
                    "expected transition rows for every (state, action) whose state is not declared terminal; \
                     {missing_total} pair{} ha{} none: {}{more}",
                    if missing_total == 1 { "" } else { "s" },
                    if missing_total == 1 { "s" } else { "ve" },
                    listed.join(" ")
                ),
            ));
        }
        // Rewards.
        let mut given_rewards = Vec::with_capacity(self.rewards.len());
        let mut reward_line: HashMap<usize, (usize, usize)> = HashMap::with_capacity(self.rewards.len());
        for r in &self.rewards {
            let s = res.index(r.state, Kind::State).map_err(|u| {
                let (file, line, col, text) = self.reward_field(r);
                res.error(u, Kind::State, files[file], line, col, text)
            })? as usize;
            if let Some((f, l)) = reward_line.get(&s) {
                let (file, line, col, text) = self.reward_field(r);
                return Err(FormatError::invalid(
                    files[file],
                    line,
                    col,
                    format!("state {text} already has a reward row (line {l} of {})", files[*f]),
                ));
            }
            reward_line.insert(s, (r.file as usize, r.line as usize));
            given_rewards.push((s, r.reward));
        }
        // Start.
        let start = match &self.start {
            None => vec![(0, 1.0)],
            Some(d) => {
                let mut v = Vec::new();
                let n = d.value.len() as f64;
                for (r, p) in &d.value {
                    v.push((res.resolve(r, Kind::State, &files)?, p.unwrap_or(1.0 / n)));
                }
                v
            }
        };

        // A file without rows and without `actions:` has no action: the model
        // is empty. Say so before sizing anything by the state count, which a
        // lone `start: 1999999999` makes absurd.
        // Past the cap on pairs (a few megabytes of names can declare a
        // trillion of them) it is refused before the offsets are sized.
        let pairs = carrot_core::mdp::check_size(ns, na).map_err(|e| FormatError::model(files[0], None, e))?;
        let mut offsets = vec![0u64; pairs + 1];
        for i in 0..n {
            offsets[sa(i) as usize + 1] += 1;
        }
        for i in 0..pairs {
            offsets[i + 1] += offsets[i];
        }
        // The staged columns become the model's, moved when the file gives
        // the rows in pair order, each freed once copied when it does not.
        let order = order.as_deref();
        let rows = std::mem::take(&mut self.rows);
        drop((rows.state, rows.action, rows.line));
        let columns = OutcomeColumns {
            offsets,
            next: in_order(rows.next, order),
            prob: in_order(rows.prob, order),
            reward: None,
            percept: with_percepts.then(|| in_order(rows.percept, order)),
            text: (self.texts.list.len() > 1).then(|| in_order(rows.text, order)),
            texts: self.texts.list.iter().map(|t| t.to_string()).collect(),
            terminates: None,
        };

        let mut state_reward = vec![0.0; ns];
        for (s, r) in given_rewards {
            state_reward[s] = r;
        }
        let model_name = match &self.model_name {
            Some(d) => d.value.clone(),
            None => stem(files[0]),
        };
        let mut b = MdpBuilder::new(ns, na);
        b.name(model_name)
            .discount(self.discount.as_ref().map_or(DEFAULT_DISCOUNT, |d| d.value))
            .max_steps(self.max_steps.as_ref().map(|d| d.value))
            .reward_timing(self.reward_paid.as_ref().map_or(RewardTiming::OnEntering, |d| d.value))
            .start(start)
            .state_rewards(state_reward);
        for (k, slot) in kinds.into_iter().zip(0..) {
            if let Some(d) = self.names[slot].take() {
                match k {
                    Kind::State => b.state_names(d.value),
                    Kind::Action => b.action_names(d.value),
                    Kind::Percept => b.percept_names(d.value),
                };
            }
        }
        for s in terminal_line.keys() {
            b.terminal(*s);
        }
        for &s in &reset_states {
            b.reset_state(s);
        }
        let start_line = self.start.as_ref().map(|d| (d.loc.file, d.loc.line));
        b.build_from_columns(columns).map_err(|e| match (&e, start_line) {
            (carrot_core::ModelError::StartDistribution(_), Some((f, l))) => FormatError::model(files[f], Some(l), e),
            _ => FormatError::model(files[0], None, e),
        })
    }

    /// `3` or `3 (bored)` when the kind is named.
    fn label(&self, k: Kind, i: usize) -> String {
        match self.names[k as usize].as_ref().and_then(|d| d.value.get(i)) {
            Some(n) => format!("{i} ({n})"),
            None => i.to_string(),
        }
    }
}

/// The reward received on entering each state, if the model's rewards can be
/// written that way: every outcome that enters `s'` pays the same reward.
/// Outcomes are taken as given ([`Mdp::given_outcomes`]): a move into a reset
/// state enters the reset state.
pub fn entry_rewards(mdp: &Mdp) -> Result<Vec<f64>, FormatError> {
    let ns = mdp.num_states();
    let mut seen: Vec<Option<(f64, usize, usize)>> = vec![None; ns];
    if let Some(sr) = mdp.state_rewards() {
        for (s, r) in sr.iter().enumerate() {
            seen[s] = Some((*r, usize::MAX, 0));
        }
    }
    // No action is taken in a terminal state, so its rows (such as
    // Gymnasium's self-loops on holes and goals) pay nothing anyone receives.
    for s in (0..ns).filter(|&s| !mdp.is_terminal(s)) {
        for a in 0..mdp.num_actions() {
            for o in mdp.given_outcomes(s, a) {
                match seen[o.next] {
                    Some((r, s0, a0)) if r != o.reward => {
                        let first = if s0 == usize::MAX {
                            format!("the model's reward for entering it is {r}")
                        } else {
                            format!("state {s0}, action {a0} pays {r} for entering it")
                        };
                        return Err(FormatError::unsupported(
                            mdp.name(),
                            format!(
                                "state {s}, action {a} pays {} for entering state {}, but {first}: the rewards are \
                                 not rewards per state entered, which is all the course format can write \
                                 (use the TOML format)",
                                o.reward, o.next
                            ),
                        ));
                    }
                    Some(_) => {}
                    None => seen[o.next] = Some((o.reward, s, a)),
                }
            }
        }
    }
    Ok(seen.into_iter().map(|x| x.map_or(0.0, |(r, _, _)| r)).collect())
}

/// Refuse a name the course format cannot write (`file` names the model in the error).
fn check_token(file: &str, what: &str, name: &str) -> Result<(), FormatError> {
    if name.is_empty() || name.chars().any(char::is_whitespace) || name.starts_with('#') {
        return Err(FormatError::unsupported(
            file,
            format!(
                "{what} name {} cannot be written in the course format (names are single words, not starting with `#`)",
                quoted(name)
            ),
        ));
    }
    Ok(())
}

/// Writes a model in the course format: declarations, then the transition
/// rows in model order, then one reward row per state. A model with reset
/// states gets a `reset:` declaration, and its rows into a reset state are
/// written as given, entering the reset state. Probabilities and
/// rewards are printed in their shortest form that reads back to the same
/// number (`0.8`, `-10`), so rows read from a file come back as they were.
///
/// Terminal states get no rows: no action is taken in them, and the format
/// declares them with `terminal:` (rows such as Gymnasium's self-loops on
/// FrozenLake's holes are dropped).
///
/// Fails, saying why, for models the format cannot express: rewards that are
/// not per state entered, outcomes that end the episode without entering a
/// terminal state, names with spaces, output texts with line breaks.
pub fn write_course(mdp: &Mdp) -> Result<String, FormatError> {
    let file = mdp.name();
    let fail = |m: String| FormatError::unsupported(file, m);
    let rewards = entry_rewards(mdp)?;
    let mut out = String::new();
    let model_name = mdp.name();
    if model_name.contains(['\n', '\r']) || model_name.trim() != model_name {
        return Err(fail(format!("model name {} cannot be written on one line", quoted(model_name))));
    }
    out.push_str("# carrot course format\n# transition rows: state action next-state percept probability output\n");
    out.push_str("# reward rows: state reward (received on entering the state)\n");
    if !model_name.is_empty() {
        let _ = writeln!(out, "name: {model_name}");
    }
    let lists: [(&str, &str, &[String]); 3] = [
        ("states", "state", mdp.state_names()),
        ("actions", "action", mdp.action_names()),
        ("percepts", "percept", mdp.percept_names()),
    ];
    for (key, what, names) in lists {
        if names.is_empty() {
            continue;
        }
        for n in names {
            check_token(file, what, n)?;
        }
        let _ = writeln!(out, "{key}: {}", names.join(" "));
    }
    let terminal: Vec<String> = (0..mdp.num_states()).filter(|&s| mdp.is_terminal(s)).map(|s| s.to_string()).collect();
    if !terminal.is_empty() {
        let _ = writeln!(out, "terminal: {}", terminal.join(" "));
    }
    if !mdp.reset_states().is_empty() {
        let reset: Vec<String> = mdp.reset_states().iter().map(|s| s.to_string()).collect();
        let _ = writeln!(out, "reset: {}", reset.join(" "));
    }
    match mdp.start() {
        [(s, p)] if *p == 1.0 => {
            let _ = writeln!(out, "start: {s}");
        }
        d => {
            let parts: Vec<String> = d.iter().map(|(s, p)| format!("{s}={p}")).collect();
            let _ = writeln!(out, "start: {}", parts.join(" "));
        }
    }
    let _ = writeln!(out, "discount: {}", mdp.discount());
    if let Some(n) = mdp.max_steps() {
        let _ = writeln!(out, "max_steps: {n}");
    }
    if mdp.reward_timing() != RewardTiming::OnEntering {
        let _ = writeln!(out, "reward_paid: {}", mdp.reward_timing().name());
    }
    out.push('\n');
    for s in (0..mdp.num_states()).filter(|&s| !mdp.is_terminal(s)) {
        for a in 0..mdp.num_actions() {
            for o in mdp.given_outcomes(s, a) {
                if o.terminated && !mdp.is_terminal(o.next) {
                    return Err(fail(format!(
                        "state {s}, action {a}: an outcome ends the episode in state {}, which is not terminal; \
                         the course format cannot express this (use the TOML format)",
                        o.next
                    )));
                }
                if o.text.contains(['\n', '\r']) || o.text.trim() != o.text {
                    return Err(fail(format!(
                        "state {s}, action {a}: output text {} has line breaks or surrounding spaces, \
                         which the course format cannot keep",
                        quoted(o.text)
                    )));
                }
                let percept = o.percept.map_or_else(|| "-".to_string(), |p| p.to_string());
                let _ = write!(out, "{s} {a} {} {percept} {}", o.next, o.prob);
                if !o.text.is_empty() {
                    out.push(' ');
                    out.push_str(o.text);
                }
                out.push('\n');
            }
        }
    }
    out.push('\n');
    for (s, r) in rewards.iter().enumerate() {
        let _ = writeln!(out, "{s} {r}");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::OutcomeSpec;

    /// The five transition rows and four reward rows given in the course text.
    const TEXT_ROWS: &str = "\
0 0 0 0 0.8 It makes me happy when you smile
0 0 2 2 0.2 Argh! Quit smiling at me!!!
0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me
0 1 2 2 0.6 HEY!!! Quit hitting me
0 1 1 1 0.3 Boo hoo, dont be hitting me
";
    const TEXT_REWARDS: &str = "0 10\n1 -10\n2 -5\n3 0\n";

    /// A complete model around the text's rows: states 1..3 terminal.
    fn personality_head() -> String {
        format!(
            "# the text's rows\nstates: happy sad mad bored\nactions: smile hit\npercepts: smile cry glare snore\n\
             terminal: 1 2 3\n{TEXT_ROWS}{TEXT_REWARDS}"
        )
    }

    fn err(text: &str) -> String {
        parse_course(text, "m.course").unwrap_err().to_string()
    }

    #[test]
    fn the_texts_rows_parse_exactly() {
        let m = parse_course(&personality_head(), "p.course").unwrap();
        assert_eq!(m.name(), "p");
        assert_eq!(m.num_states(), 4);
        assert_eq!(m.num_actions(), 2);
        assert_eq!(m.discount(), DEFAULT_DISCOUNT);
        let rows: Vec<_> = (0..2)
            .flat_map(|a| m.outcomes(0, a).map(move |o| (a, o.next, o.percept, o.prob, o.text.to_string())))
            .collect();
        let want = [
            (0, 0, Some(0), 0.8, "It makes me happy when you smile"),
            (0, 2, Some(2), 0.2, "Argh! Quit smiling at me!!!"),
            (1, 0, Some(0), 0.1, "Oh, Im so happy I dont care if you hit me"),
            (1, 2, Some(2), 0.6, "HEY!!! Quit hitting me"),
            (1, 1, Some(1), 0.3, "Boo hoo, dont be hitting me"),
        ];
        assert_eq!(rows.len(), 5);
        for (got, w) in rows.iter().zip(want) {
            assert_eq!((got.0, got.1, got.2, got.3, got.4.as_str()), w);
        }
        assert_eq!(m.state_rewards().unwrap(), &[10.0, -10.0, -5.0, 0.0]);
        // rewards are received on entering: 0 -> 2 pays mad's -5
        let o: Vec<_> = m.outcomes(0, 0).map(|o| o.reward).collect();
        assert_eq!(o, vec![10.0, -5.0]);
        assert_eq!(m.state_names(), ["happy", "sad", "mad", "bored"]);
        assert_eq!(m.percept_names(), ["smile", "cry", "glare", "snore"]);
    }

    #[test]
    fn the_writer_prints_the_texts_rows_back_and_round_trips() {
        let m = parse_course(&personality_head(), "p.course").unwrap();
        let out = write_course(&m).unwrap();
        assert!(out.contains(TEXT_ROWS), "{out}");
        assert!(out.contains(TEXT_REWARDS), "{out}");
        let back = parse_course(&out, "other-name.course").unwrap();
        assert_eq!(back, m);
        assert_eq!(write_course(&back).unwrap(), out);
    }

    #[test]
    fn two_files_and_names_in_rows() {
        let t = "states: a b\nactions: go\na go b - 1 moved\n";
        let r = "# rewards\nb 5\n";
        // without `terminal: b`, state b has no rows
        let e = parse_course_files(t, "t.course", r, "r.course").unwrap_err();
        assert_eq!(e.to_string(), "t.course: expected transition rows for every (state, action) whose state is not declared terminal; 1 pair has none: (1 (b), 0 (go))");
        let m = parse_course_files(&format!("{t}terminal: b\n"), "t.course", r, "r.course").unwrap();
        assert_eq!(m.num_states(), 2);
        assert!(m.is_terminal(1));
        assert_eq!(m.num_percepts(), None);
        let o: Vec<_> = m.outcomes(0, 0).collect();
        assert_eq!((o[0].next, o[0].reward, o[0].terminated, o[0].text), (1, 5.0, true, "moved"));
        assert_eq!(parse_course(&write_course(&m).unwrap(), "t.course").unwrap(), m);
    }

    #[test]
    fn output_strings_keep_inner_text_and_hash_signs() {
        let m = parse_course("0 0 0 0 1   I'm  #1!  \t\n0 3\n", "m").unwrap();
        assert_eq!(m.text(0), "I'm  #1!");
        let m = parse_course("0 0 0 0 1\n", "m").unwrap();
        assert_eq!(m.text(0), "");
        let m = parse_course("start: 0\r\n0 0 0 0 1 crlf\r\n", "m").unwrap();
        assert_eq!(m.text(0), "crlf");
    }

    #[test]
    fn declarations_set_start_discount_and_limit() {
        let m = parse_course(
            "discount: 0.5\nmax_steps: 7\nstart: 0=0.25 1=0.75\nname: two\n0 0 1 0 1\n1 0 0 0 1\n",
            "m.course",
        )
        .unwrap();
        assert_eq!((m.discount(), m.max_steps(), m.name()), (0.5, Some(7), "two"));
        assert_eq!(m.start(), &[(0, 0.25), (1, 0.75)]);
        let m = parse_course("start: 0 1\n0 0 1 0 1\n1 0 0 0 1\n", "m").unwrap();
        assert_eq!(m.start(), &[(0, 0.5), (1, 0.5)]);
        assert_eq!(parse_course(&write_course(&m).unwrap(), "m").unwrap(), m);
    }

    #[test]
    fn errors_say_what_and_where() {
        let cases: &[(&str, &str)] = &[
            ("0 0 0 0 0.8x hi\n", "m.course:1:9: expected a probability (a number in [0, 1]), found \"0.8x\""),
            ("0 0 0 0 1.5\n", "m.course:1:9: expected a probability (a number in [0, 1]), found \"1.5\""),
            ("0 0 0\n", "m.course:1:1: expected a reward row `state reward` (2 fields) or a transition row `state action next-state percept probability output` (at least 5 fields), found 3 fields"),
            ("0 inf\n", "m.course:1:3: expected a finite reward, found \"inf\""),
            ("0 ten\n", "m.course:1:3: expected a reward (a number), found \"ten\""),
            ("  colour: red\n", "m.course:1:3: expected a declaration (states, actions, percepts, terminal, reset, start, discount, max_steps, reward_paid, name) or a row, found \"colour:\""),
            ("discount: 1.5\n", "m.course:1:11: expected a discount in [0, 1], found \"1.5\""),
            ("discount: 0.5 0.6\n", "m.course:1:15: expected the end of the line, found \"0.6\""),
            ("discount:\n", "m.course:1:10: expected a discount in [0, 1], found the end of the line"),
            ("max_steps: 0\n", "m.course:1:12: expected a positive number of steps (at most 4294967295), found \"0\""),
            ("states: a b\nstates: c\n", "m.course:2:1: `states:` is declared twice (first on line 1 of m.course)"),
            ("states: a b a\n", "m.course:1:13: state name \"a\" is used twice"),
            ("start: 0=0.5 1\n", "m.course:1:14: expected every start state with a probability (`s=0.5`) or none, found \"1\""),
            ("start: 0=x\n", "m.course:1:10: expected a start probability (a number in [0, 1]), found \"x\""),
            ("0 0 0 0 0.5 a\n0 0 0 - 0.5 b\n", "m.course:2:7: expected a percept, as in the rows before, found \"-\""),
            ("99999999999999999999 0 0 0 1\n", "m.course:1:1: expected a state index below 2147483647, found \"99999999999999999999\""),
            ("happy 0 0 0 1\n", "m.course:1:1: expected a state index (a 0-based integer; names need a `states:` declaration), found \"happy\""),
            ("states: a b\n0 0 c 0 1\n", "m.course:2:5: expected a state index or a name declared in `states:`, found \"c\""),
            ("states: a b\n0 0 2 0 1\n", "m.course:2:5: expected a state index in 0..2 (2 states declared on line 1), found 2"),
            ("terminal: 1\n0 0 1 0 1\n1 0 0 0 1\n", "m.course:3:1: state 1 is declared terminal (line 1), so no action is taken there; expected no transition row from it"),
            ("0 0 0 0 0.5 a\n\n0 0 0 0 0.4 b\n", "m.course:1:9: the rows of state 0, action 0 have probabilities summing to 0.9, expected 1 (within 1e-9); the rows are on lines 1, 3"),
            ("0 1 1 0 1\n", "m.course: expected transition rows for every (state, action) whose state is not declared terminal; 3 pairs have none: (0, 0) (1, 0) (1, 1)"),
            ("states: a b\nactions: x y\n0 1 1 0 1\nterminal: b\n", "m.course: expected transition rows for every (state, action) whose state is not declared terminal; 1 pair has none: (0 (a), 0 (x))"),
            ("0 0 0 0 1\n0 1\n0 2\n", "m.course:3:1: state 0 already has a reward row (line 2 of m.course)"),
            ("start: 0=0.5\n0 0 0 0 1\n", "m.course:1: the start distribution must be non-negative and sum to 1 (found 0.5)"),
        ];
        for (text, want) in cases {
            assert_eq!(&err(text), want, "for {text:?}");
        }
        // two files: rows of the wrong kind
        let e = parse_course_files("0 0 0 0 1\n0 5\n", "t", "0 1\n", "r").unwrap_err();
        assert_eq!(e.to_string(), "t:2:1: expected a transition row `state action next-state percept probability output` (at least 5 fields), found 2 fields");
        let e = parse_course_files("0 0 0 0 1\n", "t", "0 1\n0 0 0 0 1\n", "r").unwrap_err();
        assert_eq!(e.to_string(), "r:2:1: expected a reward row `state reward` (2 fields), found 5 fields");
        let e = parse_course_files("0 0 0 0 1\n0 1\n", "t", "0 2\n", "r");
        assert!(e.is_err());
    }

    /// A corridor a - b - c: going right from a enters the reset state b,
    /// which pays -10 and sends the agent back to a; c is the goal.
    const CORRIDOR: &str = "states: a b c\nactions: left right\nterminal: c\nreset: b\n\
        a left a - 1\na right b - 0.5 zap\na right a - 0.5\nb left a - 1\nb right c - 1\n\
        a -1\nb -10\nc 10\n";

    #[test]
    fn reset_states_send_the_agent_to_the_start_and_round_trip() {
        let m = parse_course(CORRIDOR, "c.course").unwrap();
        assert_eq!(m.reset_states(), [1]);
        let o: Vec<_> = m.outcomes(0, 1).map(|o| (o.next, o.prob, o.reward, o.terminated, o.text)).collect();
        assert_eq!(o, vec![(0, 0.5, -10.0, false, "zap"), (0, 0.5, -1.0, false, "")]);
        let out = write_course(&m).unwrap();
        assert!(out.contains("\nreset: 1\n"), "{out}");
        assert!(out.contains("\n0 1 1 - 0.5 zap\n0 1 0 - 0.5\n"), "{out}");
        assert!(out.contains("\n1 -10\n"), "{out}");
        let back = parse_course(&out, "other.course").unwrap();
        assert_eq!(back, m);
        assert_eq!(write_course(&back).unwrap(), out);
        // by index, several at once
        let m2 =
            parse_course("reset: 1 2\nstart: 0\n0 0 1 - 0.5\n0 0 2 - 0.5\n1 0 0 - 1\n2 0 0 - 1\n2 -1\n", "m").unwrap();
        assert_eq!(m2.reset_states(), [1, 2]);
        assert_eq!(m2.given_outcomes(0, 0).map(|o| o.next).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(m2.outcomes(0, 0).map(|o| (o.next, o.reward)).collect::<Vec<_>>(), [(0, 0.0), (0, -1.0)]);
    }

    #[test]
    fn bad_reset_declarations_say_where() {
        let cases: &[(&str, &str)] = &[
            ("states: a b\nreset: a z\n", "m.course:2:10: expected a state index or a name declared in `states:`, found \"z\""),
            ("states: a b\nreset: 5\n", "m.course:2:8: expected a state index in 0..2 (2 states declared on line 1), found 5"),
            ("reset: b\n0 0 0 - 1\n", "m.course:1:8: expected a state index (a 0-based integer; names need a `states:` declaration), found \"b\""),
            ("reset:\n", "m.course:1:7: expected reset states, found the end of the line"),
            ("reset: 0\nreset: 1\n", "m.course:2:1: `reset:` is declared twice (first on line 1 of m.course)"),
            ("terminal: 1\nreset: 0 1\n0 0 1 - 1\n", "m.course:2:10: state 1 is declared terminal (line 1); a reset state sends the agent back to the start and the episode goes on, so it cannot be terminal"),
        ];
        for (text, want) in cases {
            assert_eq!(&err(text), want, "for {text:?}");
        }
    }

    #[test]
    fn absurd_indices_fail_without_allocating() {
        let e = err("2000000000 1000000000 0 0 1\n");
        assert!(e.starts_with("m.course: expected transition rows"), "{e}");
        assert!(e.ends_with("more"), "{e}");
        // no row and no `actions:`: an empty model, said before sizing anything by the state count
        for text in ["start: 1999999999\n", "1999999999 5\n", "terminal: 1999999999\n", ""] {
            let e = err(text);
            assert!(e.starts_with("m.course: a model needs at least one state and one action"), "{e}");
        }
        let e = err("0 0 0 2000000000 1\n");
        assert!(e.starts_with("m.course:1:7: expected a percept index below 1048576"), "{e}");
    }

    #[test]
    fn writer_refuses_rewards_per_transition() {
        let mut b = MdpBuilder::new(2, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).outcome(0, 1, OutcomeSpec::new(1, 1.0, 2.0)).terminal(1);
        let e = write_course(&b.build().unwrap()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Unsupported);
        assert!(e.message.contains("state 0, action 1 pays 2 for entering state 1, but state 0, action 0 pays 1"));
    }

    #[test]
    fn terminal_states_rows_are_not_written() {
        // like FrozenLake's goal: reward 1 on entering, a self-loop paying 0 from it
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).outcome(1, 0, OutcomeSpec::new(1, 1.0, 0.0)).terminal(1);
        let text = write_course(&b.build().unwrap()).unwrap();
        assert!(text.contains("\n0 0 1 - 1\n") && !text.contains("\n1 0 1"), "{text}");
        let back = parse_course(&text, "m.course").unwrap();
        assert_eq!(back.num_transitions(), 1);
        assert_eq!(back.outcomes(0, 0).next().unwrap().reward, 1.0);
        assert!(back.is_terminal(1));
    }

    /// A small deterministic generator for the files below (splitmix64).
    struct Draw(u64);

    impl Draw {
        fn below(&mut self, n: usize) -> usize {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) % n as u64) as usize
        }
        fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
            items[self.below(items.len())]
        }
    }

    /// A random course file and the model it means, built outcome by outcome
    /// with [`MdpBuilder`]: rows in any order, names declared anywhere
    /// (before or after their use) or indices, percepts or `-`, texts
    /// repeated or not, separators of ASCII and Unicode spaces, `\r\n`
    /// endings, comments, terminal and reset states, rewards for some states.
    fn random_file(seed: u64) -> (String, Mdp) {
        let mut d = Draw(seed);
        let (ns, na, np) = (1 + d.below(6), 1 + d.below(3), 1 + d.below(3));
        let percepts = d.below(2) == 1;
        let named = [d.below(2) == 1, d.below(2) == 1, percepts && d.below(2) == 1];
        let terminal: Vec<usize> = (1..ns).filter(|_| d.below(4) == 0).collect();
        let reset = (1..ns).filter(|s| !terminal.contains(s)).find(|_| d.below(3) == 0);
        let texts = ["", "moved", "moved", "I'm  #1!", "héllo wörld", "a\tb"];
        let splits: [&[f64]; 5] = [&[1.0], &[0.5, 0.5], &[0.25, 0.75], &[0.2, 0.3, 0.5], &[0.1, 0.2, 0.7]];
        let mut rows = Vec::new();
        for s in (0..ns).filter(|s| !terminal.contains(s)) {
            for a in 0..na {
                for &p in splits[d.below(splits.len())] {
                    rows.push((s, a, d.below(ns), d.below(np), p, d.pick(&texts)));
                }
            }
        }
        for i in (1..rows.len()).rev() {
            if d.below(3) == 0 {
                let j = d.below(i + 1);
                rows.swap(i, j);
            }
        }
        let prefix = ["s", "a", "p"];
        let write = |k: usize, i: usize, d: &mut Draw| {
            if named[k] && d.below(2) == 1 {
                format!("{}{i}", prefix[k])
            } else {
                i.to_string()
            }
        };
        let mut lines = Vec::new();
        for &(s, a, n, p, prob, text) in &rows {
            let fields =
                [write(0, s, &mut d), write(1, a, &mut d), write(0, n, &mut d), write(2, p, &mut d), prob.to_string()];
            let mut line = String::from(d.pick(&["", " ", "\t"]));
            for (j, f) in fields.iter().enumerate() {
                if j > 0 {
                    line.push_str(d.pick(&[" ", "\t", "  ", " \u{3000}", "\u{a0}"]));
                }
                line.push_str(if j == 3 && !percepts { "-" } else { f });
            }
            if !text.is_empty() || d.below(2) == 1 {
                line.push(' ');
                line.push_str(text);
            }
            line.push_str(d.pick(&["", "\r", "  "]));
            lines.push(line);
        }
        let mut rewards = vec![0.0; ns];
        for (s, r) in rewards.iter_mut().enumerate() {
            if d.below(2) == 1 {
                *r = d.below(21) as f64 - 10.0;
                let w = write(0, s, &mut d);
                lines.push(format!("{w} {r}"));
            }
        }
        let counts = [ns, na, np];
        let mut decls: Vec<String> = (0..3)
            .filter(|&k| named[k])
            .map(|k| {
                let names: Vec<String> = (0..counts[k]).map(|i| format!("{}{i}", prefix[k])).collect();
                format!("{}: {}", ["states", "actions", "percepts"][k], names.join(" "))
            })
            .collect();
        if !terminal.is_empty() {
            let t: Vec<String> = terminal.iter().map(|&s| write(0, s, &mut d)).collect();
            decls.push(format!("terminal: {}", t.join(" ")));
        }
        if let Some(r) = reset {
            decls.push(format!("reset: {}", write(0, r, &mut d)));
        }
        decls.push("# a comment".to_string());
        for decl in decls {
            let at = d.below(lines.len() + 1);
            lines.insert(at, decl);
        }
        let mut b = MdpBuilder::new(ns, na);
        b.name("r").discount(DEFAULT_DISCOUNT).start(vec![(0, 1.0)]).state_rewards(rewards);
        let names = |k: usize| (0..counts[k]).map(|i| format!("{}{i}", prefix[k])).collect::<Vec<_>>();
        if named[0] {
            b.state_names(names(0));
        }
        if named[1] {
            b.action_names(names(1));
        }
        if named[2] {
            b.percept_names(names(2));
        }
        for &s in &terminal {
            b.terminal(s);
        }
        if let Some(r) = reset {
            b.reset_state(r);
        }
        for &(s, a, n, p, prob, text) in &rows {
            let o = OutcomeSpec::new(n, prob, 0.0).text(text);
            b.outcome(s, a, if percepts { o.percept(p) } else { o });
        }
        (lines.join("\n") + "\n", b.build().unwrap())
    }

    proptest::proptest! {
        #[test]
        fn a_random_file_parses_to_the_model_built_outcome_by_outcome(seed in proptest::num::u64::ANY) {
            let (text, want) = random_file(seed);
            let got = parse_course(&text, "r.course").map_err(|e| format!("{e}\n{text}"));
            proptest::prop_assert_eq!(got, Ok(want), "{}", text);
        }
    }

    #[test]
    fn a_terminal_state_given_by_the_option_is_said_to_be_so() {
        let opts = ReadOptions { terminal: vec!["1".into()], ..ReadOptions::default() };
        let e = parse_course_with("0 0 1 0 1\n1 0 1 0 1\n", "m.course", &opts).unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.course:2:1: state 1 is declared terminal (by --terminal), so no action is taken there; \
             expected no transition row from it"
        );
    }

    #[test]
    fn a_file_past_max_course_bytes_is_refused_before_it_is_read() {
        let opts = ReadOptions { limits: Limits { course_bytes: 10, ..Limits::default() }, ..ReadOptions::default() };
        let e = parse_course_with("0 0 0 0 1 moved\n", "m.course", &opts).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_COURSE_BYTES"), "{e}");
        assert_eq!(e.to_string(), "m.course: expected at most 10 bytes of a course file, found 16 (the cap MAX_COURSE_BYTES; raise it with CARROT_MAX_COURSE_BYTES=N)");
        assert!(parse_course_with("0 0 0 0 1\n", "m.course", &opts).is_ok());
    }

    #[test]
    fn errors_in_rows_split_as_unicode_give_columns_in_characters() {
        // the row is split by `fields`, not the ASCII scanner, and found again for the error
        assert_eq!(
            err("states: a b\n0\u{3000}0 c 0 1\n"),
            "m.course:2:5: expected a state index or a name declared in `states:`, found \"c\""
        );
        assert_eq!(
            err("0 0\u{a0}0 0 0.8x hi\n"),
            "m.course:1:9: expected a probability (a number in [0, 1]), found \"0.8x\""
        );
        assert_eq!(
            err("states: a\n0 0 007 0 1\n"),
            "m.course:2:5: expected a state index in 0..1 (1 states declared on line 1), found 007"
        );
        assert_eq!(err("0 0 0 0 0.5 a\n0 0\u{2003}0 0 0.25\n0 1 0 0 1\n"), "m.course:1:9: the rows of state 0, action 0 have probabilities summing to 0.75, expected 1 (within 1e-9); the rows are on lines 1, 2");
    }
}
