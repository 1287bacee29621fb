//! The deadlock analysis (docs/analysis.md) on the fixtures of
//! `fixtures/deadlock/` and on the examples.
//!
//! * Every fixture is a valid tool whose first line says what it shows. Its
//!   analysis, as `ctoolc check --suggest` prints it (diagnostics, the
//!   analysis summary and the suggested patterns), is snapshotted with the
//!   source in `snapshots/deadlock/<stem>.snap`.
//! * `free-*` fixtures are proved free of deadlocks without any diagnostic,
//!   `warn-*` fixtures are proved with warnings only; every other fixture
//!   has an error of the analysis.
//! * Where `--suggest` proposes patterns, they are pasted back into the
//!   source and the tool is then proved.
//! * The examples are proved, with no diagnostic of the analysis; the
//!   reference's radial config, imported, is not, and its counterexample is
//!   the one of `fixtures/deadlock/radial-reference.ctool`.
//!
//! The replay of every counterexample in the simulator is in
//! `runtime/tests/deadlock_traces.rs`.

use ctool_compiler::deadlock::{self, suggest::paste, Options, Trace};
use ctoolc::render::{render_all, Style};
use rayon::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const HERE: &str = env!("CARGO_MANIFEST_DIR");
const SEPARATOR: &str = "----------------------------------------- analysis ------------------------------------------";

fn ctool_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ctool"))
        .collect();
    v.sort();
    v
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

fn for_each(files: &[PathBuf], f: impl Fn(&Path)) {
    let mut failed = Vec::new();
    for p in files {
        if catch_unwind(AssertUnwindSafe(|| f(p))).is_err() {
            failed.push(stem(p));
        }
    }
    assert!(failed.is_empty(), "{} fixture(s) failed: {}", failed.len(), failed.join(", "));
}

/// What `ctoolc check --suggest FILE` prints about deadlocks: the analysis
/// diagnostics, the analysis summary and the suggestion.
struct Checked {
    report: ctoolc::deadlock::Report,
    text: String,
}

fn check(name: &str, src: &str) -> Checked {
    let mut out = ctoolc::check::check_source(src);
    assert!(out.ok(), "{name}: does not compile: {:#?}", out.diagnostics);
    let before = out.diagnostics.len();
    // No time budget: the snapshots must not depend on the machine's speed.
    let args = ctoolc::deadlock::Args {
        skip: false,
        suggest: true,
        budget: Some(ctool_compiler::deadlock::budget::Budget::UNLIMITED),
    };
    let report = ctoolc::deadlock::run(&mut out, src, &args).expect("the analysis runs");
    let tool = out.tool.as_ref().unwrap();
    let diags = ctool_compiler::Diagnostics(out.diagnostics.0[before..].to_vec());
    for d in diags.iter() {
        let primary: Vec<_> = d.labels.iter().filter(|l| l.primary).collect();
        assert_eq!(primary.len(), 1, "{name}: `{}` needs one primary label", d.code);
        assert!(!primary[0].message.trim().is_empty(), "{name}: `{}`: empty primary label", d.code);
        assert!(d.help.as_deref().is_some_and(|h| !h.trim().is_empty()), "{name}: `{}` has no help", d.code);
        assert!(d.code.starts_with("ctool::deadlock::"), "{name}: `{}`", d.code);
        for l in &d.labels {
            assert!(l.span.end <= src.len() && l.span.start <= l.span.end, "{name}: label outside the source");
        }
    }
    let mut text = render_all(&diags, name, src, Style::PLAIN);
    if !text.is_empty() {
        text.push('\n');
    }
    text.push_str(&ctoolc::deadlock::summary_text(tool, &report));
    if let Some(s) = &report.suggestion {
        text.push_str(&ctoolc::deadlock::suggestion_text(s));
    }
    Checked { report, text }
}

/// A deadlock fixture analysed once for the tests of this file that need its
/// analysis (the analysis of the fixtures is most of their time).
struct Fixture {
    path: PathBuf,
    src: String,
    /// `check` of the source, or the message of its panic.
    checked: Result<Checked, String>,
}

fn fixtures() -> &'static [Fixture] {
    static FIXTURES: OnceLock<Vec<Fixture>> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        let files = ctool_files(&Path::new(HERE).join("fixtures/deadlock"));
        files
            .into_par_iter()
            .map(|path| {
                let src = read(&path);
                let name = format!("{}.ctool", stem(&path));
                let checked = catch_unwind(AssertUnwindSafe(|| check(&name, &src))).map_err(|e| {
                    e.downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default()
                });
                Fixture { path, src, checked }
            })
            .collect()
    })
}

/// The analysis of `f`; panics (failing that fixture) where it panicked.
fn checked(f: &Fixture) -> &Checked {
    f.checked.as_ref().unwrap_or_else(|e| panic!("{}: {e}", f.path.display()))
}

#[test]
fn fixtures_have_snapshots_of_their_analysis() {
    let files = ctool_files(&Path::new(HERE).join("fixtures/deadlock"));
    assert!(files.len() >= 10, "only {} deadlock fixtures", files.len());
    let all = fixtures();
    for_each(&files, |path| {
        let name = format!("{}.ctool", stem(path));
        let f = all.iter().find(|f| f.path == path).expect("analysed");
        let src = &f.src;
        assert!(src.starts_with("// "), "{name}: the first line must say what the fixture shows");
        let c = checked(f);
        let a = &c.report.analysis;
        if name.starts_with("free-") {
            assert!(a.proved, "{name}: not proved");
            assert!(a.diagnostics.is_empty(), "{name}: {:#?}", a.diagnostics);
        } else if name.starts_with("warn-") {
            assert!(a.proved, "{name}: not proved");
            assert!(!a.diagnostics.is_empty() && !a.diagnostics.has_errors(), "{name}: {:#?}", a.diagnostics);
        } else {
            assert!(a.diagnostics.has_errors(), "{name}: the analysis finds nothing");
        }
        // The same input gives byte-identical output.
        assert_eq!(check(&name, src).text, c.text, "{name}: not deterministic");
        let snapshot = format!("{src}{SEPARATOR}\n{}", c.text);
        insta::with_settings!({
            snapshot_path => "snapshots/deadlock",
            prepend_module_to_snapshot => false,
            omit_expression => true,
            description => src.lines().next().unwrap_or_default().trim_start_matches("// "),
        }, {
            insta::assert_snapshot!(stem(path), snapshot);
        });
    });
}

#[test]
fn suggested_patterns_pasted_back_make_the_check_pass() {
    let files = ctool_files(&Path::new(HERE).join("fixtures/deadlock"));
    let all = fixtures();
    let mut fixed = 0;
    for_each(&files, |path| {
        let name = stem(path);
        let f = all.iter().find(|f| f.path == path).expect("analysed");
        let src = &f.src;
        let c = checked(f);
        let Some(s) = &c.report.suggestion else { return };
        if s.patterns.is_empty() {
            return;
        }
        assert!(s.verified, "{name}: the suggestion is not verified");
        let patched = paste(src, &s.text());
        let again = check(&name, &patched);
        assert!(again.report.analysis.proved, "{name}: not proved with the suggested patterns:\n{}", again.text);
        assert!(
            !again.report.analysis.diagnostics.has_errors(),
            "{name}: errors with the suggested patterns:\n{}",
            again.text
        );
    });
    for f in all {
        fixed += checked(f).report.suggestion.as_ref().is_some_and(|s| !s.patterns.is_empty()) as usize;
    }
    assert!(fixed >= 8, "only {fixed} fixtures get a suggestion");
}

#[test]
fn the_patternless_examples_are_fixed_by_the_reference_kind() {
    // Without patterns, radial and both tracks deadlock; --suggest finds
    // patterns of the reference's kind ("do not fill your last free arm
    // with a wafer whose next group, served by you, is full").
    let fixture = |f: &str| {
        let path = Path::new(HERE).join(format!("fixtures/deadlock/{f}.ctool"));
        checked(fixtures().iter().find(|x| x.path == path).expect("a deadlock fixture"))
    };
    for f in ["radial-no-patterns", "track-no-patterns", "track-paper-no-patterns"] {
        let c = fixture(f);
        assert!(!c.report.analysis.deadlocks.is_empty(), "{f}: no deadlock");
        let s = c.report.suggestion.as_ref().expect("a suggestion");
        assert!(s.verified, "{f}");
        let text = s.text();
        assert!(text.contains("would fill its last arm"), "{f}: {text}");
    }
    let text = fixture("track-no-patterns").report.suggestion.as_ref().expect("a suggestion").text();
    for k in 2..=4 {
        assert!(
            text.contains(&format!("holding MTR{k}.1, MTR{k}.2\n        full UnitB.{k}_*\n        step 3")),
            "{text}"
        );
        assert!(
            text.contains(&format!("holding MTR{k}.1, MTR{k}.2\n        full UnitC.{k}_*\n        step 4")),
            "{text}"
        );
    }
    assert!(text.contains("holding IDX.1, IDX.2\n        full LDBuf.*\n        step 1"), "{text}");
}

#[test]
fn examples_are_proved_free_of_deadlocks() {
    for f in ["radial", "track", "track-paper"] {
        let src = read(&Path::new(HERE).join(format!("../examples/{f}.ctool")));
        let c = check(f, &src);
        let a = &c.report.analysis;
        assert!(a.proved, "{f}:\n{}", c.text);
        assert!(a.diagnostics.is_empty(), "{f}:\n{}", c.text);
    }
}

#[test]
fn the_reference_radial_patterns_are_not_enough() {
    let json = read(&Path::new(HERE).join("data/reference/radial.json"));
    let imported = ctool_compiler::import::import_json(&json, "radial").unwrap().text;
    let a = ctool_compiler::analyse_source(&imported, &Options::default()).unwrap();
    assert!(!a.analysis.proved);
    let cex = a.analysis.deadlocks.first().expect("a deadlock");
    assert!(cex.shortest && !cex.overlap(), "a shortest path without overlapping actions");
    // The fixture keeps the reference's version: same tool, same path.
    let fixture = read(&Path::new(HERE).join("fixtures/deadlock/radial-reference.ctool"));
    let b = ctool_compiler::analyse_source(&fixture, &Options::default()).unwrap();
    let t1 = Trace::new(&a.compiled.tool, &a.compiled.program, &imported, cex);
    let t2 = Trace::new(&b.compiled.tool, &b.compiled.program, &fixture, &b.analysis.deadlocks[0]);
    let ids = |t: &Trace| t.actions.iter().map(|x| x.id).collect::<Vec<_>>();
    assert_eq!(ids(&t1), ids(&t2));
    assert_eq!(t1.state, t2.state);
    // And the fixed example adds exactly what --suggest proposes.
    let s = deadlock::suggest(&b.compiled.tool, &b.compiled.program, &fixture, &Options::default());
    let example = read(&Path::new(HERE).join("../examples/radial.ctool"));
    for block in s.text().split("    deadlock ").filter(|b| !b.trim().is_empty()) {
        assert!(example.contains(block.trim_end()), "examples/radial.ctool lacks {block}");
    }
}

#[test]
fn traces_round_trip_through_json() {
    let src = read(&Path::new(HERE).join("fixtures/deadlock/radial-reference.ctool"));
    let a = ctool_compiler::analyse_source(&src, &Options::default()).unwrap();
    let t = Trace::new(&a.compiled.tool, &a.compiled.program, &src, &a.analysis.deadlocks[0]);
    let json = t.to_json();
    assert_eq!(Trace::from_json(&json).unwrap(), t);
    assert_eq!(t.program_hash, a.compiled.program.hash);
    assert!(Trace::from_json(&json.replace("ctool-deadlock-trace/1", "x/2")).is_err());
}

#[test]
fn no_orphan_snapshots() {
    let fixtures: Vec<String> =
        ctool_files(&Path::new(HERE).join("fixtures/deadlock")).iter().map(|p| stem(p)).collect();
    let orphans: Vec<String> = std::fs::read_dir(Path::new(HERE).join("snapshots/deadlock"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".snap") && !fixtures.contains(&n.trim_end_matches(".snap").to_string()))
        .collect();
    assert!(orphans.is_empty(), "snapshots without a fixture: {orphans:?}");
}

/// The pattern a counterexample's help shows ("as a pattern that forbids
/// the last pick") is a whole `deadlock` block: pasted into the tool it
/// compiles and forbids picks in reachable states. (The dead state may stay
/// reachable: another pick, or the same one issued before the pattern's
/// condition holds, may lead there.)
#[test]
fn the_pattern_of_a_counterexample_can_be_pasted() {
    let mut pasted = 0;
    for f in fixtures() {
        let c = checked(f);
        let name = stem(&f.path);
        for d in c.report.analysis.diagnostics.iter() {
            let Some(help) = d.help.as_deref() else { continue };
            let Some(i) = help.find("as a pattern that forbids the last pick") else { continue };
            let block: Vec<&str> = help[i..].lines().skip(1).collect();
            let end = block.iter().position(|l| l.trim() == "}").expect("a closed block");
            let text: String = block[..=end].iter().map(|l| format!("  {l}\n")).collect();
            assert!(text.contains("step "), "{name}: no step clause:\n{text}");
            let patched = paste(&f.src, &text);
            let again = ctool_compiler::analyse_source(&patched, &Options::default())
                .unwrap_or_else(|e| panic!("{name}: the pasted pattern does not compile: {e:?}\n{text}"));
            let forbids = again.analysis.patterns.last().expect("the pasted pattern").forbids;
            assert!(forbids > 0, "{name}: the pasted pattern forbids nothing:\n{text}");
            pasted += 1;
        }
    }
    assert!(pasted >= 2, "only {pasted} counterexamples with a pattern");
}

/// A tool too large for the explicit search and for the local models, with
/// a short deadlock: a breadth-first search of the whole model finds it
/// before the analysis gives up (it said "could not decide" before).
#[test]
fn a_short_deadlock_of_a_tool_too_large_to_decide_is_found() {
    // 14 distinct chambers in series, one dual-arm robot, no patterns.
    let mut src = String::from("tool serial_14 {\n    handling 1 s\n    loadport LP at (0, 0, 0)\n");
    for i in 1..=14 {
        src += &format!("    module PM{i} at ({}, {}, 0) process {} s\n", 1000 + 100 * i, 50 * i, 29 + i);
    }
    src += "    robot R arms 2 speed 1 m/s at (1200, 0, 0) {\n        pick arm 1, 2 from LP, PM*\n        \
            place arm 1, 2 into LP, PM*\n    }\n";
    src += &format!(
        "    recipe LP -> {} -> LP\n}}\n",
        (1..=14).map(|i| format!("PM{i}")).collect::<Vec<_>>().join(" -> ")
    );
    let a = ctool_compiler::analyse_source(&src, &Default::default()).unwrap().analysis;
    assert!(a.undecided.is_none(), "{:?}", a.undecided);
    let cex = a.deadlocks.first().expect("a deadlock");
    assert_eq!(cex.steps.len(), 4, "the shortest deadlock takes 4 actions");
    assert!(matches!(a.method, ctool_compiler::deadlock::Method::Decomposed { .. }));
}
