//! The throughput bound of the examples (docs/analysis.md, "Throughput bound").

use ctool_compiler::compile_source;

fn bound(name: &str) -> ctool_program::ThroughputBound {
    let src = std::fs::read_to_string(format!("{}/../examples/{name}.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    compile_source(&src).unwrap().program.bound.expect("a bound")
}

#[test]
fn examples() {
    for name in ["radial", "track", "track-paper"] {
        let b = bound(name);
        eprintln!(
            "{name}: steady {:.2} first {:.2} 3600 s: {:.2}/h 1000 s: {:.2} limiting {:?}",
            b.steady_wafers_per_hour,
            b.first_done_s,
            b.wafers_per_hour_within(3600.0),
            b.wafers_within(1000.0),
            b.limiting
        );
        // Above the best schedules known (radial 101.0, track 310 wafers in the hour).
        let known = if name == "radial" { 101.0 } else { 310.0 };
        assert!(b.wafers_per_hour_within(3600.0) > known && b.steady_wafers_per_hour > known, "{name}");
        assert_eq!(b.wafers_within(b.first_done_s - 1e-6), 0.0);
    }
    let r = bound("radial");
    assert!((r.steady_wafers_per_hour - 117.07).abs() < 0.01);
    assert!((r.wafers_per_hour_within(3600.0) - 114.53).abs() < 0.01);
}

#[test]
fn mean_bound() {
    for name in ["radial", "track", "track-paper"] {
        let b = bound(name);
        assert!(b.mean.is_some(), "{name}: variation 10 % has a mean bound");
        for h in [1.0, 60.0, 139.0, 300.0, 1000.0, 3600.0, 36_000.0] {
            let m = b.mean_wafers_within(h).unwrap();
            assert!(m <= b.wafers_within(h) + 1e-9 && m >= 0.0, "{name} {h}");
        }
        // Above the best means measured (radial planner 101.0, track 310 wafers in the hour).
        let known = if name == "radial" { 101.0 } else { 310.0 };
        assert!(b.mean_wafers_per_hour_within(3600.0).unwrap() > known, "{name}");
    }
    let r = bound("radial");
    let m = r.mean.as_ref().unwrap();
    // Chamber2: two modules, 65 s mean draws + 2 handlings each: the module-group ceiling.
    assert!((m.steady_wafers_per_hour - 105.88).abs() < 0.01);
    assert!((r.mean_wafers_per_hour_within(3600.0).unwrap() - 103.77).abs() < 0.01);
    assert_eq!(r.mean_wafers_within(r.first_done_s - 1e-6), Some(0.0));
    // Without variation the bound is one.
    let src = std::fs::read_to_string(format!("{}/../examples/radial.ctool", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let b = compile_source(&src.replace("variation 10 %", "variation none")).unwrap().program.bound.unwrap();
    assert!(b.mean.is_none() && b.mean_wafers_within(3600.0).is_none());
    // ... and at v = 0 the mean computation gives the same lines: the
    // steady bound without variation equals the mean bound's.
    assert!((b.steady_wafers_per_hour - m.steady_wafers_per_hour).abs() < 0.01);
}
