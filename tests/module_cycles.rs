//! No module cycles (#18): every `.rs` file under `sim/src`, `slam/src` and `tools/src` is a
//! module; its dependencies are read from the text of its `use` statements (`use crate::…`,
//! `use super::…`, `use self::…`, `pub use …`, multi-line `{…}` groups expanded) and from every
//! `crate::a::b` path in its code. A path is resolved to the longest module it names (`a/b.rs` or
//! `a/b/mod.rs`, else `a.rs` or `a/mod.rs`, else the crate root). Strongly connected components
//! of two or more modules (Tarjan) are cycles.
//!
//! As `../shared/tools/module_cycles.py`, whose findings this test reproduces: text only, no
//! macro expansion; test code is left out (everything from a file's first `#[cfg(test)]`, files
//! named `tests.rs` or `*_tests.rs`, and files under a `tests/` directory of `src/`); `mod x;`
//! declarations and relative paths (`pub use child::X` in a parent) are declarations, not
//! dependencies.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

/// Module path of a file below `src`: `a/b.rs` and `a/b/mod.rs` are `[a, b]`, `lib.rs` is `[]`.
fn module_path(src: &Path, file: &Path) -> Module {
    let rel = file
        .strip_prefix(src)
        .expect("below src")
        .with_extension("");
    let mut m: Module = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

fn rust_files(dir: &Path, src: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        if p.is_dir() {
            if name == "tests" && p.starts_with(src) {
                continue;
            }
            rust_files(&p, src, out);
        } else if name.ends_with(".rs") && name != "tests.rs" && !name.ends_with("_tests.rs") {
            out.push(p);
        }
    }
}

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The file's code: up to its first `#[cfg(test)]`, `//` comments removed.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The bodies of the `use` statements (`use BODY;`, `BODY` possibly spanning lines).
fn use_bodies(code: &str) -> Vec<String> {
    let b: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 3 < b.len() {
        let starts = b[i..i + 3] == ['u', 's', 'e']
            && (i == 0 || !is_word(b[i - 1]))
            && b[i + 3].is_whitespace();
        if !starts {
            i += 1;
            continue;
        }
        match b[i + 3..].iter().position(|&c| c == ';') {
            Some(n) => {
                out.push(
                    b[i + 3..i + 3 + n]
                        .iter()
                        .filter(|c| !c.is_whitespace())
                        .collect(),
                );
                i += 3 + n + 1;
            }
            None => break,
        }
    }
    out
}

/// Expands a use tree (`a::{b, c::{d, e}}`) into its paths.
fn expand(prefix: &[String], body: &str) -> Vec<Vec<String>> {
    let mut parts = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in body.chars() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    if !cur.is_empty() {
        parts.push(cur);
    }
    let mut out = Vec::new();
    for p in parts {
        let group = p
            .find("::{")
            .filter(|_| p.ends_with('}'))
            .filter(|&i| p[..i].chars().all(|c| is_word(c) || c == ':'));
        if let Some(i) = group {
            let mut pre = prefix.to_vec();
            pre.extend(p[..i].split("::").map(str::to_string));
            out.extend(expand(&pre, &p[i + 3..p.len() - 1]));
        } else {
            let mut path = prefix.to_vec();
            path.extend(p.split("::").filter(|s| !s.is_empty()).map(str::to_string));
            out.push(path);
        }
    }
    out
}

/// `crate::a::b` paths anywhere in the code, without the `crate`.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (i, _) in code.match_indices("crate") {
        if code[..i].chars().next_back().is_some_and(is_word) {
            continue;
        }
        let mut path = Vec::new();
        let mut tail = &code[i + 5..];
        while let Some(t) = tail.strip_prefix("::") {
            let n = t.find(|c: char| !is_word(c)).unwrap_or(t.len());
            if n == 0 {
                break;
            }
            path.push(t[..n].to_string());
            tail = &t[n..];
        }
        if !path.is_empty() {
            out.push(path);
        }
    }
    out
}

/// The graph of one crate: each module's file and the modules it uses.
fn crate_graph(repo: &Path, src: &str) -> BTreeMap<String, BTreeSet<String>> {
    let root = repo.join(src);
    let mut files = Vec::new();
    rust_files(&root, &root, &mut files);
    let mods: BTreeMap<Module, String> = files
        .iter()
        .map(|f| {
            let name = f
                .strip_prefix(repo)
                .expect("in repo")
                .to_string_lossy()
                .into_owned();
            (module_path(&root, f), name)
        })
        .collect();
    let resolve = |path: &[String]| {
        (0..=path.len())
            .rev()
            .find_map(|k| mods.get_key_value(&path[..k]).map(|(m, _)| m.clone()))
    };
    let mut graph = BTreeMap::new();
    for (m, name) in &mods {
        let text = std::fs::read_to_string(repo.join(name)).expect("read");
        let code = code(&text);
        let mut deps = BTreeSet::new();
        let mut add = |q: Vec<String>| {
            if let Some(r) = resolve(&q) {
                if &r != m {
                    deps.insert(mods[&r].clone());
                }
            }
        };
        for body in use_bodies(&code) {
            for p in expand(&[], &body) {
                let Some(first) = p.first() else { continue };
                let q = match first.as_str() {
                    "crate" => p[1..].to_vec(),
                    "super" => {
                        let mut base = m[..m.len().saturating_sub(1)].to_vec();
                        let mut i = 1;
                        while p.get(i).map(String::as_str) == Some("super") {
                            base.pop();
                            i += 1;
                        }
                        base.extend_from_slice(&p[i..]);
                        base
                    }
                    "self" => [m.as_slice(), &p[1..]].concat(),
                    _ => continue,
                };
                add(q);
            }
        }
        for p in crate_paths(&code) {
            add(p);
        }
        graph.insert(name.clone(), deps);
    }
    graph
}

/// Strongly connected components of two or more nodes (Tarjan), each sorted.
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct Tarjan<'a> {
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    impl<'a> Tarjan<'a> {
        fn strong(&mut self, v: &'a str) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            self.on_stack.insert(v);
            for w in &self.graph[v] {
                let w = w.as_str();
                if !self.graph.contains_key(w) {
                    continue;
                }
                if !self.index.contains_key(w) {
                    self.strong(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if self.on_stack.contains(w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut comp = Vec::new();
                loop {
                    let w = self.stack.pop().expect("on stack");
                    self.on_stack.remove(w);
                    comp.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 {
                    comp.sort();
                    self.out.push(comp);
                }
            }
        }
    }
    let mut t = Tarjan {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !t.index.contains_key(v.as_str()) {
            t.strong(v);
        }
    }
    t.out
}

/// Any cycle fails. (The last one, among vo/{config, frame, fusion, loops/mod, system}, went when
/// the SE(2) functions that vo/system.rs re-exported moved to the leaf module slam/src/se2.rs.)
#[test]
fn no_module_cycles() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    for src in ["sim/src", "slam/src", "tools/src"] {
        let graph = crate_graph(repo, src);
        assert!(graph.len() > 10, "{src}: only {} modules read", graph.len());
        found.extend(cycles(&graph));
    }
    assert!(
        found.is_empty(),
        "module cycles (cut each by moving the shared items into a leaf module):\n{}",
        found
            .iter()
            .map(|c| format!("  {}", c.join(", ")))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// `sim::spec` holds every serde schema type of a scenario file; runtime modules depend on specs
/// and specs on nothing: no module under `sim/src/spec/` may use one outside it (#18 item 2).
#[test]
fn sim_specs_depend_on_nothing_outside_spec() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let graph = crate_graph(repo, "sim/src");
    let in_spec = |m: &str| m.starts_with("sim/src/spec/");
    let specs = graph.keys().filter(|m| in_spec(m)).count();
    assert!(specs >= 10, "only {specs} spec modules read");
    let outside: Vec<String> = graph
        .iter()
        .filter(|(m, _)| in_spec(m))
        .flat_map(|(m, deps)| {
            deps.iter()
                .filter(|d| !in_spec(d))
                .map(move |d| format!("  {m} -> {d}"))
        })
        .collect();
    assert!(
        outside.is_empty(),
        "spec modules that depend on runtime modules (move the shared item into spec):\n{}",
        outside.join("\n")
    );
}

#[test]
fn a_planted_cycle_is_found() {
    let g = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    assert!(cycles(&g(&[("a", "b"), ("b", "c")])).is_empty());
    assert_eq!(
        cycles(&g(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")])),
        vec![vec!["a".to_string(), "b".into(), "c".into()]]
    );
    let paths = expand(&[], "crate::{a::{b,c},d::E},super::f");
    assert_eq!(
        paths,
        [
            vec!["crate", "a", "b"],
            vec!["crate", "a", "c"],
            vec!["crate", "d", "E"],
            vec!["super", "f"],
        ]
        .map(|v| v.into_iter().map(String::from).collect::<Vec<_>>())
    );
    assert_eq!(
        use_bodies("pub use crate::{\n    a,\n    b::C,\n};\nfn reuse() {}"),
        ["crate::{a,b::C,}"]
    );
    assert_eq!(
        crate_paths("x = crate::a::b(1); notcrate::z; $crate::q"),
        [vec!["a".to_string(), "b".into()], vec!["q".to_string()]]
    );
}
