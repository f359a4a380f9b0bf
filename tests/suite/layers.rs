//! The dependency layers of the crate: every `crate::…` path in src/ and energies/ is
//! resolved to the folder it names (the flat re-exports of lib.rs, such as `crate::term`,
//! to their pipeline folder) and checked against the table "Layers" in the crate docs
//! (src/lib.rs), which is the only statement of the rules. The folder graph must have no
//! cycle. `cargo test --test suite layers -- --nocapture` prints the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Edges that cross the table today, each waiting for a change that is under way. ONE
/// place: delete a line when its edge is gone (the test then prints it as no longer
/// needed). `(file, folder it may not use, why)`.
const KNOWN_EXCEPTIONS: &[(&str, &str, &str)] = &[];

/// Modules every folder may use: the element-free math (`energy::math`, `energy::scalar`).
const FREE_MATH: &[(&str, &str)] = &[("energy", "math"), ("energy", "scalar")];

/// One row of the table: the folders of a layer and what they may use.
#[derive(Debug, Default)]
struct Row {
    /// Folders of this layer (they may use each other).
    folders: Vec<String>,
    /// Allowed folders (`linalg`) and single modules (`energy::constraint`).
    may_use: Vec<String>,
    /// `prelude only`: nothing but `crate::prelude`.
    prelude_only: bool,
}

/// Where a `crate::…` path lands: a folder and, when known, its module (file).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Target {
    folder: String,
    module: Option<String>,
}

/// The resolution of lib.rs: flat names (`term`, `EnergyDensity`) to targets, and the
/// targets of `crate::prelude`.
#[derive(Debug, Default)]
struct Roots {
    folders: BTreeSet<String>,
    flat: BTreeMap<String, Target>,
    prelude: Vec<Target>,
}

/// A use of one folder by one file.
#[derive(Debug, Clone)]
struct Use {
    file: String,
    line: usize,
    path: String,
    target: Target,
    via_prelude: bool,
}

/// What the check found.
#[derive(Debug, Default)]
struct Outcome {
    /// Every use across layers, as layer → layer edges (excused ones included).
    graph: BTreeMap<String, BTreeSet<String>>,
    /// The same without the excused uses: the graph that must have no cycle.
    strict: BTreeMap<String, BTreeSet<String>>,
    violations: Vec<String>,
    excused: Vec<String>,
    unused_exceptions: Vec<String>,
    cycles: Vec<String>,
}

/// Source text with comments, string and char literals blanked out (newlines kept, so
/// that line numbers survive).
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
        } else if c[i] == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&c, i) {
            // Raw string r"…", r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            while j < c.len() {
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                blank(&mut out, c[j]);
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // A char literal ('x', '\n', '\u{..}'), not a lifetime ('a).
            let close = if next == Some('\\') {
                (i + 2..c.len().min(i + 12)).find(|&j| c[j] == '\'')
            } else if c.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(j) => {
                    out.push_str("' '");
                    i = j + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn ident_before(c: &[char], i: usize) -> bool {
    i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_')
}

/// The code without its `#[cfg(test)] mod … { … }` blocks (blanked, lines kept).
fn without_test_modules(code: &str) -> String {
    let mut c: Vec<char> = code.chars().collect();
    let pat: Vec<char> = "#[cfg(test)]".chars().collect();
    let mut i = 0;
    while i + pat.len() <= c.len() {
        if c[i..i + pat.len()] != pat[..] {
            i += 1;
            continue;
        }
        let after: String = c[i + pat.len()..].iter().take(40).collect();
        let t = after.trim_start();
        if !(t.starts_with("mod ") || t.starts_with("pub mod ")) {
            i += 1;
            continue;
        }
        let mut j = i + pat.len();
        while j < c.len() && c[j] != '{' && c[j] != ';' {
            j += 1;
        }
        if j >= c.len() || c[j] == ';' {
            i = j;
            continue;
        }
        let (mut depth, mut end) = (0, c.len());
        for (k, ch) in c.iter().enumerate().skip(j) {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        for ch in &mut c[i..end] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
        i = end;
    }
    c.into_iter().collect()
}

/// The path segments that follow every `crate::`: `crate::a::b` gives `[a, b]`,
/// `crate::{a::b, c}` gives `[a, b]` and `[c]`. With the line of each. (`super::`
/// stays inside a folder: no file reaches another folder through it.)
fn crate_paths(code: &str) -> Vec<(usize, Vec<String>)> {
    let mut found = Vec::new();
    let bytes = code.as_bytes();
    {
        let prefix = "crate::";
        let mut from = 0;
        while let Some(k) = code[from..].find(prefix) {
            let at = from + k;
            from = at + prefix.len();
            // `$crate::` counts; `xcrate::` and `super::super::`'s tail do not.
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let line = code[..at].matches('\n').count() + 1;
            let rest = &code[from..];
            for p in expand(rest) {
                found.push((line, p));
            }
        }
    }
    found
}

/// The paths of a use tree starting at `rest` (after `crate::`).
fn expand(rest: &str) -> Vec<Vec<String>> {
    let rest = rest.trim_start();
    if let Some(inner) = rest.strip_prefix('{') {
        let mut depth = 1;
        let mut end = inner.len();
        for (j, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = j;
                        break;
                    }
                }
                _ => {}
            }
        }
        let mut parts = Vec::new();
        let (mut depth, mut last) = (0, 0);
        let body = &inner[..end];
        for (j, ch) in body.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    parts.push(&body[last..j]);
                    last = j + 1;
                }
                _ => {}
            }
        }
        parts.push(&body[last..]);
        return parts
            .into_iter()
            .filter(|p| !p.trim().is_empty())
            .flat_map(expand)
            .collect();
    }
    let ident: String = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if ident.is_empty() {
        return vec![];
    }
    let tail = rest[ident.len()..].trim_start();
    if let Some(t) = tail.strip_prefix("::") {
        let subs = expand(t);
        if subs.is_empty() {
            return vec![vec![ident]];
        }
        return subs
            .into_iter()
            .map(|mut s| {
                s.insert(0, ident.clone());
                s
            })
            .collect();
    }
    vec![vec![ident]]
}

/// Reads lib.rs's module lines and re-exports.
fn roots(lib_rs: &str) -> Roots {
    let code = code_only(lib_rs);
    let mut r = Roots::default();
    for line in code.lines() {
        let l = line.trim();
        if let Some(m) = l.strip_prefix("pub mod ").and_then(|m| m.strip_suffix(';')) {
            if m != "energies" && m != "error" {
                r.folders.insert(m.to_string());
            }
        }
    }
    r.folders.insert("energies".into());
    // `pub use a::{b, c};` / `pub(crate) use a::b;` at the top level, in order (a flat
    // name may be defined from an earlier one: `pub use density::EnergyDensity;`).
    let (top, prelude) = match code.find("pub mod prelude") {
        Some(k) => (&code[..k], &code[k..]),
        None => (&code[..], ""),
    };
    for stmt in top.split(';') {
        let s = stmt.trim();
        let Some(u) = s
            .strip_prefix("pub use ")
            .or_else(|| s.strip_prefix("pub(crate) use "))
        else {
            continue;
        };
        for p in expand(u) {
            let Some(last) = p.last().cloned() else {
                continue;
            };
            let Some(t) = resolve(&r, &p) else { continue };
            r.flat.insert(last, t);
        }
    }
    for stmt in prelude.split(';') {
        if let Some(u) = stmt.trim().strip_prefix("pub use crate::") {
            for p in expand(u) {
                if let Some(t) = resolve(&r, &p) {
                    r.prelude.push(t);
                }
            }
        }
    }
    r
}

/// The folder (and module) a path after `crate::` names.
fn resolve(r: &Roots, p: &[String]) -> Option<Target> {
    let first = p.first()?;
    if first == "error" {
        return Some(Target {
            folder: "error".into(),
            module: None,
        });
    }
    if r.folders.contains(first) {
        return Some(Target {
            folder: first.clone(),
            module: p.get(1).cloned(),
        });
    }
    let t = r.flat.get(first)?;
    Some(Target {
        folder: t.folder.clone(),
        module: t.module.clone().or_else(|| {
            // `crate::density::X` through a flat module name: the module is `density`.
            (p.len() > 1).then(|| first.clone())
        }),
    })
}

/// The table of the section "Layers" of the crate docs.
fn table(lib_rs: &str) -> Vec<Row> {
    let start = lib_rs
        .find("//! # Layers")
        .expect("src/lib.rs has a `# Layers` section");
    let mut rows = Vec::new();
    for line in lib_rs[start..].lines().skip(1) {
        let Some(l) = line.strip_prefix("//!") else {
            break;
        };
        let l = l.trim();
        if l.starts_with('#') {
            break;
        }
        if !l.starts_with("| `") {
            continue;
        }
        let cells: Vec<&str> = l.trim_matches('|').split('|').collect();
        let ticked = |s: &str| -> Vec<String> {
            s.split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect()
        };
        let may_use = cells.get(1).map(|c| ticked(c)).unwrap_or_default();
        rows.push(Row {
            folders: ticked(cells[0]),
            prelude_only: may_use == ["prelude"],
            may_use,
        });
    }
    rows
}

/// Checks `files` (path relative to the crate, contents) against the table of `lib_rs`.
fn check(lib_rs: &str, files: &[(String, String)], exceptions: &[(&str, &str, &str)]) -> Outcome {
    let rows = table(lib_rs);
    let roots = roots(lib_rs);
    let mut out = Outcome::default();
    let layer_of = |folder: &str| {
        rows.iter()
            .position(|r| r.folders.iter().any(|f| f == folder))
    };
    let layer_name = |i: usize| rows[i].folders.join("+");
    let mut used_exceptions = BTreeSet::new();
    for (path, text) in files {
        let parts: Vec<&str> = path.split('/').collect();
        let folder = match parts.as_slice() {
            ["energies", ..] => "energies".to_string(),
            ["src", f, _, ..] => f.to_string(),
            _ => continue, // src/lib.rs, src/error.rs: outside the table
        };
        let Some(layer) = layer_of(&folder) else {
            out.violations.push(format!(
                "{path}: the folder `{folder}` has no row in the table \"Layers\" of src/lib.rs"
            ));
            continue;
        };
        let row = &rows[layer];
        let code = without_test_modules(&code_only(text));
        for (line, p) in crate_paths(&code) {
            let shown = format!("crate::{}", p.join("::"));
            let uses: Vec<Use> = if p[0] == "prelude" {
                roots
                    .prelude
                    .iter()
                    .map(|t| Use {
                        file: path.clone(),
                        line,
                        path: shown.clone(),
                        target: t.clone(),
                        via_prelude: true,
                    })
                    .collect()
            } else {
                match resolve(&roots, &p) {
                    Some(target) => vec![Use {
                        file: path.clone(),
                        line,
                        path: shown.clone(),
                        target,
                        via_prelude: false,
                    }],
                    None => {
                        out.violations.push(format!(
                            "{path}:{line}: `{shown}` names nothing lib.rs declares or re-exports"
                        ));
                        continue;
                    }
                }
            };
            for u in uses {
                let t = &u.target;
                let free = t.folder == "error"
                    || FREE_MATH
                        .iter()
                        .any(|(f, m)| t.folder == *f && t.module.as_deref() == Some(*m));
                let allowed = if row.prelude_only {
                    u.via_prelude
                } else {
                    t.folder == folder
                        || free
                        || row.folders.contains(&t.folder)
                        || row.may_use.iter().any(|a| match a.split_once("::") {
                            Some((f, m)) => t.folder == f && t.module.as_deref() == Some(m),
                            None => *a == t.folder,
                        })
                };
                let edge = layer_of(&t.folder)
                    .filter(|&tl| tl != layer && !free)
                    .map(|tl| (layer_name(layer), layer_name(tl)));
                if let Some((a, b)) = &edge {
                    out.graph.entry(a.clone()).or_default().insert(b.clone());
                }
                let excused = !allowed
                    && exceptions
                        .iter()
                        .any(|(f, to, _)| *f == u.file && *to == t.folder);
                if let (Some((a, b)), false) = (&edge, excused) {
                    out.strict.entry(a.clone()).or_default().insert(b.clone());
                }
                if allowed {
                    continue;
                }
                let what = format!(
                    "{}:{}: `{}` uses `{}{}`",
                    u.file,
                    u.line,
                    u.path,
                    t.folder,
                    t.module
                        .as_deref()
                        .map(|m| format!("::{m}"))
                        .unwrap_or_default()
                );
                match exceptions
                    .iter()
                    .position(|(f, to, _)| *f == u.file && *to == t.folder)
                {
                    Some(k) => {
                        used_exceptions.insert(k);
                        out.excused
                            .push(format!("{what} (known exception: {})", exceptions[k].2));
                    }
                    None => out.violations.push(format!(
                        "{what}, which the row `{}` of the table \"Layers\" in src/lib.rs \
                         does not allow",
                        layer_name(layer)
                    )),
                }
            }
        }
    }
    for (k, e) in exceptions.iter().enumerate() {
        if !used_exceptions.contains(&k) {
            out.unused_exceptions.push(format!("{} -> {}", e.0, e.1));
        }
    }
    // Cycles in the layer graph, excused edges excluded: those that remain are real.
    out.cycles = find_cycles(&out.strict);
    out
}

/// One cycle per strongly connected component with more than one node, as "a -> b -> a".
fn find_cycles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let mut cycles = Vec::new();
    let mut reported: BTreeSet<String> = BTreeSet::new();
    for start in g.keys() {
        // Depth-first search for a path back to `start`.
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut seen = BTreeSet::new();
        while let Some((node, path)) = stack.pop() {
            for next in g.get(&node).into_iter().flatten() {
                if next == start {
                    let mut members: Vec<String> = path.clone();
                    members.sort();
                    if reported.insert(members.join(",")) {
                        cycles.push(format!("{} -> {start}", path.join(" -> ")));
                    }
                } else if seen.insert(next.clone()) {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    cycles
}

/// Every .rs file under `dir`, with its path relative to `root`.
fn sources(root: &Path, dir: &str, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<_> = std::fs::read_dir(root.join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let rel = p
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if p.is_dir() {
            sources(root, &rel, out);
        } else if rel.ends_with(".rs") {
            out.push((rel, std::fs::read_to_string(&p).unwrap()));
        }
    }
}

#[test]
fn the_crate_follows_its_layer_table_and_its_folder_graph_has_no_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib_rs = std::fs::read_to_string(root.join("src/lib.rs")).unwrap();
    let mut files = Vec::new();
    sources(root, "src", &mut files);
    sources(root, "energies", &mut files);
    let out = check(&lib_rs, &files, KNOWN_EXCEPTIONS);
    println!("module dependency graph (layer -> layers it uses; error and math omitted):");
    for (from, to) in &out.graph {
        println!(
            "  {from} -> {}",
            to.iter().cloned().collect::<Vec<_>>().join(", ")
        );
    }
    for e in &out.excused {
        println!("  excused: {e}");
    }
    for e in &out.unused_exceptions {
        println!(
            "  NOTE: the known exception {e} is no longer needed: delete it from tests/suite/layers.rs"
        );
    }
    assert!(
        out.violations.is_empty() && out.cycles.is_empty(),
        "forbidden dependencies:\n  {}\ncycles:\n  {}",
        out.violations.join("\n  "),
        out.cycles.join("\n  ")
    );
    // The table is read, not empty: every folder of src/ has a row and was checked.
    assert!(table(&lib_rs).len() >= 10 && out.graph.contains_key("integrate"));
}

/// The check itself: a forbidden import, an unknown folder, a material in an integrator,
/// a built-in reaching past the prelude and a new cycle all fail; re-exported flat paths
/// resolve to their folders; comments, strings and test modules do not count.
#[test]
fn the_layer_check_fails_on_a_forbidden_import_and_on_a_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib_rs = std::fs::read_to_string(root.join("src/lib.rs")).unwrap();
    let run = |files: &[(&str, &str)]| {
        let files: Vec<(String, String)> = files
            .iter()
            .map(|(p, t)| (p.to_string(), t.to_string()))
            .collect();
        check(&lib_rs, &files, &[])
    };
    // Mesh I/O sees nothing above it, through the flat path `crate::term` too.
    let out = run(&[("src/mesh/x.rs", "use crate::term::Term;\n")]);
    assert_eq!(out.violations.len(), 1, "{:?}", out.violations);
    assert!(
        out.violations[0].contains("src/mesh/x.rs:1") && out.violations[0].contains("assemble")
    );
    // Grouped imports resolve each branch; the math is free for everyone.
    let out = run(&[(
        "src/mesh/x.rs",
        "use crate::{math::det, scalar::Real, error::Result};\nuse crate::{assemble::{system::System}};\n",
    )]);
    assert_eq!(out.violations.len(), 1, "{:?}", out.violations);
    assert!(out.violations[0].contains("x.rs:2"));
    // Integrators see no material, by any path; a constraint is allowed.
    let out = run(&[(
        "src/integrate/x.rs",
        "use crate::constraint::Constraint;\nfn f() { let _ = crate::energies::NeoHookean::new; }\nuse crate::density::EnergyDensity;\nuse crate::Tet4;\n",
    )]);
    assert_eq!(out.violations.len(), 3, "{:?}", out.violations);
    // A built-in sees only the prelude.
    let out = run(&[(
        "energies/x.rs",
        "use crate::prelude::*;\nuse crate::ad::first_piola;\n",
    )]);
    assert_eq!(out.violations.len(), 1, "{:?}", out.violations);
    // A folder without a row fails.
    assert_eq!(run(&[("src/newstage/mod.rs", "")]).violations.len(), 1);
    // Comments, strings, char literals and unit tests do not count.
    let out = run(&[(
        "src/mesh/x.rs",
        "// use crate::term::Term;\n/* crate::newton */ const S: &str = \"crate::newton\";\nconst C: char = '{';\n#[cfg(test)]\nmod tests { use crate::System; }\n",
    )]);
    assert!(out.violations.is_empty(), "{:?}", out.violations);
    // A cycle: linear algebra using the assembly, which uses linear algebra.
    let out = run(&[
        ("src/linalg/x.rs", "use crate::assembly::Assembly;\n"),
        ("src/assemble/y.rs", "use crate::linear_solver::Cholesky;\n"),
    ]);
    assert_eq!(out.violations.len(), 1);
    assert_eq!(out.cycles.len(), 1, "{:?}", out.cycles);
}
