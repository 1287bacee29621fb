//! Golden values of the reference's Env B heuristic (semantics §9.2) and
//! deadlock-freedom of the greedy baseline.

use ctool_runtime::eval::run_episode;
use ctool_runtime::policy::{Greedy, PaperTrack, Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig, RngMode};
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn program(path: &str) -> Arc<ctool_compiler::Program> {
    let src = std::fs::read_to_string(root(path)).unwrap();
    Arc::new(ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{path}: {d:#?}")).program)
}

fn reference_env(p: &Arc<ctool_compiler::Program>, dt: f64, horizon: f64, quirks: bool) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    cfg.rng = RngMode::Reference;
    cfg.reference_quirks = quirks;
    Env::new(p.clone(), cfg).unwrap()
}

#[test]
fn paper_track_dt1_1000s_matches_reference() {
    let p = program("examples/track.ctool");
    let mut env = reference_env(&p, 1.0, 1000.0, true);
    let mut pol = PaperTrack::new(&p);
    let st = run_episode(&mut env, &mut pol, 0, |_| {});
    assert_eq!(st.wafers, 82);
    assert_eq!(st.moving_dist, 803_831);
    assert!((st.reward_sum - 484.655).abs() < 5e-4, "{}", st.reward_sum);
    assert_eq!(st.substeps, 9000);
    assert_eq!(pol.masked(), 0);
}

#[test]
fn paper_track_dt01_3600s_matches_reference() {
    let p = program("examples/track.ctool");
    let mut env = reference_env(&p, 0.1, 3600.0, true);
    let mut pol = PaperTrack::new(&p);
    let st = run_episode(&mut env, &mut pol, 0, |_| {});
    assert_eq!(st.wafers, 278);
    assert_eq!(st.substeps, 324_009);
    assert_eq!(st.moving_dist, 2_874_192);
    assert!((st.reward_sum - 1468.307).abs() < 5e-4, "{}", st.reward_sum);
    let p = program("examples/track-paper.ctool");
    let mut env = reference_env(&p, 0.1, 3600.0, true);
    let st = run_episode(&mut env, &mut PaperTrack::new(&p), 0, |_| {});
    assert_eq!(st.wafers, 276, "the paper's Table IX heuristic value");
}

/// Wafers keep coming out: the last quarter of the run completes wafers.
fn assert_live(path: &str, pol: &mut dyn Policy, seeds: u64) {
    let p = program(path);
    for seed in 0..seeds {
        let mut cfg = EnvConfig::from_program(&p);
        cfg.dt = 1.0;
        cfg.horizon = 2400.0;
        let mut env = match Env::new(p.clone(), cfg) {
            Ok(e) => e,
            Err(e) => {
                // Only the syntax-coverage fixture asks for something the
                // simulator refuses (as the reference would crash on it).
                assert!(path.ends_with("all-settings.ctool"), "{path}: {e}");
                return;
            }
        };
        // Wafers out of the tool: counted, and scrapped ones (residency
        // limits), which leave through the recipe too.
        let out = |e: &Env| e.state().after + e.state().scrapped;
        let mut done_at_1800 = None;
        let mut last = 0;
        let st = run_episode(&mut env, pol, seed, |e| {
            if done_at_1800.is_none() && e.time() >= 1800.0 {
                done_at_1800 = Some(out(e));
            }
            last = out(e);
        });
        assert_eq!(st.invalid_actions, 0, "{path}");
        if last == p.wafers {
            continue; // every wafer of the supply finished
        }
        assert!(
            last > done_at_1800.unwrap_or(0),
            "{path} seed {seed}: no wafer finished after 1800 s ({} in all)",
            st.wafers
        );
    }
}

#[test]
fn greedy_is_live_on_every_example_and_pass_fixture() {
    let mut files =
        vec!["examples/radial.ctool".to_string(), "examples/track.ctool".into(), "examples/track-paper.ctool".into()];
    let mut fixtures: Vec<String> = std::fs::read_dir(root("tests/fixtures/pass"))
        .unwrap()
        .map(|e| format!("tests/fixtures/pass/{}", e.unwrap().file_name().to_string_lossy()))
        .filter(|f| f.ends_with(".ctool"))
        .collect();
    fixtures.sort();
    files.extend(fixtures);
    for f in &files {
        let p = program(f);
        assert_live(f, &mut Greedy::new(&p), 3);
    }
}

#[test]
fn random_policy_only_takes_valid_actions() {
    let p = program("examples/radial.ctool");
    let mut env = Env::new(p.clone(), EnvConfig::from_program(&p)).unwrap();
    let st = run_episode(&mut env, &mut RandomPolicy::new(3), 3, |_| {});
    assert_eq!(st.invalid_actions, 0);
    assert_eq!(st.substeps, 2000);
}

/// An episode that ends frozen with wafers in the tool says when it froze,
/// and one whose load port ran dry says when (`simulate` prints both).
#[test]
fn deadlocks_and_an_empty_supply_are_reported() {
    let p = program("tests/fixtures/deadlock/single-arm-two-stages.ctool");
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 1.0;
    cfg.horizon = 3000.0;
    let mut env = Env::new(p.clone(), cfg.clone()).unwrap();
    let mut dead = 0;
    for seed in 0..8 {
        let st = run_episode(&mut env, &mut RandomPolicy::new(seed), seed, |_| {});
        if let Some(t) = st.deadlocked_at {
            dead += 1;
            assert!(env.stuck() && t <= st.time, "seed {seed}");
            assert!(st.wafers < p.wafers);
        }
    }
    assert!(dead > 0, "the random policy never deadlocked the single-arm tool");
    // Greedy on radial never freezes; a supply of 5 wafers runs out early.
    let src = std::fs::read_to_string(root("examples/radial.ctool")).unwrap().replace("wafers 1000", "wafers 5");
    let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
    let mut env = Env::new(p.clone(), EnvConfig::from_program(&p)).unwrap();
    let st = run_episode(&mut env, &mut Greedy::new(&p), 0, |_| {});
    assert_eq!(st.deadlocked_at, None);
    assert!(st.supply_exhausted_at.is_some_and(|t| t > 0.0 && t < 200.0), "{:?}", st.supply_exhausted_at);
}
