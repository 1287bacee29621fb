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
    for a in 0..p.actions.len() {
        let act = &p.actions[a];
        let _ = writeln!(o, "\naction {a}: {}  ; {}:{}", action_text(p, a), act.line, act.column);
        bytecode::disassemble_action(&p.masks, a, &names, &mut o);
    }
    o
}
