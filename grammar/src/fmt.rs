//! The canonical formatter (`ctoolc fmt`). Its output parses back to the same
//! AST (spans aside); comments are kept, each before the statement or clause
//! that follows it, or at the end of the line it trailed.

use crate::ast::*;
use crate::lex::{self, Comment};

const INDENT: &str = "    ";
const MAX_WIDTH: usize = 100;

/// Formats a parsed file; `src` is the text it was parsed from (for comments
/// and blank lines).
pub fn format(file: &File, src: &str) -> String {
    let comments = lex::scan(src).map(|s| s.comments).unwrap_or_default();
    let mut p = Printer { src, comments, next: 0, out: String::new(), last_end: 0 };
    p.tool(&file.tool);
    p.out
}

struct Printer<'a> {
    src: &'a str,
    comments: Vec<Comment>,
    next: usize,
    out: String,
    /// Source offset of the end of the last node printed.
    last_end: usize,
}

impl Printer<'_> {
    /// Emits the comments that start before `pos`.
    fn comments_before(&mut self, pos: usize, depth: usize) {
        while self.next < self.comments.len() && self.comments[self.next].span.start < pos {
            let c = self.comments[self.next].clone();
            self.next += 1;
            let gap = &self.src[self.last_end.min(c.span.start)..c.span.start];
            let trailing = self.last_end > 0 && !gap.contains('\n') && self.out.ends_with('\n');
            if trailing {
                self.out.pop();
                self.out.push_str("  ");
                self.out.push_str(&c.text);
                self.out.push('\n');
            } else {
                if gap.matches('\n').count() >= 2 && !self.out.ends_with("{\n") && !self.out.is_empty() {
                    self.out.push('\n');
                }
                for (i, line) in c.text.lines().enumerate() {
                    if i == 0 || !c.block {
                        self.indent(depth);
                        self.out.push_str(line.trim_start());
                    } else {
                        self.out.push_str(line);
                    }
                    self.out.push('\n');
                }
            }
            self.last_end = c.span.end;
        }
    }

    fn indent(&mut self, depth: usize) {
        for _ in 0..depth {
            self.out.push_str(INDENT);
        }
    }

    /// Starts a line for a node at `span`, keeping one blank line where the
    /// source had at least one.
    fn begin(&mut self, span: Span, depth: usize) {
        self.comments_before(span.start, depth);
        let gap = &self.src[self.last_end.min(span.start)..span.start];
        if gap.matches('\n').count() >= 2 && !self.out.ends_with("{\n") && !self.out.is_empty() {
            self.out.push('\n');
        }
        self.indent(depth);
    }

    fn end(&mut self, span: Span) {
        self.out.push('\n');
        self.last_end = span.end;
    }

    fn tool(&mut self, t: &Tool) {
        self.begin(t.span, 0);
        self.out.push_str(&format!("tool {} {{\n", t.name.text));
        self.last_end = t.name.span.end;
        for item in &t.items {
            self.item(item);
        }
        self.comments_before(t.span.end, 1);
        self.out.push_str("}\n");
        self.last_end = t.span.end;
        self.comments_before(usize::MAX, 0);
    }

    fn item(&mut self, item: &Item) {
        let span = item.span();
        self.begin(span, 1);
        match item {
            Item::Handling(h) => {
                let q = quantity(&h.value);
                self.out.push_str(&format!("handling {q}"));
                self.end(span);
            }
            Item::Variation(v) => {
                let q = v.value.as_ref().map_or("none".to_string(), quantity);
                self.out.push_str(&format!("variation {q}"));
                self.end(span);
            }
            Item::Start(s) => {
                let w = match s.state {
                    StartState::Empty => "empty",
                    StartState::Full => "full",
                };
                self.out.push_str(&format!("start {w}"));
                self.end(span);
            }
            Item::Module(m) => {
                self.out.push_str(&format!("{} {}", m.kind.keyword(), m.name.text));
                for a in &m.attrs {
                    match a {
                        ModuleAttr::At(p, _) => self.out.push_str(&format!(" at {}", position(p))),
                        ModuleAttr::Process(q, _) => self.out.push_str(&format!(" process {}", quantity(q))),
                        ModuleAttr::Wafers(n, _) => self.out.push_str(&format!(" wafers {}", n.text)),
                        ModuleAttr::Clean { every, time, .. } => {
                            self.out.push_str(&format!(" clean every {} wafers for {}", every.text, quantity(time)))
                        }
                        ModuleAttr::Residency { limit, scrap, .. } => {
                            self.out.push_str(&format!(" residency {}", quantity(limit)));
                            if scrap.is_some() {
                                self.out.push_str(" scrap");
                            }
                        }
                    }
                }
                self.end(span);
            }
            Item::Robot(r) => self.robot(r),
            Item::Recipe(r) => self.recipe(r),
            Item::Mix(m) => {
                let entries: Vec<String> = m
                    .entries
                    .iter()
                    .map(|(n, c)| c.as_ref().map_or(n.text.clone(), |c| format!("{} {}", n.text, c.text)))
                    .collect();
                self.out.push_str(&format!("mix {}", entries.join(", ")));
                self.end(m.span);
            }
            Item::Deadlock(d) => self.deadlock(d),
            Item::DeadlockAuto(span) => {
                self.out.push_str("deadlock auto");
                self.end(*span);
            }
            Item::Settings(s) => self.settings(s),
        }
    }

    fn robot(&mut self, r: &RobotDecl) {
        self.out.push_str(&format!("robot {}", r.name.text));
        for a in &r.attrs {
            match a {
                RobotAttr::Arms(n, _) => self.out.push_str(&format!(" arms {}", n.text)),
                RobotAttr::Speed(q, _) => self.out.push_str(&format!(" speed {}", quantity(q))),
                RobotAttr::At(p, _) => self.out.push_str(&format!(" at {}", position(p))),
            }
        }
        self.out.push_str(" {\n");
        self.last_end = r.body_span.start + 1;
        for c in &r.reach {
            self.begin(c.span, 2);
            let targets = names(&c.targets);
            let arms = c
                .arms
                .as_ref()
                .map(|a| format!(" arm {}", a.iter().map(|n| n.text.as_str()).collect::<Vec<_>>().join(", ")));
            let arms = arms.unwrap_or_default();
            match c.kind {
                ReachKind::Pick => self.out.push_str(&format!("pick{arms} from {targets}")),
                ReachKind::Place => self.out.push_str(&format!("place{arms} into {targets}")),
                ReachKind::Move => self.out.push_str(&format!("move to {targets}")),
                ReachKind::Noop => self.out.push_str("noop"),
            }
            self.end(c.span);
        }
        self.close_block(r.span, 1);
    }

    fn close_block(&mut self, span: Span, depth: usize) {
        self.comments_before(span.end - 1, depth + 1);
        self.indent(depth);
        self.out.push_str("}\n");
        self.last_end = span.end;
    }

    fn recipe(&mut self, r: &Recipe) {
        let steps: Vec<String> = r
            .steps
            .iter()
            .map(|s| if s.bracketed { format!("[{}]", names(&s.patterns)) } else { names(&s.patterns) })
            .collect();
        let head = r.name.as_ref().map_or("recipe".to_string(), |n| format!("recipe {}:", n.text));
        let one_line = format!("{head} {}", steps.join(" -> "));
        if one_line.len() + INDENT.len() <= MAX_WIDTH {
            self.out.push_str(&one_line);
        } else {
            self.out.push_str(&format!("{head} {}", steps[0]));
            for s in &steps[1..] {
                self.out.push('\n');
                self.indent(2);
                self.out.push_str(&format!("-> {s}"));
            }
        }
        self.end(r.span);
    }

    fn deadlock(&mut self, d: &Deadlock) {
        self.out.push_str("deadlock ");
        if let Some(l) = &d.label {
            self.out.push_str(&format!("\"{}\" ", l.text));
        }
        self.out.push_str("{\n");
        self.last_end = d.label.as_ref().map_or(d.span.start, |l| l.span.end);
        for c in &d.clauses {
            self.begin(c.span(), 2);
            match c {
                DeadlockClause::Holding(n, _) => self.out.push_str(&format!("holding {}", names(n))),
                DeadlockClause::Full(n, _) => self.out.push_str(&format!("full {}", names(n))),
                DeadlockClause::Empty(n, _) => self.out.push_str(&format!("empty {}", names(n))),
                DeadlockClause::Carrying(n, _) => self.out.push_str(&format!(
                    "carrying {}",
                    n.iter().map(|x| x.text.as_str()).collect::<Vec<_>>().join(", ")
                )),
                DeadlockClause::Step(n, _) => self
                    .out
                    .push_str(&format!("step {}", n.iter().map(|x| x.text.as_str()).collect::<Vec<_>>().join(", "))),
            }
            self.end(c.span());
        }
        self.close_block(d.span, 1);
    }

    fn settings(&mut self, s: &SettingsBlock) {
        self.out.push_str(&format!("{} {{\n", s.kind.keyword()));
        self.last_end = s.kind_span.end;
        for e in &s.entries {
            self.begin(e.span, 2);
            let v = match &e.value {
                SettingValue::Quantity(q) => quantity(q),
                SettingValue::Word(w) => w.text.clone(),
            };
            self.out.push_str(&format!("{} {v}", e.key.text));
            self.end(e.span);
        }
        self.close_block(s.span, 1);
    }
}

fn quantity(q: &Quantity) -> String {
    match &q.unit {
        Some(u) => format!("{} {}", q.number.text, u.text),
        None => q.number.text.clone(),
    }
}

fn position(p: &Position) -> String {
    format!("({})", p.coords.iter().map(|c| c.text.as_str()).collect::<Vec<_>>().join(", "))
}

fn names(n: &[Ident]) -> String {
    n.iter().map(|i| i.text.as_str()).collect::<Vec<_>>().join(", ")
}
