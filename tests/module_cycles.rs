//! No module import cycles in any crate of the workspace: between the files
//! of one crate, the `use crate::…` and `use super::…` paths (grouped
//! imports included) form a graph of file modules, and that graph has no
//! cycle — at the level of files, and at the level of each module tree
//! (`store/…`, `runs/…`: a directory and its files taken as one node, at
//! every depth).
//!
//! A path names the deepest file module it reaches (`crate::store::lab::X`
//! → `store/lab.rs`; `crate::store::SampleWriter` → `store/mod.rs`, whatever
//! it re-exports). A parent's own `mod`/`use child::…` lines are not
//! imports of the child.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A crate's source tree: module path (`["store", "lab"]`) → file text.
fn modules(src: &Path) -> BTreeMap<Vec<String>, String> {
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeMap<Vec<String>, String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for path in entries {
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .to_owned();
            if path.is_dir() {
                if name == "bin" || name == "tests" && prefix.is_empty() {
                    continue;
                }
                let mut p = prefix.to_vec();
                p.push(name);
                walk(&path, &p, out);
            } else if let Some(stem) = name.strip_suffix(".rs") {
                let mut p = prefix.to_vec();
                if !matches!(stem, "mod" | "lib" | "main") {
                    p.push(stem.to_owned());
                } else if prefix.is_empty() && stem == "main" {
                    // A binary's root beside a library's: its own node.
                    p.push("main".to_owned());
                }
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                out.insert(p, text);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], &mut out);
    out
}

/// The `use` trees of `text` that start with `crate::` or `super::`,
/// expanded into full paths (segments), relative to the module `at`.
fn imports(text: &str, at: &[String], is_mod_rs: bool) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    // Strip line comments; join statements.
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or_default())
        .collect::<Vec<_>>()
        .join(" ");
    for stmt in code.split(';') {
        let stmt = stmt.trim();
        let Some(rest) = stmt
            .strip_prefix("pub(crate) use ")
            .or_else(|| stmt.strip_prefix("pub(super) use "))
            .or_else(|| stmt.strip_prefix("pub use "))
            .or_else(|| stmt.strip_prefix("use "))
            .or_else(|| stmt.rsplit_once(" use ").map(|(_, r)| r))
        else {
            continue;
        };
        for path in expand(rest.trim()) {
            let Some(first) = path.first() else { continue };
            let base: Vec<String> = match first.as_str() {
                "crate" => Vec::new(),
                "super" => {
                    // `super` of a file module is its parent; of a `mod.rs`
                    // (the directory's module) the directory's parent.
                    let mut b = at.to_vec();
                    let _ = is_mod_rs;
                    b.pop();
                    b
                }
                _ => continue,
            };
            let mut full = base;
            let mut segs = path[1..].iter().peekable();
            while segs.peek().is_some_and(|s| s.as_str() == "super") {
                full.pop();
                segs.next();
            }
            full.extend(segs.cloned());
            out.push(full);
        }
    }
    out
}

/// `a::{b, c::{d, e}}` → `[a,b]`, `[a,c,d]`, `[a,c,e]` (`self` and `*` end a path).
fn expand(tree: &str) -> Vec<Vec<String>> {
    let tree: String = tree
        .chars()
        .map(|c| if c.is_whitespace() { ' ' } else { c })
        .collect();
    fn go(prefix: &[String], t: &str, out: &mut Vec<Vec<String>>) {
        if let Some(open) = t.find('{') {
            let head: Vec<String> = t[..open]
                .split("::")
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_owned)
                .collect();
            let inner = &t[open + 1..t.rfind('}').unwrap_or(t.len())];
            let mut p = prefix.to_vec();
            p.extend(head);
            let mut depth = 0;
            let mut start = 0;
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        go(&p, &inner[start..i], out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            go(&p, &inner[start..], out);
        } else {
            let mut p = prefix.to_vec();
            for seg in t.split("::").map(str::trim).filter(|s| !s.is_empty()) {
                let seg = seg.split(" as ").next().unwrap_or(seg).trim();
                if seg == "self" || seg == "*" {
                    break;
                }
                p.push(seg.to_owned());
            }
            if !p.is_empty() {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    go(&[], &tree, &mut out);
    out
}

/// The deepest module of `mods` that `path` reaches.
fn resolve(path: &[String], mods: &BTreeSet<Vec<String>>) -> Vec<String> {
    (0..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| mods.contains(p))
        .unwrap_or_default()
}

/// The cycles (strongly connected components of more than one node, or
/// with a self-loop) of `edges`.
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Tarjan's algorithm, iteratively simple: repeated DFS reachability
    // (the graphs are small).
    let nodes: BTreeSet<&String> = edges.keys().chain(edges.values().flatten()).collect();
    let reach = |from: &String| -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    stack.push(m.clone());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<&String, BTreeSet<String>> =
        nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for n in &nodes {
        if done.contains(*n) || !reachable[n].contains(*n) {
            continue;
        }
        let scc: Vec<String> = nodes
            .iter()
            .filter(|m| reachable[n].contains(**m) && reachable[*m].contains(*n))
            .map(|m| (*m).clone())
            .collect();
        done.extend(scc.iter().cloned());
        out.push(scc);
    }
    out
}

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "crate".to_owned()
    } else {
        m.join("/")
    }
}

/// The cycles of one crate: file level, then every directory level.
fn crate_cycles(src: &Path) -> Vec<String> {
    let mods = modules(src);
    let keys: BTreeSet<Vec<String>> = mods.keys().cloned().collect();
    let mut file_edges: Vec<(Vec<String>, Vec<String>)> = Vec::new();
    for (m, text) in &mods {
        let is_mod_rs = keys.iter().any(|k| k.len() > m.len() && k.starts_with(m));
        for path in imports(text, m, is_mod_rs) {
            let to = resolve(&path, &keys);
            if &to != m {
                file_edges.push((m.clone(), to));
            }
        }
    }
    let mut found = Vec::new();
    let depth = keys.iter().map(Vec::len).max().unwrap_or(0);
    // Level `usize::MAX`: files; level d: modules cut to their first d segments.
    for level in std::iter::once(usize::MAX).chain((1..=depth).rev()) {
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in &file_edges {
            let cut = |m: &Vec<String>| m[..m.len().min(level)].to_vec();
            let (a, b) = (cut(a), cut(b));
            // A module and its own submodules are one node at this level.
            if a == b || (level != usize::MAX && (a.starts_with(&b) || b.starts_with(&a))) {
                continue;
            }
            edges.entry(name(&a)).or_default().insert(name(&b));
        }
        for c in cycles(&edges) {
            let what = if level == usize::MAX {
                "files".to_owned()
            } else {
                format!("modules at depth {level}")
            };
            found.push(format!("{} ({what}): {}", src.display(), c.join(" ↔ ")));
        }
    }
    found.sort();
    found.dedup();
    found
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

#[test]
fn the_parser_sees_grouped_and_relative_imports() {
    let at = vec!["runs".to_owned(), "actor".to_owned()];
    let got = imports(
        "use super::{active::ActiveRun, model::{RunEvent, RunState}};\nuse crate::store::lab::Claimed;\npub(super) use super::super::events;",
        &at,
        false,
    );
    let got: Vec<String> = got.iter().map(|p| p.join("::")).collect();
    assert_eq!(
        got,
        [
            "runs::active::ActiveRun",
            "runs::model::RunEvent",
            "runs::model::RunState",
            "store::lab::Claimed",
            "events"
        ]
    );
    let mut edges = BTreeMap::new();
    edges.insert("a".to_owned(), BTreeSet::from(["b".to_owned()]));
    edges.insert("b".to_owned(), BTreeSet::from(["a".to_owned()]));
    edges.insert("c".to_owned(), BTreeSet::from(["a".to_owned()]));
    assert_eq!(cycles(&edges), vec![vec!["a".to_owned(), "b".to_owned()]]);
}

#[test]
fn no_crate_has_a_module_import_cycle() {
    let root = workspace();
    let mut srcs: Vec<PathBuf> = ["protocol/src"].iter().map(|p| root.join(p)).collect();
    for dir in ["crates", "firmware"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let src = e.path().join("src");
            if src.is_dir() {
                srcs.push(src);
            }
        }
    }
    srcs.sort();
    let found: Vec<String> = srcs.iter().flat_map(|s| crate_cycles(s)).collect();
    assert!(
        found.is_empty(),
        "module import cycles:\n{}",
        found.join("\n")
    );
}
