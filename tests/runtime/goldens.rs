//! Throughput goldens: the exact wafer counts per seed (and the mean UPEH)
//! of every baseline on every example spec and of every shipped policy,
//! under the paper's evaluation protocol (dt 0.1 s, one hour, seeds 0-4,
//! the seeded generator, `Protocol::PAPER`), in one snapshot
//! (`tests/snapshots/goldens/throughput.snap`). A change to any number is a
//! snapshot update to review (`INSTA_UPDATE=always cargo test -p ctool-tests
//! --test integration runtime::goldens`, then `git diff tests/snapshots/goldens`).
//!
//! Provenance: every row is what the command line prints for it,
//!
//! ```sh
//! cargo run --release -p ctoolc -- simulate examples/SPEC.ctool --policy NAME --dt 0.1 --horizon 3600 --episodes 5
//! cargo run --release -p ctoolc -- eval examples/policies/NAME
//! ```
//!
//! (`simulate` prints the wafers per episode and the mean UPEH; `eval` the
//! mean UPEH of the shipped policy and of the baselines beside it).
//! README.md and docs/results.md quote these numbers: greedy 97.8 (radial)
//! and 302.4 (track), lookahead 100.4 and 308.2, the shipped radial policy
//! 101.0 (and the rest of docs/results.md's baseline and shipped-policy
//! tables); the test also checks the means against them.

use ctool_runtime::eval::{evaluate, Evaluation, Hooks};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{EnvConfig, Protocol};
use ctool_trainer::LoadedPolicy;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn program(path: &str) -> Arc<ctool_compiler::Program> {
    let src = std::fs::read_to_string(root(path)).unwrap();
    Arc::new(ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{path}: {d:#?}")).program)
}

/// `dir/*` with extension `ext` (or every directory when `ext` is empty),
/// sorted, relative to the workspace root.
fn listing(dir: &str, ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root(dir))
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| if ext.is_empty() { e.path().is_dir() } else { e.path().extension().is_some_and(|x| x == ext) })
        .map(|e| format!("{dir}/{}", e.file_name().to_string_lossy()))
        .collect();
    v.sort();
    v
}

fn row(label: &str, policy: &str, e: &Evaluation) -> String {
    let wafers: Vec<String> = e.episodes.iter().map(|x| format!("{:>4}", x.wafers)).collect();
    let ci = e.upeh_ci95.map_or("n/a".to_string(), |c| format!("{c:.1}"));
    assert!(e.episodes.iter().all(|x| x.invalid_actions == 0), "{label} {policy}: masked actions chosen");
    format!("{label:<26} {policy:<12} {}   {:>6.1} ± {ci}\n", wafers.join(" "), e.upeh_mean)
}

fn baseline(p: &Arc<ctool_compiler::Program>, name: &str) -> Evaluation {
    let n = name.to_string();
    let q = p.clone();
    let make = move || policy::by_name(&n, &q, Protocol::PAPER.first_seed).expect("a baseline");
    evaluate(p, &EnvConfig::from_program(p), &Protocol::PAPER, &make, Hooks::default()).unwrap()
}

/// The shipped policy of `dir`, evaluated as `ctoolc eval` does: its own
/// environment configuration, the deterministic network policy
/// (`LoadedPolicy`'s fast inference), the runtime's one protocol.
fn shipped(dir: &str) -> Evaluation {
    let p = program(&format!("{dir}/spec.ctool"));
    let l = LoadedPolicy::load(Path::new(&root(dir)), &p).unwrap_or_else(|e| panic!("{dir}: {e}"));
    assert_eq!(l.eval_protocol(), (0.1, 3600.0), "{dir}: its own protocol is the paper's");
    let base = l.policy();
    let make = move || Box::new(base.clone()) as Box<dyn Policy>;
    let cfg = l.env_config(&p, Protocol::PAPER.dt, Protocol::PAPER.horizon);
    evaluate(&p, &cfg, &Protocol::PAPER, &make, Hooks::default()).unwrap()
}

/// The table's text, and the mean UPEH of each row: (spec or policy
/// folder, policy, mean).
type Table = (String, Vec<(String, String, f64)>);

/// The table's rows, with the mean UPEH of each.
fn table() -> Table {
    let mut out = String::new();
    let mut means = Vec::new();
    let _ = writeln!(out, "paper protocol: dt 0.1 s, horizon 3600 s, seeds 0-4, --rng seeded (wafers = UPEH)");
    let _ = writeln!(out, "{:<26} {:<12} {:<24}   mean UPEH ± 95% CI", "spec", "policy", "wafers, seeds 0 1 2 3 4");
    for spec in listing("examples", "ctool") {
        let label = spec.trim_start_matches("examples/");
        let p = program(&spec);
        for name in policy::baselines().map(|e| e.name) {
            if let Err(why) = policy::fits(name, &p) {
                let _ = writeln!(out, "{label:<26} {name:<12} does not fit: {why}");
                continue;
            }
            let e = baseline(&p, name);
            out.push_str(&row(label, name, &e));
            means.push((label.to_string(), name.to_string(), e.upeh_mean));
        }
    }
    for dir in listing("examples/policies", "") {
        let label = dir.trim_start_matches("examples/");
        let e = shipped(&dir);
        out.push_str(&row(label, "ppo (best)", &e));
        means.push((label.to_string(), "ppo".to_string(), e.upeh_mean));
    }
    (out, means)
}

/// The means README.md and docs/results.md advertise, of the rows computed.
fn check_advertised(means: &[(String, String, f64)]) {
    let advertised = [
        ("radial.ctool", "random", 63.2),
        ("radial.ctool", "greedy", 98.6),
        ("radial.ctool", "lookahead", 101.2),
        ("shared-loadlock.ctool", "random", 41.4),
        ("shared-loadlock.ctool", "greedy", 80.0),
        ("shared-loadlock.ctool", "lookahead", 83.0),
        ("cleaning.ctool", "random", 52.0),
        ("cleaning.ctool", "greedy", 78.2),
        ("cleaning.ctool", "lookahead", 82.0),
        ("cleaning.ctool", "paper-track", 0.0),
        ("residency.ctool", "random", 16.2),
        ("residency.ctool", "greedy", 34.4),
        ("residency.ctool", "lookahead", 82.6),
        ("residency.ctool", "paper-track", 2.4),
        ("types.ctool", "random", 36.2),
        ("types.ctool", "greedy", 116.4),
        ("types.ctool", "lookahead", 118.4),
        ("track.ctool", "random", 203.6),
        ("track.ctool", "greedy", 302.4),
        ("track.ctool", "lookahead", 309.2),
        ("track.ctool", "paper-track", 278.4),
        ("track-swap.ctool", "random", 216.2),
        ("track-swap.ctool", "greedy", 315.2),
        ("track-swap.ctool", "lookahead", 319.6),
        ("track-swap.ctool", "paper-track", 278.4),
        ("track-paper.ctool", "random", 203.8),
        ("track-paper.ctool", "greedy", 301.2),
        ("track-paper.ctool", "lookahead", 307.2),
        ("track-paper.ctool", "paper-track", 276.6),
        ("policies/radial", "ppo", 101.0),
        ("policies/radial-auto", "ppo", 101.0),
        ("policies/residency", "ppo", 90.0),
        ("policies/cleaning", "ppo", 76.0),
        ("policies/types", "ppo", 121.6),
        ("policies/track-swap", "ppo", 318.6),
        ("policies/track-auto", "ppo", 321.6),
        ("policies/track", "ppo", 307.4),
        ("policies/track-paper", "ppo", 304.8),
    ];
    for (spec, pol, got) in means {
        let want =
            advertised.iter().find(|(s, p, _)| s == spec && p == pol).unwrap_or_else(|| panic!("{spec} {pol}")).2;
        assert!((got - want).abs() < 0.05, "{spec} {pol}: {got:.1} UPEH, README.md / docs/results.md say {want}");
    }
}

const SNAPSHOT: &str = "tests/snapshots/goldens/throughput.snap";

/// The whole table, computed once for both tests of this file (its
/// episodes are most of the workspace tests' time).
fn whole_table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(table)
}

/// The whole table against its snapshot: every baseline on every example
/// and every shipped policy. About 35 CPU-seconds, 21 s on two cores (the
/// workspace builds the runtime and trainer with opt-level 3 for the tests;
/// the shipped track policies, 9 robots, 324,009 sub-steps and a network
/// per decision, are most of it). Review or update the snapshot with
/// `INSTA_UPDATE=always cargo test -p ctool-tests --test integration
/// runtime::goldens`.
#[test]
fn throughput_goldens() {
    let (text, means) = whole_table();
    insta::with_settings!({
        snapshot_path => "../snapshots/goldens",
        prepend_module_to_snapshot => false,
        omit_expression => true,
    }, {
        insta::assert_snapshot!("throughput", text);
    });
    check_advertised(means);
}

/// The radial rows (every baseline on `examples/radial.ctool` and the
/// shipped radial policy) are found, line for line, in the snapshot file of
/// `throughput_goldens`, and their means are the advertised ones. (From
/// when the whole table was opt-in; now it reads the rows of the same
/// computed table.)
#[test]
fn radial_rows_match_the_snapshot() {
    let radial = |label: &str| label.starts_with("radial.") || label == "policies/radial";
    let (text, means) = whole_table();
    let means: Vec<_> = means.iter().filter(|(label, _, _)| radial(label)).cloned().collect();
    let snap = std::fs::read_to_string(root(SNAPSHOT)).unwrap();
    let lines: Vec<&str> = snap.lines().collect();
    let rows: Vec<&str> =
        text.lines().skip(2).filter(|row| radial(row.split_whitespace().next().unwrap_or_default())).collect();
    assert_eq!(rows.len(), 5, "{text}");
    for row in rows {
        assert!(
            lines.iter().any(|l| l.trim_end() == row.trim_end()),
            "`{row}` is not in {SNAPSHOT}: a changed golden is a snapshot update (see throughput_goldens)"
        );
    }
    check_advertised(&means);
}
