//! Diagnostics and descriptions of abstract states.

use super::model::{Setup, STEP};
use super::{action_text, Analysis, Counterexample, Kind, Phase};
use crate::codes;
use crate::model::{Command, StartState, Tool};
use crate::program::Program;
use crate::{Diagnostic, Diagnostics};
use ctool_grammar::ast::Span;
use indexmap::IndexMap;
use std::fmt::Write as _;

/// The modules of `set` as names and wildcard patterns, in declaration
/// order: a pattern `P*` is used when it matches exactly modules of `set`
/// (and at least two); the longest such prefix is chosen.
pub fn module_list(tool: &Tool, set: &[usize]) -> Vec<String> {
    let mut sorted: Vec<usize> = set.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut out = Vec::new();
    let mut covered = vec![false; tool.modules.len()];
    for &m in &sorted {
        if covered[m] {
            continue;
        }
        let name = &tool.modules[m].name;
        let mut best: Option<((usize, bool, usize), String)> = None; // ((coverage, nice, length), prefix)
        for (i, _) in name.char_indices().skip(1) {
            let prefix = &name[..i];
            let matched: Vec<usize> =
                (0..tool.modules.len()).filter(|&o| tool.modules[o].name.starts_with(prefix)).collect();
            if matched.len() < 2 || !matched.iter().all(|o| sorted.binary_search(o).is_ok()) {
                continue;
            }
            // The largest coverage; then a prefix that ends at a separator
            // or before a digit (`Airlock_*`, `Chamber*`); then the longest.
            let next = name[i..].chars().next();
            let nice = prefix.ends_with(['.', '_', '-']) || next.is_some_and(|c| c.is_ascii_digit());
            let key = (matched.len(), nice, i);
            if best.as_ref().is_none_or(|(k, _)| key >= *k) {
                best = Some((key, prefix.to_string()));
            }
        }
        match best {
            Some((_, prefix)) => {
                for (o, md) in tool.modules.iter().enumerate() {
                    if md.name.starts_with(&prefix) {
                        covered[o] = true;
                    }
                }
                out.push(format!("{prefix}*"));
            }
            None => {
                covered[m] = true;
                out.push(name.clone());
            }
        }
    }
    out
}

/// What a state holds: arms with their wafers' steps, and full modules.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateDesc {
    /// `(arm as ROBOT.N, step)`.
    pub holding: Vec<(String, u8)>,
    /// `(module, step)`, in declaration order.
    pub full: Vec<(usize, u8)>,
}

/// Describes the wafers of a state.
pub fn describe_state(tool: &Tool, s: &Setup, st: &[u8]) -> StateDesc {
    let mut holding = Vec::new();
    for (r, rb) in tool.robots.iter().enumerate() {
        for arm in 1..=rb.arms {
            let v = st[s.arm_slot(r, arm)] & STEP;
            if v != 0 {
                holding.push((format!("{}.{arm}", rb.name), v));
            }
        }
    }
    let full = (0..s.n_mod).filter(|&m| m != s.lp && st[m] & STEP != 0).map(|m| (m, st[m] & STEP)).collect();
    StateDesc { holding, full }
}

fn steps_suffix(steps: &[u8]) -> String {
    let mut v: Vec<u8> = steps.to_vec();
    v.sort_unstable();
    v.dedup();
    let list: Vec<String> = v.iter().map(|k| k.to_string()).collect();
    format!("step{} {}", if v.len() == 1 { "" } else { "s" }, list.join(", "))
}

/// One line: `ATM.1 (step 1), VTM.1 (step 4) hold wafers; Airlock_Entry
/// (step 2), Chamber1.* (step 3) are full`.
pub fn state_text(tool: &Tool, s: &Setup, st: &[u8]) -> String {
    let d = describe_state(tool, s, st);
    let mut parts = Vec::new();
    if !d.holding.is_empty() {
        let arms: Vec<String> = d.holding.iter().map(|(a, k)| format!("`{a}` (step {k})")).collect();
        parts.push(format!("{} hold{} a wafer", list(&arms), if arms.len() == 1 { "s" } else { "" }));
    }
    if !d.full.is_empty() {
        // Group modules by the text of their compressed list, keeping steps.
        let groups = full_groups(tool, &d.full);
        let g: Vec<String> = groups.iter().map(|(name, steps)| format!("`{name}` ({})", steps_suffix(steps))).collect();
        parts.push(format!("{} {} full", list(&g), if g.len() == 1 && !g[0].contains('*') { "is" } else { "are" }));
    }
    for r in 0..s.n_rob {
        let v = st[s.pend_slot(r)];
        if v > 0 {
            if let Some(&a) = s.pending[r].get(v as usize - 1) {
                parts.push(format!("`{}` is in flight", action_text(tool, a as usize)));
            }
        }
    }
    if parts.is_empty() {
        "the tool is empty".to_string()
    } else {
        parts.join("; ")
    }
}

/// Full modules as compressed names, each with the steps of its wafers.
fn full_groups(tool: &Tool, full: &[(usize, u8)]) -> Vec<(String, Vec<u8>)> {
    let mods: Vec<usize> = full.iter().map(|x| x.0).collect();
    let names = module_list(tool, &mods);
    names
        .into_iter()
        .map(|n| {
            let steps: Vec<u8> = full
                .iter()
                .filter(|(m, _)| match n.strip_suffix('*') {
                    Some(p) => tool.modules[*m].name.starts_with(p),
                    None => tool.modules[*m].name == n,
                })
                .map(|x| x.1)
                .collect();
            (n, steps)
        })
        .collect()
}

/// The state as the clauses of a deadlock pattern (`holding ...` and `full ...`).
pub fn pattern_text(tool: &Tool, s: &Setup, st: &[u8]) -> String {
    let d = describe_state(tool, s, st);
    let mut o = String::new();
    if !d.holding.is_empty() {
        let arms: Vec<&str> = d.holding.iter().map(|(a, _)| a.as_str()).collect();
        let _ = writeln!(o, "holding {}", arms.join(", "));
    }
    if !d.full.is_empty() {
        let mods: Vec<usize> = d.full.iter().map(|x| x.0).collect();
        let _ = writeln!(o, "full {}", module_list(tool, &mods).join(", "));
    }
    o
}

fn list(items: &[String]) -> String {
    match items.len() {
        0 => String::new(),
        1 => items[0].clone(),
        n => format!("{} and {}", items[..n - 1].join(", "), items[n - 1]),
    }
}

use ctool_grammar::ast::LineIndex;

/// One step of a path for people: `VTM pick arm 2 Chamber2.1 (step-4 wafer)`.
pub fn step_text(tool: &Tool, step: &super::Step) -> String {
    let mut t = action_text(tool, step.action as usize);
    match step.phase {
        Phase::Atomic => {}
        Phase::Issue => t.push_str(" (issued)"),
        Phase::Complete => t.push_str(" (completes)"),
    }
    if step.wafer_step != 0 {
        let _ = write!(t, ", a step-{} wafer", step.wafer_step);
    }
    t
}

/// The numbered path, one action per line, with the source location of the
/// clause that enables each.
pub fn path_text(tool: &Tool, src: &str, cex: &Counterexample) -> String {
    let texts: Vec<String> = cex.steps.iter().map(|s| step_text(tool, s)).collect();
    let w = texts.iter().map(String::len).max().unwrap_or(0);
    let nw = cex.steps.len().to_string().len();
    let mut o = String::new();
    let lines = LineIndex::new(src);
    for (i, (s, t)) in cex.steps.iter().zip(&texts).enumerate() {
        let (l, c) = lines.line_col(src, tool.actions[s.action as usize].span.start);
        let _ = writeln!(o, "  {:>nw$}. {t:<w$}  {l}:{c}", i + 1);
    }
    o
}

fn start_text(tool: &Tool) -> &'static str {
    match tool.start {
        StartState::Empty => "the empty tool (`start empty`)",
        StartState::Full => "the full tool (`start full`)",
    }
}

/// Labels for the actions of a path: one per distinct span, naming the
/// step numbers; the span of the last action is the primary label.
fn path_labels(tool: &Tool, cex: &Counterexample, mut d: Diagnostic, last_text: &str) -> Diagnostic {
    let mut groups: IndexMap<(usize, usize), Vec<usize>> = IndexMap::new();
    for (i, s) in cex.steps.iter().enumerate() {
        let sp = tool.actions[s.action as usize].span;
        groups.entry((sp.start, sp.end)).or_default().push(i);
    }
    let n = cex.steps.len();
    let mut labels: Vec<(Span, String, bool)> = Vec::new();
    for ((a, b), idx) in &groups {
        let mut names: Vec<String> = Vec::new();
        for &i in idx {
            let t = action_text(tool, cex.steps[i].action as usize);
            if !names.contains(&t) {
                names.push(t);
            }
        }
        let nums: Vec<String> = idx.iter().take(8).map(|i| (i + 1).to_string()).collect();
        let more = if idx.len() > 8 { format!(" and {} more", idx.len() - 8) } else { String::new() };
        let what = if names.len() <= 2 { names.join(", ") } else { format!("{}, ...", names[..2].join(", ")) };
        let primary = idx.contains(&(n - 1));
        let mut text =
            format!("{} {}{more}: {what}", if idx.len() == 1 { "action" } else { "actions" }, nums.join(", "));
        if primary {
            let _ = write!(text, "; {last_text}");
        }
        labels.push((Span::new(*a, *b), text, primary));
    }
    for (sp, text, primary) in labels {
        d = if primary { d.with_primary(sp, text) } else { d.with_label(sp, text) };
    }
    d
}

fn forbidding_labels(tool: &Tool, cex: &Counterexample, mut d: Diagnostic) -> Diagnostic {
    for &(pi, a) in &cex.forbidding {
        d = d.with_label(
            tool.deadlocks[pi as usize].span,
            format!("forbids `{}` in the final state", action_text(tool, a as usize)),
        );
    }
    d
}

fn pattern_name(tool: &Tool, pi: usize) -> String {
    tool.deadlocks[pi].label.as_ref().map_or(format!("#{}", pi + 1), |l| format!("\"{l}\""))
}

/// The help text of a counterexample.
fn cex_help(tool: &Tool, s: &Setup, src: &str, cex: &Counterexample, what: &str) -> String {
    let mut h = String::new();
    let n = cex.steps.len();
    let how = if cex.shortest {
        "the shortest path"
    } else {
        "a path (found by a directed search; not necessarily the shortest)"
    };
    let _ = writeln!(
        h,
        "{how} from {}, {n} action{} (each with the line:column of the reach clause that enables it):",
        start_text(tool),
        if n == 1 { "" } else { "s" }
    );
    h.push_str(&path_text(tool, src, cex));
    if cex.overlap() {
        let _ = writeln!(h, "an action marked (issued) is still travelling while the next ones complete");
    }
    let _ = writeln!(h, "{what}: {}", state_text(tool, s, &cex.state));
    let pat = pattern_text(tool, s, &cex.state);
    // The pattern that forbids the last pick, whole (with its `step`), so
    // that it can be pasted into the tool; a place or a completion cannot be
    // forbidden by it, so then only the state's clauses are shown.
    let last_pick = cex
        .steps
        .last()
        .filter(|st| st.phase == Phase::Atomic && tool.actions[st.action as usize].command == Command::Pick);
    if !pat.is_empty() {
        match last_pick {
            Some(st) => {
                let _ = writeln!(h, "as a pattern that forbids the last pick (it can be pasted into the tool):");
                let _ = writeln!(h, "  deadlock {{");
                for l in pat.lines() {
                    let _ = writeln!(h, "      {l}");
                }
                let _ = writeln!(h, "      step {}", st.wafer_step);
                let _ = writeln!(h, "  }}");
            }
            None => {
                let _ = writeln!(h, "as the clauses of a pattern (the last action cannot be forbidden: a pattern must forbid an earlier pick):");
                for l in pat.lines() {
                    let _ = writeln!(h, "  {l}");
                }
            }
        }
    }
    if cex.count > 1 {
        let _ = writeln!(h, "{} such states are reachable in all", cex.count);
    }
    h.push_str("`ctoolc check --suggest` proposes deadlock patterns that prevent it; `--trace FILE` writes this path");
    h
}

/// Every diagnostic of an analysis.
pub fn diagnostics(tool: &Tool, p: &Program, s: &Setup, src: &str, a: &Analysis) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let lp = &tool.modules[s.lp].name;
    for cex in &a.deadlocks {
        let n = cex.steps.len();
        let d = Diagnostic::error(
            codes::deadlock::REACHABLE,
            format!(
                "the tool can deadlock after {n} action{}: no wafer can ever return to `{lp}`",
                if n == 1 { "" } else { "s" }
            ),
        );
        let d = path_labels(tool, cex, d, "after it the tool is dead");
        let d = forbidding_labels(tool, cex, d);
        diags.push(d.with_help(pair_rule_note(a) + &cex_help(tool, s, src, cex, "dead state")));
    }
    for cex in &a.livelocks {
        let n = cex.steps.len();
        let (code, message, what) = match cex.kind {
            Kind::StuckWafer => {
                let names: Vec<String> = cex
                    .stuck
                    .iter()
                    .map(|&slot| {
                        if slot < s.n_mod {
                            format!("`{}`", tool.modules[slot].name)
                        } else {
                            let (r, arm) = s.arm_of_slot(slot);
                            format!("`{}.{arm}`", tool.robots[r].name)
                        }
                    })
                    .collect();
                (
                    codes::deadlock::STUCK_WAFER,
                    format!(
                        "after {n} action{} the wafer{} in {} can never finish, while others still can",
                        if n == 1 { "" } else { "s" },
                        if names.len() == 1 { "" } else { "s" },
                        list(&names)
                    ),
                    "state",
                )
            }
            _ => (
                codes::deadlock::BLOCKED,
                format!(
                    "after {n} action{} no wafer in the tool can move on; only new wafers can enter",
                    if n == 1 { "" } else { "s" }
                ),
                "blocked state",
            ),
        };
        let d = Diagnostic::error(code, message);
        let last = if cex.kind == Kind::StuckWafer {
            "after it those wafers can never finish"
        } else {
            "after it no wafer can move on"
        };
        let d = path_labels(tool, cex, d, last);
        let d = forbidding_labels(tool, cex, d);
        diags.push(d.with_help(cex_help(tool, s, src, cex, what)));
    }
    if a.no_progress && a.deadlocks.is_empty() {
        let mut d = Diagnostic::error(codes::deadlock::NO_PROGRESS, format!("no wafer can ever return to `{lp}`"));
        let killers: Vec<usize> = (0..tool.deadlocks.len()).filter(|&i| a.patterns[i].kills).collect();
        let recipe = tool.recipe.first().map_or(tool.name_span, |f| f.span.join(tool.recipe.last().unwrap().span));
        d = d.with_primary(recipe, "no wafer completes this recipe from the initial state");
        for &i in &killers {
            d = d.with_label(tool.deadlocks[i].span, "without this pattern wafers would finish");
        }
        let help = if a.pair_rule_cause {
            pair_rule_note(a).trim_end().to_string()
        } else if killers.is_empty() {
            "no sequence of picks and places allowed by the masks takes a wafer through the recipe".to_string()
        } else {
            format!(
                "the deadlock pattern{} {} forbid{} every way through the recipe; relax or remove {}",
                if killers.len() == 1 { "" } else { "s" },
                killers.iter().map(|&i| pattern_name(tool, i)).collect::<Vec<_>>().join(", "),
                if killers.len() == 1 { "s" } else { "" },
                if killers.len() == 1 { "it" } else { "them" }
            )
        };
        diags.push(d.with_help(help));
    }
    for (pi, u) in a.patterns.iter().enumerate() {
        let pat = &tool.deadlocks[pi];
        if let Some(d) = stale_steps(tool, p, pi) {
            // The cause, not the symptom: its steps are none that its
            // robots pick (a recipe edit shifted the step numbers?).
            diags.push(d);
            continue;
        }
        if u.forbids == 0 && (a.proved || !a.deadlocks.is_empty() || !a.livelocks.is_empty()) {
            diags.push(
                Diagnostic::warning(
                    codes::deadlock::UNUSED_PATTERN,
                    format!("deadlock pattern {} never forbids a pick", pattern_name(tool, pi)),
                )
                .with_primary(pat.span, "it forbids no pick in any reachable state")
                .with_help(format!(
                    "it matches no reachable state in which a pick of {} is otherwise valid; remove it, or check its `full` and `step` clauses",
                    pat.robots.iter().map(|&r| format!("`{}`", tool.robots[r].name)).collect::<Vec<_>>().join(", ")
                )),
            );
        } else if let Some(cex) = &u.blocks {
            if u.kills && a.no_progress {
                continue; // the no-progress error names it
            }
            let mut h = format!(
                "every dead state of the tool has a way out that this pattern forbids; the shallowest is reached from {}:\n",
                start_text(tool)
            );
            h.push_str(&path_text(tool, src, cex));
            let _ = writeln!(h, "dead state: {}", state_text(tool, s, &cex.state));
            let forb: Vec<String> = cex
                .forbidding
                .iter()
                .filter(|(q, _)| *q as usize == pi)
                .map(|(_, act)| format!("`{}`", action_text(tool, *act as usize)))
                .collect();
            if !forb.is_empty() {
                let _ = writeln!(h, "there it forbids {}", forb.join(", "));
            }
            h.push_str("narrow its `full` or `step` clause so that it lets these picks through");
            diags.push(
                Diagnostic::warning(
                    codes::deadlock::BLOCKING_PATTERN,
                    format!("deadlock pattern {} makes the tool dead by itself", pattern_name(tool, pi)),
                )
                .with_primary(pat.span, "without this pattern no reachable state would be dead")
                .with_help(h),
            );
        }
    }
    if tool.options.random_init_states > 0 && tool.start == crate::model::StartState::Empty {
        diags.push(
            Diagnostic::warning(
                codes::deadlock::RANDOM_STARTS,
                "the deadlock analysis covers the empty start only, not the random initial states",
            )
            .with_primary(tool.name_span, "random initial states not analysed")
            .with_help(
                "`options { random_init_states N }` starts episodes with wafers in the tool; a random start can \
                 deadlock even when the empty start cannot (simulations report it)",
            ),
        );
    }
    if let Some(why) = &a.undecided {
        diags.push(
            Diagnostic::warning(codes::deadlock::NOT_PROVED, "the deadlock analysis could not decide this tool")
                .with_primary(tool.name_span, "not proved free of deadlocks")
                .with_help(format!("{why}; run `ctoolc check --no-deadlock` to skip the analysis")),
        );
    }
    diags
}

/// Deadlock pattern `pi` when none of its `step`s is a step its robots ever
/// pick a wafer at: it can never forbid anything, and the likely cause is a
/// recipe edit that shifted the step numbers. Names what each step is now.
fn stale_steps(tool: &Tool, p: &Program, pi: usize) -> Option<Diagnostic> {
    let pat = &tool.deadlocks[pi];
    let mut picked: Vec<u32> = Vec::new();
    for a in p.actions.iter().filter(|a| a.command == Command::Pick && pat.robots.contains(&a.robot.index())) {
        if let Some(t) = a.target {
            for k in super::model::source_steps(p, t.index()) {
                if !picked.contains(&k) {
                    picked.push(k);
                }
            }
        }
    }
    if pat.steps.iter().any(|k| picked.contains(k)) {
        return None;
    }
    picked.sort_unstable();
    let robots: Vec<String> = pat.robots.iter().map(|&r| format!("`{}`", tool.robots[r].name)).collect();
    let names = |k: u32| -> String {
        let ms = p.recipe.get(k as usize - 1).map_or(&[][..], |ms| &ms[..]);
        ms.iter().map(|m| format!("`{}`", p.modules[m.index()].name)).collect::<Vec<_>>().join(", ")
    };
    let now: Vec<String> = pat.steps.iter().map(|&k| format!("step {k} is {}", names(k))).collect();
    let picks: Vec<String> = picked.iter().map(|&k| format!("step {k} ({})", names(k))).collect();
    let (who, verb) = if robots.len() == 1 { (robots[0].clone(), "picks") } else { (robots.join(", "), "pick") };
    Some(
        Diagnostic::warning(
            codes::deadlock::UNUSED_PATTERN,
            format!(
                "deadlock pattern {} can never forbid a pick: {who} never {verb} a wafer at its step",
                pattern_name(tool, pi)
            ),
        )
        .with_primary(pat.span, "its `step` names no step that its robots pick at")
        .with_help(format!(
            "{} now; {who} {verb} wafers at {}. If the recipe changed, its step numbers may have shifted: renumber \
             the pattern's `step`",
            now.join(", "),
            if picks.is_empty() { "no step".to_string() } else { picks.join(", ") }
        )),
    )
}

/// The first line of the help when the pair rule is the cause.
fn pair_rule_note(a: &Analysis) -> String {
    if !a.pair_rule_cause {
        return String::new();
    }
    "the cause is `options { pair_actions on }`: without it this tool is proved free of deadlocks. The \
     pair rule makes a robot that holds one wafer do the other command of its last pick or place next, \
     which here leaves it no valid action; turn it off (a deadlock pattern cannot help)\n"
        .to_string()
}
