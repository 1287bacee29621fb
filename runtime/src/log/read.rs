//! Reading a `ctool-log/1` log back: the [`schema`](super::schema) records,
//! with robot and module names resolved to their indices in the header.

use super::schema::{Cmd, EventLine, EventRecord, Footer, FooterLine, Header, EVENT_TAGS};
use super::FORMAT;
use serde::Deserialize;
use serde_json::Value;
use std::collections::HashMap;

/// What happened, robots and modules as indices into the header's lists.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind {
    /// A robot started an action of `duration` s (travel + handling).
    Issue {
        /// Robot index.
        robot: u32,
        /// Action ID.
        action: u32,
        /// Command.
        command: Cmd,
        /// Arm (0 for moves).
        arm: u32,
        /// Target module.
        target: u32,
        /// Busy time, s.
        duration: f64,
    },
    /// A robot's action completed: the wafer changed hands.
    Complete {
        /// Robot index.
        robot: u32,
        /// Command.
        command: Cmd,
        /// Arm (0 for moves).
        arm: u32,
        /// Target module.
        target: u32,
        /// Wafer (0 for moves).
        wafer: u32,
    },
    /// A module started processing a wafer (or, wafer 0, pumping back empty).
    Process {
        /// Module index.
        module: u32,
        /// Wafer (0 = none).
        wafer: u32,
        /// Duration, s.
        duration: f64,
    },
    /// A wafer returned to the load port.
    Done {
        /// Wafer.
        wafer: u32,
    },
    /// A finished wafer waited past its module's residency limit.
    Residency {
        /// Module index.
        module: u32,
        /// Wafer.
        wafer: u32,
        /// How long it had waited, s.
        waited: f64,
        /// Scrapped (it will not count).
        scrapped: bool,
    },
    /// A scrapped wafer returned to the load port.
    Scrap {
        /// Wafer.
        wafer: u32,
    },
    /// A module starts its cleaning.
    Clean {
        /// Module index.
        module: u32,
        /// Duration, s.
        duration: f64,
    },
}

/// One event of a read log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// Time, s (issue: when issued; others: after the sub-step).
    pub t: f64,
    /// Sub-step index.
    pub i: u64,
    /// What happened.
    pub kind: EventKind,
}

/// A read log.
#[derive(Clone, Debug)]
pub struct Log {
    /// Header.
    pub header: Header,
    /// Events in order.
    pub events: Vec<Event>,
    /// Footer (absent when the log was cut short).
    pub footer: Option<Footer>,
}

/// What is wrong with a log.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LogErrorKind {
    /// No line at all.
    #[error("the log is empty")]
    Empty,
    /// The first line is not a header.
    #[error("not a ctool-log/1 header: {0}")]
    Header(String),
    /// The header names another format.
    #[error("format `{0}`, expected `{FORMAT}`")]
    Format(String),
    /// A line is not a JSON object.
    #[error("not JSON: {0}")]
    Json(String),
    /// An event earlier than the one before it (logs are written in time order).
    #[error("out of order: t = {t} s (sub-step {i}) after t = {prev_t} s (sub-step {prev_i})")]
    OutOfOrder {
        /// This event's time.
        t: f64,
        /// Its sub-step.
        i: u64,
        /// The previous event's time.
        prev_t: f64,
        /// Its sub-step.
        prev_i: u64,
    },
    /// A time that is not a finite number >= 0.
    #[error("bad time t = {0}")]
    BadTime(f64),
    /// A line is neither the footer nor has an `ev`.
    #[error("an event without `ev`")]
    NoEvent,
    /// An `ev` this format does not have.
    #[error("unknown event `{0}`")]
    UnknownEvent(String),
    /// An event lacks a field it needs.
    #[error("`{ev}` without `{field}`")]
    Missing {
        /// The event's `ev`.
        ev: &'static str,
        /// The field.
        field: &'static str,
    },
    /// An event line does not fit its record.
    #[error("bad `{ev}` event: {message}")]
    Event {
        /// The event's `ev`.
        ev: String,
        /// What does not fit.
        message: String,
    },
    /// The footer does not fit its record.
    #[error("bad footer: {0}")]
    Footer(String),
    /// A module name the header does not list.
    #[error("unknown module `{0}`")]
    UnknownModule(String),
    /// A robot name the header does not list.
    #[error("unknown robot `{0}`")]
    UnknownRobot(String),
}

/// Why a log cannot be read, and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{message}", LinePrefix(*.line))]
pub struct LogError {
    /// 1-based line number (0: the whole file).
    pub line: usize,
    /// What is wrong.
    pub kind: LogErrorKind,
    /// `kind` as text.
    pub message: String,
}

impl LogError {
    /// The error `kind` at `line`.
    pub fn new(line: usize, kind: LogErrorKind) -> Self {
        LogError { line, message: kind.to_string(), kind }
    }
}

/// `line N: `, or nothing for the whole file.
struct LinePrefix(usize);

impl std::fmt::Display for LinePrefix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == 0 {
            Ok(())
        } else {
            write!(f, "line {}: ", self.0)
        }
    }
}

/// Parses a `ctool-log/1` event log (blank lines are skipped; errors carry
/// their 1-based line number).
pub fn parse(text: &str) -> Result<Log, LogError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, first) = lines.next().ok_or(LogError::new(0, LogErrorKind::Empty))?;
    let header: Header =
        serde_json::from_str(first).map_err(|e| LogError::new(1, LogErrorKind::Header(e.to_string())))?;
    if header.format != FORMAT {
        return Err(LogError::new(1, LogErrorKind::Format(header.format)));
    }
    let modules: HashMap<&str, u32> =
        header.modules.iter().enumerate().map(|(k, m)| (m.name.as_str(), k as u32)).collect();
    let robots: HashMap<&str, u32> =
        header.robots.iter().enumerate().map(|(k, r)| (r.name.as_str(), k as u32)).collect();
    let mut events = Vec::with_capacity(text.len() / 120);
    let mut footer = None;
    for (n, line) in lines {
        let err = |kind: LogErrorKind| LogError::new(n + 1, kind);
        // One parse per line; the record is then read from the value, which
        // tells the footer from an event and names the event for messages.
        let v: Value = serde_json::from_str(line).map_err(|e| err(LogErrorKind::Json(e.to_string())))?;
        if v.get("footer") == Some(&Value::Bool(true)) {
            let f = FooterLine::deserialize(&v).map_err(|e| err(LogErrorKind::Footer(e.to_string())))?;
            footer = Some(f.totals);
            continue;
        }
        let ev = v.get("ev").and_then(Value::as_str).ok_or_else(|| err(LogErrorKind::NoEvent))?;
        if !EVENT_TAGS.contains(&ev) {
            return Err(err(LogErrorKind::UnknownEvent(ev.to_string())));
        }
        let e = EventLine::deserialize(&v)
            .map_err(|e| err(LogErrorKind::Event { ev: ev.to_string(), message: e.to_string() }))?;
        let module =
            |name: &str| modules.get(name).copied().ok_or_else(|| err(LogErrorKind::UnknownModule(name.into())));
        let robot = |name: &str| robots.get(name).copied().ok_or_else(|| err(LogErrorKind::UnknownRobot(name.into())));
        let kind = match e.event {
            EventRecord::Issue { robot: r, action, command, arm, target, duration } => {
                let target = target.ok_or_else(|| err(LogErrorKind::Missing { ev: "issue", field: "target" }))?;
                EventKind::Issue { robot: robot(&r)?, action, command, arm, target: module(&target)?, duration }
            }
            EventRecord::Complete { robot: r, command, arm, target, wafer } => EventKind::Complete {
                robot: robot(&r)?,
                command,
                arm,
                target: module(&target)?,
                wafer: wafer.unwrap_or(0),
            },
            EventRecord::Process { module: m, wafer, duration } => {
                EventKind::Process { module: module(&m)?, wafer: wafer.unwrap_or(0), duration }
            }
            EventRecord::Done { wafer } => EventKind::Done { wafer },
            EventRecord::Residency { module: m, wafer, waited, scrapped } => {
                EventKind::Residency { module: module(&m)?, wafer, waited, scrapped }
            }
            EventRecord::Scrap { wafer } => EventKind::Scrap { wafer },
            EventRecord::Clean { module: m, duration } => EventKind::Clean { module: module(&m)?, duration },
        };
        if !(e.t.is_finite() && e.t >= 0.0) {
            return Err(err(LogErrorKind::BadTime(e.t)));
        }
        if let Some(prev) = events.last() {
            let prev: &Event = prev;
            if e.t < prev.t || e.i < prev.i {
                return Err(err(LogErrorKind::OutOfOrder { t: e.t, i: e.i, prev_t: prev.t, prev_i: prev.i }));
            }
        }
        events.push(Event { t: e.t, i: e.i, kind });
    }
    Ok(Log { header, events, footer })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    #[test]
    fn tags_name_the_records() {
        let records = [
            EventRecord::Issue {
                robot: Cow::Borrowed("R"),
                action: 1,
                command: Cmd::Pick,
                arm: 1,
                target: Some(Cow::Borrowed("M")),
                duration: 1.0,
            },
            EventRecord::Complete {
                robot: Cow::Borrowed("R"),
                command: Cmd::Pick,
                arm: 1,
                target: Cow::Borrowed("M"),
                wafer: Some(1),
            },
            EventRecord::Process { module: Cow::Borrowed("M"), wafer: None, duration: 2.0 },
            EventRecord::Done { wafer: 1 },
            EventRecord::Residency { module: Cow::Borrowed("M"), wafer: 1, waited: 21.0, scrapped: true },
            EventRecord::Scrap { wafer: 1 },
            EventRecord::Clean { module: Cow::Borrowed("M"), duration: 120.0 },
        ];
        for (event, tag) in records.into_iter().zip(EVENT_TAGS) {
            let line = EventLine { t: 0.5, i: 3, event };
            let v = serde_json::to_value(&line).unwrap();
            assert_eq!(v["ev"], tag);
            assert_eq!(EventLine::deserialize(&v).unwrap(), line);
        }
    }

    #[test]
    fn errors_carry_their_line() {
        let head = r#"{"format":"ctool-log/1","tool":"t","horizon":1,"modules":[{"name":"M","kind":"module"}],"robots":[{"name":"R","arms":1}],"recipe":[]}"#;
        let at = |body: &str| {
            let e = parse(&format!("{head}\n\n{body}")).unwrap_err();
            (e.line, e.to_string())
        };
        assert_eq!(at("{}"), (3, "line 3: an event without `ev`".into()));
        assert_eq!(at(r#"{"ev":"jump"}"#), (3, "line 3: unknown event `jump`".into()));
        assert_eq!(
            at(r#"{"ev":"issue","robot":"R","command":"pick","target":null,"duration":1}"#),
            (3, "line 3: `issue` without `target`".into())
        );
        assert_eq!(at(r#"{"ev":"process","module":"X","duration":1}"#), (3, "line 3: unknown module `X`".into()));
        assert!(at(r#"{"ev":"process","module":"M"}"#).1.contains("duration"));
        assert_eq!(parse("").unwrap_err().to_string(), "the log is empty");
        let log = parse(&format!("{head}\n{{\"ev\":\"done\",\"t\":2}}\n{{\"footer\":true,\"wafers\":1}}")).unwrap();
        assert_eq!(log.events, [Event { t: 2.0, i: 0, kind: EventKind::Done { wafer: 0 } }]);
        assert_eq!(log.footer.map(|f| f.wafers), Some(1));
    }
}
