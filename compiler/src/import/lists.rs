//! Reading the five lists of the reference JSON: `unit_list`,
//! `transport_robot_list`, `waypoint_list`, `action_list` and `deadlock`.

use super::json::Value;
use super::reader::{is_name, Reader};
use super::spec::{Cmd, Deadlock, Entry, Num, Robot, RobotActions, Step, Str, Unit, UnitType};
use crate::codes;
use ctool_grammar::ast::Span;
use ctool_grammar::diag::{did_you_mean, Diagnostic};

/// The types of a `unit_list` entry.
const UNIT_TYPES: &[&str] = &["unit", "airlock", "loadport"];
/// The commands of an `action_list` entry.
const COMMANDS: &[&str] = &["no_op", "pick", "place", "move"];
/// The keys of a `deadlock` entry.
const DEADLOCK_KEYS: &[&str] = &["transport", "unit", "waypoint"];

impl Reader {
    pub(super) fn units(&mut self, v: &Value) -> Vec<Unit> {
        let mut out = Vec::new();
        let Some(members) = self.members(v, "`unit_list`", "`{\"PM1\": [\"unit\", [1500, 600, 0], 45]}`") else {
            return out;
        };
        const SHAPE: &str = "a unit_list entry is [type, [x, y, z], process_time]";
        const EXAMPLE: &str = "`\"PM1\": [\"unit\", [1500, 600, 0], 45]`";
        for m in members {
            let name_ok = is_name(&m.key, false);
            if !name_ok {
                self.bad_name(&m.key, m.key_span, "`unit_list`", false);
            }
            let what = format!("unit `{}`", m.key);
            let Some(fields) = self.array(&m.value, &what, EXAMPLE) else {
                continue;
            };
            if fields.len() != 3 {
                self.arity(&m.value, &what, fields.len(), SHAPE, EXAMPLE);
                continue;
            }
            let kind = match self.string(&fields[0], &format!("the type of {what}"), "`\"unit\"`") {
                Some("unit") => Some(UnitType::Unit),
                Some("airlock") => Some(UnitType::Airlock),
                Some("loadport") => Some(UnitType::LoadPort),
                Some(t) => {
                    let help = if t == "buffer" {
                        "the reference has no `buffer` type (it is commented out there): write a buffer as `[\"unit\", [x, y, z], 0]`".to_string()
                    } else {
                        match did_you_mean(t, UNIT_TYPES.iter().copied()) {
                            Some(s) => format!("did you mean `{s}`? (the types are `unit`, `airlock` and `loadport`)"),
                            None => "the types are `unit` (a process module or buffer), `airlock` and `loadport`"
                                .to_string(),
                        }
                    };
                    self.push(
                        Diagnostic::error(
                            codes::import::UNKNOWN_UNIT_TYPE,
                            format!("unknown unit type `{t}` for {what}"),
                        )
                        .with_primary(fields[0].span, "unknown type")
                        .with_help(help),
                    );
                    None
                }
                None => None,
            };
            let pos = self.position(&fields[1], &m.key);
            let time = self.number(&fields[2], &format!("the process time of {what}"), "`45` (seconds)");
            let (Some(kind), Some(pos), Some(time)) = (kind, pos, time) else {
                continue;
            };
            if kind == UnitType::LoadPort && time.v != 0.0 {
                self.push(
                    Diagnostic::warning(
                        codes::import::LOADPORT_PROCESS,
                        format!("the process time of load port `{}` is ignored", m.key),
                    )
                    .with_primary(time.span, "not 0")
                    .with_help(
                        "a load port hands wafers out and takes them back at once; ctool gives it no process time",
                    ),
                );
            }
            if !name_ok {
                continue;
            }
            out.push(Unit {
                name: m.key.clone(),
                key_span: m.key_span,
                span: m.value.span,
                kind,
                pos,
                pos_span: fields[1].span,
                time,
            });
        }
        out
    }

    pub(super) fn robots(&mut self, v: &Value) -> Vec<Robot> {
        let mut out = Vec::new();
        let Some(members) = self.members(v, "`transport_robot_list`", "`{\"VTM\": [2, 1000, [2000, 1000, 0]]}`") else {
            return out;
        };
        const SHAPE: &str = "a transport_robot_list entry is [arm_count, speed_mm/s, [x, y, z]]";
        const EXAMPLE: &str = "`\"VTM\": [2, 1000, [2000, 1000, 0]]`";
        for m in members {
            let name_ok = is_name(&m.key, false);
            if !name_ok {
                self.bad_name(&m.key, m.key_span, "`transport_robot_list`", false);
            }
            let what = format!("robot `{}`", m.key);
            let Some(fields) = self.array(&m.value, &what, EXAMPLE) else {
                continue;
            };
            if fields.len() != 3 {
                self.arity(&m.value, &what, fields.len(), SHAPE, EXAMPLE);
                continue;
            }
            let arms = self.number(&fields[0], &format!("the arm count of {what}"), "`2`");
            let speed = self.number(&fields[1], &format!("the speed of {what}"), "`1000` (mm/s)");
            let pos = self.position(&fields[2], &m.key);
            let (Some(arms), Some(speed), Some(pos)) = (arms, speed, pos) else {
                continue;
            };
            if !name_ok {
                continue;
            }
            out.push(Robot {
                name: m.key.clone(),
                key_span: m.key_span,
                span: m.value.span,
                arms,
                speed,
                pos,
                pos_span: fields[2].span,
            });
        }
        out
    }

    pub(super) fn steps(&mut self, v: &Value) -> Vec<Step> {
        let mut out: Vec<Step> = Vec::new();
        let Some(members) = self.members(
            v,
            "`waypoint_list`",
            "`{\"1\": [\"LoadPort\"], \"2\": [\"Chamber*\"], \"3\": [\"LoadPort\"]}`",
        ) else {
            return out;
        };
        let mut ok = true;
        for m in members {
            let Ok(k) = m.key.trim().parse::<u64>() else {
                self.push(
                    Diagnostic::error(
                        codes::import::BAD_STEP,
                        format!("waypoint key `{}` is not a step number", m.key),
                    )
                    .with_primary(m.key_span, "expected a step number")
                    .with_help(
                        "the keys of waypoint_list are the recipe step numbers \"1\", \"2\", ..., in flow order",
                    ),
                );
                ok = false;
                continue;
            };
            if let Some(first) = out.iter().find(|s| s.k == k) {
                let first = first.key_span;
                self.push(
                    Diagnostic::error(
                        codes::import::DUPLICATE_KEY,
                        format!("step {k} appears twice in `waypoint_list`"),
                    )
                    .with_primary(m.key_span, "given again here")
                    .with_label(first, "first given here")
                    .with_help("every step number appears once"),
                );
                ok = false;
                continue;
            }
            let what = format!("waypoint {}", m.key);
            let Some(items) = self.name_list(&m.value, &what, "`[\"Chamber1.*\"]`", true) else {
                ok = false;
                continue;
            };
            if items.is_empty() {
                self.push(
                    Diagnostic::error(codes::import::EMPTY_STEP, format!("step {k} lists no unit"))
                        .with_primary(m.value.span, "empty")
                        .with_help("list the units (names or patterns) a wafer visits at this step"),
                );
                ok = false;
                continue;
            }
            out.push(Step { k, key_span: m.key_span, items, span: m.value.span });
        }
        if !ok {
            return out;
        }
        if out.is_empty() {
            self.push(
                Diagnostic::error(codes::import::EMPTY_STEP, "`waypoint_list` lists no step")
                    .with_primary(v.span, "no steps")
                    .with_help("list the recipe steps as \"1\": [...], \"2\": [...], ..."),
            );
            return out;
        }
        out.sort_by_key(|s| s.k);
        for (i, s) in out.iter().enumerate() {
            let want = i as u64 + 1;
            if s.k != want {
                let (msg, label) = if i == 0 {
                    (format!("`waypoint_list` has no step 1 (it starts at {})", s.k), "the first step".to_string())
                } else {
                    (format!("`waypoint_list` has no step {want}"), format!("the step after {i}"))
                };
                self.push(
                    Diagnostic::error(codes::import::STEP_GAP, msg)
                        .with_primary(s.key_span, label)
                        .with_help("number the steps 1, 2, ..., K without gaps (the recipe is 1 -> 2 -> ... -> K)"),
                );
                break;
            }
        }
        out
    }

    pub(super) fn actions(&mut self, v: &Value, robots: &[Robot]) -> Vec<RobotActions> {
        let mut out = Vec::new();
        let Some(members) =
            self.members(v, "`action_list`", "`{\"VTM\": [[\"no_op\", 0, [\"\"]], [\"pick\", 1, [\"Chamber*\"]]]}`")
        else {
            return out;
        };
        const SHAPE: &str = "an action entry is [command, arm_index, [targets]]";
        const EXAMPLE: &str = "`[\"pick\", 1, [\"Chamber*\"]]`";
        // (index in transport_robot_list, key span, name) of the previous robot.
        let mut last: Option<(usize, Span, String)> = None;
        for m in members {
            let ri = robots.iter().position(|r| r.name == m.key);
            match ri {
                None => {
                    let help = match did_you_mean(&m.key, robots.iter().map(|r| r.name.as_str())) {
                        Some(s) => {
                            format!("did you mean `{s}`? (action_list is keyed by the robots of transport_robot_list)")
                        }
                        None => "action_list is keyed by the robots of transport_robot_list; declare the robot there"
                            .to_string(),
                    };
                    self.push(
                        Diagnostic::error(
                            codes::import::UNKNOWN_ROBOT,
                            format!(
                                "`action_list` names robot `{}`, which transport_robot_list does not declare",
                                m.key
                            ),
                        )
                        .with_primary(m.key_span, "unknown robot")
                        .with_help(help),
                    );
                }
                Some(ri) => {
                    if let Some((li, _, lname)) = &last {
                        if ri < *li {
                            let lname = lname.clone();
                            self.push(
                                Diagnostic::error(
                                    codes::import::ROBOT_ORDER,
                                    format!(
                                        "`action_list` lists robot `{}` after `{lname}`, but transport_robot_list declares it before",
                                        m.key
                                    ),
                                )
                                .with_primary(m.key_span, format!("out of order: comes after `{lname}` here"))
                                .with_label(robots[ri].key_span, format!("`{}` is declared before `{lname}` here", m.key))
                                .with_help("list the robots of action_list in the order of transport_robot_list: ctool's action order follows the robots' declaration (= decision) order, so it cannot keep a different one"),
                            );
                        }
                    }
                    if last.as_ref().is_none_or(|l| ri > l.0) {
                        last = Some((ri, m.key_span, m.key.clone()));
                    }
                }
            }
            let what = format!("the actions of `{}`", m.key);
            let Some(list) = self.array(&m.value, &what, &format!("`[{}]`", &EXAMPLE[1..EXAMPLE.len() - 1])) else {
                continue;
            };
            let mut entries = Vec::new();
            for e in list {
                let what = format!("an action of `{}`", m.key);
                let Some(fields) = self.array(e, &what, EXAMPLE) else {
                    continue;
                };
                if fields.len() != 3 {
                    self.arity(e, &what, fields.len(), SHAPE, EXAMPLE);
                    continue;
                }
                let cmd = match self.string(&fields[0], "a command", "`\"pick\"`") {
                    Some("no_op") => Some(Cmd::NoOp),
                    Some("pick") => Some(Cmd::Pick),
                    Some("place") => Some(Cmd::Place),
                    Some("move") => Some(Cmd::Move),
                    Some(c) => {
                        let help = match did_you_mean(c, COMMANDS.iter().copied()) {
                            Some(s) => {
                                format!("did you mean `{s}`? (the commands are `no_op`, `pick`, `place` and `move`)")
                            }
                            None => "the commands are `no_op`, `pick`, `place` and `move`".to_string(),
                        };
                        self.push(
                            Diagnostic::error(
                                codes::import::UNKNOWN_COMMAND,
                                format!("unknown command `{c}` in {what}"),
                            )
                            .with_primary(fields[0].span, "unknown command")
                            .with_help(help),
                        );
                        None
                    }
                    None => None,
                };
                let arm = self.number(&fields[1], "an arm index", "`1`");
                let targets = if cmd == Some(Cmd::NoOp) {
                    // The no-op's target list (`[""]`) is not a list of names.
                    self.array(&fields[2], "the targets of a no_op", "`[\"\"]`");
                    Some(Vec::new())
                } else {
                    self.name_list(&fields[2], "a target list", "`[\"Chamber*\"]`", true)
                };
                let (Some(cmd), Some(arm), Some(targets)) = (cmd, arm, targets) else {
                    continue;
                };
                if cmd == Cmd::Move && arm.v != 0.0 {
                    self.push(
                        Diagnostic::warning(
                            codes::import::MOVE_ARM,
                            format!("the arm index of a move of `{}` is dropped", m.key),
                        )
                        .with_primary(arm.span, "not 0")
                        .with_help("a ctool `move` carries no arm (its actions have arm 0, like the reference's shipped moves)"),
                    );
                }
                if cmd != Cmd::NoOp && targets.is_empty() {
                    self.push(
                        Diagnostic::warning(
                            codes::import::NO_TARGETS,
                            format!("an action entry of `{}` has no target and is skipped", m.key),
                        )
                        .with_primary(fields[2].span, "empty")
                        .with_help("an entry creates one action per target, so this one creates none"),
                    );
                    continue;
                }
                entries.push(Entry { cmd, arm, targets, span: e.span });
            }
            let noops: Vec<&Entry> = entries.iter().filter(|e| e.cmd == Cmd::NoOp).collect();
            if noops.len() > 1 {
                self.push(
                    Diagnostic::error(
                        codes::import::DUPLICATE_NOOP,
                        format!("robot `{}` has more than one `no_op`", m.key),
                    )
                    .with_primary(noops[1].span, "second `no_op`")
                    .with_label(noops[0].span, "first `no_op`")
                    .with_help("ctool gives every robot exactly one no-op action; remove the others"),
                );
            }
            if ri.is_some() {
                out.push(RobotActions { name: m.key.clone(), key_span: m.key_span, span: m.value.span, entries });
            }
        }
        // A robot without a no_op gets one from ctool.
        for r in robots {
            let acts = out.iter().find(|a| a.name == r.name);
            if acts.is_some_and(|a| a.entries.iter().any(|e| e.cmd == Cmd::NoOp)) {
                continue;
            }
            let (span, what) = match acts {
                Some(a) => (a.key_span, "has no `no_op` entry"),
                None => (r.key_span, "has no entry in `action_list`"),
            };
            self.push(
                Diagnostic::warning(
                    codes::import::IMPLICIT_NOOP,
                    format!("robot `{}` {what}; ctool gives it a no-op action", r.name),
                )
                .with_primary(span, "no `no_op`")
                .with_help(format!(
                    "ctool gives every robot one no-op, first in its actions: the action indices of `{}` and of the robots after it are one higher than in the reference",
                    r.name
                )),
            );
        }
        out
    }

    pub(super) fn deadlocks(&mut self, v: &Value) -> Vec<Deadlock> {
        let mut out = Vec::new();
        let example = "`[{\"transport\": [\"VTM.1\", \"VTM.2\"], \"unit\": [\"Chamber1.*\"], \"waypoint\": [2]}]`";
        let Some(list) = self.array(v, "`deadlock`", example) else {
            return out;
        };
        for e in list {
            let Some(members) = self.members(e, "a deadlock entry", &example[2..example.len() - 2]) else {
                continue;
            };
            let mut ok = true;
            let mut holding: Option<(Vec<Str>, Span)> = None;
            let mut full: Option<(Vec<Str>, Span)> = None;
            let mut steps: Option<(Vec<Num>, Span)> = None;
            for m in members {
                match m.key.as_str() {
                    "transport" => match self.name_list(&m.value, "`transport`", "`[\"VTM.1\", \"VTM.2\"]`", false) {
                        Some(v) => holding = Some((v, m.value.span)),
                        None => ok = false,
                    },
                    "unit" => match self.name_list(&m.value, "`unit`", "`[\"Chamber1.*\"]`", true) {
                        Some(v) => full = Some((v, m.value.span)),
                        None => ok = false,
                    },
                    "waypoint" => {
                        let Some(items) = self.array(&m.value, "`waypoint`", "`[2]`") else {
                            ok = false;
                            continue;
                        };
                        let mut v = Vec::new();
                        for it in items {
                            match self.number(it, "a waypoint of a deadlock entry", "`2`") {
                                Some(n) => v.push(n),
                                None => ok = false,
                            }
                        }
                        steps = Some((v, m.value.span));
                    }
                    _ => {
                        self.unknown_key(m, "a deadlock entry", DEADLOCK_KEYS);
                        ok = false;
                    }
                }
            }
            if !ok {
                continue;
            }
            let mut missing = false;
            for (present, key, ex) in [
                (holding.is_some(), "transport", "\"transport\": [\"VTM.1\", \"VTM.2\"]"),
                (steps.is_some(), "waypoint", "\"waypoint\": [2]"),
            ] {
                if !present {
                    self.push(
                        Diagnostic::error(codes::import::MISSING_KEY, format!("a deadlock entry has no `{key}`"))
                            .with_primary(e.span, format!("no `{key}`"))
                            .with_help(format!("add e.g. `{ex}`")),
                    );
                    missing = true;
                }
            }
            if missing {
                continue;
            }
            let (holding, holding_span) = holding.unwrap_or_default();
            let (steps, steps_span) = steps.unwrap_or_default();
            let (full, full_span) = full.unwrap_or_default();
            if holding.is_empty() || steps.is_empty() {
                let (what, span) = if holding.is_empty() {
                    ("no robot arm: it applies to no robot", holding_span)
                } else {
                    ("no waypoint: it matches no pick", steps_span)
                };
                self.push(
                    Diagnostic::warning(
                        codes::import::INERT_DEADLOCK,
                        format!("a deadlock entry lists {what}, and is skipped"),
                    )
                    .with_primary(span, "empty")
                    .with_help("the reference never applies such an entry, so leaving it out changes nothing"),
                );
                continue;
            }
            out.push(Deadlock { holding, holding_span, full, full_span, steps, steps_span, span: e.span });
        }
        out
    }
}
