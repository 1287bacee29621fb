//! Snapshot tests of what `ctoolc compile` emits for the examples: the
//! action table (`--emit actions`), the mask bytecode disassembly
//! (`--emit bytecode`), the program JSON (`--emit program`, the default
//! output) and the throughput ceiling that `ctoolc check` prints.
//!
//! A change to the compiler that moves an action, an instruction or a byte
//! of the program shows up here as a snapshot diff (`snapshots/emit/`).

use std::path::{Path, PathBuf};

const HERE: &str = env!("CARGO_MANIFEST_DIR");

/// `examples/*.ctool`, sorted by name.
fn examples() -> Vec<PathBuf> {
    let dir = Path::new(HERE).join("../examples");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ctool"))
        .collect();
    v.sort();
    assert!(v.len() >= 3, "examples/ is missing files: {v:?}");
    v
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

/// The compiled example and the name the dumps show (as `ctoolc` run from
/// the workspace root would: `examples/radial.ctool`).
fn compile(path: &Path) -> (ctool_compiler::Compiled, String) {
    let src = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let name = format!("examples/{}", path.file_name().unwrap().to_string_lossy());
    let out = ctoolc::check::check_source(&src);
    let compiled = out.compiled.unwrap_or_else(|| panic!("{name} does not compile"));
    (compiled, name)
}

/// Snapshots `text` as `snapshots/emit/<name>.snap`.
fn snapshot(name: &str, description: &str, text: &str) {
    insta::with_settings!({
        snapshot_path => "snapshots/emit",
        prepend_module_to_snapshot => false,
        omit_expression => true,
        description => description,
    }, {
        insta::assert_snapshot!(name, text);
    });
}

#[test]
fn action_tables() {
    for path in examples() {
        let (c, name) = compile(&path);
        let text = ctoolc::dump::actions(&c.program, &name);
        assert_eq!(text.lines().filter(|l| !l.starts_with(';')).count(), c.program.actions.len() + 1, "{name}");
        snapshot(&format!("{}-actions", stem(&path)), &format!("ctoolc compile {name} --emit actions"), &text);
    }
}

#[test]
fn bytecode_disassembly() {
    for path in examples() {
        let (c, name) = compile(&path);
        let text = ctoolc::dump::bytecode(&c.program, &name);
        for a in 0..c.program.actions.len() {
            assert!(text.contains(&format!("\naction {a}: ")), "{name}: action {a} is not disassembled");
        }
        snapshot(&format!("{}-bytecode", stem(&path)), &format!("ctoolc compile {name} --emit bytecode"), &text);
    }
}

#[test]
fn program_json() {
    for path in examples() {
        let (c, name) = compile(&path);
        let json = c.program.to_json();
        // What is written is what is read back, hash included.
        let back = ctool_compiler::Program::from_json(&json).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        assert_eq!(back.to_json(), json, "{name}: the program does not round-trip");
        snapshot(&format!("{}-program", stem(&path)), &format!("ctoolc compile {name} --emit program"), &json);
    }
}

#[test]
fn throughput_ceilings() {
    for path in examples() {
        let (c, name) = compile(&path);
        let text = ctoolc::check::ceiling_text(&c.ceiling);
        snapshot(&format!("{}-ceiling", stem(&path)), &format!("the throughput ceiling of {name}"), &text);
    }
}

/// Every snapshot belongs to an example and a dump.
#[test]
fn no_orphan_snapshots() {
    let dir = Path::new(HERE).join("snapshots/emit");
    let want: Vec<String> = examples()
        .iter()
        .flat_map(|p| ["actions", "bytecode", "program", "ceiling"].map(|k| format!("{}-{k}.snap", stem(p))))
        .collect();
    let orphans: Vec<String> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".snap") && !want.contains(n))
                .collect()
        })
        .unwrap_or_default();
    assert!(orphans.is_empty(), "snapshots without an example (delete them): {orphans:?}");
}

/// `examples/programs/<name>.program.json` (read by the runtime's and the
/// trainer's examples and benchmarks, which do not depend on the compiler)
/// is exactly what `ctoolc compile examples/<name>.ctool` writes.
/// Regenerate with `ctoolc compile examples/NAME.ctool -o examples/programs/NAME.program.json`.
#[test]
fn compiled_example_programs_are_current() {
    for path in examples() {
        let (compiled, name) = compile(&path);
        let file = Path::new(HERE).join(format!("../examples/programs/{}.program.json", stem(&path)));
        let stored = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
        assert!(
            stored == compiled.program.to_json() + "\n",
            "{} is stale: run `ctoolc compile {name} -o examples/programs/{}.program.json`",
            file.display(),
            stem(&path)
        );
    }
}

/// The programs in `runtime/tests/data/` (the runtime's own tests,
/// `runtime/tests/masks.rs`, `policies.rs` and `decisions.rs`, need a
/// program with the pair rule, one with step-restricted deadlock guards,
/// small tools where a baseline's best decision is known, and radial with
/// free selection, and do not depend on the compiler) are what the
/// compiler makes of their `.ctool` files: `ctoolc compile` for those that
/// pass every check, `compile_source` (no deadlock analysis) for the small
/// tools that can deadlock by design (the baselines must avoid it).
/// `CTOOL_BLESS=1 cargo test -p ctool-tests --test integration emit::` rewrites them.
#[test]
fn runtime_test_programs_are_current() {
    let full = ["pair-actions", "reentrant-steps", "radial-free"];
    let small = ["preposition", "swap", "minimal"];
    for stem in full.iter().chain(&small) {
        let path = Path::new(HERE).join(format!("../runtime/tests/data/{stem}.ctool"));
        let program = if full.contains(stem) {
            compile(&path).0.program
        } else {
            let src = std::fs::read_to_string(&path).unwrap();
            ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{stem}: {d:#?}")).program
        };
        let file = Path::new(HERE).join(format!("../runtime/tests/data/{stem}.program.json"));
        if std::env::var_os("CTOOL_BLESS").is_some() {
            std::fs::write(&file, program.to_json() + "\n").unwrap();
        }
        let stored = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
        assert!(
            stored == program.to_json() + "\n",
            "{} is stale: run `CTOOL_BLESS=1 cargo test -p ctool-tests --test integration emit::`",
            file.display()
        );
    }
}
