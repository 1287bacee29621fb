//! Property tests over randomly generated tools: compiling never panics,
//! every action refers to a real robot, arm and module, the program
//! round-trips through serde, and compiling twice is byte-identical.

use ctool_compiler::model::Command;
use ctool_compiler::{compile_source, Program};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Spec {
    groups: Vec<Vec<(bool, i32, i32, u32)>>, // per step: modules (airlock?, x, y, process s)
    robots: Vec<(u32, u32)>,                 // (arms, speed mm/s)
    owner: Vec<usize>,                       // robot of each transfer k -> k + 1
    extra_moves: Vec<(usize, usize)>,        // (robot, group)
    deadlocks: Vec<(usize, usize, u32)>,     // (robot, group, step)
    reentrant: bool,
    full: bool,
}

fn spec() -> impl Strategy<Value = Spec> {
    let module = (any::<bool>(), 0..4000i32, 0..4000i32, 0..120u32);
    (
        prop::collection::vec(prop::collection::vec(module, 1..4), 1..5),
        prop::collection::vec((1..3u32, 100..2000u32), 1..4),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_flat_map(|(groups, robots, reentrant, full)| {
            let n_r = robots.len();
            let n_g = groups.len();
            let transfers = n_g + 1 + usize::from(reentrant && n_g >= 2) * 2;
            (
                Just(groups),
                Just(robots),
                prop::collection::vec(0..n_r, transfers),
                prop::collection::vec((0..n_r, 0..n_g), 0..3),
                prop::collection::vec((0..n_r, 0..n_g, 1..6u32), 0..3),
                Just(reentrant),
                Just(full),
            )
        })
        .prop_map(|(groups, robots, owner, extra_moves, deadlocks, reentrant, full)| Spec {
            groups,
            robots,
            owner,
            extra_moves,
            deadlocks,
            reentrant,
            full,
        })
}

/// Writes the spec as `.ctool` text. The recipe visits the groups in order
/// (and, when re-entrant, group 0 and 1 again) and each transfer is given to
/// its owner robot, so the tool is valid by construction.
fn render(s: &Spec) -> String {
    let mut o = String::from("tool random {\n    handling 1.5 s\n");
    o += if s.full { "    start full\n" } else { "    start empty\n" };
    o += "    loadport LP at (0, 0, 0)\n";
    for (g, mods) in s.groups.iter().enumerate() {
        for (i, (airlock, x, y, p)) in mods.iter().enumerate() {
            let kw = if *airlock { "airlock" } else { "module" };
            o += &format!("    {kw} G{g}.{i} at ({x}, {y}, 0) process {p} s\n");
        }
    }
    // Recipe as group indices (None = load port).
    let mut steps: Vec<Option<usize>> = vec![None];
    steps.extend((0..s.groups.len()).map(Some));
    if s.reentrant && s.groups.len() >= 2 {
        steps.push(Some(0));
        steps.push(Some(1));
    }
    steps.push(None);
    let name = |g: Option<usize>| g.map_or("LP".to_string(), |g| format!("G{g}.*"));
    let mut picks: Vec<Vec<String>> = vec![Vec::new(); s.robots.len()];
    let mut places: Vec<Vec<String>> = vec![Vec::new(); s.robots.len()];
    for k in 0..steps.len() - 1 {
        let r = s.owner[k % s.owner.len()];
        let (a, b) = (name(steps[k]), name(steps[k + 1]));
        if !picks[r].contains(&a) {
            picks[r].push(a);
        }
        if !places[r].contains(&b) {
            places[r].push(b);
        }
    }
    for (r, (arms, speed)) in s.robots.iter().enumerate() {
        o += &format!("    robot R{r} arms {arms} speed {speed} mm/s at (100, 100, 0) {{\n");
        if !picks[r].is_empty() {
            o += &format!("        pick from {}\n", picks[r].join(", "));
        }
        if !places[r].is_empty() {
            o += &format!("        place arm 1 into {}\n", places[r].join(", "));
            if *arms == 2 {
                o += &format!("        place arm 2 into {}\n", places[r].join(", "));
            }
        }
        let moves: Vec<String> = s.extra_moves.iter().filter(|m| m.0 == r).map(|m| format!("G{}.*", m.1)).collect();
        if !moves.is_empty() {
            o += &format!("        move to {}\n", moves.join(", "));
        }
        o += "    }\n";
    }
    o += &format!("    recipe {}\n", steps.iter().map(|g| name(*g)).collect::<Vec<_>>().join(" -> "));
    for (r, g, step) in &s.deadlocks {
        let step = (*step as usize).min(steps.len());
        o += &format!("    deadlock {{ holding R{r}.1  full G{g}.*  step {step} }}\n");
    }
    o += "}\n";
    o
}

/// `default` cases, or `PROPTEST_CASES` for a long run (docs/testing.md).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(200), ..ProptestConfig::default() })]

    #[test]
    fn random_valid_tools_compile(s in spec()) {
        let src = render(&s);
        let c = match compile_source(&src) {
            Ok(c) => c,
            Err(d) => panic!("{src}\n{d:#?}"),
        };
        let p = &c.program;
        for a in &p.actions {
            let r = &p.robots[a.robot.index()];
            prop_assert!(a.id >= r.first_action && a.id.0 < r.first_action.0 + r.action_count);
            match a.command {
                Command::NoOp => prop_assert!(a.target.is_none() && a.arm == 0),
                Command::Move => prop_assert!(a.target.is_some() && a.arm == 0),
                _ => prop_assert!(a.arm >= 1 && a.arm <= r.arms),
            }
            if let Some(t) = a.target {
                prop_assert!(t.index() < p.modules.len());
            }
        }
        prop_assert_eq!(p.masks.entry.len(), p.actions.len() + 1);
        prop_assert_eq!(p.observation.len as usize, p.modules.len() * 8 + p.robots.len() * 20 + 1);
        let json = p.to_json();
        let back = Program::from_json(&json).expect("round trip");
        prop_assert_eq!(&back, p);
        let again = compile_source(&src).unwrap().program.to_json();
        prop_assert_eq!(again, json);
        prop_assert!(c.ceiling.wafers_per_hour > 0.0);
    }

    /// Shuffled reach: tools may be invalid, but compiling never panics and
    /// every error carries a label and a help line.
    #[test]
    fn random_reach_never_panics(s in spec(), shuffle in prop::collection::vec(0..4usize, 1..6)) {
        let mut s = s;
        for (i, x) in shuffle.iter().enumerate() {
            if !s.owner.is_empty() {
                let n = s.owner.len();
                s.owner[i % n] = x % s.robots.len();
            }
        }
        s.groups.truncate(1 + shuffle[0] % 4);
        let src = render(&s).replace("place arm 1 into LP", "place arm 1 into G0.*");
        if let Err(d) = compile_source(&src) {
            for e in d.iter().filter(|e| e.is_error()) {
                prop_assert!(e.primary_span().is_some(), "{e:?}");
                prop_assert!(e.help.is_some(), "{e:?}");
            }
        }
    }
}
