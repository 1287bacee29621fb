//! What the compiler and the runtime support, checked on the resolved tool
//! before any other pass: sizes (modules, robots, actions, recipe steps,
//! observation padding) and magnitudes (coordinates, times, speeds, wafer
//! supply, reward weights). Every limit is named in its diagnostic, so a
//! spec beyond it is refused with the reason instead of overflowing an
//! index, allocating gigabytes or producing NaN further down.

use crate::codes;
use crate::model::{StartState, Tool};
use crate::{Diagnostic, Diagnostics};
use ctool_grammar::ast::Span;

/// Most modules (the load port included).
pub const MAX_MODULES: usize = 65_535;
/// Most robots.
pub const MAX_ROBOTS: usize = 1_024;
/// Most actions in the action table.
pub const MAX_ACTIONS: usize = 4_000_000;
/// Most recipe steps (steps are 64-bit sets in the mask bytecode).
pub const MAX_RECIPE_STEPS: usize = 63;
/// Largest coordinate, mm (10 km).
pub const MAX_COORDINATE_MM: f64 = 1.0e7;
/// Longest time (process, handling, horizon), s (about 116 days).
pub const MAX_TIME_S: f64 = 1.0e7;
/// Slowest robot, mm/s.
pub const MIN_SPEED_MM_S: f64 = 1.0e-3;
/// Fastest robot, mm/s (1,000 km/s).
pub const MAX_SPEED_MM_S: f64 = 1.0e9;
/// Largest wafer supply.
pub const MAX_WAFERS: u32 = 10_000_000;
/// Largest reward weight (in magnitude).
pub const MAX_REWARD_WEIGHT: f64 = 1.0e6;

fn too_large(span: Span, message: String, label: &str, help: String) -> Diagnostic {
    Diagnostic::error(codes::limits::TOO_LARGE, message).with_primary(span, label).with_help(help)
}

/// `x` as written in messages: `1e60` rather than sixty digits.
fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Checks every limit; the diagnostics are errors.
pub fn check(tool: &Tool) -> Diagnostics {
    let mut d = Diagnostics::new();
    let whole = tool.name_span;
    if tool.modules.len() > MAX_MODULES {
        d.push(too_large(
            whole,
            format!("the tool declares {} modules; ctool supports at most {MAX_MODULES}", tool.modules.len()),
            "too many modules",
            "split the tool, or leave out the modules no recipe step uses".into(),
        ));
    }
    if tool.robots.len() > MAX_ROBOTS {
        d.push(too_large(
            whole,
            format!("the tool declares {} robots; ctool supports at most {MAX_ROBOTS}", tool.robots.len()),
            "too many robots",
            "split the tool into smaller ones".into(),
        ));
    }
    if tool.actions.len() > MAX_ACTIONS {
        d.push(too_large(
            whole,
            format!("the reach clauses expand to {} actions; ctool supports at most {MAX_ACTIONS}", tool.actions.len()),
            "too many actions",
            "narrow the robots' reach clauses (fewer targets per robot)".into(),
        ));
    }
    if tool.recipe.len() > MAX_RECIPE_STEPS {
        let span = tool.recipe[MAX_RECIPE_STEPS].span.join(tool.recipe.last().expect("non-empty").span);
        d.push(too_large(
            span,
            format!("the recipe has {} steps; ctool supports at most {MAX_RECIPE_STEPS}", tool.recipe.len()),
            "steps beyond the limit",
            format!(
                "steps are 64-bit sets in the compiled masks; merge steps so that at most {MAX_RECIPE_STEPS} remain"
            ),
        ));
    }
    if let Some(u) = tool.padding.units.filter(|&u| u as usize > MAX_MODULES) {
        d.push(too_large(
            tool.padding.units_span,
            format!("padding for {u} modules; ctool supports at most {MAX_MODULES}"),
            "too large",
            format!("use at most `units {MAX_MODULES}`"),
        ));
    }
    if let Some(r) = tool.padding.robots.filter(|&r| r as usize > MAX_ROBOTS) {
        d.push(too_large(
            tool.padding.robots_span,
            format!("padding for {r} robots; ctool supports at most {MAX_ROBOTS}"),
            "too large",
            format!("use at most `robots {MAX_ROBOTS}`"),
        ));
    }
    for m in &tool.modules {
        if let Some(&c) = m.position.iter().find(|c| c.abs() > MAX_COORDINATE_MM) {
            d.push(too_large(
                m.span,
                format!(
                    "`{}` is at coordinate {} mm; ctool supports at most {} mm (10 km)",
                    m.name,
                    num(c),
                    num(MAX_COORDINATE_MM)
                ),
                "position out of range",
                "positions are in mm: write them within ±1e7".into(),
            ));
        }
        if m.process_time > MAX_TIME_S {
            d.push(too_large(
                m.span,
                format!(
                    "`{}` processes for {} s; ctool supports at most {} s",
                    m.name,
                    num(m.process_time),
                    num(MAX_TIME_S)
                ),
                "process time out of range",
                "write the process time in s, at most 1e7 s".into(),
            ));
        }
        if let Some(r) = m.residency.filter(|r| r.limit > MAX_TIME_S) {
            d.push(too_large(
                m.span,
                format!(
                    "`{}` has a residency limit of {} s; ctool supports at most {} s",
                    m.name,
                    num(r.limit),
                    num(MAX_TIME_S)
                ),
                "residency limit out of range",
                "write the limit in s, at most 1e7 s".into(),
            ));
        }
        if let Some(w) = m.wafers.filter(|&w| w > MAX_WAFERS) {
            d.push(too_large(
                m.span,
                format!("`{}` holds {w} wafers; ctool supports at most {MAX_WAFERS}", m.name),
                "wafer supply out of range",
                format!("write `wafers {MAX_WAFERS}` or less"),
            ));
        }
    }
    for r in &tool.robots {
        if let Some(&c) = r.position.iter().find(|c| c.abs() > MAX_COORDINATE_MM) {
            d.push(too_large(
                r.span,
                format!(
                    "`{}` starts at coordinate {} mm; ctool supports at most {} mm (10 km)",
                    r.name,
                    num(c),
                    num(MAX_COORDINATE_MM)
                ),
                "position out of range",
                "positions are in mm: write them within ±1e7".into(),
            ));
        }
        if !(MIN_SPEED_MM_S..=MAX_SPEED_MM_S).contains(&r.speed) {
            d.push(too_large(
                r.span,
                format!(
                    "`{}` moves at {} mm/s; ctool supports {} to {} mm/s",
                    r.name,
                    num(r.speed),
                    num(MIN_SPEED_MM_S),
                    num(MAX_SPEED_MM_S)
                ),
                "speed out of range",
                "write the speed in mm/s or m/s, e.g. `speed 1000 mm/s`".into(),
            ));
        }
    }
    for (what, v) in [
        ("the handling time", tool.handling),
        ("the episode length (`run { horizon }`)", tool.run.horizon),
        ("the time step (`run { dt }`)", tool.run.dt),
    ] {
        if v > MAX_TIME_S {
            d.push(too_large(
                whole,
                format!("{what} is {} s; ctool supports at most {} s", num(v), num(MAX_TIME_S)),
                "time out of range",
                "write times in s, at most 1e7 s".into(),
            ));
        }
    }
    let w = tool.reward;
    let weights = [w.completion, w.progress, w.idle_move, w.prediction_move, w.parallel_processing, w.pending_time];
    if let Some(&x) = weights.iter().find(|x| x.abs() > MAX_REWARD_WEIGHT) {
        d.push(too_large(
            whole,
            format!(
                "a reward weight is {}; ctool supports weights up to {} in magnitude",
                num(x),
                num(MAX_REWARD_WEIGHT)
            ),
            "reward weight out of range",
            "scale the weights down: only their ratios matter to a learner".into(),
        ));
    }
    random_init(tool, &mut d);
    d
}

/// `random_init_states` fills two distinct modules of every even recipe step
/// but the last (semantics §11.3): each such step needs two modules.
fn random_init(tool: &Tool, d: &mut Diagnostics) {
    if tool.options.random_init_states == 0 || tool.start != StartState::Empty {
        return;
    }
    if let Some(t) = tool.types.first() {
        d.push(
            Diagnostic::error(
                codes::limits::RANDOM_INIT_STATES,
                "random initial states are the reference's, for one recipe; this tool has wafer types",
            )
            .with_primary(t.span, "a wafer type")
            .with_help("remove `random_init_states` from `options`, or give the tool one unnamed recipe"),
        );
        return;
    }
    let lp = tool.loadport();
    let k_max = tool.recipe.len();
    for (k, step) in tool.recipe.iter().enumerate().skip(1).step_by(2) {
        let n = step.modules.iter().filter(|&&m| m != lp).count();
        if n < 2 && k + 1 < k_max {
            d.push(
                Diagnostic::error(
                    codes::limits::RANDOM_INIT_STATES,
                    format!(
                        "random initial states fill two modules of every even recipe step, but step {} has {n}",
                        k + 1
                    ),
                )
                .with_primary(step.span, format!("step {} ({n} module{})", k + 1, if n == 1 { "" } else { "s" }))
                .with_help("give the step a second module, or remove `random_init_states` from `options`"),
            );
        }
    }
}
