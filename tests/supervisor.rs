//! The maximally permissive supervisor (`compiler/src/deadlock/supervisor.rs`,
//! docs/analysis.md §10) against brute force on the explored graph, on the
//! radial example and every deadlock fixture small enough for the explicit
//! search:
//!
//! * every state of W can still return a wafer without leaving W, and no
//!   place or completion leaves W (so every pick W allows keeps the tool
//!   live, whatever follows);
//! * W is the largest such set: recomputed naively (one state at a time, a
//!   search per state) it is the same set, so every pick it forbids leads
//!   to a state outside every such set, from which some sequence of places
//!   and completions forces a state that can return no wafer;
//! * the tool run under W alone (its patterns off, only picks into W)
//!   reaches only live states;
//! * the measured permissiveness agrees with the analysis: a proved tool
//!   allows nothing unsafe, a tool that can deadlock does.

use ctool_compiler::deadlock::explicit::Graph;
use ctool_compiler::deadlock::model::{Model, Setup};
use ctool_compiler::deadlock::supervisor::{controllable, synthesise};
use ctool_compiler::deadlock::Options;
use ctool_compiler::program::Program;
use petgraph::graph::NodeIndex;
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::path::Path;

const HERE: &str = env!("CARGO_MANIFEST_DIR");

/// The tools: the radial example and the deadlock fixtures.
fn tools() -> Vec<(String, String)> {
    let mut v =
        vec![("radial".to_string(), std::fs::read_to_string(format!("{HERE}/../examples/radial.ctool")).unwrap())];
    let dir = Path::new(HERE).join("fixtures/deadlock");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for f in files.into_iter().filter(|f| f.extension().is_some_and(|x| x == "ctool")) {
        v.push((f.file_stem().unwrap().to_string_lossy().into_owned(), std::fs::read_to_string(&f).unwrap()));
    }
    v
}

/// The two-phase graph of `p` with every deadlock pattern off, or None when
/// it is over the explicit search's limit.
fn unrestricted(p: &Program, s: &Setup, n_patterns: usize) -> Option<Graph> {
    if ctool_compiler::deadlock::estimate(p, s) > Options::default().explicit_limit as u128 {
        return None;
    }
    let mut m = Model::global(p, s, true);
    m.disabled = (0..n_patterns as u32).collect();
    let g = Graph::explore(&m, m.initial(), Options::default().explicit_limit);
    (!g.truncated).then_some(g)
}

/// From `x`, a return is reachable through states of `z` (a search from `x`).
fn returns_within(g: &Graph, z: &[bool], x: usize) -> bool {
    let mut seen = vec![false; g.len()];
    let mut stack = vec![x];
    seen[x] = true;
    while let Some(y) = stack.pop() {
        for e in g.graph.edges_directed(NodeIndex::new(y), Direction::Outgoing) {
            let t = e.target().index();
            if !z[t] {
                continue;
            }
            if e.weight().returned {
                return true;
            }
            if !seen[t] {
                seen[t] = true;
                stack.push(t);
            }
        }
    }
    false
}

/// The greatest set of states from which a return is reachable inside the
/// set and that no uncontrollable transition leaves: sweeps that test every
/// state by a search of its own and remove the failing ones, until none fails.
fn naive_supervisor(p: &Program, g: &Graph) -> Vec<bool> {
    let mut z = vec![true; g.len()];
    loop {
        let bad: Vec<usize> = (0..g.len())
            .filter(|&x| {
                z[x] && (!returns_within(g, &z, x)
                    || g.graph
                        .edges_directed(NodeIndex::new(x), Direction::Outgoing)
                        .any(|e| !z[e.target().index()] && !controllable(p, e.weight().label)))
            })
            .collect();
        if bad.is_empty() {
            return z;
        }
        for x in bad {
            z[x] = false;
        }
    }
}

#[test]
fn the_supervisor_is_the_largest_live_closed_set() {
    let mut checked = 0;
    for (name, src) in tools() {
        let c = ctool_compiler::compile_source(&src).unwrap_or_else(|d| panic!("{name}: {d:?}"));
        let (p, s) = (&c.program, Setup::new(&c.tool, &c.program));
        let Some(g) = unrestricted(p, &s, c.tool.deadlocks.len()) else { continue };
        let (w, forbidden, allowed) = synthesise(p, &g);
        for x in (0..g.len()).filter(|&x| w[x]) {
            assert!(returns_within(&g, &w, x), "{name}: state {x} of W cannot return a wafer inside W");
            for e in g.graph.edges_directed(NodeIndex::new(x), Direction::Outgoing) {
                let into = w[e.target().index()];
                assert!(into || controllable(p, e.weight().label), "{name}: an uncontrollable transition leaves W");
            }
        }
        assert_eq!(naive_supervisor(p, &g), w, "{name}: W is not the greatest live closed set");
        // Under W alone, every reachable state is live.
        if w[0] {
            let mut reach = vec![false; g.len()];
            let mut stack = vec![0];
            reach[0] = true;
            while let Some(x) = stack.pop() {
                for e in g.graph.edges_directed(NodeIndex::new(x), Direction::Outgoing) {
                    let t = e.target().index();
                    if controllable(p, e.weight().label) && !w[t] {
                        continue;
                    }
                    if !reach[t] {
                        reach[t] = true;
                        stack.push(t);
                    }
                }
            }
            let all = vec![true; g.len()];
            for x in (0..g.len()).filter(|&x| reach[x]) {
                assert!(w[x], "{name}: W reaches a state outside W");
                assert!(returns_within(&g, &all, x), "{name}: under W state {x} can return no wafer");
            }
        }
        // The pairs partition the controllable transitions out of W.
        let out_of_w: usize = (0..g.len())
            .filter(|&x| w[x])
            .map(|x| {
                g.graph
                    .edges_directed(NodeIndex::new(x), Direction::Outgoing)
                    .filter(|e| controllable(p, e.weight().label))
                    .count()
            })
            .sum();
        assert_eq!(forbidden.len() + allowed.len(), out_of_w, "{name}");
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} tools small enough");
}

#[test]
fn the_measure_agrees_with_the_analysis() {
    for (name, src) in tools() {
        let a = ctool_compiler::analyse_source(&src, &Options::default()).unwrap_or_else(|d| panic!("{name}: {d:?}"));
        let Ok(m) = &a.analysis.masks else { continue };
        let deadlocks = !a.analysis.deadlocks.is_empty() || a.analysis.no_progress;
        assert!(m.forbidden_safe <= m.forbidden, "{name}");
        assert!(m.supervisor_states <= m.unrestricted_states && m.reachable_states <= m.unrestricted_states, "{name}");
        if a.analysis.proved {
            assert_eq!(m.allowed_unsafe, 0, "{name}: proved, but allows unsafe transitions");
        }
        // A tool deadlocks because its masks allow an unsafe transition, or
        // because a pattern forbids the only safe way out of a state
        // (`pair-rule-cause`: the pair rule demands a second pick that the
        // pattern forbids); either way the masks are not the supervisor.
        if !a.analysis.deadlocks.is_empty() {
            assert!(
                (m.allowed_unsafe > 0 || m.forbidden_safe > 0) && !m.maximal,
                "{name}: can deadlock, but allows nothing unsafe and forbids nothing safe"
            );
        }
        assert_eq!(m.maximal, !deadlocks && m.forbidden_safe == 0 && m.allowed_unsafe == 0, "{name}");
    }
}

/// The reference's radial patterns, measured: what the README's tool forbids
/// and how much of it is over-restriction (docs/results.md, "The masks").
#[test]
fn radial_masks_forbid_safe_picks() {
    let src = std::fs::read_to_string(format!("{HERE}/../examples/radial.ctool")).unwrap();
    let a = ctool_compiler::analyse_source(&src, &Options::default()).unwrap();
    let m = a.analysis.masks.as_ref().expect("radial is measured");
    assert_eq!(
        (m.reachable_states, m.forbidden, m.forbidden_safe, m.allowed_unsafe, m.maximal),
        (1403, 442, 358, 0, false),
        "{m:?}"
    );
}
