//! Residency limits (docs/semantics.md, "Residency limits"): a wafer picked
//! within its limit is no violation and one left waiting is exactly one;
//! `scrap` takes it out of the count; wafers are conserved; the events, the
//! counts and the log agree; a spec without limits keeps its program.

use ctool_program::ModuleId;
use ctool_runtime::eval::EpisodeStats;
use ctool_runtime::policy::{Greedy, Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig, Event};
use proptest::prelude::*;
use std::sync::Arc;

fn compile(src: &str) -> Arc<ctool_compiler::Program> {
    Arc::new(ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{d:#?}\n{src}")).program)
}

/// One chamber beside a single-arm robot that waits there: greedy picks a
/// finished wafer one handling after it finishes.
fn one_chamber(limit: &str) -> String {
    format!(
        "tool one {{
    handling 1.5 s
    variation 0 %
    loadport LP at (0, 0, 0) wafers 100
    module PM at (1000, 0, 0) process 10 s {limit}
    robot R arms 1 speed 1000 mm/s at (1000, 0, 0) {{
        pick arm 1 from LP, PM
        place arm 1 into LP, PM
        move to LP, PM
    }}
    recipe LP -> PM -> LP
}}
"
    )
}

/// Runs greedy for `horizon` s at dt 0.1, but holds the first finished
/// wafer in PM until it has waited `hold` s.
fn run(p: &Arc<ctool_compiler::Program>, hold: f64, horizon: f64) -> (EpisodeStats, Vec<Event>) {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = 0.1;
    cfg.horizon = horizon;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    env.set_recording(true);
    let mut greedy = Greedy::new(p);
    greedy.reset(0);
    env.reset(0);
    let pm = ModuleId::from_index(1);
    let (mut events, mut reward, mut held) = (Vec::new(), 0.0, false);
    loop {
        let waiting = env.state().module(pm).pending;
        let ready = env.state().module(pm).slot.full() && env.state().module(pm).remaining == 0.0;
        let a = if !held && ready && waiting < hold { env.noop() } else { greedy.act(&env) };
        if ready && waiting >= hold {
            held = true;
        }
        let r = env.step(a);
        reward += r.reward;
        events.extend(env.events().iter().cloned());
        if r.terminated || r.truncated {
            break;
        }
    }
    (EpisodeStats::of(&env, 0, reward, 0), events)
}

#[test]
fn a_wafer_picked_in_time_is_no_violation_and_one_left_waiting_is_one() {
    for scrap in [false, true] {
        let p = compile(&one_chamber(if scrap { "residency 5 s scrap" } else { "residency 5 s" }));
        assert_eq!(p.format_version, 3);
        let (on_time, ev) = run(&p, 0.0, 200.0);
        assert_eq!(on_time.residency_violations, Some(0), "greedy picks within 1.5 s + a frame");
        assert!(!ev.iter().any(|e| matches!(e, Event::Residency { .. })));
        let (late, ev) = run(&p, 6.0, 200.0);
        assert_eq!(late.residency_violations, Some(1));
        let v: Vec<&Event> = ev.iter().filter(|e| matches!(e, Event::Residency { .. })).collect();
        assert_eq!(v.len(), 1);
        let Event::Residency { wafer, waited, scrapped, .. } = *v[0] else { unreachable!() };
        assert_eq!((wafer, scrapped), (1, scrap));
        assert!(waited > 5.0 && waited <= 5.1 + 1e-9, "passed in the frame after 5 s: {waited}");
        // The held wafer still comes back; with `scrap` it does not count.
        let out: u32 = late.wafers + late.scrapped.unwrap();
        assert_eq!(late.scrapped, Some(u32::from(scrap)));
        assert!(out >= 1 && late.wafers + u32::from(scrap) == out);
        assert_eq!(ev.iter().filter(|e| matches!(e, Event::ScrappedOut { .. })).count(), usize::from(scrap));
        if scrap {
            assert!(ev.iter().any(|e| matches!(e, Event::ScrappedOut { wafer: 1 })));
        }
    }
}

#[test]
fn a_spec_without_limits_keeps_its_program() {
    let p = compile(&one_chamber(""));
    assert_eq!(p.format_version, 1);
    assert!(!p.to_json().contains("residency"));
    let (stats, _) = run(&p, 0.0, 100.0);
    assert_eq!((stats.residency_violations, stats.scrapped), (None, None));
    // With a limit: format version 3, read back as written.
    let q = compile(&one_chamber("residency 5 s scrap"));
    let back = ctool_program::Program::from_json(&q.to_json()).unwrap();
    assert_eq!(back.modules[1].residency, q.modules[1].residency);
    assert_ne!(q.hash, p.hash);
    // The observation gains one value per module row, after the time value.
    assert_eq!(p.observation.residency_offset, None);
    assert_eq!(q.observation.residency_offset, Some(p.observation.len));
    assert_eq!(q.observation.len, p.observation.len + q.observation.unit_rows);
    assert_eq!(q.observation.field_name(p.observation.len as usize + 1, &q), "unit[PM].residency_left");
}

/// The observation's residency value: 1 while PM holds no finished wafer,
/// then the time left as a fraction of the limit, 0 once passed; 0 for the
/// load port (no limit).
#[test]
fn the_observation_shows_the_time_left() {
    let p = compile(&one_chamber("residency 5 s"));
    let mut cfg = EnvConfig::from_program(&p);
    cfg.dt = 0.1;
    cfg.horizon = 100.0;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    env.reset(0);
    let off = p.observation.residency_offset.unwrap() as usize;
    assert_eq!((env.obs()[off], env.obs()[off + 1]), (0.0, 1.0));
    let pm = ModuleId::from_index(1);
    let mut seen = Vec::new();
    let mut greedy = Greedy::new(&p);
    for _ in 0..5000 {
        let ready = env.state().module(pm).slot.full() && env.state().module(pm).remaining == 0.0;
        let a = if ready { env.noop() } else { greedy.act(&env) };
        env.step(a);
        if env.state().module(pm).slot.full() && env.state().module(pm).remaining == 0.0 {
            let waited = env.state().module(pm).pending;
            let want = ((5.0 - waited) / 5.0_f64).clamp(0.0, 1.0);
            assert!((env.obs()[off + 1] - want).abs() < 1e-4, "{} vs {want}", env.obs()[off + 1]);
            seen.push(env.obs()[off + 1]);
        }
    }
    assert!(seen.iter().any(|&x| x > 0.5) && seen.contains(&0.0), "{seen:?}");
}

#[derive(Clone, Debug)]
struct Gen {
    /// Per step: (process s, residency s, scrap) per module.
    steps: Vec<Vec<(u32, u32, bool)>>,
    arms: u32,
}

fn spec(g: &Gen) -> String {
    let mut s =
        "tool gen {\n    handling 1 s\n    variation 10 %\n    loadport LP at (0, 0, 0) wafers 300\n".to_string();
    for (i, step) in g.steps.iter().enumerate() {
        for (m, &(process, limit, scrap)) in step.iter().enumerate() {
            let x = 900 * (i + 1);
            let y = 700 * m;
            let scrap = if scrap { " scrap" } else { "" };
            s += &format!(
                "    module S{}.{} at ({x}, {y}, 0) process {process} s residency {limit} s{scrap}\n",
                i + 1,
                m + 1
            );
        }
    }
    let all: Vec<String> = (1..=g.steps.len()).map(|i| format!("S{i}.*")).collect();
    let arms = if g.arms == 2 { "1, 2" } else { "1" };
    s += &format!(
        "    robot R arms {} speed 1000 mm/s at (400, 200, 0) {{\n        pick arm {arms} from LP, {m}\n        place arm {arms} into LP, {m}\n        move to LP, {m}\n    }}\n",
        g.arms,
        m = all.join(", ")
    );
    s += &format!("    recipe LP -> {} -> LP\n    deadlock auto\n}}\n", all.join(" -> "));
    s
}

fn gen() -> impl Strategy<Value = Gen> {
    (prop::collection::vec(prop::collection::vec((1u32..60, 1u32..30, any::<bool>()), 1..=2), 1..=3), 1u32..=2)
        .prop_map(|(steps, arms)| Gen { steps, arms })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(24), ..ProptestConfig::default() })]

    /// Wafers are conserved (in the load port + in the tool + counted +
    /// scrapped = supplied) after every sub-step; every violation is one
    /// event, every scrapped wafer back one event, and no more wafers are
    /// scrapped than violated.
    #[test]
    fn wafers_are_conserved_with_residency_limits(
        g in gen(),
        seed in any::<u64>(),
        dt in prop::sample::select(vec![0.0, 0.1, 1.0]),
        random in any::<bool>(),
    ) {
        let p = compile(&spec(&g));
        let mut cfg = EnvConfig::from_program(&p);
        cfg.dt = dt;
        cfg.horizon = 600.0;
        let mut env = Env::new(p.clone(), cfg).unwrap();
        env.set_recording(true);
        let mut pol: Box<dyn Policy> = if random { Box::new(RandomPolicy::new(seed)) } else { Box::new(Greedy::new(&p)) };
        pol.reset(seed);
        env.reset(seed);
        let (mut violations, mut scrapped_out) = (0u32, 0u32);
        for _ in 0..2_000_000 {
            let a = pol.act(&env);
            let r = env.step(a);
            for e in env.events() {
                match e {
                    Event::Residency { .. } => violations += 1,
                    Event::ScrappedOut { .. } => scrapped_out += 1,
                    _ => {}
                }
            }
            let s = env.state();
            prop_assert_eq!(s.before + s.in_tool(&p) + s.after + s.scrapped, p.wafers, "{}", spec(&g));
            prop_assert_eq!(s.residency_violations, violations);
            prop_assert_eq!(s.scrapped, scrapped_out);
            prop_assert!(s.scrapped <= s.residency_violations);
            if r.terminated || r.truncated {
                break;
            }
        }
    }
}

/// `reward { residency W }` pays -W in the sub-step that passes the limit
/// and nothing else (the other terms off).
#[test]
fn the_residency_penalty_is_paid_once_per_violation() {
    let src = one_chamber("residency 5 s").replace(
        "    recipe LP -> PM -> LP\n",
        "    recipe LP -> PM -> LP\n    reward {\n        completion 0\n        progress 0\n        residency 2\n    }\n",
    );
    let p = compile(&src);
    assert_eq!(p.reward.residency, 2.0);
    let (late, _) = run(&p, 6.0, 200.0);
    assert_eq!(late.residency_violations, Some(1));
    assert_eq!(late.reward_sum, -2.0);
    let (on_time, _) = run(&p, 0.0, 200.0);
    assert_eq!(on_time.reward_sum, 0.0);
    // Without the key the program serialises as before.
    assert!(!compile(&one_chamber("residency 5 s")).to_json().contains("\"residency\": 0"));
}

/// On `examples/residency.ctool` greedy, which ignores the limits, scraps
/// most wafers; lookahead (waiting wafers of limited modules first, no
/// wafer taken towards a step that could not be drained in time) and the
/// planner on it scrap none and finish more.
#[test]
fn lookahead_and_the_planner_avoid_what_greedy_violates() {
    let src = std::fs::read_to_string(format!("{}/../examples/residency.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let p = compile(&src);
    let episode = |name: &str, horizon: f64| {
        let mut cfg = EnvConfig::from_program(&p);
        cfg.dt = 0.1;
        cfg.horizon = horizon;
        let mut env = Env::new(p.clone(), cfg).unwrap();
        let mut pol = ctool_runtime::policy::by_name(name, &p, 0).unwrap();
        ctool_runtime::eval::run_episode(&mut env, pol.as_mut(), 0, |_| {})
    };
    let greedy = episode("greedy", 3600.0);
    let lookahead = episode("lookahead", 3600.0);
    assert!(greedy.residency_violations.unwrap() > 30, "{greedy:?}");
    assert_eq!(lookahead.residency_violations, Some(0));
    assert!(lookahead.wafers > 2 * greedy.wafers, "lookahead {} vs greedy {}", lookahead.wafers, greedy.wafers);
    let planner = episode("rollout", 600.0);
    assert_eq!(planner.residency_violations, Some(0));
    assert!(planner.wafers + 1 >= episode("lookahead", 600.0).wafers);
}
