//! `ctoolc check`: parse and check specs, print a summary or diagnostics.

use crate::render::{self, JsonDiagnostic, Style};
use ctool_compiler::ceiling::Ceiling;
use ctool_compiler::model::{Command, Tool};
use ctool_compiler::Compiled;
use ctool_compiler::Diagnostics;
use ctool_program::{Program, StartState};
use serde::Serialize;
use std::fmt::Write as _;

/// The outcome of checking one source text.
pub struct Outcome {
    /// The checked tool, when valid.
    pub tool: Option<Tool>,
    /// The compiled program and ceiling, when valid.
    pub compiled: Option<Compiled>,
    /// Every diagnostic (errors and warnings).
    pub diagnostics: Diagnostics,
}

impl Outcome {
    /// True when the spec is valid.
    pub fn ok(&self) -> bool {
        self.tool.is_some()
    }
}

/// Checks one source text: every compiler pass runs.
pub fn check_source(src: &str) -> Outcome {
    check_source_with(src, &ctool_compiler::CompileOptions::default())
}

/// [`check_source`] with compile options (the budget of a mask synthesis).
pub fn check_source_with(src: &str, opts: &ctool_compiler::CompileOptions) -> Outcome {
    match ctool_compiler::compile_source_with(src, opts) {
        Ok(c) => Outcome { tool: Some(c.tool.clone()), diagnostics: c.warnings.clone(), compiled: Some(c) },
        Err(d) => Outcome { tool: None, compiled: None, diagnostics: d },
    }
}

/// The throughput ceiling as text (indented to follow the summary).
pub fn ceiling_text(c: &Ceiling) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "  throughput ceiling: {:.1} wafers/h, bottleneck {}",
        c.wafers_per_hour,
        c.bottleneck.iter().map(|b| format!("`{b}`")).collect::<Vec<_>>().join(", ")
    );
    let w = c.groups.iter().map(|g| g.written.len()).max().unwrap_or(5).max(5);
    let cycles: Vec<String> = c
        .groups
        .iter()
        .map(|g| {
            if (g.max_cycle - g.min_cycle).abs() < 1e-9 {
                format!("{:.1} s", g.min_cycle)
            } else {
                format!("{:.1}-{:.1} s", g.min_cycle, g.max_cycle)
            }
        })
        .collect();
    let cw = cycles.iter().map(String::len).max().unwrap_or(0).max(9);
    let _ = writeln!(o, "    {:<w$}  modules  {:>cw$}   wafers/h", "group", "cycle >=");
    for (g, cycle) in c.groups.iter().zip(&cycles) {
        let _ = writeln!(o, "    {:<w$}  {:>7}  {:>cw$}  {:>9.1}", g.written, g.modules, cycle, g.capacity);
    }
    let w = c.robots.iter().map(|r| r.robot.len()).max().unwrap_or(5).max(5);
    let moves: Vec<String> = c
        .robots
        .iter()
        .map(|r| {
            if r.moves.is_empty() {
                "-".to_string()
            } else {
                r.moves.iter().map(|k| format!("{k}->{}", k + 1)).collect::<Vec<_>>().join(" ")
            }
        })
        .collect();
    let mw = moves.iter().map(String::len).max().unwrap_or(0).max(16);
    let _ = writeln!(o, "    {:<w$}  {:<mw$}  busy >= s/wafer   wafers/h", "robot", "own moves");
    for (r, moves) in c.robots.iter().zip(&moves) {
        let cap = r.capacity.map_or("unbounded".to_string(), |x| format!("{x:.1}"));
        let _ =
            writeln!(o, "    {:<w$}  {:<mw$}  {:>15.2}  {:>9}", r.robot, moves, r.handling_time + r.travel_time, cap);
    }
    o
}

/// The horizon of the bound `check` prints: the paper's evaluation protocol.
pub const BOUND_HORIZON_S: f64 = 3600.0;

/// The throughput bound as one line (indented to follow the summary).
pub fn bound_text(p: &Program) -> String {
    let Some(b) = &p.bound else {
        return "  bound: not computed (the recipe does not start and end at the load port alone)\n".to_string();
    };
    let limiting = if b.limiting.is_empty() {
        String::new()
    } else {
        let l: Vec<String> = b.limiting.iter().map(|r| format!("{} {:.0} %", r.name, 100.0 * r.utilization)).collect();
        format!(" (limited by {})", l.join(", "))
    };
    let start = if p.start == StartState::Full { "full" } else { "empty" };
    let mut text = format!(
        "  bound: {:.1} wafers/h steady{limiting}; {:.1} wafers/h in {} s from {start} (first wafer back after {:.1} s)\n",
        b.steady_wafers_per_hour,
        b.wafers_per_hour_within(BOUND_HORIZON_S),
        BOUND_HORIZON_S,
        b.first_done_s
    );
    if let Some(m) = &b.mean {
        text.push_str(&format!(
            "  mean bound: {:.1} wafers/h steady; {:.1} wafers/h in {} s (the mean over process-time draws of any schedule that does not know the draws to come)\n",
            m.steady_wafers_per_hour,
            b.mean_wafers_per_hour_within(BOUND_HORIZON_S).unwrap_or(0.0),
            BOUND_HORIZON_S,
        ));
    }
    text
}

/// The bound in the JSON report of `check`.
#[derive(Serialize)]
pub struct JsonBound {
    /// Steady state, wafers per hour.
    pub steady_wafers_per_hour: f64,
    /// The horizon of `horizon_wafers_per_hour` (the paper's 3600 s), s.
    pub horizon_s: f64,
    /// The most wafers per hour any schedule finishes within `horizon_s` from the start state.
    pub horizon_wafers_per_hour: f64,
    /// The same in wafers.
    pub horizon_wafers: f64,
    /// Earliest return of a wafer to the load port, s.
    pub first_done_s: f64,
    /// Process-time variation assumed (minimum draws).
    pub variation: f64,
    /// Resources at 100 % at the steady-state optimum.
    pub limiting: Vec<ctool_program::BoundResource>,
    /// With variation: the bound on the mean over process-time draws.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean: Option<JsonMeanBound>,
}

/// The mean bound in the JSON report of `check` (docs/analysis.md §9, "The mean bound").
#[derive(Serialize)]
pub struct JsonMeanBound {
    /// Steady state, wafers per hour.
    pub steady_wafers_per_hour: f64,
    /// The most wafers per hour any schedule finishes on average within `horizon_s`.
    pub horizon_wafers_per_hour: f64,
    /// The same in wafers.
    pub horizon_wafers: f64,
    /// Resources at 100 % at its steady-state optimum.
    pub limiting: Vec<ctool_program::BoundResource>,
}

/// The bound of a program for the JSON report.
pub fn json_bound(p: &Program) -> Option<JsonBound> {
    let b = p.bound.as_ref()?;
    Some(JsonBound {
        steady_wafers_per_hour: b.steady_wafers_per_hour,
        horizon_s: BOUND_HORIZON_S,
        horizon_wafers_per_hour: b.wafers_per_hour_within(BOUND_HORIZON_S),
        horizon_wafers: b.wafers_within(BOUND_HORIZON_S),
        first_done_s: b.first_done_s,
        variation: b.variation,
        limiting: b.limiting.clone(),
        mean: b.mean.as_ref().map(|m| JsonMeanBound {
            steady_wafers_per_hour: m.steady_wafers_per_hour,
            horizon_wafers_per_hour: b.mean_wafers_per_hour_within(BOUND_HORIZON_S).unwrap_or(0.0),
            horizon_wafers: b.mean_wafers_within(BOUND_HORIZON_S).unwrap_or(0.0),
            limiting: m.limiting.clone(),
        }),
    })
}

/// Summary of a valid tool as printed by `check`.
#[derive(Serialize)]
pub struct Summary {
    /// Tool name.
    pub tool: String,
    /// Number of modules.
    pub modules: usize,
    /// Recipe steps.
    pub recipe: Vec<StepSummary>,
    /// With wafer types: the load port's supply cycle, by type name.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mix: Vec<String>,
    /// Robots.
    pub robots: Vec<RobotSummary>,
    /// Total number of actions.
    pub actions: usize,
    /// Residency limits: module, limit (s), scrap (absent without limits).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub residency: Vec<(String, f64, bool)>,
    /// Cleaning: module, every N wafers, for T s (absent without cleaning).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub clean: Vec<(String, u32, f64)>,
}

/// One recipe step in the summary.
#[derive(Serialize)]
pub struct StepSummary {
    /// 1-based step number.
    pub step: usize,
    /// The step as written.
    pub written: String,
    /// Modules of the step.
    pub modules: Vec<String>,
    /// With wafer types: the type whose recipe the step is in.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wafer_type: Option<String>,
}

/// One robot in the summary.
#[derive(Serialize)]
pub struct RobotSummary {
    /// Name.
    pub name: String,
    /// Arm count.
    pub arms: u32,
    /// Number of actions.
    pub actions: usize,
    /// First action ID.
    pub first_action: usize,
    /// Last action ID.
    pub last_action: usize,
    /// Actions by command: no_op, pick, place, move.
    pub by_command: [usize; 4],
}

/// Builds the summary of a checked tool.
pub fn summary(tool: &Tool, src: &str) -> Summary {
    Summary {
        tool: tool.name.clone(),
        modules: tool.modules.len(),
        recipe: tool
            .recipe
            .iter()
            .enumerate()
            .map(|(i, s)| StepSummary {
                step: i + 1,
                written: src[s.span.start..s.span.end].to_string(),
                modules: s.modules.iter().map(|&m| tool.modules[m].name.clone()).collect(),
                wafer_type: tool
                    .types
                    .iter()
                    .find(|t| (t.first..=t.last).contains(&(i as u32 + 1)))
                    .map(|t| t.name.clone()),
            })
            .collect(),
        mix: tool.mix.iter().map(|&t| tool.types[t].name.clone()).collect(),
        robots: tool
            .robots
            .iter()
            .map(|r| {
                let mut by = [0; 4];
                for a in &tool.actions[r.actions.clone()] {
                    by[match a.command {
                        Command::NoOp => 0,
                        Command::Pick => 1,
                        Command::Place => 2,
                        Command::Move => 3,
                    }] += 1;
                }
                RobotSummary {
                    name: r.name.clone(),
                    arms: r.arms,
                    actions: r.actions.len(),
                    first_action: r.actions.start,
                    last_action: r.actions.end.saturating_sub(1),
                    by_command: by,
                }
            })
            .collect(),
        actions: tool.actions.len(),
        residency: tool
            .modules
            .iter()
            .filter_map(|m| m.residency.map(|r| (m.name.clone(), r.limit, r.scrap)))
            .collect(),
        clean: tool.modules.iter().filter_map(|m| m.clean.map(|c| (m.name.clone(), c.every, c.time))).collect(),
    }
}

/// The text summary of a valid tool.
pub fn summary_text(s: &Summary, file_name: &str) -> String {
    summary_text_as(s, file_name, "is valid")
}

/// The text summary, its first line saying `verdict` of the tool (`check`
/// says that a tool whose deadlock analysis failed only compiles: "valid"
/// beside an error read as a contradiction).
pub fn summary_text_as(s: &Summary, file_name: &str, verdict: &str) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{file_name}: tool `{}` {verdict}: {}, {}, {}",
        s.tool,
        count(s.modules, "module"),
        count(s.robots.len(), "robot"),
        count(s.actions, "action")
    );
    let _ = writeln!(o, "  recipe ({})", count(s.recipe.len(), "step"));
    let w = s.recipe.iter().map(|st| st.written.len()).max().unwrap_or(0);
    for (i, st) in s.recipe.iter().enumerate() {
        // With wafer types, a heading where each type's recipe starts.
        if let Some(t) = &st.wafer_type {
            if i == 0 || s.recipe[i - 1].wafer_type.as_ref() != Some(t) {
                let steps = s.recipe.iter().filter(|x| x.wafer_type.as_ref() == Some(t)).count();
                let _ = writeln!(o, "    wafer type {t} ({})", count(steps, "step"));
            }
        }
        let n = st.modules.len();
        let list = if n <= 6 {
            st.modules.join(", ")
        } else {
            format!("{}, ..., {}", st.modules[..3].join(", "), st.modules[n - 1])
        };
        let _ =
            writeln!(o, "    {:>2}  {:<w$}  {n} module{}: {list}", st.step, st.written, if n == 1 { "" } else { "s" });
    }
    if !s.mix.is_empty() {
        let shown = if s.mix.len() <= 12 { s.mix.join(", ") } else { format!("{}, ...", s.mix[..12].join(", ")) };
        let _ = writeln!(o, "  mix: {shown} (a cycle of {})", count(s.mix.len(), "wafer"));
    }
    let _ = writeln!(o, "  robots ({})", s.robots.len());
    let w = s.robots.iter().map(|r| r.name.len()).max().unwrap_or(0);
    for r in &s.robots {
        let [n, pk, pl, mv] = r.by_command;
        let ids = if r.actions == 1 {
            format!("id {}", r.first_action)
        } else {
            format!("ids {}-{}", r.first_action, r.last_action)
        };
        let _ = writeln!(
            o,
            "    {:<w$}  {} arm{}  {:>3} action{} ({ids}): {n} no-op, {pk} pick, {pl} place, {mv} move",
            r.name,
            r.arms,
            if r.arms == 1 { " " } else { "s" },
            r.actions,
            if r.actions == 1 { " " } else { "s" },
        );
    }
    let _ = writeln!(o, "  actions: {} in total", s.actions);
    if !s.residency.is_empty() {
        let limits: Vec<String> = s
            .residency
            .iter()
            .map(|(m, l, scrap)| format!("{m} {l} s{}", if *scrap { " (scrap)" } else { "" }))
            .collect();
        let _ = writeln!(o, "  residency limits: {}", limits.join(", "));
    }
    if !s.clean.is_empty() {
        let c: Vec<String> = s
            .clean
            .iter()
            .map(|(m, n, t)| format!("{m} for {t} s every {n} wafer{}", if *n == 1 { "" } else { "s" }))
            .collect();
        let _ = writeln!(o, "  cleaning: {}", c.join(", "));
    }
    o
}

/// `1 robot`, `2 robots`.
fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

/// The JSON report of one file for `--format json`.
#[derive(Serialize)]
pub struct JsonReport {
    /// File name as given.
    pub file: String,
    /// True when valid.
    pub ok: bool,
    /// Summary when valid.
    pub summary: Option<Summary>,
    /// Throughput ceiling when valid.
    pub ceiling: Option<Ceiling>,
    /// Throughput bound when valid (and computed).
    pub bound: Option<JsonBound>,
    /// Program hash when valid.
    pub program_hash: Option<String>,
    /// Errors and warnings: the first [`render::MAX_SHOWN`].
    pub diagnostics: Vec<JsonDiagnostic>,
    /// Errors in all.
    pub error_count: usize,
    /// Warnings and advice in all.
    pub warning_count: usize,
    /// Diagnostics left out of `diagnostics` (beyond the first ones).
    pub omitted: usize,
}

/// Builds the JSON report:
/// `src` is the checked text, `shown` the text the diagnostics point into
/// (the JSON a config was translated from, or `src`).
pub fn json_report(file_name: &str, src: &str, shown: &str, out: &Outcome) -> JsonReport {
    JsonReport {
        file: file_name.to_string(),
        ok: out.ok(),
        summary: out.tool.as_ref().map(|t| summary(t, src)),
        ceiling: out.compiled.as_ref().map(|c| c.ceiling.clone()),
        bound: out.compiled.as_ref().and_then(|c| json_bound(&c.program)),
        program_hash: out.compiled.as_ref().map(|c| c.program.hash.clone()),
        diagnostics: {
            let index = ctool_grammar::ast::LineIndex::new(shown);
            out.diagnostics
                .iter()
                .take(render::MAX_SHOWN)
                .map(|d| JsonDiagnostic::with_index(d, shown, &index))
                .collect()
        },
        error_count: out.diagnostics.error_count(),
        warning_count: out.diagnostics.len() - out.diagnostics.error_count(),
        omitted: out.diagnostics.len().saturating_sub(render::MAX_SHOWN),
    }
}

/// Renders the diagnostics of an outcome for humans.
pub fn diagnostics_text(out: &Outcome, file_name: &str, src: &str, style: Style) -> String {
    render::render_all(&out.diagnostics, file_name, src, style)
}
