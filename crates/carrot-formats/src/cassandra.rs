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
//! A file may expand to at most [`MAX_OUTCOMES`] outcomes (`T: * uniform`
//! over 7000 states would be 49 million).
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

/// pomdp-solve's tolerance on the sum of a probability row.
pub const ROW_TOLERANCE: f64 = 1e-5;

/// Largest number of states, actions or observations the reader accepts.
pub const MAX_COUNT: usize = 1_000_000;

/// Largest number of dense T and O entries the reader allocates.
pub const MAX_ENTRIES: usize = 50_000_000;

/// Largest number of outcomes (nonzero `T * O` products) a file may expand
/// to: `T: * uniform` over a few thousand states, or a dense T times a dense
/// O, would otherwise make a file of a few lines build a model of gigabytes.
pub const MAX_OUTCOMES: usize = 8_000_000;

#[derive(Debug, Clone)]
struct Token<'a> {
    text: &'a str,
    line: usize,
    col: usize,
}

fn tokenize<'a>(text: &'a str, terminal_comments: &mut Vec<(String, usize, usize)>) -> Vec<Token<'a>> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let (body, comment) = match line.find('#') {
            Some(k) => (&line[..k], Some(&line[k..])),
            None => (line, None),
        };
        if let Some(c) = comment {
            if let Some(rest) = c.strip_prefix("# terminal:") {
                let base = line.len() - rest.len();
                for (off, word) in split_words(rest) {
                    let col = line[..base + off].chars().count() + 1;
                    terminal_comments.push((word.to_string(), i + 1, col));
                }
            }
        }
        for (off, word) in split_words(body) {
            // ':' is a token of its own.
            let mut start = 0;
            for (j, ch) in word.char_indices() {
                if ch == ':' {
                    if j > start {
                        out.push(tok(line, i, off + start, &word[start..j]));
                    }
                    out.push(tok(line, i, off + j, ":"));
                    start = j + 1;
                }
            }
            if start < word.len() {
                out.push(tok(line, i, off + start, &word[start..]));
            }
        }
    }
    out
}

fn tok<'a>(line: &'a str, i: usize, byte: usize, text: &'a str) -> Token<'a> {
    Token { text, line: i + 1, col: line[..byte].chars().count() + 1 }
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
    toks: Vec<Token<'a>>,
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
    fn peek(&self) -> Option<&Token<'a>> {
        self.toks.get(self.pos)
    }
    fn peek_text(&self, k: usize) -> Option<&'a str> {
        self.toks.get(self.pos + k).map(|t| t.text)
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
        let t = self.toks.get(self.pos).cloned();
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
    fn reference(&mut self, names: &[String], what: &str) -> Result<Ref, FormatError> {
        let bad = |p: &Self| p.expected(&format!("{what} (a name, an index below {}, or *)", names.len()));
        let Some(t) = self.peek() else { return Err(bad(self)) };
        let r = if t.text == "*" {
            Ref::All
        } else if let Ok(i) = t.text.parse::<usize>() {
            if i >= names.len() {
                return Err(bad(self));
            }
            Ref::One(i)
        } else if let Some(i) = names.iter().position(|n| n == t.text) {
            Ref::One(i)
        } else {
            return Err(bad(self));
        };
        self.pos += 1;
        Ok(r)
    }
    /// `N` or a list of names, after `states:` and the like.
    fn names(&mut self, what: &str) -> Result<Vec<String>, FormatError> {
        if let Some(t) = self.peek() {
            if let Ok(n) = t.text.parse::<usize>() {
                if n == 0 || n > MAX_COUNT {
                    return Err(self.expected(&format!("a number of {what} from 1 to {MAX_COUNT}")));
                }
                self.pos += 1;
                return Ok((0..n).map(|i| i.to_string()).collect());
            }
        }
        let mut v: Vec<String> = Vec::new();
        while let Some(t) = self.peek() {
            if !is_ident(t.text) || self.peek_text(1) == Some(":") || is_start_keyword(self, 0) {
                break;
            }
            if v.iter().any(|n| n == t.text) {
                return Err(self.expected(&format!("a new {what} name")));
            }
            v.push(t.text.to_string());
            self.pos += 1;
        }
        if v.is_empty() {
            return Err(self.expected(&format!("a number of {what} or their names")));
        }
        Ok(v)
    }
}

fn is_start_keyword(p: &Parser<'_>, k: usize) -> bool {
    p.peek_text(k) == Some("start") && matches!(p.peek_text(k + 1), Some("include") | Some("exclude"))
}

/// Read a `.POMDP` or `.MDP` text; `file` names it in errors. `terminal`
/// names the states to treat as terminal (names or indices).
pub fn parse(text: &str, file: &str, terminal: &[String]) -> Result<Mdp, FormatError> {
    let mut comment_terminals = Vec::new();
    let toks = tokenize(text, &mut comment_terminals);
    let lines = text.lines().count().max(1);
    let eof = (lines, text.lines().last().map_or(0, |l| l.chars().count()) + 1);
    let mut p = Parser { file, toks, pos: 0, eof };

    // Preamble.
    let mut discount = None;
    let mut cost = false;
    let mut states: Option<Vec<String>> = None;
    let mut actions: Option<Vec<String>> = None;
    let mut observations: Option<Vec<String>> = None;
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
    let obs = observations.unwrap_or_else(|| vec!["*".to_string()]);
    let (ns, na, no) = (states.len(), actions.len(), obs.len());
    let too_large = ns.checked_mul(ns).and_then(|x| x.checked_mul(na)).is_none_or(|x| x > MAX_ENTRIES)
        || ns.checked_mul(no).and_then(|x| x.checked_mul(na)).is_none_or(|x| x > MAX_ENTRIES);
    if too_large {
        return Err(FormatError::whole_file(
            ErrorKind::Unsupported,
            file,
            format!("{ns} states x {na} actions x {no} observations is too large for the dense reader"),
        ));
    }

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
                    || (t.text != "*" && t.text.parse::<usize>().is_err() && !states.contains(&t.text.to_string()))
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
                Some(t) if states.iter().any(|n| n == t) => {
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

    // Entries.
    let mut t = vec![0.0f64; na * ns * ns];
    let mut o = vec![0.0f64; if pomdp { na * ns * no } else { 0 }];
    let mut rules: Vec<RewardRule> = Vec::new();
    let ti = |a: usize, s: usize, n: usize| (a * ns + s) * ns + n;
    let oi = |a: usize, n: usize, x: usize| (a * ns + n) * no + x;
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
        match kind {
            "T" => {
                if p.peek_text(0) == Some(":") {
                    p.pos += 1;
                    let s = p.reference(&states, "a state")?;
                    if p.peek_text(0) == Some(":") {
                        p.pos += 1;
                        let n = p.reference(&states, "a next state")?;
                        let v = p.number("a probability")?;
                        check_prob(&p, v)?;
                        for a in a.range(na) {
                            for s in s.range(ns) {
                                for n in n.range(ns) {
                                    t[ti(a, s, n)] = v;
                                }
                            }
                        }
                    } else {
                        let row: Vec<f64> = match p.peek_text(0) {
                            Some("uniform") => {
                                p.pos += 1;
                                vec![1.0 / ns as f64; ns]
                            }
                            Some("reset") => {
                                p.pos += 1;
                                start.clone()
                            }
                            _ => probs(&mut p, ns)?,
                        };
                        for a in a.range(na) {
                            for s in s.range(ns) {
                                t[ti(a, s, 0)..ti(a, s, 0) + ns].copy_from_slice(&row);
                            }
                        }
                    }
                } else {
                    let m: Vec<f64> = match p.peek_text(0) {
                        Some("uniform") => {
                            p.pos += 1;
                            vec![1.0 / ns as f64; ns * ns]
                        }
                        Some("identity") => {
                            p.pos += 1;
                            (0..ns * ns).map(|i| if i / ns == i % ns { 1.0 } else { 0.0 }).collect()
                        }
                        _ => probs(&mut p, ns * ns)?,
                    };
                    for a in a.range(na) {
                        t[ti(a, 0, 0)..ti(a, 0, 0) + ns * ns].copy_from_slice(&m);
                    }
                }
            }
            "O" => {
                if p.peek_text(0) == Some(":") {
                    p.pos += 1;
                    let n = p.reference(&states, "a next state")?;
                    if p.peek_text(0) == Some(":") {
                        p.pos += 1;
                        let x = p.reference(&obs, "an observation")?;
                        let v = p.number("a probability")?;
                        check_prob(&p, v)?;
                        for a in a.range(na) {
                            for n in n.range(ns) {
                                for x in x.range(no) {
                                    o[oi(a, n, x)] = v;
                                }
                            }
                        }
                    } else {
                        let row = if p.peek_text(0) == Some("uniform") {
                            p.pos += 1;
                            vec![1.0 / no as f64; no]
                        } else {
                            probs(&mut p, no)?
                        };
                        for a in a.range(na) {
                            for n in n.range(ns) {
                                o[oi(a, n, 0)..oi(a, n, 0) + no].copy_from_slice(&row);
                            }
                        }
                    }
                } else {
                    let m = if p.peek_text(0) == Some("uniform") {
                        p.pos += 1;
                        vec![1.0 / no as f64; ns * no]
                    } else {
                        probs(&mut p, ns * no)?
                    };
                    for a in a.range(na) {
                        o[oi(a, 0, 0)..oi(a, 0, 0) + ns * no].copy_from_slice(&m);
                    }
                }
            }
            _ => {
                // R: a [: s [: s' [: o]]] values
                let mut refs = Vec::new();
                while refs.len() < 3 && p.peek_text(0) == Some(":") {
                    p.pos += 1;
                    match refs.len() {
                        0 => refs.push(p.reference(&states, "a state")?),
                        1 => refs.push(p.reference(&states, "a next state")?),
                        _ => refs.push(if pomdp { p.reference(&obs, "an observation")? } else { star(&mut p)? }),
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
                            rules.push(RewardRule {
                                a,
                                s: Ref::One(k / ns),
                                next: Ref::One(k % ns),
                                o: Ref::All,
                                value: sign * v,
                            });
                        }
                    }
                }
            }
        }
    }

    // Rows must be distributions.
    for a in 0..na {
        for s in 0..ns {
            let row = &mut t[ti(a, s, 0)..ti(a, s, 0) + ns];
            normalize(row, file, || format!("T: {} : {}", actions[a], states[s]))?;
        }
        if pomdp {
            for n in 0..ns {
                let row = &mut o[oi(a, n, 0)..oi(a, n, 0) + no];
                normalize(row, file, || format!("O: {} : {}", actions[a], states[n]))?;
            }
        }
    }

    // Count the outcomes before building them: each nonzero T entry gives
    // one outcome per nonzero O entry of its (action, next state).
    let o_nonzero: Vec<usize> = if pomdp {
        o.chunks_exact(no).map(|row| row.iter().filter(|&&x| x > 0.0).count()).collect()
    } else {
        Vec::new()
    };
    let mut outcomes = 0usize;
    for a in 0..na {
        for s in 0..ns {
            for n in 0..ns {
                if t[ti(a, s, n)] > 0.0 {
                    outcomes += if pomdp { o_nonzero[a * ns + n] } else { 1 };
                }
            }
        }
    }
    if outcomes > MAX_OUTCOMES {
        return Err(FormatError::whole_file(
            ErrorKind::Unsupported,
            file,
            format!("expected at most {MAX_OUTCOMES} outcomes (nonzero T x O entries), found {outcomes}"),
        ));
    }

    let mut b = MdpBuilder::new(ns, na);
    b.name(file);
    let mut rewards = RewardTable::new(&rules, ns, if pomdp { no } else { 1 });
    for s in 0..ns {
        for a in 0..na {
            let r = rewards.fill(&rules, a, s);
            for n in 0..ns {
                let tp = t[ti(a, s, n)];
                if tp <= 0.0 {
                    continue;
                }
                if pomdp {
                    for x in 0..no {
                        let op = o[oi(a, n, x)];
                        if op > 0.0 {
                            b.outcome(s, a, OutcomeSpec::new(n, tp * op, r[n * no + x]).percept(x));
                        }
                    }
                } else {
                    b.outcome(s, a, OutcomeSpec::new(n, tp, r[n]));
                }
            }
        }
    }
    let named = comment_terminals.iter().map(|(n, l, c)| (n.as_str(), Some((*l, *c))));
    for (name, line) in named.chain(terminal.iter().map(|n| (n.as_str(), None))) {
        let idx = states.iter().position(|s| s == name).or_else(|| name.parse::<usize>().ok().filter(|&i| i < ns));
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
    b.state_names(states);
    b.action_names(actions);
    if pomdp {
        b.percept_names(obs);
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

fn check_prob(p: &Parser<'_>, v: f64) -> Result<(), FormatError> {
    if (0.0..=1.0).contains(&v) {
        return Ok(());
    }
    let t = &p.toks[p.pos - 1];
    Err(FormatError::expected(p.file, t.line, t.col, "a probability in [0, 1]", &quoted(t.text)))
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

fn normalize(row: &mut [f64], file: &str, what: impl Fn() -> String) -> Result<(), FormatError> {
    let sum: f64 = row.iter().sum();
    if (sum - 1.0).abs() > ROW_TOLERANCE {
        return Err(FormatError::whole_file(
            ErrorKind::Invalid,
            file,
            format!("{} sums to {sum}, expected 1 (within 1e-5)", what()),
        ));
    }
    if (sum - 1.0).abs() > carrot_core::PROBABILITY_TOLERANCE {
        row.iter_mut().for_each(|x| *x /= sum);
    }
    Ok(())
}

/// R(a, s, ., .) as a dense table over (next state, observation), built by
/// applying the matching rules in file order, so the last matching rule wins.
/// Rules are bucketed by the state they name, so filling one (a, s) touches
/// only the rules that can match it and the cells each one names.
struct RewardTable {
    by_state: Vec<Vec<usize>>,
    any_state: Vec<usize>,
    cells: Vec<f64>,
    ns: usize,
    no: usize,
}

impl RewardTable {
    fn new(rules: &[RewardRule], ns: usize, no: usize) -> RewardTable {
        let mut by_state = vec![Vec::new(); ns];
        let mut any_state = Vec::new();
        for (i, r) in rules.iter().enumerate() {
            match r.s {
                Ref::One(s) if s < ns => by_state[s].push(i),
                Ref::One(_) => {}
                Ref::All => any_state.push(i),
            }
        }
        RewardTable { by_state, any_state, cells: vec![0.0; ns * no], ns, no }
    }

    /// The rewards of (a, s), indexed `next * no + observation`.
    fn fill(&mut self, rules: &[RewardRule], a: usize, s: usize) -> &[f64] {
        self.cells.fill(0.0);
        let (mut i, mut j) = (0, 0);
        let (one, all) = (&self.by_state[s], &self.any_state);
        // merge the two index lists to apply the rules in file order
        while i < one.len() || j < all.len() {
            let k = if j >= all.len() || (i < one.len() && one[i] < all[j]) {
                i += 1;
                one[i - 1]
            } else {
                j += 1;
                all[j - 1]
            };
            let r = &rules[k];
            if !r.a.matches(a) {
                continue;
            }
            // (an observation index past `no` matches nothing: MDP mode has one)
            for n in r.next.range(self.ns).filter(|&n| n < self.ns) {
                for x in r.o.range(self.no).filter(|&x| x < self.no) {
                    self.cells[n * self.no + x] = r.value;
                }
            }
        }
        &self.cells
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
/// averaged by probability. Output texts, the time limit and per-outcome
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
    out.push_str("start:");
    for p in mdp.start_dense() {
        out.push_str(&format!(" {p}"));
    }
    out.push('\n');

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
            // Merge outcomes by (s', o).
            let mut merged: Vec<(usize, usize, f64, f64)> = Vec::new();
            for oc in mdp.outcomes(s, a) {
                let x = oc.percept.unwrap_or(0);
                match merged.iter_mut().find(|m| m.0 == oc.next && m.1 == x) {
                    Some(m) => {
                        m.3 = (m.3 * m.2 + oc.reward * oc.prob) / (m.2 + oc.prob);
                        m.2 += oc.prob;
                    }
                    None => merged.push((oc.next, x, oc.prob, oc.reward)),
                }
            }
            let mut tsum = vec![0.0; ns];
            for m in &merged {
                tsum[m.0] += m.2;
            }
            for (n, &tp) in tsum.iter().enumerate() {
                if tp > 0.0 {
                    body.push_str(&format!("T: {} : {} : {} {}\n", an[a], sn[s], sn[n], tp));
                }
            }
            if pomdp {
                for (n, &tn) in tsum.iter().enumerate() {
                    if tn <= 0.0 {
                        continue;
                    }
                    let row: Vec<f64> = (0..no)
                        .map(|x| merged.iter().filter(|m| m.0 == n && m.1 == x).map(|m| m.2).sum::<f64>() / tn)
                        .collect();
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
            }
            for &(n, x, _, r) in &merged {
                if r != 0.0 {
                    let o = if pomdp { on[x].as_str() } else { "*" };
                    rewards.push_str(&format!("R: {} : {} : {} : {} {}\n", an[a], sn[s], sn[n], o, r));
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
        assert!(e.to_string().contains("too large"), "{e}");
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
    fn dense_expansions_past_the_outcome_limit_fail_before_building() {
        // 49 million outcomes from three short lines: refused, not built.
        let e = parse("states: 7000\nactions: 1\nT: * uniform\n", "u.mdp", &[]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Unsupported);
        assert_eq!(e.to_string(), "u.mdp: expected at most 8000000 outcomes (nonzero T x O entries), found 49000000");
        // a dense T times a dense O counts every product
        let text = "states: 300\nactions: 1\nobservations: 100\nT: * uniform\nO: * uniform\n";
        let e = parse(text, "u.pomdp", &[]).unwrap_err();
        assert!(e.to_string().ends_with("found 9000000"), "{e}");
        // just under the limit builds
        let m = parse("states: 2000\nactions: 1\nT: * identity\n", "i.mdp", &[]).unwrap();
        assert_eq!(m.num_transitions(), 2000);
    }
}
