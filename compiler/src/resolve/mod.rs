//! Name resolution, the first compiler pass: checks every name, unit, number
//! and arity of a parsed file, expands wildcard patterns and the robots' reach
//! clauses into concrete actions, and collects *all* errors of the file.
//!
//! Wildcards keep the reference's meaning: a pattern `P*` matches every module
//! whose name starts with `P`, in declaration order. Every item produced by a
//! pattern keeps the span of that pattern.
//!
//! The pass reads the file in a fixed order, which is also the order of its
//! diagnostics: the declarations of modules and robots (`decls`), the
//! tool-level statements and settings blocks (`decls`, `settings`), the
//! robots' reach (`reach`), the deadlock patterns (`patterns`); quantities
//! and units are checked wherever they are written (`units`).

mod decls;
mod patterns;
mod reach;
mod settings;
mod types;
mod units;

use crate::codes;
use crate::model::{Module, ModuleKind, Robot, StartState, Step, Tool};
use ctool_grammar::ast::{self, Item, Span};
use ctool_grammar::diag::{Diagnostic, Diagnostics};
use decls::Decls;
use indexmap::IndexMap;
use settings::Settings;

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

/// Collects the diagnostics of one file. Every mistake is an error, so the
/// errors alone decide whether the file resolves: a part with a mistake is
/// reported and skipped (or given a placeholder), and resolution goes on.
struct Resolver {
    diags: Diagnostics,
}

/// The declared modules and robots, for resolving references to them.
struct Names<'a> {
    modules: &'a [Module],
    robots: &'a [Robot],
}

/// What the tool-level statements and settings blocks say.
#[derive(Default)]
struct Statements {
    handling: Option<f64>,
    variation: Option<f64>,
    start: Option<StartState>,
    /// Every recipe in source order: its type name, its steps (none when it
    /// has a mistake) and its span.
    recipes: Vec<(Option<ast::Ident>, Option<Vec<Step>>, Span)>,
    /// The `mix`, where first given.
    mix: Option<ast::Mix>,
    settings: Settings,
    /// Where each statement or block that may appear once was first given.
    seen: IndexMap<&'static str, Span>,
    /// `deadlock auto`, where first given.
    deadlock_auto: Option<Span>,
}

impl Resolver {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn tool(&mut self, t: &ast::Tool) -> Option<Tool> {
        // Declarations first, so references can point forwards.
        let Decls { mut modules, mut robots, robot_decls } = self.declarations(t);
        let names = Names { modules: &modules, robots: &robots };
        let mut s = self.statements(t, &names);
        let handling = self.required_handling(t, s.handling, s.seen.contains_key("handling"));
        let flow = self.flow(t, &mut s);
        let (recipe_ok, steps) = (flow.ok, flow.steps);
        // Actions, in robot order then clause order then target order.
        let (actions, ranges) = self.actions(&robot_decls, &robots, &names);
        let deadlocks = self.deadlocks(t, &names, recipe_ok.then_some(steps.len()));

        for (robot, range) in robots.iter_mut().zip(ranges) {
            robot.actions = range;
        }
        record_waypoints(&mut modules, &steps);
        self.check_padding(&s.settings.padding, modules.len(), robots.len());

        if self.diags.has_errors() {
            return None;
        }
        let wafers = modules.iter().find(|m| m.kind == ModuleKind::LoadPort).and_then(|m| m.wafers).unwrap_or(1000);
        let Settings { reward, padding, run, run_written, options } = s.settings;
        Some(Tool {
            name: t.name.text.clone(),
            name_span: t.name.span,
            handling,
            variation: s.variation.unwrap_or(0.1),
            start: s.start.unwrap_or(StartState::Empty),
            wafers,
            modules,
            robots,
            actions,
            recipe: steps,
            types: flow.types,
            mix: flow.mix,
            deadlocks,
            deadlock_auto: s.deadlock_auto,
            reward,
            padding,
            run,
            run_written,
            options,
        })
    }

    /// The tool-level statements and settings blocks, in source order.
    fn statements(&mut self, t: &ast::Tool, names: &Names<'_>) -> Statements {
        let mut s = Statements::default();
        for item in &t.items {
            match item {
                Item::Handling(h) => self.handling(h, &mut s),
                Item::Variation(v) => self.variation(v, &mut s),
                Item::Start(st) => self.start(st, &mut s),
                Item::Recipe(rc) => self.recipe_statement(rc, names, &mut s),
                Item::Mix(m) => {
                    if self.once(&mut s.seen, "mix", m.span) {
                        s.mix = Some(m.clone());
                    }
                }
                Item::Settings(b) => self.settings(b, &mut s),
                // Declarations were read before, deadlock patterns come after the reach.
                Item::DeadlockAuto(span) => {
                    if let Some(first) = s.deadlock_auto {
                        self.err(given_twice(codes::resolve::DUPLICATE_SETTING, "deadlock auto", None, *span, first));
                    } else {
                        s.deadlock_auto = Some(*span);
                    }
                }
                Item::Module(_) | Item::Robot(_) | Item::Deadlock(_) => {}
            }
        }
        s
    }

    /// True the first time `key` is given; a repetition is reported.
    fn once(&mut self, seen: &mut IndexMap<&'static str, Span>, key: &'static str, span: Span) -> bool {
        if let Some(&first) = seen.get(key) {
            self.err(given_twice(codes::resolve::DUPLICATE_SETTING, key, None, span, first));
            return false;
        }
        seen.insert(key, span);
        true
    }
}

/// `key` is given again at `again` (`within` a declaration or block, when
/// set) after `first`: the one diagnostic for a repeated statement,
/// attribute, setting or clause. The help says to keep one; callers with a
/// better fix replace it.
fn given_twice(code: &str, key: &str, within: Option<&str>, again: Span, first: Span) -> Diagnostic {
    let message = match within {
        Some(w) => format!("`{key}` is given twice {w}"),
        None => format!("`{key}` is given twice"),
    };
    Diagnostic::error(code, message)
        .with_primary(again, "given again here")
        .with_label(first, "first given here")
        .with_help(format!("keep one `{key}`"))
}

/// The waypoints of each module: every recipe step that lists it, ascending.
fn record_waypoints(modules: &mut [Module], steps: &[Step]) {
    for (k, step) in steps.iter().enumerate() {
        for &m in &step.modules {
            let k = (k + 1) as u32;
            if !modules[m].steps.contains(&k) {
                modules[m].steps.push(k);
            }
        }
    }
}
