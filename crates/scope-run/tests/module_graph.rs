//! The engine's rooms import each other one way: no two modules of `scope-run` form a circle
//! (docs/design.md). Reads the sources: a `crate::<module>` path outside comments and tests is
//! an import of that module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Top-level module → the top-level modules its code names.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = vec![src.clone()];
    while let Some(p) = files.pop() {
        if p.is_dir() {
            files.extend(std::fs::read_dir(&p).unwrap().map(|e| e.unwrap().path()));
            continue;
        }
        // Test files (`policy/tests.rs`) are not part of the room's code.
        if p.extension().is_none_or(|e| e != "rs") || p.file_name().is_some_and(|n| n == "tests.rs")
        {
            continue;
        }
        let rel = p.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if top == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        // Code up to the inline test module (`#[cfg(test)] mod tests;` declares a file, which
        // is read as its own room's code below and skipped there).
        let code = text.split("\nmod tests {").next().unwrap_or("");
        let uses = g.entry(top.clone()).or_default();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for part in line.split("crate::").skip(1) {
                let name: String = part
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if name != top && name.chars().next().is_some_and(|c| c.is_lowercase()) {
                    uses.insert(name);
                }
            }
        }
    }
    let modules: BTreeSet<String> = g.keys().cloned().collect();
    for uses in g.values_mut() {
        uses.retain(|u| modules.contains(u));
    }
    g
}

/// A circle through `from`, if there is one.
fn circle(
    g: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    path: &mut Vec<String>,
) -> Option<Vec<String>> {
    for next in &g[from] {
        if let Some(i) = path.iter().position(|p| p == next) {
            let mut c = path[i..].to_vec();
            c.push(next.clone());
            return Some(c);
        }
        path.push(next.clone());
        if let Some(c) = circle(g, next, path) {
            return Some(c);
        }
        path.pop();
    }
    None
}

#[test]
fn no_two_engine_modules_import_each_other_in_a_circle() {
    let g = graph();
    // The reader sees the rooms: a broken reader would find nothing and pass vacuously.
    for m in [
        "config",
        "setup",
        "eval",
        "evolve",
        "run_folder",
        "policy",
        "inputs",
    ] {
        assert!(g.contains_key(m), "module {m} not found: {g:?}");
    }
    assert!(
        g["evolve"].contains("eval") && g["setup"].contains("policy"),
        "{g:?}"
    );
    for m in g.keys() {
        if let Some(c) = circle(&g, m, &mut vec![m.clone()]) {
            panic!("modules import each other in a circle: {}", c.join(" -> "));
        }
    }
    // The plain schema imports none of the rooms built on it.
    assert!(g["config"].is_empty(), "config imports {:?}", g["config"]);
}
