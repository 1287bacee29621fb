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
