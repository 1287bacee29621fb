//! Reach clauses: each robot's `pick`, `place`, `move` and `noop` clauses
//! become its actions, in the reference order (robot order, then clause
//! order, then arm order, then target order; the no-op first unless a
//! `noop` clause places it).

use super::{Names, Resolver};
use crate::codes;
use crate::model::{Action, Command, Robot};
use ctool_grammar::ast::{self, Span};
use ctool_grammar::diag::Diagnostic;
use std::ops::Range;

impl Resolver {
    /// The actions of every robot (`robots` in the order of `decls`), and
    /// the range of each robot's actions.
    pub(super) fn actions(
        &mut self,
        decls: &[&ast::RobotDecl],
        robots: &[Robot],
        names: &Names<'_>,
    ) -> (Vec<Action>, Vec<Range<usize>>) {
        let mut actions = Vec::new();
        let mut ranges = Vec::new();
        for (ri, r) in decls.iter().enumerate() {
            let start = actions.len();
            self.reach(r, ri, &robots[ri], names, &mut actions);
            ranges.push(start..actions.len());
        }
        (actions, ranges)
    }

    /// Appends the actions of robot `ri` (declared by `r`) to `out`.
    fn reach(&mut self, r: &ast::RobotDecl, ri: usize, robot: &Robot, names: &Names<'_>, out: &mut Vec<Action>) {
        let noops: Vec<&ast::Reach> = r.reach.iter().filter(|c| c.kind == ast::ReachKind::Noop).collect();
        if noops.len() > 1 {
            self.err(
                Diagnostic::error(
                    codes::resolve::DUPLICATE_NOOP,
                    format!("robot `{}` has more than one `noop`", r.name.text),
                )
                .with_primary(noops[1].span, "second `noop`")
                .with_label(noops[0].span, "first `noop`")
                .with_help(
                    "a robot has exactly one no-op action; keep one `noop` clause (or none: it then comes first)",
                ),
            );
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
                            }
                            Some(a) => v.push((a as u32, n.span)),
                            None => {} // reported by `integer`
                        }
                    }
                    v
                }
            };
            let mut targets: Vec<(usize, Span)> = Vec::new();
            // A set beside the list: a clause may reach tens of thousands of modules.
            let mut listed = std::collections::BTreeSet::new();
            for p in &c.targets {
                // A pattern that matches nothing was reported by `expand`.
                let Some(ms) = self.expand(p, names, &format!("a `{}` clause", c.kind.keyword())) else {
                    continue;
                };
                for m in ms {
                    if !listed.insert(m) {
                        self.diags.push(
                            Diagnostic::warning(
                                codes::resolve::DUPLICATE_TARGET,
                                format!("`{}` is listed twice in this clause", names.modules[m].name),
                            )
                            .with_primary(p.span, "listed again; this creates a duplicate action")
                            .with_help(
                                "remove the repetition (the reference keeps duplicate actions, so ctool does too)",
                            ),
                        );
                    }
                    targets.push((m, p.span));
                }
            }
            for &(arm, _) in &arms {
                for &(t, span) in &targets {
                    out.push(Action { robot: ri, command, arm, target: Some(t), span, clause: c.span });
                }
            }
        }
    }
}

/// `robot` has no arm `arm`: the same diagnostic for reach clauses
/// (`pick arm 3 from ...`) and deadlock patterns (`holding R.3`).
pub(super) fn no_such_arm(robot: &str, arm: &str, arms: u32, span: Span) -> Diagnostic {
    let help =
        if arms == 1 { format!("`{robot}` has one arm, arm `1`") } else { format!("arms are numbered 1 to {arms}") };
    Diagnostic::error(codes::resolve::NO_SUCH_ARM, format!("robot `{robot}` has no arm `{arm}`"))
        .with_primary(span, format!("`{robot}` has {arms} arm{}", if arms == 1 { "" } else { "s" }))
        .with_help(help)
}
