//! Lowering (`compiler/src/lower.rs`): the programs of the shipped examples
//! equal the stored `examples/programs/*.program.json` (reviewed when they
//! change; `tests/emit.rs` snapshots their disassembly), and the parts the
//! examples do not exercise — the pair rule, observation padding, a deadlock
//! pattern that leaves nothing to test, guards that are folded away — are
//! checked instruction by instruction on small tools.

use ctool_program::bytecode::{Op, Reason};
use ctool_program::{Command, Program};

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn compile(src: &str) -> Program {
    ctool_compiler::compile_source(src).unwrap_or_else(|d| panic!("{d:#?}")).program
}

fn ops(p: &Program, a: usize) -> Vec<Op> {
    let (lo, hi) = (p.masks.entry[a] as usize, p.masks.entry[a + 1] as usize);
    p.masks.code[lo..hi].iter().map(|i| i.op.clone()).collect()
}

/// The action of `robot` doing `command` with `arm` on `target`.
fn action(p: &Program, robot: &str, command: Command, arm: u32, target: Option<&str>) -> usize {
    p.actions
        .iter()
        .position(|a| {
            p.robot(a.robot).name == robot
                && a.command == command
                && a.arm == arm
                && a.target.map(|m| p.module(m).name.as_str()) == target
        })
        .unwrap_or_else(|| panic!("no {robot} {command:?} arm {arm} {target:?}"))
}

#[test]
fn lowered_examples_equal_the_stored_programs() {
    for name in ["radial", "track", "track-paper"] {
        let src = std::fs::read_to_string(root(&format!("examples/{name}.ctool"))).unwrap();
        let stored = std::fs::read_to_string(root(&format!("examples/programs/{name}.program.json"))).unwrap();
        let p = compile(&src);
        assert!(p.to_json() + "\n" == stored, "{name}: the lowered program differs from the stored one");
        assert_eq!(p.hash, p.content_hash());
        assert_eq!(p.masks.entry.len(), p.actions.len() + 1);
    }
}

#[test]
fn pair_rule_and_padding() {
    let p = compile(&std::fs::read_to_string(root("tests/fixtures/pass/all-settings.ctool")).unwrap());
    for (a, act) in p.actions.iter().enumerate() {
        let code = ops(&p, a);
        if act.command == Command::NoOp {
            assert!(code.is_empty());
            continue;
        }
        let want = match act.command {
            Command::Move => 0,
            Command::Pick => 1,
            _ => 2,
        };
        assert_eq!(code[0], Op::RobotIdle { robot: act.robot });
        assert_eq!(code[1], Op::PairRule { robot: act.robot, command: want }, "action {a}");
    }
    let o = &p.observation;
    assert_eq!((o.unit_rows, o.robot_rows), (60, 10));
    assert_eq!((o.robot_offset, o.time_offset, o.len), (480, 680, 681));
    // Padding 0 is no padding (padding below the declared count is refused
    // before lowering).
    let small = std::fs::read_to_string(root("tests/fixtures/pass/all-settings.ctool"))
        .unwrap()
        .replace("padding { units 60 robots 10 }", "padding { units 0 robots 0 }");
    let o = compile(&small).observation;
    assert_eq!((o.unit_rows, o.robot_rows, o.len), (3, 1, 3 * 8 + 20 + 1));
}

const TOOL: &str = r#"
tool lower {
    handling 1 s
    variation none
    loadport LP at (0, 0, 0)
    module PM.1 at (1000, 0, 0) process 5 s
    module PM.2 at (1000, 1000, 0) process 8 s
    robot A arms 2 speed 1000 mm/s at (500, 0, 0) {
        pick arm 1, 2 from LP, PM.*
        place arm 1, 2 into LP, PM.*
        move to LP, PM.*
    }
    recipe LP -> PM.* -> LP
    deadlock { holding A.1  full PM.*  step 1 }
}
"#;

#[test]
fn guards_of_each_command() {
    let p = compile(TOOL);
    let m = |n: &str| p.modules.iter().position(|x| x.name == n).map(ctool_program::ModuleId::from_index).unwrap();
    let r = p.actions[0].robot;
    // The no-op has no guard; a move only the robot's idleness.
    let noop = p.actions.iter().position(|a| a.command == Command::NoOp).unwrap();
    assert!(ops(&p, noop).is_empty());
    assert_eq!(ops(&p, action(&p, "A", Command::Move, 0, Some("PM.1"))), vec![Op::RobotIdle { robot: r }]);
    // A pick from the load port: never busy, never reserved; arm 2 may
    // not take a new wafer while arm 1 holds one and both modules are full.
    let code = ops(&p, action(&p, "A", Command::Pick, 2, Some("LP")));
    assert_eq!(
        &code[..3],
        &[Op::RobotIdle { robot: r }, Op::ArmEmpty { robot: r, arm: 2 }, Op::ReadyToPick { module: m("LP") }]
    );
    assert!(matches!(code[3], Op::NotDeadlock { .. }), "{code:?}");
    let Op::NotDeadlock { guard } = code[3] else { unreachable!() };
    let g = &p.masks.guards[guard as usize];
    assert_eq!(g.full, vec![m("PM.1"), m("PM.2")]);
    assert_eq!(g.holding, vec![(r, 1)]);
    assert_eq!(g.full_bits, vec![(1 << m("PM.1").0) | (1 << m("PM.2").0)]);
    assert_eq!(g.module, m("LP"));
    assert_eq!(g.steps, None, "the load port hands out step-1 wafers only: the step test is folded away");
    // Arm 1 itself: the pattern's holding of arm 1 cannot hold while arm 1
    // picks, so only `full` is left.
    let code = ops(&p, action(&p, "A", Command::Pick, 1, Some("LP")));
    let Op::NotDeadlock { guard } = code[3] else { panic!("{code:?}") };
    assert!(p.masks.guards[guard as usize].holding.is_empty());
    // A pick from a module: idle, no reservation test (one robot), no
    // deadlock guard (a wafer in PM.* is at step 2, the pattern's is 1).
    let code = ops(&p, action(&p, "A", Command::Pick, 1, Some("PM.1")));
    assert_eq!(
        code,
        vec![
            Op::RobotIdle { robot: r },
            Op::ModuleIdle { module: m("PM.1") },
            Op::ArmEmpty { robot: r, arm: 1 },
            Op::ReadyToPick { module: m("PM.1") },
        ]
    );
    // A place: holding, ready; the next-step test only where a held wafer
    // could be at a step the target does not take (the load port takes
    // step 3 only, an arm may hold step-1 wafers).
    let code = ops(&p, action(&p, "A", Command::Place, 1, Some("PM.2")));
    assert_eq!(
        code,
        vec![
            Op::RobotIdle { robot: r },
            Op::ModuleIdle { module: m("PM.2") },
            Op::ArmHolding { robot: r, arm: 1 },
            Op::ReadyToPlace { module: m("PM.2") },
            Op::NextStepIn { robot: r, arm: 1, steps: p.module(m("PM.2")).step_bits },
        ]
    );
    let code = ops(&p, action(&p, "A", Command::Place, 2, Some("LP")));
    assert_eq!(code.last(), Some(&Op::NextStepIn { robot: r, arm: 2, steps: p.module(m("LP")).step_bits }), "{code:?}");
    assert_eq!(p.module(m("LP")).step_bits, 0b1010, "the load port is steps 1 and 3");
    assert!(!code.contains(&Op::ModuleIdle { module: m("LP") }));
    assert_eq!(Op::Reject { reason: Reason::Deadlock }.reason(), Reason::Deadlock);
}

/// Two robots at one module: both test its reservation; a pattern that
/// leaves nothing to test rejects the pick outright.
#[test]
fn reservations_and_rejects() {
    let src = TOOL
        .replace(
            "    recipe",
            "    robot B arms 1 speed 500 mm/s at (0, 500, 0) {\n        pick arm 1 from PM.2\n        place arm 1 into LP\n    }\n    recipe",
        )
        .replace("deadlock { holding A.1  full PM.*  step 1 }", "deadlock { holding B.1  full PM.2  step 2 }");
    let p = compile(&src);
    let m = |n: &str| p.modules.iter().position(|x| x.name == n).map(ctool_program::ModuleId::from_index).unwrap();
    let a = ops(&p, action(&p, "A", Command::Place, 1, Some("PM.2")));
    assert!(a.contains(&Op::Unreserved { module: m("PM.2") }), "{a:?}");
    let a = ops(&p, action(&p, "A", Command::Place, 1, Some("PM.1")));
    assert!(!a.contains(&Op::Unreserved { module: m("PM.1") }), "{a:?}");
    let b = ops(&p, action(&p, "B", Command::Pick, 1, Some("PM.2")));
    assert!(b.contains(&Op::Unreserved { module: m("PM.2") }), "{b:?}");
    assert_eq!(b.last(), Some(&Op::Reject { reason: Reason::Deadlock }), "{b:?}");
}

/// The progress constants' travel times (semantics §7): d_k is the 3-D
/// distance between the first modules of steps k - 1 and k over the speed
/// of the *first* robot with both a pick on the one and a place on the
/// other. The decoys come first and each has only half of what it takes
/// (a pick on the source or a place on the target, or other commands on
/// them), with speeds of their own, so that choosing any of them shows.
#[test]
fn progress_travel_times_pick_the_first_robot_that_does_the_transfer() {
    let p = compile(
        r#"
tool speeds {
    handling 1 s
    variation none
    loadport LP at (0, 0, 0)
    module A at (300, 400, 1200) process 10 s
    module B at (300, 400, 500) process 20 s
    robot D1 arms 1 speed 250 mm/s at (0, 0, 0) {
        pick from A
        place into LP
        move to LP, A
    }
    robot D2 arms 1 speed 500 mm/s at (0, 0, 0) {
        pick from B
        place into A, B
        move to A, B
    }
    robot D3 arms 1 speed 125 mm/s at (0, 0, 0) {
        pick from LP, A
        place into LP
        move to LP, A
    }
    robot G arms 1 speed 2000 mm/s at (0, 0, 0) {
        pick from LP, A, B
        place into LP, A, B
        move to LP, A, B
    }
    recipe LP -> A -> B -> LP
}
"#,
    );
    // LP -> A: 1300 mm (300, 400, 1200); A -> B: 700 mm (z only); B -> LP:
    // sqrt(300² + 400² + 500²) = 707.10678 mm; all at G's 2000 mm/s.
    let d = &p.progress.d;
    assert_eq!(d.len(), 4, "{d:?}");
    assert_eq!(d[0], 0.0);
    assert_eq!(d[1], 0.65, "LP -> A: {d:?}");
    assert_eq!(d[2], 0.35, "A -> B: {d:?}");
    assert_eq!(d[3], 0.35355, "B -> LP: {d:?}");
    assert_eq!(p.progress.p, vec![0.0, 10.0, 20.0, 0.0]);
    assert_eq!(p.progress.am, vec![0.0, 0.65, 1.0, 1.35355]);
    assert!((p.progress.done_value - (30.0 + 1.35355)).abs() < 1e-9, "{}", p.progress.done_value);
}

/// A tool whose process modules take no time normalises its time features
/// by 1 (the reference would divide by zero), and one whose modules all sit
/// at the origin its positions by 1.
#[test]
fn zero_process_times_and_positions_scale_by_one() {
    let p = compile(
        r#"
tool zero {
    handling 1 s
    variation none
    loadport LP at (0, 0, 0)
    module PM at (0, 0, 0) process 0 s
    robot R arms 1 speed 1000 mm/s at (0, 0, 0) {
        pick from LP, PM
        place into LP, PM
    }
    recipe LP -> PM -> LP
}
"#,
    );
    assert_eq!(p.observation.time_scale, 1.0);
    assert_eq!(p.observation.position_scale, 1.0);
    let q = compile(&TOOL.replace("process 5 s", "process 0.5 s").replace("process 8 s", "process 0.25 s"));
    assert_eq!(q.observation.time_scale, 2.0);
    assert_eq!(q.observation.position_scale, 0.001);
}

/// A step listed twice in a deadlock pattern is the same step set: the
/// guards of the re-entrant program (whose step-2 pattern keeps a step
/// test) are unchanged by `step 2, 2`.
#[test]
fn a_repeated_pattern_step_is_the_same_step_set() {
    let src = std::fs::read_to_string(root("runtime/tests/data/reentrant-steps.ctool")).unwrap();
    let (p, q) = (compile(&src), compile(&src.replace("        step 2\n", "        step 2, 2\n")));
    assert!(p.masks.guards.iter().any(|g| g.steps.is_some()), "a guard keeps its step set");
    assert_eq!(p.masks.guards, q.masks.guards);
    for a in 0..p.actions.len() {
        assert_eq!(ops(&p, a), ops(&q, a), "action {a}");
    }
}
