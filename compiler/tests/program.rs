//! Golden values of the compiled programs of the shipped examples
//! (semantics.md §1.6, §2.1, §6.4, §7.1, §12).

use ctool_compiler::bytecode::Op;
use ctool_compiler::compile_source;
use ctool_compiler::model::Command;
use ctool_program::RobotId;

fn compile(example: &str) -> ctool_compiler::Compiled {
    let path = format!("{}/../examples/{example}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(path).unwrap();
    match compile_source(&src) {
        Ok(c) => c,
        Err(d) => panic!("{example}: {d:#?}"),
    }
}

fn close(a: f64, b: f64, eps: f64) -> bool {
    (a - b).abs() <= eps
}

#[test]
fn observation_layout_and_scales() {
    let a = compile("radial.ctool").program;
    assert_eq!(a.observation.len, 97);
    assert_eq!(a.observation.time_scale, 0.0154);
    assert_eq!(a.observation.waypoint_scale, 0.1667);
    assert_eq!(a.observation.position_scale, 0.0003);
    assert_eq!(a.observation.wafer_id_scale, 0.001);
    let b = compile("track.ctool").program;
    assert_eq!(b.observation.len, 589);
    assert_eq!(b.observation.time_scale, 0.01);
    assert_eq!(b.observation.waypoint_scale, 0.0909);
    assert_eq!(b.observation.position_scale, 0.0003);
    assert_eq!(b.observation.robot_offset, 408);
    assert_eq!(b.observation.field_name(408, &b), "robot[IDX].selected");
    assert_eq!(b.observation.field_name(9, &b), "unit[LDBuf.1].waypoint");
    assert_eq!(b.observation.field_name(588, &b), "time");
}

#[test]
fn progress_constants_match_semantics_7_1() {
    let a = compile("radial.ctool").program.progress;
    assert_eq!(a.d, [0.0, 1.55242, 1.16619, 1.80278, 2.0025, 1.55242]);
    assert_eq!(a.p, [0.0, 10.0, 45.0, 65.0, 10.0, 0.0]);
    assert!(close(a.done_value, 138.07631, 1e-9), "{}", a.done_value);
    let b = compile("track.ctool").program.progress;
    let d = [0.0, 1.08797, 1.08797, 0.71429, 0.71429, 0.71429, 1.53862, 2.57539, 1.42857, 1.2289, 1.01015];
    assert_eq!(b.d, d);
    assert!(close(b.done_value, 402.10044, 1e-9), "{}", b.done_value);
    // AP_{k-1} + AM_k at placement for Env B step 7 (UnitE): 245.85743.
    assert!(close(b.ap[6] + b.am[6], 245.85743, 1e-9));
}

#[test]
fn ceilings_match_semantics_12() {
    let a = compile("radial.ctool");
    assert!(close(a.ceiling.wafers_per_hour, 2.0 * 3600.0 / 68.0, 1e-9));
    assert_eq!(a.ceiling.bottleneck, ["Chamber2.*"]);
    let entry = &a.ceiling.groups[0];
    assert_eq!(entry.written, "Airlock_Entry");
    assert!(close(entry.capacity, 3600.0 / 23.0, 1e-9));
    let b = compile("track.ctool");
    assert!(close(b.ceiling.wafers_per_hour, 6.0 * 3600.0 / 63.0, 1e-9));
    assert_eq!(b.ceiling.bottleneck, ["UnitA.*", "UnitB.*", "UnitC.*", "UnitD.*"]);
    let e = b.ceiling.groups.iter().find(|g| g.written == "UnitE.*").unwrap();
    assert!(close(e.capacity, 10.0 * 3600.0 / 103.0, 1e-9));
    // No robot binds in either tool.
    for c in [&a.ceiling, &b.ceiling] {
        for r in &c.robots {
            assert!(r.capacity.is_none_or(|x| x > c.wafers_per_hour), "{r:?}");
        }
    }
}

#[test]
fn action_ranges_match_semantics_1_6() {
    let a = compile("radial.ctool").program;
    let ranges: Vec<(u32, u32)> = a.robots.iter().map(|r| (r.first_action.0, r.action_count)).collect();
    assert_eq!(ranges, [(0, 8), (8, 27)]);
    let b = compile("track.ctool").program;
    let starts: Vec<u32> = b.robots.iter().map(|r| r.first_action.0).collect();
    assert_eq!(starts, [0, 30, 61, 86, 111, 144, 177, 210, 259]);
    assert_eq!(b.actions.len(), 302);
    for (i, act) in b.actions.iter().enumerate() {
        assert_eq!(act.id.index(), i);
    }
}

#[test]
fn compiling_twice_is_byte_identical_and_hash_verifies() {
    for ex in ["radial.ctool", "track.ctool", "track-paper.ctool"] {
        let one = compile(ex).program.to_json();
        let two = compile(ex).program.to_json();
        assert_eq!(one, two);
        let back = ctool_compiler::Program::from_json(&one).unwrap();
        assert_eq!(back.to_json(), one);
    }
    let a = compile("track.ctool").program;
    let b = compile("track-paper.ctool").program;
    assert_ne!(a.hash, b.hash, "UnitG's process time is part of the program");
    let tampered = a.to_json().replacen("\"handling\": 1.5", "\"handling\": 2.5", 1);
    assert!(ctool_compiler::Program::from_json(&tampered).is_err());
}

#[test]
fn mask_programs_fold_constants() {
    let b = compile("track.ctool").program;
    // MLR only carries LDBuf wafers (step 2) into UnitA (step 3): its place
    // needs no waypoint test; the MTR places do (their arms hold A, B or C wafers).
    let mlr_place = b.actions.iter().find(|a| a.robot == RobotId(1) && a.command == Command::Place).unwrap();
    let prog = b.masks.program(mlr_place.id.index());
    assert!(!prog.iter().any(|i| matches!(i.op, Op::NextStepIn { .. })));
    let mtr_place = b.actions.iter().find(|a| a.robot == RobotId(4) && a.command == Command::Place).unwrap();
    assert!(b.masks.program(mtr_place.id.index()).iter().any(|i| matches!(i.op, Op::NextStepIn { .. })));
    // A no-op program is empty (always valid for the current robot).
    assert!(b.masks.program(0).is_empty());
    // IDX pick from the load port checks pattern B-IDX with the other arm.
    let idx_pick_lp_arm1 = &b.actions[1];
    let prog = b.masks.program(1);
    assert_eq!(idx_pick_lp_arm1.command, Command::Pick);
    let g: Vec<_> = prog
        .iter()
        .filter_map(|i| match i.op {
            Op::NotDeadlock { guard } => Some(&b.masks.guards[guard as usize]),
            _ => None,
        })
        .collect();
    assert_eq!(g.len(), 1);
    assert_eq!(g[0].holding, [(RobotId(0), 2)]);
    assert_eq!(g[0].full.len(), 4);
    assert_eq!(g[0].steps, None, "a load-port wafer is always at step 1");
    // The load port is never busy: no module_idle on it.
    assert!(!prog.iter().any(|i| matches!(i.op, Op::ModuleIdle { .. })));
    // UDBuf picks: the pattern's step 1 can never match a step-10 wafer.
    let udbuf_pick = b.masks.program(2);
    assert!(!udbuf_pick.iter().any(|i| matches!(i.op, Op::NotDeadlock { .. })));
}

#[test]
fn imported_reference_configs_compile_to_the_examples_tables() {
    for (json, example) in [("radial.json", "radial.ctool"), ("track.json", "track.ctool")] {
        let path = format!("{}/../tests/data/reference/{json}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        let imported = ctool_compiler::import::import_json(&text, json.trim_end_matches(".json")).unwrap();
        let a = compile_source(&imported.text).unwrap().program;
        let b = compile(example).program;
        let strip = |p: &ctool_compiler::Program| {
            p.actions.iter().map(|x| (x.robot, x.command, x.arm, x.target)).collect::<Vec<_>>()
        };
        assert_eq!(strip(&a), strip(&b), "{json}");
        assert_eq!(a.observation, b.observation, "{json}");
        assert_eq!(a.progress, b.progress, "{json}");
        let ops = |p: &ctool_compiler::Program| p.masks.code.iter().map(|i| i.op.clone()).collect::<Vec<_>>();
        if example == "radial.ctool" {
            // examples/radial.ctool adds a deadlock pattern to the
            // reference's three (docs/analysis.md): its deadlock list and
            // the deadlock guards of the ATM's pick from the load port
            // differ; every other instruction is the same.
            assert_eq!(b.deadlocks.len(), a.deadlocks.len() + 1);
            let rules = |p: &ctool_compiler::Program| {
                p.deadlocks
                    .iter()
                    .map(|d| (d.holding.clone(), d.full.clone(), d.steps.clone(), d.robots.clone()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(rules(&b)[..a.deadlocks.len()], rules(&a)[..]);
            let rest = |p: &ctool_compiler::Program| {
                ops(p).into_iter().filter(|o| !matches!(o, Op::NotDeadlock { .. })).collect::<Vec<_>>()
            };
            assert_eq!(rest(&a), rest(&b));
        } else {
            assert_eq!(ops(&a), ops(&b), "{json}");
        }
    }
}
