//! Writing the `.ctool` text of a [`Spec`], and for each piece of it the JSON
//! span it came from (so that diagnostics about the text can be moved back
//! onto the JSON). The text is close to the formatter's layout; the importer
//! formats it once more after checking it.

use super::spec::{Cmd, Num, RobotActions, Spec, Str, UnitType};
use crate::model::RewardWeights;
use ctool_grammar::ast::Span;

/// More module declarations than this are split into paragraphs by name
/// family (the text before the first `.`).
const PARAGRAPH_THRESHOLD: usize = 12;

/// A number as `.ctool` text (`-0` is written `0`).
fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v}")
    }
}

/// Generated text and, for each piece of it, the JSON span it came from.
pub(super) struct Out {
    pub(super) text: String,
    pub(super) map: Vec<(Span, Span)>,
}

impl Out {
    fn push(&mut self, s: &str) {
        self.text.push_str(s);
    }
    fn pos(&self) -> usize {
        self.text.len()
    }
    /// Writes `s` as coming from the JSON at `json`.
    fn tok(&mut self, s: &str, json: Span) {
        let start = self.pos();
        self.push(s);
        self.map.push((Span::new(start, self.pos()), json));
    }
    /// Records that the text from `start` to here came from `json`.
    fn from(&mut self, start: usize, json: Span) {
        self.map.push((Span::new(start, self.pos()), json));
    }
    /// Ends a paragraph: one blank line unless at the start of a block.
    fn blank(&mut self) {
        if !self.text.ends_with("{\n") && !self.text.ends_with("\n\n") {
            self.push("\n");
        }
    }
    fn names(&mut self, items: &[Str]) {
        for (i, s) in items.iter().enumerate() {
            if i > 0 {
                self.push(", ");
            }
            self.tok(&s.text, s.span);
        }
    }
    fn position(&mut self, pos: &[Num], span: Span) {
        let start = self.pos();
        self.push("(");
        for (i, c) in pos.iter().enumerate() {
            if i > 0 {
                self.push(", ");
            }
            self.tok(&fmt_num(c.v), c.span);
        }
        self.push(")");
        self.from(start, span);
    }
    /// `    key value` on a line of its own inside a settings block.
    fn setting(&mut self, key: &str, value: &str, json: Option<Span>, fallback: Span) {
        self.push("        ");
        let start = self.pos();
        self.push(key);
        self.push(" ");
        self.push(value);
        self.from(start, json.unwrap_or(fallback));
        self.push("\n");
    }
}

/// The name family of a module: the text before its first `.`.
fn family(name: &str) -> &str {
    name.split('.').next().unwrap_or(name)
}

/// The `.ctool` text of `spec`: a tool named `tool`, with a header comment
/// saying it was imported from `file`; with `auto`, `deadlock auto` in place
/// of the JSON's deadlock patterns.
pub(super) fn generate(spec: &Spec, tool: &str, file: &str, auto: bool) -> Out {
    let mut o = Out { text: String::new(), map: Vec::new() };
    let a = &spec.args;
    let args_span = spec.args_span.unwrap_or(spec.top_span);
    let comment_file: String = file.chars().map(|c| if c.is_control() { ' ' } else { c }).collect();
    o.push(&format!("// Imported from {comment_file} by ctoolc import.\n"));
    o.push("tool ");
    o.tok(tool, spec.units_span.unwrap_or(spec.top_span));
    o.push(" {\n");

    // Global settings.
    let line = |o: &mut Out, text: &str, json: Span| {
        o.push("    ");
        o.tok(text, json);
        o.push("\n");
    };
    let handling = a.handling.map_or(0.0, |n| n.v);
    line(&mut o, &format!("handling {} s", fmt_num(handling)), a.handling.map_or(args_span, |n| n.span));
    line(&mut o, "variation 10 %", args_span);
    let full = a.start_full.is_some_and(|f| f.on);
    line(&mut o, if full { "start full" } else { "start empty" }, a.start_full.map_or(args_span, |f| f.span));
    o.blank();

    let block_start = |o: &mut Out, kw: &str| -> usize {
        o.push("    ");
        let start = o.pos();
        o.push(kw);
        o.push(" {\n");
        start
    };
    let block_end = |o: &mut Out, start: usize, json: Span| {
        o.push("    }");
        o.from(start, json);
        o.push("\n");
    };

    // run
    let start = block_start(&mut o, "run");
    if let Some(h) = a.horizon {
        o.setting("horizon", &format!("{} s", fmt_num(h.v)), Some(h.span), args_span);
    }
    let dt = a.dt.map_or(0.0, |n| n.v);
    o.setting("dt", &format!("{} s", fmt_num(dt)), a.dt.map(|n| n.span), args_span);
    block_end(&mut o, start, args_span);

    // reward
    let reward_span = a.reward.unwrap_or(args_span);
    let start = block_start(&mut o, "reward");
    // The reference's six terms (the first keys; `residency` is ctool's own).
    for (key, &w) in RewardWeights::KEYS.iter().zip(&a.weights) {
        o.setting(key, &fmt_num(w.map_or(0.0, |n| n.v)), w.map(|n| n.span), reward_span);
    }
    block_end(&mut o, start, reward_span);

    // padding
    let units = a.units_padding.filter(|n| n.v != 0.0);
    let robots = a.robots_padding.filter(|n| n.v != 0.0);
    if units.is_some() || robots.is_some() {
        let start = block_start(&mut o, "padding");
        if let Some(n) = units {
            o.setting("units", &fmt_num(n.v), Some(n.span), args_span);
        }
        if let Some(n) = robots {
            o.setting("robots", &fmt_num(n.v), Some(n.span), args_span);
        }
        block_end(&mut o, start, args_span);
    }

    // options
    let sequential = a.sequential.is_some_and(|f| f.on);
    let pair = a.pair.is_some_and(|f| f.on);
    let random = a.random_init.filter(|n| n.v != 0.0);
    if !sequential || pair || random.is_some() {
        let start = block_start(&mut o, "options");
        if !sequential {
            o.setting("selection", "free", a.sequential.map(|f| f.span), args_span);
        }
        if pair {
            o.setting("pair_actions", "on", a.pair.map(|f| f.span), args_span);
        }
        if let Some(n) = random {
            o.setting("random_init_states", &fmt_num(n.v), Some(n.span), args_span);
        }
        block_end(&mut o, start, args_span);
    }
    o.blank();

    // Modules.
    let paragraphs = spec.units.len() > PARAGRAPH_THRESHOLD;
    for (i, u) in spec.units.iter().enumerate() {
        if paragraphs && i > 0 && family(&spec.units[i - 1].name) != family(&u.name) {
            o.blank();
        }
        o.push("    ");
        let start = o.pos();
        let kw = match u.kind {
            UnitType::LoadPort => "loadport",
            UnitType::Airlock => "airlock",
            UnitType::Unit if u.time.v == 0.0 => "buffer",
            UnitType::Unit => "module",
        };
        o.push(kw);
        o.push(" ");
        o.tok(&u.name, u.key_span);
        o.push(" at ");
        o.position(&u.pos, u.pos_span);
        match u.kind {
            UnitType::LoadPort => {
                if let Some(w) = a.wafers {
                    o.push(" ");
                    o.tok(&format!("wafers {}", fmt_num(w.v)), w.span);
                }
            }
            UnitType::Unit if u.time.v == 0.0 => {}
            _ => {
                o.push(" process ");
                o.tok(&format!("{} s", fmt_num(u.time.v)), u.time.span);
            }
        }
        o.from(start, u.span);
        o.push("\n");
    }
    o.blank();

    // Robots.
    for r in &spec.robots {
        o.push("    ");
        let start = o.pos();
        o.push("robot ");
        o.tok(&r.name, r.key_span);
        o.push(" arms ");
        o.tok(&fmt_num(r.arms.v), r.arms.span);
        o.push(" speed ");
        o.tok(&format!("{} mm/s", fmt_num(r.speed.v)), r.speed.span);
        o.push(" at ");
        o.position(&r.pos, r.pos_span);
        o.from(start, r.span);
        o.push(" {\n");
        if let Some(acts) = spec.actions.iter().find(|x| x.name == r.name) {
            reach(&mut o, acts);
        }
        o.push("    }");
        o.from(start, spec.actions.iter().find(|x| x.name == r.name).map_or(r.span, |x| x.span));
        o.push("\n");
    }
    o.blank();

    // Recipe.
    if !spec.steps.is_empty() {
        o.push("    ");
        let start = o.pos();
        o.push("recipe ");
        for (i, s) in spec.steps.iter().enumerate() {
            if i > 0 {
                o.push(" -> ");
            }
            let st = o.pos();
            if s.items.len() == 1 {
                o.names(&s.items);
            } else {
                o.push("[");
                o.names(&s.items);
                o.push("]");
            }
            o.from(st, s.span);
        }
        o.from(start, spec.steps_span.unwrap_or(spec.top_span));
        o.push("\n");
    }
    o.blank();

    // Deadlock patterns.
    if auto {
        o.push("    ");
        o.tok("deadlock auto", spec.top_span);
        o.push("\n");
    }
    for d in spec.deadlocks.iter().filter(|_| !auto) {
        o.push("    ");
        let start = o.pos();
        o.push("deadlock {\n");
        o.push("        ");
        let c = o.pos();
        o.push("holding ");
        o.names(&d.holding);
        o.from(c, d.holding_span);
        o.push("\n");
        if !d.full.is_empty() {
            o.push("        ");
            let c = o.pos();
            o.push("full ");
            o.names(&d.full);
            o.from(c, d.full_span);
            o.push("\n");
        }
        o.push("        ");
        let c = o.pos();
        o.push("step ");
        for (i, n) in d.steps.iter().enumerate() {
            if i > 0 {
                o.push(", ");
            }
            o.tok(&fmt_num(n.v), n.span);
        }
        o.from(c, d.steps_span);
        o.push("\n");
        o.push("    }");
        o.from(start, d.span);
        o.push("\n");
    }
    while o.text.ends_with("\n\n") {
        o.text.pop();
    }
    o.push("}\n");
    o
}

/// The reach clauses of one robot: consecutive pick (place) entries with the
/// same target list become one clause with several arms; a leading `no_op`
/// is implicit, one elsewhere becomes `noop`.
fn reach(o: &mut Out, acts: &RobotActions) {
    let entries = &acts.entries;
    let mut i = 0;
    if entries.first().is_some_and(|e| e.cmd == Cmd::NoOp) {
        i = 1;
    }
    while i < entries.len() {
        let e = &entries[i];
        o.push("        ");
        let start = o.pos();
        match e.cmd {
            Cmd::NoOp => {
                o.push("noop");
                i += 1;
            }
            Cmd::Move => {
                o.push("move to ");
                o.names(&e.targets);
                i += 1;
            }
            Cmd::Pick | Cmd::Place => {
                let mut j = i + 1;
                while j < entries.len()
                    && entries[j].cmd == e.cmd
                    && entries[j].targets.len() == e.targets.len()
                    && entries[j].targets.iter().zip(&e.targets).all(|(a, b)| a.text == b.text)
                {
                    j += 1;
                }
                o.push(if e.cmd == Cmd::Pick { "pick arm " } else { "place arm " });
                for (k, x) in entries[i..j].iter().enumerate() {
                    if k > 0 {
                        o.push(", ");
                    }
                    o.tok(&fmt_num(x.arm.v), x.arm.span);
                }
                o.push(if e.cmd == Cmd::Pick { " from " } else { " into " });
                o.names(&e.targets);
                i = j;
            }
        }
        o.from(start, e.span);
        o.push("\n");
    }
}
