//! Cassandra's `.POMDP` / `.MDP` format, as pomdp-solve's parser accepts it.
//!
//! # The format
//!
//! A preamble, then an optional start distribution, then T, O and R entries.
//! `#` starts a comment that runs to the end of the line.
//!
//! ```text
//! discount: 0.95
//! values: reward                 # or cost: every reward is negated
//! states: 2                      # a count (states 0..2) or names
//! actions: listen open-left open-right
//! observations: tiger-left tiger-right   # absent: an MDP
//! start: uniform                 # or S probabilities, or one state,
//!                                # or `start include: s...`, `start exclude: s...`
//! T: listen identity             # T: a  (uniform | identity | S x S numbers)
//! T: open-left : * uniform       # T: a : s  (uniform | reset | S numbers)
//! T: open-left : 0 : 1 0.5       # T: a : s : s' p
//! O: listen : 0 : tiger-left 0.85   # O: a : s' : o p, rows and matrices likewise
//! R: listen : * : * : * -1       # R: a : s : s' : o r, rows: R: a : s : s' (O numbers),
//!                                # R: a : s (S x O numbers)
//! ```
//!
//! States, actions and observations are referred to by name, by index, or by
//! `*` (all). Later T and O entries overwrite earlier ones; for R the last
//! matching line wins. `reset` makes a transition row equal to the start
//! distribution. Every T row and O row must sum to 1 within 1e-5, as
//! pomdp-solve checks; rows within that tolerance but not within carrot's
//! 1e-9 are rescaled to sum to 1. The start distribution defaults to uniform
//! (over the states not named terminal).
//!
//! # Memory
//!
//! T and O are read sparsely: one row per (action, state), holding the
//! entries the file sets (a `uniform` row holds none), so a large sparse
//! file (7681 states x 6 actions x 9 observations) costs what it stores,
//! not S x S x A. What the format can describe in a few bytes is capped
//! ([`crate::limits`]): a file may expand to at most [`MAX_OUTCOMES`]
//! outcomes (`T: * uniform` over 7000 states would be 49 million), and its
//! wildcard entries may touch at most [`MAX_ENTRY_UPDATES`] cells, or, for a
//! larger model, [`ENTRY_UPDATES_PER_CELL`] per cell of its dense T and O
//! (up to [`ENTRY_UPDATES_CEILING`]); the entries its rows hold stay within
//! [`MAX_ENTRY_UPDATES`] (16 bytes each) whatever the model's size.
//!
//! In MDP mode (no `observations:` line) O entries are an error, and R
//! entries take `*` (or nothing) in the observation position: `R: a : s : s'`
//! is followed by one number, `R: a : s` by S numbers, `R: a` by S x S numbers.
//!
//! # The model
//!
//! The outcomes of `(s, a)` are, for each `s'` with `T(a,s,s') > 0` in
//! order, and for each observation `o` with `O(a,s',o) > 0` in order, one
//! outcome to `s'` with percept `o`, probability `T * O` and reward
//! `R(a,s,s',o)` (so the expected reward of a transition is
//! `sum_o O(a,s',o) R(a,s,s',o)`). Entries of probability 0 are not stored.
//! In MDP mode there is one outcome per `s'` and no percepts.
//!
//! # Terminal states
//!
//! The format has none. [`parse`] takes the states to treat as terminal
//! (`--terminal STATE...`); every outcome entering them terminates. A
//! comment line `# terminal: s1 s2` in the file declares them too (other
//! readers ignore it). [`to_string`] writes each terminal state as an
//! absorbing self-loop (`T: a : s : s 1.0`) with reward 0, and lists the
//! terminal states in such a comment, so a file written by carrot reads back
//! with the same terminals.
#![allow(clippy::result_large_err)] // FormatError, the crate's error type, is returned by value.

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec};

use crate::error::{quoted, ErrorKind, FormatError};
use crate::limits::{Limits, MAX_ENTRY_UPDATES, MAX_OUTCOMES};

/// pomdp-solve's tolerance on the sum of a probability row.
pub const ROW_TOLERANCE: f64 = 1e-5;

/// Largest number of states, actions or observations the reader accepts.
pub const MAX_COUNT: usize = 1_000_000;

#[derive(Debug, Clone)]
struct Token<'a> {
    text: &'a str,
    line: usize,
    col: usize,
}

/// The tokens of one line (`:` is a token of its own), and the names of a
/// `# terminal:` comment.
fn tokenize_line<'a>(
    line: &'a str,
    i: usize,
    out: &mut std::collections::VecDeque<Token<'a>>,
    terminal_comments: &mut Vec<(String, usize, usize)>,
) {
    let (body, comment) = match line.find('#') {
        Some(k) => (&line[..k], Some(&line[k..])),
        None => (line, None),
    };
    let mut cols = Columns::new(line);
    for (off, word) in split_words(body) {
        let mut start = 0;
        for (j, ch) in word.char_indices() {
            if ch == ':' {
                if j > start {
                    out.push_back(tok(&mut cols, i, off + start, &word[start..j]));
                }
                out.push_back(tok(&mut cols, i, off + j, ":"));
                start = j + 1;
            }
        }
        if start < word.len() {
            out.push_back(tok(&mut cols, i, off + start, &word[start..]));
        }
    }
    if let Some(c) = comment {
        if let Some(rest) = c.strip_prefix("# terminal:") {
            let base = line.len() - rest.len();
            for (off, word) in split_words(rest) {
                terminal_comments.push((word.to_string(), i + 1, cols.at(base + off)));
            }
        }
    }
}

/// The tokens of a text, read line by line as the parser asks for them, and
/// forgotten once it is past them: the tokenizer holds a few lines, not the file.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    buf: std::collections::VecDeque<Token<'a>>,
    /// The index of `buf[0]`.
    base: usize,
    terminal_comments: Vec<(String, usize, usize)>,
}

/// Tokens kept behind the parser's position, for its look-back.
const TOKENS_KEPT: usize = 16;

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Tokens<'a> {
        Tokens { lines: text.lines().enumerate(), buf: Default::default(), base: 0, terminal_comments: Vec::new() }
    }
    fn get(&mut self, i: usize) -> Option<Token<'a>> {
        if i < self.base {
            return None;
        }
        while i >= self.base + self.buf.len() {
            let (n, line) = self.lines.next()?;
            tokenize_line(line, n, &mut self.buf, &mut self.terminal_comments);
        }
        let t = self.buf.get(i - self.base).cloned();
        // forget what is far behind
        while self.base + TOKENS_KEPT < i && !self.buf.is_empty() {
            self.buf.pop_front();
            self.base += 1;
        }
        t
    }
    /// Reads the rest of the text (for its `# terminal:` comments).
    fn finish(&mut self) -> Vec<(String, usize, usize)> {
        for (n, line) in self.lines.by_ref() {
            self.buf.clear();
            tokenize_line(line, n, &mut self.buf, &mut self.terminal_comments);
        }
        std::mem::take(&mut self.terminal_comments)
    }
}

/// The 1-based column (in characters) of byte offsets of one line, asked in
/// increasing order: each call counts only the characters since the last,
/// so a line of a million tokens costs one pass, not a million.
struct Columns<'a> {
    line: &'a str,
    byte: usize,
    col: usize,
}

impl<'a> Columns<'a> {
    fn new(line: &'a str) -> Columns<'a> {
        Columns { line, byte: 0, col: 1 }
    }
    fn at(&mut self, byte: usize) -> usize {
        if byte < self.byte {
            // not asked in order: count from the start
            self.byte = 0;
            self.col = 1;
        }
        self.col += self.line[self.byte..byte].chars().count();
        self.byte = byte;
        self.col
    }
}

fn tok<'a>(cols: &mut Columns<'a>, i: usize, byte: usize, text: &'a str) -> Token<'a> {
    Token { text, line: i + 1, col: cols.at(byte) }
}

fn split_words(s: &str) -> impl Iterator<Item = (usize, &str)> {
    s.split_whitespace().map(move |w| (w.as_ptr() as usize - s.as_ptr() as usize, w))
}

fn is_number(t: &str) -> bool {
    t.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '+' || c == '.') && t.parse::<f64>().is_ok()
}

fn is_ident(t: &str) -> bool {
    t.starts_with(|c: char| c.is_ascii_alphabetic())
        && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

struct Parser<'a> {
    file: &'a str,
    toks: std::cell::RefCell<Tokens<'a>>,
    pos: usize,
    eof: (usize, usize),
}

/// A state, action or observation reference: one index or all (`*`).
#[derive(Clone, Copy)]
enum Ref {
    One(usize),
    All,
}

impl Ref {
    fn range(self, n: usize) -> std::ops::Range<usize> {
        match self {
            Ref::One(i) => i..i + 1,
            Ref::All => 0..n,
        }
    }
    fn matches(self, i: usize) -> bool {
        match self {
            Ref::One(j) => i == j,
            Ref::All => true,
        }
    }
}

struct RewardRule {
    a: Ref,
    s: Ref,
    next: Ref,
    o: Ref,
    value: f64,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<Token<'a>> {
        self.toks.borrow_mut().get(self.pos)
    }
    fn peek_text(&self, k: usize) -> Option<&'a str> {
        self.toks.borrow_mut().get(self.pos + k).map(|t| t.text)
    }
    /// The token before the current one.
    fn previous(&self) -> Option<Token<'a>> {
        self.toks.borrow_mut().get(self.pos.checked_sub(1)?)
    }
    fn here(&self) -> (usize, usize) {
        self.peek().map_or(self.eof, |t| (t.line, t.col))
    }
    fn found(&self) -> String {
        self.peek().map_or("the end of the file".to_string(), |t| quoted(t.text))
    }
    fn expected(&self, what: &str) -> FormatError {
        let (l, c) = self.here();
        FormatError::expected(self.file, l, c, what, &self.found())
    }
    fn next(&mut self) -> Option<Token<'a>> {
        let t = self.peek();
        self.pos += 1;
        t
    }
    fn colon(&mut self) -> Result<(), FormatError> {
        if self.peek_text(0) == Some(":") {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.expected("':'"))
        }
    }
    fn number(&mut self, what: &str) -> Result<f64, FormatError> {
        match self.peek() {
            Some(t) if is_number(t.text) => {
                let v: f64 = t.text.parse().unwrap_or(f64::NAN);
                if !v.is_finite() {
                    return Err(self.expected(&format!("{what} (a finite number)")));
                }
                self.pos += 1;
                Ok(v)
            }
            _ => Err(self.expected(what)),
        }
    }
    fn numbers(&mut self, n: usize, what: &str) -> Result<Vec<f64>, FormatError> {
        let mut v = Vec::with_capacity(n.min(1 << 20));
        for _ in 0..n {
            v.push(self.number(what)?);
        }
        Ok(v)
    }
    /// A name, an index or `*` from `names`.
    fn reference(&mut self, names: &Names, what: &str) -> Result<Ref, FormatError> {
        let bad = |p: &Self| p.expected(&format!("{what} (a name, an index below {}, or *)", names.len()));
        let Some(t) = self.peek() else { return Err(bad(self)) };
        let r = if t.text == "*" {
            Ref::All
        } else if let Ok(i) = t.text.parse::<usize>() {
            if i >= names.len() {
                return Err(bad(self));
            }
            Ref::One(i)
        } else if let Some(i) = names.position(t.text) {
            Ref::One(i)
        } else {
            return Err(bad(self));
        };
        self.pos += 1;
        Ok(r)
    }
    /// `N` or a list of names, after `states:` and the like.
    fn names(&mut self, what: &str) -> Result<Names, FormatError> {
        if let Some(t) = self.peek() {
            if let Ok(n) = t.text.parse::<usize>() {
                if n == 0 || n > MAX_COUNT {
                    return Err(self.expected(&format!("a number of {what} from 1 to {MAX_COUNT}")));
                }
                self.pos += 1;
                return Ok(Names::Count(n));
            }
        }
        let mut v: Vec<String> = Vec::new();
        let mut index = std::collections::HashMap::new();
        while let Some(t) = self.peek() {
            if !is_ident(t.text) || self.peek_text(1) == Some(":") || is_start_keyword(self, 0) {
                break;
            }
            if index.insert(t.text, v.len()).is_some() {
                return Err(self.expected(&format!("a new {what} name")));
            }
            v.push(t.text.to_string());
            self.pos += 1;
        }
        if v.is_empty() {
            return Err(self.expected(&format!("a number of {what} or their names")));
        }
        if v.len() > MAX_COUNT {
            return Err(self.expected(&format!("at most {MAX_COUNT} {what} names")));
        }
        let index = index.into_iter().map(|(k, i)| (k.to_string(), i)).collect();
        Ok(Names::Listed(v, index))
    }
}

/// Declared states, actions or observations: a count (numbered, no names
/// kept until the model is built, so `states: 1000000` costs nothing
/// before the file is checked) or a list of names with their index.
#[derive(Debug, Clone)]
enum Names {
    Count(usize),
    Listed(Vec<String>, std::collections::HashMap<String, usize>),
}

impl Names {
    fn len(&self) -> usize {
        match self {
            Names::Count(n) => *n,
            Names::Listed(v, _) => v.len(),
        }
    }
    /// The index of a declared name (counts have none: they are referred to by index).
    fn position(&self, name: &str) -> Option<usize> {
        match self {
            Names::Count(_) => None,
            Names::Listed(_, index) => index.get(name).copied(),
        }
    }
    fn contains(&self, name: &str) -> bool {
        self.position(name).is_some()
    }
    /// The name of item `i`, for messages.
    fn name(&self, i: usize) -> String {
        match self {
            Names::Count(_) => i.to_string(),
            Names::Listed(v, _) => v[i].clone(),
        }
    }
    fn into_vec(self) -> Vec<String> {
        match self {
            Names::Count(n) => (0..n).map(|i| i.to_string()).collect(),
            Names::Listed(v, _) => v,
        }
    }
}

fn is_start_keyword(p: &Parser<'_>, k: usize) -> bool {
    p.peek_text(k) == Some("start") && matches!(p.peek_text(k + 1), Some("include") | Some("exclude"))
}

/// Read a `.POMDP` or `.MDP` text; `file` names it in errors. `terminal`
/// names the states to treat as terminal (names or indices). The caps are
/// those of [`Limits::from_env`].
pub fn parse(text: &str, file: &str, terminal: &[String]) -> Result<Mdp, FormatError> {
    parse_with(text, file, terminal, &Limits::from_env())
}

/// [`parse`] under the caps of `limits`.
pub fn parse_with(text: &str, file: &str, terminal: &[String], limits: &Limits) -> Result<Mdp, FormatError> {
    let lines = text.lines().count().max(1);
    let eof = (lines, text.lines().last().map_or(0, |l| l.chars().count()) + 1);
    let toks = std::cell::RefCell::new(Tokens::new(text));
    let mut p = Parser { file, toks, pos: 0, eof };

    // Preamble.
    let mut discount = None;
    let mut cost = false;
    let mut states: Option<Names> = None;
    let mut actions: Option<Names> = None;
    let mut observations: Option<Names> = None;
    while let Some(t) = p.peek() {
        let key = t.text;
        if p.peek_text(1) != Some(":") || !["discount", "values", "states", "actions", "observations"].contains(&key) {
            break;
        }
        p.pos += 2;
        match key {
            "discount" => {
                let d = p.number("a discount")?;
                if !(0.0..=1.0).contains(&d) {
                    p.pos -= 1;
                    return Err(p.expected("a discount in [0, 1]"));
                }
                discount = Some(d);
            }
            "values" => match p.peek_text(0) {
                Some("reward") => {
                    cost = false;
                    p.pos += 1;
                }
                Some("cost") => {
                    cost = true;
                    p.pos += 1;
                }
                _ => return Err(p.expected("reward or cost")),
            },
            "states" => states = Some(p.names("states")?),
            "actions" => actions = Some(p.names("actions")?),
            _ => observations = Some(p.names("observations")?),
        }
    }
    let Some(states) = states else { return Err(p.expected("a 'states:' line in the preamble")) };
    let Some(actions) = actions else { return Err(p.expected("an 'actions:' line in the preamble")) };
    let pomdp = observations.is_some();
    let obs = observations.unwrap_or_else(|| Names::Listed(vec!["*".to_string()], Default::default()));
    let (ns, na, no) = (states.len(), actions.len(), obs.len());
    // Every pair has a T row (and O rows are per pair too), and every T row
    // needs an outcome: a model past the cap on outcomes cannot be built.
    MAX_OUTCOMES.check_against(ns.saturating_mul(na), limits.outcomes, file)?;

    // Start distribution.
    let mut start: Vec<f64> = vec![1.0 / ns as f64; ns];
    let start_given = p.peek_text(0) == Some("start");
    if p.peek_text(0) == Some("start") {
        p.pos += 1;
        let mode = p.peek_text(0);
        if mode == Some("include") || mode == Some("exclude") {
            let include = mode == Some("include");
            p.pos += 1;
            p.colon()?;
            let mut listed = vec![false; ns];
            let mut any = false;
            while let Some(t) = p.peek() {
                if p.peek_text(1) == Some(":")
                    || (t.text != "*" && t.text.parse::<usize>().is_err() && !states.contains(t.text))
                {
                    break;
                }
                for s in p.reference(&states, "a state")?.range(ns) {
                    listed[s] = true;
                }
                any = true;
            }
            if !any {
                return Err(p.expected("a list of states"));
            }
            let chosen: Vec<bool> = listed.iter().map(|&l| l == include).collect();
            let n = chosen.iter().filter(|&&c| c).count();
            if n == 0 {
                return Err(FormatError::whole_file(
                    ErrorKind::Invalid,
                    file,
                    "the start distribution excludes every state",
                ));
            }
            start = chosen.iter().map(|&c| if c { 1.0 / n as f64 } else { 0.0 }).collect();
        } else {
            p.colon()?;
            let (line, col) = p.here();
            match p.peek_text(0) {
                Some("uniform") => p.pos += 1,
                Some(t)
                    if is_number(t)
                        && (ns == 1 || !p.peek_text(1).is_some_and(is_number))
                        && t.parse::<usize>().is_ok()
                        && ns > 1 =>
                {
                    let s = p.reference(&states, "a start state")?;
                    start = vec![0.0; ns];
                    for s in s.range(ns) {
                        start[s] = 1.0;
                    }
                }
                Some(t) if is_number(t) => {
                    start = p.numbers(ns, "a start probability")?;
                    check_row(&mut start, file, line, col, "the start distribution")?;
                }
                Some(t) if states.contains(t) => {
                    let s = p.reference(&states, "a start state")?;
                    start = vec![0.0; ns];
                    for s in s.range(ns) {
                        start[s] = 1.0;
                    }
                }
                _ => return Err(p.expected("uniform, S probabilities or a state")),
            }
        }
    }

    // Entries, into sparse rows: T over next states per (a, s), O over
    // observations per (a, s'). Memory is what the file stores, plus one
    // row per pair; wildcard expansions are counted against MAX_ENTRY_UPDATES.
    let mut budget = Budget::new(limits.entry_updates, ns, na, if pomdp { no } else { 0 }, file);
    let mut t = vec![Row::default(); na * ns];
    let mut o = vec![Row::default(); if pomdp { na * ns } else { 0 }];
    let mut rules: Vec<RewardRule> = Vec::new();
    let ti = |a: usize, s: usize| a * ns + s;
    while let Some(tk) = p.next() {
        let kind = tk.text;
        if !["T", "O", "R"].contains(&kind) {
            p.pos -= 1;
            return Err(p.expected("a T:, O: or R: entry"));
        }
        if kind == "O" && !pomdp {
            p.pos -= 1;
            return Err(p.expected("T: or R: (this is an MDP: there is no 'observations:' line)"));
        }
        p.colon()?;
        let a = p.reference(&actions, "an action")?;
        // T and O share their grammar: `X: a : i : j v`, `X: a : i row`, `X: a matrix`,
        // with rows over `width` items (next states for T, observations for O).
        let (rows, width, items, what, table) = match kind {
            "T" => (&mut t, ns, &states, "a next state", 0),
            "O" => (&mut o, no, &obs, "an observation", 1),
            _ => {
                parse_reward(&mut p, a, &states, &obs, pomdp, cost, &mut rules)?;
                continue;
            }
        };
        if p.peek_text(0) == Some(":") {
            p.pos += 1;
            let i = p.reference(&states, if kind == "T" { "a state" } else { "a next state" })?;
            if p.peek_text(0) == Some(":") {
                p.pos += 1;
                let j = p.reference(items, what)?;
                let v = p.number("a probability")?;
                check_prob(&p, v)?;
                let cells = a.range(na).len().saturating_mul(i.range(ns).len());
                budget.spend(cells)?;
                for a in a.range(na) {
                    for i in i.range(ns) {
                        let row = &mut rows[ti(a, i)];
                        let before = row.entries.len();
                        match j {
                            Ref::One(j) => row.set(j, v),
                            Ref::All => row.fill_with(v),
                        }
                        if budget.store(table, before, row.entries.len()) {
                            budget.compact(table, rows)?;
                        }
                    }
                }
            } else {
                let row = match p.peek_text(0) {
                    Some("uniform") => {
                        p.pos += 1;
                        Row::filled(1.0 / width as f64)
                    }
                    Some("reset") if kind == "T" => {
                        p.pos += 1;
                        Row::dense(&start)
                    }
                    _ => Row::dense(&probs(&mut p, width)?),
                };
                budget.spend(
                    a.range(na).len().saturating_mul(i.range(ns).len()).saturating_mul(row.entries.len().max(1)),
                )?;
                for a in a.range(na) {
                    for i in i.range(ns) {
                        let before = rows[ti(a, i)].entries.len();
                        rows[ti(a, i)] = row.clone();
                        if budget.store(table, before, row.entries.len()) {
                            budget.compact(table, rows)?;
                        }
                    }
                }
            }
        } else {
            let matrix: Vec<Row> = match p.peek_text(0) {
                Some("uniform") => {
                    p.pos += 1;
                    budget.spend(ns)?;
                    vec![Row::filled(1.0 / width as f64); ns]
                }
                Some("identity") if kind == "T" => {
                    p.pos += 1;
                    budget.spend(ns)?;
                    (0..ns).map(|s| Row { entries: vec![(s as u32, 1.0)], ..Row::default() }).collect()
                }
                _ => {
                    let mut m = Vec::with_capacity(ns.min(1 << 16));
                    for _ in 0..ns {
                        m.push(Row::dense(&probs(&mut p, width)?));
                    }
                    m
                }
            };
            let stored = matrix.iter().fold(0usize, |n, r| n.saturating_add(r.entries.len().max(1)));
            budget.spend(a.range(na).len().saturating_mul(stored))?;
            let entries = matrix.iter().fold(0usize, |n, r| n.saturating_add(r.entries.len()));
            for a in a.range(na) {
                let held = &mut rows[ti(a, 0)..ti(a, 0) + ns];
                let before = held.iter().map(|r| r.entries.len()).sum();
                held.clone_from_slice(&matrix);
                if budget.store(table, before, entries) {
                    budget.compact(table, rows)?;
                }
            }
        }
    }

    // Count the outcomes before building them (and before the O(row)
    // normalisation): each nonzero T entry gives one outcome per nonzero O
    // entry of its (action, next state).
    t.iter_mut().chain(o.iter_mut()).for_each(Row::compact);
    let outcome_cap = limits.outcomes;
    MAX_OUTCOMES.check_against(na.saturating_mul(ns), outcome_cap, file)?;
    let t_nonzero = t.iter().fold(0usize, |n, r| n.saturating_add(r.nonzeros(ns)));
    MAX_OUTCOMES.check_against(t_nonzero, outcome_cap, file)?;
    let o_nonzero: Vec<usize> = o.iter().map(|r| r.nonzeros(no)).collect();
    let mut outcomes = 0usize;
    if pomdp {
        for a in 0..na {
            for s in 0..ns {
                t[ti(a, s)].for_each(ns, |n, _| outcomes = outcomes.saturating_add(o_nonzero[ti(a, n)]));
            }
        }
    } else {
        outcomes = t_nonzero;
    }
    MAX_OUTCOMES.check_against(outcomes, outcome_cap, file)?;

    // Rows must be distributions.
    for a in 0..na {
        for s in 0..ns {
            t[ti(a, s)].normalize(ns, file, || format!("T: {} : {}", actions.name(a), states.name(s)))?;
        }
        if pomdp {
            for n in 0..ns {
                o[ti(a, n)].normalize(no, file, || format!("O: {} : {}", actions.name(a), states.name(n)))?;
            }
        }
    }

    let mut b = MdpBuilder::new(ns, na);
    b.name(file);
    let rewards = RewardIndex::new(&rules);
    for s in 0..ns {
        for a in 0..na {
            let lookup = rewards.pair(&rules, a, s, pomdp, &mut budget)?;
            let mut failed = None;
            t[ti(a, s)].for_each(ns, |n, tp| {
                if failed.is_some() {
                    return;
                }
                if pomdp {
                    o[ti(a, n)].for_each(no, |x, op| match lookup.reward(&rules, n, x, &mut budget) {
                        Ok(r) => {
                            b.outcome(s, a, OutcomeSpec::new(n, tp * op, r).percept(x));
                        }
                        Err(e) => failed = Some(e),
                    });
                } else {
                    match lookup.reward(&rules, n, 0, &mut budget) {
                        Ok(r) => {
                            b.outcome(s, a, OutcomeSpec::new(n, tp, r));
                        }
                        Err(e) => failed = Some(e),
                    }
                }
            });
            if let Some(e) = failed {
                return Err(e);
            }
        }
    }
    let comment_terminals = p.toks.borrow_mut().finish();
    let named = comment_terminals.iter().map(|(n, l, c)| (n.as_str(), Some((*l, *c))));
    for (name, line) in named.chain(terminal.iter().map(|n| (n.as_str(), None))) {
        let idx = states.position(name).or_else(|| name.parse::<usize>().ok().filter(|&i| i < ns));
        match idx {
            Some(i) => {
                b.terminal(i);
            }
            None => {
                let msg =
                    format!("expected a terminal state (a state name or an index below {ns}), found {}", quoted(name));
                return Err(match line {
                    Some((l, c)) => FormatError::invalid(file, l, c, msg),
                    None => FormatError::whole_file(ErrorKind::Invalid, file, msg),
                });
            }
        }
    }
    if !start_given {
        // The default is uniform over the states an episode can start in:
        // those not named terminal (no action is taken in a terminal state).
        let live: Vec<usize> = (0..ns).filter(|&s| !b.is_terminal(s)).collect();
        if !live.is_empty() && live.len() < ns {
            start = vec![0.0; ns];
            for &s in &live {
                start[s] = 1.0 / live.len() as f64;
            }
        }
    }
    b.start(start.into_iter().enumerate().collect());
    b.discount(discount.unwrap_or(1.0));
    b.state_names(states.into_vec());
    b.action_names(actions.into_vec());
    if pomdp {
        b.percept_names(obs.into_vec());
    }
    b.build().map_err(|e| FormatError::model(file, None, e))
}

fn star(p: &mut Parser<'_>) -> Result<Ref, FormatError> {
    if p.peek_text(0) == Some("*") {
        p.pos += 1;
        Ok(Ref::All)
    } else {
        Err(p.expected("* (an MDP has no observations)"))
    }
}

/// `R: a [: s [: s' [: o]]] values`, after the action.
fn parse_reward(
    p: &mut Parser<'_>,
    a: Ref,
    states: &Names,
    obs: &Names,
    pomdp: bool,
    cost: bool,
    rules: &mut Vec<RewardRule>,
) -> Result<(), FormatError> {
    let (ns, no) = (states.len(), obs.len());
    let mut refs = Vec::new();
    while refs.len() < 3 && p.peek_text(0) == Some(":") {
        p.pos += 1;
        match refs.len() {
            0 => refs.push(p.reference(states, "a state")?),
            1 => refs.push(p.reference(states, "a next state")?),
            _ => refs.push(if pomdp { p.reference(obs, "an observation")? } else { star(p)? }),
        }
    }
    let sign = if cost { -1.0 } else { 1.0 };
    let per_next = if pomdp { no } else { 1 };
    match refs.len() {
        3 => {
            let v = p.number("a reward")?;
            rules.push(RewardRule { a, s: refs[0], next: refs[1], o: refs[2], value: sign * v });
        }
        2 => {
            let v = p.numbers(per_next, "a reward")?;
            for (x, v) in v.into_iter().enumerate() {
                let o = if pomdp { Ref::One(x) } else { Ref::All };
                rules.push(RewardRule { a, s: refs[0], next: refs[1], o, value: sign * v });
            }
        }
        1 => {
            let v = p.numbers(ns * per_next, "a reward")?;
            for (k, v) in v.into_iter().enumerate() {
                let o = if pomdp { Ref::One(k % no) } else { Ref::All };
                let next = Ref::One(k / per_next);
                rules.push(RewardRule { a, s: refs[0], next, o, value: sign * v });
            }
        }
        _ => {
            if pomdp {
                return Err(p.expected("':' (R: <action> alone is only for MDPs)"));
            }
            let v = p.numbers(ns * ns, "a reward")?;
            for (k, v) in v.into_iter().enumerate() {
                rules.push(RewardRule { a, s: Ref::One(k / ns), next: Ref::One(k % ns), o: Ref::All, value: sign * v });
            }
        }
    }
    Ok(())
}

fn check_prob(p: &Parser<'_>, v: f64) -> Result<(), FormatError> {
    if (0.0..=1.0).contains(&v) {
        return Ok(());
    }
    let (line, col, text) = p.previous().map_or((p.eof.0, p.eof.1, ""), |t| (t.line, t.col, t.text));
    Err(FormatError::expected(p.file, line, col, "a probability in [0, 1]", &quoted(text)))
}

fn probs(p: &mut Parser<'_>, n: usize) -> Result<Vec<f64>, FormatError> {
    let mut v = Vec::with_capacity(n.min(1 << 20));
    for _ in 0..n {
        let x = p.number("a probability")?;
        check_prob(p, x)?;
        v.push(x);
    }
    Ok(v)
}

fn check_row(row: &mut [f64], file: &str, line: usize, col: usize, what: &str) -> Result<(), FormatError> {
    let sum: f64 = row.iter().sum();
    if (sum - 1.0).abs() > ROW_TOLERANCE {
        return Err(FormatError::invalid(file, line, col, format!("{what} sums to {sum}, expected 1 (within 1e-5)")));
    }
    if (sum - 1.0).abs() > carrot_core::PROBABILITY_TOLERANCE {
        row.iter_mut().for_each(|x| *x /= sum);
    }
    Ok(())
}

/// The most entry updates a file may make whatever its size, unless
/// [`MAX_ENTRY_UPDATES`] is raised past it: about a minute of reading.
pub const ENTRY_UPDATES_CEILING: usize = 1_000_000_000;

/// Entry updates allowed per cell of the model's dense T and O: a file may
/// set each cell twice (a wildcard, then the cell).
pub const ENTRY_UPDATES_PER_CELL: usize = 2;

/// The work a file's wildcards and keywords expand to, and the entries its
/// rows hold, against [`MAX_ENTRY_UPDATES`]. The updates (time) may scale
/// with the model's size: [`ENTRY_UPDATES_PER_CELL`] per cell of its dense T
/// and O, up to [`ENTRY_UPDATES_CEILING`], or the cap if that is more. The
/// entries held (memory, 16 bytes each) stay within the cap whatever the
/// model's size: past twice the cap, the rows are compacted (one entry per
/// index), and more than the cap left is an error.
struct Budget<'a> {
    used: usize,
    limit: usize,
    /// Entries held by the rows of T and of O.
    stored: [usize; 2],
    store_limit: usize,
    file: &'a str,
}

impl<'a> Budget<'a> {
    /// The budget of a model of `ns` states, `na` actions and `no`
    /// observations (0 for an MDP) under the cap `cap`.
    fn new(cap: usize, ns: usize, na: usize, no: usize, file: &'a str) -> Budget<'a> {
        let cells = ns.saturating_mul(na).saturating_mul(ns.saturating_add(no));
        let scaled = cells.saturating_mul(ENTRY_UPDATES_PER_CELL).min(ENTRY_UPDATES_CEILING);
        Budget { used: 0, limit: cap.max(scaled), stored: [0, 0], store_limit: cap, file }
    }
    fn spend(&mut self, cells: usize) -> Result<(), FormatError> {
        self.used = self.used.saturating_add(cells);
        MAX_ENTRY_UPDATES.check_against(self.used, self.limit, self.file).map(|_| ())
    }
    /// Rows of `table` that held `before` entries hold `after`: whether
    /// the rows now hold so many that they must be compacted ([`Budget::compact`]).
    fn store(&mut self, table: usize, before: usize, after: usize) -> bool {
        self.stored[table] = (self.stored[table] + after).saturating_sub(before);
        self.stored[0] + self.stored[1] > self.store_limit.saturating_mul(2)
    }
    /// Compact the rows of `table`; an error if they still hold more than the cap.
    fn compact(&mut self, table: usize, rows: &mut [Row]) -> Result<(), FormatError> {
        rows.iter_mut().for_each(Row::compact);
        self.stored[table] = rows.iter().map(|r| r.entries.len()).sum();
        let held = self.stored[0] + self.stored[1];
        MAX_ENTRY_UPDATES.check_against(held, self.store_limit, self.file).map(|_| ())
    }
}

/// A row of T (over next states) or of O (over observations), stored
/// sparsely: `fill` for every index not listed, and the listed entries.
/// Entries are appended as the file sets them (the last one of an index
/// wins) and compacted (sorted, one per index) when they double, so a row
/// costs what the file stores in it, and `uniform` costs nothing.
#[derive(Debug, Clone, Default)]
struct Row {
    fill: f64,
    entries: Vec<(u32, f64)>,
    /// Entries at the last compaction.
    compacted: usize,
}

impl Row {
    fn filled(v: f64) -> Row {
        Row { fill: v, ..Row::default() }
    }
    /// The nonzero values of a dense row.
    fn dense(values: &[f64]) -> Row {
        let entries: Vec<(u32, f64)> =
            values.iter().enumerate().filter(|&(_, &v)| v != 0.0).map(|(i, &v)| (i as u32, v)).collect();
        Row { fill: 0.0, compacted: entries.len(), entries }
    }
    fn fill_with(&mut self, v: f64) {
        *self = Row::filled(v);
    }
    fn set(&mut self, i: usize, v: f64) {
        self.entries.push((i as u32, v));
        if self.entries.len() > 2 * self.compacted + 16 {
            self.compact();
        }
    }
    /// Sorted by index, the last value given for each index.
    fn compact(&mut self) {
        // a stable sort keeps the file order within an index; keep the last
        self.entries.sort_by_key(|e| e.0);
        let mut out: Vec<(u32, f64)> = Vec::with_capacity(self.entries.len());
        for &e in &self.entries {
            match out.last_mut() {
                Some(last) if last.0 == e.0 => *last = e,
                _ => out.push(e),
            }
        }
        out.shrink_to_fit();
        self.compacted = out.len();
        self.entries = out;
    }
    /// Nonzero values over `n` indices (after [`Row::compact`]).
    fn nonzeros(&self, n: usize) -> usize {
        let listed_nonzero = self.entries.iter().filter(|e| e.1 > 0.0).count();
        if self.fill > 0.0 {
            n - self.entries.len() + listed_nonzero
        } else {
            listed_nonzero
        }
    }
    /// Calls `f(index, value)` for each nonzero value, in index order (after [`Row::compact`]).
    fn for_each(&self, n: usize, mut f: impl FnMut(usize, f64)) {
        if self.fill > 0.0 {
            let mut listed = self.entries.iter().peekable();
            for i in 0..n {
                let v = match listed.peek() {
                    Some(&&(j, v)) if j as usize == i => {
                        listed.next();
                        v
                    }
                    _ => self.fill,
                };
                if v > 0.0 {
                    f(i, v);
                }
            }
        } else {
            for &(i, v) in &self.entries {
                if v > 0.0 {
                    f(i as usize, v);
                }
            }
        }
    }
    /// Checks that the row sums to 1 within [`ROW_TOLERANCE`], and rescales
    /// it when it is off by more than carrot's tolerance. The sum is taken
    /// in index order, as over a dense row.
    fn normalize(&mut self, n: usize, file: &str, what: impl Fn() -> String) -> Result<(), FormatError> {
        let mut sum = 0.0;
        self.for_each(n, |_, v| sum += v);
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(FormatError::whole_file(
                ErrorKind::Invalid,
                file,
                format!("{} sums to {sum}, expected 1 (within 1e-5)", what()),
            ));
        }
        if (sum - 1.0).abs() > carrot_core::PROBABILITY_TOLERANCE {
            self.fill /= sum;
            self.entries.iter_mut().for_each(|e| e.1 /= sum);
        }
        Ok(())
    }
}

/// The reward rules bucketed by what they name, so that the rules that can
/// match a pair (a, s) are found without looking at the others.
struct RewardIndex {
    /// Rules naming one action and one state.
    exact: std::collections::HashMap<(usize, usize), Vec<usize>>,
    /// Rules naming one state, any action (indexed by state).
    by_state: std::collections::HashMap<usize, Vec<usize>>,
    /// Rules naming one action, any state.
    by_action: std::collections::HashMap<usize, Vec<usize>>,
    /// Rules for any action and any state.
    any: Vec<usize>,
}

/// The rules matching one pair: those naming one next state and observation
/// by cell, the others in file order. The last matching rule wins.
struct PairRewards {
    cells: std::collections::HashMap<(usize, usize), usize>,
    wild: Vec<usize>,
    pomdp: bool,
}

impl RewardIndex {
    fn new(rules: &[RewardRule]) -> RewardIndex {
        let mut ix = RewardIndex {
            exact: Default::default(),
            by_state: Default::default(),
            by_action: Default::default(),
            any: Vec::new(),
        };
        for (i, r) in rules.iter().enumerate() {
            match (r.a, r.s) {
                (Ref::One(a), Ref::One(s)) => ix.exact.entry((a, s)).or_default().push(i),
                (Ref::All, Ref::One(s)) => ix.by_state.entry(s).or_default().push(i),
                (Ref::One(a), Ref::All) => ix.by_action.entry(a).or_default().push(i),
                (Ref::All, Ref::All) => ix.any.push(i),
            }
        }
        ix
    }

    fn pair(
        &self,
        rules: &[RewardRule],
        a: usize,
        s: usize,
        pomdp: bool,
        budget: &mut Budget<'_>,
    ) -> Result<PairRewards, FormatError> {
        let none = Vec::new();
        let lists = [
            self.exact.get(&(a, s)).unwrap_or(&none),
            self.by_state.get(&s).unwrap_or(&none),
            self.by_action.get(&a).unwrap_or(&none),
            &self.any,
        ];
        let mut all: Vec<usize> = lists.iter().flat_map(|l| l.iter().copied()).collect();
        budget.spend(all.len())?;
        all.sort_unstable();
        let mut out = PairRewards { cells: Default::default(), wild: Vec::new(), pomdp };
        for i in all {
            let r = &rules[i];
            let o = if pomdp { r.o } else { Ref::One(0) };
            match (r.next, o) {
                (Ref::One(n), Ref::One(x)) => {
                    out.cells.insert((n, x), i);
                }
                _ => out.wild.push(i),
            }
        }
        Ok(out)
    }
}

impl PairRewards {
    /// R(a, s, n, x): the last rule matching the cell, 0 if none does.
    fn reward(&self, rules: &[RewardRule], n: usize, x: usize, budget: &mut Budget<'_>) -> Result<f64, FormatError> {
        let cell = self.cells.get(&(n, x)).copied();
        let mut scanned = 0;
        let mut best = cell;
        for &i in self.wild.iter().rev() {
            if cell.is_some_and(|c| i < c) {
                break;
            }
            scanned += 1;
            let r = &rules[i];
            if r.next.matches(n) && (!self.pomdp || r.o.matches(x)) {
                best = Some(i);
                break;
            }
        }
        if scanned > 1 {
            budget.spend(scanned)?;
        }
        Ok(best.map_or(0.0, |i| rules[i].value))
    }
}

/// A sum of probabilities rounded once (Neumaier's compensated sum), so that
/// 0.1 + 0.2 + 0.7 is written 1, not 1.0000000000000002, which pomdp-solve
/// and carrot refuse as a probability. One term is the term itself.
#[derive(Debug, Clone, Copy, Default)]
struct ExactSum {
    sum: f64,
    compensation: f64,
}

impl ExactSum {
    fn of(x: f64) -> ExactSum {
        ExactSum { sum: x, compensation: 0.0 }
    }
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.compensation += if self.sum.abs() >= x.abs() { (self.sum - t) + x } else { (x - t) + self.sum };
        self.sum = t;
    }
    fn add_sum(&mut self, other: &ExactSum) {
        self.add(other.sum);
        self.add(other.compensation);
    }
    fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

fn writable_names(names: &[String]) -> bool {
    const RESERVED: [&str; 7] = ["T", "O", "R", "start", "uniform", "identity", "reset"];
    names.iter().all(|n| is_ident(n) && !RESERVED.contains(&n.as_str()))
}

/// How entries refer to each item: by name when the names are written, else by index.
fn refs(names: &[String]) -> Vec<String> {
    if writable_names(names) {
        names.to_vec()
    } else {
        (0..names.len()).map(|i| i.to_string()).collect()
    }
}

fn names_line(key: &str, names: &[String]) -> String {
    if writable_names(names) {
        format!("{key}: {}\n", names.join(" "))
    } else {
        format!("{key}: {}\n", names.len())
    }
}

/// Write `mdp` in Cassandra's format: a POMDP when the model has percepts
/// (they become the observations), an MDP otherwise.
///
/// Names are written when every name is a valid identifier, counts
/// otherwise. Rewards are written per `(a, s, s', o)`; when two outcomes of a
/// pair share `(s', o)` their probabilities are added and their rewards
/// averaged by probability. A probability is written as stored when one
/// outcome of the pair enters `s'`; a sum (of outcomes sharing `s'`, or of
/// `T x O` over observations) is rounded once and never written above 1.
/// In MDP mode the file follows pomdp-solve's MDP grammar: `start: s` for a
/// single start state (a distribution otherwise, or with one state), and
/// `R: a : s : s' r` without an observation field. Output texts, the time limit and per-outcome
/// terminated flags of non-terminal states are not carried. Terminal states
/// are written as absorbing self-loops with reward 0 and listed in a
/// `# terminal:` comment. Fails when the observation probabilities depend on
/// the state left (the format has `O(a, s', o)` only).
pub fn to_string(mdp: &Mdp, file: &str) -> Result<String, FormatError> {
    let (ns, na) = (mdp.num_states(), mdp.num_actions());
    let no = mdp.num_percepts();
    let pomdp = no.is_some();
    let no = no.unwrap_or(1);
    let mut out = String::new();
    out.push_str(&format!("# {}, written by carrot\n", mdp.name().replace('\n', " ")));
    out.push_str(&format!("discount: {}\nvalues: reward\n", mdp.discount()));
    out.push_str(&names_line("states", mdp.state_names()));
    out.push_str(&names_line("actions", mdp.action_names()));
    if pomdp {
        out.push_str(&names_line("observations", mdp.percept_names()));
    }
    let sn = refs(mdp.state_names());
    let an = refs(mdp.action_names());
    let on = if pomdp { refs(mdp.percept_names()) } else { vec!["*".to_string()] };
    let terminals: Vec<usize> = (0..ns).filter(|&s| mdp.is_terminal(s)).collect();
    if !terminals.is_empty() {
        let list: Vec<&str> = terminals.iter().map(|&s| sn[s].as_str()).collect();
        out.push_str(&format!("# terminal: {}\n", list.join(" ")));
    }
    let start = mdp.start();
    match start {
        // pomdp-solve's MDP grammar wants one start state written as a state
        // (with one state, `start: 0` would read as a probability)
        [(s0, _)] if !pomdp && ns > 1 => out.push_str(&format!("start: {}\n", sn[*s0 as usize])),
        _ => {
            out.push_str("start:");
            for p in mdp.start_dense() {
                out.push_str(&format!(" {p}"));
            }
            out.push('\n');
        }
    }

    // O(a, s', o), checked to be independent of s.
    let mut obs = vec![f64::NAN; if pomdp { na * ns * no } else { 0 }];
    let mut body = String::new();
    let mut rewards = String::new();
    for s in 0..ns {
        for a in 0..na {
            if mdp.is_terminal(s) {
                body.push_str(&format!("T: {} : {} : {} 1\n", an[a], sn[s], sn[s]));
                continue;
            }
            // Merge outcomes by (s', o): probabilities added, rewards averaged by probability.
            let mut merged: Vec<(usize, usize, ExactSum, f64)> = Vec::new();
            let mut at: std::collections::HashMap<(usize, usize), usize> = std::collections::HashMap::new();
            for oc in mdp.outcomes(s, a) {
                let x = oc.percept.unwrap_or(0);
                match at.entry((oc.next, x)) {
                    std::collections::hash_map::Entry::Occupied(e) => {
                        let m = &mut merged[*e.get()];
                        let before = m.2.value();
                        m.2.add(oc.prob);
                        m.3 = (m.3 * before + oc.reward * oc.prob) / m.2.value();
                    }
                    std::collections::hash_map::Entry::Vacant(e) => {
                        e.insert(merged.len());
                        merged.push((oc.next, x, ExactSum::of(oc.prob), oc.reward));
                    }
                }
            }
            // T(s' | s, a) per next state, in state order: the stored probability
            // when one outcome enters s', else the sum of the stored ones, rounded once.
            let mut by_next: Vec<usize> = (0..merged.len()).collect();
            by_next.sort_by_key(|&i| (merged[i].0, merged[i].1));
            let mut k = 0;
            while k < by_next.len() {
                let n = merged[by_next[k]].0;
                let end = k + by_next[k..].iter().take_while(|&&i| merged[i].0 == n).count();
                let group = &by_next[k..end];
                let mut tn = ExactSum::default();
                for &i in group {
                    tn.add_sum(&merged[i].2);
                }
                let tn = tn.value();
                if tn > 0.0 {
                    body.push_str(&format!("T: {} : {} : {} {}\n", an[a], sn[s], sn[n], tn.min(1.0)));
                }
                if pomdp && tn > 0.0 {
                    let mut row = vec![0.0; no];
                    for &i in group {
                        row[merged[i].1] = merged[i].2.value() / tn;
                    }
                    let slot = &mut obs[(a * ns + n) * no..(a * ns + n + 1) * no];
                    if slot[0].is_nan() {
                        slot.copy_from_slice(&row);
                    } else if slot.iter().zip(&row).any(|(x, y)| (x - y).abs() > 1e-12) {
                        return Err(FormatError::unsupported(
                            file,
                            format!(
                                "the observation probabilities of action {} entering state {} depend on the state left; \
                                 Cassandra's format has O(a, s', o) only",
                                an[a], sn[n]
                            ),
                        ));
                    }
                }
                k = end;
            }
            for &(n, x, _, r) in &merged {
                if r != 0.0 {
                    // pomdp-solve's MDP grammar: `R: a : s : s' r`, no observation field
                    if pomdp {
                        rewards.push_str(&format!("R: {} : {} : {} : {} {}\n", an[a], sn[s], sn[n], on[x], r));
                    } else {
                        rewards.push_str(&format!("R: {} : {} : {} {}\n", an[a], sn[s], sn[n], r));
                    }
                }
            }
        }
    }
    out.push_str(&body);
    if pomdp {
        for a in 0..na {
            for n in 0..ns {
                let row = &obs[(a * ns + n) * no..(a * ns + n + 1) * no];
                if row.iter().all(|x| x.is_nan()) {
                    // Never entered: any distribution will do.
                    out.push_str(&format!("O: {} : {} uniform\n", an[a], sn[n]));
                    continue;
                }
                for (x, &v) in row.iter().enumerate() {
                    if v > 0.0 {
                        out.push_str(&format!("O: {} : {} : {} {}\n", an[a], sn[n], on[x], v));
                    }
                }
            }
        }
    }
    out.push_str(&rewards);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIGER: &str = include_str!("../../../examples/tiger.POMDP");
    const ONE_D: &str = include_str!("../../../examples/1d.POMDP");

    fn same(a: &Mdp, b: &Mdp) {
        assert_eq!(
            (a.num_states(), a.num_actions(), a.num_percepts()),
            (b.num_states(), b.num_actions(), b.num_percepts())
        );
        assert_eq!(a.state_names(), b.state_names());
        assert_eq!(a.action_names(), b.action_names());
        assert_eq!(a.percept_names(), b.percept_names());
        assert_eq!(a.terminal_states(), b.terminal_states());
        assert_eq!(a.discount(), b.discount());
        assert_eq!(a.start(), b.start());
        for s in 0..a.num_states() {
            for x in 0..a.num_actions() {
                let p: Vec<_> = a.outcomes(s, x).map(|o| (o.next, o.percept, o.prob, o.reward)).collect();
                let q: Vec<_> = b.outcomes(s, x).map(|o| (o.next, o.percept, o.prob, o.reward)).collect();
                assert_eq!(p, q, "({s}, {x})");
            }
        }
    }

    #[test]
    fn tiger_parses() {
        let m = parse(TIGER, "tiger.POMDP", &[]).unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.num_percepts()), (2, 3, Some(2)));
        assert_eq!(m.discount(), 0.95);
        assert_eq!(m.start(), &[(0, 0.5), (1, 0.5)]);
        let listen: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.percept, o.prob, o.reward)).collect();
        assert_eq!(listen, [(0, Some(0), 0.85, -1.0), (0, Some(1), 0.15, -1.0)]);
        let open: Vec<_> = m.outcomes(0, 1).map(|o| (o.next, o.prob, o.reward)).collect();
        assert_eq!(open, [(0, 0.25, -100.0), (0, 0.25, -100.0), (1, 0.25, -100.0), (1, 0.25, -100.0)]);
        assert_eq!(m.expected_reward(1, 1), 10.0);
    }

    #[test]
    fn one_d_parses_with_start_exclude() {
        let m = parse(ONE_D, "1d.POMDP", &[]).unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.num_percepts()), (4, 2, Some(2)));
        let third = 1.0 / 3.0;
        assert_eq!(m.start(), &[(0, third), (1, third), (3, third)]);
        let r: Vec<_> = m.outcomes(1, 1).map(|o| (o.next, o.percept, o.reward)).collect();
        assert_eq!(r, [(2, Some(1), 1.0)]);
    }

    #[test]
    fn files_round_trip() {
        for (text, name) in [(TIGER, "tiger.POMDP"), (ONE_D, "1d.POMDP")] {
            let m = parse(text, name, &[]).unwrap();
            let written = to_string(&m, name).unwrap();
            let back = parse(&written, name, &[]).unwrap();
            same(&m, &back);
            assert_eq!(to_string(&back, name).unwrap(), written);
        }
    }

    #[test]
    fn mdp_mode_cost_last_rule_wins_and_terminals() {
        let text = "discount: 0.9\nvalues: cost\nstates: a b g\nactions: go\n\
                    T: go : a : b 1\nT: go : b : g 1.0\nT: go : g reset\n\
                    R: go : * : * : * 1\nR: go : b : g : * 5\n";
        let m = parse(text, "m.MDP", &["g".to_string()]).unwrap();
        assert_eq!(m.num_percepts(), None);
        assert!(m.is_terminal(2));
        // no start line: uniform over the states that are not terminal
        assert_eq!(m.start(), &[(0, 0.5), (1, 0.5)]);
        assert_eq!(m.outcomes(0, 0).map(|o| o.reward).collect::<Vec<_>>(), [-1.0]);
        let o: Vec<_> = m.outcomes(1, 0).map(|o| (o.next, o.reward, o.terminated)).collect();
        assert_eq!(o, [(2, -5.0, true)]);
        let written = to_string(&m, "m.MDP").unwrap();
        assert!(written.contains("# terminal: g\n"), "{written}");
        assert!(written.contains("T: go : g : g 1\n"), "{written}");
        let back = parse(&written, "m.MDP", &[]).unwrap();
        assert!(back.is_terminal(2));
        assert_eq!(back.outcomes(1, 0).map(|o| o.reward).collect::<Vec<_>>(), [-5.0]);
    }

    #[test]
    fn errors_are_located() {
        let e = parse("states: 2\nactions: 1\nT: 0 : 0 : 5 1.0\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(e.to_string(), "x.POMDP:3:12: expected a next state (a name, an index below 2, or *), found \"5\"");
        let e = parse("states: 2\nactions: 1\nT: 0\n1 0\n0\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(e.to_string(), "x.POMDP:5:2: expected a probability, found the end of the file");
        let e = parse("states: 2\nactions: 1\nT: 0 : 0 : 1 1.5\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(e.to_string(), "x.POMDP:3:14: expected a probability in [0, 1], found \"1.5\"");
        let e = parse("states: 2\nactions: 1\nT: 0 : 0 : 1 0.5\nT: 0 : 1 : 1 1\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(e.to_string(), "x.POMDP: T: 0 : 0 sums to 0.5, expected 1 (within 1e-5)");
        let e = parse("states: 2\nactions: 1\nO: 0 : 0 : 0 1\n", "x.MDP", &[]).unwrap_err();
        assert!(e.to_string().starts_with("x.MDP:3:1: expected T: or R: (this is an MDP"), "{e}");
        let e = parse("actions: 1\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(e.to_string(), "x.POMDP:1:11: expected a 'states:' line in the preamble, found the end of the file");
        let e = parse("states: 1\nactions: 1\nT: 0 identity\n", "x.POMDP", &["zz".into()]).unwrap_err();
        assert!(e.to_string().contains("expected a terminal state"), "{e}");
        let e = parse("states: 99999999\nactions: 99\n", "x.POMDP", &[]).unwrap_err();
        assert!(e.to_string().contains("expected a number of states from 1 to 1000000"), "{e}");
        let e = parse("states: 9999\nactions: 9999\n", "x.POMDP", &[]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.POMDP: expected at most 4194304 outcomes (nonzero T x O entries), found 99980001 \
             (the cap MAX_OUTCOMES; raise it with CARROT_MAX_OUTCOMES=N)"
        );
    }

    #[test]
    fn mdp_mode_writes_pomdp_solves_mdp_grammar() {
        // one start state is written as a state; rewards have no observation field
        let text = "discount: 0.9\nstates: a b c\nactions: go\nstart: b\n\
                    T: go : a : b 1\nT: go : b : c 1\nT: go : c : a 1\nR: go : b : c : * 5\n";
        let m = parse(text, "m.MDP", &[]).unwrap();
        let written = to_string(&m, "m.MDP").unwrap();
        assert!(written.contains("\nstart: b\n"), "{written}");
        assert!(written.contains("\nR: go : b : c 5\n"), "{written}");
        assert!(!written.contains(": *"), "{written}");
        same(&m, &parse(&written, "m.MDP", &[]).unwrap());
        // a start distribution stays a distribution; one state alone stays a probability
        let m = parse("states: 2\nactions: 1\nT: 0 identity\n", "u.MDP", &[]).unwrap();
        assert!(to_string(&m, "u.MDP").unwrap().contains("\nstart: 0.5 0.5\n"));
        let m = parse("states: 1\nactions: 1\nT: 0 identity\n", "one.MDP", &[]).unwrap();
        let written = to_string(&m, "one.MDP").unwrap();
        assert!(written.contains("\nstart: 1\n"), "{written}");
        same(&m, &parse(&written, "one.MDP", &[]).unwrap());
    }

    #[test]
    fn written_probabilities_are_the_stored_ones_not_sums_that_pass_one() {
        // three outcomes into the same state: 0.1 + 0.2 + 0.7 is 1.0000000000000002 when summed naively
        let mut b = MdpBuilder::new(2, 1);
        for p in [0.1, 0.2, 0.7] {
            b.outcome(0, 0, OutcomeSpec::new(1, p, 1.0));
        }
        b.outcome(1, 0, OutcomeSpec::new(0, 0.3, 0.0)).outcome(1, 0, OutcomeSpec::new(1, 0.7, 0.0));
        let m = b.build().unwrap();
        let written = to_string(&m, "d.MDP").unwrap();
        assert!(written.contains("\nT: 0 : 0 : 1 1\n"), "{written}");
        // single outcomes: the stored value itself
        assert!(written.contains("\nT: 0 : 1 : 0 0.3\nT: 0 : 1 : 1 0.7\n"), "{written}");
        let back = parse(&written, "d.MDP", &[]).unwrap();
        assert_eq!(back.outcomes(0, 0).map(|o| (o.next, o.prob)).collect::<Vec<_>>(), [(1, 1.0)]);
        // and a POMDP whose T x O products sum past 1 is written within [0, 1]
        let mut b = MdpBuilder::new(1, 1);
        for (x, p) in [0.1, 0.2, 0.7].into_iter().enumerate() {
            b.outcome(0, 0, OutcomeSpec::new(0, p, 0.0).percept(x));
        }
        b.percept_names(vec!["x".into(), "y".into(), "z".into()]);
        let written = to_string(&b.build().unwrap(), "p.POMDP").unwrap();
        assert!(written.contains("\nT: 0 : 0 : 0 1\n"), "{written}");
        assert!(parse(&written, "p.POMDP", &[]).is_ok());
    }

    #[test]
    fn tolerant_rows_are_rescaled() {
        let text = "states: 3\nactions: 1\nT: 0\n0.333333 0.333333 0.333333\n0.333333 0.333333 0.333333\n0 0 1\n";
        let m = parse(text, "x.MDP", &[]).unwrap();
        let sum: f64 = m.outcomes(0, 0).map(|o| o.prob).sum();
        assert!((sum - 1.0).abs() < 1e-12);
    }

    proptest::proptest! {
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..300)) {
            let _ = parse(&String::from_utf8_lossy(&bytes), "fuzz.POMDP", &[]);
        }

        #[test]
        fn random_tokens_never_panic(words in proptest::collection::vec(
            proptest::sample::select(vec!["T:", "O:", "R:", ":", "*", "0", "1", "0.5", "-1", "uniform", "identity",
                "reset", "start:", "start", "include:", "exclude:", "states:", "actions:", "observations:", "2",
                "a", "b", "discount:", "values:", "cost", "\n"]), 0..60)) {
            let text = format!("states: a b\nactions: 2\nobservations: 2\n{}", words.join(" "));
            let _ = parse(&text, "fuzz.POMDP", &[]);
        }
    }

    #[test]
    fn dense_expansions_past_the_outcome_cap_fail_before_building() {
        // 49 million outcomes from three short lines: refused, not built.
        let e = parse("states: 7000\nactions: 1\nT: * uniform\n", "u.mdp", &[]).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_OUTCOMES"), "{e:?}");
        assert_eq!(
            e.to_string(),
            "u.mdp: expected at most 4194304 outcomes (nonzero T x O entries), found 49000000 \
             (the cap MAX_OUTCOMES; raise it with CARROT_MAX_OUTCOMES=N)"
        );
        // the 4-line file that took 942 MB: 2828 states, 8 million outcomes
        let e = parse("discount: 0.9\nstates: 2828\nactions: 1\nT: * uniform\n", "u.mdp", &[]).unwrap_err();
        assert!(e.to_string().contains("found 7997584 (the cap MAX_OUTCOMES"), "{e}");
        // a dense T times a dense O counts every product
        let text = "states: 300\nactions: 1\nobservations: 100\nT: * uniform\nO: * uniform\n";
        let e = parse(text, "u.pomdp", &[]).unwrap_err();
        assert!(e.to_string().contains("found 9000000 (the cap"), "{e}");
        // under the cap builds
        let m = parse("states: 2000\nactions: 1\nT: * identity\n", "i.mdp", &[]).unwrap();
        assert_eq!(m.num_transitions(), 2000);
        let m = parse("states: 1000\nactions: 2\nT: * uniform\n", "u.mdp", &[]).unwrap();
        assert_eq!(m.num_transitions(), 2_000_000);
    }

    /// A file shaped like pomdp-solve's baseball (7681 states x 6 actions x
    /// 9 observations, a few successors per pair): a dense T alone would be
    /// 7681^2 x 6 x 8 bytes = 2.8 GB; stored sparsely it is what the file holds.
    /// And 200,000 states with one row each: a dense T would be 320 GB.
    #[test]
    fn large_sparse_files_are_read_sparsely() {
        let (ns, na, no) = (7681, 6, 9);
        let mut text = format!("discount: 0.95\nvalues: reward\nstates: {ns}\nactions: {na}\nobservations: {no}\n");
        text.push_str("start: 0\n");
        for a in 0..na {
            for s in 0..ns {
                let (n1, n2) = ((s + a + 1) % ns, (s * 7 + a) % ns);
                if n1 == n2 {
                    text.push_str(&format!("T: {a} : {s} : {n1} 1\n"));
                } else {
                    text.push_str(&format!("T: {a} : {s} : {n1} 0.25\nT: {a} : {s} : {n2} 0.75\n"));
                }
            }
            for n in 0..ns {
                text.push_str(&format!("O: {a} : {n} : {} 0.5\nO: {a} : {n} : {} 0.5\n", n % no, (n + 1) % no));
            }
        }
        text.push_str("R: * : * : * : * -1\nR: 0 : 5 : * : * 10\n");
        let m = parse(&text, "baseball.POMDP", &[]).unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.num_percepts()), (ns, na, Some(no)));
        let outs: Vec<_> = m.outcomes(5, 0).map(|o| (o.next, o.percept, o.prob, o.reward)).collect();
        assert_eq!(
            outs,
            [
                (6, Some(6), 0.125, 10.0),
                (6, Some(7), 0.125, 10.0),
                (35, Some(0), 0.375, 10.0),
                (35, Some(8), 0.375, 10.0)
            ]
        );
        assert_eq!(m.expected_reward(4, 1), -1.0);

        let ns = 200_000;
        let mut text = format!("states: {ns}\nactions: 1\n");
        for s in 0..ns {
            text.push_str(&format!("T: 0 : {s} : {} 1\n", (s + 1) % ns));
        }
        let m = parse(&text, "ring.MDP", &[]).unwrap();
        assert_eq!(m.num_transitions(), ns);
        assert_eq!(m.outcomes(ns - 1, 0).map(|o| o.next).collect::<Vec<_>>(), [0]);
    }

    #[test]
    fn declared_counts_cost_nothing_before_the_file_is_checked() {
        // a million of each: no names are made before the pairs are refused
        let e = parse("states: 1000000\nactions: 1000000\nobservations: 1000000\n", "n.pomdp", &[]).unwrap_err();
        assert!(e.to_string().contains("found 1000000000000 (the cap MAX_OUTCOMES"), "{e}");
        // listed names are looked up through an index, and a repeated name is still an error
        let names: Vec<String> = (0..50_000).map(|i| format!("s{i}")).collect();
        let text = format!("states: {}\nactions: go\nT: go identity\n", names.join(" "));
        assert_eq!(parse(&text, "l.mdp", &[]).unwrap().num_states(), 50_000);
        let e = parse("states: a b a\nactions: go\n", "d.mdp", &[]).unwrap_err();
        assert!(e.to_string().contains("expected a new states name"), "{e}");
    }

    #[test]
    fn a_long_line_is_tokenized_in_one_pass_with_columns_in_characters() {
        // 1,000,000 numbers on one line after a 2-state T: matrix; the error is
        // at the first number past the matrix, its column counted in characters
        let text = format!("states: 2\nactions: a\nT: a\n{}\n", vec!["0.5"; 1_000_000].join(" "));
        let e = parse(&text, "m.mdp", &[]).unwrap_err();
        assert_eq!(e.to_string(), "m.mdp:4:17: expected a T:, O: or R: entry, found \"0.5\"");
        // U+3000 is whitespace of 3 bytes: one column
        let text = "states: s0 b\nactions: a\nT:\u{3000}a : s0 : zz 1\n";
        assert_eq!(
            parse(text, "m.mdp", &[]).unwrap_err().to_string(),
            "m.mdp:3:13: expected a next state (a name, an index below 2, or *), found \"zz\""
        );
    }

    #[test]
    fn three_hundred_thousand_state_names_read_in_one_pass() {
        let names: Vec<String> = (0..300_000).map(|i| format!("s{i}")).collect();
        let text = format!("states: {}\nactions: go\nT: go identity\n", names.join(" "));
        let m = parse(&text, "l.mdp", &[]).unwrap();
        assert_eq!((m.num_states(), m.state_names()[299_999].as_str()), (300_000, "s299999"));
    }

    #[test]
    fn wildcard_work_past_the_update_cap_is_refused() {
        // 100 states x 100 actions: 1,000,000 cells of T, so 2,000,000 updates
        // are allowed; each line touches 100 x 100 rows, 201 lines are 2,010,000
        let mut text = String::from("states: 100\nactions: 100\n");
        for _ in 0..201 {
            text.push_str("T: * : * : 0 1\n");
        }
        let limits = Limits { entry_updates: 100_000, ..Limits::default() };
        assert!(parse_with(&text[..text.len() - 15], "w.mdp", &[], &limits).is_ok());
        let e = parse_with(&text, "w.mdp", &[], &limits).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_ENTRY_UPDATES"), "{e:?}");
        assert_eq!(
            e.to_string(),
            "w.mdp: expected at most 2000000 entry updates (cells touched by T, O and R entries), found 2010000 \
             (the cap MAX_ENTRY_UPDATES; raise it with CARROT_MAX_ENTRY_UPDATES=N)"
        );
    }

    #[test]
    fn the_update_cap_scales_with_the_model_so_a_large_public_file_reads() {
        // as auvNavigation2D does: `T: a : * : s' p` lines touching every
        // state, 2000 states x 4 actions: 24,000,000 updates, past the
        // 20,000,000 of the cap but within 2 per cell of T (32,000,000)
        let (ns, na) = (2000, 4);
        let mut text = format!("states: {ns}\nactions: {na}\nT: * uniform\n");
        for a in 0..na {
            for n in 0..ns * 3 / 4 {
                text.push_str(&format!("T: {a} : * : {n} 0\n"));
            }
            text.push_str(&format!("T: {a} : * : * 0\n"));
            for n in 0..ns * 3 / 4 {
                text.push_str(&format!("T: {a} : * : {n} 0\n"));
            }
            text.push_str(&format!("T: {a} : * : 0 1\n"));
        }
        let m = parse_with(&text, "auv.mdp", &[], &Limits::default()).unwrap();
        assert_eq!(m.num_transitions(), ns * na);
        // the rows hold 2 x 1500 entries at most: a cap below that refuses the file
        let tight = Limits { entry_updates: 1_000_000, ..Limits::default() };
        let e = parse_with(&text, "auv.mdp", &[], &tight).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_ENTRY_UPDATES"), "{e}");
    }

    #[test]
    fn entries_held_stay_within_the_cap_whatever_the_model_size() {
        // every line sets a new next state in all 1000 rows: the updates are
        // within 2 per cell, but the rows would hold 1000 x 1000 entries
        let mut text = String::from("states: 1000\nactions: 1\n");
        for n in 0..1000 {
            text.push_str(&format!("T: * : * : {n} 0.001\n"));
        }
        let limits = Limits { entry_updates: 100_000, ..Limits::default() };
        let e = parse_with(&text, "w.mdp", &[], &limits).unwrap_err();
        assert!(matches!(&e.kind, ErrorKind::Limit(l) if l.name == "MAX_ENTRY_UPDATES" && l.limit == 100_000), "{e}");
    }

    #[test]
    fn later_entries_overwrite_earlier_ones_in_sparse_rows() {
        let text = "states: 3\nactions: 1\nT: 0 : 0 uniform\nT: 0 : 0 : 1 0\nT: 0 : 0 : 2 0.6666666666666667\n\
                    T: 0 : 1 : 2 0.5\nT: 0 : 1 : 0 0.5\nT: 0 : 1 : 2 0.5\nT: 0 : 2 : * 0.5\nT: 0 : 2 : 1 0\n";
        let m = parse(text, "o.mdp", &[]).unwrap();
        let row = |s| m.outcomes(s, 0).map(|o| (o.next, o.prob)).collect::<Vec<_>>();
        assert_eq!(row(0), [(0, 1.0 / 3.0), (2, 0.6666666666666667)]);
        assert_eq!(row(1), [(0, 0.5), (2, 0.5)]);
        assert_eq!(row(2), [(0, 0.5), (2, 0.5)]);
    }
}
