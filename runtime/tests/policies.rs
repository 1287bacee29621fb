//! The baselines of `runtime/src/policy.rs` on the compiled example programs
//! (`examples/programs/*.program.json`; the runtime does not depend on the
//! compiler): the values docs/results.md reports under the paper's protocol,
//! the reference's golden values of its Env B heuristic, and the rules each
//! baseline documents, decision by decision. These tests are the runtime's
//! own, so that mutation testing of the runtime needs to build nothing else
//! (docs/testing.md).

use ctool_program::{ActionId, Command, Program};
use ctool_runtime::eval::{evaluate, run_episode, Hooks, Protocol};
use ctool_runtime::policy::{self, Greedy, Lookahead, PaperTrack, Policy, RandomPolicy};
use ctool_runtime::{Env, EnvConfig, RngMode};
use std::sync::Arc;

fn program(name: &str) -> Arc<Program> {
    let path = format!("{}/../examples/programs/{name}.program.json", env!("CARGO_MANIFEST_DIR"));
    Arc::new(Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap())
}

fn paper(p: &Arc<Program>, name: &str, protocol: Protocol) -> (f64, Vec<u32>) {
    let cfg = EnvConfig::from_program(p);
    let make = || policy::by_name(name, p, 0).unwrap();
    let e = evaluate(p, &cfg, &protocol, &make, Hooks { progress: None, log: None }).unwrap();
    assert!(e.episodes.iter().all(|s| s.invalid_actions == 0), "{name} took an invalid action");
    (e.upeh_mean, e.episodes.iter().map(|s| s.wafers).collect())
}

/// docs/results.md, "Baselines with the swap, per mask set", radial row
/// (dt 0.1 s, 3600 s, seeds 0-4, the spec's patterns).
#[test]
fn radial_baselines_score_what_the_results_report() {
    let p = program("radial");
    let (g, gw) = paper(&p, "greedy", Protocol::PAPER);
    assert_eq!(format!("{g:.1}"), "98.6", "{gw:?}");
    let (l, lw) = paper(&p, "lookahead", Protocol::PAPER);
    assert_eq!(format!("{l:.1}"), "101.2", "{lw:?}");
    let (r, rw) = paper(&p, "random", Protocol::PAPER);
    assert_eq!(format!("{r:.1}"), "63.2", "{rw:?}");
    assert_eq!(rw, vec![64, 64, 64, 62, 62]);
    assert!(policy::by_name("paper-track", &p, 0).is_none() || policy::fits("paper-track", &p).is_err());
}

/// The track row, over 1800 s at dt 1 s (the hour-long protocol is checked
/// by `ctoolc simulate` in docs/results/regen.py's listing): the order of
/// the baselines holds and the values are pinned.
#[test]
fn track_baselines_keep_their_order() {
    let p = program("track");
    let short = Protocol { dt: 1.0, horizon: 1800.0, episodes: 3, first_seed: 0, rng: RngMode::Seeded };
    let (g, gw) = paper(&p, "greedy", short);
    let (l, lw) = paper(&p, "lookahead", short);
    let (t, tw) = paper(&p, "paper-track", short);
    eprintln!("track 1800 s: greedy {gw:?}, lookahead {lw:?}, paper-track {tw:?}");
    assert!(l >= g && g > t && t > 200.0, "{l} {g} {t}");
    assert_eq!([gw, lw, tw], PINNED_TRACK.map(|w| w.to_vec()));
}

/// Wafers per seed (0-2) over 1800 s at dt 1 s on track: greedy, lookahead,
/// paper-track.
const PINNED_TRACK: [[u32; 3]; 3] = [[149, 147, 149], [149, 150, 151], [140, 138, 140]];

fn test_program(stem: &str) -> Arc<Program> {
    let path = format!("{}/tests/data/{stem}.program.json", env!("CARGO_MANIFEST_DIR"));
    Arc::new(Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap())
}

/// The rules for re-entrant modules (greedy keeps a re-entrant module for
/// the wafers coming back to it, and limits the wafers in the tool) and for
/// a tool with a second robot and pair actions: the wafers per seed are
/// pinned (any change to the rules shows), and neither baseline stalls.
#[test]
fn baselines_on_a_reentrant_tool_and_on_pair_actions() {
    let short = Protocol { dt: 0.1, horizon: 1800.0, episodes: 3, first_seed: 0, rng: RngMode::Seeded };
    let mut got = Vec::new();
    for stem in ["reentrant-steps", "pair-actions"] {
        let p = test_program(stem);
        for name in ["greedy", "lookahead"] {
            let (_, w) = paper(&p, name, short);
            assert!(w.iter().all(|&x| x > 0), "{stem} {name}: {w:?}");
            got.push(w);
        }
    }
    eprintln!("{got:?}");
    assert_eq!(got, PINNED_OTHER.iter().map(|v| v.to_vec()).collect::<Vec<_>>());
}

/// Wafers per seed (0-2) over 1800 s at dt 0.1 s: reentrant-steps greedy,
/// lookahead; pair-actions greedy, lookahead.
const PINNED_OTHER: [[u32; 3]; 4] = [[31, 31, 31], [31, 31, 31], [104, 103, 103], [104, 103, 103]];

fn reference_env(p: &Arc<Program>, dt: f64, horizon: f64) -> Env {
    let mut cfg = EnvConfig::from_program(p);
    cfg.dt = dt;
    cfg.horizon = horizon;
    cfg.rng = RngMode::Reference;
    cfg.reference_quirks = true;
    Env::new(p.clone(), cfg).unwrap()
}

/// The reference's golden values of its Env B heuristic (tests/data/README.md).
#[test]
fn paper_track_matches_the_reference() {
    let p = program("track");
    let mut env = reference_env(&p, 1.0, 1000.0);
    let mut pol = PaperTrack::new(&p);
    let st = run_episode(&mut env, &mut pol, 0, |_| {});
    assert_eq!((st.wafers, st.moving_dist, st.substeps), (82, 803_831, 9000));
    assert!((st.reward_sum - 484.655).abs() < 5e-4, "{}", st.reward_sum);
    assert_eq!(pol.masked(), 0);
    assert_eq!(pol.name(), "paper-track");
    assert!(PaperTrack::fits(&p).is_ok());
    assert!(PaperTrack::fits(&program("radial")).is_err());
}

/// Every decision of `pol` over an episode is legal, and `check` holds.
fn each_decision(p: &Arc<Program>, pol: &mut dyn Policy, seed: u64, mut check: impl FnMut(&Env, usize)) {
    let mut cfg = EnvConfig::from_program(p);
    cfg.horizon = 400.0;
    let mut env = Env::new(p.clone(), cfg).unwrap();
    env.reset(seed);
    pol.reset(seed);
    while !env.ended() {
        let a = pol.act(&env);
        assert!(env.mask()[a.index()], "{} chose a masked action", pol.name());
        assert_eq!(p.actions[a.index()].robot, env.current_robot(), "{} acted for another robot", pol.name());
        check(&env, a.index());
        let r = env.step(a);
        if r.terminated || r.truncated {
            break;
        }
    }
}

/// Greedy's first rule: when a place is legal it places (never a pick, a
/// move or a no-op instead); it no-ops only when nothing but the no-op is
/// legal or its rules hold it back; lookahead adds moves where greedy waits.
#[test]
fn greedy_places_before_picking_and_lookahead_moves_where_greedy_waits() {
    for name in ["radial", "track"] {
        let p = program(name);
        let (mut g, mut moves, mut waits) = (Greedy::new(&p), 0, 0);
        each_decision(&p, &mut g, 1, |env, a| {
            let legal = |c: Command| (0..p.actions.len()).any(|k| env.mask()[k] && p.actions[k].command == c);
            let c = p.actions[a].command;
            if legal(Command::Place) {
                assert_eq!(c, Command::Place, "{name}: greedy did not place");
            }
            if c == Command::NoOp && (legal(Command::Pick) || legal(Command::Place)) {
                waits += 1;
            }
            moves += usize::from(c == Command::Move);
        });
        assert_eq!(g.name(), "greedy");
        let mut l = Lookahead::new(&p);
        let mut lmoves = 0;
        each_decision(&p, &mut l, 1, |_, a| lmoves += usize::from(p.actions[a].command == Command::Move));
        assert_eq!(l.name(), "lookahead");
        assert!(lmoves > moves, "{name}: lookahead {lmoves} moves, greedy {moves}");
        eprintln!("{name}: greedy waits {waits}");
    }
}

/// The random policy: legal actions, reproducible from its seed, different
/// across seeds, and uniform enough to use every kind of command.
#[test]
fn random_policy_is_seeded_and_legal() {
    let p = program("radial");
    let run = |seed| {
        let mut v = Vec::new();
        each_decision(&p, &mut RandomPolicy::new(seed), seed, |_, a| v.push(a));
        v
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4), run(5));
    // An episode's generator is seeded by the policy's seed XOR the
    // episode's: policy 1 in episode 1 draws what policy 0 draws in episode 0.
    let episode = |policy_seed: u64, episode_seed: u64| {
        let mut pol = RandomPolicy::new(policy_seed);
        pol.reset(episode_seed);
        let mut env = Env::new(p.clone(), EnvConfig::from_program(&p)).unwrap();
        env.reset(0);
        (0..2000)
            .map(|_| {
                let a = pol.act(&env);
                env.step(a);
                a
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(episode(1, 1), episode(0, 0));
    assert_eq!(episode(6, 3), episode(5, 0));
    assert_ne!(episode(1, 0), episode(0, 0));
    let kinds: std::collections::BTreeSet<_> = run(4).iter().map(|&a| p.actions[a].command).collect();
    assert_eq!(kinds.len(), 4, "{kinds:?}");
    assert_eq!(RandomPolicy::new(0).name(), "random");
}

#[test]
fn baselines_by_name() {
    let p = program("track");
    for name in policy::baselines().map(|e| e.name) {
        let pol = policy::by_name(name, &p, 0).unwrap_or_else(|| panic!("{name}"));
        assert_eq!(pol.name(), name);
    }
    assert!(policy::by_name("nonsense", &p, 0).is_none());
    assert!(policy::fits("greedy", &p).is_ok());
    // The planner's names are checked by `fits` too.
    assert!(policy::fits("rollout:h=30,n=2", &p).is_ok());
    assert!(policy::fits("rollout", &p).is_ok());
    for bad in ["rollout:h=0", "rollout:n=0", "rollout:base=ppo", "rollout:ev=maybe"] {
        assert!(policy::fits(bad, &p).unwrap_err().contains("rollout"), "{bad}");
    }
}

/// A policy of the test's own: the first valid action.
struct FirstValid;

impl Policy for FirstValid {
    fn act(&mut self, env: &ctool_runtime::Env) -> ActionId {
        let i = env.mask().iter().position(|&m| m).expect("a valid action (the no-op at least)");
        ActionId::from_index(i)
    }
    fn name(&self) -> &str {
        "first-valid"
    }
}

/// Adding a policy is one catalogue entry (and the policy's own code): the
/// same resolution that every command and the Python package use
/// (`policy::resolve` is `resolve_in(CATALOGUE, ..)`) finds it, checks its
/// options and fit, and lists it in the error for an unknown name.
#[test]
fn a_new_policy_is_one_catalogue_entry() {
    use ctool_runtime::policy::catalogue::{check_name_in, resolve_in, Entry, Kind, PolicyError};
    let mut catalogue: Vec<Entry> = policy::CATALOGUE.to_vec();
    catalogue.push(Entry {
        name: "first-valid",
        description: "the first valid action (a test's toy)",
        kind: Kind::Baseline,
        compare: false,
        options: |name, _| if name.contains(':') { Err("takes no options".into()) } else { Ok(()) },
        fits: |p| if p.robots.len() == 1 { Ok(()) } else { Err("one robot only".into()) },
        make: |_, _, _| Box::new(FirstValid),
    });
    let radial = program("radial");
    assert!(matches!(
        resolve_in(&catalogue, "first-valid", &radial, 0).map(|_| ()),
        Err(PolicyError::DoesNotFit { ref why, .. }) if why == "one robot only"
    ));
    let path = format!("{}/tests/data/minimal.program.json", env!("CARGO_MANIFEST_DIR"));
    let one = Arc::new(Program::from_json(&std::fs::read_to_string(path).unwrap()).unwrap());
    let mut pol = resolve_in(&catalogue, "first-valid", &one, 0).expect("the toy resolves");
    let mut env = ctool_runtime::Env::new(one.clone(), ctool_runtime::EnvConfig::from_program(&one)).unwrap();
    env.reset(0);
    let a = pol.act(&env);
    assert!(env.mask()[a.index()]);
    assert!(matches!(check_name_in(&catalogue, "first-valid:x", 0), Err(PolicyError::Options { .. })));
    let unknown = check_name_in(&catalogue, "nope", 0).map(|_| ()).unwrap_err().to_string();
    assert_eq!(
        unknown,
        "unknown policy `nope`; policies: random, greedy, lookahead, paper-track, rollout, cyclic, first-valid"
    );
    // The shipped catalogue: what the commands and Python resolve.
    assert!(policy::resolve("rollout:h=60,n=1", &radial, 0).is_ok());
    assert!(matches!(policy::resolve("paper-track", &radial, 0).map(|_| ()), Err(PolicyError::DoesNotFit { .. })));
    assert_eq!(
        policy::baselines().map(|e| e.name).collect::<Vec<_>>(),
        ["random", "greedy", "lookahead", "paper-track"]
    );
}
