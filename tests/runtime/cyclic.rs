//! The cyclic scheduler (`runtime::policy::cyclic`): it refuses the tools it
//! cannot schedule with a reason, takes only valid actions, is deterministic
//! at any thread count, and on the suite's robot-bound single-arm tool finds
//! a cycle far better than greedy's (the order the literature calls the
//! backward sequence is one candidate; the one it picks is better).

use super::planner::Checked;
use ctool_program::ActionId;
use ctool_runtime::eval::run_episode;
use ctool_runtime::policy::cyclic::{Cyclic, CyclicOptions};
use ctool_runtime::policy::{self, Greedy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

fn compile(rel: &str) -> Arc<ctool_compiler::Program> {
    compile_text(&std::fs::read_to_string(format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))).unwrap())
}

fn compile_text(src: &str) -> Arc<ctool_compiler::Program> {
    Arc::new(ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{d:#?}")).program)
}

fn env(p: &Arc<ctool_compiler::Program>, horizon: f64) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = 0.1;
    cfg.horizon = horizon;
    Env::new(p.clone(), cfg).unwrap()
}

fn episode(threads: usize, p: &Arc<ctool_compiler::Program>, seed: u64) -> (u32, Vec<ActionId>, Vec<Vec<u32>>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut e = env(p, 3600.0);
        let mut pol = Checked { inner: Cyclic::new(p, CyclicOptions::parse("cyclic", 3).unwrap()), actions: vec![] };
        let st = run_episode(&mut e, &mut pol, seed, |_| {});
        assert_eq!(st.invalid_actions, 0);
        (st.wafers, pol.actions, pol.inner.chosen_orders())
    })
}

#[test]
fn options_are_checked_and_unfit_tools_refused_with_the_reason() {
    assert_eq!(CyclicOptions::parse("cyclic", 4).unwrap(), CyclicOptions { horizon: 900.0, seed: 4 });
    assert_eq!(CyclicOptions::parse("cyclic:h=300,seed=2", 4).unwrap(), CyclicOptions { horizon: 300.0, seed: 2 });
    for bad in ["cyclic:h=0", "cyclic:h=x", "cyclic:seed=-1", "cyclic:order=1"] {
        assert!(policy::check_name(bad, 0).is_err(), "{bad}");
    }
    let dual = compile("suite/dual-2.ctool");
    let why = policy::fits("cyclic", &dual).unwrap_err();
    assert!(why.contains("single-arm") && why.contains("2 arms"), "{why}");
    // The paper's radial tool: its vacuum robot has two arms.
    let radial = compile("examples/radial.ctool");
    assert!(policy::fits("cyclic", &radial).is_err());
    assert!(policy::fits("cyclic", &compile("suite/single-8.ctool")).is_ok());
    // Two robots that both move PM1's wafers on; eight serial chambers (9
    // transfers: 8! orders).
    let two = "tool two {\n handling 2 s\n loadport LoadPort at (0, 0, 0) wafers 50\n \
               module PM1 at (1000, 0, 0) process 30 s\n \
               robot A arms 1 speed 1000 mm/s at (500, 0, 0) { pick arm 1 from LoadPort, PM1\n place arm 1 into LoadPort, PM1 }\n \
               robot B arms 1 speed 1000 mm/s at (500, 0, 0) { pick arm 1 from LoadPort, PM1\n place arm 1 into LoadPort, PM1 }\n \
               recipe LoadPort -> PM1 -> LoadPort\n deadlock auto\n}\n";
    let why = policy::fits("cyclic", &compile_text(two)).unwrap_err();
    assert!(why.contains("by 2 robots"), "{why}");
    let modules: String =
        (1..=8).map(|i| format!(" module PM{i} at ({}, 0, 0) process 30 s\n", 1000 + 300 * i)).collect();
    let chain: String = (1..=8).map(|i| format!("PM{i} -> ")).collect();
    let long = format!(
        "tool long {{\n handling 2 s\n loadport LoadPort at (0, 0, 0) wafers 50\n{modules} \
         robot TM arms 1 speed 1000 mm/s at (500, 0, 0) {{ pick arm 1 from LoadPort, PM*\n place arm 1 into LoadPort, PM* }}\n \
         recipe LoadPort -> {chain}LoadPort\n deadlock auto\n}}\n"
    );
    let why = policy::fits("cyclic", &compile_text(&long)).unwrap_err();
    assert!(why.contains("40320 combinations"), "{why}");
}

#[test]
fn it_is_valid_deterministic_at_any_thread_count_and_beats_greedy_on_a_robot_bound_tool() {
    let p = compile("suite/single-8.ctool");
    let (w1, a1, o1) = episode(1, &p, 5);
    let (w2, a2, o2) = episode(2, &p, 5);
    assert_eq!((w1, &a1, &o1), (w2, &a2, &o2), "the thread count changed the episode");
    // Its five transfers (the steps of the wafers it picks), each once.
    let mut steps = o1[0].clone();
    steps.sort();
    assert_eq!(steps, [1, 2, 3, 4, 5]);
    let mut e = env(&p, 3600.0);
    let greedy = run_episode(&mut e, &mut Greedy::new(&p), 5, |_| {}).wafers;
    assert!(w1 >= greedy + 3, "cyclic {w1} against greedy {greedy}");
}
