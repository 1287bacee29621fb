//! Property tests of the simulator on random reachable states of every
//! example and pass fixture: the mask VM agrees with a plain evaluation of
//! the rules (semantics §4.2, §5.1), wafers are conserved, unmasked actions
//! are accepted, reservations are never double-booked, and vectorised runs
//! are identical at 1 and 2 threads.

use ctool_compiler::model::Command;
use ctool_compiler::Program;
use ctool_program::ActionId;
use ctool_runtime::policy::{Policy, RandomPolicy};
use ctool_runtime::vec_env::Discount;
use ctool_runtime::{Env, EnvConfig, VecEnv, VecEnvOptions};
use proptest::prelude::*;
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn programs() -> Vec<(String, Arc<Program>)> {
    let mut files = vec!["examples/radial.ctool".to_string(), "examples/track.ctool".into()];
    let mut fx: Vec<String> = std::fs::read_dir(root("tests/fixtures/pass"))
        .unwrap()
        .map(|e| format!("tests/fixtures/pass/{}", e.unwrap().file_name().to_string_lossy()))
        .filter(|f| f.ends_with(".ctool"))
        .collect();
    fx.sort();
    files.extend(fx);
    files
        .into_iter()
        .filter_map(|f| {
            let src = std::fs::read_to_string(root(&f)).unwrap();
            let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
            Env::new(p.clone(), EnvConfig::from_program(&p)).ok().map(|_| (f, p))
        })
        .collect()
}

/// The rules of semantics §4.2 and §5.1, written directly against the state.
fn oracle(env: &Env, a: usize) -> bool {
    let p = env.program();
    let s = env.state();
    let act = &p.actions[a];
    let r = act.robot.index();
    let rs = &s.robots[r];
    let lp = p.loadport.index();
    if rs.selected || (p.options.sequential && r != env.current_robot().index()) {
        return false;
    }
    if act.command == Command::NoOp {
        return true;
    }
    if rs.remaining != 0.0 {
        return false;
    }
    if p.options.pair_actions {
        let held = rs.arms.iter().filter(|x| x.full()).count();
        if held == 1 && Some(act.command) != rs.last_pick_place {
            return false;
        }
    }
    if act.command == Command::Move {
        return true;
    }
    let m = act.target.unwrap().index();
    let ms = &s.modules[m];
    if m != lp && ms.remaining != 0.0 {
        return false;
    }
    if m != lp && ms.reserved_by.is_some_and(|by| by.index() != r) {
        return false;
    }
    let arm = &rs.arms[(act.arm - 1) as usize];
    if act.command == Command::Pick {
        if arm.full() {
            return false;
        }
        // The load port hands out no more wafers than it has left, counting
        // the picks in flight towards it (it is never reserved).
        let lp_picks = s
            .robots
            .iter()
            .filter(|o| o.action.is_some_and(|a| a.command == Command::Pick && a.target.index() == lp))
            .count() as u32;
        let ready = if m == lp { s.before > lp_picks } else { ms.slot.full() };
        if !ready {
            return false;
        }
        let w = if m == lp { 1 } else { ms.slot.step };
        for d in &p.deadlocks {
            if !d.robots.iter().any(|ro| ro.index() == r) {
                continue;
            }
            let u =
                d.full.iter().all(|&f| if f.index() == lp { s.before > 0 } else { s.modules[f.index()].slot.full() });
            let h = d
                .holding
                .iter()
                .filter(|&&(_, arm_no)| arm_no != act.arm)
                .all(|&(ro, arm_no)| s.robots[ro.index()].arms[(arm_no - 1) as usize].full());
            if u && h && d.steps.contains(&w) {
                return false;
            }
        }
        true
    } else {
        if !arm.full() {
            return false;
        }
        let ready = if m == lp { s.before + s.after < p.wafers } else { !ms.slot.full() };
        ready && p.modules[m].steps.contains(&(arm.step + 1))
    }
}

fn check_state(env: &Env, name: &str) -> Result<(), TestCaseError> {
    let p = env.program();
    let s = env.state();
    for a in 0..p.actions.len() {
        prop_assert_eq!(env.mask()[a], oracle(env, a), "{}: action {} at t = {}", name, a, s.time);
    }
    let in_modules =
        s.modules.iter().enumerate().filter(|(m, ms)| *m != p.loadport.index() && ms.slot.full()).count() as u32;
    let on_arms: u32 = s.robots.iter().map(|r| r.arms.iter().filter(|x| x.full()).count() as u32).sum();
    prop_assert_eq!(s.before + s.after + in_modules + on_arms, p.wafers, "{}: wafers not conserved", name);
    // Reservations: at most one robot in flight per module, and it holds it;
    // the load port is never reserved.
    let lp = p.loadport.index();
    prop_assert_eq!(s.modules[lp].reserved_by, None, "{}: the load port is reserved", name);
    for m in (0..p.modules.len()).filter(|&m| m != lp) {
        let flying: Vec<usize> = s
            .robots
            .iter()
            .enumerate()
            .filter(|(_, r)| r.action.is_some_and(|x| x.command != Command::Move && x.target.index() == m))
            .map(|(i, _)| i)
            .collect();
        prop_assert!(flying.len() <= 1, "{}: module {} double-booked by {:?}", name, m, flying);
        if let Some(&r) = flying.first() {
            prop_assert_eq!(s.modules[m].reserved_by.map(|b| b.index()), Some(r));
        }
    }
    // Wafer IDs are unique.
    let mut ids: Vec<u32> = s
        .modules
        .iter()
        .map(|m| m.slot.wafer)
        .chain(s.robots.iter().flat_map(|r| r.arms.iter().map(|a| a.wafer)))
        .filter(|&w| w != 0)
        .collect();
    let n = ids.len();
    ids.sort_unstable();
    ids.dedup();
    prop_assert_eq!(ids.len(), n, "{}: duplicated wafer", name);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn masks_agree_and_invariants_hold(seed in any::<u64>(), steps in 200usize..3000, dt_tenths in prop::sample::select(vec![1u32, 10])) {
        for (name, p) in programs() {
            let mut cfg = EnvConfig::from_program(&p);
            cfg.dt = dt_tenths as f64 / 10.0;
            cfg.horizon = 1.0e9;
            let mut env = Env::new(p.clone(), cfg).unwrap();
            env.reset(seed);
            let mut pol = RandomPolicy::new(seed);
            check_state(&env, &name)?;
            for _ in 0..steps {
                let a = pol.act(&env);
                let r = env.current_robot();
                prop_assert!(env.is_valid(a));
                let res = env.step(a);
                prop_assert!(!res.invalid, "{}: an unmasked action was refused", name);
                prop_assert!(env.state().robot(r).selected || res.time_advanced > 0.0);
                check_state(&env, &name)?;
            }
        }
    }
}

fn run_vec(p: &Arc<Program>, threads: usize, opts: VecEnvOptions) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut cfg = EnvConfig::from_program(p);
        cfg.horizon = 200.0;
        let mut v = VecEnv::new(p.clone(), cfg, 5, 11, opts).unwrap();
        let mut rng = ctool_runtime::rng::Xoshiro::new(99, 0);
        let mut trace = Vec::new();
        for _ in 0..3000 {
            let n_act = v.n_actions();
            let actions: Vec<ActionId> = (0..v.len())
                .map(|i| {
                    let m = &v.masks[i * n_act..(i + 1) * n_act];
                    let valid: Vec<usize> = (0..n_act).filter(|&a| m[a]).collect();
                    ActionId::from_index(valid[(rng.next_u64() % valid.len() as u64) as usize])
                })
                .collect();
            v.step(&actions);
            let h = v.obs.iter().fold(0u64, |h, x| h.rotate_left(5) ^ x.to_bits() as u64);
            let r = v
                .rewards
                .iter()
                .chain(&v.discounts)
                .chain(&v.final_returns)
                .fold(h, |h, x| h.rotate_left(7) ^ x.to_bits());
            let r = v.substeps.iter().fold(r, |h, &k| h.rotate_left(3) ^ k as u64);
            trace.push(r);
        }
        trace
    })
}

#[test]
fn vec_env_is_identical_at_one_and_two_threads() {
    for (_, p) in programs().into_iter().take(2) {
        for opts in [VecEnvOptions::default(), VecEnvOptions { skip_forced: true, discount: Discount::Time(0.99) }] {
            assert_eq!(run_vec(&p, 1, opts), run_vec(&p, 2, opts));
        }
    }
}

#[test]
fn same_seed_same_trajectory_different_seed_different() {
    let (_, p) = programs().remove(0);
    let run = |seed: u64| {
        let mut env = Env::new(p.clone(), EnvConfig::from_program(&p)).unwrap();
        env.reset(seed);
        let mut pol = RandomPolicy::new(5);
        let mut out = Vec::new();
        for _ in 0..5000 {
            let a = pol.act(&env);
            out.push(env.step(a).reward.to_bits());
        }
        out
    };
    assert_eq!(run(1), run(1));
    assert_ne!(run(1), run(2));
}
