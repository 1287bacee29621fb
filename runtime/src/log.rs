//! Event logs (`--log run.jsonl`, docs/logs.md): a header naming the program,
//! one JSON line per event, and a footer with the totals. Enough to draw a
//! Gantt chart, and to replay the run: every sub-step without an `issue`
//! event was a no-op.
//!
//! The lines are the typed records of [`schema`]; [`EventLog`] writes them
//! and [`parse`] reads them back.

use crate::env::{Env, Event as EnvEvent};
use ctool_program::{ModuleId, RobotId};
use serde::Serialize;
use std::borrow::Cow;
use std::fmt::Write as _;
use std::io::Write;

mod read;
pub mod schema;

pub use read::{parse, Event, EventKind, Log, LogError, LogErrorKind};
pub use schema::{Cmd, EventLine, EventRecord, Footer, FooterLine, Header, ModuleEntry, RobotEntry};

/// Format name in the header.
pub const FORMAT: &str = "ctool-log/1";

/// Writes an event log while an episode runs.
pub struct EventLog<W: Write> {
    out: W,
    buf: String,
}

/// A record as the JSON value of its line. Going through a value keeps the
/// byte layout logs always had: its map orders the keys by name.
fn line(record: &impl Serialize) -> std::io::Result<serde_json::Value> {
    serde_json::to_value(record).map_err(std::io::Error::other)
}

impl<W: Write> EventLog<W> {
    /// Writes the header: program, tool layout, run settings.
    pub fn new(mut out: W, env: &Env, policy: &str, seed: u64) -> std::io::Result<Self> {
        let p = env.program();
        let c = env.config();
        let header = Header {
            format: FORMAT.into(),
            program_hash: Some(p.hash.clone()),
            tool: p.tool.clone(),
            policy: policy.into(),
            seed,
            dt: c.dt,
            horizon: c.horizon,
            rng: Some(c.rng),
            variation: c.variation,
            handling: Some(p.handling),
            modules: p
                .modules
                .iter()
                .map(|m| ModuleEntry {
                    name: m.name.clone(),
                    kind: m.kind.keyword().into(),
                    steps: m.steps.clone(),
                    process_time: m.process_time,
                })
                .collect(),
            robots: p.robots.iter().map(|r| RobotEntry { name: r.name.clone(), arms: r.arms }).collect(),
            recipe: p.recipe.iter().map(|s| s.iter().map(|m| m.0).collect()).collect(),
            actions: p.actions.len() as u32,
            types: p.types.clone(),
            mix: p.mix.clone(),
        };
        writeln!(out, "{}", line(&header)?)?;
        Ok(EventLog { out, buf: String::new() })
    }

    /// Logs the events of the sub-step just taken; `t_before` is the time
    /// before it (when its action was issued).
    pub fn record(&mut self, env: &Env, t_before: f64) -> std::io::Result<()> {
        let p = env.program();
        let i = env.state().substeps - 1;
        let t_after = env.time();
        let robot = |r: RobotId| Cow::Borrowed(p.robot(r).name.as_str());
        let module = |m: ModuleId| Cow::Borrowed(p.module(m).name.as_str());
        self.buf.clear();
        for e in env.events() {
            let (t, event) = match *e {
                EnvEvent::Issued { robot: r, action, duration } => {
                    let a = p.action(action);
                    // The env issues no no-ops (they are not logged).
                    let Some(command) = Cmd::of(a.command) else { continue };
                    let target = a.target.map(module);
                    (
                        t_before,
                        EventRecord::Issue { robot: robot(r), action: action.0, command, arm: a.arm, target, duration },
                    )
                }
                EnvEvent::Completed { robot: r, command, arm, target, wafer } => {
                    let Some(command) = Cmd::of(command) else { continue };
                    let wafer = if command == Cmd::Move { None } else { Some(wafer) };
                    (t_after, EventRecord::Complete { robot: robot(r), command, arm, target: module(target), wafer })
                }
                EnvEvent::ProcessStart { module: m, wafer, duration } => {
                    let wafer = if wafer == 0 { None } else { Some(wafer) };
                    (t_after, EventRecord::Process { module: module(m), wafer, duration })
                }
                EnvEvent::WaferDone { wafer } => (t_after, EventRecord::Done { wafer }),
                EnvEvent::Residency { module: m, wafer, waited, scrapped } => {
                    (t_after, EventRecord::Residency { module: module(m), wafer, waited, scrapped })
                }
                EnvEvent::ScrappedOut { wafer } => (t_after, EventRecord::Scrap { wafer }),
                EnvEvent::Clean { module: m, duration } => {
                    (t_after, EventRecord::Clean { module: module(m), duration })
                }
            };
            let _ = writeln!(self.buf, "{}", line(&EventLine { t, i, event })?);
        }
        self.out.write_all(self.buf.as_bytes())
    }

    /// Writes the footer and flushes.
    pub fn finish(mut self, totals: Footer) -> std::io::Result<W> {
        writeln!(self.out, "{}", line(&FooterLine { footer: true, totals })?)?;
        self.out.flush()?;
        Ok(self.out)
    }
}
