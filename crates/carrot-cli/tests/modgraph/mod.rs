//! The module graph of a crate, read from its sources: which file's code
//! names an item of which other file, with `crate::` re-exports resolved to
//! the module that defines the name.
//!
//! How a path is resolved: the sources are stripped of comments, string and
//! character literals and `#[cfg(test)]` items, then every `use` tree and
//! every path in code that starts with `crate`, `super`, `self`, a child
//! module's name or a name a `use` bound is followed segment by segment.
//! A segment that names a submodule (a file or an inline `mod x { .. }`)
//! descends into it; the first that does not is an item's name, looked up in
//! the module reached: defined there (`fn`, `struct`, `enum`, `trait`,
//! `type`, `const`, `static`, `union`, `macro_rules!`), it belongs to that
//! module; bound there by a `use` (`pub use` or private, with `as`, `self`
//! and braces), the binding is followed in turn, from the module that wrote
//! it, so `crate::EnvsError` written in `drone/mod.rs` ends at `error.rs`
//! through `lib.rs` and `registry.rs`; imported by a glob (`use x::*`), the
//! glob's module is searched. A name found nowhere (made by a macro) stays
//! with the module reached.
//!
//! A module's edges to its own submodules are left out: a parent declares
//! its children and is their face, and a child naming its parent's items
//! (`super::Drone`) is the usual shape of one module split into files, not
//! a circle between two.

#![allow(dead_code)] // each test binary uses its own subset

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

/// One module: a file, or an inline `mod x { .. }` inside one.
#[derive(Debug, Default)]
struct Module {
    file: String,
    path: Vec<String>,
    children: HashMap<String, usize>,
    defs: HashSet<String>,
    /// name -> (the path it stands for, relative to this module)
    bindings: HashMap<String, Vec<String>>,
    globs: Vec<Vec<String>>,
    /// paths this module's code names (use trees and paths in code)
    refs: Vec<Vec<String>>,
}

/// A crate's modules.
pub struct Graph {
    modules: Vec<Module>,
}

/// An edge between two files, with one path that makes it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Edge {
    pub from: String,
    pub to: String,
    pub via: String,
}

/// The source text with comments, string and character literals blanked.
fn strip(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c == 'r' && (next == Some('#') || next == Some('"')) && !prev_is_ident(&b, i) {
            // raw string r#"..."#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' {
            // a character literal, or a lifetime
            if next == Some('\\') {
                i += 2;
                while i < b.len() && b[i] != '\'' {
                    i += 1;
                }
                i += 1;
                out.push_str("' '");
            } else if b.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push_str("' '");
            } else {
                out.push(c);
                i += 1;
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn prev_is_ident(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    Path, // ::
    Punct(char),
}

fn tokens(text: &str) -> Vec<Tok> {
    let b: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_alphanumeric() || b[i] == '_') {
                i += 1;
            }
            let word: String = b[start..i].iter().collect();
            // r#ident
            out.push(Tok::Ident(word));
        } else if c == ':' && b.get(i + 1) == Some(&':') {
            out.push(Tok::Path);
            i += 2;
        } else if c.is_whitespace() || c.is_ascii_digit() {
            i += 1;
        } else {
            out.push(Tok::Punct(c));
            i += 1;
        }
    }
    out
}

/// The tokens without `#[cfg(test)]` items.
fn without_test_items(t: Vec<Tok>) -> Vec<Tok> {
    let mut out = Vec::with_capacity(t.len());
    let mut i = 0;
    let is = |i: usize, tok: Tok| t.get(i) == Some(&tok);
    while i < t.len() {
        let cfg_test = is(i, Tok::Punct('#'))
            && is(i + 1, Tok::Punct('['))
            && is(i + 2, Tok::Ident("cfg".into()))
            && is(i + 3, Tok::Punct('('))
            && is(i + 4, Tok::Ident("test".into()))
            && is(i + 5, Tok::Punct(')'))
            && is(i + 6, Tok::Punct(']'));
        if !cfg_test {
            out.push(t[i].clone());
            i += 1;
            continue;
        }
        // skip to the item's end: its `;` or its balanced `{ .. }`
        i += 7;
        while i < t.len() && t[i] != Tok::Punct(';') && t[i] != Tok::Punct('{') {
            i += 1;
        }
        if t.get(i) == Some(&Tok::Punct('{')) {
            let mut depth = 0;
            while i < t.len() {
                match t[i] {
                    Tok::Punct('{') => depth += 1,
                    Tok::Punct('}') => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                i += 1;
            }
        }
        i += 1;
    }
    out
}

const DEF_KEYWORDS: [&str; 8] = ["fn", "struct", "enum", "trait", "type", "const", "static", "union"];

/// A `use` tree from `t[*i]` to its `;`: each leaf as (path, bound name or
/// `None` for a glob).
fn use_tree(t: &[Tok], i: &mut usize, prefix: Vec<String>, out: &mut Vec<(Vec<String>, Option<String>)>) {
    let mut path = prefix;
    loop {
        match t.get(*i) {
            Some(Tok::Path) => *i += 1,
            Some(Tok::Ident(w)) => {
                let w = w.clone();
                *i += 1;
                if t.get(*i) == Some(&Tok::Path) {
                    path.push(w);
                    continue;
                }
                // a leaf: `name`, `name as alias`, or `self`
                let mut bound = if w == "self" { path.last().cloned().unwrap_or_default() } else { w.clone() };
                if w != "self" {
                    path.push(w);
                }
                if t.get(*i) == Some(&Tok::Ident("as".into())) {
                    if let Some(Tok::Ident(alias)) = t.get(*i + 1) {
                        bound = alias.clone();
                    }
                    *i += 2;
                }
                out.push((path, Some(bound)));
                return;
            }
            Some(Tok::Punct('*')) => {
                *i += 1;
                out.push((path, None));
                return;
            }
            Some(Tok::Punct('{')) => {
                *i += 1;
                loop {
                    match t.get(*i) {
                        Some(Tok::Punct('}')) => {
                            *i += 1;
                            return;
                        }
                        Some(Tok::Punct(',')) => *i += 1,
                        None => return,
                        _ => use_tree(t, i, path.clone(), out),
                    }
                }
            }
            _ => return,
        }
    }
}

impl Graph {
    /// The graph of one crate from its `src/` files, given as (path relative
    /// to `src/`, text): `lib.rs` or `main.rs` is the root, `a.rs` and
    /// `a/mod.rs` are module `a`, `a/b.rs` is `a::b`.
    pub fn of(files: &[(String, String)]) -> Graph {
        let mut g = Graph { modules: Vec::new() };
        let mut file_modules: Vec<(Vec<String>, usize)> = Vec::new();
        for (rel, text) in files {
            if rel.starts_with("bin/") {
                continue;
            }
            let mut path: Vec<String> = rel.trim_end_matches(".rs").split('/').map(str::to_string).collect();
            if matches!(path.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                path.pop();
            }
            let idx = g.read_file(rel, path.clone(), text);
            file_modules.push((path, idx));
        }
        // file modules are children of the module one segment up
        for (path, idx) in &file_modules {
            if let Some((last, parent)) = path.split_last() {
                if let Some(p) = g.modules.iter().position(|m| m.path == parent) {
                    g.modules[p].children.insert(last.clone(), *idx);
                }
            }
        }
        g
    }

    fn read_file(&mut self, rel: &str, path: Vec<String>, text: &str) -> usize {
        let t = without_test_items(tokens(&strip(text)));
        let root = self.modules.len();
        self.modules.push(Module { file: rel.to_string(), path: path.clone(), ..Default::default() });
        // (module index, brace depth of its body)
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        let mut depth = 0usize;
        let mut i = 0;
        while i < t.len() {
            let (m, body) = *stack.last().unwrap_or(&(root, 0));
            match &t[i] {
                Tok::Punct('{') => {
                    depth += 1;
                    i += 1;
                }
                Tok::Punct('}') => {
                    depth = depth.saturating_sub(1);
                    if stack.len() > 1 && depth < body {
                        stack.pop();
                    }
                    i += 1;
                }
                Tok::Ident(w) if w == "mod" && depth == body => {
                    if let Some(Tok::Ident(name)) = t.get(i + 1) {
                        if t.get(i + 2) == Some(&Tok::Punct('{')) {
                            let mut p = self.modules[m].path.clone();
                            p.push(name.clone());
                            let child = self.modules.len();
                            self.modules.push(Module { file: rel.to_string(), path: p, ..Default::default() });
                            self.modules[m].children.insert(name.clone(), child);
                            depth += 1;
                            stack.push((child, depth));
                            i += 3;
                            continue;
                        }
                    }
                    i += 1;
                }
                Tok::Ident(w) if w == "use" => {
                    i += 1;
                    let mut leaves = Vec::new();
                    use_tree(&t, &mut i, Vec::new(), &mut leaves);
                    for (p, bound) in leaves {
                        if depth == body {
                            match bound {
                                Some(name) => {
                                    self.modules[m].bindings.insert(name, p.clone());
                                }
                                None => self.modules[m].globs.push(p.clone()),
                            }
                        }
                        self.modules[m].refs.push(p);
                    }
                }
                Tok::Ident(w) if w == "macro_rules" && depth == body => {
                    if let (Some(Tok::Punct('!')), Some(Tok::Ident(name))) = (t.get(i + 1), t.get(i + 2)) {
                        self.modules[m].defs.insert(name.clone());
                    }
                    i += 1;
                }
                Tok::Ident(w) if DEF_KEYWORDS.contains(&w.as_str()) && depth == body => {
                    if let Some(Tok::Ident(name)) = t.get(i + 1) {
                        if !DEF_KEYWORDS.contains(&name.as_str()) && name != "mut" {
                            self.modules[m].defs.insert(name.clone());
                        }
                    }
                    i += 1;
                }
                Tok::Ident(w) if t.get(i + 1) == Some(&Tok::Path) && (i == 0 || t[i - 1] != Tok::Path) => {
                    // a path in code: `a::b::c`
                    let mut p = vec![w.clone()];
                    let mut j = i + 1;
                    while t.get(j) == Some(&Tok::Path) {
                        match t.get(j + 1) {
                            Some(Tok::Ident(s)) => {
                                p.push(s.clone());
                                j += 2;
                            }
                            _ => break,
                        }
                    }
                    self.modules[m].refs.push(p);
                    i = j;
                }
                _ => i += 1,
            }
        }
        root
    }

    fn parent(&self, m: usize) -> Option<usize> {
        let path = &self.modules[m].path;
        let (_, up) = path.split_last()?;
        self.modules.iter().position(|x| x.path == up)
    }

    fn root(&self) -> Option<usize> {
        self.modules.iter().position(|x| x.path.is_empty())
    }

    /// The module that defines what `path` names, read from module `from`
    /// (`None` for a path into another crate).
    fn resolve(&self, from: usize, path: &[String], hops: usize) -> Option<usize> {
        if hops > 32 {
            return None;
        }
        let (first, _) = path.split_first()?;
        let (mut m, rest) = match first.as_str() {
            "crate" => (self.root()?, &path[1..]),
            "self" => (from, &path[1..]),
            "super" => {
                let mut m = self.parent(from)?;
                let mut k = 1;
                while path.get(k).map(String::as_str) == Some("super") {
                    m = self.parent(m)?;
                    k += 1;
                }
                (m, &path[k..])
            }
            name if self.modules[from].children.contains_key(name) => (from, path),
            name if self.modules[from].bindings.contains_key(name) => {
                let bound = &self.modules[from].bindings[name];
                if bound.as_slice() == path {
                    return None;
                }
                let mut p = bound.clone();
                p.extend_from_slice(&path[1..]);
                return self.resolve(from, &p, hops + 1);
            }
            _ => return None,
        };
        for (k, seg) in rest.iter().enumerate() {
            if let Some(&child) = self.modules[m].children.get(seg) {
                m = child;
                continue;
            }
            let _ = k;
            return Some(self.item(m, seg, hops).unwrap_or(m));
        }
        Some(m)
    }

    /// The module that defines `name` as seen from module `m`.
    fn item(&self, m: usize, name: &str, hops: usize) -> Option<usize> {
        if hops > 32 {
            return None;
        }
        let module = &self.modules[m];
        if module.defs.contains(name) {
            return Some(m);
        }
        if let Some(bound) = module.bindings.get(name) {
            return self.resolve(m, bound, hops + 1);
        }
        for glob in &module.globs {
            if let Some(g) = self.resolve(m, glob, hops + 1) {
                if g != m {
                    if let Some(found) = self.item(g, name, hops + 1) {
                        return Some(found);
                    }
                }
            }
        }
        None
    }

    fn is_within(&self, inner: usize, outer: usize) -> bool {
        self.modules[inner].path.starts_with(&self.modules[outer].path)
    }

    /// The edges between files, one path each, without a module's edges into
    /// its own submodules.
    pub fn edges(&self) -> Vec<Edge> {
        let mut seen: BTreeMap<(String, String), String> = BTreeMap::new();
        for (m, module) in self.modules.iter().enumerate() {
            for r in &module.refs {
                let Some(to) = self.resolve(m, r, 0) else { continue };
                let target = &self.modules[to];
                if target.file == module.file || self.is_within(to, m) {
                    continue;
                }
                seen.entry((module.file.clone(), target.file.clone())).or_insert_with(|| r.join("::"));
            }
        }
        seen.into_iter().map(|((from, to), via)| Edge { from, to, via }).collect()
    }

    /// The circles: each a set of files that reach each other, with the
    /// edges among them.
    pub fn circles(&self) -> Vec<Vec<Edge>> {
        let edges = self.edges();
        let files: BTreeSet<&str> = edges.iter().flat_map(|e| [e.from.as_str(), e.to.as_str()]).collect();
        let reach = |a: &str| -> BTreeSet<String> {
            let mut seen = BTreeSet::new();
            let mut todo = vec![a.to_string()];
            while let Some(f) = todo.pop() {
                for e in edges.iter().filter(|e| e.from == f) {
                    if seen.insert(e.to.clone()) {
                        todo.push(e.to.clone());
                    }
                }
            }
            seen
        };
        let reaches: BTreeMap<&str, BTreeSet<String>> = files.iter().map(|f| (*f, reach(f))).collect();
        let mut done: BTreeSet<String> = BTreeSet::new();
        let mut out = Vec::new();
        for f in &files {
            if done.contains(*f) || !reaches[f].contains(*f) {
                continue;
            }
            let group: BTreeSet<String> =
                reaches[f].iter().filter(|g| reaches[g.as_str()].contains(*f)).cloned().collect();
            done.extend(group.iter().cloned());
            out.push(edges.iter().filter(|e| group.contains(&e.from) && group.contains(&e.to)).cloned().collect());
        }
        out
    }
}

/// The tokens of `text`'s code outside `#[cfg(test)]` items, comments and
/// literals: identifiers, `::` and single punctuation characters.
pub fn code_tokens(text: &str) -> Vec<String> {
    without_test_items(tokens(&strip(text)))
        .into_iter()
        .map(|t| match t {
            Tok::Ident(w) => w,
            Tok::Path => "::".to_string(),
            Tok::Punct(c) => c.to_string(),
        })
        .collect()
}

/// The paths (`a::b::c`) of `text`'s code outside `#[cfg(test)]` items.
pub fn code_paths(text: &str) -> Vec<String> {
    let t = code_tokens(text);
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        let ident = |s: &str| s.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_');
        if ident(&t[i]) && t.get(i + 1).map(String::as_str) == Some("::") && (i == 0 || t[i - 1] != "::") {
            let mut p = t[i].clone();
            let mut j = i + 1;
            while t.get(j).map(String::as_str) == Some("::") && t.get(j + 1).is_some_and(|s| ident(s)) {
                p.push_str("::");
                p.push_str(&t[j + 1]);
                j += 2;
            }
            out.push(p);
            i = j;
        } else {
            i += 1;
        }
    }
    out
}
