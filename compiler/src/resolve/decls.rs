//! Declarations and tool-level statements: modules and robots (with their
//! attributes and the one load port), `handling`, `variation`, `start` and
//! the recipe.

use super::units::Dim;
use super::{given_twice, Names, Resolver, Statements, MAX_ARMS};
use crate::codes;
use crate::model::{Clean, Module, ModuleKind, Residency, Robot, StartState, Step};
use ctool_grammar::ast::{self, Ident, Item, Span};
use ctool_grammar::diag::Diagnostic;
use indexmap::IndexMap;

/// The modules and robots of a tool, in declaration order. A declaration
/// with a mistake still gets an entry (a placeholder) so that later names
/// still resolve; a repeated name gets none.
pub(super) struct Decls<'t> {
    pub(super) modules: Vec<Module>,
    pub(super) robots: Vec<Robot>,
    /// The declaration of each robot, in the order of `robots`.
    pub(super) robot_decls: Vec<&'t ast::RobotDecl>,
}

impl Resolver {
    /// Every module and robot declaration, then the load-port count.
    pub(super) fn declarations<'t>(&mut self, t: &'t ast::Tool) -> Decls<'t> {
        let mut decls = Decls { modules: Vec::new(), robots: Vec::new(), robot_decls: Vec::new() };
        // Modules and robots share one namespace: name -> (span, is_module).
        let mut by_name: IndexMap<String, (Span, bool)> = IndexMap::new();
        let mut loadports: Vec<Span> = Vec::new();
        for item in &t.items {
            match item {
                Item::Module(m) => {
                    if let Some(&(first, is_module)) = by_name.get(&m.name.text) {
                        let what = if is_module { "module" } else { "robot" };
                        self.duplicate(what, "module", &m.name.text, first, m.name.span);
                        continue;
                    }
                    self.plain_name(&m.name, m.kind.keyword());
                    by_name.insert(m.name.text.clone(), (m.name.span, true));
                    if m.kind == ast::ModuleKind::LoadPort {
                        loadports.push(m.name.span);
                    }
                    let module = self.module(m).unwrap_or_else(|| Module {
                        name: m.name.text.clone(),
                        kind: kind_of(m.kind),
                        position: [0.0; 3],
                        process_time: 0.0,
                        wafers: None,
                        residency: None,
                        clean: None,
                        steps: Vec::new(),
                        span: m.name.span,
                    });
                    decls.modules.push(module);
                }
                Item::Robot(r) => {
                    if let Some(&(first, is_module)) = by_name.get(&r.name.text) {
                        let what = if is_module { "module" } else { "robot" };
                        self.duplicate(what, "robot", &r.name.text, first, r.name.span);
                        continue;
                    }
                    self.plain_name(&r.name, "robot");
                    by_name.insert(r.name.text.clone(), (r.name.span, false));
                    let robot = self.robot(r).unwrap_or_else(|| Robot {
                        name: r.name.text.clone(),
                        arms: MAX_ARMS,
                        speed: 1.0,
                        position: [0.0; 3],
                        span: r.name.span,
                        actions: 0..0,
                    });
                    decls.robots.push(robot);
                    decls.robot_decls.push(r);
                }
                _ => {}
            }
        }
        self.one_loadport(t, &loadports);
        decls
    }

    /// A tool has exactly one load port; `loadports` are the names of those declared.
    fn one_loadport(&mut self, t: &ast::Tool, loadports: &[Span]) {
        if loadports.is_empty() {
            self.err(
                Diagnostic::error(codes::resolve::NO_LOADPORT, format!("tool `{}` has no load port", t.name.text))
                    .with_primary(t.name.span, "declared here")
                    .with_help("declare the wafer supply, e.g. `loadport LoadPort at (0, 1000, 0)`"),
            );
        } else if loadports.len() > 1 {
            let mut d = Diagnostic::error(
                codes::resolve::MANY_LOADPORTS,
                format!(
                    "tool `{}` has {} load ports; the simulator supports exactly one",
                    t.name.text,
                    loadports.len()
                ),
            )
            .with_primary(loadports[1], "second load port");
            d = d.with_label(loadports[0], "first load port");
            self.err(d.with_help("declare one `loadport`; model other stations as `buffer` or `module`"));
        }
    }

    /// `first_kind` declared `name` at `first`; a `second_kind` declares it again.
    fn duplicate(&mut self, first_kind: &str, second_kind: &str, name: &str, first: Span, again: Span) {
        let message = if first_kind == second_kind {
            format!("{first_kind} `{name}` is declared twice")
        } else {
            format!("the name `{name}` of this {second_kind} is already the name of a {first_kind}")
        };
        self.err(
            Diagnostic::error(codes::resolve::DUPLICATE, message)
                .with_primary(again, "declared again here")
                .with_label(first, format!("first declared here, as a {first_kind}"))
                .with_help("rename or remove one of the two; names of modules and robots must be unique"),
        );
    }

    /// Declared names cannot be patterns.
    fn plain_name(&mut self, name: &Ident, what: &str) {
        if !name.is_pattern() {
            return;
        }
        self.err(
            Diagnostic::error(codes::resolve::STAR_IN_NAME, format!("the name of a {what} cannot contain `*`"))
                .with_primary(name.span, "`*` is the wildcard of patterns")
                .with_help(format!("rename it, e.g. `{}`", name.text.replace('*', "_"))),
        );
    }

    /// `(x, y, z)` in mm.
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
                    codes::resolve::POSITION_ARITY,
                    format!("the position of `{owner}` has {n} coordinate{}, not 3", if n == 1 { "" } else { "s" }),
                )
                .with_primary(p.span, format!("{n} coordinate{}", if n == 1 { "" } else { "s" }))
                .with_help(help),
            );
            return None;
        }
        Some([p.coords[0].value, p.coords[1].value, p.coords[2].value])
    }

    /// A module declaration; `None` when it has a mistake.
    fn module(&mut self, m: &ast::ModuleDecl) -> Option<Module> {
        let mut at: Option<(Option<[f64; 3]>, Span)> = None;
        let mut process: Option<(Option<f64>, Span)> = None;
        let mut wafers: Option<(Option<u32>, Span)> = None;
        let mut residency: Option<(Option<Residency>, Span)> = None;
        let mut clean: Option<(Option<Clean>, Span)> = None;
        let mut ok = true;
        for a in &m.attrs {
            let (key, first) = match a {
                ast::ModuleAttr::At(..) => ("at", at.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Process(..) => ("process", process.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Wafers(..) => ("wafers", wafers.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Residency { .. } => ("residency", residency.as_ref().map(|x| x.1)),
                ast::ModuleAttr::Clean { .. } => ("clean", clean.as_ref().map(|x| x.1)),
            };
            if let Some(first) = first {
                let within = format!("for `{}`", m.name.text);
                self.err(given_twice(codes::resolve::DUPLICATE_ATTRIBUTE, key, Some(&within), a.span(), first));
                ok = false;
                continue;
            }
            match a {
                ast::ModuleAttr::At(p, s) => at = Some((self.position(p, &m.name.text), *s)),
                ast::ModuleAttr::Process(q, s) => {
                    if m.kind == ast::ModuleKind::LoadPort {
                        self.err(
                            Diagnostic::error(codes::resolve::LOADPORT_PROCESS, "a load port has no process time")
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
                                codes::resolve::WAFERS_NOT_LOADPORT,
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
                ast::ModuleAttr::Residency { limit, scrap, span } => {
                    if m.kind == ast::ModuleKind::LoadPort {
                        self.err(
                            Diagnostic::error(codes::resolve::LOADPORT_RESIDENCY, "a load port has no residency limit")
                                .with_primary(*span, "not allowed on a load port")
                                .with_help("a residency limit belongs to the chamber a finished wafer waits in"),
                        );
                        ok = false;
                        continue;
                    }
                    let v = match self.quantity(limit, Dim::Time, "a residency limit") {
                        Some(v) if v <= 0.0 => {
                            self.err(
                                Diagnostic::error(
                                    codes::resolve::RESIDENCY_ZERO,
                                    format!("the residency limit of `{}` must be above 0 s", m.name.text),
                                )
                                .with_primary(limit.span, "not above 0")
                                .with_help(
                                    "the limit is how long a finished wafer may wait to be picked, e.g. `residency \
                                     20 s`; remove it if the wafer may wait for ever",
                                ),
                            );
                            None
                        }
                        Some(v) => Some(Residency { limit: v, scrap: scrap.is_some() }),
                        None => None,
                    };
                    if v.is_none() {
                        ok = false;
                    }
                    residency = Some((v, *span));
                }
                ast::ModuleAttr::Clean { every, time, span } => {
                    if m.kind == ast::ModuleKind::LoadPort {
                        self.err(
                            Diagnostic::error(codes::resolve::LOADPORT_CLEAN, "a load port is not cleaned")
                                .with_primary(*span, "not allowed on a load port")
                                .with_help("cleaning belongs to the chambers; remove `clean ...` here"),
                        );
                        ok = false;
                        continue;
                    }
                    let n = self.integer(every, "the wafers between cleanings", 0);
                    let t = match self.quantity(time, Dim::Time, "a cleaning time") {
                        Some(t) if t < 0.0 => {
                            self.negative(time, "a cleaning time");
                            None
                        }
                        t => t,
                    };
                    let zero = match (n, t) {
                        (Some(0), _) => Some((every.span, "cleaning every 0 wafers")),
                        (_, Some(0.0)) => Some((time.span, "a cleaning of 0 s")),
                        _ => None,
                    };
                    if let Some((at, what)) = zero {
                        self.err(
                            Diagnostic::error(codes::resolve::CLEAN_ZERO, format!("`{}` has {what}", m.name.text))
                                .with_primary(at, "must be above 0")
                                .with_help(
                                    "write e.g. `clean every 25 wafers for 120 s` (cleaned after every 25th \
                                     wafer, for 120 s); remove `clean` for a module that is never cleaned",
                                ),
                        );
                    }
                    let v = match (n, t, zero) {
                        (Some(n), Some(t), None) => Some(Clean { every: n as u32, time: t }),
                        _ => None,
                    };
                    if v.is_none() {
                        ok = false;
                    }
                    clean = Some((v, *span));
                }
            }
        }
        let position = match at {
            Some((Some(p), _)) => Some(p),
            Some((None, _)) => None,
            None => {
                self.err(
                    Diagnostic::error(
                        codes::resolve::MISSING_POSITION,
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
                        codes::resolve::MISSING_PROCESS,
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
            residency: residency.and_then(|r| r.0),
            clean: clean.and_then(|c| c.0),
            steps: Vec::new(),
            span: m.name.span,
        })
    }

    /// A robot declaration without its reach; `None` when it has a mistake.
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
                let within = format!("for `{}`", r.name.text);
                self.err(given_twice(codes::resolve::DUPLICATE_ATTRIBUTE, key, Some(&within), a.span(), first));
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
                                    codes::resolve::TOO_MANY_ARMS,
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
                                    codes::resolve::BAD_SPEED,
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
                        codes::resolve::MISSING_ATTRIBUTE,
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

    /// `handling 1.5 s`: the time of one pick or place.
    pub(super) fn handling(&mut self, h: &ast::Handling, s: &mut Statements) {
        if !self.once(&mut s.seen, "handling", h.span) {
            return;
        }
        s.handling = match self.quantity(&h.value, Dim::Time, "the handling time") {
            Some(v) if v < 0.0 => {
                self.negative(&h.value, "the handling time");
                None
            }
            v => v,
        };
    }

    /// `variation 10 %` or `variation none`: the spread of process times.
    pub(super) fn variation(&mut self, v: &ast::Variation, s: &mut Statements) {
        if !self.once(&mut s.seen, "variation", v.span) {
            return;
        }
        let Some(q) = &v.value else {
            s.variation = Some(0.0);
            return;
        };
        s.variation = match self.quantity(q, Dim::Percent, "the process-time variation") {
            Some(x) if !(0.0..1.0).contains(&x) => {
                self.err(
                    Diagnostic::error(
                        codes::resolve::OUT_OF_RANGE,
                        "the process-time variation must be at least 0 % and below 100 %",
                    )
                    .with_primary(q.span, "out of range")
                    .with_help("process times vary by a factor in [1 - v, 1 + v]; write e.g. `variation 10 %`"),
                );
                None
            }
            x => x,
        };
    }

    /// `start empty` or `start full`.
    pub(super) fn start(&mut self, st: &ast::Start, s: &mut Statements) {
        if self.once(&mut s.seen, "start", st.span) {
            s.start = Some(match st.state {
                ast::StartState::Empty => StartState::Empty,
                ast::StartState::Full => StartState::Full,
            });
        }
    }

    /// A `recipe` statement: its steps (`None` when it has a mistake),
    /// kept for [`Resolver::flow`] in source order.
    pub(super) fn recipe_statement(&mut self, rc: &ast::Recipe, names: &Names<'_>, s: &mut Statements) {
        let steps = self.recipe(rc, names);
        s.recipes.push((rc.name.clone(), steps, rc.span));
    }

    /// The steps of a recipe, patterns expanded.
    pub(super) fn recipe(&mut self, rc: &ast::Recipe, names: &Names<'_>) -> Option<Vec<Step>> {
        let mut steps = Vec::new();
        let mut ok = true;
        for s in &rc.steps {
            let mut modules = Vec::new();
            // A set beside the list: a step may list tens of thousands of modules.
            let mut listed = std::collections::BTreeSet::new();
            let mut spans = Vec::new();
            for p in &s.patterns {
                match self.expand(p, names, "a recipe step") {
                    Some(ms) => {
                        for m in ms {
                            if !listed.insert(m) {
                                self.diags.push(
                                    Diagnostic::warning(
                                        codes::resolve::DUPLICATE_TARGET,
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

    /// The handling time. A missing `handling` is reported here; an invalid
    /// one (`given`) was reported where it was written.
    pub(super) fn required_handling(&mut self, t: &ast::Tool, handling: Option<f64>, given: bool) -> f64 {
        if let Some(v) = handling {
            return v;
        }
        if !given {
            self.err(
                Diagnostic::error(
                    codes::resolve::MISSING_HANDLING,
                    format!("tool `{}` has no handling time", t.name.text),
                )
                .with_primary(t.name.span, "declared here")
                .with_help("add the time of one pick or place, e.g. `handling 1.5 s`"),
            );
        }
        0.0
    }
}

/// The model's module kind of a declared kind.
fn kind_of(k: ast::ModuleKind) -> ModuleKind {
    match k {
        ast::ModuleKind::LoadPort => ModuleKind::LoadPort,
        ast::ModuleKind::Airlock => ModuleKind::Airlock,
        ast::ModuleKind::Process => ModuleKind::Process,
        ast::ModuleKind::Buffer => ModuleKind::Buffer,
    }
}
