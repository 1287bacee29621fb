//! Diagnostic codes are defined in one place per crate (`grammar/src/codes.rs`,
//! `compiler/src/codes.rs`), documented in docs/language.md, and nothing
//! else in the passes spells a code out.

use ctool_grammar::codes::Code;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const HERE: &str = env!("CARGO_MANIFEST_DIR");

fn all_codes() -> Vec<Code> {
    ctool_grammar::codes::ALL.iter().chain(ctool_compiler::codes::ALL).copied().collect()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

/// Every file under `dir` whose name ends in `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("cannot read {}: {e}", d.display())) {
            let p = e.expect("directory entry").path();
            if p.is_dir() {
                todo.push(p);
            } else if p.to_string_lossy().ends_with(ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The codes written in `text`: `ctool::` and two more `::`-separated words
/// of lowercase letters, digits and `-` (so `ctool::check::*` is none).
fn codes_in(text: &str) -> BTreeSet<String> {
    let word = |s: &str| s.bytes().take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == b'-').count();
    let mut out = BTreeSet::new();
    for (at, _) in text.match_indices("ctool::") {
        let rest = &text[at + "ctool::".len()..];
        let family = word(rest);
        if family == 0 || !rest[family..].starts_with("::") {
            continue;
        }
        let name = word(&rest[family + 2..]);
        if name > 0 {
            out.insert(text[at..at + "ctool::".len() + family + 2 + name].to_string());
        }
    }
    out
}

#[test]
fn every_code_is_defined_once() {
    let mut seen = BTreeSet::new();
    for c in all_codes() {
        assert!(seen.insert(c.code), "`{}` is in both tables or twice in one", c.code);
    }
}

#[test]
fn every_code_is_documented() {
    let doc = read(&Path::new(HERE).join("../docs/language.md"));
    let missing: Vec<&str> =
        all_codes().iter().map(|c| c.code).filter(|c| !doc.contains(&format!("| `{c}` |"))).collect();
    assert!(missing.is_empty(), "docs/language.md, section 13 has no table row for {missing:?}");
    let known: BTreeSet<&str> = all_codes().iter().map(|c| c.code).collect();
    let unknown: Vec<String> = codes_in(&doc).into_iter().filter(|c| !known.contains(c.as_str())).collect();
    assert!(unknown.is_empty(), "docs/language.md names codes that no table defines: {unknown:?}");
}

#[test]
fn every_code_in_a_snapshot_is_defined() {
    let known: BTreeSet<&str> = all_codes().iter().map(|c| c.code).collect();
    let snapshots = files(&Path::new(HERE).join("snapshots"), ".snap");
    assert!(!snapshots.is_empty(), "no snapshots found");
    let mut found = 0;
    for p in &snapshots {
        for code in codes_in(&read(p)) {
            found += 1;
            assert!(known.contains(code.as_str()), "{}: `{code}` is in no table of codes", p.display());
        }
    }
    assert!(found > 0, "no code found in any snapshot");
}

#[test]
fn no_code_is_spelt_out_outside_the_codes_files() {
    let mut offenders = Vec::new();
    for dir in ["../grammar/src", "../compiler/src"] {
        for p in files(&Path::new(HERE).join(dir), ".rs") {
            if p.file_name().is_some_and(|n| n == "codes.rs") {
                continue;
            }
            for (i, line) in read(&p).lines().enumerate() {
                if line.contains("\"ctool::") {
                    offenders.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
                }
            }
        }
    }
    assert!(offenders.is_empty(), "use the constants of codes.rs instead of:\n{}", offenders.join("\n"));
}
