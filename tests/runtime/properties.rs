//! Property tests of the simulator on random reachable states of every
//! example, every pass fixture and the mode tools below, in every mode the
//! simulator has: fixed time steps (0.1 s, 1 s) and the event-driven mode
//! (dt 0), sequential and free selection (two and three robots), pair
//! actions, random initial states, the seeded and the reference generator,
//! with the reference's quirks on and off. On every state: the mask equals
//! the mask VM (`vm::eval`) under the turn rules and a plain evaluation of
//! the rules (semantics §4.2, §5.1), wafers are conserved, unmasked actions
//! are accepted, reservations are never double-booked; the same seed gives
//! the same bits, and vectorised runs are identical at 1 and 2 threads.
//!
//! A tool the simulator refuses fails the test unless it is listed, with
//! its reason, in [`EXPECTED_REFUSED`].

use ctool_compiler::model::Command;
use ctool_compiler::Program;
use ctool_program::{ActionId, StartState};
use ctool_runtime::policy::{Policy, RandomPolicy};
use ctool_runtime::rng::Xoshiro;
use ctool_runtime::vec_env::Discount;
use ctool_runtime::{vm, Env, EnvConfig, RngMode, VecEnv, VecEnvOptions};
use proptest::prelude::*;
use std::sync::Arc;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// Tools for the modes the examples do not use, written here.
const MODE_TOOLS: &[(&str, &str)] = &[
    (
        "free3 (selection free, three robots sharing modules, random initial states, 40 wafers)",
        "tool free3 {
            handling 1 s
            variation 10 %
            options {
                selection free
                random_init_states 3
            }
            loadport LP at (0, 0, 0) wafers 40
            module A.1 at (1000, 0, 0) process 12 s
            module A.2 at (1000, 600, 0) process 12 s
            module A.3 at (1000, 1200, 0) process 12 s
            buffer B.1 at (2000, 0, 0)
            buffer B.2 at (2000, 600, 0)
            module C.1 at (3000, 0, 0) process 20 s
            module C.2 at (3000, 600, 0) process 20 s
            robot R1 arms 1 speed 1000 mm/s at (500, 0, 0) {
                pick arm 1 from LP, A.*, B.*
                place arm 1 into LP, A.*, B.*
                move to LP, A.*
            }
            robot R2 arms 2 speed 1000 mm/s at (2000, 300, 0) {
                pick arm 1, 2 from A.*, B.*, C.*
                place arm 1, 2 into B.*, C.*, LP
                move to B.*, C.*
            }
            robot R3 arms 1 speed 800 mm/s at (2500, 0, 0) {
                pick arm 1 from B.*, C.*
                place arm 1 into C.*, LP
                move to B.*, C.*
            }
            recipe LP -> A.* -> B.* -> C.* -> LP
        }",
    ),
    (
        "pair2 (pair actions, one dual-arm robot)",
        "tool pair2 {
            handling 1.5 s
            variation 10 %
            options {
                pair_actions on
            }
            loadport LP at (0, 0, 0)
            module PM.1 at (1000, 0, 0) process 30 s
            module PM.2 at (1000, 500, 0) process 30 s
            module PM.3 at (1000, 1000, 0) process 30 s
            robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
                pick arm 1, 2 from LP, PM.*
                place arm 1, 2 into LP, PM.*
                move to LP, PM.*
            }
            recipe LP -> PM.* -> LP
        }",
    ),
];

/// Tools the simulator legitimately refuses in a mode: (name, generator,
/// what the refusal says). Anything else it refuses fails the tests, and so
/// does a listed refusal that no longer happens.
const EXPECTED_REFUSED: &[(&str, RngMode, &str)] = &[
    // The reference draws random initial states from an unseeded generator:
    // they cannot be reproduced, so the reference generator refuses them.
    ("tests/fixtures/pass/all-settings.ctool", RngMode::Reference, "random initial states"),
    ("free3", RngMode::Reference, "random initial states"),
];

fn compile(name: &str, src: &str) -> Arc<Program> {
    Arc::new(ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{name}: {d:#?}")).program)
}

/// Every tool under test: the examples, the pass fixtures, two examples
/// switched to other modes, and [`MODE_TOOLS`].
fn programs() -> Vec<(String, Arc<Program>)> {
    let mut files: Vec<String> =
        ["radial", "track", "track-paper"].iter().map(|n| format!("examples/{n}.ctool")).collect();
    let mut fx: Vec<String> = std::fs::read_dir(root("tests/fixtures/pass"))
        .unwrap()
        .map(|e| format!("tests/fixtures/pass/{}", e.unwrap().file_name().to_string_lossy()))
        .filter(|f| f.ends_with(".ctool"))
        .collect();
    fx.sort();
    files.extend(fx);
    let mut out: Vec<(String, Arc<Program>)> =
        files.into_iter().map(|f| (f.clone(), compile(&f, &std::fs::read_to_string(root(&f)).unwrap()))).collect();
    let radial = std::fs::read_to_string(root("examples/radial.ctool")).unwrap();
    let free = radial.replacen("start empty", "start empty\n    options { selection free }", 1);
    out.push(("radial, selection free".into(), compile("radial free", &free)));
    let track = std::fs::read_to_string(root("examples/track.ctool")).unwrap();
    let pair = track.replacen("start full", "start full\n    options { pair_actions on }", 1);
    out.push(("track, pair_actions on".into(), compile("track pair", &pair)));
    for (name, src) in MODE_TOOLS {
        out.push((name.to_string(), compile(name, src)));
    }
    let has = |f: &dyn Fn(&Program) -> bool| out.iter().any(|(_, p)| f(p));
    assert!(has(&|p| !p.options.sequential && p.robots.len() == 2), "a free-selection tool with two robots");
    assert!(has(&|p| !p.options.sequential && p.robots.len() == 3), "a free-selection tool with three robots");
    assert!(has(&|p| p.options.pair_actions), "a pair-action tool");
    assert!(has(&|p| p.options.random_init_states > 0), "a tool with random initial states");
    out
}

/// The environment of `name` under `cfg`; `None` only for a refusal listed
/// in [`EXPECTED_REFUSED`] (any other refusal panics, and so does a listed
/// one that does not happen).
fn make_env(name: &str, p: &Arc<Program>, cfg: EnvConfig) -> Option<Env> {
    let expected = EXPECTED_REFUSED.iter().find(|(n, rng, _)| name.split(' ').next() == Some(*n) && *rng == cfg.rng);
    match (Env::new(p.clone(), cfg.clone()), expected) {
        (Ok(e), None) => Some(e),
        (Err(e), Some((_, _, why))) => {
            assert!(e.to_string().contains(why), "{name}: refused for another reason than expected: {e}");
            None
        }
        (Ok(_), Some((_, _, why))) => panic!("{name} ({:?}): expected to be refused ({why}), but accepted", cfg.rng),
        (Err(e), None) => panic!("{name}: the simulator refuses it ({:?}, dt {}): {e}", cfg.rng, cfg.dt),
    }
}

/// The generator and quirk settings: seeded or reference generator, the
/// reference's quirks off or on.
const MODES: [(RngMode, bool); 4] =
    [(RngMode::Seeded, false), (RngMode::Seeded, true), (RngMode::Reference, false), (RngMode::Reference, true)];

fn config(p: &Program, dt: f64, mode: (RngMode, bool)) -> EnvConfig {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    // Long enough to reach the steady state; event-driven episodes end
    // sooner (a frame with nothing running jumps to the horizon), and
    // every ended episode is reset.
    cfg.horizon = 5000.0;
    cfg.rng = mode.0;
    cfg.reference_quirks = mode.1;
    cfg
}

/// A valid action uniformly among all valid actions of the table: the
/// current robot's under sequential selection, any robot's that has not
/// acted this round under free selection.
fn any_valid(env: &Env, rng: &mut Xoshiro) -> ActionId {
    let valid: Vec<usize> = (0..env.mask().len()).filter(|&a| env.mask()[a]).collect();
    assert!(!valid.is_empty(), "no valid action at t = {}", env.time());
    ActionId::from_index(valid[(rng.next_u64() % valid.len() as u64) as usize])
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
    if supervisor_forbids(env, a) {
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
        // With wafer types the load port hands out the next wafer of its
        // cycle (the picks in flight take the ones before it).
        let w = match (m == lp, p.mix.is_empty()) {
            (false, _) => ms.slot.step,
            (true, true) => 1,
            (true, false) => {
                let i = (p.wafers - s.before + lp_picks) as usize % p.mix.len();
                p.types[p.mix[i] as usize].first
            }
        };
        // With a supervisor table the spec's patterns are folded into it.
        let patterns = if p.masks.supervisor.is_some() { &[][..] } else { &p.deadlocks[..] };
        for d in patterns {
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
            // `empty`: no wafer in the module (the load port never counts);
            // `carrying`: the wafers on the tested arms are at those steps.
            let e = d.empty.iter().all(|&f| f.index() != lp && !s.modules[f.index()].slot.full());
            let c = d.carrying.is_empty()
                || d.holding
                    .iter()
                    .filter(|&&(_, arm_no)| arm_no != act.arm)
                    .all(|&(ro, arm_no)| d.carrying.contains(&s.robots[ro.index()].arms[(arm_no - 1) as usize].step));
            if u && h && e && c && d.steps.contains(&w) {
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

/// docs/bytecode.md, "Supervisor table", read directly: the state once every
/// pick and place in flight is done, by step; the table's row of the state
/// with each class's contents sorted; the action is forbidden when the row
/// forbids an action of the same robot, command and arm on the same module,
/// or on a module of the same class holding what the action's target holds.
fn supervisor_forbids(env: &Env, a: usize) -> bool {
    let p = env.program();
    let Some(t) = &p.masks.supervisor else { return false };
    let s = env.state();
    let (n_mod, n_rob, lp) = (p.modules.len(), p.robots.len(), p.loadport.index());
    let mut raw = vec![0u8; n_mod + 3 * n_rob];
    for (m, ms) in s.modules.iter().enumerate() {
        if m != lp && ms.slot.full() {
            raw[m] = ms.slot.step as u8;
        }
    }
    let code = |c: Command| if c == Command::Pick { 1 } else { 2 };
    for (r, rs) in s.robots.iter().enumerate() {
        for k in 0..2 {
            if rs.arms[k].full() {
                raw[n_mod + 2 * r + k] = rs.arms[k].step as u8;
            }
        }
        if p.options.pair_actions {
            raw[n_mod + 2 * n_rob + r] = rs.last_pick_place.map_or(0, code);
        }
    }
    for (r, rs) in s.robots.iter().enumerate() {
        let Some(run) = rs.action.filter(|x| x.command != Command::Move) else { continue };
        let (m, slot) = (run.target.index(), n_mod + 2 * r + run.arm as usize - 1);
        if run.command == Command::Pick {
            raw[slot] = if m != lp {
                raw[m]
            } else if p.mix.is_empty() {
                1
            } else {
                // Types: the wafer the pick reserved when it was issued.
                p.types[p.mix[(run.wafer as usize - 1) % p.mix.len()] as usize].first as u8
            };
            if m != lp {
                raw[m] = 0;
            }
        } else {
            if m != lp {
                raw[m] = raw[slot] + 1;
            }
            raw[slot] = 0;
        }
        if p.options.pair_actions {
            raw[n_mod + 2 * n_rob + r] = code(run.command);
        }
    }
    if !p.mix.is_empty() {
        let in_flight = s
            .robots
            .iter()
            .filter(|o| o.action.is_some_and(|x| x.command == Command::Pick && x.target.index() == lp))
            .count() as u32;
        raw[lp] = ((p.wafers - s.before + in_flight) as usize % p.mix.len()) as u8;
    }
    let mut key = raw.clone();
    for c in &t.classes {
        let mut v: Vec<u8> = c.iter().map(|m| key[m.index()]).collect();
        v.sort_unstable_by(|x, y| y.cmp(x));
        for (m, x) in c.iter().zip(v) {
            key[m.index()] = x;
        }
    }
    let Some(row) = (0..t.len()).find(|&i| t.key(i) == &key[..]) else { return false };
    let act = &p.actions[a];
    let target = act.target.map(|x| x.index());
    let class = target.and_then(|m| t.classes.iter().find(|c| c.iter().any(|x| x.index() == m)));
    t.forbidden_in(row).iter().any(|&f| {
        let g = &p.actions[f as usize];
        let (Some(tf), Some(ta)) = (g.target.map(|x| x.index()), target) else { return false };
        g.robot == act.robot
            && g.command == act.command
            && g.arm == act.arm
            && (tf == ta || class.is_some_and(|c| c.iter().any(|x| x.index() == tf)) && key[tf] == raw[ta])
    })
}

fn check_state(env: &Env, name: &str) -> Result<(), TestCaseError> {
    let p = env.program();
    let s = env.state();
    for a in 0..p.actions.len() {
        prop_assert_eq!(env.mask()[a], oracle(env, a), "{}: action {} at t = {}", name, a, s.time);
        // The mask bytes are the mask VM's verdict under the turn rules.
        let r = p.actions[a].robot;
        let turn = !s.robot(r).selected && (!p.options.sequential || r == env.current_robot());
        prop_assert_eq!(env.mask()[a], turn && vm::eval(p, s, a).is_ok(), "{}: action {} vs vm::eval", name, a);
    }
    let in_modules =
        s.modules.iter().enumerate().filter(|(m, ms)| *m != p.loadport.index() && ms.slot.full()).count() as u32;
    let on_arms: u32 = s.robots.iter().map(|r| r.arms.iter().filter(|x| x.full()).count() as u32).sum();
    // Scrapped wafers (residency limits) come back too, uncounted.
    prop_assert_eq!(s.before + s.after + s.scrapped + in_modules + on_arms, p.wafers, "{}: wafers not conserved", name);
    // Wafer types: the per-type counts sum to the total, and every wafer
    // of an empty start is at a step of the type its ID has in the mix.
    if !p.types.is_empty() {
        prop_assert_eq!(s.done_by_type.iter().sum::<u32>(), s.after, "{}: per-type counts", name);
        if p.start == ctool_program::StartState::Empty {
            let slots = s.modules.iter().map(|m| m.slot).chain(s.robots.iter().flat_map(|r| r.arms));
            for w in slots.filter(|w| w.full()) {
                let t = p.types.iter().position(|t| (t.first..=t.last).contains(&w.step));
                let want = p.mix[(w.wafer as usize - 1) % p.mix.len()] as usize;
                prop_assert_eq!(t, Some(want), "{}: wafer {} at step {}", name, w.wafer, w.step);
            }
        }
    }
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

/// Random steps from reset(`seed`) under `cfg`, every state checked; an
/// ended episode is reset (seed + 1, ...). Returns a hash of every
/// observation, reward and mask bit, for determinism checks.
fn walk(name: &str, env: &mut Env, seed: u64, steps: usize) -> Result<u64, TestCaseError> {
    env.reset(seed);
    let mut rng = Xoshiro::new(seed, 7);
    let mut h = 0u64;
    let mut episodes = 0;
    check_state(env, name)?;
    for _ in 0..steps {
        let a = any_valid(env, &mut rng);
        let r = env.program().action(a).robot;
        prop_assert!(env.is_valid(a));
        let res = env.step(a);
        prop_assert!(!res.invalid, "{}: an unmasked action was refused", name);
        prop_assert!(env.state().robot(r).selected || res.time_advanced > 0.0);
        check_state(env, name)?;
        h = env.obs().iter().fold(h.rotate_left(5) ^ res.reward.to_bits(), |h, x| h.rotate_left(3) ^ x.to_bits());
        h = env.mask().iter().fold(h, |h, &m| h.rotate_left(1) ^ m as u64);
        if env.ended() {
            episodes += 1;
            env.reset(seed.wrapping_add(episodes));
            check_state(env, name)?;
        }
    }
    Ok(h)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(24), ..ProptestConfig::default() })]

    #[test]
    fn masks_agree_and_invariants_hold(
        seed in any::<u64>(),
        steps in 200usize..3000,
        dt_tenths in prop::sample::select(vec![0u32, 1, 10]),
        mode in prop::sample::select(MODES.to_vec()),
    ) {
        for (name, p) in programs() {
            let Some(mut env) = make_env(&name, &p, config(&p, dt_tenths as f64 / 10.0, mode)) else { continue };
            walk(&name, &mut env, seed, steps)?;
        }
    }
}

/// Every tool in every mode (time step x generator x quirks), a fixed
/// walk each: the invariants hold, the same seed gives the same bits, and
/// a different seed gives different bits where the seed matters (the
/// seeded generator with variation or random initial states); the
/// reference generator ignores the seed.
#[test]
fn every_mode_simulated() {
    let mut runs = 0;
    for (name, p) in programs() {
        for dt in [0.0, 0.1, 1.0] {
            for mode in MODES {
                let Some(mut env) = make_env(&name, &p, config(&p, dt, mode)) else { continue };
                let what = format!("{name} (dt {dt}, {:?}, quirks {})", mode.0, mode.1);
                let run = |env: &mut Env, seed| walk(&what, env, seed, 800).unwrap_or_else(|e| panic!("{e}"));
                let a = run(&mut env, 1);
                let mut fresh = make_env(&name, &p, config(&p, dt, mode)).unwrap();
                assert_eq!(a, run(&mut fresh, 1), "{what}: same seed, different bits");
                if !mode.1 {
                    // A reset forgets the previous episode (with the quirks,
                    // the idle-move bookkeeping survives it, as in the
                    // reference: docs/semantics.md).
                    assert_eq!(a, run(&mut env, 1), "{what}: a reused env differs from a fresh one");
                }
                let seeded = mode.0 == RngMode::Seeded;
                if seeded && (p.variation > 0.0 || p.options.random_init_states > 0) {
                    // The walk's own choices are seeded alike: only the
                    // simulator's draws differ.
                    let b = walk(&what, &mut env, 2, 800).unwrap_or_else(|e| panic!("{e}"));
                    assert_ne!(a, b, "{what}: seeds 1 and 2 gave the same bits");
                }
                runs += 1;
            }
        }
    }
    assert!(runs >= 150, "{runs} runs");
}

/// Random initial states fill two modules of every even recipe step at
/// reset, differently for different seeds (seeded generator only).
#[test]
fn random_initial_states_are_drawn_at_reset() {
    for (name, p) in
        programs().into_iter().filter(|(_, p)| p.options.random_init_states > 0 && p.start == StartState::Empty)
    {
        let mut env = make_env(&name, &p, config(&p, 1.0, MODES[0])).unwrap();
        let mut fills = std::collections::BTreeSet::new();
        for seed in 0..20 {
            env.reset(seed);
            let lp = p.loadport.index();
            let full: Vec<usize> =
                (0..p.modules.len()).filter(|&m| m != lp && env.state().modules[m].slot.full()).collect();
            let even_steps = (p.recipe.len() - 1) / 2;
            assert_eq!(full.len(), 2 * even_steps, "{name} seed {seed}: {full:?}");
            check_state(&env, &name).unwrap();
            fills.insert(full);
        }
        // Two of two modules is no choice; with more there is one.
        let choice = (2..p.recipe.len()).step_by(2).any(|k| p.recipe[k - 1].len() > 2);
        assert_eq!(fills.len() > 1, choice, "{name}: {} initial states drawn in 20 resets", fills.len());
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
