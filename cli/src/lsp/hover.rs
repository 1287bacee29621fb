//! Hover texts: a module's recipe steps, process time, its group's share
//! of the throughput ceiling and whether it limits the throughput bound; a
//! robot's arms, speed and reach; a number's value in SI units.

use super::document::Document;
use super::symbols::{NumberOcc, NumberRole, Sym};
use ctool_compiler::ceiling::Ceiling;
use ctool_compiler::model::{Command, ModuleKind, Tool};
use ctool_grammar::ast::Span;
use ctool_program::ThroughputBound;
use std::fmt::Write as _;

/// A unit of the language.
pub struct Unit {
    /// As written (`mm/s`).
    pub name: &'static str,
    /// The factor to its SI unit.
    pub factor: f64,
    /// The SI unit (empty for a fraction).
    pub si: &'static str,
    /// Its name in words.
    pub long: &'static str,
}

/// The units of the language (docs/language.md §2.8) with their value in SI
/// units. The compiler's canonical speed is mm/s; SI is m/s.
pub const UNITS: &[Unit] = &[
    Unit { name: "s", factor: 1.0, si: "s", long: "seconds" },
    Unit { name: "ms", factor: 0.001, si: "s", long: "milliseconds" },
    Unit { name: "min", factor: 60.0, si: "s", long: "minutes" },
    Unit { name: "mm/s", factor: 0.001, si: "m/s", long: "millimetres per second" },
    Unit { name: "m/s", factor: 1.0, si: "m/s", long: "metres per second" },
    Unit { name: "%", factor: 0.01, si: "", long: "percent" },
];

/// `v` without trailing zeros, rounded to 9 significant decimals so that
/// `0.001 * 1500` prints as `1.5`.
fn num(v: f64) -> String {
    let r = format!("{:.9}", v);
    let r = r.trim_end_matches('0').trim_end_matches('.');
    if r == "-0" {
        "0".to_string()
    } else {
        r.to_string()
    }
}

/// The hover of a number.
pub fn number(n: &NumberOcc) -> Option<String> {
    match n.role {
        NumberRole::Coordinate => Some(format!("`{}` mm = {} m", n.text, num(n.value / 1000.0))),
        NumberRole::Quantity => {
            let unit = n.unit.as_deref()?;
            Some(match UNITS.iter().find(|u| u.name == unit) {
                Some(u) if u.si.is_empty() => {
                    format!("`{} {unit}` = {} ({}, as a fraction)", n.text, num(n.value * u.factor), u.long)
                }
                Some(u) => format!("`{} {unit}` = {} {} ({})", n.text, num(n.value * u.factor), u.si, u.long),
                None => format!(
                    "`{unit}` is not a unit of ctool; known: {}",
                    UNITS.iter().map(|u| format!("`{}`", u.name)).collect::<Vec<_>>().join(", ")
                ),
            })
        }
    }
}

fn kind_text(k: ModuleKind) -> &'static str {
    match k {
        ModuleKind::LoadPort => "load port",
        ModuleKind::Airlock => "airlock",
        ModuleKind::Process => "process module",
        ModuleKind::Buffer => "buffer",
    }
}

fn grammar_kind_text(k: ctool_grammar::ast::ModuleKind) -> &'static str {
    use ctool_grammar::ast::ModuleKind as K;
    match k {
        K::LoadPort => "load port",
        K::Airlock => "airlock",
        K::Process => "process module",
        K::Buffer => "buffer",
    }
}

fn steps_text(steps: &[u32]) -> String {
    let s: Vec<String> = steps.iter().map(u32::to_string).collect();
    match s.len() {
        0 => "no recipe step".to_string(),
        1 => format!("recipe step {}", s[0]),
        _ => format!("recipe steps {}", s.join(", ")),
    }
}

fn list(names: &[String]) -> String {
    let n = names.len();
    let quoted = |x: &[String]| x.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ");
    if n <= 6 {
        quoted(names)
    } else {
        format!("{}, ... , `{}` ({n})", quoted(&names[..3]), names[n - 1])
    }
}

fn src_text(src: &str, s: Span) -> &str {
    src.get(s.start..s.end).unwrap_or("")
}

fn module_compiled(tool: &Tool, ceiling: &Ceiling, bound: Option<&ThroughputBound>, src: &str, m: usize) -> String {
    let module = &tool.modules[m];
    let mut o = format!("**{}** `{}`\n\n", kind_text(module.kind), module.name);
    let written: Vec<String> = module
        .steps
        .iter()
        .filter_map(|&k| tool.recipe.get((k as usize).checked_sub(1)?))
        .map(|s| src_text(src, s.span).to_string())
        .collect();
    let _ = write!(o, "- {}", steps_text(&module.steps));
    if !written.is_empty() {
        let _ = write!(o, " (`{}`)", written.join("`, `"));
    }
    o.push('\n');
    match module.kind {
        ModuleKind::LoadPort => {
            let _ = writeln!(o, "- supplies {} wafers and takes them back", tool.wafers);
        }
        ModuleKind::Airlock => {
            let _ = writeln!(
                o,
                "- process time {} s after a place and again after a pick (pump-back)",
                num(module.process_time)
            );
        }
        _ => {
            let _ = writeln!(o, "- process time {} s", num(module.process_time));
        }
    }
    if let Some(c) = module.clean {
        let _ = writeln!(
            o,
            "- cleaned for {} s after every {} wafer{} (it takes no wafer meanwhile; {} s per wafer in the ceiling and the bound)",
            num(c.time),
            c.every,
            if c.every == 1 { "" } else { "s" },
            num(c.time / c.every as f64)
        );
    }
    if let Some(r) = module.residency {
        let _ = writeln!(
            o,
            "- residency limit {} s: a finished wafer must be picked within it, else it is {}",
            num(r.limit),
            if r.scrap { "scrapped (it does not count)" } else { "counted as a violation" }
        );
    }
    let group = ceiling.groups.iter().find(|g| module.steps.iter().any(|k| g.steps.contains(k)));
    if let Some(g) = group {
        let share = if g.capacity > 0.0 { 100.0 * ceiling.wafers_per_hour / g.capacity } else { 0.0 };
        let bottleneck = ceiling.bottleneck.contains(&g.written);
        let _ = writeln!(
            o,
            "- group `{}`: {} module{}, cycle >= {} s, at most {:.1} wafers/h; the throughput ceiling of {:.1} wafers/h is {:.0} % of it{}",
            g.written,
            g.modules,
            if g.modules == 1 { "" } else { "s" },
            num((g.min_cycle * 10.0).round() / 10.0),
            g.capacity,
            ceiling.wafers_per_hour,
            share,
            if bottleneck { " (the bottleneck)" } else { "" }
        );
        if let Some(b) = bound {
            let limiting = b.limiting.iter().find(|r| r.name == g.written);
            let _ = writeln!(
                o,
                "- throughput bound (robots included): {:.1} wafers/h steady, {:.1} in {} s; `{}` {}",
                b.steady_wafers_per_hour,
                b.wafers_per_hour_within(crate::check::BOUND_HORIZON_S),
                crate::check::BOUND_HORIZON_S,
                g.written,
                match limiting {
                    Some(r) => format!("is {:.0} % busy at the bound (it limits it)", 100.0 * r.utilization),
                    None => "does not limit it".to_string(),
                }
            );
            if let (Some(m), Some(within)) = (&b.mean, b.mean_wafers_per_hour_within(crate::check::BOUND_HORIZON_S)) {
                let _ = writeln!(
                    o,
                    "- mean bound (on average over the process-time draws): {:.1} wafers/h steady, {:.1} in {} s",
                    m.steady_wafers_per_hour,
                    within,
                    crate::check::BOUND_HORIZON_S
                );
            }
        }
    }
    let [x, y, z] = module.position;
    let _ = writeln!(o, "- at ({}, {}, {}) mm", num(x), num(y), num(z));
    o
}

fn robot_compiled(tool: &Tool, ceiling: &Ceiling, r: usize) -> String {
    let robot = &tool.robots[r];
    let mut o = format!(
        "**robot** `{}`: {} arm{}, {} mm/s ({} m/s)\n\n",
        robot.name,
        robot.arms,
        if robot.arms == 1 { "" } else { "s" },
        num(robot.speed),
        num(robot.speed / 1000.0)
    );
    let acts = &tool.actions[robot.actions.clone()];
    let _ =
        writeln!(o, "- {} actions (ids {}-{})", acts.len(), robot.actions.start, robot.actions.end.saturating_sub(1));
    for (cmd, verb) in [(Command::Pick, "pick from"), (Command::Place, "place into"), (Command::Move, "move to")] {
        let mut targets: Vec<String> = Vec::new();
        let mut arms: Vec<u32> = Vec::new();
        for a in acts.iter().filter(|a| a.command == cmd) {
            if let Some(t) = a.target {
                let name = &tool.modules[t].name;
                if !targets.contains(name) {
                    targets.push(name.clone());
                }
            }
            if a.arm > 0 && !arms.contains(&a.arm) {
                arms.push(a.arm);
            }
        }
        if targets.is_empty() {
            continue;
        }
        let arms = if arms.is_empty() {
            String::new()
        } else {
            format!(" (arm {})", arms.iter().map(u32::to_string).collect::<Vec<_>>().join(", "))
        };
        let _ = writeln!(o, "- {verb}{arms}: {}", list(&targets));
    }
    if let Some(b) = ceiling.robots.iter().find(|b| b.robot == robot.name) {
        match b.capacity {
            Some(c) if !b.moves.is_empty() => {
                let moves: Vec<String> = b.moves.iter().map(|k| format!("{k}->{}", k + 1)).collect();
                let _ = writeln!(
                    o,
                    "- alone serves the moves {}: busy >= {:.2} s per wafer, at most {:.1} wafers/h{}",
                    moves.join(", "),
                    b.handling_time + b.travel_time,
                    c,
                    if ceiling.bottleneck.contains(&robot.name) { " (the bottleneck)" } else { "" }
                );
            }
            _ => {
                let _ = writeln!(o, "- shares every move it makes with another robot (no bound of its own)");
            }
        }
    }
    let [x, y, z] = robot.position;
    let _ = writeln!(o, "- starts at ({}, {}, {}) mm", num(x), num(y), num(z));
    o
}

/// Why a hover has no recipe, reach or throughput information.
fn missing(doc: &Document) -> &'static str {
    match &doc.checked {
        None => "(the compiler is still running on this version)",
        Some(_) => "(the tool has errors: no recipe, reach or throughput information)",
    }
}

/// The hover of a symbol, or `None` when there is nothing to say.
pub fn symbol(doc: &Document, sym: &Sym) -> Option<String> {
    let compiled = doc.compiled();
    let src: &str = &doc.text;
    match sym {
        Sym::Tool => {
            let c = compiled?;
            Some(format!(
                "**tool** `{}`: {} modules, {} robots, {} actions\n\nthroughput ceiling {:.1} wafers/h, bottleneck {}",
                c.tool.name,
                c.tool.modules.len(),
                c.tool.robots.len(),
                c.tool.actions.len(),
                c.ceiling.wafers_per_hour,
                c.ceiling.bottleneck.iter().map(|b| format!("`{b}`")).collect::<Vec<_>>().join(", ")
            ))
        }
        Sym::Module(name) => {
            if let Some(c) = compiled {
                let m = c.tool.modules.iter().position(|m| &m.name == name);
                if let Some(m) = m {
                    return Some(module_compiled(&c.tool, &c.ceiling, c.program.bound.as_ref(), src, m));
                }
            }
            let m = doc.symbols.modules_named(name).next();
            match m {
                Some(m) => {
                    let mut o = format!("**{}** `{}`\n\n", grammar_kind_text(m.kind), m.name);
                    if let Some(p) = &m.process {
                        let _ = writeln!(o, "- process {p}");
                    }
                    if let Some(p) = &m.position {
                        let _ = writeln!(o, "- at {p} mm");
                    }
                    o.push('\n');
                    o.push_str(missing(doc));
                    Some(o)
                }
                None if doc.symbols.robots_named(name).next().is_some() => {
                    Some(format!("`{name}` is a robot, not a module"))
                }
                None => Some(format!("no module is called `{name}`")),
            }
        }
        Sym::Group(prefix) => {
            let members: Vec<String> =
                doc.symbols.group_members(prefix).into_iter().map(|i| doc.symbols.modules[i].name.clone()).collect();
            if members.is_empty() {
                return Some(format!("`{prefix}*` matches no module"));
            }
            let mut o = format!(
                "**group** `{prefix}*`: {} module{}: {}\n",
                members.len(),
                if members.len() == 1 { "" } else { "s" },
                list(&members)
            );
            if let Some(c) = compiled {
                let idx: Vec<usize> = c
                    .tool
                    .modules
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| members.contains(&m.name))
                    .map(|(i, _)| i)
                    .collect();
                let steps: Vec<u32> = c
                    .tool
                    .recipe
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.modules.iter().any(|m| idx.contains(m)))
                    .map(|(k, _)| k as u32 + 1)
                    .collect();
                let _ = writeln!(o, "\n- {}", steps_text(&steps));
                for g in c.ceiling.groups.iter().filter(|g| g.steps.iter().any(|k| steps.contains(k))) {
                    let share = if g.capacity > 0.0 { 100.0 * c.ceiling.wafers_per_hour / g.capacity } else { 0.0 };
                    let _ = writeln!(
                        o,
                        "- group `{}` at most {:.1} wafers/h; the ceiling of {:.1} wafers/h is {:.0} % of it{}",
                        g.written,
                        g.capacity,
                        c.ceiling.wafers_per_hour,
                        share,
                        if c.ceiling.bottleneck.contains(&g.written) { " (the bottleneck)" } else { "" }
                    );
                }
            }
            Some(o)
        }
        Sym::Robot(name) => {
            if let Some(c) = compiled {
                if let Some(r) = c.tool.robots.iter().position(|r| &r.name == name) {
                    return Some(robot_compiled(&c.tool, &c.ceiling, r));
                }
            }
            let r = doc.symbols.robots_named(name).next();
            Some(match r {
                Some(r) => format!(
                    "**robot** `{}`{}\n\n{}",
                    r.name,
                    r.arms.map_or(String::new(), |(n, _)| format!(": {n} arm{}", if n == 1 { "" } else { "s" })),
                    missing(doc)
                ),
                None => format!("no robot is called `{name}`"),
            })
        }
        Sym::Arm(name, k) => {
            let r = doc.symbols.robots_named(name).next();
            let arms = r.and_then(|r| r.arms).map(|a| a.0);
            Some(match arms {
                Some(n) if *k >= 1 && *k <= n => {
                    format!("**arm** {k} of robot `{name}` ({n} arm{})", if n == 1 { "" } else { "s" })
                }
                Some(n) => format!("robot `{name}` has no arm {k}: it has {n}"),
                None => format!("arm {k} of `{name}`"),
            })
        }
        Sym::Label(label) => {
            let c = compiled?;
            let (i, p) =
                c.tool.deadlocks.iter().enumerate().find(|(_, p)| p.label.as_deref() == Some(label.as_str()))?;
            let arms: Vec<String> =
                p.holding.iter().map(|a| format!("{}.{}", c.tool.robots[a.robot].name, a.arm)).collect();
            let full: Vec<String> = p.full.iter().map(|m| c.tool.modules[m.module].name.clone()).collect();
            let steps = p.steps.iter().map(u32::to_string).collect::<Vec<_>>().join(" or ");
            let robots = p.robots.iter().map(|&r| format!("`{}`", c.tool.robots[r].name)).collect::<Vec<_>>();
            let mut o = format!(
                "**deadlock pattern** #{} \"{label}\"\n\nforbids {} to pick a step-{steps} wafer while ",
                i + 1,
                robots.join(", ")
            );
            if !full.is_empty() {
                let _ = write!(o, "{} {} full and ", list(&full), if full.len() == 1 { "is" } else { "are all" });
            }
            let arms = arms.iter().map(|a| format!("`{a}`")).collect::<Vec<_>>().join(", ");
            let _ = write!(o, "every arm of {arms} but the picking one holds a wafer");
            if !p.empty.is_empty() {
                let empty: Vec<String> = p.empty.iter().map(|m| c.tool.modules[m.module].name.clone()).collect();
                let _ = write!(o, ", and {} {} empty", list(&empty), if empty.len() == 1 { "is" } else { "are all" });
            }
            if !p.carrying.is_empty() {
                let steps = p.carrying.iter().map(u32::to_string).collect::<Vec<_>>().join(" or ");
                let _ = write!(o, " (each a wafer at step {steps})");
            }
            Some(o)
        }
        Sym::WaferType(name) => {
            let Some(c) = compiled else { return Some(format!("**wafer type** `{name}`")) };
            let (i, t) = c.tool.types.iter().enumerate().find(|(_, t)| &t.name == name)?;
            let shares = c.tool.shares();
            let route: Vec<String> = (t.first..=t.last)
                .map(|k| {
                    let sp = c.tool.recipe[(k - 1) as usize].span;
                    src.get(sp.start..sp.end).unwrap_or("").to_string()
                })
                .collect();
            Some(format!(
                "**wafer type** `{name}`: steps {} to {} ({})\n\n{} of every {} wafers the load port releases \
                 ({:.0} %)",
                t.first,
                t.last,
                route.join(" -> "),
                c.tool.mix.iter().filter(|&&x| x == i).count(),
                c.tool.mix.len(),
                100.0 * shares[i]
            ))
        }
        Sym::DeadlockAuto => {
            let c = compiled?;
            if let Some(comp) = &c.compositional {
                return Some(format!(
                    "**deadlock auto**: the tool is too large for the exact supervisor, so the masks are {} deadlock \
                     patterns of the compositional synthesis (docs/analysis.md §11), proved by the decomposition and \
                     each narrowed to what the other arms carry; {} of {} local states kept\n\n```ctool\n{}```",
                    comp.patterns.len(),
                    comp.local_states.1,
                    comp.local_states.0,
                    comp.text
                ));
            }
            let Some(t) = &c.program.masks.supervisor else {
                return Some("**deadlock auto**: synthesised masks (not compiled for this version)".to_string());
            };
            let st = &t.stats;
            Some(format!(
                "**deadlock auto**: the masks are the maximally permissive supervisor of the abstract model \
                 (docs/analysis.md §11): they forbid exactly the picks and places after which the tool can no \
                 longer be emptied\n\n{} abstract states explored, {} of them live; under the masks {} are \
                 reachable and {} (state, action) pairs forbidden, in a table of {} states (`ctoolc compile \
                 --emit supervisor` lists it)",
                st.explored_states,
                st.live_states,
                st.reachable_states,
                st.forbidden_pairs,
                t.len()
            ))
        }
    }
    .map(|s| s.trim_end().to_string())
}

#[cfg(test)]
mod tests {
    use super::{num, UNITS};

    /// A valid tool with `line` added to its block.
    fn tool_with(line: &str) -> String {
        format!(
            "tool t {{\n    handling 1 s\n    loadport LP at (0, 0, 0)\n    module PM at (1000, 0, 0) process 1 s\n    \
             robot R arms 1 speed 1 m/s at (0, 0, 0) {{\n        pick from LP, PM\n        place into LP, PM\n    }}\n    \
             recipe LP -> PM -> LP\n    {line}\n}}\n"
        )
    }

    #[test]
    fn the_units_are_the_compilers() {
        for u in UNITS {
            let line = match u.si {
                "s" => format!("run {{ horizon 10 {} }}", u.name),
                "m/s" => format!("robot R2 arms 1 speed 1 {} at (0, 0, 0) {{ }}", u.name),
                _ => format!("variation 10 {}", u.name),
            };
            let r = ctool_compiler::compile_source(&tool_with(&line));
            assert!(r.is_ok(), "`{}` is not accepted: {:?}", u.name, r.err());
        }
    }

    #[test]
    fn numbers_print_without_noise() {
        assert_eq!(num(1500.0 * 0.001), "1.5");
        assert_eq!(num(1000.0 * 0.001), "1");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(0.1), "0.1");
    }
}
