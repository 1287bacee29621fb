//! The deadlock analysis engines: symmetry classes, the state-count
//! estimate, and the two engines cross-checked against each other on every
//! deadlock fixture (the decomposition may fail to prove a tool that the
//! explicit search proves, but it must never prove one that can deadlock).

use ctool_compiler::deadlock::model::Setup;
use ctool_compiler::deadlock::{analyse, estimate, Method, Options};

fn root(rel: &str) -> String {
    format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn compile(rel: &str) -> (String, ctool_compiler::Compiled) {
    let src = std::fs::read_to_string(root(rel)).unwrap();
    let c = ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{rel}: {d:#?}"));
    (src, c)
}

#[test]
fn track_modules_are_interchangeable_only_within_a_floor() {
    let (_, c) = compile("examples/track.ctool");
    let s = Setup::new(&c.tool, &c.program);
    let names: Vec<Vec<&str>> =
        s.classes.iter().map(|cl| cl.iter().map(|&m| c.tool.modules[m].name.as_str()).collect()).collect();
    assert!(names.contains(&vec!["UnitA.2_1", "UnitA.2_2"]), "{names:?}");
    assert!(names.contains(&vec!["UnitA.3_1", "UnitA.3_2"]), "{names:?}");
    assert!(!names.iter().any(|n| n.contains(&"UnitA.2_1") && n.contains(&"UnitA.3_1")), "{names:?}");
    assert!(names.iter().any(|n| n.len() == 10 && n[0] == "UnitE.1"), "{names:?}");
    assert_eq!(s.classes.len(), 17);
    // Far too many global states for an explicit search.
    assert!(estimate(&c.program, &s) > 1_000_000_000);
    let (_, r) = compile("examples/radial.ctool");
    let s = Setup::new(&r.tool, &r.program);
    assert_eq!(s.classes.len(), 2);
    assert!(estimate(&r.program, &s) < 100_000);
}

#[test]
fn a_pattern_on_one_module_breaks_its_class() {
    let src = std::fs::read_to_string(root("tests/fixtures/deadlock/free-pipeline.ctool")).unwrap();
    let patched = src.replace(
        "    recipe LP -> A.* -> B.* -> LP\n",
        "    recipe LP -> A.* -> B.* -> LP\n    deadlock { holding R2.1, R2.2 full B.1 step 2 }\n",
    );
    let c = ctool_compiler::compile_source(&patched).unwrap();
    let s = Setup::new(&c.tool, &c.program);
    let names: Vec<Vec<&str>> =
        s.classes.iter().map(|cl| cl.iter().map(|&m| c.tool.modules[m].name.as_str()).collect()).collect();
    assert_eq!(names, [vec!["A.1", "A.2"], vec!["B.2", "B.3"]]);
}

#[test]
fn decomposition_never_proves_what_the_explicit_search_refutes() {
    let mut files: Vec<String> = std::fs::read_dir(root("tests/fixtures/deadlock"))
        .unwrap()
        .map(|e| format!("tests/fixtures/deadlock/{}", e.unwrap().file_name().to_string_lossy()))
        .filter(|f| f.ends_with(".ctool"))
        .collect();
    files.sort();
    files.extend(["examples/radial.ctool".to_string(), "tests/fixtures/pass/minimal.ctool".into()]);
    let mut agree = 0;
    for f in &files {
        let (src, c) = compile(f);
        let ex = analyse(&c.tool, &c.program, &src, &Options::default());
        if !matches!(ex.method, Method::Explicit { .. }) {
            continue;
        }
        let dec = analyse(&c.tool, &c.program, &src, &Options { force_decomposition: true, ..Options::default() });
        assert!(matches!(dec.method, Method::Decomposed { .. }), "{f}");
        if dec.proved {
            assert!(ex.proved, "{f}: the decomposition proves a tool the explicit search refutes");
        }
        if !ex.deadlocks.is_empty() {
            assert!(!dec.proved, "{f}");
        }
        agree += (dec.proved == ex.proved) as usize;
    }
    assert!(agree >= 8, "the engines agree on only {agree} tools");
}
