//! Cleaning (docs/semantics.md, "Cleaning"): a module is cleaned after the
//! pick of every N-th wafer, for the time the spec says, takes no wafer
//! meanwhile, and the cleanings are in the log; the bound holds with them
//! (tests/bound.rs draws cleanings in its property test).

use ctool_program::{Command, ModuleId};
use ctool_runtime::policy::{Greedy, Policy};
use ctool_runtime::{Env, EnvConfig, Event};
use std::sync::Arc;

#[test]
fn cleanings_follow_every_nth_pick_and_block_the_module() {
    let src = std::fs::read_to_string(format!("{}/../examples/cleaning.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
    assert_eq!(p.format_version, 3);
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 0.1;
    cfg.horizon = 3600.0;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    env.set_recording(true);
    let mut pol = Greedy::new(&p);
    pol.reset(0);
    env.reset(0);
    let n = p.modules.len();
    let (mut picks, mut cleans) = (vec![0u32; n], vec![0u32; n]);
    // Per module: when its current cleaning ends.
    let mut clean_until = vec![f64::NEG_INFINITY; n];
    loop {
        let r = env.step(pol.act(&env));
        // The pick that starts a cleaning is logged after it (same sub-step).
        for e in env.events() {
            if let Event::Completed { command: Command::Pick, target, .. } = *e {
                if target != p.loadport {
                    picks[target.index()] += 1;
                }
            }
        }
        for e in env.events() {
            match *e {
                Event::Completed { command: Command::Place, target, .. } => {
                    assert!(
                        env.time() >= clean_until[target.index()] - 1e-9,
                        "a place into {} at {} during its cleaning (until {})",
                        p.modules[target.index()].name,
                        env.time(),
                        clean_until[target.index()]
                    );
                }
                Event::Clean { module, duration } => {
                    let m = module.index();
                    let c = p.modules[m].clean.expect("only modules with `clean` are cleaned");
                    assert_eq!(duration, c.time);
                    cleans[m] += 1;
                    // Right after the pick of its (k N)-th wafer.
                    assert_eq!(picks[m], cleans[m] * c.every, "{}", p.modules[m].name);
                    clean_until[m] = env.time() + c.time;
                }
                _ => {}
            }
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    for (m, md) in p.modules.iter().enumerate() {
        match md.clean {
            Some(c) => assert_eq!(cleans[m], picks[m] / c.every, "{}: {} picks", md.name, picks[m]),
            None => assert_eq!(cleans[m], 0),
        }
    }
    let cvd = ModuleId::from_index(2);
    assert!(cleans[cvd.index()] >= 2, "the hour has cleanings: {cleans:?}");
}

/// The observation shows each module's progress towards its next cleaning
/// (docs/semantics.md, "Cleaning"); a tool without cleaning has no such block.
#[test]
fn the_observation_shows_the_cleaning_interval_used() {
    let src = std::fs::read_to_string(format!("{}/../examples/cleaning.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
    let off = p.observation.clean_offset.expect("a cleaning block") as usize;
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 1.0;
    cfg.horizon = 3000.0;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    let mut pol = Greedy::new(&p);
    pol.reset(0);
    env.reset(0);
    let mut wrapped = false;
    loop {
        let r = env.step(pol.act(&env));
        for (m, ms) in env.state().modules.iter().enumerate() {
            let want = p.modules[m].clean.map_or(0.0, |c| ms.since_clean as f64 / c.every as f64);
            assert!((env.obs()[off + m] - want).abs() < 1e-4, "{} at {}", p.modules[m].name, env.time());
            wrapped |= p.modules[m].clean.is_some() && ms.since_clean == 0 && env.state().after > 20;
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    assert!(wrapped, "a cleaning interval restarted");
    let radial = std::fs::read_to_string(format!("{}/../examples/radial.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    assert_eq!(ctool_compiler::compile_source(&radial).unwrap().program.observation.clean_offset, None);
}
