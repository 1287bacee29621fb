//! Every counterexample that the deadlock analysis reports for the fixtures
//! of `tests/fixtures/deadlock/` (and for the reference's radial config,
//! imported) is replayed in the simulator, and the tool really stops:
//!
//! * the trace goes through its JSON form (`ctool-deadlock-trace/1`);
//! * each action is sent once every robot is idle and the action is valid
//!   under the mask, with the robots' no-ops in between (processing and
//!   pump-back finish meanwhile), so every guard sees exactly the state the
//!   analysis saw;
//! * the final state holds the wafers the trace says;
//! * then a random scheduler that only takes valid actions runs for a long
//!   time: after a deadlock no wafer is ever completed again; after a stuck
//!   wafer, other wafers still complete but the stuck ones never do.

use ctool_compiler::deadlock::{Kind, Options, Phase, Trace};
use ctool_program::ActionId;
use ctool_runtime::policy::{Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// `(name, source)` of every deadlock fixture, then the imported reference radial.
fn specs() -> Vec<(String, String)> {
    let mut files: Vec<String> = std::fs::read_dir(root("tests/fixtures/deadlock"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".ctool"))
        .collect();
    files.sort();
    let mut out: Vec<(String, String)> = files
        .into_iter()
        .map(|f| (f.clone(), std::fs::read_to_string(root(&format!("tests/fixtures/deadlock/{f}"))).unwrap()))
        .collect();
    let json = std::fs::read_to_string(root("tests/data/reference/radial.json")).unwrap();
    out.push(("radial.json".into(), ctool_compiler::import::import_json(&json, "radial").unwrap().text));
    out
}

fn idle(env: &Env) -> bool {
    env.state().robots.iter().all(|r| r.remaining == 0.0 && r.action.is_none())
}

fn noop(env: &Env) -> ActionId {
    env.noop()
}

/// Sends `id` once every robot is idle, it is that robot's turn and the
/// action is valid; no-ops until then.
fn send(env: &mut Env, id: ActionId, what: &str) {
    let robot = env.program().action(id).robot;
    for _ in 0..2_000_000 {
        if env.current_robot() == robot && idle(env) && env.is_valid(id) {
            let r = env.step(id);
            assert!(!r.invalid, "{what}: action {id} refused");
            return;
        }
        let n = noop(env);
        env.step(n);
    }
    panic!("{what}: action {id} never became valid");
}

/// The wafer ID at a trace location (`Module` or `ROBOT.ARM`).
fn wafer_at(env: &Env, at: &str) -> (u32, u32) {
    let p = env.program();
    let s = env.state();
    if let Some(m) = p.modules.iter().position(|m| m.name == at) {
        return (s.modules[m].slot.wafer, s.modules[m].slot.step);
    }
    let (robot, arm) = at.rsplit_once('.').expect("ROBOT.ARM");
    let r = p.robots.iter().position(|r| r.name == robot).expect("a robot");
    let slot = s.robots[r].arms[arm.parse::<usize>().unwrap() - 1];
    (slot.wafer, slot.step)
}

#[test]
fn every_reported_trace_stops_the_tool_in_the_simulator() {
    let mut replayed = 0;
    for (name, src) in specs() {
        let a = ctool_compiler::analyse_source(&src, &Options::default()).unwrap();
        let program = Arc::new(a.compiled.program.clone());
        for cex in a.analysis.counterexamples() {
            let trace = Trace::new(&a.compiled.tool, &program, &src, cex);
            let trace = Trace::from_json(&trace.to_json()).unwrap();
            assert_eq!(trace.program_hash, program.hash, "{name}");
            assert!(trace.actions.iter().all(|x| x.phase == Phase::Atomic), "{name}: overlapping actions");
            let mut cfg = EnvConfig::from_program(&program);
            cfg.horizon = 1.0e7;
            let mut env = Env::new(program.clone(), cfg).unwrap();
            env.reset(1);
            for (i, x) in trace.actions.iter().enumerate() {
                send(&mut env, ActionId(x.id), &format!("{name} step {}", i + 1));
            }
            // Let the last action complete.
            for _ in 0..100_000 {
                if idle(&env) {
                    break;
                }
                let n = noop(&env);
                env.step(n);
            }
            for w in &trace.state {
                let (id, step) = wafer_at(&env, &w.at);
                assert!(id != 0 && step == w.step as u32, "{name}: {} should hold a step-{} wafer", w.at, w.step);
            }
            let done = env.done_count();
            let stuck: Vec<u32> = trace.state.iter().filter(|w| w.stuck).map(|w| wafer_at(&env, &w.at).0).collect();
            // A long run of valid random actions.
            let mut policy = RandomPolicy::new(7);
            let until = env.time() + 20_000.0;
            while env.time() < until {
                let act = policy.act(&env);
                let r = env.step(act);
                assert!(!r.invalid, "{name}: the random policy took a masked action");
            }
            match trace.kind {
                Kind::Deadlock => assert_eq!(env.done_count(), done, "{name}: wafers still finish after the deadlock"),
                Kind::StuckWafer => {
                    assert!(
                        env.done_count() > done,
                        "{name}: nothing finishes any more; not a stuck wafer but a deadlock"
                    );
                    let s = env.state();
                    for id in &stuck {
                        let still = s.modules.iter().any(|m| m.slot.wafer == *id)
                            || s.robots.iter().any(|r| r.arms.iter().any(|x| x.wafer == *id));
                        assert!(still, "{name}: stuck wafer {id} has finished");
                    }
                }
                Kind::Blocked => {}
            }
            replayed += 1;
        }
    }
    assert!(replayed >= 10, "only {replayed} traces replayed");
}
