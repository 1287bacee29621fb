//! The benchmark suite (`suite/`, docs/suite.md): every tool of the
//! committed table checks and is proved (or synthesised), its ceiling and
//! bounds are the committed ones, no committed result is above its bound,
//! and every `.ctool` of `suite/` is in the table. The schedulers' columns
//! are recomputed by `ctoolc suite --check docs/suite.json` (minutes: the
//! planner), not here; greedy is replayed on the small tools.

use ctool_compiler::deadlock::{analyse, Options};
use ctool_runtime::eval::evaluate;
use ctool_runtime::policy::resolve;
use ctool_runtime::EnvConfig;
use ctoolc::cmd::suite::Table;
use std::path::Path;
use std::sync::Arc;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn table() -> Table {
    let text = std::fs::read_to_string(Path::new(ROOT).join("docs/suite.json")).expect("docs/suite.json");
    serde_json::from_str(&text).expect("a suite table")
}

#[test]
fn every_suite_tool_is_proved_with_the_committed_bounds() {
    let t = table();
    assert!(t.rows.len() >= 20, "{} tools", t.rows.len());
    for row in &t.rows {
        let src = std::fs::read_to_string(Path::new(ROOT).join(&row.path)).unwrap();
        let c = ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{}: {d:#?}", row.path));
        let a = analyse(&c.tool, &c.program, &src, &Options::default());
        assert!(a.proved, "{}: not proved", row.path);
        assert_eq!(row.proof == "not proved", !a.proved);
        let b = c.program.bound.as_ref().expect("a bound");
        let h = t.protocol.horizon;
        assert_eq!(r2(c.ceiling.wafers_per_hour), row.ceiling, "{}", row.path);
        assert_eq!(r2(b.steady_wafers_per_hour), row.bound_steady, "{}", row.path);
        assert_eq!(r2(b.wafers_within(h) * 3600.0 / h), row.bound, "{}", row.path);
        assert_eq!(b.mean_wafers_within(h).map(|m| r2(m * 3600.0 / h)), row.mean_bound, "{}", row.path);
        for cell in &row.results {
            // Every episode below the bound of the shortest draws.
            let most = *cell.wafers.iter().max().unwrap() as f64;
            assert!(most <= b.wafers_within(h) + 1e-9, "{}: {} made {most}", row.path, cell.policy);
        }
    }
    let listed: Vec<&str> = t.rows.iter().map(|r| r.path.as_str()).collect();
    for e in std::fs::read_dir(Path::new(ROOT).join("suite")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ctool") {
            let rel = format!("suite/{}", p.file_name().unwrap().to_string_lossy());
            assert!(listed.contains(&rel.as_str()), "{rel} is not in docs/suite.json: run `ctoolc suite`");
        }
    }
}

/// Greedy and the cyclic scheduler on the one-robot tools, as the table
/// says (the evaluation protocol itself: `ctool_runtime::eval::evaluate`).
#[test]
fn greedy_and_cyclic_make_the_committed_counts_on_the_small_tools() {
    let t = table();
    let (mut n, mut cyclic) = (0, 0);
    for row in t.rows.iter().filter(|r| r.robots == 1) {
        let src = std::fs::read_to_string(Path::new(ROOT).join(&row.path)).unwrap();
        let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
        assert!(row.results.iter().any(|c| c.policy == "greedy"), "{}: no greedy column", row.path);
        for cell in row.results.iter().filter(|c| c.policy == "greedy" || c.policy == "cyclic") {
            let make = || resolve(&cell.policy, &p, 0).unwrap();
            let e = evaluate(&p, &EnvConfig::from_program(&p), &t.protocol, &make, Default::default()).unwrap();
            let wafers: Vec<u32> = e.episodes.iter().map(|x| x.wafers).collect();
            assert_eq!(wafers, cell.wafers, "{} {}", row.path, cell.policy);
            cyclic += usize::from(cell.policy == "cyclic");
        }
        n += 1;
    }
    assert!(n >= 8, "{n} one-robot tools");
    assert!(cyclic >= 5, "{cyclic} one-robot tools with a cyclic column");
}
