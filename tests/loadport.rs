//! The load port is never reserved: on generated tools where 2-3 robots pick
//! from and place into the load port, several picks and places are in flight
//! there at once, and ctool's default (reservations on) runs exactly as the
//! reference's rules (no reservations) on every sub-step, because every other
//! module has one owner robot.

use ctool_compiler::model::Command;
use ctool_runtime::policy::{Greedy, Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig};
use proptest::prelude::*;
use std::sync::Arc;

/// A tool whose robots each own `per_robot` modules of one process step and
/// all serve the load port: robot i picks from LP into its arm, places into
/// its modules, picks them back and places into LP.
fn spec(robots: usize, arms: &[u32], per_robot: usize, process: &[u32], speed: u32) -> String {
    let mut s = String::from("tool shared_lp {\n    handling 1.5 s\n    variation 10 %\n");
    s += "    loadport LP at (0, 0, 0) wafers 400\n";
    for r in 0..robots {
        for k in 0..per_robot {
            let x = 800 + 700 * k;
            let y = 900 * r as i64 - 900;
            s += &format!("    module PM{r}.{k} at ({x}, {y}, 0) process {} s\n", process[(r + k) % process.len()]);
        }
    }
    for r in 0..robots {
        let a = arms[r % arms.len()];
        let arm_list = if a == 2 { "1, 2" } else { "1" };
        s += &format!(
            "    robot R{r} arms {a} speed {speed} mm/s at (400, {}, 0) {{\n        pick arm {arm_list} from LP, PM{r}.*\n        place arm {arm_list} into LP, PM{r}.*\n        move to LP, PM{r}.*\n    }}\n",
            300 * r
        );
    }
    // A robot never takes a new wafer into its last free arm while its
    // modules are full (without it, a one-arm robot deadlocks at once).
    for r in 0..robots {
        let held: Vec<String> = (1..=arms[r % arms.len()]).map(|a| format!("R{r}.{a}")).collect();
        s += &format!(
            "    deadlock {{\n        holding {}\n        full PM{r}.*\n        step 1\n    }}\n",
            held.join(", ")
        );
    }
    let groups: Vec<String> = (0..robots).map(|r| format!("PM{r}.*")).collect();
    s += &format!("    recipe LP -> [{}] -> LP\n}}\n", groups.join(", "));
    s
}

fn program(src: &str) -> Arc<ctool_compiler::Program> {
    match ctool_compiler::compile_source(src) {
        Ok(c) => Arc::new(c.program),
        Err(d) => panic!("generated tool does not compile: {d:?}\n{src}"),
    }
}

/// Robots with a pick or place in flight at the load port (before a pick or
/// place, the deciding robot is idle: this counts the others).
fn in_flight_at_lp(env: &Env) -> usize {
    let lp = env.program().loadport;
    env.state().robots.iter().filter(|r| r.action.is_some_and(|a| a.command != Command::Move && a.target == lp)).count()
}

#[test]
fn the_load_port_gets_no_unreserved_guard() {
    let p = program(&spec(3, &[1, 2], 2, &[20, 35], 1000));
    let lp = p.loadport;
    for ins in &p.masks.code {
        if let ctool_compiler::bytecode::Op::Unreserved { module } = ins.op {
            assert_ne!(module, lp, "an unreserved guard at the load port");
        }
    }
}

proptest! {
    // A fixed seed: the same 16 tools on every run. (With fresh random cases
    // a tool whose robots never meet at the load port, e.g. two fast
    // single-arm robots in lockstep, came up now and then, and the overlap
    // assertion below failed without anything being wrong.)
    #![proptest_config(ProptestConfig {
        cases: 16,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x10AD_5EED),
        ..ProptestConfig::default()
    })]

    #[test]
    fn several_robots_at_the_load_port_run_as_the_reference(
        robots in 2usize..=3,
        arms in prop::collection::vec(1u32..=2, 3),
        per_robot in 1usize..=2,
        process in prop::collection::vec(5u32..60, 3),
        speed in prop::sample::select(vec![300u32, 1000, 4000]),
        dt_tenths in prop::sample::select(vec![0u32, 1, 10]),
        seed in any::<u64>(),
    ) {
        let p = program(&spec(robots, &arms, per_robot, &process, speed));
        let mut cfg = EnvConfig::from_program(&p);
        cfg.dt = dt_tenths as f64 / 10.0;
        cfg.horizon = 900.0;
        let mut reference = cfg.clone();
        reference.reservations = false;
        let mut ours = Env::new(p.clone(), cfg).unwrap();
        let mut theirs = Env::new(p.clone(), reference).unwrap();
        ours.reset(seed);
        theirs.reset(seed);
        // Greedy keeps wafers flowing (the robots meet at the load port);
        // random decisions in between reach other states.
        let mut greedy = Greedy::new(&p);
        let mut random = RandomPolicy::new(seed);
        let mut coin = ctool_runtime::rng::Xoshiro::new(seed, 1);
        let mut overlap = 0usize;
        for step in 0..6000 {
            prop_assert_eq!(ours.mask(), theirs.mask(), "masks differ at sub-step {}", step);
            prop_assert_eq!(ours.obs(), theirs.obs(), "observations differ at sub-step {}", step);
            prop_assert_eq!(ours.state().modules[p.loadport.index()].reserved_by, None);
            let a = if coin.next_u64().is_multiple_of(4) { random.act(&ours) } else { greedy.act(&ours) };
            // A pick or place at the load port issued while another robot has
            // one in flight there: what a reservation would have masked.
            let act = p.action(a);
            if act.command != Command::Move && act.target == Some(p.loadport) && in_flight_at_lp(&ours) >= 1 {
                overlap += 1;
            }
            let (r1, r2) = (ours.step(a), theirs.step(a));
            prop_assert!(!r1.invalid);
            prop_assert_eq!(r1.reward.to_bits(), r2.reward.to_bits());
            if r1.terminated || r1.truncated {
                break;
            }
        }
        prop_assert_eq!(ours.done_count(), theirs.done_count());
        prop_assert!(overlap > 0, "no two robots were ever in flight at the load port");
    }
}

/// Found by `tests/fuzz_run.rs`: two robots picking from a load port with one
/// unprocessed wafer left both got a valid pick (the reference's `before > 0`
/// test), and the second completion took a wafer that was not there (an
/// arithmetic overflow). The load port is ready to pick only while it has
/// more wafers than picks in flight towards it.
#[test]
fn the_last_wafer_is_handed_out_once() {
    for wafers in 1..=3u32 {
        let src = spec(3, &[1, 2], 1, &[20, 35], 1000).replace("wafers 400", &format!("wafers {wafers}"));
        let p = program(&src);
        for dt in [0.0, 0.1, 1.0] {
            for seed in 0..8 {
                let mut cfg = EnvConfig::from_program(&p);
                cfg.dt = dt;
                cfg.horizon = 600.0;
                let mut env = Env::new(p.clone(), cfg).unwrap();
                env.reset(seed);
                let mut random = RandomPolicy::new(seed);
                let mut picks = 0u32;
                for _ in 0..20_000 {
                    let a = random.act(&env);
                    let act = p.action(a);
                    if act.command == Command::Pick && act.target == Some(p.loadport) {
                        picks += 1;
                    }
                    let r = env.step(a);
                    assert!(!r.invalid);
                    let s = env.state();
                    let in_flight = s.loadport_picks_in_flight(&p);
                    assert!(in_flight <= s.before, "{in_flight} picks in flight for {} wafers", s.before);
                    if r.terminated || r.truncated {
                        break;
                    }
                }
                assert!(picks <= wafers, "{picks} picks from a load port of {wafers} wafers");
            }
        }
    }
}
