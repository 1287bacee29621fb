//! Synthesised masks (`deadlock auto`, `compiler/src/deadlock/auto.rs`,
//! docs/analysis.md §11) against brute force, on radial, the shared load
//! lock example, the small fixtures and generated tools (2-3 robots, 1-2
//! arms, 3-5 steps):
//!
//! * every action the table allows keeps the tool live: every state
//!   reachable under it can still be emptied (a search from each state);
//! * every action it forbids leads to a state from which the tool cannot be
//!   emptied whatever the robots do (a search from that state in the model
//!   without any mask), so a deadlock or a stuck wafer can be forced there;
//! * episodes under every baseline and random actions never deadlock, at
//!   dt 0, 0.1 and 1 s.

use ctool_compiler::deadlock::explicit::Graph;
use ctool_compiler::deadlock::model::{Label, Model, Setup};
use ctool_compiler::{compile_source, with_masks, Masks, Program};
use ctool_runtime::eval::run_episode;
use ctool_runtime::policy;
use ctool_runtime::{Env, EnvConfig};
use petgraph::graph::NodeIndex;
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use proptest::prelude::*;
use std::sync::Arc;

const HERE: &str = env!("CARGO_MANIFEST_DIR");

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{HERE}/{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The text with synthesised masks, and the same text with no masks at all.
fn pair(src: &str) -> (String, String) {
    let auto = with_masks(src, Masks::Auto).expect("parses");
    let free = auto.replace("    deadlock auto\n", "");
    assert_ne!(auto, free, "`deadlock auto` is on a line of its own");
    (auto, free)
}

/// From state `x` of `g`, a state with no wafer in the tool is reachable.
fn empties(m: &Model<'_>, g: &Graph, x: usize) -> bool {
    let mut seen = vec![false; g.len()];
    let mut stack = vec![x];
    seen[x] = true;
    while let Some(y) = stack.pop() {
        if m.wafers(g.state(y)) == 0 {
            return true;
        }
        for e in g.graph.edges_directed(NodeIndex::new(y), Direction::Outgoing) {
            let t = e.target().index();
            if !seen[t] {
                seen[t] = true;
                stack.push(t);
            }
        }
    }
    false
}

/// Both directions on one tool; returns (reachable states, forbidden pairs).
fn check_both_directions(name: &str, src: &str) -> (usize, usize) {
    let (auto, free) = pair(src);
    let pa = compile_source(&auto).unwrap_or_else(|d| panic!("{name}: {d:?}")).program;
    let tool_a = ctool_compiler::check_source(&auto).unwrap().tool;
    let pf = compile_source(&free).unwrap_or_else(|d| panic!("{name}: {d:?}")).program;
    let tool_f = ctool_compiler::check_source(&free).unwrap().tool;
    assert!(pa.masks.supervisor.is_some() && pa.format_version == 2, "{name}");
    assert!(pf.masks.supervisor.is_none() && pf.format_version == 1, "{name}");
    let (sa, sf) = (Setup::new(&tool_a, &pa), Setup::new(&tool_f, &pf));
    assert_eq!(sa.classes, sf.classes, "{name}: the table keeps the classes it was made with");
    let (ma, mf) = (Model::global(&pa, &sa, false), Model::global(&pf, &sf, false));
    let limit = 1_000_000;
    let ga = Graph::explore(&ma, ma.initial(), limit);
    let gf = Graph::explore(&mf, mf.initial(), limit);
    assert!(!ga.truncated && !gf.truncated, "{name}");
    let mut forbidden = 0;
    let mut succ = Vec::new();
    for i in 0..ga.len() {
        let s = ga.state(i);
        let x = gf.states.get_index_of(s).unwrap_or_else(|| panic!("{name}: a supervised state is reachable"));
        assert!(empties(&mf, &gf, x), "{name}: state {i} under the table cannot be emptied");
        let allowed: Vec<Label> =
            ga.graph.edges_directed(NodeIndex::new(i), Direction::Outgoing).map(|e| e.weight().label).collect();
        mf.successors(s, &mut succ);
        for y in succ.drain(..) {
            if allowed.contains(&y.label) {
                continue;
            }
            forbidden += 1;
            let t = gf.states.get_index_of(&y.state).expect("a successor is explored");
            assert!(!empties(&mf, &gf, t), "{name}: the table forbids {:?} in state {i}, which stays live", y.label);
        }
        // The table forbids nothing else than what it says.
        for e in ga.graph.edges_directed(NodeIndex::new(i), Direction::Outgoing) {
            let t = ga.state(e.target().index());
            assert!(gf.states.contains(t), "{name}");
        }
    }
    (ga.len(), forbidden)
}

#[test]
fn the_table_allows_exactly_the_live_actions() {
    let radial = check_both_directions("radial", &read("../examples/radial.ctool"));
    // Pinned: docs/results.md, "Synthesised masks".
    assert_eq!(radial, (1516, 132), "radial");
    check_both_directions("shared-loadlock", &read("../examples/shared-loadlock.ctool"));
    check_both_directions("deadlock-auto", &read("fixtures/pass/deadlock-auto.ctool"));
    for f in ["shared-buffer", "stuck-wafer", "reentrant", "single-arm-two-stages", "dual-arm-three-stage-loop"] {
        check_both_directions(f, &read(&format!("fixtures/deadlock/{f}.ctool")));
    }
}

/// A serial tool: `steps` process steps of 1-2 modules each, the transfers
/// between consecutive steps (load port to load port) split among the
/// robots in order, each robot with 1 or 2 arms. Neighbouring robots share
/// the modules between their parts.
fn generated(steps: &[u8], robots: &[(u8, u8)]) -> String {
    let mut s = String::from("tool gen {\n    handling 1 s\n    loadport LP at (0, 0, 0)\n");
    for (i, &n) in steps.iter().enumerate() {
        for j in 1..=u32::from(n) {
            s.push_str(&format!(
                "    module S{i}.{j} at ({}, {}, 0) process {} s\n",
                1000 * (i + 1),
                300 * j,
                10 + 7 * i
            ));
        }
    }
    let group = |k: usize| if k == 0 || k == steps.len() + 1 { "LP".to_string() } else { format!("S{}.*", k - 1) };
    // Transfers 0 -> 1, ..., n -> n + 1 (0 and n + 1 are the load port).
    let transfers = steps.len() + 1;
    let shares: u32 = robots.iter().map(|r| u32::from(r.1)).sum();
    let mut start = 0usize;
    for (r, &(arms, share)) in robots.iter().enumerate() {
        let mut end = start + (transfers as u32 * u32::from(share)).div_ceil(shares) as usize;
        if r + 1 == robots.len() {
            end = transfers;
        }
        let end = end.clamp(start + 1, transfers);
        let from: Vec<String> = (start..end).map(group).collect();
        let into: Vec<String> = (start + 1..=end).map(group).collect();
        let arm_list = if arms == 1 { "arm 1".to_string() } else { "arm 1, 2".to_string() };
        s.push_str(&format!(
            "    robot R{r} arms {arms} speed 1000 mm/s at ({}, 0, 0) {{\n        pick {arm_list} from {}\n        place {arm_list} into {}\n    }}\n",
            1000 * start + 500,
            from.join(", "),
            into.join(", ")
        ));
        start = end;
        if start >= transfers {
            break;
        }
    }
    let recipe: Vec<String> = (0..=steps.len() + 1).map(group).collect();
    s.push_str(&format!("    recipe {}\n}}\n", recipe.join(" -> ")));
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::proptest_cases(6), ..ProptestConfig::default() })]

    #[test]
    fn generated_tools_against_brute_force(
        steps in proptest::collection::vec(1u8..=2, 3..=5),
        robots in proptest::collection::vec((1u8..=2, 1u8..=3), 2..=3),
    ) {
        let src = generated(&steps, &robots);
        let (auto, _) = pair(&src);
        match compile_source(&auto) {
            Ok(_) => {
                check_both_directions("generated", &src);
            }
            // Only a tool that no masks keep live may be refused.
            Err(d) => prop_assert!(
                d.iter().any(|x| x.code == ctool_compiler::codes::deadlock::AUTO_NOT_LIVE),
                "{src}\n{d:?}"
            ),
        }
    }
}

#[test]
fn episodes_under_synthesised_masks_never_deadlock() {
    let tools = [
        ("radial", read("../examples/radial.ctool")),
        ("shared-loadlock", read("../examples/shared-loadlock.ctool")),
        ("deadlock-auto", read("fixtures/pass/deadlock-auto.ctool")),
        ("twin-cluster", read("fixtures/pass/twin-cluster.ctool")),
        ("shared-buffer", read("fixtures/deadlock/shared-buffer.ctool")),
    ];
    for (name, src) in &tools {
        let p: Arc<Program> = Arc::new(compile_source(&pair(src).0).unwrap().program);
        for pol in ["random", "greedy", "lookahead"] {
            for dt in [0.0, 0.1, 1.0] {
                for seed in 0..2 {
                    let mut cfg = EnvConfig::from_program(&p);
                    cfg.dt = dt;
                    cfg.horizon = 900.0;
                    let mut env = Env::new(p.clone(), cfg).unwrap();
                    let mut policy = policy::by_name(pol, &p, seed).unwrap();
                    let st = run_episode(&mut env, policy.as_mut(), seed, |_| {});
                    assert_eq!(st.deadlocked_at, None, "{name} {pol} dt {dt} seed {seed}");
                    assert_eq!(st.invalid_actions, 0, "{name} {pol} dt {dt} seed {seed}");
                    // (Event-driven random episodes may jump to the end at
                    // the first no-op with nothing running.)
                    if pol != "random" || dt > 0.0 {
                        assert!(st.wafers > 0, "{name} {pol} dt {dt} seed {seed}: no wafer finished");
                    }
                }
            }
        }
    }
}

/// Track is over the exact synthesis's limit: `--masks auto` gets the
/// compositional synthesis (`compiler/src/deadlock/compose.rs`): patterns
/// the decomposition proves, each as narrow as the proof allows.
#[test]
fn track_gets_compositional_masks_that_are_proved_and_narrower_than_the_references() {
    let track = read("../examples/track.ctool");
    let c = compile_source(&pair(&track).0).expect("synthesised");
    let comp = c.compositional.as_ref().expect("the compositional synthesis ran");
    assert!(c.program.masks.supervisor.is_none(), "patterns, not a table");
    assert_eq!(comp.patterns.len(), 7, "{}", comp.text);
    // Each holds all of its robot's arms and names what the other arm may
    // carry (the swap is allowed otherwise); none is about UnitD, which the
    // reference's patterns also guard.
    assert!(comp.patterns.iter().all(|d| !d.carrying.is_empty()), "{}", comp.text);
    assert!(!comp.text.contains("UnitD"), "{}", comp.text);
    // The analysis proves the compiled program, as `check` would.
    let opts = ctool_compiler::deadlock::Options::default();
    let src = pair(&track).0;
    let a = ctool_compiler::deadlock::analyse(&c.tool, &c.program, &src, &opts);
    assert!(a.proved, "{:?}", a.diagnostics);
    // Fewer local states removed than by the reference's patterns.
    let reference = compile_source(&track).unwrap();
    let r = ctool_compiler::deadlock::analyse(&reference.tool, &reference.program, &track, &opts);
    let local = |a: &ctool_compiler::deadlock::Analysis| match &a.method {
        ctool_compiler::deadlock::Method::Decomposed { local_states, .. } => {
            local_states.iter().map(|x| x.1).sum::<usize>()
        }
        _ => panic!("decomposition expected"),
    };
    assert!(local(&a) > local(&r), "{} local states against the reference's {}", local(&a), local(&r));
    // Short episodes of every baseline and random actions never deadlock.
    let p: Arc<Program> = Arc::new(c.program);
    for pol in ["random", "greedy", "lookahead"] {
        for dt in [0.0, 1.0] {
            let mut cfg = EnvConfig::from_program(&p);
            cfg.dt = dt;
            cfg.horizon = 600.0;
            let mut env = Env::new(p.clone(), cfg).unwrap();
            let mut policy = policy::by_name(pol, &p, 3).unwrap();
            let st = run_episode(&mut env, policy.as_mut(), 3, |_| {});
            assert_eq!(st.deadlocked_at, None, "{pol} dt {dt}");
            assert_eq!(st.invalid_actions, 0, "{pol} dt {dt}");
        }
    }
}
