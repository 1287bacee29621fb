//! Trace parity: every reference trace replays bit for bit (masks, done
//! counts, distances, observations and rewards).

use ctool_runtime::trace::{replay, Tolerance, Trace};
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The reference config, imported: the traces were recorded with its
/// deadlock patterns (examples/*.ctool may carry more).
fn program(json: &str) -> Arc<ctool_compiler::Program> {
    let text = std::fs::read_to_string(root(&format!("tests/data/reference/{json}"))).unwrap();
    let src = ctool_compiler::import::import_json(&text, json.trim_end_matches(".json")).unwrap().text;
    Arc::new(ctool_compiler::compile_source(&src).unwrap().program)
}

fn check(trace: &str, example: &str) {
    let text = std::fs::read_to_string(root(&format!("tests/data/reference/traces/{trace}"))).unwrap();
    let t = Trace::parse(&text).unwrap();
    match replay(program(example), &t, Tolerance::default()) {
        Ok(n) => assert_eq!(n, t.records.len() as u64),
        Err(m) => panic!("{trace}: {m}"),
    }
}

#[test]
fn radial_none_dt1() {
    check("radial_none_dt1.jsonl", "radial.json");
}
#[test]
fn radial_ref_dt1() {
    check("radial_ref_dt1.jsonl", "radial.json");
}
#[test]
fn radial_ref_dt01() {
    check("radial_ref_dt0.1.jsonl", "radial.json");
}
#[test]
fn track_none_dt1() {
    check("track_none_dt1.jsonl", "track.json");
}
#[test]
fn track_ref_dt1() {
    check("track_ref_dt1.jsonl", "track.json");
}
#[test]
fn track_ref_dt01() {
    check("track_ref_dt0.1.jsonl", "track.json");
}
