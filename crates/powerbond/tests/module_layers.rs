//! The library's top-level modules form layers: no import cycle between them
//! (docs/architecture.md). This test reads the sources, collects every `crate::X` path
//! outside comments, strings and `#[cfg(test)]` code, and checks that the graph "module A
//! refers to module B" is acyclic and follows the layers of [`LAYERS`]. A failure names
//! the cycle (or the reference to a higher layer) and one place for each step.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The top-level modules of `crates/powerbond/src`, lowest layer first, as
/// docs/architecture.md gives them: a module refers only to modules before it in this
/// list. A new top-level module is placed here (the test fails until it is).
const LAYERS: &[&str] = &[
    "units",
    "io",
    "clock",
    "control",
    "expr",
    "graph",
    "spec",
    "dims",
    "components",
    "solve",
    "model",
    "causality",
    "compile",
    "sim",
    "analysis",
    "monitor",
    "verify",
    "experiment",
    "sweep",
    "diagram",
    "export",
    "error",
];

/// References that are known and being removed on another branch: (file under src/,
/// module referred to, why). Each must still be present (the test fails when one is gone,
/// so that the exemption is deleted with it).
const PENDING: &[(&str, &str, &str)] = &[];

/// Source text without comments and with string and char literals emptied, so that
/// neither a doc link nor a message can count as a reference.
fn strip(src: &str) -> String {
    let b: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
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
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // Raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while j < b.len() && b[j] == '#' {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            'raw: while j < b.len() {
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break 'raw;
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
            // A char literal ('x', '\n', '\u{7f}'), or a lifetime ('a).
            if next == Some('\\') {
                let mut j = i + 2;
                while j < b.len() && b[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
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

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// The text with every item marked `#[cfg(test)]` removed, and the names of the
/// test-only module files it declares (`#[cfg(test)] mod tests;`).
fn without_tests(s: &str) -> (String, Vec<String>) {
    let mut out = String::new();
    let mut files = Vec::new();
    let mut rest = s;
    while let Some(k) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..k]);
        let item = &rest[k + "#[cfg(test)]".len()..];
        let semi = item.find(';');
        let brace = item.find('{');
        match (semi, brace) {
            (Some(sc), b) if b.is_none_or(|b| sc < b) => {
                let decl = item[..sc].trim();
                if let Some(name) = decl.strip_prefix("mod ") {
                    files.push(name.trim().to_string());
                }
                rest = &item[sc + 1..];
            }
            (_, Some(b)) => {
                let mut depth = 0usize;
                let mut end = item.len();
                for (j, ch) in item[b..].char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = b + j + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                rest = &item[end..];
            }
            _ => rest = "",
        }
    }
    out.push_str(rest);
    (out, files)
}

/// The top-level modules each `crate::` path of `code` names (`crate::X::...` and the
/// groups of `use crate::{X::..., Y}`).
fn referenced(code: &str) -> Vec<(String, usize)> {
    let mut found = Vec::new();
    let line_of = |pos: usize| code[..pos].matches('\n').count() + 1;
    for (pos, _) in code.match_indices("crate::") {
        if pos > 0 {
            let before = code[..pos].chars().next_back().unwrap_or(' ');
            if before.is_alphanumeric() || before == '_' || before == '$' {
                continue; // `$crate::` or part of a longer name
            }
        }
        let after = &code[pos + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            let mut depth = 0usize;
            let mut item_start = true; // at the start of a depth-0 item
            let mut word = String::new();
            for ch in group.chars() {
                if ch.is_alphanumeric() || ch == '_' {
                    if item_start {
                        word.push(ch);
                    }
                    continue;
                }
                if !word.is_empty() {
                    found.push((std::mem::take(&mut word), line_of(pos)));
                    item_start = false;
                }
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if c.is_whitespace() => {}
                    _ => item_start = false,
                }
            }
        } else {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                found.push((name, line_of(pos)));
            }
        }
    }
    found
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A module graph: module -> (module it refers to -> one place, "file:line").
type Graph = BTreeMap<String, BTreeMap<String, String>>;

fn module_graph(src: &Path) -> (BTreeSet<String>, Graph, Vec<(String, String)>) {
    let mut modules = BTreeSet::new();
    for e in fs::read_dir(src).expect("src directory") {
        let p = e.expect("entry").path();
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        if p.is_dir() || (p.extension().is_some_and(|x| x == "rs") && stem != "lib") {
            modules.insert(stem);
        }
    }
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut code_of = BTreeMap::new();
    let mut test_files = BTreeSet::new();
    for f in &files {
        let text = fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let (code, tests) = without_tests(&strip(&text));
        let dir = if f
            .file_name()
            .is_some_and(|n| n == "mod.rs" || n == "lib.rs")
        {
            f.parent().expect("parent").to_path_buf()
        } else {
            f.with_extension("")
        };
        for t in tests {
            test_files.insert(dir.join(format!("{t}.rs")));
            test_files.insert(dir.join(&t).join("mod.rs"));
        }
        code_of.insert(f.clone(), code);
    }
    let mut graph = Graph::new();
    let mut seen_refs = Vec::new();
    for (f, code) in &code_of {
        if test_files.contains(f) {
            continue;
        }
        let rel = f.strip_prefix(src).expect("under src");
        let rel_s = rel.to_string_lossy().replace('\\', "/");
        let top = rel
            .components()
            .next()
            .map(|c| {
                c.as_os_str()
                    .to_string_lossy()
                    .trim_end_matches(".rs")
                    .to_string()
            })
            .unwrap_or_default();
        if top == "lib" {
            continue;
        }
        for (m, line) in referenced(code) {
            if m == top || !modules.contains(&m) {
                continue;
            }
            if PENDING.iter().any(|(pf, pm, _)| *pf == rel_s && *pm == m) {
                seen_refs.push((rel_s.clone(), m));
                continue;
            }
            graph
                .entry(top.clone())
                .or_default()
                .entry(m)
                .or_insert_with(|| format!("src/{rel_s}:{line}"));
        }
    }
    (modules, graph, seen_refs)
}

/// A cycle of the graph, if there is one (as a list of modules, first = last).
fn find_cycle(modules: &BTreeSet<String>, g: &Graph) -> Option<Vec<String>> {
    fn visit(
        m: &str,
        g: &Graph,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(m) {
            Some(2) => return None,
            Some(1) => {
                let k = path.iter().position(|x| x == m).unwrap_or(0);
                let mut c = path[k..].to_vec();
                c.push(m.to_string());
                return Some(c);
            }
            _ => {}
        }
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for next in g.get(m).into_iter().flat_map(|e| e.keys()) {
            if let Some(c) = visit(next, g, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in modules {
        if let Some(c) = visit(m, g, &mut state, &mut Vec::new()) {
            return Some(c);
        }
    }
    None
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (modules, graph, seen) = module_graph(&src);
    // The scan sees the stages at all (a broken scan must not pass silently).
    for (a, b) in [
        ("compile", "graph"),
        ("model", "components"),
        ("sim", "compile"),
    ] {
        assert!(
            graph.get(a).is_some_and(|e| e.contains_key(b)),
            "the scan should find {a} -> {b}; graph: {graph:#?}"
        );
    }
    if let Some(cycle) = find_cycle(&modules, &graph) {
        let steps: Vec<String> = cycle
            .windows(2)
            .map(|w| format!("  {} -> {} ({})", w[0], w[1], graph[&w[0]][&w[1]]))
            .collect();
        panic!(
            "import cycle between top-level modules: {}\n{}\n(docs/architecture.md gives the layers)",
            cycle.join(" -> "),
            steps.join("\n")
        );
    }
    for (file, module, why) in PENDING {
        assert!(
            seen.iter().any(|(f, m)| f == file && m == module),
            "src/{file} no longer refers to crate::{module}: delete its entry in PENDING ({why})"
        );
    }
}

/// Every top-level module has its place in [`LAYERS`] and refers only to the layers
/// below it; the modules added last (`io`, `export`, and `model/submodel.rs` inside
/// `model`) are scanned like the others.
#[test]
fn every_module_refers_only_to_lower_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (modules, graph, _) = module_graph(&src);
    let unplaced: Vec<&String> = modules
        .iter()
        .filter(|m| !LAYERS.contains(&m.as_str()))
        .collect();
    assert!(
        unplaced.is_empty(),
        "top-level modules without a place in LAYERS (and in docs/architecture.md): {unplaced:?}"
    );
    for m in LAYERS {
        assert!(
            modules.contains(*m),
            "LAYERS names '{m}', which is not a module"
        );
    }
    let layer = |m: &str| LAYERS.iter().position(|l| *l == m).unwrap_or(usize::MAX);
    let upward: Vec<String> = graph
        .iter()
        .flat_map(|(a, to)| to.iter().map(move |(b, at)| (a, b, at)))
        .filter(|(a, b, _)| layer(b) >= layer(a))
        .map(|(a, b, at)| format!("  {a} -> {b} ({at})"))
        .collect();
    assert!(
        upward.is_empty(),
        "references to a higher layer (LAYERS, docs/architecture.md):\n{}",
        upward.join("\n")
    );
    // the modules of the last session are seen: export reads compiled systems, the model
    // reader reads files through io, a submodel expands through the component registry
    for (a, b) in [("export", "compile"), ("model", "io"), ("diagram", "io")] {
        assert!(
            graph.get(a).is_some_and(|e| e.contains_key(b)),
            "the scan should find {a} -> {b}; graph: {graph:#?}"
        );
    }
    let sub = fs::read_to_string(src.join("model/submodel.rs")).expect("model/submodel.rs");
    let (code, _) = without_tests(&strip(&sub));
    let refs: Vec<String> = referenced(&code).into_iter().map(|(n, _)| n).collect();
    assert!(
        refs.iter().any(|r| r == "components") && refs.iter().any(|r| r == "spec"),
        "model/submodel.rs refers to components and spec: {refs:?}"
    );
}

#[test]
fn the_scan_finds_cycles_and_ignores_comments_strings_and_tests() {
    let code = strip(
        "use crate::a::X; // crate::b\n/* crate::c */ let s = \"crate::d\"; let c = '{';\n\
         use crate::{e::Y, f};\n#[cfg(test)]\nmod tests { use crate::g; }\nfn h<'a>() {}",
    );
    let (code, _) = without_tests(&code);
    let names: Vec<String> = referenced(&code).into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["a", "e", "f"]);

    let modules: BTreeSet<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    let mut g = Graph::new();
    for (a, b) in [("x", "y"), ("y", "z")] {
        g.entry(a.into())
            .or_default()
            .insert(b.into(), String::new());
    }
    assert_eq!(find_cycle(&modules, &g), None);
    g.entry("z".into())
        .or_default()
        .insert("x".into(), String::new());
    let c = find_cycle(&modules, &g).expect("x -> y -> z -> x");
    assert_eq!(c, ["x", "y", "z", "x"]);
}
