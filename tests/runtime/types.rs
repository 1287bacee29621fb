//! Wafer types (docs/semantics.md, "Wafer types"): the load port releases
//! the mix's cycle, each wafer follows its type's recipe, the per-type
//! counts sum to the total, the observation shows the types, the
//! synthesised masks keep the tool live for the mix, and a spec without
//! types keeps its program (tests/runtime/properties.rs checks the masks
//! against an oracle on the typed fixture; tests/bound.rs draws types).

use ctool_program::{Command, Program};
use ctool_runtime::policy::{by_name, Policy};
use ctool_runtime::{Env, EnvConfig, Event};
use std::sync::Arc;

fn example(name: &str) -> Arc<Program> {
    let src = std::fs::read_to_string(format!("{}/../{name}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    Arc::new(ctool_compiler::compile_source(&src).unwrap().program)
}

fn env(p: &Arc<Program>, dt: f64, horizon: f64) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    Env::new(p.clone(), cfg).unwrap()
}

/// Runs one episode of `policy` (seed `seed`), calling `each` after every
/// sub-step; returns the environment at the end.
fn episode(p: &Arc<Program>, policy: &str, seed: u64, dt: f64, horizon: f64, mut each: impl FnMut(&Env)) -> Env {
    let mut e = env(p, dt, horizon);
    let mut pol = by_name(policy, p, seed).unwrap();
    pol.reset(seed);
    e.reset(seed);
    loop {
        let r = e.step(pol.act(&e));
        each(&e);
        if r.terminated || r.truncated {
            return e;
        }
    }
}

/// [`episode`] of the random policy, which must never leave the tool stuck.
fn live_episode(p: &Arc<Program>, seed: u64, dt: f64, horizon: f64, what: &str, mut each: impl FnMut(&Env)) -> Env {
    episode(p, "random", seed, dt, horizon, |e| {
        assert!(!e.stuck(), "{what}, seed {seed}: stuck at {}", e.time());
        each(e);
    })
}

#[test]
fn the_load_port_releases_the_mix_and_each_wafer_follows_its_recipe() {
    let p = example("examples/types.ctool");
    assert_eq!(p.format_version, 4);
    assert_eq!(p.types.iter().map(|t| (t.first, t.last)).collect::<Vec<_>>(), [(1, 6), (7, 11)]);
    assert_eq!(p.mix, [0, 0, 1]);
    let mut e = env(&p, 0.1, 1200.0);
    e.set_recording(true);
    let mut pol = by_name("lookahead", &p, 0).unwrap();
    pol.reset(0);
    e.reset(0);
    // Per wafer ID: the steps it has been seen at.
    let mut seen: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    let mut done = Vec::new();
    loop {
        let r = e.step(pol.act(&e));
        for ev in e.events() {
            match *ev {
                Event::Completed { command: Command::Pick, target, wafer, .. } if target == p.loadport => {
                    // Released in ID order, at its type's first step.
                    let step = e.state().robots.iter().flat_map(|r| r.arms).find(|a| a.wafer == wafer).unwrap().step;
                    assert_eq!(step, p.types[p.mix[(wafer as usize - 1) % 3] as usize].first, "wafer {wafer}");
                }
                Event::WaferDone { wafer } => done.push(wafer),
                _ => {}
            }
        }
        let s = e.state();
        for slot in s.modules.iter().map(|m| m.slot).chain(s.robots.iter().flat_map(|r| r.arms)) {
            if slot.full() {
                seen.entry(slot.wafer).or_default().push(slot.step);
            }
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    let s = e.state();
    assert!(s.after > 20, "{} wafers", s.after);
    assert_eq!(s.done_by_type.iter().sum::<u32>(), s.after);
    // Two Logic wafers per Memory wafer among those done, within a cycle.
    let (logic, memory) = (s.done_by_type[0] as i64, s.done_by_type[1] as i64);
    assert!((logic - 2 * memory).abs() <= 3, "{logic} Logic, {memory} Memory");
    // A wafer's steps stay inside its type's recipe.
    for (w, steps) in &seen {
        let t = &p.types[p.mix[(*w as usize - 1) % 3] as usize];
        assert!(steps.iter().all(|k| (t.first..=t.last).contains(k)), "wafer {w} at {steps:?}");
    }
    assert_eq!(done.len() as u32, s.after);
}

#[test]
fn the_observation_shows_each_wafers_type() {
    let p = example("examples/types.ctool");
    let off = p.observation.type_offset.expect("a type block") as usize;
    assert_eq!(
        p.observation.len as usize,
        off + p.observation.unit_rows as usize + 2 * p.observation.robot_rows as usize
    );
    assert_eq!(p.observation.field_name(off + 3, &p), "unit[Etch.1].wafer_type");
    let mut e = env(&p, 1.0, 600.0);
    let mut pol = by_name("greedy", &p, 0).unwrap();
    pol.reset(0);
    e.reset(0);
    let mut both = [false; 2];
    for _ in 0..4000 {
        let r = e.step(pol.act(&e));
        let s = e.state();
        for (m, ms) in s.modules.iter().enumerate() {
            let v = e.obs()[off + m];
            if ms.slot.full() && m != p.loadport.index() {
                let t = p.step_type(ms.slot.step);
                assert_eq!(v, (t + 1) as f64 / 2.0);
                both[t] = true;
            } else {
                assert_eq!(v, 0.0);
            }
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    assert_eq!(both, [true, true], "both types were seen in the modules");
    // Without types: no block, and the reference's length.
    let radial = example("examples/radial.ctool");
    assert_eq!(radial.observation.type_offset, None);
    assert!(radial.types.is_empty() && radial.mix.is_empty() && radial.format_version < 4);
    assert!(!radial.to_json().contains("\"types\""));
}

#[test]
fn the_synthesised_masks_keep_every_mix_live() {
    // Random choices under `deadlock auto`: never stuck, whatever the mix.
    for mix in ["mix Logic 2, Memory 1", "mix Memory, Logic, Memory", "mix Memory 3, Logic 1"] {
        let src = std::fs::read_to_string(format!("{}/../examples/types.ctool", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .replace("mix Logic 2, Memory 1", mix);
        let p = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
        assert!(p.masks.supervisor.is_some());
        for seed in 0..4 {
            let e = live_episode(&p, seed, 1.0, 1500.0, mix, |_| {});
            assert!(e.done_count() > 0, "{mix}, seed {seed}");
        }
    }
}

#[test]
fn the_bound_and_the_ceiling_weight_each_type() {
    let src = std::fs::read_to_string(format!("{}/../examples/types.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let c = ctool_compiler::compile_source(&src).unwrap();
    // The anneal serves a third of the wafers: 3 * 3600 / (80 + 3) and,
    // at its shortest draw, 3 * 3600 / (72 + 3).
    assert!((c.ceiling.wafers_per_hour - 3.0 * 3600.0 / 83.0).abs() < 1e-6, "{}", c.ceiling.wafers_per_hour);
    let b = c.program.bound.as_ref().unwrap();
    assert!((b.steady_wafers_per_hour - 144.0).abs() < 1e-3, "{}", b.steady_wafers_per_hour);
    // Only Memory wafers: the anneal alone, 3600 / 75 per hour.
    let only = ctool_compiler::compile_source(&src.replace("mix Logic 2, Memory 1", "mix Memory")).unwrap();
    assert!((only.program.bound.unwrap().steady_wafers_per_hour - 48.0).abs() < 1e-3);
}

/// The smallest tool where the next wafer's type decides a deadlock: one
/// single-arm robot, chamber P for type A and Q for type B. Taking a wafer
/// from the load port while its type's chamber is full locks the tool (the
/// arm is needed to empty it). The synthesised masks must read the cycle
/// position to forbid exactly those picks; the same tool without them
/// deadlocks.
#[test]
fn the_masks_follow_the_type_of_the_next_wafer() {
    let spec = |mix: &str, auto: bool| {
        format!(
            "tool pq {{\n    handling 1 s\n    loadport LP at (0, 0, 0) wafers 200\n    module P at (1000, 0, 0) process 30 s\n    \
             module Q at (0, 1000, 0) process 50 s\n    robot R arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, P, Q\n        \
             place into LP, P, Q\n    }}\n    recipe A: LP -> P -> LP\n    recipe B: LP -> Q -> LP\n    {mix}\n{}}}\n",
            if auto { "    deadlock auto\n" } else { "" }
        )
    };
    for mix in ["mix A, B", "mix A 2, B 1", "mix B 3, A 1"] {
        let plain = ctool_compiler::analyse_source(&spec(mix, false), &Default::default()).unwrap();
        assert!(!plain.analysis.proved && !plain.analysis.deadlocks.is_empty(), "{mix}: deadlocks without masks");
        let auto = ctool_compiler::analyse_source(&spec(mix, true), &Default::default()).unwrap();
        assert!(auto.analysis.proved, "{mix}: proved with the synthesised masks");
        let p = Arc::new(auto.compiled.program);
        for seed in 0..8 {
            let e = live_episode(&p, seed, 1.0, 1200.0, mix, |_| {});
            let s = e.state();
            assert!(s.done_by_type.iter().all(|&n| n > 0), "{mix}, seed {seed}: {:?}", s.done_by_type);
        }
    }
}

/// Two robots picking from the load port at once: each pick reserves its
/// wafer when issued, so the synthesised masks, which read the type of the
/// next wafer, stay right whichever pick completes first (before, a
/// robot could complete first and take the wafer of the other's type, and
/// lock the tool).
#[test]
fn two_picks_from_the_load_port_in_flight_keep_their_types() {
    let p = example("tests/fixtures/pass/types-two-robots.ctool");
    let mut overlapped = false;
    for seed in 0..12 {
        live_episode(&p, seed, 0.1, 1800.0, "two robots", |e| {
            let s = e.state();
            overlapped |= s.loadport_picks_in_flight(&p) == 2;
            // A robot holds only wafers it can place.
            for (ri, rs) in s.robots.iter().enumerate() {
                for a in rs.arms.iter().filter(|a| a.full()) {
                    let t = p.step_type(a.step);
                    assert_eq!(t, ri, "seed {seed}: robot {ri} holds a wafer of type {t}");
                }
            }
        });
    }
    assert!(overlapped, "two picks from the load port were in flight at once");
}

/// The decomposition takes wafer types: its local models let the load
/// port's cycle be anywhere (other robots' picks move it on), so it proves
/// what the explicit search proves and never a tool that deadlocks.
#[test]
fn the_decomposition_agrees_with_the_explicit_search_on_types() {
    let tool = |patterns: &str| {
        format!(
            "tool pq {{\n    handling 1 s\n    loadport LP at (0, 0, 0) wafers 200\n    module P at (1000, 0, 0) process 30 s\n    \
             module Q at (0, 1000, 0) process 50 s\n    module Q2 at (1000, 1000, 0) process 50 s\n    \
             robot R1 arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, P\n        place into LP, P\n    }}\n    \
             robot R2 arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, Q, Q2\n        place into LP, Q, Q2\n    }}\n    \
             recipe A: LP -> P -> LP\n    recipe B: LP -> [Q, Q2] -> LP\n    mix A, B 2\n{patterns}}}\n"
        )
    };
    // R1 may only take A wafers (step 1), R2 only B wafers (step 4), each
    // while its chambers have room.
    let safe =
        "    deadlock {\n        holding R1.1\n        full P\n        step 1, 4\n    }\n    deadlock {\n        \
                holding R1.1\n        step 4\n    }\n    deadlock {\n        holding R2.1\n        step 1\n    }\n    \
                deadlock {\n        holding R2.1\n        full Q, Q2\n        step 4\n    }\n";
    for (patterns, live) in [("", false), (safe, true)] {
        let src = tool(patterns);
        let explicit = ctool_compiler::analyse_source(&src, &Default::default()).unwrap().analysis;
        assert_eq!(explicit.proved, live, "explicit: {:?}", explicit.undecided);
        let opts = ctool_compiler::deadlock::Options { force_decomposition: true, ..Default::default() };
        let decomposed = ctool_compiler::analyse_source(&src, &opts).unwrap().analysis;
        assert!(!decomposed.proved || live, "the decomposition proved a tool that deadlocks");
        if live {
            assert!(decomposed.proved, "the decomposition could not prove it: {:?}", decomposed.undecided);
            assert!(matches!(decomposed.method, ctool_compiler::deadlock::Method::Decomposed { .. }));
        }
    }
}

/// greedy and lookahead keep a re-entrant module for the wafers that come
/// back to it and cap the wafers in a re-entrant tool; a module that
/// serves two wafer types is not re-entrant. On the typed track they made
/// 62 and 61 wafers in 1000 s (seed 0) while they read it as re-entrant.
#[test]
fn the_baselines_do_not_take_two_types_for_reentry() {
    let p = example("suite/track-types.ctool");
    for name in ["greedy", "lookahead"] {
        let e = episode(&p, name, 0, 1.0, 1000.0, |_| {});
        assert!(e.done_count() >= 80, "{name}: {} wafers", e.done_count());
    }
}
