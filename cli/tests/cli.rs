//! Integration tests of the `ctoolc` binary: exit codes, output streams,
//! JSON output, `fmt --check` and colour control. Every command runs from
//! the workspace root, like a user in a checkout.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const FAIL_FIXTURE: &str = "tests/fixtures/fail/resolve-unknown-module.ctool";
const FAIL_CODE: &str = "ctool::resolve::unknown-module";

fn ctoolc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ctoolc"))
        .args(args)
        .current_dir(ROOT)
        // Colour must come from the flags under test, not the environment.
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .output()
        .expect("ctoolc runs")
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited normally")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("stderr is UTF-8")
}

fn has_ansi(s: &str) -> bool {
    s.contains('\u{1b}')
}

/// `examples/*.ctool`, sorted, relative to the workspace root.
fn examples() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(Path::new(ROOT).join("examples"))
        .expect("examples/")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ctool"))
        .map(|n| format!("examples/{n}"))
        .collect();
    v.sort();
    assert!(v.len() >= 3, "examples/ is missing files: {v:?}");
    v
}

/// A scratch directory for tests that write files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ctoolc-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// ---------------------------------------------------------------- check

#[test]
fn check_valid_file_exits_0_with_a_summary() {
    let o = ctoolc(&["check", "examples/radial.ctool"]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("35 actions"), "stdout: {out}");
    assert!(out.contains("examples/radial.ctool"), "stdout: {out}");
    assert!(stderr(&o).is_empty(), "stderr: {}", stderr(&o));
}

#[test]
fn check_invalid_file_exits_1_with_the_diagnostic_on_stderr() {
    let o = ctoolc(&["--color", "never", "check", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    let err = stderr(&o);
    assert!(err.contains(FAIL_CODE), "stderr: {err}");
    assert!(err.contains("did you mean `PM.1` or `PM.2`?"), "stderr: {err}");
    assert!(err.contains("1 error"), "stderr: {err}");
    assert!(stdout(&o).is_empty(), "stdout: {}", stdout(&o));
}

#[test]
fn check_every_fail_fixture_exits_1() {
    let dir = Path::new(ROOT).join("tests/fixtures/fail");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "ctool") {
            let o = ctoolc(&["--color", "never", "check", p.to_str().unwrap()]);
            assert_eq!(code(&o), 1, "{}: {}", p.display(), stderr(&o));
            assert!(stderr(&o).contains("ctool::"), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 28, "only {n} fail fixtures");
}

#[test]
fn check_several_files_exits_1_when_one_is_invalid() {
    let o = ctoolc(&["--color", "never", "check", "examples/radial.ctool", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("35 actions"));
    assert!(stderr(&o).contains(FAIL_CODE));
}

#[test]
fn check_missing_file_exits_2() {
    let o = ctoolc(&["check", "examples/does-not-exist.ctool"]);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(err.contains("does-not-exist.ctool"), "stderr: {err}");
}

#[test]
fn no_arguments_exit_2() {
    let o = ctoolc(&[]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).to_lowercase().contains("usage"), "stderr: {}", stderr(&o));
}

#[test]
fn check_without_files_exits_2() {
    assert_eq!(code(&ctoolc(&["check"])), 2);
}

#[test]
fn unknown_subcommand_exits_2() {
    assert_eq!(code(&ctoolc(&["frobnicate", "examples/radial.ctool"])), 2);
}

#[test]
fn help_and_version_exit_0() {
    let o = ctoolc(&["--help"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains("check") && stdout(&o).contains("fmt"));
    let o = ctoolc(&["--version"]);
    assert_eq!(code(&o), 0);
    assert!(stdout(&o).contains(env!("CARGO_PKG_VERSION")));
}

// ----------------------------------------------------------------- json

#[test]
fn check_json_prints_the_summary() {
    let o = ctoolc(&["check", "--format", "json", "examples/track.ctool"]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    assert_eq!(v["ok"], true);
    assert_eq!(v["file"], "examples/track.ctool");
    assert_eq!(v["summary"]["actions"], 302);
    assert_eq!(v["summary"]["robots"].as_array().unwrap().len(), 9);
    assert_eq!(v["diagnostics"].as_array().unwrap().len(), 0);
}

#[test]
fn check_prints_the_throughput_bound() {
    let o = ctoolc(&["check", "--format", "json", "examples/radial.ctool"]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    let b = &v["bound"];
    assert_eq!(b["horizon_s"], 3600.0);
    let steady = b["steady_wafers_per_hour"].as_f64().unwrap();
    let hour = b["horizon_wafers_per_hour"].as_f64().unwrap();
    // Above every schedule found (lookahead 100.4, PPO 101.0), below the steady rate from empty.
    assert!(steady > 101.0 && hour > 101.0 && hour <= steady, "{b}");
    assert_eq!(b["limiting"][0]["name"], "Chamber2.*");
    let o = ctoolc(&["check", "--no-deadlock", "examples/radial.ctool"]);
    let text = stdout(&o);
    assert!(text.contains("  bound: ") && text.contains("wafers/h steady (limited by Chamber2.* 100 %)"), "{text}");
    assert!(text.contains("wafers/h in 3600 s from empty"), "{text}");
}

#[test]
fn check_json_reports_diagnostics_with_lines_and_columns() {
    let o = ctoolc(&["check", "--format", "json", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    assert_eq!(v["ok"], false);
    assert!(v["summary"].is_null());
    let d = &v["diagnostics"][0];
    assert_eq!(d["code"], FAIL_CODE);
    assert_eq!(d["severity"], "error");
    assert!(d["help"].as_str().is_some_and(|h| h.contains("PM.1")));
    let l = &d["labels"][0];
    assert_eq!(l["primary"], true);
    // `recipe LP -> PM.3 -> LP` on line 12, `PM.3` from column 18.
    assert_eq!((l["line"].as_u64(), l["column"].as_u64()), (Some(12), Some(18)));
    let src = std::fs::read_to_string(Path::new(ROOT).join(FAIL_FIXTURE)).unwrap();
    let (a, b) = (l["span"][0].as_u64().unwrap() as usize, l["span"][1].as_u64().unwrap() as usize);
    assert_eq!(&src[a..b], "PM.3");
}

#[test]
fn check_json_with_several_files_prints_an_array() {
    let files = examples();
    let mut args = vec!["check", "--format", "json"];
    args.extend(files.iter().map(String::as_str));
    let o = ctoolc(&args);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    let a = v.as_array().expect("an array");
    assert_eq!(a.len(), files.len());
    for (r, f) in a.iter().zip(&files) {
        assert_eq!(r["file"], f.as_str());
        assert_eq!(r["ok"], true);
    }
}

// ------------------------------------------------------------------ fmt

#[test]
fn fmt_check_accepts_the_examples() {
    let files = examples();
    let mut args = vec!["fmt", "--check"];
    args.extend(files.iter().map(String::as_str));
    let o = ctoolc(&args);
    assert_eq!(code(&o), 0, "stdout: {}\nstderr: {}", stdout(&o), stderr(&o));
    assert!(stdout(&o).is_empty(), "stdout: {}", stdout(&o));
}

#[test]
fn fmt_prints_formatted_examples_unchanged() {
    for f in examples() {
        let o = ctoolc(&["fmt", &f]);
        assert_eq!(code(&o), 0);
        let src = std::fs::read_to_string(Path::new(ROOT).join(&f)).unwrap();
        assert!(stdout(&o) == src, "{f} changes when formatted");
    }
}

#[test]
fn fmt_check_and_write_on_an_unformatted_file() {
    let dir = scratch("fmt");
    let path = dir.join("messy.ctool");
    let messy = "tool messy {\n handling   1.5 s\nloadport LP at (0,0,0)\n  module PM at (1, 0, 0)   process 3 s\n robot R arms 1 speed 1 m/s at (0, 0, 0) { pick from LP, PM place into LP, PM }\nrecipe LP->PM->LP }\n";
    std::fs::write(&path, messy).unwrap();
    let p = path.to_str().unwrap();

    let o = ctoolc(&["fmt", "--check", p]);
    assert_eq!(code(&o), 1);
    assert!(stdout(&o).contains("not formatted"), "stdout: {}", stdout(&o));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), messy, "--check must not write");

    let printed = stdout(&ctoolc(&["fmt", p]));
    let o = ctoolc(&["fmt", "--write", p]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let written = std::fs::read_to_string(&path).unwrap();
    assert_eq!(written, printed, "--write writes what plain fmt prints");
    assert!(written.contains("    recipe LP -> PM -> LP\n"), "{written}");
    assert_eq!(code(&ctoolc(&["fmt", "--check", p])), 0);
    // (The single-arm robot of this tool can deadlock: the deadlock analysis
    // is not what this test is about.)
    assert_eq!(code(&ctoolc(&["check", "--no-deadlock", p])), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmt_of_a_syntax_error_exits_1_with_the_diagnostic() {
    let o = ctoolc(&["--color", "never", "fmt", "--check", "tests/fixtures/fail/syntax-missing-brace.ctool"]);
    assert_eq!(code(&o), 1);
    assert!(stderr(&o).contains("ctool::syntax::unexpected"), "stderr: {}", stderr(&o));
}

#[test]
fn fmt_missing_file_exits_2() {
    assert_eq!(code(&ctoolc(&["fmt", "examples/does-not-exist.ctool"])), 2);
}

// --------------------------------------------------------------- colour

#[test]
fn color_never_has_no_ansi_codes() {
    let o = ctoolc(&["--color", "never", "check", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    assert!(!has_ansi(&stderr(&o)), "stderr: {:?}", stderr(&o));
    assert!(!has_ansi(&stdout(&o)));
    let o = ctoolc(&["--color", "never", "check", "examples/radial.ctool"]);
    assert!(!has_ansi(&stdout(&o)));
}

#[test]
fn color_always_has_ansi_codes() {
    let o = ctoolc(&["--color", "always", "check", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    assert!(has_ansi(&stderr(&o)), "stderr: {:?}", stderr(&o));
}

#[test]
fn color_auto_is_plain_when_not_a_terminal() {
    // stderr is a pipe here, so `auto` must not colour.
    let o = ctoolc(&["check", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    assert!(!has_ansi(&stderr(&o)), "stderr: {:?}", stderr(&o));
}

#[test]
fn color_flag_works_after_the_subcommand() {
    let o = ctoolc(&["check", "--color", "never", FAIL_FIXTURE]);
    assert_eq!(code(&o), 1);
    assert!(!has_ansi(&stderr(&o)));
}

// -------------------------------------------------------------- compile

#[test]
fn compile_emit_bytecode_exits_0() {
    let o = ctoolc(&["compile", "examples/radial.ctool", "--emit", "bytecode"]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("; mask bytecode of `radial` (examples/radial.ctool): 35 actions"), "stdout: {out}");
    assert!(out.contains("\naction 34: "), "stdout: {out}");
    assert!(stderr(&o).is_empty(), "stderr: {}", stderr(&o));
}

#[test]
fn compile_of_an_invalid_file_exits_1() {
    let o = ctoolc(&["--color", "never", "compile", FAIL_FIXTURE, "--emit", "bytecode"]);
    assert_eq!(code(&o), 1);
    assert!(stderr(&o).contains(FAIL_CODE), "stderr: {}", stderr(&o));
    assert!(stdout(&o).is_empty(), "stdout: {}", stdout(&o));
}

// --------------------------------------------------------------- import

#[test]
fn import_prints_a_spec_that_checks() {
    // track.json describes a tool that passes every check.
    let o = ctoolc(&["--color", "never", "import", "tests/data/reference/track.json"]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    assert!(stdout(&o).contains("tool track"));
    // radial.json's own deadlock patterns are not enough (docs/analysis.md):
    // the import says so and exits 1, and still prints the spec to fix.
    let o = ctoolc(&["--color", "never", "import", "tests/data/reference/radial.json"]);
    assert_eq!(code(&o), 1, "stderr: {}", stderr(&o));
    assert!(stderr(&o).contains("ctool::deadlock::reachable"), "stderr: {}", stderr(&o));
    assert!(stderr(&o).contains("does not pass `ctoolc check`"), "stderr: {}", stderr(&o));
    let spec = stdout(&o);
    assert!(spec.contains("tool radial"), "stdout: {spec}");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ctoolc-cli-{}-import", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("radial.ctool");
    std::fs::write(&path, &spec).unwrap();
    let o = ctoolc(&["--color", "never", "check", "--no-deadlock", path.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "stderr: {}", stderr(&o));
    assert!(stdout(&o).contains("35 actions"), "stdout: {}", stdout(&o));
    assert!(stderr(&o).is_empty(), "stderr: {}", stderr(&o));
    // The reference's own deadlock patterns are not enough (docs/analysis.md).
    let o = ctoolc(&["--color", "never", "check", path.to_str().unwrap()]);
    assert_eq!(code(&o), 1, "stdout: {}", stdout(&o));
    assert!(stderr(&o).contains("ctool::deadlock::reachable"), "stderr: {}", stderr(&o));
    assert!(stdout(&o).contains("35 actions"), "the summary is still printed: {}", stdout(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

// ------------------------------------------------------------- deadlock

#[test]
fn check_proves_the_examples_free_of_deadlocks() {
    for f in examples() {
        let o = ctoolc(&["--color", "never", "check", &f]);
        assert_eq!(code(&o), 0, "{f}: {}", stderr(&o));
        assert!(
            stdout(&o).contains("deadlock analysis: proved free of deadlocks and stuck wafers"),
            "{f}: {}",
            stdout(&o)
        );
    }
    let o = ctoolc(&["check", "--format", "json", "examples/track.ctool"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    assert_eq!(v["deadlock"]["proved"], true);
    assert_eq!(v["deadlock"]["method"], "decomposition");
    // Not measured without the global graph, and said so.
    assert_eq!(v["masks"]["measured"], false);
    assert!(v["masks"]["why"].as_str().is_some_and(|w| w.contains("decomposition")), "{}", v["masks"]);
}

#[test]
fn check_trace_writes_the_counterexample_and_suggest_fixes_it() {
    let dir = scratch("trace");
    let trace = dir.join("radial.trace.json");
    let fixture = "tests/fixtures/deadlock/radial-reference.ctool";
    let o = ctoolc(&["--color", "never", "check", "--suggest", "--trace", trace.to_str().unwrap(), fixture]);
    assert_eq!(code(&o), 1);
    assert!(stderr(&o).contains("ctool::deadlock::reachable"), "{}", stderr(&o));
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert_eq!(t["format"], "ctool-deadlock-trace/1");
    assert_eq!(t["kind"], "deadlock");
    assert_eq!(t["actions"].as_array().unwrap().len(), 25);
    let out = stdout(&o);
    assert!(out.contains("suggest: 1 deadlock pattern"), "{out}");
    assert!(out.contains("holding ATM.1\n        full Airlock_Entry\n        step 1"), "{out}");
    // --no-deadlock skips the analysis; --trace takes one spec.
    assert_eq!(code(&ctoolc(&["check", "--no-deadlock", fixture])), 0);
    assert_eq!(code(&ctoolc(&["check", "--trace", trace.to_str().unwrap(), fixture, fixture])), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tool_that_can_deadlock_is_not_called_valid() {
    let o = ctoolc(&["--color", "never", "check", "tests/fixtures/deadlock/radial-no-patterns.ctool"]);
    assert_eq!(code(&o), 1);
    let out = stdout(&o);
    assert!(out.contains("tool `radial` compiles, but its deadlock analysis failed (see the error)"), "{out}");
    assert!(!out.contains("is valid"), "{out}");
    assert!(stderr(&o).contains("1 error"));
}
