//! What each name of a document refers to, read from its syntax tree, so that
//! navigation works as soon as the file parses (name resolution may still
//! fail): declarations of modules, robots and pattern labels, and every
//! reference to a module, a group (`Chamber1.*`), a robot or an arm
//! (`VTM.1` in `holding`, `arm 1` in a reach clause of `VTM`).

use ctool_grammar::ast::{self, DeadlockClause, Item, ModuleAttr, ModuleKind, RobotAttr, Span};
use std::collections::HashMap;

/// Something a name can stand for.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Sym {
    /// The tool itself.
    Tool,
    /// A module, by name.
    Module(String),
    /// A wildcard pattern: every module whose name starts with the prefix
    /// (the text before the `*`).
    Group(String),
    /// A robot, by name.
    Robot(String),
    /// Arm `n` of a robot.
    Arm(String, u32),
    /// A deadlock pattern, by its label.
    Label(String),
    /// `deadlock auto`: the synthesised masks.
    DeadlockAuto,
    /// A wafer type (a named recipe), by name.
    WaferType(String),
}

/// One place where a symbol is written.
#[derive(Clone, Debug, PartialEq)]
pub struct Occurrence {
    /// Where.
    pub span: Span,
    /// What it stands for.
    pub sym: Sym,
    /// True for the declaration itself.
    pub decl: bool,
}

/// A declared module.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleEntry {
    /// Its name.
    pub name: String,
    /// Its kind keyword.
    pub kind: ModuleKind,
    /// The name in the declaration.
    pub name_span: Span,
    /// The whole declaration.
    pub span: Span,
    /// `process` as written (number and unit), if given.
    pub process: Option<String>,
    /// `at (...)` as written, if given.
    pub position: Option<String>,
}

/// A declared robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotEntry {
    /// Its name.
    pub name: String,
    /// The name in the declaration.
    pub name_span: Span,
    /// The whole declaration.
    pub span: Span,
    /// `arms N` (when whole) and the span of `N`.
    pub arms: Option<(u32, Span)>,
}

/// Where a number stands, for its hover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumberRole {
    /// A quantity that may carry a unit (`1.5 s`, `10 %`, a setting value).
    Quantity,
    /// A coordinate of a position, in millimetres.
    Coordinate,
}

/// A number of the document.
#[derive(Clone, Debug, PartialEq)]
pub struct NumberOcc {
    /// The number and its unit.
    pub span: Span,
    /// The number as written.
    pub text: String,
    /// Its value.
    pub value: f64,
    /// The unit as written.
    pub unit: Option<String>,
    /// Where it stands.
    pub role: NumberRole,
}

/// Every declaration and reference of one parsed document.
#[derive(Clone, Debug, Default)]
pub struct Symbols {
    /// Occurrences sorted by start.
    occurrences: Vec<Occurrence>,
    /// Numbers sorted by start.
    numbers: Vec<NumberOcc>,
    /// Modules in declaration order.
    pub modules: Vec<ModuleEntry>,
    /// Robots in declaration order.
    pub robots: Vec<RobotEntry>,
    /// Module name to indices into `modules` (several when declared twice).
    module_names: HashMap<String, Vec<usize>>,
    /// Robot name to indices into `robots`.
    robot_names: HashMap<String, Vec<usize>>,
    /// Wafer types (named recipes) in declaration order.
    pub types: Vec<String>,
}

/// The prefix a pattern matches: the text before its first `*`.
pub fn pattern_prefix(text: &str) -> &str {
    text.split('*').next().unwrap_or("")
}

fn whole(n: &ast::Number) -> Option<u32> {
    (n.value.fract() == 0.0 && n.value >= 0.0 && n.value <= f64::from(u32::MAX)).then_some(n.value as u32)
}

struct Builder<'a> {
    src: &'a str,
    out: Symbols,
}

impl Builder<'_> {
    fn occ(&mut self, span: Span, sym: Sym, decl: bool) {
        self.out.occurrences.push(Occurrence { span, sym, decl });
    }

    fn text(&self, span: Span) -> String {
        self.src.get(span.start..span.end).unwrap_or("").to_string()
    }

    /// A name in a module list: a module, or a group when it holds a `*`.
    fn module_ref(&mut self, id: &ast::Ident) {
        let sym = if id.is_pattern() {
            Sym::Group(pattern_prefix(&id.text).to_string())
        } else {
            Sym::Module(id.text.clone())
        };
        self.occ(id.span, sym, false);
    }

    fn quantity(&mut self, q: &ast::Quantity) {
        self.out.numbers.push(NumberOcc {
            span: q.span,
            text: q.number.text.clone(),
            value: q.number.value,
            unit: q.unit.as_ref().map(|u| u.text.clone()),
            role: NumberRole::Quantity,
        });
    }

    fn position(&mut self, p: &ast::Position) {
        for c in &p.coords {
            self.out.numbers.push(NumberOcc {
                span: c.span,
                text: c.text.clone(),
                value: c.value,
                unit: None,
                role: NumberRole::Coordinate,
            });
        }
    }

    fn module(&mut self, m: &ast::ModuleDecl) {
        let mut entry = ModuleEntry {
            name: m.name.text.clone(),
            kind: m.kind,
            name_span: m.name.span,
            span: m.span,
            process: None,
            position: None,
        };
        for a in &m.attrs {
            match a {
                ModuleAttr::At(p, _) => {
                    entry.position = Some(self.text(p.span));
                    self.position(p);
                }
                ModuleAttr::Process(q, _) => {
                    entry.process = Some(self.text(q.span));
                    self.quantity(q);
                }
                ModuleAttr::Residency { limit, .. } => self.quantity(limit),
                ModuleAttr::Clean { time, .. } => self.quantity(time),
                ModuleAttr::Wafers(..) => {}
            }
        }
        self.occ(m.name.span, Sym::Module(m.name.text.clone()), true);
        self.out.modules.push(entry);
    }

    fn robot(&mut self, r: &ast::RobotDecl) {
        let name = r.name.text.clone();
        let mut arms = None;
        for a in &r.attrs {
            match a {
                RobotAttr::Arms(n, _) => arms = whole(n).map(|k| (k, n.span)),
                RobotAttr::Speed(q, _) => self.quantity(q),
                RobotAttr::At(p, _) => self.position(p),
            }
        }
        self.occ(r.name.span, Sym::Robot(name.clone()), true);
        for clause in &r.reach {
            for n in clause.arms.iter().flatten() {
                if let Some(k) = whole(n) {
                    self.occ(n.span, Sym::Arm(name.clone(), k), false);
                }
            }
            for t in &clause.targets {
                self.module_ref(t);
            }
        }
        self.out.robots.push(RobotEntry { name, name_span: r.name.span, span: r.span, arms });
    }

    /// `holding VTM.1`: the robot part and the arm part are two occurrences.
    fn arm_ref(&mut self, id: &ast::Ident) {
        let Some(dot) = id.text.rfind('.') else {
            self.occ(id.span, Sym::Robot(id.text.clone()), false);
            return;
        };
        let robot = id.text[..dot].to_string();
        let robot_span = Span::new(id.span.start, id.span.start + dot);
        self.occ(robot_span, Sym::Robot(robot.clone()), false);
        if let Ok(k) = id.text[dot + 1..].parse::<u32>() {
            self.occ(Span::new(id.span.start + dot, id.span.end), Sym::Arm(robot, k), false);
        }
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Handling(h) => self.quantity(&h.value),
            Item::Variation(v) => {
                if let Some(q) = &v.value {
                    self.quantity(q);
                }
            }
            Item::Start(_) => {}
            Item::DeadlockAuto(span) => self.occ(*span, Sym::DeadlockAuto, true),
            Item::Module(m) => self.module(m),
            Item::Robot(r) => self.robot(r),
            Item::Recipe(r) => {
                if let Some(n) = &r.name {
                    self.occ(n.span, Sym::WaferType(n.text.clone()), true);
                    self.out.types.push(n.text.clone());
                }
                for id in r.steps.iter().flat_map(|s| &s.patterns) {
                    self.module_ref(id);
                }
            }
            Item::Mix(m) => {
                for (n, _) in &m.entries {
                    self.occ(n.span, Sym::WaferType(n.text.clone()), false);
                }
            }
            Item::Deadlock(d) => {
                if let Some(l) = &d.label {
                    self.occ(l.span, Sym::Label(l.text.clone()), true);
                }
                for c in &d.clauses {
                    match c {
                        DeadlockClause::Holding(ids, _) => ids.iter().for_each(|id| self.arm_ref(id)),
                        DeadlockClause::Full(ids, _) | DeadlockClause::Empty(ids, _) => {
                            ids.iter().for_each(|id| self.module_ref(id))
                        }
                        DeadlockClause::Step(..) | DeadlockClause::Carrying(..) => {}
                    }
                }
            }
            Item::Settings(b) => {
                for e in &b.entries {
                    if let ast::SettingValue::Quantity(q) = &e.value {
                        self.quantity(q);
                    }
                }
            }
        }
    }
}

impl Symbols {
    /// Collects the symbols of a parsed file.
    pub fn new(file: &ast::File, src: &str) -> Symbols {
        let mut b = Builder { src, out: Symbols::default() };
        b.occ(file.tool.name.span, Sym::Tool, true);
        for item in &file.tool.items {
            b.item(item);
        }
        let mut out = b.out;
        out.occurrences.sort_by_key(|o| (o.span.start, o.span.end));
        out.numbers.sort_by_key(|n| n.span.start);
        for (i, m) in out.modules.iter().enumerate() {
            out.module_names.entry(m.name.clone()).or_default().push(i);
        }
        for (i, r) in out.robots.iter().enumerate() {
            out.robot_names.entry(r.name.clone()).or_default().push(i);
        }
        out
    }

    /// The occurrence under byte `offset`: one that contains it, else one
    /// that ends exactly there (the cursor right after a name).
    pub fn at(&self, offset: usize) -> Option<&Occurrence> {
        find_at(&self.occurrences, offset, |o| o.span)
    }

    /// The number (with its unit) under byte `offset`.
    pub fn number_at(&self, offset: usize) -> Option<&NumberOcc> {
        find_at(&self.numbers, offset, |n| n.span)
    }

    /// The declared modules called `name`.
    pub fn modules_named(&self, name: &str) -> impl Iterator<Item = &ModuleEntry> {
        self.module_names.get(name).into_iter().flatten().map(|&i| &self.modules[i])
    }

    /// The declared robots called `name`.
    pub fn robots_named(&self, name: &str) -> impl Iterator<Item = &RobotEntry> {
        self.robot_names.get(name).into_iter().flatten().map(|&i| &self.robots[i])
    }

    /// Indices of the modules a group prefix matches, in declaration order.
    pub fn group_members(&self, prefix: &str) -> Vec<usize> {
        self.modules.iter().enumerate().filter(|(_, m)| m.name.starts_with(prefix)).map(|(i, _)| i).collect()
    }

    /// Where `sym` is declared: a module's name (a robot's, when a module
    /// list names a robot by mistake), every member of a group, a robot's
    /// name, the `arms N` of an arm's robot, a pattern's label.
    pub fn definitions(&self, sym: &Sym, tool_name: Span) -> Vec<Span> {
        match sym {
            Sym::Tool => vec![tool_name],
            Sym::Module(name) => {
                let m: Vec<Span> = self.modules_named(name).map(|m| m.name_span).collect();
                if m.is_empty() {
                    self.robots_named(name).map(|r| r.name_span).collect()
                } else {
                    m
                }
            }
            Sym::Group(prefix) => self.group_members(prefix).into_iter().map(|i| self.modules[i].name_span).collect(),
            Sym::Robot(name) => self.robots_named(name).map(|r| r.name_span).collect(),
            Sym::Arm(name, k) => self
                .robots_named(name)
                .map(|r| match r.arms {
                    Some((n, span)) if *k >= 1 && *k <= n => span,
                    _ => r.name_span,
                })
                .collect(),
            Sym::Label(_) | Sym::DeadlockAuto | Sym::WaferType(_) => {
                self.occurrences.iter().filter(|o| o.decl && o.sym == *sym).map(|o| o.span).collect()
            }
        }
    }

    /// Every place that refers to `sym`, in source order: for a module also
    /// the patterns that match it; for a group every pattern that matches
    /// the same modules. With `decl`, the declarations too.
    pub fn references(&self, sym: &Sym, decl: bool) -> Vec<Span> {
        let mut out: Vec<Span> = match sym {
            Sym::Module(name) => self
                .occurrences
                .iter()
                .filter(|o| match &o.sym {
                    Sym::Module(n) => n == name && (decl || !o.decl),
                    Sym::Group(p) => name.starts_with(p.as_str()),
                    _ => false,
                })
                .map(|o| o.span)
                .collect(),
            Sym::Group(prefix) => {
                let members = self.group_members(prefix);
                let mut memo: HashMap<&str, bool> = HashMap::new();
                let mut v: Vec<Span> = Vec::new();
                for o in &self.occurrences {
                    if let Sym::Group(p) = &o.sym {
                        let same = *memo.entry(p.as_str()).or_insert_with(|| self.group_members(p) == members);
                        if same {
                            v.push(o.span);
                        }
                    }
                }
                if decl {
                    v.extend(members.iter().map(|&i| self.modules[i].name_span));
                }
                v
            }
            _ => self.occurrences.iter().filter(|o| o.sym == *sym && (decl || !o.decl)).map(|o| o.span).collect(),
        };
        if decl {
            if let Sym::Arm(..) = sym {
                out.extend(self.definitions(sym, Span::default()));
            }
        }
        out.sort();
        out.dedup();
        out
    }
}

/// Binary search in items sorted by start: the one containing `offset`,
/// else the one ending at it.
fn find_at<T>(items: &[T], offset: usize, span: impl Fn(&T) -> Span) -> Option<&T> {
    let i = items.partition_point(|x| span(x).start <= offset);
    let before = i.checked_sub(1).map(|j| &items[j]);
    match before {
        Some(x) if span(x).end > offset => Some(x),
        Some(x) if span(x).end == offset => Some(x),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::{Sym, Symbols};

    const SRC: &str = "tool t {
    handling 1.5 s
    loadport LP at (0, 0, 0)
    module PM.1 at (1000, 0, 0) process 30 s
    module PM.2 at (1000, 500, 0) process 30 s
    robot R arms 2 speed 1 m/s at (500, 0, 0) {
        pick arm 1, 2 from LP, PM.*
        place arm 2 into LP, PM.1, PM.2
    }
    recipe LP -> PM.* -> LP
    deadlock \"full\" { holding R.1, R.2 full PM.* step 2 }
}
";

    fn at(s: &Symbols, needle: &str, nth: usize) -> Sym {
        let off = SRC.match_indices(needle).nth(nth).unwrap().0;
        s.at(off).unwrap().sym.clone()
    }

    #[test]
    fn names_resolve_to_their_declarations() {
        let file = ctool_grammar::parse(SRC).unwrap();
        let s = Symbols::new(&file, SRC);
        assert_eq!(at(&s, "PM.*", 0), Sym::Group("PM.".into()));
        assert_eq!(at(&s, "R.1", 0), Sym::Robot("R".into()));
        assert_eq!(s.at(SRC.find("R.1").unwrap() + 2).unwrap().sym, Sym::Arm("R".into(), 1));
        assert_eq!(s.definitions(&Sym::Group("PM.".into()), Default::default()).len(), 2);
        // `arm 2` in both clauses and `R.2` in the pattern.
        assert_eq!(s.references(&Sym::Arm("R".into(), 2), false).len(), 3);
        // PM.1: its declaration, `PM.1` in place, and the three `PM.*`.
        assert_eq!(s.references(&Sym::Module("PM.1".into()), true).len(), 5);
        assert_eq!(s.references(&Sym::Module("PM.1".into()), false).len(), 4);
        assert_eq!(s.references(&Sym::Group("PM.".into()), false).len(), 3);
        let cursor_after = SRC.find("LP ->").unwrap() + 2;
        assert_eq!(s.at(cursor_after).unwrap().sym, Sym::Module("LP".into()));
    }
}
