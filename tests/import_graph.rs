//! Dependencies point one way: no module of the library (graspd's `src/`, the agent's
//! `clients/agent/src/`) imports a module that, directly or through others, imports it.
//!
//! The graph is read from the source text with a small hand-written lexer (comments, strings and
//! character literals skipped, lifetimes told apart from characters), so it needs nothing beyond std
//! and runs in milliseconds. One node per file module (`overlay::layers`, `stereo`, ...); an edge
//! A -> B where A's code names an item of B: every leaf of a `use` tree (braces, `self`, globs,
//! `crate::`, `super::`, `self::` and child-module-relative paths) and every path written inline in
//! code (`crate::stereo::Vec3`, `super::serial::lines_of_port`, `hull::WrenchPlane`), each resolved to
//! the deepest module it reaches (`crate::closure::Contact` lands on `closure`, the module that
//! declares or re-exports the name: that file is what the path depends on).
//!
//! What counts:
//! - A parent and its own children are one module built from parts: the edges from a module to its
//!   descendants (`mod x;`, `pub use x::Y`, calling a child's functions) are structure, not
//!   dependencies, and are left out; the edges from a child to its ancestors (`use super::Item`,
//!   the shared types a parent declares for its parts) are kept. So a parent may orchestrate its
//!   children while they use its types, but a child that reaches out to another module which
//!   reaches back into the child (or its parent's items) closes a cycle.
//! - Test code is not the library: `#[cfg(test)]` items (`mod tests { .. }`, `#[cfg(test)] mod x;`
//!   and the file it names, test-only `use`s and functions) and every `tests.rs` are left out, as is
//!   `main.rs` (a binary crate of its own, which sees the library only through its public paths).
//!   Code behind a feature (`#[cfg(feature = "serial")]`) is library code and counts.
//! - Layering: the same graph with every node merged into its top-level module (`stereo::census` and
//!   `stereo::sgm` into `stereo`) must be acyclic too; there an edge is any reference between
//!   different top-level modules (a `stereo::x` that imports `grasps` and a `grasps` that imports
//!   `stereo::y` make a cycle of layers even though no file imports its own importer).
//!
//! Every cycle found fails the test, named with the file and line of each edge on it.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// The crates whose library modules are checked: (name, source folder relative to the workspace).
const CRATES: &[(&str, &str)] = &[("graspd", "src"), ("graspd_agent", "clients/agent/src")];

#[test]
fn no_module_imports_a_module_that_imports_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Digraph::default();
    let mut layers = Digraph::default();
    for &(krate, folder) in CRATES {
        let modules = read_crate(&root.join(folder), krate);
        assert!(
            modules.len() > 5,
            "{krate}: only {} modules found under {folder}",
            modules.len()
        );
        for (from, refs) in edges_of(&modules) {
            files.node(&from);
            layers.node(&layer_of(&from));
            for (to, at) in refs {
                files.edge(&from, &to, &at);
                let (lf, lt) = (layer_of(&from), layer_of(&to));
                if lf != lt {
                    layers.edge(&lf, &lt, &at);
                }
            }
        }
    }
    let mut failures = Vec::new();
    for (graph, g) in [("files", &files), ("layers", &layers)] {
        for cycle in g.cycles() {
            let mut text = format!("{graph}: cycle {}", cycle.join(" -> "));
            for pair in cycle.windows(2) {
                text += &format!("\n    {} -> {} at {}", pair[0], pair[1], g.at(&pair[0], &pair[1]));
            }
            failures.push(text);
        }
    }
    assert!(failures.is_empty(), "import cycles:\n{}", failures.join("\n"));
}

#[test]
fn the_reader_resolves_use_trees_inline_paths_and_skips_test_code() {
    let src = r##"
        //! doc with crate::fake::path
        use crate::a::{b::{self, C}, d::*, E as F};
        use super::sibling;
        pub use child::Thing;
        mod child;
        #[cfg(test)]
        mod tests_only;
        #[cfg(test)]
        mod tests { use crate::z::Z; }
        fn f<'a>(x: &'a str) -> char {
            let _ = "crate::in_string::X";
            let _ = r#"crate::raw::X"#;
            let _ = crate::inline::deep::call();
            let _ = $crate::not_ours::X;
            'c'
        }
    "##;
    let scan = scan(src);
    let paths: BTreeSet<String> = scan.paths.iter().map(|p| p.segments.join("::")).collect();
    let expected: BTreeSet<String> = [
        "crate::a::b",
        "crate::a::b::C",
        "crate::a::d",
        "crate::a::E",
        "super::sibling",
        "child::Thing",
        "crate::inline::deep::call",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(paths, expected);
    assert_eq!(scan.test_children, vec!["tests_only".to_string()]);
}

/// A node's layer: the crate and its top-level module (`graspd::stereo` for `graspd::stereo::sgm`).
fn layer_of(node: &str) -> String {
    node.splitn(3, "::").take(2).collect::<Vec<_>>().join("::")
}

/// One library file: its module path (crate name first) and what it names.
struct Module {
    path: Vec<String>,
    file: PathBuf,
    scan: Scan,
}

/// Every non-test file module of the crate under `src`.
fn read_crate(src: &Path, krate: &str) -> Vec<Module> {
    let mut files = Vec::new();
    walk(src, &mut files);
    let mut modules: Vec<Module> = files
        .into_iter()
        .filter_map(|file| {
            let rel = file.strip_prefix(src).ok()?;
            let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            let last = parts.pop()?;
            let stem = last.strip_suffix(".rs")?.to_string();
            match (parts.is_empty(), stem.as_str()) {
                (true, "main") => return None,
                (_, "tests") => return None,
                (true, "lib") | (_, "mod") => {}
                _ => parts.push(stem),
            }
            let text = std::fs::read_to_string(&file).ok()?;
            let scan = scan(&text);
            if scan.test_only_file {
                return None;
            }
            let mut path = vec![krate.to_string()];
            path.extend(parts);
            Some(Module { path, file, scan })
        })
        .collect();
    // Children declared `#[cfg(test)] mod x;` are test code, with everything below them.
    let test_roots: Vec<Vec<String>> = modules
        .iter()
        .flat_map(|m| {
            m.scan.test_children.iter().map(|c| {
                let mut p = m.path.clone();
                p.push(c.clone());
                p
            })
        })
        .collect();
    modules.retain(|m| !test_roots.iter().any(|t| m.path.starts_with(t)));
    modules
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Each module's outgoing edges, to the module each of its paths resolves to, with where the first
/// reference is (file:line). Edges to itself and to its own descendants are left out (module doc).
fn edges_of(modules: &[Module]) -> BTreeMap<String, BTreeMap<String, String>> {
    let known: BTreeSet<&[String]> = modules.iter().map(|m| m.path.as_slice()).collect();
    let mut out = BTreeMap::new();
    for m in modules {
        let refs: &mut BTreeMap<String, String> = out.entry(m.path.join("::")).or_default();
        for p in &m.scan.paths {
            let Some(target) = resolve(&m.path, &p.segments, &known) else {
                continue;
            };
            if target.starts_with(&m.path) {
                continue;
            }
            refs.entry(target.join("::"))
                .or_insert_with(|| format!("{}:{}", m.file.display(), p.line));
        }
    }
    out
}

/// The deepest known module a path written in module `here` reaches, or None for other crates'
/// paths (and names that are neither `crate`, `super`, `self` nor a child module of `here`).
fn resolve(here: &[String], segments: &[String], known: &BTreeSet<&[String]>) -> Option<Vec<String>> {
    let mut at: Vec<String> = here.to_vec();
    let mut rest = segments;
    match segments.first()?.as_str() {
        "crate" => {
            at.truncate(1);
            rest = &segments[1..];
        }
        "self" => rest = &segments[1..],
        "super" => {
            while rest.first().is_some_and(|s| s == "super") {
                if at.len() <= 1 {
                    return None;
                }
                at.pop();
                rest = &rest[1..];
            }
            if rest.first().is_some_and(|s| s == "self") {
                rest = &rest[1..];
            }
        }
        first => {
            let mut child = at.clone();
            child.push(first.to_string());
            if !known.contains(child.as_slice()) {
                return None;
            }
        }
    }
    for s in rest {
        at.push(s.clone());
        if !known.contains(at.as_slice()) {
            at.pop();
            break;
        }
    }
    Some(at)
}

/// A directed graph of named nodes, each edge with where its first reference is.
#[derive(Clone, Default)]
struct Digraph {
    edges: BTreeMap<String, BTreeMap<String, String>>,
}

impl Digraph {
    fn node(&mut self, n: &str) {
        self.edges.entry(n.to_string()).or_default();
    }

    fn edge(&mut self, from: &str, to: &str, at: &str) {
        self.node(to);
        self.edges
            .entry(from.to_string())
            .or_default()
            .entry(to.to_string())
            .or_insert_with(|| at.to_string());
    }

    fn at(&self, from: &str, to: &str) -> &str {
        self.edges
            .get(from)
            .and_then(|e| e.get(to))
            .map_or("?", String::as_str)
    }

    /// Strongly connected components (Tarjan): node -> component number.
    fn components(&self) -> BTreeMap<String, usize> {
        struct State<'a> {
            g: &'a Digraph,
            index: BTreeMap<&'a str, usize>,
            low: BTreeMap<&'a str, usize>,
            stack: Vec<&'a str>,
            on_stack: BTreeSet<&'a str>,
            component: BTreeMap<String, usize>,
            count: usize,
        }
        fn visit<'a>(s: &mut State<'a>, v: &'a str) {
            let i = s.index.len();
            s.index.insert(v, i);
            s.low.insert(v, i);
            s.stack.push(v);
            s.on_stack.insert(v);
            for w in s.g.edges[v].keys() {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let lw = s.low[w];
                    let lv = s.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if s.on_stack.contains(w) {
                    let iw = s.index[w];
                    let lv = s.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
            if s.low[v] == s.index[v] {
                while let Some(w) = s.stack.pop() {
                    s.on_stack.remove(w);
                    s.component.insert(w.to_string(), s.count);
                    if w == v {
                        break;
                    }
                }
                s.count += 1;
            }
        }
        let mut s = State {
            g: self,
            index: BTreeMap::new(),
            low: BTreeMap::new(),
            stack: Vec::new(),
            on_stack: BTreeSet::new(),
            component: BTreeMap::new(),
            count: 0,
        };
        for v in self.edges.keys() {
            if !s.index.contains_key(v.as_str()) {
                visit(&mut s, v);
            }
        }
        s.component
    }

    /// For each edge inside a strongly connected component, the shortest cycle through it, each
    /// cycle named once (as a node list that starts and ends at the same node).
    fn cycles(&self) -> Vec<Vec<String>> {
        let component = self.components();
        let mut seen: BTreeSet<Vec<String>> = BTreeSet::new();
        let mut out = Vec::new();
        for (from, tos) in &self.edges {
            for to in tos.keys() {
                if component[from] != component[to] {
                    continue;
                }
                let Some(back) = self.shortest_path(to, from) else {
                    continue;
                };
                let mut cycle = vec![from.clone()];
                cycle.extend(back);
                // Canonical form: rotated to start at its smallest node.
                let body = &cycle[..cycle.len() - 1];
                let start = (0..body.len()).min_by_key(|&i| &body[i]).unwrap_or(0);
                let mut canon: Vec<String> = body[start..].iter().chain(&body[..start]).cloned().collect();
                canon.push(canon[0].clone());
                if seen.insert(canon.clone()) {
                    out.push(canon);
                }
            }
        }
        out
    }

    /// The nodes of a shortest path from `a` to `b`, both included.
    fn shortest_path(&self, a: &str, b: &str) -> Option<Vec<String>> {
        let mut previous: BTreeMap<&str, &str> = BTreeMap::new();
        let mut queue = VecDeque::from([a]);
        let mut visited = BTreeSet::from([a]);
        while let Some(v) = queue.pop_front() {
            if v == b {
                let mut path = vec![b.to_string()];
                let mut at = b;
                while at != a {
                    at = previous[at];
                    path.push(at.to_string());
                }
                path.reverse();
                return Some(path);
            }
            for w in self.edges[v].keys() {
                if visited.insert(w.as_str()) {
                    previous.insert(w.as_str(), v);
                    queue.push_back(w.as_str());
                }
            }
        }
        None
    }
}

/// A path as written, with its line.
#[derive(Debug)]
struct WrittenPath {
    segments: Vec<String>,
    line: usize,
}

/// What one file names, without its test code.
#[derive(Debug, Default)]
struct Scan {
    paths: Vec<WrittenPath>,
    /// Children declared `#[cfg(test)] mod x;`.
    test_children: Vec<String>,
    /// The file starts with `#![cfg(test)]`.
    test_only_file: bool,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    Path,
    Punct(char),
}

/// Tokens with their lines: identifiers, `::` and single punctuation; comments, strings, characters,
/// numbers and lifetimes are dropped.
fn lex(src: &str) -> Vec<(Tok, usize)> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(c[i] == '\n');
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i + 1, &mut line);
        } else if ch == '\'' {
            if at(i + 1) == '\\' {
                // An escaped character: up to the closing quote.
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                // A lifetime or label: the quote and its name.
                i += 1;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
            }
        } else if ch.is_ascii_digit() {
            while i < c.len()
                && (c[i].is_alphanumeric() || c[i] == '_' || (c[i] == '.' && at(i + 1).is_ascii_digit()))
            {
                i += 1;
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let raw = matches!(word.as_str(), "r" | "br" | "cr");
            if raw && (at(i) == '"' || (at(i) == '#' && (at(i + 1) == '"' || at(i + 1) == '#'))) {
                let mut hashes = 0;
                while at(i) == '#' {
                    hashes += 1;
                    i += 1;
                }
                i = skip_raw_string(&c, i + 1, hashes, &mut line);
            } else if word == "r" && at(i) == '#' {
                // A raw identifier, r#type.
                i += 1;
            } else if matches!(word.as_str(), "b" | "c") && at(i) == '"' {
                i = skip_string(&c, i + 1, &mut line);
            } else if word == "b" && at(i) == '\'' {
                i += 1;
                if at(i) == '\\' {
                    i += 1;
                }
                i += 1;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else {
                out.push((Tok::Ident(word), line));
            }
        } else if ch == ':' && at(i + 1) == ':' {
            out.push((Tok::Path, line));
            i += 2;
        } else {
            out.push((Tok::Punct(ch), line));
            i += 1;
        }
    }
    out
}

/// Past the closing `"` of a string whose body starts at `i` (escapes honoured).
fn skip_string(c: &[char], mut i: usize, line: &mut usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            ch => {
                *line += usize::from(ch == '\n');
                i += 1;
            }
        }
    }
    i
}

/// Past the closing `"#...#` of a raw string whose body starts at `i`.
fn skip_raw_string(c: &[char], mut i: usize, hashes: usize, line: &mut usize) -> usize {
    while i < c.len() {
        if c[i] == '"' && (1..=hashes).all(|k| c.get(i + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        *line += usize::from(c[i] == '\n');
        i += 1;
    }
    i
}

/// The paths a file writes, its test-only children, and whether it is test code as a whole.
fn scan(src: &str) -> Scan {
    let toks = lex(src);
    let mut s = Scan::default();
    let mut i = 0;
    let ident = |i: usize| match toks.get(i) {
        Some((Tok::Ident(w), _)) => Some(w.as_str()),
        _ => None,
    };
    let is = |i: usize, t: &Tok| toks.get(i).is_some_and(|(x, _)| x == t);
    while i < toks.len() {
        // Attributes: a test-only one removes the item it is on.
        if is(i, &Tok::Punct('#')) {
            let inner = is(i + 1, &Tok::Punct('!'));
            let open = if inner { i + 2 } else { i + 1 };
            if is(open, &Tok::Punct('[')) {
                let close = matching(&toks, open);
                let test_only = is_test_cfg(&toks[open + 1..close]);
                i = close + 1;
                if test_only {
                    if inner {
                        s.test_only_file = true;
                        return s;
                    }
                    // Further attributes of the same item.
                    while is(i, &Tok::Punct('#')) && is(i + 1, &Tok::Punct('[')) {
                        i = matching(&toks, i + 1) + 1;
                    }
                    if let Some(name) = declared_child(&toks, i) {
                        s.test_children.push(name);
                    }
                    i = item_end(&toks, i);
                }
                continue;
            }
        }
        if ident(i) == Some("use") {
            let line = toks[i].1;
            let mut j = i + 1;
            if is(j, &Tok::Path) {
                // `use ::other_crate::...`
                j += 1;
                let end = item_end(&toks, j);
                i = end;
                continue;
            }
            let mut leaves = Vec::new();
            j = use_tree(&toks, j, Vec::new(), &mut leaves);
            for segments in leaves {
                s.paths.push(WrittenPath { segments, line });
            }
            i = j;
            continue;
        }
        // A path written in code: `a::b::c` not preceded by `::`, `$` or `.`.
        if let Some(first) = ident(i)
            && is(i + 1, &Tok::Path)
            && !(i > 0
                && (is(i - 1, &Tok::Path) || is(i - 1, &Tok::Punct('$')) || is(i - 1, &Tok::Punct('.'))))
        {
            let line = toks[i].1;
            let mut segments = vec![first.to_string()];
            let mut j = i + 1;
            while is(j, &Tok::Path) {
                match ident(j + 1) {
                    Some(w) => {
                        segments.push(w.to_string());
                        j += 2;
                    }
                    None => break,
                }
            }
            if first != "Self" {
                s.paths.push(WrittenPath { segments, line });
            }
            i = j;
            continue;
        }
        i += 1;
    }
    s
}

/// `name` when the tokens at `i` are `mod name;` (after any visibility).
fn declared_child(toks: &[(Tok, usize)], mut i: usize) -> Option<String> {
    if toks.get(i).is_some_and(|(t, _)| *t == Tok::Ident("pub".into())) {
        i += 1;
        if toks.get(i).is_some_and(|(t, _)| *t == Tok::Punct('(')) {
            i = matching(toks, i) + 1;
        }
    }
    match (toks.get(i), toks.get(i + 1), toks.get(i + 2)) {
        (Some((Tok::Ident(m), _)), Some((Tok::Ident(name), _)), Some((Tok::Punct(';'), _))) if m == "mod" => {
            Some(name.clone())
        }
        _ => None,
    }
}

/// Whether an attribute's tokens (inside `#[...]`) are `cfg(test)` or `cfg(all(.., test, ..))`.
fn is_test_cfg(attr: &[(Tok, usize)]) -> bool {
    let words: Vec<String> = attr
        .iter()
        .map(|(t, _)| match t {
            Tok::Ident(w) => w.clone(),
            Tok::Path => "::".into(),
            Tok::Punct(c) => c.to_string(),
        })
        .collect();
    let text = words.concat();
    text == "cfg(test)"
        || (text.starts_with("cfg(all(")
            && words.iter().any(|w| w == "test")
            && !text.contains("not(test)")
            && !text.contains("any("))
}

/// The index of the bracket closing the one at `open`.
fn matching(toks: &[(Tok, usize)], open: usize) -> usize {
    let mut depth = 0i32;
    for (k, (t, _)) in toks.iter().enumerate().skip(open) {
        match t {
            Tok::Punct('(' | '[' | '{') => depth += 1,
            Tok::Punct(')' | ']' | '}') => {
                depth -= 1;
                if depth == 0 {
                    return k;
                }
            }
            _ => {}
        }
    }
    toks.len().saturating_sub(1)
}

/// Past the item starting at `i`: its `;` at depth 0, or its first block at depth 0.
fn item_end(toks: &[(Tok, usize)], i: usize) -> usize {
    let mut k = i;
    while k < toks.len() {
        match toks[k].0 {
            Tok::Punct(';') => return k + 1,
            Tok::Punct('{') => return matching(toks, k) + 1,
            Tok::Punct('(' | '[') => k = matching(toks, k) + 1,
            _ => k += 1,
        }
    }
    k
}

/// Reads the use tree at `i` under `prefix`, pushing each leaf path; returns the index after the
/// tree (after the `;` at the top level).
fn use_tree(
    toks: &[(Tok, usize)],
    mut i: usize,
    prefix: Vec<String>,
    leaves: &mut Vec<Vec<String>>,
) -> usize {
    let mut path = prefix;
    loop {
        match toks.get(i).map(|t| &t.0) {
            Some(Tok::Ident(w)) if w == "self" && !path.is_empty() => {
                leaves.push(std::mem::take(&mut path));
                i += 1;
            }
            Some(Tok::Ident(w)) if w == "as" => {
                // `as name`: the alias is not a path.
                i += 2;
            }
            Some(Tok::Ident(w)) => {
                path.push(w.clone());
                i += 1;
            }
            Some(Tok::Path) => i += 1,
            Some(Tok::Punct('*')) => {
                leaves.push(std::mem::take(&mut path));
                i += 1;
            }
            Some(Tok::Punct('{')) => {
                let base = path.clone();
                i += 1;
                loop {
                    i = use_tree(toks, i, base.clone(), leaves);
                    match toks.get(i).map(|t| &t.0) {
                        Some(Tok::Punct(',')) => i += 1,
                        Some(Tok::Punct('}')) => {
                            i += 1;
                            break;
                        }
                        _ => return i,
                    }
                    if toks.get(i).is_some_and(|t| t.0 == Tok::Punct('}')) {
                        i += 1;
                        break;
                    }
                }
                // The braces were the whole of this branch.
                path.clear();
            }
            Some(Tok::Punct(',' | '}')) | None => {
                if path.len() > 1
                    || path
                        .first()
                        .is_some_and(|p| p != "self" && p != "super" && p != "crate")
                {
                    leaves.push(path);
                }
                return i;
            }
            Some(Tok::Punct(';')) => {
                if !path.is_empty() {
                    leaves.push(path);
                }
                return i + 1;
            }
            Some(_) => i += 1,
        }
    }
}
