//! Human-readable dumps of a compiled program (`ctoolc compile --emit`).
//! Stable text: the snapshot tests hold them.

use ctool_compiler::bytecode::{self, Names};
use ctool_compiler::model::Command;
use ctool_compiler::Program;
use std::fmt::Write as _;

fn action_text(p: &Program, a: usize) -> String {
    let act = &p.actions[a];
    let robot = &p.robots[act.robot.index()].name;
    let target = act.target.map_or(String::new(), |t| p.modules[t.index()].name.clone());
    match act.command {
        Command::NoOp => format!("{robot} no_op"),
        Command::Move => format!("{robot} move {target}"),
        Command::Pick => format!("{robot} pick arm {} {target}", act.arm),
        Command::Place => format!("{robot} place arm {} {target}", act.arm),
    }
}

/// `--emit actions`: the action table.
pub fn actions(p: &Program, file_name: &str) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "; action table of `{}` ({file_name}), {} actions, program {}",
        p.tool,
        p.actions.len(),
        &p.hash[..16]
    );
    let rw = p.robots.iter().map(|r| r.name.len()).max().unwrap_or(5).max(5);
    let tw = p.modules.iter().map(|m| m.name.len()).max().unwrap_or(6).max(6);
    let _ = writeln!(o, "{:>4}  {:<rw$}  {:<7}  {:>3}  {:<tw$}  source", "id", "robot", "command", "arm", "target");
    for (i, a) in p.actions.iter().enumerate() {
        let r = &p.robots[a.robot.index()];
        if i == r.first_action.index() {
            let _ = writeln!(o, "; {}: actions {}-{}", r.name, r.first_action.0, r.first_action.0 + r.action_count - 1);
        }
        let arm = if a.arm == 0 { "-".to_string() } else { a.arm.to_string() };
        let target = a.target.map_or("-".to_string(), |t| p.modules[t.index()].name.clone());
        let _ = writeln!(
            o,
            "{:>4}  {:<rw$}  {:<7}  {:>3}  {:<tw$}  {}:{}",
            a.id,
            r.name,
            a.command.reference_name(),
            arm,
            target,
            a.line,
            a.column
        );
    }
    o
}

/// `--emit bytecode`: the disassembly of every action's mask program, each
/// instruction with the source location it came from.
pub fn bytecode(p: &Program, file_name: &str) -> String {
    let modules: Vec<String> = p.modules.iter().map(|m| m.name.clone()).collect();
    let robots: Vec<String> = p.robots.iter().map(|r| r.name.clone()).collect();
    let names = Names { modules: &modules, robots: &robots };
    let mut o = String::new();
    let _ = writeln!(
        o,
        "; mask bytecode of `{}` ({file_name}): {} actions, {} instructions, {} deadlock guards, program {}",
        p.tool,
        p.actions.len(),
        p.masks.code.len(),
        p.masks.guards.len(),
        &p.hash[..16]
    );
    let _ =
        writeln!(o, "; turn rules (current robot, already selected) are applied by the runtime before these programs");
    if let Some(t) = &p.masks.supervisor {
        let _ = writeln!(
            o,
            "; `supervised` reads the synthesised masks (deadlock auto): a table of {} states forbidding {} actions \
             in all (--emit supervisor lists it)",
            t.len(),
            t.forbidden.len()
        );
    }
    for a in 0..p.actions.len() {
        let act = &p.actions[a];
        let _ = writeln!(o, "\naction {a}: {}  ; {}:{}", action_text(p, a), act.line, act.column);
        bytecode::disassemble_action(&p.masks, a, &names, &mut o);
    }
    o
}

/// `--emit supervisor`: the synthesised masks, one line per state of the
/// table: the state (each module and arm with the step of its wafer, `-`
/// when empty) and the actions forbidden there (docs/bytecode.md,
/// "Supervisor table").
pub fn supervisor(p: &Program, file_name: &str) -> String {
    let mut o = String::new();
    let Some(t) = &p.masks.supervisor else {
        let _ = writeln!(
            o,
            "; `{}` ({file_name}) has no synthesised masks: its masks are its deadlock patterns (`--emit bytecode`); \
             write `deadlock auto` or pass `--masks auto`",
            p.tool
        );
        return o;
    };
    let st = &t.stats;
    let _ = writeln!(
        o,
        "; synthesised masks of `{}` ({file_name}), program {}: {} states explored, {} of them live (the tool can \
         still be emptied), {} reachable under the masks; {} (state, action) pairs forbidden, in the {} states below",
        p.tool,
        &p.hash[..16],
        st.explored_states,
        st.live_states,
        st.reachable_states,
        st.forbidden_pairs,
        t.len()
    );
    let (n_mod, n_rob) = (p.modules.len(), p.robots.len());
    let lp = p.loadport.index();
    let classes: Vec<String> = t
        .classes
        .iter()
        .map(|c| format!("{{{}}}", c.iter().map(|m| p.modules[m.index()].name.as_str()).collect::<Vec<_>>().join(", ")))
        .collect();
    if !classes.is_empty() {
        let _ = writeln!(
            o,
            "; symmetric modules, sorted by content in each state (an action on one stands for the same action on \
             any of its class holding the same): {}",
            classes.join(", ")
        );
    }
    for i in 0..t.len() {
        let key = t.key(i);
        let mut parts: Vec<String> = Vec::new();
        for m in (0..n_mod).filter(|&m| m != lp && !p.modules[m].steps.is_empty()) {
            parts.push(format!("{}={}", p.modules[m].name, step(key[m])));
        }
        for (r, rb) in p.robots.iter().enumerate() {
            for arm in 0..rb.arms as usize {
                parts.push(format!("{}.{}={}", rb.name, arm + 1, step(key[n_mod + 2 * r + arm])));
            }
            if p.options.pair_actions {
                let last = ["-", "pick", "place"].get(key[n_mod + 2 * n_rob + r] as usize).unwrap_or(&"?");
                parts.push(format!("{}.last={last}", rb.name));
            }
        }
        let forbids: Vec<String> = t.forbidden_in(i).iter().map(|&a| action_text(p, a as usize)).collect();
        let _ = writeln!(o, "{}  forbids: {}", parts.join(" "), forbids.join("; "));
    }
    o
}

fn step(x: u8) -> String {
    if x == 0 {
        "-".to_string()
    } else {
        x.to_string()
    }
}
