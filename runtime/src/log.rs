//! Event logs (`--log run.jsonl`, docs/logs.md): a header naming the program,
//! one JSON line per event, and a footer with the totals. Enough to draw a
//! Gantt chart, and to replay the run: every sub-step without an `issue`
//! event was a no-op.

use crate::env::{Env, Event};
use crate::eval::EpisodeStats;
use ctool_program::model::Command;
use serde_json::{json, Value};
use std::io::Write;

/// Format name in the header.
pub const FORMAT: &str = "ctool-log/1";

/// Writes an event log while an episode runs.
pub struct EventLog<W: Write> {
    out: W,
    buf: String,
}

fn num(x: f64) -> Value {
    json!(x)
}

impl<W: Write> EventLog<W> {
    /// Writes the header: program, tool layout, run settings.
    pub fn new(mut out: W, env: &Env, policy: &str, seed: u64) -> std::io::Result<Self> {
        let p = env.program();
        let c = env.config();
        let header = json!({
            "format": FORMAT,
            "program_hash": p.hash,
            "tool": p.tool,
            "policy": policy,
            "seed": seed,
            "dt": c.dt,
            "horizon": c.horizon,
            "rng": c.rng,
            "variation": c.variation,
            "handling": p.handling,
            "modules": p.modules.iter().map(|m| json!({
                "name": m.name, "kind": m.kind.keyword(), "steps": m.steps, "process_time": m.process_time
            })).collect::<Vec<_>>(),
            "robots": p.robots.iter().map(|r| json!({"name": r.name, "arms": r.arms})).collect::<Vec<_>>(),
            "recipe": p.recipe,
            "actions": p.actions.len(),
        });
        writeln!(out, "{header}")?;
        Ok(EventLog { out, buf: String::new() })
    }

    /// Logs the events of the sub-step just taken; `t_before` is the time
    /// before it (when its action was issued).
    pub fn record(&mut self, env: &Env, t_before: f64) -> std::io::Result<()> {
        let p = env.program();
        let i = env.state().substeps - 1;
        let t_after = env.time();
        self.buf.clear();
        for e in env.events() {
            let v = match *e {
                Event::Issued { robot, action, duration } => {
                    let a = &p.actions[action.index()];
                    json!({
                        "t": num(t_before), "i": i, "ev": "issue", "robot": p.robots[robot.index()].name,
                        "action": action, "command": a.command.reference_name(), "arm": a.arm,
                        "target": a.target.map(|m| p.modules[m.index()].name.clone()), "duration": num(duration)
                    })
                }
                Event::Completed { robot, command, arm, target, wafer } => json!({
                    "t": num(t_after), "i": i, "ev": "complete", "robot": p.robots[robot.index()].name,
                    "command": command.reference_name(), "arm": arm, "target": p.modules[target.index()].name,
                    "wafer": if command == Command::Move { Value::Null } else { json!(wafer) }
                }),
                Event::ProcessStart { module, wafer, duration } => json!({
                    "t": num(t_after), "i": i, "ev": "process", "module": p.modules[module.index()].name,
                    "wafer": if wafer == 0 { Value::Null } else { json!(wafer) }, "duration": num(duration)
                }),
                Event::WaferDone { wafer } => json!({"t": num(t_after), "i": i, "ev": "done", "wafer": wafer}),
            };
            self.buf.push_str(&v.to_string());
            self.buf.push('\n');
        }
        self.out.write_all(self.buf.as_bytes())
    }

    /// Writes the footer and flushes.
    pub fn finish(mut self, stats: &EpisodeStats) -> std::io::Result<W> {
        let f = json!({
            "footer": true, "wafers": stats.wafers, "time": stats.time, "substeps": stats.substeps,
            "moving_dist": stats.moving_dist, "reward_sum": stats.reward_sum
        });
        writeln!(self.out, "{f}")?;
        self.out.flush()?;
        Ok(self.out)
    }
}
