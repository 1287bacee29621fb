//! `ctoolc import`: the reference JSON files import to tools equal to the
//! hand-written examples, the output is in canonical format, and errors point
//! at the offending JSON values.

#![allow(clippy::type_complexity)]

use ctool_compiler::import::{import_json, import_json_file, tool_name, translate_json_file, Imported};
use ctool_compiler::model::{ModuleKind, Tool};
use ctool_compiler::Diagnostics;

const RADIAL_JSON: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/reference/radial.json"));
const TRACK_JSON: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/reference/track.json"));
const RADIAL_CTOOL: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/radial.ctool"));
const TRACK_CTOOL: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/track.ctool"));

fn check(src: &str) -> Tool {
    match ctool_compiler::check_source(src) {
        Ok(c) => c.tool,
        Err(e) => panic!("does not check: {e:#?}\n{src}"),
    }
}

fn import(src: &str, stem: &str) -> Imported {
    match import_json(src, stem) {
        Ok(i) => i,
        Err(e) => panic!("import failed: {e:#?}"),
    }
}

fn import_err(src: &str) -> Diagnostics {
    match import_json(src, "t") {
        Ok(i) => panic!("import succeeded:\n{}", i.text),
        Err(e) => e,
    }
}

/// The first error, its code, and the JSON text under its primary span.
fn first_error(src: &str) -> (String, String, ctool_compiler::Diagnostic) {
    let ds = import_err(src);
    let d = ds.iter().find(|d| d.is_error()).expect("an error").clone();
    let span = d.primary_span().expect("a primary span");
    (d.code.clone(), src[span.start..span.end].to_string(), d)
}

/// `(name, kind with buffer = module, position, process time, wafers)`
fn modules(t: &Tool) -> Vec<(String, ModuleKind, [f64; 3], f64, Option<u32>)> {
    t.modules
        .iter()
        .map(|m| {
            let kind = if m.kind == ModuleKind::Buffer { ModuleKind::Process } else { m.kind };
            (m.name.clone(), kind, m.position, m.process_time, m.wafers)
        })
        .collect()
}

fn robots(t: &Tool) -> Vec<(String, u32, f64, [f64; 3], std::ops::Range<usize>)> {
    t.robots.iter().map(|r| (r.name.clone(), r.arms, r.speed, r.position, r.actions.clone())).collect()
}

fn actions(t: &Tool) -> Vec<String> {
    t.actions
        .iter()
        .map(|a| {
            let target = a.target.map_or("", |m| t.modules[m].name.as_str());
            format!("{}:{}:{}:{target}", t.robots[a.robot].name, a.command.reference_name(), a.arm)
        })
        .collect()
}

fn recipe(t: &Tool) -> Vec<Vec<usize>> {
    t.recipe.iter().map(|s| s.modules.clone()).collect()
}

fn deadlocks(t: &Tool) -> Vec<(Vec<(usize, u32)>, Vec<usize>, Vec<u32>, Vec<usize>)> {
    t.deadlocks
        .iter()
        .map(|d| {
            (
                d.holding.iter().map(|h| (h.robot, h.arm)).collect(),
                d.full.iter().map(|f| f.module).collect(),
                d.steps.clone(),
                d.robots.clone(),
            )
        })
        .collect()
}

fn assert_same_tool(ours: &Tool, theirs: &Tool) {
    assert_eq!(modules(ours), modules(theirs), "modules");
    assert_eq!(robots(ours), robots(theirs), "robots");
    assert_eq!(actions(ours), actions(theirs), "actions");
    assert_eq!(recipe(ours), recipe(theirs), "recipe");
    assert_eq!(deadlocks(ours), deadlocks(theirs), "deadlocks");
    assert_eq!(ours.handling, theirs.handling);
    assert_eq!(ours.variation, theirs.variation);
    assert_eq!(ours.start, theirs.start);
    assert_eq!(ours.wafers, theirs.wafers);
    assert_eq!(ours.reward, theirs.reward);
    assert_eq!(ours.run, theirs.run);
    assert_eq!(ours.options, theirs.options);
    assert_eq!(ours.padding.units.unwrap_or(0), theirs.padding.units.unwrap_or(0));
    assert_eq!(ours.padding.robots.unwrap_or(0), theirs.padding.robots.unwrap_or(0));
}

/// The example without its comments and deadlock labels, re-formatted.
fn example_without_comments(src: &str) -> String {
    let mut out = String::new();
    for line in src.lines() {
        let t = line.trim_start();
        if t.starts_with("//") {
            continue;
        }
        let line = match (t.starts_with("deadlock \""), line.find('"'), line.rfind('"')) {
            (true, Some(a), Some(b)) => format!("{}{}", &line[..a], line[b + 1..].trim_start()),
            _ => line.to_string(),
        };
        out.push_str(&line);
        out.push('\n');
    }
    let file = ctool_grammar::parse(&out).unwrap();
    ctool_grammar::format(&file, &out)
}

/// examples/radial.ctool without the deadlock pattern that ctool adds to
/// the reference's three (the reference's are not enough; see the comment
/// in the example and docs/analysis.md): the rest is the reference config.
fn radial_reference_part() -> String {
    let start = RADIAL_CTOOL.find("\n    // Added by ctool").expect("the added pattern's comment");
    let end = start + RADIAL_CTOOL[start..].find("\n    }\n").expect("the added pattern") + "\n    }".len();
    format!("{}{}", &RADIAL_CTOOL[..start], &RADIAL_CTOOL[end..])
}

#[test]
fn radial_imports_to_the_example() {
    let imported = import(RADIAL_JSON, "radial");
    assert!(imported.warnings.is_empty(), "{:#?}", imported.warnings);
    // The example carries one deadlock pattern more than the reference.
    let example = radial_reference_part();
    assert_eq!(check(RADIAL_CTOOL).deadlocks.len(), check(&example).deadlocks.len() + 1);
    assert_same_tool(&check(&imported.text), &check(&example));
    assert!(imported.text.starts_with("// Imported from radial.json by ctoolc import.\ntool radial {\n"));
    let body = imported.text.split_once('\n').unwrap().1;
    assert_eq!(body, example_without_comments(&example));
}

#[test]
fn track_imports_to_the_example() {
    let imported = import(TRACK_JSON, "track");
    assert!(imported.warnings.is_empty(), "{:#?}", imported.warnings);
    let ours = check(&imported.text);
    assert_same_tool(&ours, &check(TRACK_CTOOL));
    assert_eq!(ours.actions.len(), 302);
    let body = imported.text.split_once('\n').unwrap().1;
    assert_eq!(body, example_without_comments(TRACK_CTOOL));
}

#[test]
fn output_is_formatted() {
    for (json, stem) in [(RADIAL_JSON, "radial"), (TRACK_JSON, "track")] {
        let text = import(json, stem).text;
        let file = ctool_grammar::parse(&text).unwrap();
        assert_eq!(ctool_grammar::format(&file, &text), text, "{stem}");
    }
}

#[test]
fn an_import_runs_the_front_end_and_the_analysis_once() {
    let before = ctool_compiler::pipeline::runs();
    let i = import(TRACK_JSON, "track");
    let after = ctool_compiler::pipeline::runs();
    assert_eq!((after.0 - before.0, after.1 - before.1), (1, 1));
    assert!(i.check_errors.is_empty());
}

#[test]
fn a_translation_with_synthesised_masks_says_deadlock_auto() {
    let t = translate_json_file(RADIAL_JSON, "radial.json", ctool_compiler::Masks::Auto).unwrap();
    assert!(t.text.contains("    deadlock auto\n"), "{}", t.text);
    assert!(!t.text.contains("deadlock {"));
    // The same text as `--masks auto` makes of the imported spec.
    let spec = import(RADIAL_JSON, "radial").text;
    let auto = ctool_compiler::with_masks(&spec, ctool_compiler::Masks::Auto).unwrap();
    let a = ctool_compiler::compile_source(&auto).unwrap();
    let b = ctool_compiler::compile_source(&t.text).unwrap();
    assert_eq!(a.program.hash, b.program.hash);
}

#[test]
fn diagnostics_of_the_formatted_text_land_on_the_json() {
    // A label on the formatted text (the recipe is broken over lines there)
    // lands on the JSON value it came from.
    let t = translate_json_file(TRACK_JSON, "track.json", ctool_compiler::Masks::Spec).unwrap();
    let at = t.text.find("-> UnitC.*").unwrap() + 3;
    let d = ctool_compiler::Diagnostic::warning("ctool::test", "here")
        .with_primary(ctool_grammar::ast::Span::new(at, at + "UnitC.*".len()), "this");
    let d = t.remap(d);
    let s = d.primary_span().unwrap();
    assert_eq!(&TRACK_JSON[s.start..s.end], "\"UnitC.*\"");
}

#[test]
fn tool_names_are_sanitised() {
    assert_eq!(tool_name("radial"), "radial");
    assert_eq!(tool_name("simulator-v2.final"), "simulator_v2_final");
    assert_eq!(tool_name("2tools"), "_2tools");
    assert_eq!(tool_name("module"), "module_");
    assert_eq!(tool_name(""), "imported");
    let i = import_json_file(RADIAL_JSON, "configs/radial_type/simulator.json").unwrap();
    assert!(i.text.starts_with("// Imported from simulator.json by ctoolc import.\ntool simulator {\n"));
}

// ------------------------------------------------------------------ errors

#[test]
fn invalid_json_points_at_the_error() {
    // Trailing comma.
    let src = RADIAL_JSON.replace("\"pick_and_place_time\": 1.5,", "\"pick_and_place_time\": 1.5,}, \"x\": {");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::bad-json");
    assert_eq!(text, ",");
    // Missing comma between members.
    let src = RADIAL_JSON.replace("\"unit_max_padding\": 0,", "\"unit_max_padding\": 0");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::bad-json");
    assert_eq!(text, "\"transport_max_padding\"");
    let line = src[..d.primary_span().unwrap().start].lines().count();
    assert_eq!(line, 5);
    // A Python literal.
    let src = RADIAL_JSON.replace("\"init_full_wafer\": 0", "\"init_full_wafer\": False");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::bad-json");
    assert_eq!(text, "False");
    assert!(d.help.unwrap().contains("`false`"));
    // Unclosed object.
    let src = &RADIAL_JSON[..RADIAL_JSON.rfind('}').unwrap()];
    let (code, text, _) = first_error(src);
    assert_eq!(code, "ctool::import::bad-json");
    assert_eq!(text, "{");
    // Bad number.
    let src = RADIAL_JSON.replace("\"wafer_count\": 1000", "\"wafer_count\": 01000");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::bad-json");
    assert_eq!(text, "01000");
}

#[test]
fn unknown_arg_key_suggests_the_right_one() {
    let src = RADIAL_JSON.replace("\"pick_and_place_time\"", "\"pick_and_place_tiem\"");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-key");
    assert_eq!(text, "\"pick_and_place_tiem\"");
    assert!(d.help.unwrap().contains("did you mean `pick_and_place_time`?"));

    let src = RADIAL_JSON.replace("\"deadlock\":", "\"deadlocks\":");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-key");
    assert_eq!(text, "\"deadlocks\"");
    assert!(d.help.unwrap().contains("did you mean `deadlock`?"));
}

#[test]
fn unknown_unit_type() {
    let src = RADIAL_JSON.replace("[\"airlock\", [1500, 600, 0], 10.0]", "[\"airlok\", [1500, 600, 0], 10.0]");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-unit-type");
    assert_eq!(text, "\"airlok\"");
    assert!(d.help.unwrap().contains("did you mean `airlock`?"));

    let src = RADIAL_JSON.replace("[\"unit\", [2500, 0, 0], 65.0]", "[\"buffer\", [2500, 0, 0], 65.0]");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-unit-type");
    assert_eq!(text, "\"buffer\"");
    assert!(d.help.unwrap().contains("[\"unit\", [x, y, z], 0]"));
}

#[test]
fn wrong_arity() {
    let src = RADIAL_JSON.replace("[\"unit\", [3500, 1500, 0], 45.0]", "[\"unit\", [3500, 1500, 0]]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::arity");
    assert_eq!(text, "[\"unit\", [3500, 1500, 0]]");

    let src = RADIAL_JSON.replace("[\"unit\", [3500, 1500, 0], 45.0]", "[\"unit\", [3500, 1500], 45.0]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::arity");
    assert_eq!(text, "[3500, 1500]");

    let src = RADIAL_JSON.replace("[\"place\", 1, [\"LoadPort\", \"Airlock_Entry\"]]", "[\"place\", 1]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::arity");
    assert_eq!(text, "[\"place\", 1]");

    let src = RADIAL_JSON.replace("\"ATM\": [1, 1000, [ 1000, 1000, 0 ]]", "\"ATM\": {\"arms\": 1}");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::wrong-type");
    assert_eq!(text, "{\"arms\": 1}");
}

#[test]
fn action_robot_order_must_follow_the_robot_list() {
    let atm = "\"ATM\": [1, 1000, [ 1000, 1000, 0 ]]";
    let vtm = "\"VTM\": [2, 1000, [ 2000, 1000, 0 ]]";
    let src = RADIAL_JSON.replace(atm, "@@").replace(vtm, atm).replace("@@", vtm);
    assert_ne!(src, RADIAL_JSON);
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::robot-order");
    assert_eq!(text, "\"VTM\"");
    let primary = d.primary_span().unwrap();
    assert!(primary.start > src.find("\"action_list\"").unwrap());
    assert!(d.message.contains("`VTM` after `ATM`"), "{}", d.message);
    let secondary = d.labels.iter().find(|l| !l.primary).unwrap().span;
    assert!(secondary.start < src.find("\"action_list\"").unwrap());
}

#[test]
fn unknown_reward_term_and_command() {
    let src = RADIAL_JSON.replace("\"penalty_idle_move\"", "\"penalty_idle_moves\"");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-reward");
    assert_eq!(text, "\"penalty_idle_moves\"");
    assert!(d.help.unwrap().contains("did you mean `penalty_idle_move`?"));

    let src = RADIAL_JSON.replacen("[\"move\", 0, [\"LoadPort\"", "[\"mvoe\", 0, [\"LoadPort\"", 1);
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-command");
    assert_eq!(text, "\"mvoe\"");
    assert!(d.help.unwrap().contains("did you mean `move`?"));
}

#[test]
fn waypoint_keys_must_be_contiguous() {
    let src = RADIAL_JSON.replace("\"4\": [\"Chamber2.*\"]", "\"7\": [\"Chamber2.*\"]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::step-gap");
    assert_eq!(text, "\"5\"");
}

#[test]
fn errors_of_the_generated_text_point_into_the_json() {
    // A target that names no unit.
    let src = RADIAL_JSON
        .replace("[\"pick\", 1, [\"LoadPort\", \"Airlock_Exit\"]]", "[\"pick\", 1, [\"LoadPort\", \"Airlock_Exi\"]]");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::resolve::unknown-module");
    assert_eq!(text, "\"Airlock_Exi\"");
    assert!(d.message.starts_with("the JSON describes an invalid tool"), "{}", d.message);
    assert!(d.help.unwrap().contains("did you mean `Airlock_Exit`?"));
    // An arm the robot does not have.
    let src = RADIAL_JSON.replace(
        "[\"place\", 1, [\"LoadPort\", \"Airlock_Entry\"]]",
        "[\"place\", 2, [\"LoadPort\", \"Airlock_Entry\"]]",
    );
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::resolve::no-such-arm");
    assert_eq!(text, "2");
    // A deadlock step beyond the recipe.
    let src = RADIAL_JSON.replace("\"waypoint\": [3]", "\"waypoint\": [9]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::resolve::no-such-step");
    assert_eq!(text, "9");
    // A wildcard that matches nothing.
    let src = RADIAL_JSON.replace("\"3\": [\"Chamber1.*\"]", "\"3\": [\"Chamber3.*\"]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::resolve::empty-pattern");
    assert_eq!(text, "\"Chamber3.*\"");
}

#[test]
fn names_that_are_not_ctool_names() {
    let src = RADIAL_JSON.replace("\"Chamber2.2\": [", "\"Chamber 2.2\": [");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::bad-name");
    assert_eq!(text, "\"Chamber 2.2\"");
}

// ----------------------------------------------------- translation details

const TINY: &str = r##"{
  "args": {"pick_and_place_time": 2, "unit_max_padding": 0, "transport_max_padding": 0,
           "episode_done_time_sec": 500.0, "random_init_state_count": 0, "enable_pair_action": 0,
           "init_full_wafer": 0, "wafer_count": 25, "episode_log_periodic_count": 0,
           "timestep_interval_sec": 0.5, "use_sequential_action_selection": 1,
           "reward_functions": {"reward_when_each_wafer_done": 1, "reward_wafer_progressing": 0.01}},
  "unit_list": {"#attribute": ["type", "position", "process_time"],
                "LP": ["loadport", [0, 0, 0], 0], "BUF": ["unit", [500, 0, 0], 0.0],
                "PM.1": ["unit", [1000, 0, 0], 30.5], "PM.2": ["unit", [1000, 500, 0], 30.5]},
  "transport_robot_list": {"R": [2, 1000, [500, 500, 0]]},
  "waypoint_list": {"1": ["LP"], "2": ["BUF"], "3": ["PM.1", "PM.2"], "4": ["LP"]},
  "action_list": {"R": [["no_op", 0, [""]],
                        ["pick", 1, ["LP", "BUF", "PM*"]], ["pick", 2, ["LP", "BUF", "PM*"]],
                        ["place", 2, ["LP", "BUF", "PM*"]], ["place", 1, ["LP", "BUF"]],
                        ["move", 0, ["PM*"]], ["move", 0, ["LP"]]]},
  "deadlock": [{"transport": ["R.1", "R.2"], "unit": ["PM*"], "waypoint": [2, 3]}]
}"##;

#[test]
fn a_small_tool_in_detail() {
    let i = import(TINY, "tiny");
    assert!(i.warnings.is_empty(), "{:#?}", i.warnings);
    let expected = "\
// Imported from tiny.json by ctoolc import.
tool tiny {
    handling 2 s
    variation 10 %
    start empty

    run {
        horizon 500 s
        dt 0.5 s
    }
    reward {
        completion 1
        progress 0.01
        idle_move 0
        prediction_move 0
        parallel_processing 0
        pending_time 0
    }

    loadport LP at (0, 0, 0) wafers 25
    buffer BUF at (500, 0, 0)
    module PM.1 at (1000, 0, 0) process 30.5 s
    module PM.2 at (1000, 500, 0) process 30.5 s

    robot R arms 2 speed 1000 mm/s at (500, 500, 0) {
        pick arm 1, 2 from LP, BUF, PM*
        place arm 2 into LP, BUF, PM*
        place arm 1 into LP, BUF
        move to PM*
        move to LP
    }

    recipe LP -> BUF -> [PM.1, PM.2] -> LP

    deadlock {
        holding R.1, R.2
        full PM*
        step 2, 3
    }
}
";
    assert_eq!(i.text, expected);
    let t = check(&i.text);
    assert_eq!(t.actions.len(), 1 + 2 * 4 + 4 + 2 + 2 + 1);
}

#[test]
fn settings_that_differ_from_the_defaults() {
    let src = TINY
        .replace("\"unit_max_padding\": 0", "\"unit_max_padding\": 10")
        .replace("\"enable_pair_action\": 0", "\"enable_pair_action\": 1")
        .replace("\"random_init_state_count\": 0", "\"random_init_state_count\": 3")
        .replace("\"use_sequential_action_selection\": 1", "\"use_sequential_action_selection\": false")
        .replace("\"init_full_wafer\": 0", "\"init_full_wafer\": true")
        .replace("\"episode_log_periodic_count\": 0", "\"episode_log_periodic_count\": 5");
    let i = import(&src, "tiny");
    assert!(i.text.contains("    padding {\n        units 10\n    }\n"), "{}", i.text);
    assert!(
        i.text.contains(
            "    options {\n        selection free\n        pair_actions on\n        random_init_states 3\n    }\n"
        ),
        "{}",
        i.text
    );
    assert!(i.text.contains("    start full\n"));
    let codes: Vec<&str> = i.warnings.iter().map(|w| w.code.as_str()).collect();
    assert_eq!(codes, ["ctool::import::ignored-key"]);
    let span = i.warnings.iter().next().unwrap().primary_span().unwrap();
    assert_eq!(&src[span.start..span.end], "5");
    let t = check(&i.text);
    assert!(t.options.pair_actions && !t.options.sequential);
    assert_eq!(t.options.random_init_states, 3);
    assert_eq!(t.padding.units, Some(10));
}

#[test]
fn no_op_placement() {
    // No no_op at all: a warning, and ctool's implicit no-op comes first.
    let src = TINY.replace("[\"no_op\", 0, [\"\"]],", "");
    let i = import(&src, "tiny");
    let codes: Vec<&str> = i.warnings.iter().map(|w| w.code.as_str()).collect();
    assert_eq!(codes, ["ctool::import::implicit-noop"]);
    assert!(!i.text.contains("noop"));
    // A no_op in the middle stays where it is.
    let src = TINY
        .replace("[\"no_op\", 0, [\"\"]],", "")
        .replace("[\"move\", 0, [\"PM*\"]],", "[\"move\", 0, [\"PM*\"]], [\"no_op\", 0, [\"\"]],");
    let i = import(&src, "tiny");
    assert!(i.warnings.is_empty(), "{:#?}", i.warnings);
    assert!(i.text.contains("        move to PM*\n        noop\n        move to LP\n"), "{}", i.text);
    let t = check(&i.text);
    let a = actions(&t);
    assert_eq!(a[0], "R:pick:1:LP");
    assert_eq!(a[a.len() - 2], "R:no_op:0:");
    // Two no_ops: an error on the second.
    let src = TINY.replace("[\"move\", 0, [\"LP\"]]", "[\"no_op\", 0, [\"\"]]");
    let (code, text, _) = first_error(&src);
    assert_eq!(code, "ctool::import::duplicate-noop");
    assert_eq!(text, "[\"no_op\", 0, [\"\"]]");
}

#[test]
fn missing_args_are_reported() {
    let src = TINY.replace("\"timestep_interval_sec\": 0.5,", "");
    let i = import(&src, "tiny");
    let codes: Vec<&str> = i.warnings.iter().map(|w| w.code.as_str()).collect();
    assert_eq!(codes, ["ctool::import::missing-arg"]);
    assert!(i.text.contains("        dt 0 s\n"));
}

#[test]
fn pattern_suffix_is_dropped_with_a_warning() {
    let src = TINY.replace("\"move\", 0, [\"PM*\"]", "\"move\", 0, [\"PM*.x\"]");
    let i = import(&src, "tiny");
    let w: Vec<_> = i.warnings.iter().collect();
    assert_eq!(w.len(), 1);
    assert_eq!(w[0].code, "ctool::import::pattern-suffix");
    let span = w[0].primary_span().unwrap();
    assert_eq!(&src[span.start..span.end], "\"PM*.x\"");
    assert!(i.text.contains("        move to PM*\n"));
}

#[test]
fn unknown_and_duplicate_robots() {
    let src = RADIAL_JSON.replace("\"VTM\":[", "\"VTN\":[");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::unknown-robot");
    assert_eq!(text, "\"VTN\"");
    assert!(d.help.unwrap().contains("did you mean `VTM`?"));

    let src = TINY.replace("\"BUF\": [\"unit\"", "\"LP\": [\"unit\"");
    let (code, text, d) = first_error(&src);
    assert_eq!(code, "ctool::import::duplicate-key");
    assert_eq!(text, "\"LP\"");
    let first = d.labels.iter().find(|l| !l.primary).unwrap().span;
    assert!(first.start < d.primary_span().unwrap().start);
}
