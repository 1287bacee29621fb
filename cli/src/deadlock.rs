//! The deadlock analysis in `ctoolc check`: runs it on a checked spec, adds
//! its diagnostics, prints its summary and suggestions, writes traces
//! (docs/analysis.md).

use crate::check::Outcome;
use ctool_compiler::deadlock::{self, Analysis, Method, Options, Suggestion, Trace};
use ctool_compiler::model::Tool;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// What `check` was asked to do about deadlocks.
#[derive(Clone, Debug, Default)]
pub struct Args {
    /// `--no-deadlock`: skip the analysis.
    pub skip: bool,
    /// `--suggest`: propose patterns.
    pub suggest: bool,
    /// `--budget` / `--memory` (the default budget when `None`).
    pub budget: Option<deadlock::budget::Budget>,
}

/// The analysis of one file.
pub struct Report {
    /// The analysis.
    pub analysis: Analysis,
    /// The suggestion, with `--suggest` when the tool is not proved.
    pub suggestion: Option<Suggestion>,
    /// The first counterexample as a trace.
    pub trace: Option<Trace>,
}

impl Report {
    /// True when the analysis found an error.
    pub fn failed(&self) -> bool {
        self.analysis.diagnostics.has_errors()
    }
}

/// Runs the analysis on a valid outcome and appends its diagnostics to it.
/// `None` when skipped or when the spec did not compile.
pub fn run(out: &mut Outcome, src: &str, args: &Args) -> Option<Report> {
    if args.skip {
        return None;
    }
    let c = out.compiled.as_ref()?;
    let mut opts = Options::default();
    if let Some(b) = args.budget {
        opts.budget = b;
    }
    let analysis = deadlock::analyse(&c.tool, &c.program, src, &opts);
    out.diagnostics.extend(analysis.diagnostics.clone());
    let suggestion = (args.suggest && !analysis.proved).then(|| {
        let label = format!("suggest: searching for patterns (budget {:.0} s)", opts.budget.time.as_secs_f64());
        crate::cmd::with_progress(None, &label, |_| deadlock::suggest(&c.tool, &c.program, src, &opts))
    });
    let trace = analysis.counterexamples().next().map(|cex| Trace::new(&c.tool, &c.program, src, cex));
    Some(Report { analysis, suggestion, trace })
}

fn class_names(tool: &Tool, a: &Analysis) -> String {
    let names: Vec<String> = a.classes.iter().map(|c| deadlock::report::module_list(tool, c).join(", ")).collect();
    names.join(", ")
}

/// The summary lines printed after the ceiling.
pub fn summary_text(tool: &Tool, r: &Report) -> String {
    let a = &r.analysis;
    let mut o = String::new();
    let random = tool.options.random_init_states > 0 && tool.start == ctool_compiler::model::StartState::Empty;
    let verdict = if a.proved && random {
        "proved free of deadlocks and stuck wafers from the empty start; random initial states are NOT covered"
            .to_string()
    } else if a.proved {
        "proved free of deadlocks and stuck wafers".to_string()
    } else if !a.deadlocks.is_empty() {
        "the tool can deadlock (see the error)".to_string()
    } else if !a.livelocks.is_empty() {
        "a wafer can get stuck (see the error)".to_string()
    } else if a.no_progress {
        "no wafer can ever finish (see the error)".to_string()
    } else {
        "not proved (see the warning)".to_string()
    };
    let _ = writeln!(o, "  deadlock analysis: {verdict}");
    match &a.method {
        Method::Explicit { states, atomic_states } => {
            let _ = write!(o, "    explicit search: {states} reachable states");
            if states != atomic_states {
                let _ = write!(o, " ({atomic_states} with no pick in flight)");
            }
            let _ = writeln!(o);
        }
        Method::Decomposed { local_states, searched } => {
            let total: usize = local_states.iter().map(|x| x.1).sum();
            let per: Vec<String> = local_states.iter().map(|(n, s)| format!("{n} {s}")).collect();
            let _ = writeln!(
                o,
                "    decomposition: {} local models, {total} local states ({})",
                local_states.len(),
                per.join(", ")
            );
            if *searched > 0 {
                if a.proved {
                    let _ = writeln!(o, "    a first wafer finishes: found by a search of {searched} global states");
                } else {
                    let _ = writeln!(o, "    directed global search: {searched} states");
                }
            }
        }
    }
    let _ = writeln!(o, "    masks: {}", masks_text(a));
    if !a.classes.is_empty() {
        let _ = writeln!(o, "    symmetric modules counted, not enumerated: {}", class_names(tool, a));
    }
    if !a.unstable.is_empty() {
        let picks: Vec<String> = a.unstable.iter().map(|&x| deadlock::action_text(tool, x as usize)).collect();
        let _ = writeln!(
            o,
            "    picks whose guards may change in flight (issued and completed separately): {}",
            picks.join(", ")
        );
    }
    o
}

/// The masks of the compositional synthesis (`deadlock auto` on a tool too
/// large for the exact supervisor; docs/analysis.md §11), printed after the
/// analysis summary.
pub fn compositional_text(c: &ctool_compiler::deadlock::compose::Compositional) -> String {
    let mut o = String::new();
    let n = c.patterns.len();
    let _ = writeln!(
        o,
        "  masks: synthesised compositionally (deadlock auto; the tool is too large for the exact supervisor): {n} \
         pattern{} proved by the decomposition, {} of {} local states kept; locally maximal (none can be left out or \
         allow one more carried step), but it may forbid more than the exact supervisor would",
        if n == 1 { "" } else { "s" },
        c.local_states.1,
        c.local_states.0
    );
    for line in c.text.lines() {
        let _ = writeln!(o, "  {line}");
    }
    o
}

/// The compositional synthesis in `check --format json`: `masks.compositional`.
pub fn add_compositional_json(v: &mut serde_json::Value, c: &ctool_compiler::deadlock::compose::Compositional) {
    v["masks"]["compositional"] = json!({
        "patterns": c.text.split_inclusive("    }\n").map(str::to_string).collect::<Vec<_>>(),
        "local_states_before": c.local_states.0,
        "local_states_after": c.local_states.1,
        "tried": c.tried,
    });
}

/// How permissive the masks are, in one line (docs/analysis.md §10).
fn masks_text(a: &Analysis) -> String {
    let m = match &a.masks {
        Ok(m) => m,
        Err(why) => return format!("permissiveness not measured: {why}"),
    };
    let pairs = |n: usize| {
        if n == 1 {
            "1 reachable (state, pick) pair".to_string()
        } else {
            format!("{n} reachable (state, pick) pairs")
        }
    };
    if m.synthesised {
        let acts = if m.forbidden == 1 {
            "1 reachable (state, action) pair".to_string()
        } else {
            format!("{} reachable (state, action) pairs", m.forbidden)
        };
        return if m.forbidden_safe > 0 {
            format!(
                "synthesised (deadlock auto): forbids {acts} in {} reachable states; the spec's own patterns add {} of them",
                m.reachable_states, m.forbidden_safe
            )
        } else {
            format!(
                "synthesised (deadlock auto), maximally permissive: forbids {acts} in {} reachable states, each unsafe",
                m.reachable_states
            )
        };
    }
    let mut o = if m.forbidden == 0 {
        let what = if m.maximal { "maximally permissive" } else { "not safe" };
        format!("{what}: the deadlock patterns forbid nothing")
    } else if m.maximal {
        format!("maximally permissive: the patterns forbid {}, each unsafe", pairs(m.forbidden))
    } else if m.forbidden_safe > 0 {
        format!(
            "the patterns forbid {}, {} of them safe (the maximally permissive supervisor allows them)",
            pairs(m.forbidden),
            m.forbidden_safe
        )
    } else {
        format!("the patterns forbid {}, each unsafe", pairs(m.forbidden))
    };
    if m.allowed_unsafe > 0 {
        let _ =
            write!(o, "; {} allowed transitions lead to states from which a deadlock can be forced", m.allowed_unsafe);
    }
    o
}

/// The `--suggest` output.
pub fn suggestion_text(s: &Suggestion) -> String {
    let mut o = String::new();
    if s.already_proved {
        let _ = writeln!(o, "  suggest: nothing to add; the tool is already proved");
        return o;
    }
    let stopped = s.why_none.as_deref().is_some_and(|w| w.contains("within budget"));
    if s.patterns.is_empty() && stopped {
        let _ = writeln!(o, "  suggest: stopped by its budget before finding patterns that make the tool proved");
        if let Some(why) = &s.why_none {
            let _ = writeln!(o, "    {why}");
        }
        return o;
    }
    if s.patterns.is_empty() {
        let _ = writeln!(
            o,
            "  suggest: no set of candidate patterns makes the tool proved ({} candidate sets analysed)",
            s.tried
        );
        if let Some(why) = &s.why_none {
            let _ = writeln!(o, "    {why}");
        }
        return o;
    }
    let n: usize = s.patterns.iter().map(|p| p.text.matches("deadlock \"").count().max(1)).sum();
    let _ = writeln!(
        o,
        "  suggest: {n} deadlock pattern{} to paste into the tool block ({} candidate sets analysed, {} engine):",
        if n == 1 { "" } else { "s" },
        s.tried,
        s.engine
    );
    o.push('\n');
    for p in &s.patterns {
        o.push_str(&p.text);
    }
    o.push('\n');
    let unit = if s.engine == "explicit" { "reachable states" } else { "local states" };
    let _ = writeln!(
        o,
        "  with them: {} of {} {unit} remain ({} removed){}",
        s.states_after,
        s.states_before,
        s.states_before.saturating_sub(s.states_after),
        if s.verified { "; the tool is proved free of deadlocks and stuck wafers" } else { "; NOT proved" }
    );
    for (i, p) in s.patterns.iter().enumerate() {
        let label = p.text.lines().next().unwrap_or("").trim().trim_start_matches("deadlock ").trim_end_matches(" {");
        let blocks = p.text.matches("deadlock \"").count();
        let label =
            if blocks > 1 { format!("{label} and its {} symmetric images", blocks - 1) } else { label.to_string() };
        let _ = writeln!(
            o,
            "    {}. {label} forbids a pick in {} {}",
            i + 1,
            p.forbids,
            if s.engine == "explicit" { "reachable (state, pick) pairs" } else { "local states" }
        );
    }
    if let Some(e) = &s.example_removed {
        let _ = writeln!(o, "    a shallowest removed state: {e}");
    }
    o
}

/// Adds the analysis to a `--format json` report.
pub fn add_json(v: &mut Value, r: Option<&Report>) {
    let Some(r) = r else { return };
    let a = &r.analysis;
    let (method, states) = match &a.method {
        Method::Explicit { states, .. } => ("explicit", *states),
        Method::Decomposed { local_states, .. } => ("decomposition", local_states.iter().map(|x| x.1).sum()),
    };
    let trace = r.trace.as_ref().map(|t| serde_json::to_value(t).expect("traces serialise"));
    let suggestion = r.suggestion.as_ref().map(|s| {
        json!({
            "patterns": s.patterns.iter().map(|p| p.text.clone()).collect::<Vec<_>>(),
            "verified": s.verified,
            "states_before": s.states_before,
            "states_after": s.states_after,
        })
    });
    let masks = match &a.masks {
        Ok(m) => json!({
            "reachable_states": m.reachable_states,
            "forbidden": m.forbidden,
            "forbidden_safe": m.forbidden_safe,
            "allowed_unsafe": m.allowed_unsafe,
            "maximal": m.maximal,
            "synthesised": m.synthesised,
            "unrestricted_states": m.unrestricted_states,
            "supervisor_states": m.supervisor_states,
        }),
        Err(why) => json!({ "measured": false, "why": why }),
    };
    v["masks"] = masks;
    v["deadlock"] = json!({
        "proved": a.proved,
        "method": method,
        "states": states,
        "deadlocks": a.deadlocks.len(),
        "livelocks": a.livelocks.len(),
        "trace": trace,
        "suggestion": suggestion,
    });
    if r.failed() {
        v["ok"] = json!(false);
    }
}
