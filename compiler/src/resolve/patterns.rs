//! Wildcard patterns and deadlock patterns: `P*` expands to every module
//! whose name starts with `P`, in declaration order; a `deadlock` block
//! names the arms it is about (`holding R.1`), the modules that must be full
//! and the recipe steps of the picks it forbids.

use super::reach::no_such_arm;
use super::{given_twice, Names, Resolver};
use crate::codes;
use crate::model::{ArmRef, DeadlockPattern, ModuleRef};
use ctool_grammar::ast::{self, Ident, Item, Span};
use ctool_grammar::diag::{did_you_mean, Diagnostic};

impl Resolver {
    /// Expands a pattern (or plain name) to module indices.
    pub(super) fn expand(&mut self, p: &Ident, names: &Names<'_>, context: &str) -> Option<Vec<usize>> {
        if let Some(star) = p.text.find('*') {
            if star + 1 != p.text.len() {
                self.err(
                    Diagnostic::error(codes::resolve::BAD_PATTERN, format!("`{}` has text after its `*`", p.text))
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
                let mut d = Diagnostic::error(codes::resolve::EMPTY_PATTERN, format!("`{}` matches no module", p.text))
                    .with_primary(p.span, format!("no module name starts with `{prefix}`"));
                let prefixes: Vec<String> = names.modules.iter().map(|m| m.name.clone()).collect();
                d = match did_you_mean(
                    prefix,
                    prefixes.iter().map(|s| {
                        let cut = s.len().min(prefix.len());
                        &s[..cut]
                    }),
                ) {
                    Some(close) => d.with_help(format!("did you mean `{}`?", close.with_suffix("*"))),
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
        let mut d = Diagnostic::error(codes::resolve::UNKNOWN_MODULE, format!("unknown module `{}`", p.text));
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

    /// Every `deadlock` block of the tool, in order; `n_steps` is the
    /// length of the recipe when it is valid.
    pub(super) fn deadlocks(
        &mut self,
        t: &ast::Tool,
        names: &Names<'_>,
        n_steps: Option<usize>,
    ) -> Vec<DeadlockPattern> {
        let mut out = Vec::new();
        for item in &t.items {
            if let Item::Deadlock(d) = item {
                out.extend(self.deadlock(d, names, n_steps));
            }
        }
        out
    }

    /// One deadlock pattern; `None` when it has a mistake.
    fn deadlock(&mut self, d: &ast::Deadlock, names: &Names<'_>, n_steps: Option<usize>) -> Option<DeadlockPattern> {
        let mut ok = true;
        let mut holding: Option<(Vec<ArmRef>, Span)> = None;
        let mut full: Option<(Vec<ModuleRef>, Span)> = None;
        let mut steps: Option<(Vec<u32>, Span)> = None;
        let mut empty: Option<(Vec<ModuleRef>, Span)> = None;
        let mut carrying: Option<(Vec<u32>, Span)> = None;
        for c in &d.clauses {
            let (key, first) = match c {
                ast::DeadlockClause::Holding(..) => ("holding", holding.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Full(..) => ("full", full.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Step(..) => ("step", steps.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Empty(..) => ("empty", empty.as_ref().map(|h| h.1)),
                ast::DeadlockClause::Carrying(..) => ("carrying", carrying.as_ref().map(|h| h.1)),
            };
            if let Some(first) = first {
                let within = Some("in this deadlock pattern");
                self.err(
                    given_twice(codes::resolve::DUPLICATE_CLAUSE, key, within, c.span(), first)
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
                ast::DeadlockClause::Full(items, s) | ast::DeadlockClause::Empty(items, s) => {
                    let mut v = Vec::new();
                    for it in items {
                        match self.expand(it, names, "a deadlock pattern") {
                            Some(ms) => v.extend(ms.into_iter().map(|m| ModuleRef { module: m, span: it.span })),
                            None => ok = false,
                        }
                    }
                    if matches!(c, ast::DeadlockClause::Full(..)) {
                        full = Some((v, *s));
                    } else {
                        empty = Some((v, *s));
                    }
                }
                ast::DeadlockClause::Step(items, s) | ast::DeadlockClause::Carrying(items, s) => {
                    let mut v = Vec::new();
                    for n in items {
                        match self.integer(n, "a recipe step number", 1) {
                            Some(k) if n_steps.is_some_and(|n| k as usize > n) => {
                                let n_steps = n_steps.unwrap_or(0);
                                self.err(
                                    Diagnostic::error(
                                        codes::resolve::NO_SUCH_STEP,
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
                    if matches!(c, ast::DeadlockClause::Step(..)) {
                        steps = Some((v, *s));
                    } else {
                        carrying = Some((v, *s));
                    }
                }
            }
        }
        let what = d
            .label
            .as_ref()
            .map_or("this deadlock pattern".to_string(), |l| format!("deadlock pattern \"{}\"", l.text));
        if holding.is_none() {
            self.err(
                Diagnostic::error(codes::resolve::DEADLOCK_WITHOUT_HOLDING, format!("{what} names no robot arm"))
                    .with_primary(d.span.start_span(8), "here")
                    .with_help("add the arms it is about, e.g. `holding VTM.1, VTM.2`; a pattern applies to the robots it names"),
            );
            ok = false;
        }
        if steps.is_none() {
            self.err(
                Diagnostic::error(codes::resolve::DEADLOCK_WITHOUT_STEP, format!("{what} has no `step` clause"))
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
        for a in &holding {
            if !robots.contains(&a.robot) {
                robots.push(a.robot);
            }
        }
        Some(DeadlockPattern {
            label: d.label.as_ref().map(|l| l.text.clone()),
            holding,
            full: full.map(|f| f.0).unwrap_or_default(),
            steps: steps?.0,
            empty: empty.map(|e| e.0).unwrap_or_default(),
            carrying: carrying.map(|c| c.0).unwrap_or_default(),
            robots,
            span: d.span,
        })
    }

    /// `ROBOT.ARM`: the part after the last `.` is the arm number.
    fn arm_ref(&mut self, it: &Ident, names: &Names<'_>) -> Option<ArmRef> {
        let Some(dot) = it.text.rfind('.') else {
            self.err(
                Diagnostic::error(codes::resolve::BAD_ARM_REF, format!("`{}` is not an arm", it.text))
                    .with_primary(it.span, "expected `ROBOT.ARM`")
                    .with_help(format!("name the robot and the arm number, e.g. `{}.1`", it.text)),
            );
            return None;
        };
        let (rname, arm) = (&it.text[..dot], &it.text[dot + 1..]);
        let Some(ri) = names.robots.iter().position(|r| r.name == rname) else {
            let mut d = Diagnostic::error(codes::resolve::UNKNOWN_ROBOT, format!("unknown robot `{rname}`"))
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
            Ok(a) if a >= 1 && a <= robot.arms => Some(ArmRef { robot: ri, arm: a, span: it.span }),
            _ => {
                self.err(no_such_arm(rname, arm, robot.arms, arm_span));
                None
            }
        }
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
