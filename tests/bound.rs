//! The throughput bound (docs/analysis.md, "Throughput bound") is a true
//! upper bound: no simulated episode, whatever the baseline, seed, time step
//! or variation draw, ever has more wafers back in the load port at time t
//! than the bound allows for a horizon of t (checked after every sub-step).

use ctool_program::{Program, ThroughputBound};
use ctool_runtime::policy::{baselines, by_name, fits};
use ctool_runtime::{Env, EnvConfig};
use proptest::prelude::*;
use std::sync::Arc;

fn compile(src: &str) -> Arc<Program> {
    match ctool_compiler::compile_source(src) {
        Ok(c) => Arc::new(c.program),
        Err(d) => panic!("tool does not compile: {d:?}\n{src}"),
    }
}

/// Runs one episode; `Err` at the first sub-step whose done count exceeds
/// the bound for the simulated time so far. Returns the wafers finished.
fn episode(p: &Arc<Program>, policy: &str, seed: u64, dt: f64, horizon: f64) -> Result<u32, String> {
    let b: &ThroughputBound = p.bound.as_ref().expect("a bound");
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    let mut env = Env::new(p.clone(), cfg).map_err(|e| e.to_string())?;
    let mut pol = by_name(policy, p, seed).expect("a baseline");
    pol.reset(seed);
    env.reset(seed);
    for _ in 0..20_000_000u64 {
        let a = pol.act(&env);
        let r = env.step(a);
        let (done, t) = (env.done_count(), env.time());
        if done as f64 > b.wafers_within(t) + 1e-9 {
            return Err(format!(
                "{policy}, seed {seed}, dt {dt}: {done} wafers at t = {t} s, bound {}",
                b.wafers_within(t)
            ));
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    Ok(env.done_count())
}

#[derive(Clone, Debug)]
struct Gen {
    /// Per process step: (airlock, process s) per module.
    steps: Vec<Vec<(bool, u32)>>,
    /// Per module in order (cycled): cleaning every N wafers (0: none) for T s.
    clean: Vec<(u32, u32)>,
    arms: Vec<u32>,
    speed: u32,
    handling_tenths: u32,
    variation: u32,
    full: bool,
    jitter: Vec<i32>,
    /// Wafer types: a second type through the stages kept (at least the
    /// first), released `a` A then `b` B per cycle.
    types: Option<(u32, u32, Vec<bool>)>,
}

/// The stages (1-based) type B passes, when the tool has types.
fn b_stages(g: &Gen) -> Option<Vec<usize>> {
    let (_, _, keep) = g.types.as_ref()?;
    Some((1..=g.steps.len()).filter(|&i| i == 1 || keep[(i - 1) % keep.len()]).collect())
}

fn spec(g: &Gen) -> String {
    let mut s = format!(
        "tool gen {{\n    handling {} s\n    variation {} %\n    start {}\n",
        g.handling_tenths as f64 / 10.0,
        g.variation,
        if g.full { "full" } else { "empty" }
    );
    s += "    loadport LP at (0, 0, 0) wafers 400\n";
    let mut j = 0;
    for (i, step) in g.steps.iter().enumerate() {
        for (m, &(airlock, process)) in step.iter().enumerate() {
            let x = 900 * (i as i32 + 1) + g.jitter[j % g.jitter.len()];
            let y = 700 * m as i32 - 700 + g.jitter[(j + 1) % g.jitter.len()];
            j += 2;
            let kind = if airlock { "airlock" } else { "module" };
            let (every, t) = g.clean[(j / 2) % g.clean.len()];
            let clean = if every > 0 { format!(" clean every {every} wafers for {t} s") } else { String::new() };
            s += &format!("    {kind} S{}.{} at ({x}, {y}, 0) process {process} s{clean}\n", i + 1, m + 1);
        }
    }
    let all: Vec<String> = (1..=g.steps.len()).map(|i| format!("S{i}.*")).collect();
    for (r, &a) in g.arms.iter().enumerate() {
        let arms = if a == 2 { "1, 2" } else { "1" };
        // Robot 0 serves the load port and every module; the others share
        // the modules with it (reservations keep them apart).
        let lp = if r == 0 { "LP, " } else { "" };
        s += &format!(
            "    robot R{r} arms {a} speed {} mm/s at ({}, 200, 0) {{\n        pick arm {arms} from {lp}{m}\n        place arm {arms} into {lp}{m}\n        move to {lp}{m}\n    }}\n",
            g.speed,
            400 + 500 * r,
            m = all.join(", ")
        );
        // Never take a wafer into the last free arm while its next step is
        // full (type B's steps come after type A's).
        let n = g.steps.len();
        for k in 1..=n {
            let held: Vec<String> = (1..=a).map(|x| format!("R{r}.{x}")).collect();
            let mut steps = vec![k.to_string()];
            if let Some(j) = b_stages(g).and_then(|b| b.iter().position(|&i| i == k)) {
                steps.push((n + 3 + j).to_string());
            }
            s += &format!(
                "    deadlock {{\n        holding {}\n        full S{k}.*\n        step {}\n    }}\n",
                held.join(", "),
                steps.join(", ")
            );
        }
    }
    match (&g.types, b_stages(g)) {
        (Some((a, b, _)), Some(stages)) => {
            let route: Vec<String> = stages.iter().map(|i| format!("S{i}.*")).collect();
            s += &format!("    recipe A: LP -> {} -> LP\n", all.join(" -> "));
            s += &format!("    recipe B: LP -> {} -> LP\n", route.join(" -> "));
            s += &format!("    mix A {a}, B {b}\n}}\n");
        }
        _ => s += &format!("    recipe LP -> {} -> LP\n}}\n", all.join(" -> ")),
    }
    s
}

fn gen() -> impl Strategy<Value = Gen> {
    (
        prop::collection::vec(prop::collection::vec((prop::bool::weighted(0.25), 1u32..70), 1..=3), 1..=3),
        prop::collection::vec(1u32..=2, 1..=2),
        prop::sample::select(vec![300u32, 1000, 5000]),
        1u32..=30,
        prop::sample::select(vec![0u32, 10, 30]),
        any::<bool>(),
        prop::collection::vec(-300i32..300, 4),
        prop::collection::vec((prop::sample::select(vec![0u32, 0, 1, 2, 5]), 1u32..120), 1..=4),
        prop::option::weighted(0.4, (1u32..=3, 1u32..=3, prop::collection::vec(any::<bool>(), 1..=3))),
    )
        .prop_map(|(steps, arms, speed, handling_tenths, variation, full, jitter, clean, types)| Gen {
            steps,
            clean,
            arms,
            speed,
            handling_tenths,
            variation,
            full,
            jitter,
            types,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(48), ..ProptestConfig::default() })]

    #[test]
    fn no_episode_beats_the_bound(
        g in gen(),
        seed in any::<u64>(),
        dt in prop::sample::select(vec![0.0, 0.1, 1.0]),
        horizon in 50.0f64..1500.0,
    ) {
        let p = compile(&spec(&g));
        // The cyclic scheduler's 1-unit cycles are the strongest schedules
        // of the single-arm tools, whose robots the transportation plan prices.
        for name in baselines().map(|e| e.name).chain(["cyclic:h=300"]) {
            if fits(name, &p).is_err() {
                continue;
            }
            if let Err(e) = episode(&p, name, seed, dt, horizon) {
                return Err(TestCaseError::fail(format!("{e}\n{}", spec(&g))));
            }
        }
    }
}

#[test]
fn examples_stay_below_the_bound() {
    for name in ["radial", "track", "track-paper"] {
        let src = std::fs::read_to_string(format!("{}/../examples/{name}.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let p = compile(&src);
        let b = p.bound.clone().expect("a bound");
        for policy in baselines().map(|e| e.name) {
            if fits(policy, &p).is_err() {
                continue;
            }
            let mut best = 0;
            for seed in 0..5 {
                best = best.max(episode(&p, policy, seed, 0.1, 3600.0).unwrap_or_else(|e| panic!("{name}: {e}")));
            }
            eprintln!(
                "{name} {policy}: best {best} wafers in 3600 s, bound {:.1} ({:.1} wafers/h steady)",
                b.wafers_within(3600.0),
                b.steady_wafers_per_hour
            );
        }
    }
}

/// Mean and standard error of `xs`.
fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, (var / n).sqrt())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(24), ..ProptestConfig::default() })]

    /// The mean bound (docs/analysis.md §9, "The mean bound") bounds the expected count, so
    /// over many seeds the mean stays below it but for sampling noise (four
    /// standard errors: a bound that is one would fail once in 30,000).
    #[test]
    fn no_mean_beats_the_mean_bound(
        g in gen().prop_filter("variation", |g| g.variation > 0),
        first in 0u64..1_000_000,
        horizon in 50.0f64..1500.0,
    ) {
        let p = compile(&spec(&g));
        let b = p.bound.as_ref().expect("a bound");
        let bound = b.mean_wafers_within(horizon).expect("a mean bound with variation");
        prop_assert!(bound <= b.wafers_within(horizon) + 1e-9);
        for name in baselines().map(|e| e.name) {
            if fits(name, &p).is_err() {
                continue;
            }
            let mut n = Vec::new();
            for seed in first..first + 12 {
                match episode(&p, name, seed, 0.0, horizon) {
                    Ok(d) => n.push(d as f64),
                    Err(e) => return Err(TestCaseError::fail(format!("{e}\n{}", spec(&g)))),
                }
            }
            let (mean, se) = mean_se(&n);
            prop_assert!(mean <= bound + 4.0 * se + 1e-9, "{name}: mean {mean} ± {se} above the mean bound {bound}\n{}", spec(&g));
        }
    }
}

/// On one chamber served by a dual-arm robot the schedule is plain (swap
/// the next wafer in as soon as the chamber is done), so the mean bound is
/// nearly reached, while the bound of the shortest draws is a fifth above.
#[test]
fn the_mean_bound_is_tight_on_one_chamber() {
    let src = "tool one {
    handling 1 s
    variation 30 %
    start empty
    loadport LP at (0, 0, 0) wafers 400
    module C at (900, 0, 0) process 60 s
    robot R arms 2 speed 1000 mm/s at (400, 200, 0) {
        pick arm 1, 2 from LP, C
        place arm 1, 2 into LP, C
        move to LP, C
    }
    recipe LP -> C -> LP
}
";
    let p = compile(src);
    let b = p.bound.clone().expect("a bound");
    let h = 3600.0;
    let n: Vec<f64> = (0..32).map(|s| episode(&p, "greedy", s, 0.0, h).unwrap() as f64).collect();
    let (mean, se) = mean_se(&n);
    let (bm, bw) = (b.mean_wafers_within(h).expect("a mean bound"), b.wafers_within(h));
    eprintln!("one chamber: greedy {mean:.2} ± {se:.2} wafers, mean bound {bm:.2}, bound {bw:.2}");
    assert!(mean <= bm + 4.0 * se, "greedy {mean} ± {se} above the mean bound {bm}");
    assert!(mean >= 0.97 * bm, "greedy {mean} far below the mean bound {bm}");
    assert!(bw > 1.2 * bm, "the bound {bw} of the shortest draws should be well above the mean bound {bm}");
}

/// On a single-arm tool with one chamber per step the chamber stands empty
/// while the robot unloads it, puts the wafer down, fetches the next and
/// loads it (docs/analysis.md §9, "The exchange"): the bound counts it and
/// comes within 5 % of what the schedulers make, where it was 13 % above.
#[test]
fn the_exchange_tightens_the_single_arm_bound() {
    let src = "tool single {
    handling 3 s
    variation 0 %
    start empty
    loadport LoadPort at (0, 0, 0) wafers 1000
    module PM1 at (1000, 300, 0) process 60 s
    module PM2 at (1000, 900, 0) process 80 s
    module PM3 at (300, 1200, 0) process 70 s
    module PM4 at (-300, 1200, 0) process 50 s
    robot TM arms 1 speed 1000 mm/s at (300, 600, 0) {
        pick arm 1 from LoadPort, PM*
        place arm 1 into LoadPort, PM*
        move to LoadPort, PM*
    }
    recipe LoadPort -> PM1 -> PM2 -> PM3 -> PM4 -> LoadPort
    deadlock auto
}
";
    let p = compile(src);
    let b = p.bound.clone().expect("a bound");
    // PM2: 80 + 2 x 3 s held, then 2 x 3 s handling and the crossings
    // PM2 -> PM3 -> PM1 -> PM2 (761.6 + 1140.2 + 600 mm at 1000 mm/s).
    let cycle = 80.0 + 12.0 + (761.577 + 1140.175 + 600.0) / 1000.0;
    assert!((b.steady_wafers_per_hour - 3600.0 / cycle).abs() < 0.01, "{}", b.steady_wafers_per_hour);
    let best = ["greedy", "lookahead"].iter().map(|&name| episode(&p, name, 0, 0.1, 3600.0).unwrap()).max().unwrap();
    let bound = b.wafers_within(3600.0);
    eprintln!("single-arm: best {best} wafers in 3600 s, bound {bound:.2}");
    assert!(f64::from(best) <= bound && bound <= 1.05 * f64::from(best), "best {best}, bound {bound}");

    // A second arm makes the swap possible: no exchange term.
    let dual = src.replace("arms 1", "arms 2").replace("arm 1 ", "arm 1, 2 ");
    let b2 = compile(&dual).bound.clone().expect("a bound");
    assert!((b2.steady_wafers_per_hour - 3600.0 / 86.0).abs() < 0.01, "{}", b2.steady_wafers_per_hour);
}

/// Each leg is priced at its own crossing, and the flow into and out of
/// every module balances (docs/analysis.md §9, "The steady-state LP"): a
/// dual-arm robot feeding a near and a far chamber (1 s and 4 s from the
/// load port, 12 s per wafer each) can only use the near one at its own
/// rate, so the far one's dearer legs bound the rest. Per wafer via A the
/// robot spends 2 x (2 x 1 s + 1 s / 2 arms) = 5 s, via B 8 s; with A full
/// (1/12 per s), B takes (1 - 5/12) / 8 = 7/96 per s: 562.5 wafers/h, where
/// pricing every leg at the cheapest crossing allowed both chambers' 600.
#[test]
fn each_leg_is_priced_at_its_own_module() {
    let src = "tool legs {
    handling 1 s
    variation 0 %
    start empty
    loadport LoadPort at (0, 0, 0) wafers 1000
    module A at (1000, 0, 0) process 10 s
    module B at (0, 4000, 0) process 10 s
    robot TM arms 2 speed 1000 mm/s at (0, 0, 0) {
        pick arm 1, 2 from LoadPort, A, B
        place arm 1, 2 into LoadPort, A, B
        move to LoadPort, A, B
    }
    recipe LoadPort -> [A, B] -> LoadPort
    deadlock auto
}
";
    let p = compile(src);
    let b = p.bound.clone().expect("a bound");
    assert!((b.steady_wafers_per_hour - 562.5).abs() < 0.01, "{}", b.steady_wafers_per_hour);
    for name in ["greedy", "lookahead"] {
        episode(&p, name, 0, 0.1, 1800.0).unwrap();
    }
}

/// A robot's transfer of more than 1,024 edges (two stages of 33 chambers
/// joined: 1,089) gets one variable priced at its cheapest edge and leaves
/// the module steps it reaches unbalanced (docs/analysis.md §9): the LP
/// stays linear in the tool, and it is still a bound.
#[test]
fn a_transfer_of_many_edges_is_priced_together() {
    let mut src = String::from(
        "tool wide {\n    handling 1.5 s\n    variation 10 %\n    start empty\n    loadport LoadPort at (0, 0, 0) wafers 1000\n",
    );
    for s in 1..=2 {
        for i in 1..=33 {
            let y = if s == 1 { 1500 + 300 * i } else { -1500 - 300 * i };
            src += &format!("    module PM{s}.{i} at ({}, {y}, 0) process 60 s\n", 1500 + 20 * i);
        }
    }
    src += "    robot TM arms 2 speed 1000 mm/s at (1200, 0, 0) {
        pick arm 1, 2 from LoadPort, PM*
        place arm 1, 2 into LoadPort, PM*
        move to LoadPort, PM*
    }
    recipe LoadPort -> PM1.* -> PM2.* -> LoadPort
    deadlock \"TM would fill its last arm (PM1.* full)\" { holding TM.1, TM.2 full PM1.* step 1 }
    deadlock \"TM would fill its last arm (PM2.* full)\" { holding TM.1, TM.2 full PM2.* step 2 }
}
";
    let p = compile(&src);
    let b = p.bound.clone().expect("a bound");
    // Never above a stage's 33 chambers at the shortest draw (54 s + 2 x 1.5 s).
    assert!(b.steady_wafers_per_hour <= 3600.0 * 33.0 / 57.0 + 1e-6, "{}", b.steady_wafers_per_hour);
    for name in ["greedy", "lookahead"] {
        episode(&p, name, 0, 0.1, 1200.0).unwrap();
    }
}
