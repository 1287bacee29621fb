//! Lowering: a resolved, checked tool becomes a [`Program`]: the action
//! table, the observation layout, the progress constants and the mask
//! bytecode (the rules of semantics §4.2 and §5 for every action, with the
//! constant parts folded away).

use crate::bytecode::{DeadlockGuard, Instr, MaskCode, Op, Reason, SrcRef};
use crate::model::{Command, ModuleKind, Tool};
use crate::program::*;
use crate::transfer::source_steps;
use ctool_grammar::ast::{LineIndex, Span};
use ctool_program::{ActionId, ModuleId, RobotId};
use std::collections::BTreeMap;

pub use ctool_program::py_round;

/// Source lines and columns through one line index (a scan per action is
/// quadratic on large tools).
struct Lines<'a> {
    src: &'a str,
    index: LineIndex,
}

impl<'a> Lines<'a> {
    fn new(src: &'a str) -> Self {
        Lines { src, index: LineIndex::new(src) }
    }

    fn line_col(&self, offset: usize) -> (u32, u32) {
        let (l, c) = self.index.line_col(self.src, offset);
        (u32::try_from(l).unwrap_or(u32::MAX), u32::try_from(c).unwrap_or(u32::MAX))
    }
}

fn bits(steps: &[u32]) -> u64 {
    steps.iter().filter(|&&k| k < 64).fold(0, |b, &k| b | 1 << k)
}

/// Lowers a tool; `src` is its source text (for source locations).
pub fn lower(tool: &Tool, src: &str) -> Program {
    let lines = Lines::new(src);
    let lp = tool.loadport();
    let modules: Vec<ProgModule> = tool
        .modules
        .iter()
        .map(|m| ProgModule {
            name: m.name.clone(),
            kind: m.kind,
            position: m.position,
            process_time: m.process_time,
            steps: m.steps.clone(),
            step_bits: bits(&m.steps),
            residency: m.residency,
            clean: m.clean,
        })
        .collect();
    let robots: Vec<ProgRobot> = tool
        .robots
        .iter()
        .map(|r| ProgRobot {
            name: r.name.clone(),
            arms: r.arms,
            speed: r.speed,
            position: r.position,
            first_action: ActionId::from_index(r.actions.start),
            action_count: r.actions.len() as u32,
        })
        .collect();
    let actions: Vec<ProgAction> = tool
        .actions
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (line, column) = lines.line_col(a.span.start);
            ProgAction {
                id: ActionId::from_index(i),
                robot: RobotId::from_index(a.robot),
                command: a.command,
                arm: a.arm,
                target: a.target.map(ModuleId::from_index),
                line,
                column,
            }
        })
        .collect();
    let deadlocks = tool
        .deadlocks
        .iter()
        .map(|d| ProgDeadlock {
            label: d.label.clone(),
            holding: d.holding.iter().map(|h| (RobotId::from_index(h.robot), h.arm)).collect(),
            full: d.full.iter().map(|f| ModuleId::from_index(f.module)).collect(),
            steps: d.steps.clone(),
            robots: d.robots.iter().map(|&r| RobotId::from_index(r)).collect(),
            line: lines.line_col(d.span.start).0,
            empty: d.empty.iter().map(|e| ModuleId::from_index(e.module)).collect(),
            carrying: d.carrying.clone(),
        })
        .collect();

    let mut p = Program {
        // Version 1 unless a later pass adds a supervisor table.
        format_version: 1,
        hash: String::new(),
        tool: tool.name.clone(),
        handling: tool.handling,
        variation: tool.variation,
        start: tool.start,
        wafers: tool.wafers,
        modules,
        loadport: ModuleId::from_index(lp),
        robots,
        recipe: tool.recipe.iter().map(|s| s.modules.iter().map(|&m| ModuleId::from_index(m)).collect()).collect(),
        types: tool
            .types
            .iter()
            .map(|t| ctool_program::ProgType { name: t.name.clone(), first: t.first, last: t.last })
            .collect(),
        mix: tool.mix.iter().map(|&t| t as u32).collect(),
        actions,
        observation: observation(tool),
        progress: progress(tool),
        reward: tool.reward,
        run: tool.run,
        options: tool.options,
        deadlocks,
        masks: masks(tool, &lines),
        bound: None,
    };
    p.format_version = p.required_version();
    p.hash = p.content_hash();
    p
}

fn observation(tool: &Tool) -> ObsLayout {
    let n_units = tool.modules.len() as u32;
    let n_robots = tool.robots.len() as u32;
    let unit_rows = match tool.padding.units {
        Some(u) if u > 0 => u.max(n_units),
        _ => n_units,
    };
    let robot_rows = match tool.padding.robots {
        Some(r) if r > 0 => r.max(n_robots),
        _ => n_robots,
    };
    // The reference normalises by the longest process time of its `unit`
    // modules (airlocks and the load port excluded) and by the largest module
    // coordinate; a tool where those are 0 would divide by zero there, so
    // ctool falls back to a scale of 1.
    let max_p = tool
        .modules
        .iter()
        .filter(|m| matches!(m.kind, ModuleKind::Process | ModuleKind::Buffer))
        .map(|m| m.process_time)
        .fold(0.0, f64::max);
    let max_c = tool.modules.iter().flat_map(|m| m.position).fold(0.0, f64::max);
    let robot_offset = unit_rows * 8;
    let time_offset = robot_offset + robot_rows * 20;
    // Residency limits add one value per module row after the time value.
    let residency_offset = tool.modules.iter().any(|m| m.residency.is_some()).then_some(time_offset + 1);
    let after_residency = time_offset + 1 + if residency_offset.is_some() { unit_rows } else { 0 };
    // Cleaning adds one value per module row.
    let clean_offset = tool.modules.iter().any(|m| m.clean.is_some()).then_some(after_residency);
    let after_clean = after_residency + if clean_offset.is_some() { unit_rows } else { 0 };
    // Wafer types add one value per module row and two per robot row.
    let type_offset = (!tool.types.is_empty()).then_some(after_clean);
    ObsLayout {
        unit_width: 8,
        robot_width: 20,
        unit_rows,
        robot_rows,
        robot_offset,
        time_offset,
        len: after_clean + if type_offset.is_some() { unit_rows + 2 * robot_rows } else { 0 },
        time_scale: if max_p > 0.0 { py_round(1.0 / max_p, 4) } else { 1.0 },
        waypoint_scale: py_round(1.0 / tool.recipe.len() as f64, 4),
        position_scale: if max_c > 0.0 { py_round(1.0 / max_c, 4) } else { 1.0 },
        wafer_id_scale: py_round(1.0 / 1000.0, 5),
        time_value_scale: 0.1,
        residency_offset,
        clean_offset,
        type_offset,
    }
}

fn progress(tool: &Tool) -> Progress {
    let k_max = tool.recipe.len();
    let lp = tool.loadport();
    let mut p = Vec::with_capacity(k_max);
    let mut d = vec![0.0];
    for (k, step) in tool.recipe.iter().enumerate() {
        let last = *step.modules.last().expect("steps are not empty");
        p.push(if step.modules.contains(&lp) { 0.0 } else { tool.modules[last].process_time });
        if k == 0 {
            continue;
        }
        let a = tool.recipe[k - 1].modules[0];
        let b = step.modules[0];
        // The first robot (in action order) with a pick on `a` and a place
        // on `b`; the reference falls back to 1 mm/s when there is none.
        let speed = tool
            .robots
            .iter()
            .find(|r| {
                let acts = &tool.actions[r.actions.clone()];
                acts.iter().any(|x| x.command == Command::Pick && x.target == Some(a))
                    && acts.iter().any(|x| x.command == Command::Place && x.target == Some(b))
            })
            .map_or(1.0, |r| r.speed);
        d.push(py_round(ctool_program::distance(tool.modules[a].position, tool.modules[b].position) / speed, 5));
    }
    let mut ap = vec![0.0];
    for &x in &p {
        ap.push(ap.last().unwrap() + x);
    }
    let mut am = vec![0.0];
    for &x in &d[1..] {
        am.push(am.last().unwrap() + x);
    }
    let done_value = ap[k_max] + am[k_max - 1];
    Progress { p, d, ap, am, done_value }
}

struct Sources<'a> {
    lines: &'a Lines<'a>,
    list: Vec<SrcRef>,
    index: BTreeMap<(usize, usize, String), u32>,
}

impl Sources<'_> {
    fn get(&mut self, span: Span, what: String) -> u32 {
        let key = (span.start, span.end, what.clone());
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let (line, column) = self.lines.line_col(span.start);
        let i = self.list.len() as u32;
        self.list.push(SrcRef { span: (span.start, span.end), line, column, what });
        self.index.insert(key, i);
        i
    }
}

fn masks(tool: &Tool, lines: &Lines) -> MaskCode {
    let lp = tool.loadport();
    let mut s = Sources { lines, list: Vec::new(), index: BTreeMap::new() };
    let mut code = MaskCode::default();
    // Who can have a pick or place in flight at a module: only those robots
    // can reserve it.
    let mut touchers: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for a in &tool.actions {
        if let (Command::Pick | Command::Place, Some(t)) = (a.command, a.target) {
            let e = touchers.entry(t).or_default();
            if !e.contains(&a.robot) {
                e.push(a.robot);
            }
        }
    }
    // The steps a wafer on (robot, arm) can be at: those of the modules that
    // arm picks from.
    let mut arm_steps: BTreeMap<(usize, u32), Vec<u32>> = BTreeMap::new();
    for a in &tool.actions {
        if let (Command::Pick, Some(t)) = (a.command, a.target) {
            let e = arm_steps.entry((a.robot, a.arm)).or_default();
            for k in source_steps(tool, t) {
                if !e.contains(&k) {
                    e.push(k);
                }
            }
        }
    }
    let recipe_span = tool.recipe.first().map_or(tool.name_span, |f| f.span.join(tool.recipe.last().unwrap().span));
    for a in &tool.actions {
        code.entry.push(code.code.len() as u32);
        let robot = &tool.robots[a.robot];
        let r = RobotId::from_index(a.robot);
        let clause = lines.src[a.clause.start..a.clause.end].split_whitespace().next().unwrap_or("").to_string();
        let clause_src = s.get(a.clause, format!("{clause} clause"));
        let robot_src = s.get(robot.span, format!("robot {}", robot.name));
        let mut push = |op: Op, src: u32| code.code.push(Instr { op, src });
        if a.command == Command::NoOp {
            continue;
        }
        push(Op::RobotIdle { robot: r }, robot_src);
        if tool.options.pair_actions {
            let command = match a.command {
                Command::Move => 0,
                Command::Pick => 1,
                _ => 2,
            };
            push(Op::PairRule { robot: r, command }, robot_src);
        }
        let Some(t) = a.target else { continue };
        if a.command == Command::Move {
            continue;
        }
        let m = ModuleId::from_index(t);
        let target_src = s.get(a.span, format!("{clause} clause"));
        // The load port is never busy.
        if t != lp {
            push(Op::ModuleIdle { module: m }, target_src);
        }
        // The load port is a cassette with no capacity limit: it is never
        // reserved (semantics: never busy, never full).
        if t != lp && touchers.get(&t).is_some_and(|v| v.iter().any(|&o| o != a.robot)) {
            push(Op::Unreserved { module: m }, target_src);
        }
        match a.command {
            Command::Pick => {
                push(Op::ArmEmpty { robot: r, arm: a.arm }, clause_src);
                push(Op::ReadyToPick { module: m }, target_src);
                for (pi, pat) in tool.deadlocks.iter().enumerate() {
                    if !pat.robots.contains(&a.robot) {
                        continue;
                    }
                    let what =
                        pat.label.as_ref().map_or(format!("deadlock #{}", pi + 1), |l| format!("deadlock \"{l}\""));
                    let dsrc = s.get(pat.span, what);
                    // A wafer in `t` is at one of `t`'s steps (the load port
                    // hands out step-1 wafers only).
                    let possible = source_steps(tool, t);
                    let matching: Vec<u32> = possible.iter().copied().filter(|k| pat.steps.contains(k)).collect();
                    if matching.is_empty() {
                        continue; // the step test can never pass
                    }
                    let steps = if matching.len() == possible.len() { None } else { Some(bits(&pat.steps)) };
                    // `t` itself is full whenever the pick passes ready_pick.
                    let mut full: Vec<ModuleId> =
                        pat.full.iter().map(|f| ModuleId::from_index(f.module)).filter(|&f| f != m).collect();
                    full.sort_unstable();
                    full.dedup();
                    let mut holding: Vec<(RobotId, u32)> = pat
                        .holding
                        .iter()
                        .filter(|h| h.arm != a.arm)
                        .map(|h| (RobotId::from_index(h.robot), h.arm))
                        .collect();
                    holding.dedup();
                    // `empty` cannot hold for the module picked from (it is
                    // full), for a module that must also be full, or for the
                    // load port (never empty): then the pattern never matches.
                    let mut empty: Vec<ModuleId> = pat.empty.iter().map(|e| ModuleId::from_index(e.module)).collect();
                    empty.sort_unstable();
                    empty.dedup();
                    if empty
                        .iter()
                        .any(|&e| e == m || e.index() == lp || pat.full.iter().any(|f| f.module == e.index()))
                    {
                        continue;
                    }
                    // `carrying` tests the arms left in `holding`.
                    let carrying = (!pat.carrying.is_empty() && !holding.is_empty()).then(|| bits(&pat.carrying));
                    if full.is_empty() && holding.is_empty() && steps.is_none() && empty.is_empty() {
                        push(Op::Reject { reason: Reason::Deadlock }, dsrc);
                        continue;
                    }
                    let mut full_bits = vec![0u64; tool.modules.len().div_ceil(64)];
                    for &f in &full {
                        full_bits[f.index() / 64] |= 1 << (f.0 % 64);
                    }
                    let g = code.guards.len() as u32;
                    code.guards.push(DeadlockGuard {
                        pattern: pi as u32,
                        full,
                        full_bits,
                        holding,
                        steps,
                        module: m,
                        empty,
                        carrying,
                    });
                    push(Op::NotDeadlock { guard: g }, dsrc);
                }
            }
            Command::Place => {
                push(Op::ArmHolding { robot: r, arm: a.arm }, clause_src);
                push(Op::ReadyToPlace { module: m }, target_src);
                let target_steps = &tool.modules[t].steps;
                let held = arm_steps.get(&(a.robot, a.arm)).cloned().unwrap_or_default();
                if !held.iter().all(|w| target_steps.contains(&(w + 1))) {
                    let rsrc = s.get(recipe_span, "recipe".to_string());
                    push(Op::NextStepIn { robot: r, arm: a.arm, steps: bits(target_steps) }, rsrc);
                }
            }
            _ => {}
        }
    }
    code.entry.push(code.code.len() as u32);
    code.sources = s.list;
    code
}

/// A source text through the front end and the lowering, without the later
/// checks, the bound or a supervisor: what the searches need of a tool with
/// candidate patterns pasted in.
pub struct Front {
    /// The resolved tool.
    pub tool: Tool,
    /// Its program (pattern guards only: no supervisor table).
    pub program: Program,
}

/// Parses, resolves and lowers `src` (`None` when it does not resolve).
pub fn front(src: &str) -> Option<Front> {
    let file = ctool_grammar::parse(src).ok()?;
    let (tool, _) = crate::resolve::resolve(&file).ok()?;
    let program = lower(&tool, src);
    Some(Front { tool, program })
}
