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
        for l in &b.lines {
            eprintln!(
                "  {} {:.3}/h int {:.2} from {:.1} init {}",
                l.label,
                l.per_second * 3600.0,
                l.intercept,
                l.valid_from_s,
                l.initial.iter().map(|c| c[1]).sum::<f64>()
            );
        }
    }
}
