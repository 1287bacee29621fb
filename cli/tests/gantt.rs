//! Gantt charts, training curves and the run report: snapshot tests of the
//! SVG of a tiny hand-written log, every event drawn as a bar, statistics
//! equal to the runtime's, and the `gantt`, `plot` and `report` commands.

use ctoolc::chart::{self as gantt, BarKind, Chart, RenderOptions, NO_EVENT};
use ctoolc::plot::{self, PlotOptions};
use ctoolc::report::{self, ReportOptions};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

fn tiny() -> String {
    std::fs::read_to_string(Path::new(DATA).join("gantt/tiny.jsonl")).unwrap()
}

fn tiny_chart() -> (gantt::Log, Chart) {
    let log = gantt::parse_log(&tiny()).expect("the fixture parses");
    let chart = gantt::build(&log);
    (log, chart)
}

/// Every event of `log` is the start or end of at least one bar.
fn assert_every_event_drawn(log: &gantt::Log, chart: &Chart) {
    let mut seen = vec![false; log.events.len()];
    for b in &chart.bars {
        for &e in &b.src {
            if e != NO_EVENT {
                seen[e as usize] = true;
            }
        }
    }
    let missing: Vec<_> = seen.iter().enumerate().filter(|(_, s)| !**s).map(|(k, _)| log.events[k]).collect();
    assert!(missing.is_empty(), "events without a bar: {missing:#?}");
}

/// The `<rect>` bars of an SVG (the legend's swatches excluded).
fn svg_bars(svg: &str) -> usize {
    let start = svg.find("<g class=\"bars\">").expect("a bars group");
    let end = start + svg[start..].find("</g>").expect("closed");
    svg[start..end].matches("<rect class=\"bar ").count()
}

#[test]
fn tiny_log_model() {
    let (log, c) = tiny_chart();
    assert_eq!(log.events.len(), 24);
    assert_eq!(c.handling, 1.0);
    // Rows: AL (step 2), C.1, C.2 (step 3), BUF (step 4), ATM arm 1, VTM arms 1-2.
    let labels: Vec<&str> = c.rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["AL", "C.1", "C.2", "BUF", "arm 1", "arm 1", "arm 2"]);
    let groups: Vec<(&str, &str)> = c.groups.iter().map(|g| (g.heading.as_str(), g.name.as_str())).collect();
    assert_eq!(groups, [("step 2", "AL"), ("step 3", "C.*"), ("step 4", "BUF"), ("ATM", ""), ("VTM", "")]);
    let count = |k: BarKind| c.bars.iter().filter(|b| b.kind == k).count();
    assert_eq!(count(BarKind::Process), 2);
    assert_eq!(count(BarKind::Pump), 1);
    // AL 15-17, C.2 from the start (0-22), BUF 25-27.5, C.1 39.5-end (open).
    assert_eq!(count(BarKind::Waiting), 4);
    assert_eq!(count(BarKind::Move), 1);
    // The VTM's last pick is in flight at the end: travelling, not yet handling.
    assert_eq!(count(BarKind::Pick), 4);
    assert_eq!(count(BarKind::Place), 4);
    // The VTM's pick at AL was issued at the target: pure handling, no travel.
    assert_eq!(count(BarKind::Travel), 8);
    assert_eq!(count(BarKind::Carry), 4);
    let initial: Vec<_> = c.bars.iter().filter(|b| b.initial).collect();
    assert_eq!(initial.len(), 1);
    assert_eq!((initial[0].t0, initial[0].t1, initial[0].wafer), (0.0, 22.0, 9));
    // The move covers both arm rows of the VTM.
    let mv = c.bars.iter().find(|b| b.kind == BarKind::Move).unwrap();
    assert_eq!((mv.row, mv.span), (5, 2));
    // Travel then handling: the last `handling` seconds of the issue.
    let place_al: Vec<_> = c.bars.iter().filter(|b| b.module == 1 && b.row == 4 && b.kind != BarKind::Carry).collect();
    assert_eq!(
        place_al.iter().map(|b| (b.kind, b.t0, b.t1)).collect::<Vec<_>>(),
        [(BarKind::Travel, 2.0, 4.0), (BarKind::Place, 4.0, 5.0)]
    );
    // The action in flight at the end is clipped to it.
    let open: Vec<_> = c.bars.iter().filter(|b| b.open && b.row == 5).collect();
    assert!(open.iter().all(|b| b.t1 <= 40.5), "{open:?}");

    let s = &c.stats;
    assert_eq!(s.wafers, 1);
    assert_eq!(s.upeh, 90.0);
    assert_eq!(s.t_end, 40.5);
    let g: Vec<(u32, f64, f64)> = s.groups.iter().map(|g| (g.step, g.utilisation, g.blocking_s)).collect();
    assert_eq!(g, [(2, 18.0 / 40.5, 2.0), (3, 20.0 / 40.5 / 2.0, 22.0 + 1.0), (4, 0.0, 2.5)]);
    let r: Vec<(f64, f64, u32)> = s.robots.iter().map(|r| (r.travel_s, r.handling_s, r.transfers)).collect();
    // ATM: travel 1 + 2 + 1.5 + 2, handling 4 x 1. VTM: move 2 + travel 1.5 + 1 + 2 + 0.5 (in flight,
    // clipped), handling 4 x 1.
    assert_eq!(r, [(6.5, 4.0, 4), (7.0, 4.0, 4)]);
}

#[test]
fn every_event_is_a_bar() {
    let (log, c) = tiny_chart();
    assert_every_event_drawn(&log, &c);
    // ... and every bar is drawn in a window covering the run.
    let svg = gantt::svg(&c, &RenderOptions { to: Some(1e9), ..Default::default() });
    assert_eq!(svg_bars(&svg), c.bars.len());
}

#[test]
fn every_event_is_a_bar_in_simulated_logs() {
    for (spec, policy) in [("examples/radial.ctool", "greedy"), ("examples/track.ctool", "paper-track")] {
        let src = std::fs::read_to_string(Path::new(ROOT).join(spec)).unwrap();
        let program = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
        let o = ReportOptions { seeds: 1, horizon: 900.0, ..Default::default() };
        let e = report::evaluate_baseline(&program, policy, &o).unwrap();
        let log = gantt::parse_log(&e.log).unwrap();
        let c = gantt::build(&log);
        assert!(log.events.len() > 500, "{spec}: {} events", log.events.len());
        assert_every_event_drawn(&log, &c);
        let svg = gantt::svg(&c, &RenderOptions { to: Some(1e9), ..Default::default() });
        assert_eq!(svg_bars(&svg), c.bars.len(), "{spec}");
    }
}

#[test]
fn statistics_equal_the_runtimes() {
    for (spec, policy) in [("examples/radial.ctool", "greedy"), ("examples/track.ctool", "greedy")] {
        let src = std::fs::read_to_string(Path::new(ROOT).join(spec)).unwrap();
        let program = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
        let o = ReportOptions { seeds: 1, horizon: 1200.0, ..Default::default() };
        let e = report::evaluate_baseline(&program, policy, &o).unwrap();
        let ep = &e.episodes[0];
        let c = gantt::build(&gantt::parse_log(&e.log).unwrap());
        assert_eq!(c.stats.wafers, ep.wafers);
        assert!((c.stats.upeh - ep.upeh).abs() < 1e-9);
        for (m, (&a, &b)) in c.stats.module_busy.iter().zip(&ep.module_busy).enumerate() {
            assert!((a - b).abs() < 1e-6, "{spec}: module {m} busy {a} vs the runtime's {b}");
        }
        for (r, (s, &b)) in c.stats.robots.iter().zip(&ep.robot_busy).enumerate() {
            assert!((s.utilisation - b).abs() < 1e-6, "{spec}: robot {r} busy {} vs the runtime's {b}", s.utilisation);
        }
    }
}

#[test]
fn handling_from_the_events_when_the_header_lacks_it() {
    let text = tiny().replacen(",\"handling\":1.0", "", 1);
    let log = gantt::parse_log(&text).unwrap();
    assert_eq!(log.header.handling, None);
    // The VTM's pick at AL, issued at the target, took exactly the handling time.
    assert_eq!(gantt::handling_time(&log), 1.0);
}

#[test]
fn svg_snapshot() {
    let (_, c) = tiny_chart();
    insta::assert_snapshot!("tiny_svg", gantt::svg(&c, &RenderOptions::default()));
}

#[test]
fn zoomed_svg_snapshot() {
    let (_, c) = tiny_chart();
    let o = RenderOptions { from: 14.0, to: Some(24.0), width: 600.0, stats: false, ..Default::default() };
    insta::assert_snapshot!("tiny_svg_14_24", gantt::svg(&c, &o));
}

#[test]
fn html_is_self_contained() {
    let (_, c) = tiny_chart();
    let h = gantt::html(&c, &RenderOptions::default());
    assert!(h.starts_with("<!DOCTYPE html>"));
    assert!(
        !h.contains("http://")
            || h.matches("http://").count() == h.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
    );
    assert!(!h.contains("https://"));
    assert!(!h.contains("<script src"));
    assert!(!h.contains("<link"));
    // Wafer IDs on hover.
    assert!(h.contains("<title>C.1 · wafer 1 · processing 19.5–39.5 s (20.0 s)</title>"), "{h}");
    assert!(h.contains("data-w=\"9\""));
}

#[test]
fn stats_snapshot() {
    let (_, c) = tiny_chart();
    insta::assert_snapshot!("tiny_stats", serde_json::to_string_pretty(&c.stats).unwrap());
}

#[test]
fn broken_logs_are_reported_with_their_line() {
    let mut lines: Vec<String> = tiny().lines().map(String::from).collect();
    lines[3] = lines[3].replace("\"AL\"", "\"Nowhere\"");
    let e = gantt::parse_log(&lines.join("\n")).unwrap_err();
    assert_eq!(e.line, 4);
    assert!(e.message.contains("unknown module `Nowhere`"), "{e}");
    let e = gantt::parse_log(
        "{\"format\":\"other/2\",\"tool\":\"x\",\"horizon\":1,\"modules\":[],\"robots\":[],\"recipe\":[]}",
    )
    .unwrap_err();
    assert!(e.message.contains("other/2"), "{e}");
}

fn runs(name: &str) -> PathBuf {
    Path::new(DATA).join("runs").join(name)
}

#[test]
fn curves_of_one_run_and_of_seeds() {
    let one = plot::experiments(&[runs("demo")]).unwrap();
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].runs.len(), 1);
    let svg = plot::plot_svg(&one, &PlotOptions::default());
    assert!(svg.contains("Episode return") && svg.contains("Wafers per episode") && svg.contains("Evaluation"));
    // A folder of seeds is one experiment; so are seed folders given together.
    let nested = plot::experiments(&[runs("seeds")]).unwrap();
    assert_eq!((nested.len(), nested[0].runs.len(), nested[0].name.as_str()), (1, 3, "seeds"));
    let listed = plot::experiments(&[runs("seeds/s0"), runs("seeds/s1"), runs("seeds/s2")]).unwrap();
    assert_eq!((listed.len(), listed[0].runs.len()), (1, 3));
    let svg = plot::plot_svg(&listed, &PlotOptions::default());
    assert!(svg.contains("mean of 3 seeds"), "{svg}");
    assert!(svg.contains("fill-opacity=\"0.18\""), "a band");
    // Two experiments are compared.
    let two = plot::experiments(&[runs("demo"), runs("seeds")]).unwrap();
    assert_eq!(two.iter().map(|e| e.name.as_str()).collect::<Vec<_>>(), ["demo", "seeds"]);
    insta::assert_snapshot!("curves_seeds", plot::plot_svg(&nested, &PlotOptions { smooth: 3, ..Default::default() }));
}

#[test]
fn report_of_a_run_folder() {
    let o = ReportOptions {
        seeds: 2,
        horizon: 600.0,
        baselines: vec!["greedy".into(), "random".into()],
        ..Default::default()
    };
    let style = ctoolc::render::Style { color: false, width: 100 };
    let spec = ctoolc::spec::Spec::load(&runs("demo").join("spec.ctool"), style).unwrap();
    let page = report::build_report(&runs("demo"), &spec, &o, None).unwrap();
    for needle in [
        "<!DOCTYPE html>",
        "Throughput ceiling",
        "105.9 wafers/h",
        "<td>greedy</td>",
        "<td>random</td>",
        "eval.csv, last evaluation",
        "Training curves: demo",
        "id=\"gantt-greedy\"",
        "holds no policy yet",
    ] {
        assert!(page.contains(needle), "the report lacks {needle:?}");
    }
    assert!(!page.contains("https://") && !page.contains("<script src"));

    // The hook: a policy given to the report is evaluated and drawn.
    let program = spec.program.clone();
    let make = move || ctool_runtime::policy::by_name("greedy", &program, 0).unwrap();
    let trained = report::Trained { make: Box::new(make), env: None };
    let page = report::build_report(&runs("demo"), &spec, &o, Some(trained)).unwrap();
    assert!(page.contains("trained (greedy)") && page.contains("id=\"gantt-trained\""));
    assert!(!page.contains("its Gantt chart goes here"));
}

fn ctoolc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ctoolc")).args(args).current_dir(ROOT).output().expect("ctoolc runs")
}

#[test]
fn commands() {
    let dir = std::env::temp_dir().join(format!("ctoolc-gantt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tiny = Path::new(DATA).join("gantt/tiny.jsonl");
    let tiny = tiny.to_str().unwrap();
    for out in ["chart.svg", "chart.html"] {
        let path = dir.join(out);
        let o = ctoolc(&["gantt", tiny, "-o", path.to_str().unwrap(), "--from", "10", "--to", "30"]);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("window 10–30 s"), "{out}");
    }
    let o = ctoolc(&["gantt", tiny, "--from", "30", "--to", "10"]);
    assert_eq!(o.status.code(), Some(2));
    let o = ctoolc(&["gantt", "no/such.jsonl"]);
    assert_eq!(o.status.code(), Some(2));
    let o = ctoolc(&["gantt", runs("demo").join("metrics.csv").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not an event log"));

    let curve = dir.join("curve.svg");
    let o = ctoolc(&["plot", runs("seeds").to_str().unwrap(), "-o", curve.to_str().unwrap(), "--band", "sd"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&curve).unwrap().contains("± 1 sd"));
    let o = ctoolc(&["plot", "no/such/run"]);
    assert_eq!(o.status.code(), Some(2));

    let page = dir.join("report.html");
    let o = ctoolc(&[
        "report",
        runs("demo").to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
        "--seeds",
        "1",
        "--horizon",
        "300",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&page).unwrap().contains("id=\"gantt-greedy\""));
    let o = ctoolc(&["report", "no/such/run"]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Residency violations are markers on their module's row, one per event of
/// the log, with the legend entry only where there is one.
#[test]
fn residency_violations_are_marked() {
    let src = std::fs::read_to_string(Path::new(ROOT).join("examples/residency.ctool")).unwrap();
    let program = Arc::new(ctool_compiler::compile_source(&src).unwrap().program);
    let o = ReportOptions { seeds: 1, horizon: 900.0, ..Default::default() };
    // greedy ignores the limits (docs/results.md, "Residency limits").
    let e = report::evaluate_baseline(&program, "greedy", &o).unwrap();
    let log = gantt::parse_log(&e.log).unwrap();
    let c = gantt::build(&log);
    let events =
        log.events.iter().filter(|e| matches!(e.kind, ctool_runtime::log::EventKind::Residency { .. })).count();
    assert!(events > 0 && c.violations.len() == events, "{events} events, {} markers", c.violations.len());
    for v in &c.violations {
        let row = &c.rows[v.row as usize];
        assert!(program.modules.iter().any(|m| m.name == row.label && m.residency.is_some()), "{}", row.label);
    }
    let svg = gantt::svg(&c, &RenderOptions { to: Some(1e9), ..Default::default() });
    // One marker per violation, and one in the legend.
    assert_eq!(svg.matches("<polygon class=\"viol\"").count(), events + 1);
    assert!(svg.contains("residency limit passed") && svg.contains("passed its residency limit at"));
    let (_, tiny) = tiny_chart();
    assert!(!gantt::svg(&tiny, &RenderOptions::default()).contains("viol"));
}
