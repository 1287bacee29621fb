//! Every ```ctool block of the documentation is a test.
//!
//! The info string says what the block is:
//! * ```` ```ctool ````: a complete tool; it must pass `ctoolc check` (every
//!   pass and the deadlock analysis) without an error.
//! * ```` ```ctool fail=CODE ````: a complete tool shown for its mistake; the
//!   checks must report an error with diagnostic code `CODE`.
//! * ```` ```ctool fragment ````: a part of a tool (a few items, a block);
//!   inside `tool doc { ... }` it must parse.
//!
//! Any other word after `ctool` is refused, so a typo cannot turn a test off.

use ctool_compiler::deadlock::Options;
use std::path::{Path, PathBuf};

const HERE: &str = env!("CARGO_MANIFEST_DIR");

/// A fenced ```ctool block.
struct Block {
    file: String,
    line: usize,
    info: String,
    text: String,
}

fn markdown_files() -> Vec<PathBuf> {
    let root = Path::new(HERE).join("..");
    let mut v: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    v.push(root.join("README.md"));
    v.sort();
    v
}

fn blocks(path: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let file = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        match open.take() {
            Some(mut b) => {
                if t.starts_with("```") {
                    out.push(b);
                } else {
                    b.text.push_str(line);
                    b.text.push('\n');
                    open = Some(b);
                }
            }
            None => {
                if let Some(info) = t.strip_prefix("```ctool") {
                    if info.is_empty() || info.starts_with(' ') {
                        open = Some(Block {
                            file: file.clone(),
                            line: i + 1,
                            info: info.trim().to_string(),
                            text: String::new(),
                        });
                    }
                }
            }
        }
    }
    assert!(open.is_none(), "{file}: a ```ctool block is never closed");
    out
}

/// `Err` says why the block does not do what its info string says.
fn run(b: &Block) -> Result<(), String> {
    if b.info == "fragment" {
        let wrapped = format!("tool doc {{\n{}\n}}\n", b.text);
        return ctool_grammar::parse(&wrapped)
            .map(|_| ())
            .map_err(|d| format!("does not parse inside a tool: {}", codes(&d).join(", ")));
    }
    let expect = match b.info.as_str() {
        "" => None,
        s => match s.strip_prefix("fail=") {
            Some(code) => Some(code.to_string()),
            None => return Err(format!("unknown info string `ctool {s}` (use `fragment` or `fail=CODE`)")),
        },
    };
    let errors = match ctool_compiler::analyse_source(&b.text, &Options::default()) {
        Ok(a) => {
            let mut d = a.compiled.warnings.clone();
            d.extend(a.analysis.diagnostics);
            errors(&d)
        }
        Err(d) => errors(&d),
    };
    match (expect, errors.is_empty()) {
        (None, true) => Ok(()),
        (None, false) => Err(format!("fails `check`: {}", errors.join(", "))),
        (Some(code), _) if errors.contains(&code) => Ok(()),
        (Some(code), true) => Err(format!("passes `check`, but is marked to fail with {code}")),
        (Some(code), false) => Err(format!("marked to fail with {code}, but fails with {}", errors.join(", "))),
    }
}

fn codes(d: &ctool_grammar::Diagnostics) -> Vec<String> {
    d.iter().map(|d| d.code.to_string()).collect()
}

fn errors(d: &ctool_grammar::Diagnostics) -> Vec<String> {
    d.iter().filter(|d| d.is_error()).map(|d| d.code.to_string()).collect()
}

#[test]
fn every_ctool_block_in_the_docs_does_what_it_says() {
    let all: Vec<Block> = markdown_files().iter().flat_map(|p| blocks(p)).collect();
    assert!(all.len() >= 15, "found only {} ```ctool blocks: is the scanner broken?", all.len());
    let failed: Vec<String> =
        all.iter().filter_map(|b| run(b).err().map(|e| format!("{}:{}: {e}", b.file, b.line))).collect();
    assert!(failed.is_empty(), "{} of {} ```ctool blocks fail:\n{}", failed.len(), all.len(), failed.join("\n"));
}

#[test]
fn the_tutorial_has_complete_tools() {
    let tutorial = Path::new(HERE).join("../docs/tutorial.md");
    let b = blocks(&tutorial);
    let passing = b.iter().filter(|b| b.info.is_empty()).count();
    let failing = b.iter().filter(|b| b.info.starts_with("fail=")).count();
    assert!(passing >= 1 && failing >= 1, "docs/tutorial.md: {passing} tools that pass, {failing} that fail");
}
