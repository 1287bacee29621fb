//! Fixture-driven tests of the front end (parser, resolve pass, renderer,
//! formatter).
//!
//! * `fixtures/fail/*.ctool`: each file is a complete tool with exactly one
//!   mistake, described by its first line. It must be rejected; every error
//!   must carry a primary label and a help line; the rendered diagnostics
//!   are snapshotted (with the source) in `snapshots/fail/<stem>.snap`.
//!   `check-*` fixtures pass name resolution and fail a graph check
//!   (`ctool::check::*`).
//! * `fixtures/warn/*.ctool`: valid tools with a warning or advice, described
//!   by their first line. They must check without errors; every diagnostic
//!   must carry a primary label and a help line; the rendered diagnostics
//!   and the summary are snapshotted (with the source) in
//!   `snapshots/warn/<stem>.snap`.
//! * `fixtures/pass/*.ctool` and `../examples/*.ctool`: valid tools. Each must
//!   check without any diagnostic; the `ctoolc check` summary is snapshotted
//!   in `snapshots/pass/`; the formatter must round-trip (same AST, spans
//!   aside) and be idempotent.
//!
//! Both directories are enumerated automatically, in sorted order: a new
//! fixture only needs a file (and `INSTA_UPDATE=always` once for its
//! snapshot).

use ctool_grammar::ast::{self, Item, ModuleKind, ReachKind, SettingsKind, StartState};
use ctoolc::render::{render_all, Style};
use serde_json::Value;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

const HERE: &str = env!("CARGO_MANIFEST_DIR");

/// The `.ctool` files of a directory, sorted by name.
fn ctool_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ctool"))
        .collect();
    v.sort();
    v
}

fn fail_dir() -> PathBuf {
    Path::new(HERE).join("fixtures/fail")
}

fn warn_dir() -> PathBuf {
    Path::new(HERE).join("fixtures/warn")
}

fn pass_dir() -> PathBuf {
    Path::new(HERE).join("fixtures/pass")
}

fn examples_dir() -> PathBuf {
    Path::new(HERE).join("../examples")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

fn file_name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

/// Runs `f` for every file, collecting failures instead of stopping at the
/// first, so one run reports (and, with insta, writes `.snap.new` for)
/// every broken fixture.
fn for_each(files: &[PathBuf], f: impl Fn(&Path)) {
    let mut failed = Vec::new();
    for p in files {
        if catch_unwind(AssertUnwindSafe(|| f(p))).is_err() {
            failed.push(file_name(p));
        }
    }
    assert!(failed.is_empty(), "{} fixture(s) failed: {}", failed.len(), failed.join(", "));
}

const SEPARATOR: &str = "---------------------------------------- diagnostics ----------------------------------------";
const SUMMARY_SEPARATOR: &str =
    "------------------------------------------ summary ------------------------------------------";

/// Every diagnostic has one primary label with text and a help line, and
/// every label lies inside the source.
fn assert_well_formed(name: &str, src: &str, diags: &ctool_grammar::Diagnostics) {
    for d in diags.iter() {
        let primary: Vec<_> = d.labels.iter().filter(|l| l.primary).collect();
        assert_eq!(primary.len(), 1, "{name}: `{}` needs one primary label", d.code);
        assert!(d.help.as_deref().is_some_and(|h| !h.trim().is_empty()), "{name}: `{}` has no help line", d.code);
        assert!(!primary[0].message.trim().is_empty(), "{name}: the primary label of `{}` has no text", d.code);
        for l in &d.labels {
            assert!(
                l.span.start <= l.span.end
                    && l.span.end <= src.len()
                    && src.is_char_boundary(l.span.start)
                    && src.is_char_boundary(l.span.end),
                "{name}: `{}` has a label outside the source: {:?}",
                d.code,
                l.span
            );
        }
    }
}

// ------------------------------------------------------------------ fail

#[test]
fn fail_fixtures_are_rejected_with_good_diagnostics() {
    let files = ctool_files(&fail_dir());
    assert!(files.len() >= 28, "only {} fail fixtures", files.len());
    for_each(&files, |path| {
        let name = file_name(path);
        let src = read(path);
        assert!(src.starts_with("// "), "{name}: the first line must be a `//` comment saying what the mistake is");
        let out = ctoolc::check::check_source(&src);
        assert!(!out.ok(), "{name}: accepted, but it should be rejected");
        assert!(out.diagnostics.has_errors(), "{name}: rejected without an error diagnostic");

        // `syntax-*` fixtures give `ctool::syntax::*` errors, `resolve-*`
        // fixtures `ctool::resolve::*` errors, and so on.
        let family = format!("ctool::{}::", name.split('-').next().unwrap());
        assert!(
            out.diagnostics.iter().filter(|d| d.is_error()).all(|d| d.code.starts_with(&family)),
            "{name}: expected only `{family}*` errors, got {:?}",
            out.diagnostics.iter().map(|d| &d.code).collect::<Vec<_>>()
        );

        // Warnings given on the way must be as good as the errors.
        assert_well_formed(&name, &src, &out.diagnostics);

        let rendered = render_all(&out.diagnostics, &name, &src, Style::PLAIN);
        assert!(!rendered.contains('\u{1b}'), "{name}: the plain rendering contains ANSI escape codes");
        for d in out.diagnostics.iter() {
            assert!(rendered.contains(&d.code), "{name}: `{}` is not rendered", d.code);
        }

        let snapshot = format!("{src}{SEPARATOR}\n{rendered}");
        insta::with_settings!({
            snapshot_path => "snapshots/fail",
            prepend_module_to_snapshot => false,
            omit_expression => true,
            description => src.lines().next().unwrap_or_default().trim_start_matches("// "),
        }, {
            insta::assert_snapshot!(stem(path), snapshot);
        });
    });
}

/// The fail fixtures together produce every diagnostic code that a fixture
/// is required for.
#[test]
fn fail_fixtures_cover_the_diagnostic_codes() {
    let mut codes = std::collections::BTreeSet::new();
    for p in ctool_files(&fail_dir()) {
        let out = ctoolc::check::check_source(&read(&p));
        for d in out.diagnostics.iter() {
            codes.insert(d.code.clone());
        }
    }
    let want = [
        "ctool::syntax::unexpected",
        "ctool::syntax::bad-number",
        "ctool::syntax::unterminated-comment",
        "ctool::syntax::unterminated-string",
        "ctool::resolve::duplicate",
        "ctool::resolve::unknown-module",
        "ctool::resolve::empty-pattern",
        "ctool::resolve::bad-pattern",
        "ctool::resolve::no-such-arm",
        "ctool::resolve::unknown-robot",
        "ctool::resolve::missing-unit",
        "ctool::resolve::bad-unit",
        "ctool::resolve::bad-speed",
        "ctool::resolve::position-arity",
        "ctool::resolve::missing-position",
        "ctool::resolve::missing-process",
        "ctool::resolve::no-loadport",
        "ctool::resolve::many-loadports",
        "ctool::resolve::too-many-arms",
        "ctool::resolve::unknown-setting",
        "ctool::resolve::negative-weight",
        "ctool::resolve::no-such-step",
        "ctool::resolve::missing-recipe",
        "ctool::resolve::duplicate-attribute",
        "ctool::check::unserved-step",
        "ctool::check::recipe-too-short",
        "ctool::check::recipe-ends",
        "ctool::check::loadport-mid-recipe",
        "ctool::check::unreachable-module",
        "ctool::check::dead-end-module",
    ];
    let missing: Vec<_> = want.iter().filter(|c| !codes.contains(**c)).collect();
    assert!(missing.is_empty(), "no fail fixture produces {missing:?}");
}

/// Each `check-*` fixture makes exactly one mistake, so it gets exactly one
/// diagnostic: the graph checks must not report consequences of it.
#[test]
fn check_fixtures_give_one_diagnostic() {
    let files: Vec<PathBuf> =
        ctool_files(&fail_dir()).into_iter().filter(|p| file_name(p).starts_with("check-")).collect();
    assert!(files.len() >= 10, "only {} check-* fixtures", files.len());
    for_each(&files, |path| {
        let name = file_name(path);
        let src = read(path);
        assert!(ctool_compiler::check_source(&src).is_ok(), "{name}: rejected by name resolution");
        let out = ctoolc::check::check_source(&src);
        let codes: Vec<&str> = out.diagnostics.iter().map(|d| d.code.as_str()).collect();
        assert_eq!(codes.len(), 1, "{name}: expected one diagnostic, got {codes:?}");
    });
}

// ------------------------------------------------------------------ warn

#[test]
fn warn_fixtures_are_valid_with_good_warnings() {
    let files = ctool_files(&warn_dir());
    assert!(files.len() >= 6, "only {} warn fixtures", files.len());
    for_each(&files, |path| {
        let name = file_name(path);
        let src = read(path);
        assert!(src.starts_with("// "), "{name}: the first line must be a `//` comment saying what the warning is");
        let out = ctoolc::check::check_source(&src);
        let rendered = render_all(&out.diagnostics, &name, &src, Style::PLAIN);
        assert!(out.ok(), "{name} is rejected:\n{rendered}");
        assert!(!out.diagnostics.has_errors(), "{name}: valid but with errors:\n{rendered}");
        assert!(!out.diagnostics.is_empty(), "{name}: no warning or advice");
        assert_well_formed(&name, &src, &out.diagnostics);
        assert!(!rendered.contains('\u{1b}'), "{name}: the plain rendering contains ANSI escape codes");
        for d in out.diagnostics.iter() {
            assert!(rendered.contains(&d.code), "{name}: `{}` is not rendered", d.code);
        }
        let summary = ctoolc::check::summary_text(&ctoolc::check::summary(out.tool.as_ref().unwrap(), &src), &name);
        let snapshot = format!("{src}{SEPARATOR}\n{rendered}{SUMMARY_SEPARATOR}\n{summary}");
        insta::with_settings!({
            snapshot_path => "snapshots/warn",
            prepend_module_to_snapshot => false,
            omit_expression => true,
            description => src.lines().next().unwrap_or_default().trim_start_matches("// "),
        }, {
            insta::assert_snapshot!(stem(path), snapshot);
        });
    });
}

/// The warn fixtures together produce every warning and advice code.
#[test]
fn warn_fixtures_cover_the_warnings() {
    use ctool_grammar::Severity;
    let mut seen = std::collections::BTreeSet::new();
    for p in ctool_files(&warn_dir()) {
        for d in ctoolc::check::check_source(&read(&p)).diagnostics.iter() {
            seen.insert((d.code.clone(), d.severity));
        }
    }
    let want = [
        ("ctool::check::unused-action", Severity::Warning),
        ("ctool::check::unused-module", Severity::Warning),
        ("ctool::check::cycle", Severity::Warning),
        ("ctool::check::cycle", Severity::Advice),
        ("ctool::resolve::duplicate-target", Severity::Warning),
    ];
    let missing: Vec<_> = want.iter().filter(|(c, s)| !seen.contains(&(c.to_string(), *s))).collect();
    assert!(missing.is_empty(), "no warn fixture produces {missing:?}");
}

// ------------------------------------------------------------------ pass

/// True for a serialised [`ast::Span`]: `{"start": N, "end": N}`.
fn is_span(v: &Value) -> bool {
    v.as_object().is_some_and(|m| {
        m.len() == 2 && m.get("start").is_some_and(Value::is_u64) && m.get("end").is_some_and(Value::is_u64)
    })
}

/// Removes every object key named `span` or ending in `_span`, recursively,
/// and the unnamed spans of tuple variants (`ModuleAttr::At(Position, Span)`
/// serialises as `[position, {"start", "end"}]`).
fn strip_spans(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| k != "span" && !k.ends_with("_span"));
            m.values_mut().for_each(strip_spans);
        }
        Value::Array(a) => {
            a.retain(|x| !is_span(x));
            a.iter_mut().for_each(strip_spans);
        }
        _ => {}
    }
}

/// The path of the first difference between two JSON values, for messages.
fn first_difference(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                match y.get(k) {
                    Some(w) => {
                        if let Some(d) = first_difference(v, w, &format!("{path}.{k}")) {
                            return Some(d);
                        }
                    }
                    None => return Some(format!("{path}.{k}: missing after formatting")),
                }
            }
            y.keys().find(|k| !x.contains_key(*k)).map(|k| format!("{path}.{k}: new after formatting"))
        }
        (Value::Array(x), Value::Array(y)) => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                if let Some(d) = first_difference(v, w, &format!("{path}[{i}]")) {
                    return Some(d);
                }
            }
            (x.len() != y.len()).then(|| format!("{path}: {} vs {} elements", x.len(), y.len()))
        }
        _ => (a != b).then(|| format!("{path}: {a} became {b}")),
    }
}

fn ast_without_spans(f: &ast::File) -> Value {
    let mut v = serde_json::to_value(f).expect("the AST serialises");
    strip_spans(&mut v);
    v
}

/// The valid tools: pass fixtures first, then the examples; each with its
/// snapshot name.
fn valid_files() -> Vec<(String, PathBuf)> {
    let mut v: Vec<(String, PathBuf)> = ctool_files(&pass_dir()).into_iter().map(|p| (stem(&p), p)).collect();
    v.extend(ctool_files(&examples_dir()).into_iter().map(|p| (format!("example-{}", stem(&p)), p)));
    v
}

#[test]
fn pass_fixtures_and_examples_are_valid() {
    assert!(ctool_files(&pass_dir()).len() >= 6, "fewer than 6 pass fixtures");
    assert!(ctool_files(&examples_dir()).len() >= 3, "examples/ is missing files");
    let files = valid_files();
    let paths: Vec<PathBuf> = files.iter().map(|(_, p)| p.clone()).collect();
    for_each(&paths, |path| {
        let (snap, _) = files.iter().find(|(_, p)| p == path).unwrap();
        let name = file_name(path);
        let src = read(path);
        let out = ctoolc::check::check_source(&src);
        let rendered = render_all(&out.diagnostics, &name, &src, Style::PLAIN);
        assert!(out.ok(), "{name} is rejected:\n{rendered}");
        // Advice (such as the cycles of a re-entrant recipe) is expected;
        // a warning means the fixture itself is sloppy.
        assert!(
            out.diagnostics.iter().all(|d| d.severity == ctool_grammar::Severity::Advice),
            "{name} is valid but has warnings:\n{rendered}"
        );
        assert_well_formed(&name, &src, &out.diagnostics);
        let tool = out.tool.as_ref().unwrap();
        let mut text = ctoolc::check::summary_text(&ctoolc::check::summary(tool, &src), &name);
        // One line per advice, so that a change in the checks shows up here
        // without the full rendering.
        for d in out.diagnostics.iter() {
            text.push_str(&format!("  advice {}: {}\n", d.code, d.message));
        }
        insta::with_settings!({
            snapshot_path => "snapshots/pass",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!(snap.as_str(), text);
        });
    });
}

#[test]
fn formatter_round_trips_and_is_idempotent() {
    let files = valid_files();
    let mut paths: Vec<PathBuf> = files.iter().map(|(_, p)| p.clone()).collect();
    paths.extend(ctool_files(&warn_dir()));
    for_each(&paths, |path| {
        let name = file_name(path);
        let src = read(path);
        let file = ctool_grammar::parse(&src).unwrap_or_else(|d| panic!("{name}: {d}"));
        let once = ctool_grammar::format(&file, &src);
        let reparsed = ctool_grammar::parse(&once).unwrap_or_else(|d| {
            panic!("{name}: the formatted text does not parse:\n{}\n{once}", render_all(&d, &name, &once, Style::PLAIN))
        });
        let (a, b) = (ast_without_spans(&file), ast_without_spans(&reparsed));
        if let Some(d) = first_difference(&a, &b, "file") {
            panic!("{name}: the formatted text parses to another AST ({d}):\n{once}");
        }
        let twice = ctool_grammar::format(&reparsed, &once);
        assert!(once == twice, "{name}: formatting is not idempotent\n--- once\n{once}\n--- twice\n{twice}");
        // The formatted tool still checks, with the same actions.
        let a = ctoolc::check::check_source(&src);
        let b = ctoolc::check::check_source(&once);
        assert!(b.ok(), "{name}: the formatted text no longer checks");
        assert_eq!(
            a.tool.as_ref().map(|t| t.actions.len()),
            b.tool.as_ref().map(|t| t.actions.len()),
            "{name}: formatting changed the number of actions"
        );
    });
}

#[test]
fn examples_are_formatted() {
    for path in ctool_files(&examples_dir()) {
        let src = read(&path);
        let file = ctool_grammar::parse(&src).unwrap();
        assert!(
            ctool_grammar::format(&file, &src) == src,
            "{} is not in the canonical format (run `ctoolc fmt --write`)",
            path.display()
        );
    }
}

/// The actions per robot of a valid file.
fn actions_per_robot(path: &Path) -> (Vec<(String, usize)>, usize) {
    let src = read(path);
    let out = ctoolc::check::check_source(&src);
    let tool = out.tool.as_ref().expect("valid");
    let s = ctoolc::check::summary(tool, &src);
    (s.robots.iter().map(|r| (r.name.clone(), r.actions)).collect(), s.actions)
}

fn owned(v: &[(&str, usize)]) -> Vec<(String, usize)> {
    v.iter().map(|(n, a)| (n.to_string(), *a)).collect()
}

#[test]
fn radial_has_the_reference_action_counts() {
    let (robots, total) = actions_per_robot(&examples_dir().join("radial.ctool"));
    assert_eq!(robots, owned(&[("ATM", 8), ("VTM", 27)]));
    assert_eq!(total, 35);
}

#[test]
fn track_has_the_reference_action_counts() {
    let want = owned(&[
        ("IDX", 30),
        ("MLR", 31),
        ("MUR", 25),
        ("MTR1", 25),
        ("MTR2", 33),
        ("MTR3", 33),
        ("MTR4", 33),
        ("ILR", 49),
        ("IUR", 43),
    ]);
    for f in ["track.ctool", "track-paper.ctool"] {
        let (robots, total) = actions_per_robot(&examples_dir().join(f));
        assert_eq!(robots, want, "{f}");
        assert_eq!(total, 302, "{f}");
    }
}

/// The pass fixtures together use every construct of the grammar.
#[test]
fn pass_fixtures_cover_the_grammar() {
    let mut seen = std::collections::BTreeSet::<&'static str>::new();
    for path in ctool_files(&pass_dir()) {
        let src = read(&path);
        let file = ctool_grammar::parse(&src).unwrap();
        let scan = ctool_grammar::lex::scan(&src).unwrap();
        for c in &scan.comments {
            seen.insert(if c.block { "block comment" } else { "line comment" });
        }
        let mut module_steps = std::collections::HashMap::<String, usize>::new();
        for item in &file.tool.items {
            match item {
                Item::Handling(_) => {
                    seen.insert("handling");
                }
                Item::Variation(v) => {
                    seen.insert(if v.value.is_some() { "variation %" } else { "variation none" });
                }
                Item::Start(s) => {
                    seen.insert(match s.state {
                        StartState::Empty => "start empty",
                        StartState::Full => "start full",
                    });
                }
                Item::Module(m) => {
                    seen.insert(match m.kind {
                        ModuleKind::LoadPort => "loadport",
                        ModuleKind::Airlock => "airlock",
                        ModuleKind::Process => "module",
                        ModuleKind::Buffer => "buffer",
                    });
                    for a in &m.attrs {
                        if let ast::ModuleAttr::Wafers(..) = a {
                            seen.insert("wafers");
                        }
                    }
                }
                Item::Robot(r) => {
                    for c in &r.reach {
                        seen.insert(match (c.kind, c.arms.is_some()) {
                            (ReachKind::Pick, true) => "pick arm",
                            (ReachKind::Pick, false) => "pick without arms",
                            (ReachKind::Place, true) => "place arm",
                            (ReachKind::Place, false) => "place without arms",
                            (ReachKind::Move, _) => "move",
                            (ReachKind::Noop, _) => "noop",
                        });
                    }
                }
                Item::Mix(m) => {
                    seen.insert("mix");
                    if m.entries.iter().any(|e| e.1.is_some()) {
                        seen.insert("mix count");
                    }
                }
                Item::Recipe(r) => {
                    if r.name.is_some() {
                        seen.insert("named recipe");
                    }
                    for s in &r.steps {
                        if s.bracketed {
                            seen.insert("bracketed step");
                        }
                        if s.patterns.iter().any(|p| p.is_pattern()) {
                            seen.insert("wildcard");
                        }
                        for p in &s.patterns {
                            *module_steps.entry(p.text.clone()).or_default() += 1;
                        }
                    }
                }
                Item::Deadlock(d) => {
                    seen.insert(if d.label.is_some() { "deadlock with label" } else { "deadlock without label" });
                    for c in &d.clauses {
                        seen.insert(match c {
                            ast::DeadlockClause::Holding(..) => "holding",
                            ast::DeadlockClause::Full(..) => "full",
                            ast::DeadlockClause::Step(..) => "step",
                            ast::DeadlockClause::Empty(..) => "empty clause",
                            ast::DeadlockClause::Carrying(..) => "carrying",
                        });
                    }
                }
                Item::DeadlockAuto(_) => {
                    seen.insert("deadlock auto");
                }
                Item::Settings(b) => {
                    seen.insert(match b.kind {
                        SettingsKind::Run => "run",
                        SettingsKind::Reward => "reward",
                        SettingsKind::Padding => "padding",
                        SettingsKind::Options => "options",
                    });
                }
            }
        }
        // Re-entrant: a group other than the load port in two steps.
        let checked = ctool_compiler::check_source(&src).unwrap();
        if checked
            .tool
            .modules
            .iter()
            .any(|m| m.kind != ctool_compiler::model::ModuleKind::LoadPort && m.steps.len() > 1)
        {
            seen.insert("re-entrant recipe");
        }
        for w in ["ms", "min", "m/s", "mm/s", "%", "s"] {
            if unit_used(&file, w) {
                seen.insert(match w {
                    "ms" => "unit ms",
                    "min" => "unit min",
                    "m/s" => "unit m/s",
                    "mm/s" => "unit mm/s",
                    "%" => "unit %",
                    _ => "unit s",
                });
            }
        }
    }
    let want = [
        "block comment",
        "line comment",
        "handling",
        "variation %",
        "variation none",
        "start empty",
        "start full",
        "loadport",
        "airlock",
        "module",
        "buffer",
        "wafers",
        "pick arm",
        "pick without arms",
        "place arm",
        "place without arms",
        "move",
        "noop",
        "bracketed step",
        "wildcard",
        "re-entrant recipe",
        "deadlock with label",
        "deadlock without label",
        "deadlock auto",
        "holding",
        "full",
        "step",
        "empty clause",
        "carrying",
        "run",
        "reward",
        "padding",
        "options",
        "unit ms",
        "unit min",
        "unit m/s",
        "unit mm/s",
        "unit %",
        "unit s",
    ];
    let missing: Vec<_> = want.iter().filter(|w| !seen.contains(**w)).collect();
    assert!(missing.is_empty(), "no pass fixture uses {missing:?}");
}

/// True when some quantity of the file carries `unit`.
fn unit_used(file: &ast::File, unit: &str) -> bool {
    let mut v = serde_json::to_value(file).unwrap();
    strip_spans(&mut v);
    fn walk(v: &Value, unit: &str) -> bool {
        match v {
            Value::Object(m) => {
                m.get("unit").and_then(|u| u.get("text")).is_some_and(|t| t == unit)
                    || m.values().any(|x| walk(x, unit))
            }
            Value::Array(a) => a.iter().any(|x| walk(x, unit)),
            _ => false,
        }
    }
    walk(&v, unit)
}

/// An explicit `noop` keeps its place in the action order; without one the
/// no-op comes first.
#[test]
fn explicit_noop_keeps_its_place() {
    use ctool_compiler::model::Command;
    let src = read(&pass_dir().join("explicit-noop.ctool"));
    let tool = ctool_compiler::check_source(&src).unwrap().tool;
    let noop_at = |robot: &str| {
        let r = tool.robots.iter().find(|r| r.name == robot).unwrap();
        let acts = &tool.actions[r.actions.clone()];
        assert_eq!(acts.iter().filter(|a| a.command == Command::NoOp).count(), 1);
        acts.iter().position(|a| a.command == Command::NoOp).unwrap()
    };
    // Front: 2 picks, 3 places, 3 moves, then `noop`.
    assert_eq!(noop_at("Front"), 8);
    // Back: `pick arm 2 from A.*` (2 actions), then `noop`.
    assert_eq!(noop_at("Back"), 2);

    let src = read(&pass_dir().join("minimal.ctool"));
    let tool = ctool_compiler::check_source(&src).unwrap().tool;
    assert_eq!(tool.actions[0].command, Command::NoOp);
}

/// A re-entrant recipe records both steps on the modules it revisits.
#[test]
fn reentrant_recipe_records_every_step() {
    let src = read(&pass_dir().join("bracketed-reentrant.ctool"));
    let tool = ctool_compiler::check_source(&src).unwrap().tool;
    let steps = |name: &str| tool.modules.iter().find(|m| m.name == name).unwrap().steps.clone();
    assert_eq!(steps("PM.1"), vec![3, 5]);
    assert_eq!(steps("PM.2"), vec![3, 5]);
    assert_eq!(steps("Etch"), vec![3]);
    assert_eq!(steps("LL.A"), vec![2, 6]);
    assert_eq!(steps("LP"), vec![1, 7]);
}

/// Windows line endings change nothing but the spans: every valid tool stays
/// valid with the same actions, every fail and warn fixture gives the same
/// codes.
#[test]
fn crlf_line_endings_give_the_same_results() {
    let crlf = |s: &str| s.replace("\r\n", "\n").replace('\n', "\r\n");
    for (_, path) in valid_files() {
        let src = read(&path);
        let a = ctoolc::check::check_source(&src);
        let b = ctoolc::check::check_source(&crlf(&src));
        assert!(b.ok(), "{} with CRLF is rejected", path.display());
        assert_eq!(a.tool.map(|t| t.actions.len()), b.tool.map(|t| t.actions.len()), "{}", path.display());
    }
    let mut files = ctool_files(&fail_dir());
    files.extend(ctool_files(&warn_dir()));
    for path in files {
        let src = read(&path);
        let codes =
            |s: &str| ctoolc::check::check_source(s).diagnostics.iter().map(|d| d.code.clone()).collect::<Vec<_>>();
        assert_eq!(codes(&src), codes(&crlf(&src)), "{}", path.display());
    }
}

/// Every snapshot belongs to a fixture (insta never deletes the snapshot of
/// a renamed or removed fixture).
#[test]
fn no_orphan_snapshots() {
    let names = |dir: &str| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(Path::new(HERE).join(dir))
            .map(|rd| {
                rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(".snap"))
                    .map(|n| n.trim_end_matches(".snap").to_string())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let fail: Vec<String> = ctool_files(&fail_dir()).iter().map(|p| stem(p)).collect();
    let pass: Vec<String> = valid_files().into_iter().map(|(n, _)| n).collect();
    let warn: Vec<String> = ctool_files(&warn_dir()).iter().map(|p| stem(p)).collect();
    let orphans: Vec<String> = names("snapshots/fail")
        .into_iter()
        .filter(|n| !fail.contains(n))
        .map(|n| format!("snapshots/fail/{n}.snap"))
        .chain(
            names("snapshots/pass")
                .into_iter()
                .filter(|n| !pass.contains(n))
                .map(|n| format!("snapshots/pass/{n}.snap")),
        )
        .chain(
            names("snapshots/warn")
                .into_iter()
                .filter(|n| !warn.contains(n))
                .map(|n| format!("snapshots/warn/{n}.snap")),
        )
        .collect();
    assert!(orphans.is_empty(), "snapshots without a fixture (delete them): {orphans:?}");
}
