//! One validation path: every command that takes a spec accepts exactly
//! what `ctoolc check` accepts. A spec with an error (a graph-check error or
//! a reachable deadlock) is refused by all of them with the same
//! diagnostic; a spec with only warnings runs, its warnings printed once.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn ctoolc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ctoolc"))
        .args(args)
        .current_dir(ROOT)
        .env_remove("NO_COLOR")
        .output()
        .expect("ctoolc runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ctoolc-validation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every command that reads a spec, run on `spec`.
fn every_command(spec: &str, dir: &Path) -> Vec<(&'static str, Output)> {
    let run = dir.join("run");
    let out = dir.join("program.json");
    vec![
        ("check", ctoolc(&["--color", "never", "check", spec])),
        ("compile", ctoolc(&["--color", "never", "compile", spec, "-o", out.to_str().unwrap()])),
        ("simulate", ctoolc(&["--color", "never", "simulate", spec, "--horizon", "20", "--episodes", "1"])),
        ("bench", ctoolc(&["--color", "never", "bench", spec, "--steps", "1000"])),
        (
            "train",
            ctoolc(&[
                "--color",
                "never",
                "train",
                spec,
                "--out",
                run.to_str().unwrap(),
                "--steps",
                "64",
                "--envs",
                "1",
                "--eval-every",
                "0",
            ]),
        ),
    ]
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_spec_with_a_graph_error_is_refused_by_every_command() {
    let dir = scratch("graph");
    for (cmd, o) in every_command("tests/fixtures/fail/check-unserved-step.ctool", &dir) {
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", stderr(&o));
        assert!(stderr(&o).contains("ctool::check::unserved-step"), "{cmd}: {}", stderr(&o));
    }
    assert!(!dir.join("run").exists(), "train made a run folder for an invalid spec");
}

#[test]
fn a_spec_that_can_deadlock_is_refused_by_every_command() {
    let dir = scratch("deadlock");
    for (cmd, o) in every_command("tests/fixtures/deadlock/single-arm-two-stages.ctool", &dir) {
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", stderr(&o));
        assert!(stderr(&o).contains("ctool::deadlock::reachable"), "{cmd}: {}", stderr(&o));
    }
}

#[test]
fn a_spec_with_only_warnings_runs_everywhere_with_each_warning_once() {
    let dir = scratch("warn");
    // The radial example with a module that no recipe step uses.
    let src = std::fs::read_to_string(Path::new(ROOT).join("examples/radial.ctool")).unwrap();
    let src = src.replacen("    module Chamber1.1", "    buffer Spare at (4000, 4000, 0)\n    module Chamber1.1", 1);
    let spec = dir.join("radial-spare.ctool");
    std::fs::write(&spec, src).unwrap();
    for (cmd, o) in every_command(spec.to_str().unwrap(), &dir) {
        assert_eq!(o.status.code(), Some(0), "{cmd}: {}", stderr(&o));
        let warnings = stderr(&o).matches("ctool::check::unused-module").count();
        assert_eq!(warnings, 1, "{cmd} printed the warning {warnings} times: {}", stderr(&o));
    }
}

#[test]
fn paper_track_refuses_a_tool_it_was_not_written_for() {
    let o = ctoolc(&["simulate", "examples/radial.ctool", "--policy", "paper-track", "--episodes", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`paper-track` does not fit `radial`"), "{}", stderr(&o));
    let o =
        ctoolc(&["simulate", "examples/track.ctool", "--policy", "paper-track", "--episodes", "1", "--horizon", "60"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn replay_reproduces_reference_configs_that_can_deadlock() {
    // The reference's radial config lacks a deadlock pattern (docs/analysis.md);
    // a replay reproduces the reference as it is.
    let traces = Path::new(ROOT).join("tests/data/reference/traces");
    let trace = std::fs::read_dir(&traces)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("radial"))
        .expect("a radial trace");
    let o = ctoolc(&["replay", "tests/data/reference/radial.json", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("identical"));
}

#[test]
fn honest_summaries_and_bounded_runs() {
    // A tiny time step would run for hours: refused unless --force.
    let o = ctoolc(&["simulate", "examples/radial.ctool", "--dt", "1e-9", "--horizon", "3600"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    // Negative numbers reach our own range check (not clap's `-- -1` tip).
    let o = ctoolc(&["simulate", "examples/radial.ctool", "--dt", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--dt must be a time step >= 0 s"), "{}", stderr(&o));
    // No episode, no mean.
    let o = ctoolc(&["simulate", "examples/radial.ctool", "--episodes", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--episodes must be at least 1"), "{}", stderr(&o));
    // One episode has no confidence interval.
    let o = ctoolc(&["simulate", "examples/radial.ctool", "--episodes", "1", "--horizon", "300"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("± n/a"), "{out}");
    assert!(out.lines().next().unwrap().contains("dt 1 s (the spec's run block)"), "{out}");
}

#[test]
fn a_dry_load_port_is_reported() {
    let dir = scratch("dry");
    let src = std::fs::read_to_string(Path::new(ROOT).join("examples/radial.ctool")).unwrap();
    let spec = dir.join("radial-5.ctool");
    std::fs::write(&spec, src.replace("wafers 1000", "wafers 5")).unwrap();
    let o = ctoolc(&["simulate", spec.to_str().unwrap(), "--episodes", "2", "--horizon", "600"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("wafer supply exhausted"), "{out}");
    let o = ctoolc(&["simulate", spec.to_str().unwrap(), "--episodes", "1", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["episodes"][0]["supply_exhausted_at"].as_f64().is_some(), "{v}");
    assert!(v["upeh_ci95"].is_null());
}

#[test]
fn train_names_the_config_line_and_rounds_steps_up_out_loud() {
    let dir = scratch("train-cfg");
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "n_envs = 2\nlr = -0.001\n").unwrap();
    let run = dir.join("run");
    let o =
        ctoolc(&["train", "examples/radial.ctool", "--config", cfg.to_str().unwrap(), "--out", run.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 2 (`lr = -0.001`): lr must be a number > 0"), "{}", stderr(&o));
    let o = ctoolc(&[
        "train",
        "examples/radial.ctool",
        "--out",
        run.to_str().unwrap(),
        "--envs",
        "1",
        "--steps",
        "100",
        "--eval-every",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("256 transitions instead of 100"), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("256 transitions"));
}

#[test]
fn gantt_refuses_what_it_cannot_draw_honestly() {
    let dir = scratch("gantt");
    let log = dir.join("run.jsonl");
    let o = ctoolc(&[
        "simulate",
        "examples/radial.ctool",
        "--episodes",
        "1",
        "--horizon",
        "200",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let l = log.to_str().unwrap();
    let svg = dir.join("chart.svg");
    let o = ctoolc(&["gantt", l, "-o", svg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for (args, code, needle) in [
        (vec!["-o", "chart.pdf"], 2, "not `.pdf`"),
        (vec!["--width", "0"], 2, "--width must be"),
        (vec!["--from", "5000"], 2, "past the end of the log"),
        (vec!["--from", "-5"], 2, "--from must be"),
    ] {
        let mut a = vec!["gantt", l];
        a.extend(args);
        let o = ctoolc(&a);
        assert_eq!(o.status.code(), Some(code), "{a:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{a:?}: {}", stderr(&o));
    }
    // Swap two event lines far apart: time goes back.
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let n = lines.len();
    lines.swap(2, n - 3);
    let bad = dir.join("shuffled.jsonl");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let o = ctoolc(&["gantt", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("out of order"), "{}", stderr(&o));
}

#[test]
fn replay_reads_check_traces_and_says_what_differs_in_plain_words() {
    let dir = scratch("replay");
    let spec = "tests/fixtures/deadlock/single-arm-two-stages.ctool";
    let trace = dir.join("dead.json");
    let o = ctoolc(&["check", spec, "--trace", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let o = ctoolc(&["replay", spec, trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("identical (3 actions"), "{:?}", o);
    // The counterexample of another spec is refused with both names.
    let o = ctoolc(&["replay", "examples/radial.ctool", trace.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("was written for another program"), "{}", stderr(&o));
    // A reference trace against the wrong spec: plain values, no Rust syntax.
    let traces = Path::new(ROOT).join("tests/data/reference/traces");
    let track = traces.join("track_ref_dt1.jsonl");
    let o = ctoolc(&["replay", "examples/radial.ctool", track.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("action table") && !out.contains("Some(") && !out.contains("\\\""), "{out}");
    // A truncated trace: the error names the last line of the file.
    let text = std::fs::read_to_string(&track).unwrap();
    let kept: Vec<&str> = text.lines().take(50).collect();
    let cut = dir.join("cut.jsonl");
    std::fs::write(&cut, kept.join("\n")).unwrap();
    let o = ctoolc(&["replay", "tests/data/reference/track.json", cut.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 50: missing footer"), "{}", stderr(&o));
}

/// A spec of `n` unused buffers added to the radial example.
fn radial_plus(n: usize, line: impl Fn(usize) -> String) -> String {
    let src = std::fs::read_to_string(Path::new(ROOT).join("examples/radial.ctool")).unwrap();
    let i = src.find("    robot ATM").unwrap();
    let extra: String = (0..n).map(line).collect();
    format!("{}{extra}{}", &src[..i], &src[i..])
}

#[test]
fn large_inputs_check_fast_with_bounded_output() {
    let dir = scratch("large");
    let cases = [
        ("unused", radial_plus(20_000, |k| format!("    buffer Unused{k} at ({}, {}, 0)\n", k % 1000, k / 1000)), 0),
        ("duplicates", radial_plus(20_000, |_| "    buffer Dup at (0, 0, 0)\n".to_string()), 1),
        (
            "long-name",
            std::fs::read_to_string(Path::new(ROOT).join("examples/radial.ctool"))
                .unwrap()
                .replace("recipe LoadPort ->", &format!("recipe {} -> LoadPort ->", "N".repeat(5_000_000))),
            1,
        ),
        ("too-many", radial_plus(70_000, |k| format!("    buffer U{k} at (0, 0, 0)\n")), 1),
    ];
    for (name, src, code) in cases {
        let path = dir.join(format!("{name}.ctool"));
        std::fs::write(&path, &src).unwrap();
        let t0 = std::time::Instant::now();
        let o = ctoolc(&["--color", "never", "check", path.to_str().unwrap()]);
        let secs = t0.elapsed().as_secs_f64();
        assert_eq!(o.status.code(), Some(code), "{name}: {}", &stderr(&o)[..stderr(&o).len().min(2000)]);
        assert!(secs < 10.0, "{name}: check took {secs:.1} s");
        assert!(o.stderr.len() < 200_000, "{name}: {} bytes of diagnostics", o.stderr.len());
        if name != "long-name" && name != "too-many" {
            assert!(stderr(&o).contains("more diagnostics not shown"), "{name}");
        }
        let o = ctoolc(&["check", "--format", "json", path.to_str().unwrap()]);
        assert!(o.stdout.len() < 400_000, "{name}: {} bytes of JSON", o.stdout.len());
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["diagnostics"].as_array().unwrap().len() <= 50, "{name}");
    }
}

#[test]
fn the_deadlock_analysis_keeps_to_its_budget() {
    // Sixteen robots that share every module: a state space far beyond a
    // second of search.
    let dir = scratch("budget");
    let mods: String =
        (0..16).map(|k| format!("    module PM{k} at ({}, 0, 0) process 30 s\n", 1000 + 100 * k)).collect();
    let robots: String = (0..16)
        .map(|r| {
            format!(
                "    robot R{r} arms 2 speed 1000 mm/s at (500, {}, 0) {{\n        pick arm 1, 2 from LP, PM*\n        place arm 1, 2 into LP, PM*\n    }}\n",
                100 * r
            )
        })
        .collect();
    let pats: String =
        (0..16).map(|r| format!("    deadlock {{ holding R{r}.1, R{r}.2 full PM* step 1 }}\n")).collect();
    let spec = dir.join("many.ctool");
    std::fs::write(&spec, format!("tool many {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n{mods}{robots}    recipe LP -> PM* -> LP\n{pats}}}\n")).unwrap();
    // 0.3 s, not 1 s: in the test build the directed search reaches its
    // cap of 400,000 states in about a second, which a 1-s budget raced.
    for args in [vec!["check", "--budget", "0.3"], vec!["check", "--suggest", "--budget", "0.3"]] {
        let t0 = std::time::Instant::now();
        let mut a = args.clone();
        a.push(spec.to_str().unwrap());
        let o = ctoolc(&a);
        let secs = t0.elapsed().as_secs_f64();
        assert!(secs < 2.5, "{args:?} took {secs:.1} s");
        let all = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert!(all.contains("within budget"), "{args:?}: {all}");
    }
    let o = ctoolc(&["check", "--budget", "0", spec.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

/// `--suggest` on a tool whose supervisor has hundreds of thousands of
/// forbidden pairs (two clusters and a bridge used both ways, without
/// `deadlock auto`): the pattern synthesis from the supervisor is metered,
/// so the command ends within its budget plus two seconds (it took 35 s
/// for a 20-s budget before).
#[test]
fn suggest_keeps_to_its_budget_on_a_large_supervisor() {
    let dir = scratch("budget-suggest");
    let src =
        std::fs::read_to_string(format!("{}/../tests/fixtures/pass/twin-cluster.ctool", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .replace("    deadlock auto\n", "")
            .replace("    buffer BUF at (1500, 0, 0)", "    module BUF at (1500, 0, 0) process 1 s");
    let spec = dir.join("twin.ctool");
    std::fs::write(&spec, src).unwrap();
    let budget = 2.0;
    let t0 = std::time::Instant::now();
    let o = ctoolc(&["check", "--suggest", "--budget", "2", spec.to_str().unwrap()]);
    let secs = t0.elapsed().as_secs_f64();
    let all = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert!(secs <= budget + 2.0, "took {secs:.1} s for a budget of {budget} s: {all}");
    assert!(all.contains("within budget") || all.contains("suggest:"), "{all}");
}

#[test]
fn a_reference_json_config_is_read_the_same_way_by_every_command() {
    // The reference's radial config lacks a pattern (examples/radial.ctool
    // adds it): every command refuses it with the same diagnostic, shown on
    // the JSON's own lines.
    let dir = scratch("json");
    for (cmd, o) in every_command("tests/data/reference/radial.json", &dir) {
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {e}");
        assert!(e.contains("ctool::deadlock::reachable"), "{cmd}: {e}");
        assert!(e.contains("the JSON describes an invalid tool"), "{cmd}: {e}");
        assert!(e.contains(r#"["pick", 1, ["Airlock_Entry", "Chamber*"]]"#), "{cmd}: not on the JSON: {e}");
        assert!(!e.contains("robot VTM arms 2"), "{cmd}: the .ctool text shown under the JSON's name: {e}");
    }
    // `check` reads a config as `import` translates it.
    let o = ctoolc(&["--color", "never", "check", "tests/data/reference/track.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("proved free of deadlocks"));
    // With synthesised masks, the JSON's patterns give way to `deadlock auto`.
    let o = ctoolc(&["--color", "never", "check", "--masks", "auto", "tests/data/reference/radial.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_json_config_is_compiled_and_analysed_once() {
    let path = Path::new(ROOT).join("tests/data/reference/track.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let before = ctool_compiler::pipeline::runs();
    let spec = ctoolc::spec::Spec::from_text(
        "track.json".into(),
        text,
        true,
        ctoolc::render::Style::PLAIN,
        ctoolc::spec::Checks::Full,
        ctool_compiler::Masks::Spec,
    )
    .unwrap();
    let after = ctool_compiler::pipeline::runs();
    assert_eq!((after.0 - before.0, after.1 - before.1), (1, 1), "front end and analysis runs");
    assert!(spec.analysis.unwrap().proved);
    // The time step the JSON writes is the spec's own; `run_block` reads it
    // from the tool, not from a third parse.
    assert!(matches!(spec.run, ctoolc::args::Defaults::Spec { dt: Some(_), horizon: Some(_) }));
}
