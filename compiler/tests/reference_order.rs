//! The action order of the shipped examples equals the reference's, as
//! recorded in the header of every reference trace (semantics.md §1.6).

use ctool_compiler::model::Command;

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn action_strings(example: &str) -> Vec<String> {
    let src = std::fs::read_to_string(root(example)).unwrap();
    let tool = ctool_compiler::check_source(&src).expect("valid example").tool;
    tool.actions
        .iter()
        .map(|a| {
            let r = &tool.robots[a.robot].name;
            let t = a.target.map_or("", |m| tool.modules[m].name.as_str());
            format!("{r}:{}:{}:{t}", a.command.reference_name(), a.arm)
        })
        .collect()
}

fn header(trace: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(root(&format!("tests/data/reference/traces/{trace}"))).unwrap();
    serde_json::from_str(text.lines().next().unwrap()).unwrap()
}

#[test]
fn radial_and_track_action_order_match_every_trace_header() {
    for (example, prefix) in [("examples/radial.ctool", "radial_"), ("examples/track.ctool", "track_")] {
        let ours = action_strings(example);
        let dir = std::fs::read_dir(root("tests/data/reference/traces")).unwrap();
        let mut n = 0;
        for entry in dir {
            let name = entry.unwrap().file_name().into_string().unwrap();
            if !name.starts_with(prefix) || !name.ends_with(".jsonl") {
                continue;
            }
            let h = header(&name);
            let theirs: Vec<String> =
                h["actions"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect();
            assert_eq!(ours, theirs, "{example} vs {name}");
            let robots: Vec<&str> = h["robots"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
            let src = std::fs::read_to_string(root(example)).unwrap();
            let tool = ctool_compiler::check_source(&src).unwrap().tool;
            let names: Vec<&str> = tool.robots.iter().map(|r| r.name.as_str()).collect();
            assert_eq!(names, robots);
            n += 1;
        }
        assert_eq!(n, 3, "three traces per example");
    }
}

#[test]
fn per_robot_counts_match_semantics() {
    let src = std::fs::read_to_string(root("examples/track.ctool")).unwrap();
    let tool = ctool_compiler::check_source(&src).unwrap().tool;
    let counts: Vec<usize> = tool.robots.iter().map(|r| r.actions.len()).collect();
    assert_eq!(counts, [30, 31, 25, 25, 33, 33, 33, 49, 43]);
    // Every robot's range starts with its no-op.
    for r in &tool.robots {
        assert_eq!(tool.actions[r.actions.start].command, Command::NoOp);
    }
}
