//! An event log replays the episode it records (docs/logs.md).

use ctool_runtime::eval::run_episode;
use ctool_runtime::log::EventLog;
use ctool_runtime::policy::Greedy;
use ctool_runtime::{Env, EnvConfig};
use std::sync::Arc;

#[test]
fn log_replays_exactly() {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/radial.ctool")).unwrap();
    let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 0.1;
    cfg.horizon = 400.0;
    let mut env = Env::new(p.clone(), cfg.clone()).unwrap();
    env.set_recording(true);
    env.reset(5);
    let mut log = EventLog::new(Vec::new(), &env, "greedy", 5).unwrap();
    let mut t_before = 0.0;
    let stats = run_episode(&mut env, &mut Greedy::new(&p), 5, |e| {
        log.record(e, t_before).unwrap();
        t_before = e.time();
    });
    let text = String::from_utf8(log.finish(stats.footer()).unwrap()).unwrap();
    let mut issued = std::collections::BTreeMap::new();
    for line in text.lines().skip(1) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        if v["ev"] == "issue" {
            issued.insert(v["i"].as_u64().unwrap(), ctool_program::ActionId(v["action"].as_u64().unwrap() as u32));
        }
    }
    assert!(stats.wafers > 0);
    let mut replay = Env::new(p.clone(), cfg).unwrap();
    replay.reset(5);
    let mut i = 0u64;
    loop {
        let a = issued.get(&i).copied().unwrap_or_else(|| replay.noop());
        let r = replay.step(a);
        assert!(!r.invalid, "sub-step {i}");
        i += 1;
        if r.terminated || r.truncated {
            break;
        }
    }
    assert_eq!(replay.done_count(), stats.wafers);
    assert_eq!(replay.state().moving_dist, stats.moving_dist);
    assert_eq!(i, stats.substeps);
}
