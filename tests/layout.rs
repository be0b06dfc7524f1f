//! The shape of the code: no two modules import each other (directly or
//! round a circle), and no source file holds more than 1000 lines before
//! its tests.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file before its `#[cfg(test)]` module, comments removed.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]").next().unwrap_or("");
    body.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The identifiers following `prefix` (`crate::` or `super::`), also in
/// `use crate::{a, b::c}` groups.
fn targets(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let after = &rest[i + prefix.len()..];
        let ident = |s: &str| {
            s.chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        };
        if let Some(group) = after.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for part in group[..end].split(',') {
                let id = ident(part.trim());
                if !id.is_empty() {
                    out.insert(id);
                }
            }
        } else {
            let id = ident(after);
            if !id.is_empty() {
                out.insert(id);
            }
        }
        rest = after;
    }
    out
}

/// A cycle in `graph`, if there is one.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn dfs(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|x| x == m).unwrap_or(0);
                    let mut c = stack[from..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = dfs(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = dfs(n, graph, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// The module path of a file under `src` (`runner/log.rs` → `runner::log`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

#[test]
fn no_module_imports_another_that_imports_it() {
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.push(root().join("src"));
    let mut checked = 0;
    for src in crates {
        let mut files = Vec::new();
        sources(&src, &mut files);
        // edges between siblings: in the crate root (`crate::a` used in
        // module b), and in each directory module (`super::a` used in its
        // child b)
        let mut graphs: BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
        for f in &files {
            let m = module_of(&src, f);
            let c = code(&std::fs::read_to_string(f).unwrap());
            if let Some(top) = m.first() {
                for t in targets(&c, "crate::") {
                    if &t != top && modules.contains(std::slice::from_ref(&t)) {
                        graphs
                            .entry(vec![])
                            .or_default()
                            .entry(top.clone())
                            .or_default()
                            .insert(t);
                    }
                }
            }
            if m.len() >= 2 {
                let (parent, me) = (m[..m.len() - 1].to_vec(), m[m.len() - 1].clone());
                for t in targets(&c, "super::") {
                    let mut sibling = parent.clone();
                    sibling.push(t.clone());
                    if t != me && modules.contains(&sibling) {
                        graphs
                            .entry(parent.clone())
                            .or_default()
                            .entry(me.clone())
                            .or_default()
                            .insert(t);
                    }
                }
            }
        }
        for (scope, g) in &graphs {
            checked += g.len();
            if let Some(c) = cycle(g) {
                panic!(
                    "{}: modules import each other in {}: {}",
                    src.display(),
                    if scope.is_empty() {
                        "the crate root".to_string()
                    } else {
                        scope.join("::")
                    },
                    c.join(" → ")
                );
            }
        }
    }
    assert!(checked > 30, "only {checked} modules with imports found");
}

#[test]
fn no_source_file_is_longer_than_1000_lines_before_its_tests() {
    let mut files = Vec::new();
    for dir in ["crates", "src"] {
        sources(&root().join(dir), &mut files);
    }
    let mut longest = (0, PathBuf::new());
    for f in files {
        let s = f.to_string_lossy();
        // test files
        if s.contains("/tests/") || s.ends_with("/tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let n = text
            .split("#[cfg(test)]")
            .next()
            .unwrap_or("")
            .lines()
            .count();
        assert!(n <= 1000, "{}: {n} lines before its tests", f.display());
        if n > longest.0 {
            longest = (n, f);
        }
    }
    println!(
        "longest source file: {} ({} lines)",
        longest.1.display(),
        longest.0
    );
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let g = |edges: &[(&str, &str)]| {
        let mut m: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            m.entry(a.to_string()).or_default().insert(b.to_string());
        }
        m
    };
    assert!(cycle(&g(&[("a", "b"), ("b", "c")])).is_none());
    assert_eq!(
        cycle(&g(&[("a", "b"), ("b", "c"), ("c", "a")])).unwrap(),
        ["a", "b", "c", "a"]
    );
    let t = targets(
        "use crate::{schema::X, build, runner::{Run}};\nlet x = crate::model::Model::new();",
        "crate::",
    );
    assert_eq!(
        t.into_iter().collect::<Vec<_>>(),
        ["build", "model", "runner", "schema"]
    );
}
