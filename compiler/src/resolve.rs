//! Name resolution, the first compiler pass: checks every name, unit, number
//! and arity of a parsed file, expands wildcard patterns and the robots' reach
//! clauses into concrete actions, and collects *all* errors of the file.
//!
//! Wildcards keep the reference's meaning: a pattern `P*` matches every module
//! whose name starts with `P`, in declaration order. Every item produced by a
//! pattern keeps the span of that pattern.

use crate::model::*;
use ctool_grammar::ast::{self, Ident, Item, Span};
use ctool_grammar::diag::{did_you_mean, Diagnostic, Diagnostics};
use indexmap::IndexMap;

/// The most arms a robot may have (the reference's observation layout holds two).
pub const MAX_ARMS: u32 = 2;

/// Resolves a parsed file. On success returns the resolved tool and its
/// warnings; on failure every error and warning found.
pub fn resolve(file: &ast::File) -> Result<(Tool, Diagnostics), Diagnostics> {
    let mut r = Resolver { diags: Diagnostics::new() };
    let tool = r.tool(&file.tool);
    if r.diags.has_errors() {
        Err(r.diags)
    } else {
        Ok((tool.expect("a tool when there are no errors"), r.diags))
    }
}

struct Resolver {
    diags: Diagnostics,
}

/// What kind of physical quantity a number must carry.
#[derive(Clone, Copy, PartialEq)]
enum Dim {
    Time,
    Speed,
    Percent,
}

impl Dim {
    fn what(self) -> &'static str {
        match self {
            Dim::Time => "a time",
            Dim::Speed => "a speed",
            Dim::Percent => "a percentage",
        }
    }
    /// What a unit of this dimension is called: "`sec` is not a time unit".
    fn unit_noun(self) -> &'static str {
        match self {
            Dim::Time => "a time unit",
            Dim::Speed => "a speed unit",
            Dim::Percent => "a percentage",
        }
    }
    fn example(self) -> &'static str {
        match self {
            Dim::Time => "`1.5 s` (units: `s`, `ms`, `min`)",
            Dim::Speed => "`1000 mm/s` (units: `mm/s`, `m/s`)",
            Dim::Percent => "`10 %`",
        }
    }
    /// Factor to the canonical unit (s, mm/s, fraction), if `unit` fits.
    fn factor(self, unit: &str) -> Option<f64> {
        match (self, unit) {
            (Dim::Time, "s") => Some(1.0),
            (Dim::Time, "ms") => Some(0.001),
            (Dim::Time, "min") => Some(60.0),
            (Dim::Speed, "mm/s") => Some(1.0),
            (Dim::Speed, "m/s") => Some(1000.0),
            (Dim::Percent, "%") => Some(0.01),
            _ => None,
        }
    }
}

fn unit_dim(unit: &str) -> Option<Dim> {
    [Dim::Time, Dim::Speed, Dim::Percent].into_iter().find(|d| d.factor(unit).is_some())
}

const KNOWN_UNITS: &[&str] = &["s", "ms", "min", "mm/s", "m/s", "%"];

/// Scales a value to the canonical unit exactly: `1500 ms` is `1500 / 1000`
/// (correctly rounded), not `1500 * 0.001`.
fn scale(v: f64, unit: &str) -> f64 {
    match unit {
        "ms" => v / 1000.0,
        "%" => v / 100.0,
        "min" => v * 60.0,
        "m/s" => v * 1000.0,
        _ => v,
    }
}

impl Resolver {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// A quantity in the canonical unit of `dim`, or an error.
    fn quantity(&mut self, q: &ast::Quantity, dim: Dim, what: &str) -> Option<f64> {
        let Some(unit) = &q.unit else {
            self.err(
                Diagnostic::error("ctool::resolve::missing-unit", format!("{what} needs a unit"))
                    .with_primary(q.span, format!("expected {}", dim.what()))
                    .with_help(format!("write the unit after the number, e.g. {}", dim.example())),
            );
            return None;
        };
        if dim.factor(&unit.text).is_some() {
            return Some(scale(q.number.value, &unit.text));
        }
        let mut d =
            Diagnostic::error("ctool::resolve::bad-unit", format!("`{}` is not {}", unit.text, dim.unit_noun()));
        d = match unit_dim(&unit.text) {
            Some(other) => d.with_primary(unit.span, format!("this is {}", other.what())).with_help(format!(
                "{what} is {}, e.g. {}",
                dim.what(),
                dim.example()
            )),
            None => {
                let alias = match unit.text.to_lowercase().as_str() {
                    "sec" | "secs" | "second" | "seconds" => Some("s"),
                    "msec" | "msecs" | "millisecond" | "milliseconds" => Some("ms"),
                    "mins" | "minute" | "minutes" => Some("min"),
                    "mm/sec" => Some("mm/s"),
                    "m/sec" => Some("m/s"),
                    "percent" | "pct" => Some("%"),
                    _ => None,
                };
                let fits: Vec<&str> = KNOWN_UNITS.iter().copied().filter(|u| dim.factor(u).is_some()).collect();
                let alias = alias.filter(|a| fits.contains(a));
                let label = match alias.or_else(|| did_you_mean(&unit.text, fits.iter().copied())) {
                    Some(s) => format!("unknown unit; did you mean `{s}`?"),
                    None => "unknown unit".to_string(),
                };
                d.with_primary(unit.span, label).with_help(format!("{what} is {}, e.g. {}", dim.what(), dim.example()))
            }
        };
        self.err(d);
        None
    }

    /// A plain number that must not carry a unit.
    fn plain(&mut self, q: &ast::Quantity, what: &str) -> Option<f64> {
        if let Some(u) = &q.unit {
            self.err(
                Diagnostic::error("ctool::resolve::unexpected-unit", format!("{what} takes no unit"))
                    .with_primary(u.span, "remove this unit")
                    .with_help(format!("write {what} as a plain number, e.g. `{}`", q.number.text)),
            );
            return None;
        }
        Some(q.number.value)
    }

    /// A non-negative integer (counts, arm numbers, step numbers).
    fn integer(&mut self, n: &ast::Number, what: &str, min: u64) -> Option<u64> {
        let v = n.value;
        if v.fract() != 0.0 || v < min as f64 || v > u32::MAX as f64 {
            let range = if min == 0 { "a whole number >= 0" } else { "a whole number >= 1" };
            self.err(
                Diagnostic::error("ctool::resolve::bad-integer", format!("{what} must be {range}"))
                    .with_primary(n.span, format!("`{}` is not allowed here", n.text))
                    .with_help(format!("write {what} as {range}, e.g. `{min}`")),
            );
            return None;
        }
        Some(v as u64)
    }

    fn position(&mut self, p: &ast::Position, owner: &str) -> Option<[f64; 3]> {
        if p.coords.len() != 3 {
            let n = p.coords.len();
            let help = if n == 2 {
                format!(
                    "positions have three coordinates (x, y, z) in mm; for a flat layout add z = 0: `({}, {}, 0)`",
                    p.coords[0].text, p.coords[1].text
                )
            } else {
                "positions have three coordinates (x, y, z) in mm, e.g. `(1500, 600, 0)`".to_string()
            };
            self.err(
                Diagnostic::error(
                    "ctool::resolve::position-arity",
                    format!("the position of `{owner}` has {n} coordinate{}, not 3", if n == 1 { "" } else { "s" }),
                )
                .with_primary(p.span, format!("{n} coordinate{}", if n == 1 { "" } else { "s" }))
                .with_help(help),
            );
            return None;
        }
        Some([p.coords[0].value, p.coords[1].value, p.coords[2].value])
    }

    /// `first_kind` declared `name` at `first`; a `second_kind` declares it again.
    fn duplicate(&mut self, first_kind: &str, second_kind: &str, name: &str, first: Span, again: Span) {
        let message = if first_kind == second_kind {
            format!("{first_kind} `{name}` is declared twice")
        } else {
            format!("the name `{name}` of this {second_kind} is already the name of a {first_kind}")
        };
        self.err(
            Diagnostic::error("ctool::resolve::duplicate", message)
                .with_primary(again, "declared again here")
                .with_label(first, format!("first declared here, as a {first_kind}"))
                .with_help("rename or remove one of the two; names of modules and robots must be unique"),
        );
    }

    /// Declared names cannot be patterns.
    fn plain_name(&mut self, name: &Ident, what: &str) -> bool {
        if !name.is_pattern() {
            return true;
        }
        self.err(
            Diagnostic::error("ctool::resolve::star-in-name", format!("the name of a {what} cannot contain `*`"))
                .with_primary(name.span, "`*` is the wildcard of patterns")
                .with_help(format!("rename it, e.g. `{}`", name.text.replace('*', "_"))),
        );
        false
    }

    fn tool(&mut self, t: &ast::Tool) -> Option<Tool> {
        let mut handling: Option<(f64, Span)> = None;
        let mut variation: Option<(f64, Span)> = None;
        let mut start: Option<(StartState, Span)> = None;
        let mut seen_single: IndexMap<&'static str, Span> = IndexMap::new();

        // Declarations first, so references can point forwards.
        let mut modules: Vec<Module> = Vec::new();
        let mut by_name: IndexMap<String, (Span, bool)> = IndexMap::new(); // name -> (span, is_module)
        let mut robots_ast: Vec<&ast::RobotDecl> = Vec::new();
        let mut robots: Vec<Robot> = Vec::new();
        let mut loadports: Vec<Span> = Vec::new();
        let mut ok = true;

        for item in &t.items {
            match item {
                Item::Module(m) => {
                    if let Some(&(first, is_module)) = by_name.get(&m.name.text) {
                        let what = if is_module { "module" } else { "robot" };
                        self.duplicate(what, "module", &m.name.text, first, m.name.span);
                        ok = false;
                        continue;
                    }
                    ok &= self.plain_name(&m.name, m.kind.keyword());
                    by_name.insert(m.name.text.clone(), (m.name.span, true));
                    if m.kind == ast::ModuleKind::LoadPort {
                        loadports.push(m.name.span);
                    }
                    match self.module(m) {
                        Some(md) => modules.push(md),
                        None => {
                            ok = false;
                            // Keep a placeholder so later names still resolve.
                            modules.push(Module {
                                name: m.name.text.clone(),
                                kind: kind_of(m.kind),
                                position: [0.0; 3],
                                process_time: 0.0,
                                wafers: None,
                                steps: Vec::new(),
                                span: m.name.span,
                            });
                        }
                    }
                }
                Item::Robot(r) => {
                    if let Some(&(first, is_module)) = by_name.get(&r.name.text) {
                        let what = if is_module { "module" } else { "robot" };
                        self.duplicate(what, "robot", &r.name.text, first, r.name.span);
                        ok = false;
                        continue;
                    }
                    ok &= self.plain_name(&r.name, "robot");
                    by_name.insert(r.name.text.clone(), (r.name.span, false));
                    match self.robot(r) {
                        Some(rb) => robots.push(rb),
                        None => {
                            ok = false;
                            robots.push(Robot {
                                name: r.name.text.clone(),
                                arms: MAX_ARMS,
                                speed: 1.0,
                                position: [0.0; 3],
                                span: r.name.span,
                                actions: 0..0,
                            });
                        }
                    }
                    robots_ast.push(r);
                }
                _ => {}
            }
        }

        if loadports.is_empty() {
            self.err(
                Diagnostic::error("ctool::resolve::no-loadport", format!("tool `{}` has no load port", t.name.text))
                    .with_primary(t.name.span, "declared here")
                    .with_help("declare the wafer supply, e.g. `loadport LoadPort at (0, 1000, 0)`"),
            );
            ok = false;
        } else if loadports.len() > 1 {
            let mut d = Diagnostic::error(
                "ctool::resolve::many-loadports",
                format!(
                    "tool `{}` has {} load ports; the simulator supports exactly one",
                    t.name.text,
                    loadports.len()
                ),
            )
            .with_primary(loadports[1], "second load port");
            d = d.with_label(loadports[0], "first load port");
            self.err(d.with_help("declare one `loadport`; model other stations as `buffer` or `module`"));
            ok = false;
        }

        let names = Names { modules: &modules, robots: &robots };

        // Settings and the rest.
        let mut recipe: Option<(Vec<Step>, Span)> = None;
        let mut deadlocks = Vec::new();
        let mut reward = RewardWeights::default();
        let mut padding = Padding::default();
        let mut run = RunParams::default();
        let mut options = Options::default();
        let mut single = |this: &mut Self, key: &'static str, span: Span| -> bool {
            if let Some(first) = seen_single.get(key) {
                this.err(
                    Diagnostic::error("ctool::resolve::duplicate-setting", format!("`{key}` is given twice"))
                        .with_primary(span, "given again here")
                        .with_label(*first, "first given here")
                        .with_help(format!("keep one `{key}`")),
                );
                false
            } else {
                seen_single.insert(key, span);
                true
            }
        };
        for item in &t.items {
            match item {
                Item::Handling(h) => {
                    if single(self, "handling", h.span) {
                        match self.quantity(&h.value, Dim::Time, "the handling time") {
                            Some(v) if v < 0.0 => {
                                self.negative(&h.value, "the handling time");
                                ok = false;
                            }
                            Some(v) => handling = Some((v, h.span)),
                            None => ok = false,
                        }
                    }
                }
                Item::Variation(v) => {
                    if single(self, "variation", v.span) {
                        match &v.value {
                            None => variation = Some((0.0, v.span)),
                            Some(q) => match self.quantity(q, Dim::Percent, "the process-time variation") {
                                Some(x) if !(0.0..1.0).contains(&x) => {
                                    self.err(
                                        Diagnostic::error(
                                            "ctool::resolve::out-of-range",
                                            "the process-time variation must be at least 0 % and below 100 %",
                                        )
                                        .with_primary(q.span, "out of range")
                                        .with_help("process times vary by a factor in [1 - v, 1 + v]; write e.g. `variation 10 %`"),
                                    );
                                    ok = false;
                                }
                                Some(x) => variation = Some((x, v.span)),
                                None => ok = false,
                            },
                        }
                    }
                }
                Item::Start(s) => {
                    if single(self, "start", s.span) {
                        start = Some((
                            match s.state {
                                ast::StartState::Empty => StartState::Empty,
                                ast::StartState::Full => StartState::Full,
                            },
                            s.span,
                        ));
                    }
                }
                Item::Recipe(rc) => {
                    if let Some((_, first)) = &recipe {
                        let first = *first;
                        self.err(
                            Diagnostic::error("ctool::resolve::many-recipes", "a tool has exactly one recipe")
                                .with_primary(rc.span, "second recipe")
                                .with_label(first, "first recipe")
                                .with_help("join the two into one linear recipe `A -> B -> ...`"),
                        );
                        ok = false;
                    } else {
                        match self.recipe(rc, &names) {
                            Some(steps) => recipe = Some((steps, rc.span)),
                            None => {
                                ok = false;
                                recipe = Some((Vec::new(), rc.span));
                            }
                        }
                    }
                }
                Item::Settings(b) => {
                    let key = match b.kind {
                        ast::SettingsKind::Reward => "reward",
                        ast::SettingsKind::Padding => "padding",
                        ast::SettingsKind::Run => "run",
                        ast::SettingsKind::Options => "options",
                    };
                    if !single(self, key, b.kind_span) {
                        ok = false;
                        continue;
                    }
                    let good = match b.kind {
                        ast::SettingsKind::Reward => self.reward(b, &mut reward),
                        ast::SettingsKind::Padding => self.padding(b, &mut padding),
                        ast::SettingsKind::Run => self.run(b, &mut run),
                        ast::SettingsKind::Options => self.options(b, &mut options),
                    };
                    ok &= good;
                }
                _ => {}
            }
        }

        let handling = match handling {
            Some((v, _)) => v,
            None => {
                // An invalid `handling` was reported where it was written.
                if !seen_single.contains_key("handling") {
                    self.err(
                        Diagnostic::error(
                            "ctool::resolve::missing-handling",
                            format!("tool `{}` has no handling time", t.name.text),
                        )
                        .with_primary(t.name.span, "declared here")
                        .with_help("add the time of one pick or place, e.g. `handling 1.5 s`"),
                    );
                }
                ok = false;
                0.0
            }
        };

        let recipe_ok = recipe.as_ref().is_some_and(|r| !r.0.is_empty());
        let steps = match recipe {
            Some((steps, _)) => steps,
            None => {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::missing-recipe",
                        format!("tool `{}` has no recipe", t.name.text),
                    )
                    .with_primary(t.name.span, "declared here")
                    .with_help("add the flow, e.g. `recipe LoadPort -> Chamber* -> LoadPort`"),
                );
                ok = false;
                Vec::new()
            }
        };
        // Actions, in robot order then clause order then target order.
        let mut actions = Vec::new();
        let mut ranges = Vec::new();
        for (ri, r) in robots_ast.iter().enumerate() {
            let start_id = actions.len();
            if !self.reach(r, ri, &robots[ri], &names, &mut actions) {
                ok = false;
            }
            ranges.push(start_id..actions.len());
        }

        for item in &t.items {
            if let Item::Deadlock(d) = item {
                match self.deadlock(d, &names, recipe_ok.then_some(steps.len())) {
                    Some(p) => deadlocks.push(p),
                    None => ok = false,
                }
            }
        }

        for (robot, range) in robots.iter_mut().zip(ranges) {
            robot.actions = range;
        }
        // Waypoints of each module: every step that lists it.
        for (k, step) in steps.iter().enumerate() {
            for &m in &step.modules {
                let k = (k + 1) as u32;
                if !modules[m].steps.contains(&k) {
                    modules[m].steps.push(k);
                }
            }
        }

        if let Some(units) = padding.units {
            if (units as usize) < modules.len() && units != 0 {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::padding-too-small",
                        format!("padding for {units} modules is less than the {} declared", modules.len()),
                    )
                    .with_primary(padding.units_span, "too small")
                    .with_help(format!("use at least `units {}`, or 0 for no padding", modules.len())),
                );
                ok = false;
            }
        }
        if let Some(n) = padding.robots {
            if (n as usize) < robots.len() && n != 0 {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::padding-too-small",
                        format!("padding for {n} robots is less than the {} declared", robots.len()),
                    )
                    .with_primary(padding.robots_span, "too small")
                    .with_help(format!("use at least `robots {}`, or 0 for no padding", robots.len())),
                );
                ok = false;
            }
        }

        if !ok || self.diags.has_errors() {
            return None;
        }
        let wafers = modules.iter().find(|m| m.kind == ModuleKind::LoadPort).and_then(|m| m.wafers).unwrap_or(1000);
        Some(Tool {
            name: t.name.text.clone(),
            name_span: t.name.span,
            handling,
            variation: variation.map_or(0.1, |v| v.0),
            start: start.map_or(StartState::Empty, |s| s.0),
            wafers,
            modules,
            robots,
            actions,
            recipe: steps,
            deadlocks,
            reward,
            padding,
            run,
            options,
        })
    }

    fn negative(&mut self, q: &ast::Quantity, what: &str) {
        self.err(
            Diagnostic::error("ctool::resolve::negative", format!("{what} cannot be negative"))
                .with_primary(q.span, "negative")
                .with_help(format!("write {what} as a value >= 0")),
        );
    }

    fn module(&mut self, m: &ast::ModuleDecl) -> Option<Module> {
        let mut at: Option<(Option<[f64; 3]>, Span)> = None;
        let mut process: Option<(Option<f64>, Span)> = None;
        let mut wafers: Option<(Option<u32>, Span)> = None;
        let mut ok = true;
        for a in &m.attrs {
            let (key, first) = match a {
                ast::ModuleAttr::At(..) => ("at", at.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Process(..) => ("process", process.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Wafers(..) => ("wafers", wafers.as_ref().map(|x| x.1)),
            };
            if let Some(first) = first {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::duplicate-attribute",
                        format!("`{key}` is given twice for `{}`", m.name.text),
                    )
                    .with_primary(a.span(), "given again here")
                    .with_label(first, "first given here")
                    .with_help(format!("keep one `{key}`")),
                );
                ok = false;
                continue;
            }
            match a {
                ast::ModuleAttr::At(p, s) => at = Some((self.position(p, &m.name.text), *s)),
                ast::ModuleAttr::Process(q, s) => {
                    if m.kind == ast::ModuleKind::LoadPort {
                        self.err(
                            Diagnostic::error("ctool::resolve::loadport-process", "a load port has no process time")
                                .with_primary(*s, "not allowed on a load port")
                                .with_help("remove `process ...`; wafers are handed out and taken back at once"),
                        );
                        ok = false;
                        continue;
                    }
                    let v = self.quantity(q, Dim::Time, "a process time");
                    let v = match v {
                        Some(v) if v < 0.0 => {
                            self.negative(q, "a process time");
                            None
                        }
                        v => v,
                    };
                    process = Some((v, *s));
                }
                ast::ModuleAttr::Wafers(n, s) => {
                    if m.kind != ast::ModuleKind::LoadPort {
                        self.err(
                            Diagnostic::error(
                                "ctool::resolve::wafers-not-loadport",
                                "only the load port holds a wafer supply",
                            )
                            .with_primary(*s, format!("`{}` is a {}", m.name.text, m.kind.keyword()))
                            .with_help("move `wafers N` to the `loadport` declaration"),
                        );
                        ok = false;
                        continue;
                    }
                    let v = self.integer(n, "the wafer supply", 1).map(|v| v as u32);
                    wafers = Some((v, *s));
                }
            }
        }
        let position = match at {
            Some((Some(p), _)) => Some(p),
            Some((None, _)) => None,
            None => {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::missing-position",
                        format!("{} `{}` has no position", m.kind.keyword(), m.name.text),
                    )
                    .with_primary(m.name.span, "declared here")
                    .with_help("add its coordinates in mm, e.g. `at (1500, 600, 0)`"),
                );
                None
            }
        };
        let process_time = match (m.kind, process) {
            (_, Some((Some(v), _))) => Some(v),
            (_, Some((None, _))) => None,
            (ast::ModuleKind::LoadPort | ast::ModuleKind::Buffer, None) => Some(0.0),
            (kind, None) => {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::missing-process",
                        format!("{} `{}` has no process time", kind.keyword(), m.name.text),
                    )
                    .with_primary(m.name.span, "declared here")
                    .with_help("add e.g. `process 45 s` (a station without processing is a `buffer`)"),
                );
                None
            }
        };
        let wafers = match wafers {
            Some((Some(w), _)) => Some(w),
            Some((None, _)) => {
                ok = false;
                None
            }
            None => None,
        };
        if !ok {
            return None;
        }
        Some(Module {
            name: m.name.text.clone(),
            kind: kind_of(m.kind),
            position: position?,
            process_time: process_time?,
            wafers,
            steps: Vec::new(),
            span: m.name.span,
        })
    }

    fn robot(&mut self, r: &ast::RobotDecl) -> Option<Robot> {
        let mut arms: Option<(Option<u32>, Span)> = None;
        let mut speed: Option<(Option<f64>, Span)> = None;
        let mut at: Option<(Option<[f64; 3]>, Span)> = None;
        let mut ok = true;
        for a in &r.attrs {
            let (key, first) = match a {
                ast::RobotAttr::Arms(..) => ("arms", arms.as_ref().map(|x| x.1)),
                ast::RobotAttr::Speed(..) => ("speed", speed.as_ref().map(|x| x.1)),
                ast::RobotAttr::At(..) => ("at", at.as_ref().map(|x| x.1)),
            };
            if let Some(first) = first {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::duplicate-attribute",
                        format!("`{key}` is given twice for `{}`", r.name.text),
                    )
                    .with_primary(a.span(), "given again here")
                    .with_label(first, "first given here")
                    .with_help(format!("keep one `{key}`")),
                );
                ok = false;
                continue;
            }
            match a {
                ast::RobotAttr::Arms(n, s) => {
                    let v = self.integer(n, "the arm count", 1).map(|v| v as u32);
                    let v = match v {
                        Some(v) if v > MAX_ARMS => {
                            self.err(
                                Diagnostic::error(
                                    "ctool::resolve::too-many-arms",
                                    format!("robot `{}` has {v} arms; at most {MAX_ARMS} are supported", r.name.text),
                                )
                                .with_primary(n.span, "too many arms")
                                .with_help(
                                    "use `arms 1` or `arms 2` (the observation layout holds two arms per robot)",
                                ),
                            );
                            None
                        }
                        v => v,
                    };
                    arms = Some((v, *s));
                }
                ast::RobotAttr::Speed(q, s) => {
                    let v = match self.quantity(q, Dim::Speed, "a robot speed") {
                        Some(v) if v <= 0.0 => {
                            self.err(
                                Diagnostic::error(
                                    "ctool::resolve::bad-speed",
                                    format!("robot `{}` must have a positive speed", r.name.text),
                                )
                                .with_primary(q.span, if v == 0.0 { "zero speed" } else { "negative speed" })
                                .with_help("give the travel speed in mm/s, e.g. `speed 1000 mm/s`"),
                            );
                            None
                        }
                        v => v,
                    };
                    speed = Some((v, *s));
                }
                ast::RobotAttr::At(p, s) => at = Some((self.position(p, &r.name.text), *s)),
            }
        }
        let need = |this: &mut Self, present: bool, what: &str, example: &str| {
            if !present {
                this.err(
                    Diagnostic::error(
                        "ctool::resolve::missing-attribute",
                        format!("robot `{}` has no {what}", r.name.text),
                    )
                    .with_primary(r.name.span, "declared here")
                    .with_help(format!("add {example}")),
                );
            }
        };
        need(self, arms.is_some(), "arm count", "e.g. `arms 2` after the robot's name");
        need(self, speed.is_some(), "speed", "e.g. `speed 1000 mm/s` after the robot's name");
        need(self, at.is_some(), "start position", "e.g. `at (2000, 1000, 0)` after the robot's name");
        if !ok {
            return None;
        }
        Some(Robot {
            name: r.name.text.clone(),
            arms: arms?.0?,
            speed: speed?.0?,
            position: at?.0?,
            span: r.name.span,
            actions: 0..0,
        })
    }

    /// Expands a pattern (or plain name) to module indices.
    fn expand(&mut self, p: &Ident, names: &Names<'_>, context: &str) -> Option<Vec<usize>> {
        if let Some(star) = p.text.find('*') {
            if star + 1 != p.text.len() {
                self.err(
                    Diagnostic::error("ctool::resolve::bad-pattern", format!("`{}` has text after its `*`", p.text))
                        .with_primary(p.span, "the `*` must come last")
                        .with_help(format!(
                            "a pattern matches by prefix: `{}*` matches every module whose name starts with `{}`",
                            &p.text[..star],
                            &p.text[..star]
                        )),
                );
                return None;
            }
            let prefix = &p.text[..star];
            let hits: Vec<usize> =
                names.modules.iter().enumerate().filter(|(_, m)| m.name.starts_with(prefix)).map(|(i, _)| i).collect();
            if hits.is_empty() {
                let mut d =
                    Diagnostic::error("ctool::resolve::empty-pattern", format!("`{}` matches no module", p.text))
                        .with_primary(p.span, format!("no module name starts with `{prefix}`"));
                let prefixes: Vec<String> = names.modules.iter().map(|m| m.name.clone()).collect();
                d = match did_you_mean(
                    prefix,
                    prefixes.iter().map(|s| {
                        let cut = s.len().min(prefix.len());
                        &s[..cut]
                    }),
                ) {
                    Some(close) => d.with_help(format!("did you mean `{close}*`?")),
                    None => d.with_help(format!("{context}: check the module names declared in this tool")),
                };
                self.err(d);
                return None;
            }
            return Some(hits);
        }
        if let Some(i) = names.modules.iter().position(|m| m.name == p.text) {
            return Some(vec![i]);
        }
        let mut d = Diagnostic::error("ctool::resolve::unknown-module", format!("unknown module `{}`", p.text));
        if names.robots.iter().any(|r| r.name == p.text) {
            d = d
                .with_primary(p.span, "this is a robot, not a module")
                .with_help(format!("{context} names modules; robots are not places wafers can go"));
        } else {
            d = d.with_primary(p.span, "not declared");
            d = match did_you_mean(&p.text, names.modules.iter().map(|m| m.name.as_str())) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d.with_help(format!("declare it, e.g. `module {} at (0, 0, 0) process 10 s`", p.text)),
            };
        }
        self.err(d);
        None
    }

    fn recipe(&mut self, rc: &ast::Recipe, names: &Names<'_>) -> Option<Vec<Step>> {
        let mut steps = Vec::new();
        let mut ok = true;
        for s in &rc.steps {
            let mut modules = Vec::new();
            let mut spans = Vec::new();
            for p in &s.patterns {
                match self.expand(p, names, "a recipe step") {
                    Some(ms) => {
                        for m in ms {
                            if modules.contains(&m) {
                                self.diags.push(
                                    Diagnostic::warning(
                                        "ctool::resolve::duplicate-target",
                                        format!("`{}` is listed twice in this step", names.modules[m].name),
                                    )
                                    .with_primary(p.span, "listed again")
                                    .with_help("remove the repetition"),
                                );
                                continue;
                            }
                            modules.push(m);
                            spans.push(p.span);
                        }
                    }
                    None => ok = false,
                }
            }
            steps.push(Step { modules, spans, span: s.span });
        }
        ok.then_some(steps)
    }

    fn reach(
        &mut self,
        r: &ast::RobotDecl,
        ri: usize,
        robot: &Robot,
        names: &Names<'_>,
        out: &mut Vec<Action>,
    ) -> bool {
        let mut ok = true;
        let noops: Vec<&ast::Reach> = r.reach.iter().filter(|c| c.kind == ast::ReachKind::Noop).collect();
        if noops.len() > 1 {
            self.err(
                Diagnostic::error(
                    "ctool::resolve::duplicate-noop",
                    format!("robot `{}` has more than one `noop`", r.name.text),
                )
                .with_primary(noops[1].span, "second `noop`")
                .with_label(noops[0].span, "first `noop`")
                .with_help(
                    "a robot has exactly one no-op action; keep one `noop` clause (or none: it then comes first)",
                ),
            );
            ok = false;
        }
        if noops.is_empty() {
            out.push(Action {
                robot: ri,
                command: Command::NoOp,
                arm: 0,
                target: None,
                span: r.name.span,
                clause: r.name.span,
            });
        }
        for c in &r.reach {
            let command = match c.kind {
                ast::ReachKind::Noop => {
                    if std::ptr::eq(c, noops[0]) {
                        out.push(Action {
                            robot: ri,
                            command: Command::NoOp,
                            arm: 0,
                            target: None,
                            span: c.span,
                            clause: c.span,
                        });
                    }
                    continue;
                }
                ast::ReachKind::Pick => Command::Pick,
                ast::ReachKind::Place => Command::Place,
                ast::ReachKind::Move => Command::Move,
            };
            // Arms: as listed, or every arm.
            let arms: Vec<(u32, Span)> = match (&c.arms, command) {
                (_, Command::Move) => vec![(0, c.span)],
                (None, _) => (1..=robot.arms).map(|a| (a, c.span)).collect(),
                (Some(list), _) => {
                    let mut v = Vec::new();
                    for n in list {
                        match self.integer(n, "an arm number", 1) {
                            Some(a) if a as u32 > robot.arms => {
                                self.err(no_such_arm(&r.name.text, &a.to_string(), robot.arms, n.span));
                                ok = false;
                            }
                            Some(a) => v.push((a as u32, n.span)),
                            None => ok = false,
                        }
                    }
                    v
                }
            };
            let mut targets: Vec<(usize, Span)> = Vec::new();
            for p in &c.targets {
                match self.expand(p, names, &format!("a `{}` clause", c.kind.keyword())) {
                    Some(ms) => {
                        for m in ms {
                            if targets.iter().any(|t| t.0 == m) {
                                self.diags.push(
                                    Diagnostic::warning("ctool::resolve::duplicate-target", format!("`{}` is listed twice in this clause", names.modules[m].name))
                                        .with_primary(p.span, "listed again; this creates a duplicate action")
                                        .with_help("remove the repetition (the reference keeps duplicate actions, so ctool does too)"),
                                );
                            }
                            targets.push((m, p.span));
                        }
                    }
                    None => ok = false,
                }
            }
            for &(arm, _) in &arms {
                for &(t, span) in &targets {
                    out.push(Action { robot: ri, command, arm, target: Some(t), span, clause: c.span });
                }
            }
        }
        ok
    }

    fn deadlock(&mut self, d: &ast::Deadlock, names: &Names<'_>, n_steps: Option<usize>) -> Option<DeadlockPattern> {
        let mut ok = true;
        let mut holding: Option<(Vec<(usize, u32, Span)>, Span)> = None;
        let mut full: Option<(Vec<(usize, Span)>, Span)> = None;
        let mut steps: Option<(Vec<u32>, Span)> = None;
        for c in &d.clauses {
            let (key, first) = match c {
                ast::DeadlockClause::Holding(..) => ("holding", holding.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Full(..) => ("full", full.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Step(..) => ("step", steps.as_ref().map(|h| h.1)),
            };
            if let Some(first) = first {
                self.err(
                    Diagnostic::error(
                        "ctool::resolve::duplicate-clause",
                        format!("`{key}` is given twice in this deadlock pattern"),
                    )
                    .with_primary(c.span(), "given again here")
                    .with_label(first, "first given here")
                    .with_help(format!("list everything in one `{key}` clause, separated by commas")),
                );
                ok = false;
                continue;
            }
            match c {
                ast::DeadlockClause::Holding(items, s) => {
                    let mut v = Vec::new();
                    for it in items {
                        match self.arm_ref(it, names) {
                            Some(x) => v.push(x),
                            None => ok = false,
                        }
                    }
                    holding = Some((v, *s));
                }
                ast::DeadlockClause::Full(items, s) => {
                    let mut v = Vec::new();
                    for it in items {
                        match self.expand(it, names, "a deadlock pattern") {
                            Some(ms) => v.extend(ms.into_iter().map(|m| (m, it.span))),
                            None => ok = false,
                        }
                    }
                    full = Some((v, *s));
                }
                ast::DeadlockClause::Step(items, s) => {
                    let mut v = Vec::new();
                    for n in items {
                        match self.integer(n, "a recipe step number", 1) {
                            Some(k) if n_steps.is_some_and(|n| k as usize > n) => {
                                let n_steps = n_steps.unwrap_or(0);
                                self.err(
                                    Diagnostic::error(
                                        "ctool::resolve::no-such-step",
                                        format!("the recipe has no step {k}"),
                                    )
                                    .with_primary(n.span, format!("the recipe has {n_steps} steps"))
                                    .with_help(format!("steps are numbered 1 to {n_steps} in recipe order")),
                                );
                                ok = false;
                            }
                            Some(k) => v.push(k as u32),
                            None => ok = false,
                        }
                    }
                    steps = Some((v, *s));
                }
            }
        }
        let what = d
            .label
            .as_ref()
            .map_or("this deadlock pattern".to_string(), |l| format!("deadlock pattern \"{}\"", l.text));
        if holding.is_none() {
            self.err(
                Diagnostic::error("ctool::resolve::deadlock-without-holding", format!("{what} names no robot arm"))
                    .with_primary(d.span.start_span(8), "here")
                    .with_help("add the arms it is about, e.g. `holding VTM.1, VTM.2`; a pattern applies to the robots it names"),
            );
            ok = false;
        }
        if steps.is_none() {
            self.err(
                Diagnostic::error("ctool::resolve::deadlock-without-step", format!("{what} has no `step` clause"))
                    .with_primary(d.span.start_span(8), "here")
                    .with_help("add the recipe step of the wafer whose pick it forbids, e.g. `step 2`"),
            );
            ok = false;
        }
        if !ok {
            return None;
        }
        let (holding, _) = holding?;
        let mut robots: Vec<usize> = Vec::new();
        for &(r, _, _) in &holding {
            if !robots.contains(&r) {
                robots.push(r);
            }
        }
        Some(DeadlockPattern {
            label: d.label.as_ref().map(|l| l.text.clone()),
            holding: holding.iter().map(|&(r, a, s)| ArmRef { robot: r, arm: a, span: s }).collect(),
            full: full
                .map(|f| f.0)
                .unwrap_or_default()
                .into_iter()
                .map(|(m, s)| ModuleRef { module: m, span: s })
                .collect(),
            steps: steps?.0,
            robots,
            span: d.span,
        })
    }

    /// `ROBOT.ARM`: the part after the last `.` is the arm number.
    fn arm_ref(&mut self, it: &Ident, names: &Names<'_>) -> Option<(usize, u32, Span)> {
        let Some(dot) = it.text.rfind('.') else {
            self.err(
                Diagnostic::error("ctool::resolve::bad-arm-ref", format!("`{}` is not an arm", it.text))
                    .with_primary(it.span, "expected `ROBOT.ARM`")
                    .with_help(format!("name the robot and the arm number, e.g. `{}.1`", it.text)),
            );
            return None;
        };
        let (rname, arm) = (&it.text[..dot], &it.text[dot + 1..]);
        let Some(ri) = names.robots.iter().position(|r| r.name == rname) else {
            let mut d = Diagnostic::error("ctool::resolve::unknown-robot", format!("unknown robot `{rname}`"))
                .with_primary(Span::new(it.span.start, it.span.start + dot), "no robot has this name");
            d = match did_you_mean(rname, names.robots.iter().map(|r| r.name.as_str())) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d.with_help(format!(
                    "robots declared in this tool: {}",
                    names.robots.iter().map(|r| format!("`{}`", r.name)).collect::<Vec<_>>().join(", ")
                )),
            };
            self.err(d);
            return None;
        };
        let robot = &names.robots[ri];
        let arm_span = Span::new(it.span.start + dot + 1, it.span.end);
        match arm.parse::<u32>() {
            Ok(a) if a >= 1 && a <= robot.arms => Some((ri, a, it.span)),
            _ => {
                self.err(no_such_arm(rname, arm, robot.arms, arm_span));
                None
            }
        }
    }

    fn check_keys(&mut self, b: &ast::SettingsBlock, known: &[&str]) -> bool {
        let mut ok = true;
        let mut seen: IndexMap<&str, Span> = IndexMap::new();
        for e in &b.entries {
            if !known.contains(&e.key.text.as_str()) {
                let mut d = Diagnostic::error(
                    "ctool::resolve::unknown-setting",
                    format!("unknown setting `{}` in `{}`", e.key.text, b.kind.keyword()),
                )
                .with_primary(e.key.span, "unknown");
                let list = known.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                d = match did_you_mean(&e.key.text, known.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`? (`{}` takes {list})", b.kind.keyword())),
                    None => d.with_help(format!("`{}` takes {list}", b.kind.keyword())),
                };
                self.err(d);
                ok = false;
            } else if let Some(first) = seen.get(e.key.text.as_str()) {
                self.err(
                    Diagnostic::error("ctool::resolve::duplicate-setting", format!("`{}` is given twice", e.key.text))
                        .with_primary(e.key.span, "given again here")
                        .with_label(*first, "first given here")
                        .with_help(format!("keep one `{}`", e.key.text)),
                );
                ok = false;
            } else {
                seen.insert(&e.key.text, e.key.span);
            }
        }
        ok
    }

    fn number_value<'a>(&mut self, e: &'a ast::Setting) -> Option<&'a ast::Quantity> {
        match &e.value {
            ast::SettingValue::Quantity(q) => Some(q),
            ast::SettingValue::Word(w) => {
                self.err(
                    Diagnostic::error("ctool::resolve::expected-number", format!("`{}` takes a number", e.key.text))
                        .with_primary(w.span, "not a number")
                        .with_help(format!("write e.g. `{}`", number_example(&e.key.text))),
                );
                None
            }
        }
    }

    fn reward(&mut self, b: &ast::SettingsBlock, w: &mut RewardWeights) -> bool {
        let mut ok = self.check_keys(b, RewardWeights::KEYS);
        for e in &b.entries {
            if !RewardWeights::KEYS.contains(&e.key.text.as_str()) {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                ok = false;
                continue;
            };
            match self.plain(q, "a reward weight") {
                Some(v) if v < 0.0 => {
                    self.err(
                        Diagnostic::error(
                            "ctool::resolve::negative-weight",
                            format!("reward weight `{}` is negative", e.key.text),
                        )
                        .with_primary(q.span, "negative")
                        .with_help("weights are >= 0; penalties (`idle_move`, `pending_time`) already subtract"),
                    );
                    ok = false;
                }
                Some(v) => w.set(&e.key.text, v),
                None => ok = false,
            }
        }
        ok
    }

    fn padding(&mut self, b: &ast::SettingsBlock, p: &mut Padding) -> bool {
        let mut ok = self.check_keys(b, &["units", "robots"]);
        for e in &b.entries {
            let key = e.key.text.as_str();
            if key != "units" && key != "robots" {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                ok = false;
                continue;
            };
            if self.plain(q, "a padding").is_none() {
                ok = false;
                continue;
            }
            match self.integer(&q.number, "a padding", 0) {
                Some(v) if key == "units" => {
                    p.units = Some(v as u32);
                    p.units_span = q.span;
                }
                Some(v) => {
                    p.robots = Some(v as u32);
                    p.robots_span = q.span;
                }
                None => ok = false,
            }
        }
        ok
    }

    fn run(&mut self, b: &ast::SettingsBlock, r: &mut RunParams) -> bool {
        let mut ok = self.check_keys(b, &["horizon", "dt"]);
        for e in &b.entries {
            let key = e.key.text.as_str();
            if key != "horizon" && key != "dt" {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                ok = false;
                continue;
            };
            let what = if key == "horizon" { "the episode length" } else { "the time step" };
            match self.quantity(q, Dim::Time, what) {
                Some(v) if key == "horizon" && v <= 0.0 => {
                    self.err(
                        Diagnostic::error("ctool::resolve::out-of-range", "the episode length must be positive")
                            .with_primary(q.span, "not positive")
                            .with_help("write e.g. `horizon 1000 s`"),
                    );
                    ok = false;
                }
                Some(v) if v < 0.0 => {
                    self.negative(q, what);
                    ok = false;
                }
                Some(v) if key == "horizon" => r.horizon = v,
                Some(v) => r.dt = v,
                None => ok = false,
            }
        }
        ok
    }

    fn options(&mut self, b: &ast::SettingsBlock, o: &mut Options) -> bool {
        let mut ok = self.check_keys(b, &["selection", "pair_actions", "random_init_states"]);
        for e in &b.entries {
            match (e.key.text.as_str(), &e.value) {
                ("selection", ast::SettingValue::Word(w)) if w.text == "sequential" => o.sequential = true,
                ("selection", ast::SettingValue::Word(w)) if w.text == "free" => o.sequential = false,
                ("selection", v) => {
                    self.bad_word(v.span(), "selection", "`sequential` or `free`");
                    ok = false;
                }
                ("pair_actions", ast::SettingValue::Word(w)) if w.text == "on" => o.pair_actions = true,
                ("pair_actions", ast::SettingValue::Word(w)) if w.text == "off" => o.pair_actions = false,
                ("pair_actions", v) => {
                    self.bad_word(v.span(), "pair_actions", "`on` or `off`");
                    ok = false;
                }
                ("random_init_states", _) => {
                    let Some(q) = self.number_value(e) else {
                        ok = false;
                        continue;
                    };
                    match self.plain(q, "a count").and_then(|_| self.integer(&q.number, "a count", 0)) {
                        Some(v) => o.random_init_states = v as u32,
                        None => ok = false,
                    }
                }
                _ => {}
            }
        }
        ok
    }

    fn bad_word(&mut self, span: Span, key: &str, allowed: &str) {
        self.err(
            Diagnostic::error("ctool::resolve::bad-value", format!("`{key}` takes {allowed}"))
                .with_primary(span, "not allowed here")
                .with_help(format!("write `{key}` followed by {allowed}")),
        );
    }
}

/// `robot` has no arm `arm`: the same diagnostic for reach clauses
/// (`pick arm 3 from ...`) and deadlock patterns (`holding R.3`).
fn no_such_arm(robot: &str, arm: &str, arms: u32, span: Span) -> Diagnostic {
    let help =
        if arms == 1 { format!("`{robot}` has one arm, arm `1`") } else { format!("arms are numbered 1 to {arms}") };
    Diagnostic::error("ctool::resolve::no-such-arm", format!("robot `{robot}` has no arm `{arm}`"))
        .with_primary(span, format!("`{robot}` has {arms} arm{}", if arms == 1 { "" } else { "s" }))
        .with_help(help)
}

/// A valid setting with a number, for the help of `expected-number`.
fn number_example(key: &str) -> String {
    match key {
        "horizon" => "horizon 1000 s".to_string(),
        "dt" => "dt 0.1 s".to_string(),
        "units" => "units 60".to_string(),
        "robots" => "robots 10".to_string(),
        "random_init_states" => "random_init_states 100".to_string(),
        // Reward weights are plain numbers.
        k => format!("{k} 1"),
    }
}

struct Names<'a> {
    modules: &'a [Module],
    robots: &'a [Robot],
}

fn kind_of(k: ast::ModuleKind) -> ModuleKind {
    match k {
        ast::ModuleKind::LoadPort => ModuleKind::LoadPort,
        ast::ModuleKind::Airlock => ModuleKind::Airlock,
        ast::ModuleKind::Process => ModuleKind::Process,
        ast::ModuleKind::Buffer => ModuleKind::Buffer,
    }
}

trait StartSpan {
    fn start_span(self, len: usize) -> Span;
}

impl StartSpan for Span {
    /// The first `len` bytes (the keyword of a statement).
    fn start_span(self, len: usize) -> Span {
        Span::new(self.start, (self.start + len).min(self.end))
    }
}
