//! The shape of the house (docs/architecture.md), checked on the sources:
//! no import circle between the modules of a crate, no source file over 900
//! lines, and the runtime and trainer built on the program crate only (no
//! parser, graph library or diagnostics renderer in their dependencies).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const CRATES: &[&str] = &["grammar", "program", "compiler", "runtime", "trainer", "cli"];

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file (`src/a/b.rs` and `src/a/b/mod.rs` are `a::b`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib" || p == "main") {
        parts.pop();
    }
    parts
}

/// The code before the first `#[cfg(test)]`, without line comments.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Paths `crate::a::b` and `super::a` (also inside `use ...::{x, y}`),
/// resolved to module paths relative to the crate root.
fn referenced_paths(module: &[String], is_mod_rs: bool, code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    for (prefix, base) in [
        ("crate::", Vec::new()),
        ("super::", {
            // `super` of a.rs is its parent; of a/mod.rs (module a) it is a's parent.
            let _ = is_mod_rs;
            module[..module.len().saturating_sub(1)].to_vec()
        }),
    ] {
        let mut rest = code;
        while let Some(i) = rest.find(prefix) {
            let before = rest[..i].chars().next_back();
            rest = &rest[i + prefix.len()..];
            if before.is_some_and(|c| ident(c) || c == ':') {
                continue; // `super::super::` is handled by the first one only
            }
            let mut base = base.clone();
            let mut r = rest;
            while let Some(t) = r.strip_prefix("super::") {
                base.pop();
                r = t;
            }
            if let Some(group) = r.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let segs: Vec<String> =
                        item.trim().split("::").map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
                    if !segs.is_empty() {
                        out.push(base.iter().cloned().chain(segs).collect());
                    }
                }
            } else {
                let end = r.find(|c: char| !(ident(c) || c == ':')).unwrap_or(r.len());
                let segs: Vec<String> = r[..end].split("::").filter(|s| !s.is_empty()).map(str::to_string).collect();
                out.push(base.iter().cloned().chain(segs).collect());
            }
        }
    }
    out
}

#[test]
fn no_import_circle_between_the_modules_of_a_crate() {
    let mut cycles = Vec::new();
    for krate in CRATES {
        let src = Path::new(ROOT).join(krate).join("src");
        let mut files = Vec::new();
        rs_files(&src, &mut files);
        let modules: BTreeMap<Vec<String>, PathBuf> = files.iter().map(|f| (module_of(&src, f), f.clone())).collect();
        let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
        for (m, f) in &modules {
            // The crate root takes part too (it only declares and re-exports,
            // `crate_roots_only_declare_and_reexport`, so its own edges all
            // go to its descendants: a path through it back up is a circle).
            let is_mod = f.file_name().is_some_and(|n| n == "mod.rs");
            let text = std::fs::read_to_string(f).unwrap();
            for path in referenced_paths(m, is_mod, &code(&text)) {
                // The deepest module the path names (the root for an item of its own).
                let target = (0..=path.len()).rev().map(|k| path[..k].to_vec()).find(|p| modules.contains_key(p));
                if let Some(t) = target {
                    // A module may use its own descendants (it contains them).
                    if t != *m && !t.starts_with(m) {
                        edges.entry(m.clone()).or_default().insert(t);
                    }
                }
            }
        }
        // Every module that can reach itself is on a circle.
        for start in edges.keys() {
            let mut seen = BTreeSet::new();
            let mut stack: Vec<(Vec<String>, Vec<Vec<String>>)> = vec![(start.clone(), vec![start.clone()])];
            while let Some((m, path)) = stack.pop() {
                for n in edges.get(&m).into_iter().flatten() {
                    if n == start {
                        let names: Vec<String> = path.iter().chain([start]).map(|p| p.join("::")).collect();
                        cycles.push(format!("{krate}: {}", names.join(" -> ")));
                    } else if seen.insert(n.clone()) {
                        let mut p = path.clone();
                        p.push(n.clone());
                        stack.push((n.clone(), p));
                    }
                }
            }
        }
    }
    assert!(cycles.is_empty(), "import circles:\n{}", cycles.join("\n"));
}

#[test]
fn no_source_file_over_900_lines() {
    let mut long = Vec::new();
    for krate in CRATES {
        let mut files = Vec::new();
        rs_files(&Path::new(ROOT).join(krate).join("src"), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            // Unit tests at the end of a file do not count.
            let n = text.split("#[cfg(test)]").next().unwrap_or("").lines().count();
            if n > 900 {
                long.push(format!("{} ({n} lines)", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "files over 900 lines: {long:?}");
}

#[test]
fn runtime_and_trainer_do_not_depend_on_the_compiler() {
    for krate in ["program", "runtime", "trainer"] {
        let manifest = std::fs::read_to_string(Path::new(ROOT).join(krate).join("Cargo.toml")).unwrap();
        for banned in ["ctool-compiler", "ctool-grammar", "pest", "petgraph", "miette"] {
            assert!(
                !manifest.lines().any(|l| l.trim_start().starts_with(banned)),
                "{krate}/Cargo.toml depends on {banned}"
            );
        }
    }
}

/// The Python package is a front end beside the command line, not above
/// it: it renders diagnostics with the grammar crate's renderer, and no
/// library crate depends on the CLI either.
#[test]
fn nothing_depends_on_the_command_line() {
    for krate in ["grammar", "program", "compiler", "runtime", "trainer", "python"] {
        let manifest = std::fs::read_to_string(Path::new(ROOT).join(krate).join("Cargo.toml")).unwrap();
        let deps = manifest.split("[dev-dependencies]").next().unwrap_or_default();
        assert!(
            !deps.lines().any(|l| l.trim_start().starts_with("ctoolc")),
            "{krate}/Cargo.toml depends on the command line (ctoolc)"
        );
    }
}

/// Each crate's integration tests are one binary (`tests/main.rs`, every
/// file a module; docs/testing.md): with `autotests = false` a file that
/// main.rs does not declare would never run, so every `.rs` file under the
/// tests folder must be a module of it.
#[test]
fn every_integration_test_file_is_a_module_of_the_binary() {
    let mut undeclared = Vec::new();
    for (krate, tests) in
        [("compiler", "compiler/tests"), ("runtime", "runtime/tests"), ("cli", "cli/tests"), ("tests", "tests")]
    {
        let dir = Path::new(ROOT).join(tests);
        let main = std::fs::read_to_string(dir.join("main.rs")).unwrap_or_else(|e| panic!("{krate}: {e}"));
        // The module paths main.rs declares: `mod a;` and `mod a { mod b; }`.
        let mut declared = BTreeSet::new();
        // The blocks open at this line: a module's name, or None for another block.
        let mut open: Vec<Option<String>> = Vec::new();
        for line in code(&main).lines().map(str::trim) {
            let module = line.strip_prefix("mod ").or_else(|| line.strip_prefix("pub mod "));
            if let Some(rest) = module {
                let name = rest.trim_end_matches([';', '{', ' ']).to_string();
                if rest.ends_with('{') {
                    open.push(Some(name));
                } else {
                    let mut path: Vec<String> = open.iter().flatten().cloned().collect();
                    path.push(name);
                    declared.insert(path.join("::"));
                }
            } else if line.ends_with('{') {
                open.push(None);
            } else if line.starts_with('}') {
                open.pop();
            }
        }
        let mut files = Vec::new();
        rs_files(&dir, &mut files);
        for f in files {
            // Data folders hold no Rust; the tests crate's lib.rs is its (empty) library.
            if f == dir.join("main.rs") || (krate == "tests" && f == dir.join("lib.rs")) {
                continue;
            }
            let module = module_of(&dir, &f).join("::");
            if !declared.contains(&module) {
                undeclared.push(format!("{}: declare the module `{module}` in {tests}/main.rs", f.display()));
            }
        }
    }
    assert!(undeclared.is_empty(), "test files that no test binary runs:\n{}", undeclared.join("\n"));
}

/// A crate root declares modules and re-exports their items, and holds no
/// code of its own: code there would be reached as `crate::f` by the modules
/// it contains, an import circle through the root (the compiler's pipeline
/// lived in lib.rs that way; it is `compiler/src/pipeline.rs` now).
#[test]
fn crate_roots_only_declare_and_reexport() {
    let mut offending = Vec::new();
    for krate in CRATES {
        let lib = Path::new(ROOT).join(krate).join("src/lib.rs");
        let text = std::fs::read_to_string(&lib).unwrap();
        for (i, line) in code(&text).lines().enumerate() {
            let l = line.trim_start().trim_start_matches("pub ").trim_start_matches("pub(crate) ");
            if ["fn ", "struct ", "enum ", "impl ", "impl<", "trait ", "const ", "static "]
                .iter()
                .any(|k| l.starts_with(k))
            {
                offending.push(format!("{krate}/src/lib.rs:{}: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        offending.is_empty(),
        "code in a crate root (move it into a module and re-export it):\n{}",
        offending.join("\n")
    );
}
