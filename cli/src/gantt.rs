//! `ctoolc gantt`: Gantt charts of an event log (`ctool-log/1`, written by
//! `ctoolc simulate --log`).
//!
//! The chart model is rebuilt from the events alone:
//!
//! * module rows, grouped by the recipe step they first serve: *processing*
//!   (a `process` event with a wafer, for its duration), *pumping* (an airlock
//!   pumping back empty after a pick), and *finished, waiting to be picked*
//!   (from the end of processing until the pick completes: the blocking time;
//!   a module holding a wafer at the start (`start full`) waits from 0);
//! * one row per robot arm: *travel* and *pick/place* for every `issue`
//!   (the issue's `duration` is travel + handling; the handling is its last
//!   `handling` seconds), *moves* over all the robot's arm rows, and a thin
//!   strip while the arm *carries* a wafer (pick completed until place completed).
//!
//! Under the chart: UPEH, utilisation per recipe-step group and per robot, and
//! the blocking time per group, all computed from the same events over the
//! whole run (whatever window is drawn).

use crate::page;
use crate::svg::{self, Svg};
use ctool_runtime::log::{Cmd, EventKind, Header};
use ctool_runtime::RngMode;
use std::fmt::Write as _;

/// The log types and reader the charts are built from (the runtime's).
pub use ctool_runtime::log::{parse as parse_log, Event, Footer, Log, LogError, FORMAT};

/// The default window: the first 600 s, where bars are readable.
pub const DEFAULT_WINDOW: f64 = 600.0;

/// What a bar shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BarKind {
    /// A module processing a wafer.
    Process,
    /// An airlock pumping back empty.
    Pump,
    /// A finished wafer waiting in its module to be picked (blocking).
    Waiting,
    /// A robot travelling towards a pick or a place.
    Travel,
    /// A robot moving without a wafer change (a `move` action).
    Move,
    /// A robot picking a wafer (handling).
    Pick,
    /// A robot placing a wafer (handling).
    Place,
    /// An arm carrying a wafer.
    Carry,
}

impl BarKind {
    /// All kinds, in legend order.
    pub const ALL: [BarKind; 8] = [
        BarKind::Process,
        BarKind::Pump,
        BarKind::Waiting,
        BarKind::Travel,
        BarKind::Move,
        BarKind::Pick,
        BarKind::Place,
        BarKind::Carry,
    ];

    /// The CSS class.
    pub fn class(self) -> &'static str {
        match self {
            BarKind::Process => "process",
            BarKind::Pump => "pump",
            BarKind::Waiting => "wait",
            BarKind::Travel => "travel",
            BarKind::Move => "move",
            BarKind::Pick => "pick",
            BarKind::Place => "place",
            BarKind::Carry => "carry",
        }
    }

    /// The legend text.
    pub fn legend(self) -> &'static str {
        match self {
            BarKind::Process => "processing",
            BarKind::Pump => "pumping (empty airlock)",
            BarKind::Waiting => "finished, waiting to be picked",
            BarKind::Travel => "travel to pick/place",
            BarKind::Move => "move",
            BarKind::Pick => "pick",
            BarKind::Place => "place",
            BarKind::Carry => "arm carries a wafer",
        }
    }
}

/// No event (in [`Bar::src`]).
pub const NO_EVENT: u32 = u32::MAX;

/// One bar of the chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// First row.
    pub row: u32,
    /// Rows covered (a move covers all its robot's arm rows).
    pub span: u32,
    /// Start, s.
    pub t0: f64,
    /// End, s (clipped to the end of the run).
    pub t1: f64,
    /// What it shows.
    pub kind: BarKind,
    /// Wafer (0 = none or unknown).
    pub wafer: u32,
    /// The module a robot bar targets (module bars: their module).
    pub module: u32,
    /// The events it was drawn from (indices into [`Log::events`]; [`NO_EVENT`] pads).
    pub src: [u32; 3],
    /// Still running at the end of the log.
    pub open: bool,
    /// A wafer in a module at the start of the run (`start full`).
    pub initial: bool,
    /// The robot command a robot bar belongs to.
    pub command: Option<Cmd>,
}

/// What a row shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// A module.
    Module(u32),
    /// A robot arm (1-based).
    Arm {
        /// Robot index.
        robot: u32,
        /// Arm, 1-based.
        arm: u32,
    },
}

/// One row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// What it shows.
    pub kind: RowKind,
    /// Its label (module name, or `arm N`).
    pub label: String,
    /// Its group.
    pub group: u32,
}

/// A group of rows: a recipe step's modules, or a robot's arms.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Heading (`step 3`, or the robot name).
    pub heading: String,
    /// The group's name (`Chamber1.*`; empty for robots).
    pub name: String,
    /// First row.
    pub first: u32,
    /// Number of rows.
    pub rows: u32,
    /// True for a robot.
    pub robot: bool,
}

/// Statistics of one recipe step group.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GroupStats {
    /// Step (1-based).
    pub step: u32,
    /// Its modules' names as a pattern (`Chamber1.*`).
    pub name: String,
    /// Number of modules.
    pub modules: usize,
    /// Mean share of the run its modules spent processing or pumping.
    pub utilisation: f64,
    /// Total time finished wafers waited in its modules, s.
    pub blocking_s: f64,
    /// Blocking as a share of the group's module time.
    pub blocking_share: f64,
}

/// Statistics of one robot.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RobotStats {
    /// Name.
    pub name: String,
    /// Arms.
    pub arms: u32,
    /// Share of the run spent travelling or handling.
    pub utilisation: f64,
    /// Travel, s.
    pub travel_s: f64,
    /// Pick and place handling, s.
    pub handling_s: f64,
    /// Picks and places completed.
    pub transfers: u32,
}

/// Totals of the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Wafers returned to the load port.
    pub wafers: u32,
    /// Wafers per hour: `wafers * 3600 / horizon`.
    pub upeh: f64,
    /// The episode length, s.
    pub horizon: f64,
    /// Simulated time at the end, s (the utilisation's denominator).
    pub t_end: f64,
    /// Per recipe step (the load port's steps left out).
    pub groups: Vec<GroupStats>,
    /// Per robot.
    pub robots: Vec<RobotStats>,
    /// Per module: share of the run processing or pumping.
    pub module_busy: Vec<f64>,
    /// Per module: blocking, s.
    pub module_blocking: Vec<f64>,
}

/// The chart model of a whole log.
#[derive(Clone, Debug)]
pub struct Chart {
    /// The log's header.
    pub header: Header,
    /// Handling time used to split issues into travel and pick/place, s.
    pub handling: f64,
    /// Rows, modules first.
    pub rows: Vec<Row>,
    /// Number of module rows (the arm rows follow).
    pub module_rows: u32,
    /// Row groups.
    pub groups: Vec<Group>,
    /// Bars, in the order of the events that close them.
    pub bars: Vec<Bar>,
    /// Totals.
    pub stats: Stats,
}

/// The group name of modules: their common prefix plus `*` (`Chamber1.*`),
/// or the one module's name.
pub fn group_name(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        _ => {
            let first = names[0];
            let mut n = first.len();
            for s in &names[1..] {
                n = n.min(first.bytes().zip(s.bytes()).take_while(|(a, b)| a == b).count());
            }
            while !first.is_char_boundary(n) {
                n -= 1;
            }
            if n == 0 {
                format!("{} .. {}", first, names[names.len() - 1])
            } else {
                format!("{}*", &first[..n])
            }
        }
    }
}

fn loadport(h: &Header) -> Option<u32> {
    h.modules.iter().position(|m| m.kind == "loadport").map(|k| k as u32)
}

/// The handling time: the header's, else the shortest pick or place
/// (one issued with the robot already at its target is pure handling).
pub fn handling_time(log: &Log) -> f64 {
    if let Some(h) = log.header.handling {
        return h;
    }
    let shortest = log
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Issue { command: Cmd::Pick | Cmd::Place, duration, .. } => Some(duration),
            _ => None,
        })
        .fold(f64::INFINITY, f64::min);
    if shortest.is_finite() {
        shortest.max(0.0)
    } else {
        0.0
    }
}

struct Pending {
    ev: u32,
    t: f64,
    command: Cmd,
    arm: u32,
    target: u32,
    duration: f64,
}

/// Builds the chart model of a log.
pub fn build(log: &Log) -> Chart {
    let h = &log.header;
    let lp = loadport(h);
    let handling = handling_time(log);
    let nm = h.modules.len();

    // Rows: modules grouped by the first recipe step they serve.
    let mut rows = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    let mut module_row = vec![u32::MAX; nm];
    for (k, step) in h.recipe.iter().enumerate() {
        let fresh: Vec<u32> = step
            .iter()
            .copied()
            .filter(|&m| Some(m) != lp && (m as usize) < nm && module_row[m as usize] == u32::MAX)
            .collect();
        if fresh.is_empty() {
            // A re-entrant step: its modules have rows already.
            if let Some(&m) = step.iter().find(|&&m| Some(m) != lp && (m as usize) < nm) {
                let g = rows.get(module_row[m as usize] as usize).map(|r: &Row| r.group as usize);
                if let Some(g) = g {
                    groups[g].heading.push_str(&format!(", {}", k + 1));
                }
            }
            continue;
        }
        let g = groups.len();
        let names: Vec<&str> = fresh.iter().map(|&m| h.modules[m as usize].name.as_str()).collect();
        groups.push(Group {
            heading: format!("step {}", k + 1),
            name: group_name(&names),
            first: rows.len() as u32,
            rows: fresh.len() as u32,
            robot: false,
        });
        for &m in &fresh {
            module_row[m as usize] = rows.len() as u32;
            rows.push(Row { kind: RowKind::Module(m), label: h.modules[m as usize].name.clone(), group: g as u32 });
        }
    }
    // Modules outside the recipe (none in a checked program) still get rows.
    let strays: Vec<u32> = (0..nm as u32).filter(|&m| Some(m) != lp && module_row[m as usize] == u32::MAX).collect();
    if !strays.is_empty() {
        let g = groups.len();
        let names: Vec<&str> = strays.iter().map(|&m| h.modules[m as usize].name.as_str()).collect();
        groups.push(Group {
            heading: "no step".into(),
            name: group_name(&names),
            first: rows.len() as u32,
            rows: strays.len() as u32,
            robot: false,
        });
        for &m in &strays {
            module_row[m as usize] = rows.len() as u32;
            rows.push(Row { kind: RowKind::Module(m), label: h.modules[m as usize].name.clone(), group: g as u32 });
        }
    }
    let module_rows = rows.len() as u32;
    let mut arm_row = Vec::new();
    for (r, rb) in h.robots.iter().enumerate() {
        let g = groups.len() as u32;
        let arms = rb.arms.max(1);
        groups.push(Group {
            heading: rb.name.clone(),
            name: String::new(),
            first: rows.len() as u32,
            rows: arms,
            robot: true,
        });
        arm_row.push(rows.len() as u32);
        for a in 1..=arms {
            rows.push(Row { kind: RowKind::Arm { robot: r as u32, arm: a }, label: format!("arm {a}"), group: g });
        }
    }

    let t_end = log.footer.as_ref().map(|f| f.time).unwrap_or_else(|| log.events.last().map_or(0.0, |e| e.t)).max(0.0);
    let mut bars = Vec::with_capacity(log.events.len() * 2);
    // Module state: the wafer waiting or processing, when it is finished,
    // and the process event.
    let mut occupant: Vec<Option<(u32, f64, u32)>> = vec![None; nm];
    let mut pending: Vec<Option<Pending>> = (0..h.robots.len()).map(|_| None).collect();
    // Per robot and arm: (wafer, since, pick-complete event).
    let mut carry: Vec<[Option<(u32, f64, u32)>; 2]> = vec![[None; 2]; h.robots.len()];
    let mut last_done: Option<(u32, u64, u32)> = None;
    let arm_idx = |arm: u32| (arm.clamp(1, 2) - 1) as usize;

    let robot_bars = |bars: &mut Vec<Bar>, r: usize, p: &Pending, wafer: u32, end_ev: u32, extra: u32, open: bool| {
        let (row, span) = if p.command == Cmd::Move || p.arm == 0 {
            (arm_row[r], h.robots[r].arms.max(1))
        } else {
            (arm_row[r] + p.arm.min(h.robots[r].arms.max(1)) - 1, 1)
        };
        let hd = if p.command == Cmd::Move { 0.0 } else { handling.min(p.duration) };
        let travel = p.duration - hd;
        let src = [p.ev, end_ev, extra];
        let clip = |x: f64| if open { x.min(t_end) } else { x };
        if travel > 1e-9 || p.command == Cmd::Move {
            bars.push(Bar {
                row,
                span,
                t0: p.t,
                t1: clip(p.t + travel),
                kind: if p.command == Cmd::Move { BarKind::Move } else { BarKind::Travel },
                wafer,
                module: p.target,
                src,
                open,
                initial: false,
                command: Some(p.command),
            });
        }
        if p.command != Cmd::Move && !(open && p.t + travel >= t_end) {
            let kind = if p.command == Cmd::Pick { BarKind::Pick } else { BarKind::Place };
            bars.push(Bar {
                row,
                span,
                t0: p.t + travel,
                t1: clip(p.t + p.duration),
                kind,
                wafer,
                module: p.target,
                src,
                open,
                initial: false,
                command: Some(p.command),
            });
        }
    };

    for (n, e) in log.events.iter().enumerate() {
        let n = n as u32;
        match e.kind {
            EventKind::Issue { robot, command, arm, target, duration, .. } => {
                let r = robot as usize;
                if let Some(p) = pending[r].take() {
                    // An action replaced before it completed (not in
                    // logs the runtime writes): draw what it had.
                    robot_bars(&mut bars, r, &p, 0, NO_EVENT, NO_EVENT, false);
                }
                pending[r] = Some(Pending { ev: n, t: e.t, command, arm, target, duration });
            }
            EventKind::Process { module, wafer, duration } => {
                let m = module as usize;
                if wafer == 0 {
                    if duration > 0.0 {
                        bars.push(Bar {
                            row: module_row[m],
                            span: 1,
                            t0: e.t,
                            t1: (e.t + duration).min(t_end),
                            kind: BarKind::Pump,
                            wafer: 0,
                            module,
                            src: [n, NO_EVENT, NO_EVENT],
                            open: e.t + duration > t_end,
                            initial: false,
                            command: None,
                        });
                    }
                } else {
                    if duration > 0.0 {
                        bars.push(Bar {
                            row: module_row[m],
                            span: 1,
                            t0: e.t,
                            t1: (e.t + duration).min(t_end),
                            kind: BarKind::Process,
                            wafer,
                            module,
                            src: [n, NO_EVENT, NO_EVENT],
                            open: e.t + duration > t_end,
                            initial: false,
                            command: None,
                        });
                    }
                    occupant[m] = Some((wafer, e.t + duration, n));
                }
            }
            EventKind::Done { wafer } => last_done = Some((wafer, e.i, n)),
            EventKind::Complete { robot, command, arm, target, wafer } => {
                let r = robot as usize;
                let p =
                    pending[r].take().unwrap_or(Pending { ev: NO_EVENT, t: e.t, command, arm, target, duration: 0.0 });
                let mut extra = NO_EVENT;
                match command {
                    Cmd::Pick => {
                        let m = target as usize;
                        if Some(target) != lp && m < nm {
                            let (t0, pev, initial) = match occupant[m].take() {
                                Some((_, ready, pev)) => (ready, pev, false),
                                None => (0.0, NO_EVENT, true),
                            };
                            if e.t > t0 || initial {
                                bars.push(Bar {
                                    row: module_row[m],
                                    span: 1,
                                    t0,
                                    t1: e.t.max(t0),
                                    kind: BarKind::Waiting,
                                    wafer,
                                    module: target,
                                    src: [pev, n, NO_EVENT],
                                    open: false,
                                    initial,
                                    command: None,
                                });
                            }
                        }
                        if arm >= 1 {
                            carry[r][arm_idx(arm)] = Some((wafer, e.t, n));
                        }
                    }
                    Cmd::Place => {
                        if arm >= 1 {
                            if let Some((w, since, pev)) = carry[r][arm_idx(arm)].take() {
                                bars.push(Bar {
                                    row: arm_row[r] + arm.min(h.robots[r].arms.max(1)) - 1,
                                    span: 1,
                                    t0: since,
                                    t1: e.t,
                                    kind: BarKind::Carry,
                                    wafer: w,
                                    module: target,
                                    src: [pev, n, NO_EVENT],
                                    open: false,
                                    initial: false,
                                    command: None,
                                });
                            }
                        }
                        if let Some((w, i, dev)) = last_done.take() {
                            if w == wafer && i == e.i {
                                extra = dev;
                            }
                        }
                    }
                    Cmd::Move => {}
                }
                robot_bars(&mut bars, r, &p, wafer, n, extra, false);
            }
        }
    }
    // What is still running at the end.
    for r in 0..h.robots.len() {
        if let Some(p) = pending[r].take() {
            let wafer =
                if p.command == Cmd::Place && p.arm >= 1 { carry[r][arm_idx(p.arm)].map_or(0, |c| c.0) } else { 0 };
            robot_bars(&mut bars, r, &p, wafer, NO_EVENT, NO_EVENT, true);
        }
        for (a, slot) in carry[r].iter_mut().enumerate() {
            if let Some((w, since, pev)) = slot.take() {
                bars.push(Bar {
                    row: arm_row[r] + a as u32,
                    span: 1,
                    t0: since,
                    t1: t_end.max(since),
                    kind: BarKind::Carry,
                    wafer: w,
                    module: u32::MAX,
                    src: [pev, NO_EVENT, NO_EVENT],
                    open: true,
                    initial: false,
                    command: None,
                });
            }
        }
    }
    for (m, occ) in occupant.iter().enumerate() {
        if let Some((w, ready, pev)) = *occ {
            if ready < t_end {
                bars.push(Bar {
                    row: module_row[m],
                    span: 1,
                    t0: ready,
                    t1: t_end,
                    kind: BarKind::Waiting,
                    wafer: w,
                    module: m as u32,
                    src: [pev, NO_EVENT, NO_EVENT],
                    open: true,
                    initial: false,
                    command: None,
                });
            }
        }
    }

    let stats = stats(log, &bars, &rows, t_end);
    Chart { header: log.header.clone(), handling, rows, module_rows, groups, bars, stats }
}

fn stats(log: &Log, bars: &[Bar], rows: &[Row], t_end: f64) -> Stats {
    let h = &log.header;
    let lp = loadport(h);
    let nm = h.modules.len();
    let mut busy = vec![0.0; nm];
    let mut blocking = vec![0.0; nm];
    let nr = h.robots.len();
    let mut travel = vec![0.0; nr];
    let mut handling = vec![0.0; nr];
    let mut transfers = vec![0u32; nr];
    let clip = |b: &Bar| (b.t1.min(t_end) - b.t0.max(0.0)).max(0.0);
    for b in bars {
        let d = clip(b);
        match b.kind {
            BarKind::Process | BarKind::Pump => busy[b.module as usize] += d,
            BarKind::Waiting => blocking[b.module as usize] += d,
            BarKind::Travel | BarKind::Move | BarKind::Pick | BarKind::Place => {
                let RowKind::Arm { robot, .. } = rows[b.row as usize].kind else { continue };
                if matches!(b.kind, BarKind::Travel | BarKind::Move) {
                    travel[robot as usize] += d;
                } else {
                    handling[robot as usize] += d;
                    if !b.open {
                        transfers[robot as usize] += 1;
                    }
                }
            }
            BarKind::Carry => {}
        }
    }
    let t = t_end.max(f64::MIN_POSITIVE);
    let module_busy: Vec<f64> = busy.iter().map(|b| b / t).collect();
    let groups = h
        .recipe
        .iter()
        .enumerate()
        .filter_map(|(k, step)| {
            let ms: Vec<usize> = step.iter().map(|&m| m as usize).filter(|&m| Some(m as u32) != lp && m < nm).collect();
            if ms.is_empty() {
                return None;
            }
            let names: Vec<&str> = ms.iter().map(|&m| h.modules[m].name.as_str()).collect();
            let n = ms.len() as f64;
            let blk: f64 = ms.iter().map(|&m| blocking[m]).sum();
            Some(GroupStats {
                step: k as u32 + 1,
                name: group_name(&names),
                modules: ms.len(),
                utilisation: ms.iter().map(|&m| module_busy[m]).sum::<f64>() / n,
                blocking_s: blk,
                blocking_share: blk / (n * t),
            })
        })
        .collect();
    let robots = h
        .robots
        .iter()
        .enumerate()
        .map(|(r, rb)| RobotStats {
            name: rb.name.clone(),
            arms: rb.arms,
            utilisation: (travel[r] + handling[r]) / t,
            travel_s: travel[r],
            handling_s: handling[r],
            transfers: transfers[r],
        })
        .collect();
    let wafers = log
        .footer
        .as_ref()
        .map(|f| f.wafers)
        .unwrap_or_else(|| log.events.iter().filter(|e| matches!(e.kind, EventKind::Done { .. })).count() as u32);
    Stats {
        wafers,
        upeh: if h.horizon > 0.0 { wafers as f64 * 3600.0 / h.horizon } else { 0.0 },
        horizon: h.horizon,
        t_end,
        groups,
        robots,
        module_busy,
        module_blocking: blocking,
    }
}

/// How to draw a chart.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Window start, s.
    pub from: f64,
    /// Window end, s (`None`: `from` + 600 s, at most the end of the run).
    pub to: Option<f64>,
    /// Width in pixels.
    pub width: f64,
    /// Prefix of element ids (charts sharing a page need distinct ones).
    pub id: String,
    /// Title (default: tool, policy, seed, settings).
    pub title: Option<String>,
    /// Draw the statistics under the chart.
    pub stats: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { from: 0.0, to: None, width: 1400.0, id: "gantt".into(), title: None, stats: true }
    }
}

impl RenderOptions {
    /// The window drawn: `from` to `to` (default `from` + 600 s), within the run.
    pub fn window(&self, chart: &Chart) -> (f64, f64) {
        let end = if chart.stats.t_end > 0.0 { chart.stats.t_end } else { chart.header.horizon.max(1.0) };
        let from = self.from.max(0.0);
        let to = self.to.unwrap_or(from + DEFAULT_WINDOW).min(end);
        (from, if to > from { to } else { from + 1.0 })
    }
}

/// The default title: tool, policy, seed and run settings.
pub fn default_title(chart: &Chart) -> String {
    let h = &chart.header;
    let mut t = format!("{} · {} · seed {}", h.tool, if h.policy.is_empty() { "?" } else { &h.policy }, h.seed);
    if h.dt > 0.0 {
        let _ = write!(t, " · dt {} s", h.dt);
    } else {
        t.push_str(" · event-driven");
    }
    if let Some(r) = h.rng {
        let r = match r {
            RngMode::Seeded => "seeded",
            RngMode::Reference => "reference",
        };
        let _ = write!(t, " · rng {r}");
    }
    t
}

const LABEL_W: f64 = 180.0;
const RIGHT_PAD: f64 = 24.0;

fn css(id: &str) -> String {
    format!(
        "#{id} .bar{{shape-rendering:crispEdges}}\
#{id} .process{{fill:#2b5c8f}}\
#{id} .pump{{fill:#a9c6e6}}\
#{id} .wait{{fill:url(#{id}-hatch);stroke:#b23a1e;stroke-width:.7}}\
#{id} .travel{{fill:#cce8b5;stroke:#5e8f43;stroke-width:.6}}\
#{id} .move{{fill:#eef7e6;stroke:#5e8f43;stroke-width:.8;stroke-dasharray:2 1.5}}\
#{id} .pick{{fill:#1d4a2a}}\
#{id} .place{{fill:#1d4a2a;stroke:#1d4a2a;stroke-width:.6;fill:url(#{id}-dots)}}\
#{id} .carry{{fill:#7d7d7d}}\
#{id} text{{fill:#222}}\
#{id} .lbl{{font-size:11px}}\
#{id} .grp{{font-size:11px;font-weight:bold}}\
#{id} .sub{{font-size:10px;fill:#555}}\
#{id} .title{{font-size:15px;font-weight:bold}}\
#{id} .leg{{font-size:11px}}\
#{id} .wl{{font-size:9px;fill:#fff;pointer-events:none}}\
#{id} .tick{{font-size:10px;fill:#444}}\
#{id} .grid{{stroke:#d6d6d6;stroke-width:.6}}\
#{id} .sep{{stroke:#9a9a9a;stroke-width:.8}}\
#{id} .bandA{{fill:#f4f4f4}}\
#{id} .th{{font-size:11px;font-weight:bold}}\
#{id} .td{{font-size:11px}}\
#{id} .ubar{{fill:#2b5c8f}}\
#{id} .uback{{fill:#e3e3e3}}\
#{id} .bbar{{fill:url(#{id}-hatch);stroke:#b23a1e;stroke-width:.7}}\
#{id}.focus .bar:not(.hl){{opacity:.3}}\
#{id} .hl{{stroke:#000;stroke-width:1.4}}"
    )
}

fn defs(s: &mut Svg, id: &str) {
    s.raw(&format!(
        "<defs><pattern id=\"{id}-hatch\" patternUnits=\"userSpaceOnUse\" width=\"5\" height=\"5\" \
patternTransform=\"rotate(45)\"><rect width=\"5\" height=\"5\" fill=\"#fbe3d3\"/>\
<rect width=\"2\" height=\"5\" fill=\"#b23a1e\"/></pattern>\
<pattern id=\"{id}-dots\" patternUnits=\"userSpaceOnUse\" width=\"3\" height=\"3\">\
<rect width=\"3\" height=\"3\" fill=\"#1d4a2a\"/><rect width=\"1\" height=\"1\" fill=\"#cce8b5\"/></pattern></defs>\n"
    ));
}

fn secs(x: f64) -> String {
    format!("{x:.1}")
}

fn bar_title(c: &Chart, b: &Bar) -> String {
    let h = &c.header;
    let module = |m: u32| h.modules.get(m as usize).map_or("?", |m| m.name.as_str());
    let span = format!("{}–{} s ({} s)", secs(b.t0), secs(b.t1), secs(b.t1 - b.t0));
    let open = if b.open { ", still running at the end" } else { "" };
    let who = match c.rows[b.row as usize].kind {
        RowKind::Arm { robot, arm } => {
            if b.span > 1 {
                h.robots[robot as usize].name.clone()
            } else {
                format!("{} arm {arm}", h.robots[robot as usize].name)
            }
        }
        RowKind::Module(m) => module(m).to_string(),
    };
    let w = |w: u32| if w == 0 { String::new() } else { format!(" wafer {w}") };
    match b.kind {
        BarKind::Process => format!("{who} · wafer {} · processing {span}{open}", b.wafer),
        BarKind::Pump => format!("{who} · pumping back, empty · {span}{open}"),
        BarKind::Waiting => format!(
            "{who} · wafer {} · finished, waiting to be picked {span}{}{open}",
            b.wafer,
            if b.initial { " (in the tool at the start)" } else { "" }
        ),
        BarKind::Travel => match (b.command, b.wafer) {
            (Some(Cmd::Pick), 0) => format!("{who} · travel to {} to pick · {span}{open}", module(b.module)),
            (Some(Cmd::Pick), x) => format!("{who} · travel to {} to pick wafer {x} · {span}{open}", module(b.module)),
            (_, 0) => format!("{who} · travel to {} to place · {span}{open}", module(b.module)),
            (_, x) => format!("{who} · travel to {} with wafer {x} · {span}{open}", module(b.module)),
        },
        BarKind::Move => format!("{who} · move to {} · {span}{open}", module(b.module)),
        BarKind::Pick => format!("{who} · pick{} from {} · {span}{open}", w(b.wafer), module(b.module)),
        BarKind::Place => format!("{who} · place{} into {} · {span}{open}", w(b.wafer), module(b.module)),
        BarKind::Carry => format!("{who} · carries wafer {} · {span}{open}", b.wafer),
    }
}

const ROBOT_TABLE_X: f64 = 620.0;
const ROBOT_TABLE_W: f64 = 450.0;

fn legend_item(k: BarKind) -> (&'static str, f64) {
    match k {
        BarKind::Pick => ("pick / place (dotted)", 11.0),
        BarKind::Carry => (k.legend(), 4.0),
        _ => (k.legend(), 11.0),
    }
}

/// Legend entries and their positions, wrapped to the plot's width.
fn legend_layout(x0: f64, x1: f64, y0: f64) -> Vec<(BarKind, f64, f64)> {
    let mut out = Vec::new();
    let (mut x, mut y) = (x0, y0);
    for k in BarKind::ALL {
        if k == BarKind::Place {
            continue;
        }
        let w = 24.0 + 6.3 * legend_item(k).0.chars().count() as f64 + 16.0;
        if x > x0 && x + w > x1 {
            x = x0;
            y += 16.0;
        }
        out.push((k, x, y));
        x += w;
    }
    out
}

/// The chart as an SVG document.
pub fn svg(c: &Chart, o: &RenderOptions) -> String {
    let (from, to) = o.window(c);
    let width = o.width.max(LABEL_W + RIGHT_PAD + 200.0);
    let x0 = LABEL_W;
    let x1 = width - RIGHT_PAD;
    let scale = (x1 - x0) / (to - from);
    let n_rows = c.rows.len();
    let row_h: f64 = if n_rows > 40 { 13.0 } else { 18.0 };
    let robot_gap = 10.0;
    let title_h = 26.0;
    let legend = legend_layout(x0, x1, title_h + 4.0);
    let legend_h = 22.0 + legend.last().map_or(0.0, |l| l.2 - (title_h + 4.0));
    let axis_h = 18.0;
    let top = title_h + legend_h + axis_h;
    let row_y = |r: u32| top + r as f64 * row_h + if r >= c.module_rows { robot_gap } else { 0.0 };
    let chart_bottom = row_y(n_rows as u32) + if (n_rows as u32) <= c.module_rows { robot_gap } else { 0.0 };
    let axis_bottom = chart_bottom + axis_h;
    let side_by_side = width >= 8.0 + ROBOT_TABLE_X + ROBOT_TABLE_W;
    let (g_rows, r_rows) = (c.stats.groups.len() as f64 + 1.0, c.stats.robots.len() as f64 + 1.0);
    let stats_rows = if side_by_side { g_rows.max(r_rows) } else { g_rows + r_rows + 1.0 };
    let stats_h = if o.stats { 56.0 + 16.0 * stats_rows + 10.0 } else { 6.0 };
    let height = (axis_bottom + stats_h).ceil();
    let id = o.id.as_str();

    let mut s = Svg::with_id(width, height, Some(id), Some("gantt"));
    s.style(&css(id));
    defs(&mut s, id);
    s.el("rect").n("width", width).n("height", height).a("fill", "#fff").end();

    // Title and legend.
    let title = o.title.clone().unwrap_or_else(|| default_title(c));
    s.el("text").class("title").n("x", 8.0).n("y", 18.0).text(title).end();
    for &(k, lx, ly) in &legend {
        let (label, h) = legend_item(k);
        if k == BarKind::Pick {
            s.el("rect")
                .class(&format!("bar {}", k.class()))
                .n("x", lx)
                .n("y", ly)
                .n("width", 9.0)
                .n("height", h)
                .end();
            s.el("rect").class("bar place").n("x", lx + 10.0).n("y", ly).n("width", 9.0).n("height", h).end();
        } else {
            s.el("rect")
                .class(&format!("bar {}", k.class()))
                .n("x", lx)
                .n("y", ly + (11.0 - h) / 2.0)
                .n("width", 19.0)
                .n("height", h)
                .end();
        }
        s.el("text").class("leg").n("x", lx + 24.0).n("y", ly + 9.5).text(label).end();
    }

    // Group bands and labels.
    for (gi, g) in c.groups.iter().enumerate() {
        let y = row_y(g.first);
        let h = g.rows as f64 * row_h;
        if gi % 2 == 0 {
            s.el("rect").class("bandA").n("x", 0.0).n("y", y).n("width", x1).n("height", h).end();
        }
        s.el("line").class("sep").n("x1", 0.0).n("y1", y).n("x2", x1).n("y2", y).end();
        let cy = y + h / 2.0;
        if g.robot {
            s.el("text").class("grp").n("x", 8.0).n("y", cy + 4.0).text(g.heading.clone()).end();
        } else if g.rows >= 2 {
            s.el("text").class("grp").n("x", 8.0).n("y", cy - 1.5).text(g.heading.clone()).end();
            s.el("text").class("sub").n("x", 8.0).n("y", cy + 10.0).text(g.name.clone()).end();
        } else {
            s.el("text").class("grp").n("x", 8.0).n("y", cy + 4.0).text(g.heading.clone()).end();
        }
    }
    s.el("line").class("sep").n("x1", 0.0).n("y1", chart_bottom).n("x2", x1).n("y2", chart_bottom).end();
    for (r, row) in c.rows.iter().enumerate() {
        let y = row_y(r as u32);
        s.el("text")
            .class("lbl")
            .n("x", x0 - 6.0)
            .n("y", y + row_h / 2.0 + 4.0)
            .a("text-anchor", "end")
            .text(row.label.clone())
            .end();
    }

    // Time axis (top and bottom) and grid.
    let ticks = svg::ticks(from, to, ((x1 - x0) / 90.0).max(2.0) as usize);
    s.el("g").class("axis").open();
    for &t in &ticks {
        let x = x0 + (t - from) * scale;
        s.el("line").class("grid").n("x1", x).n("y1", top).n("x2", x).n("y2", chart_bottom).end();
        let label = svg::fmt_num(t);
        s.el("text").class("tick").n("x", x).n("y", top - 5.0).a("text-anchor", "middle").text(label.clone()).end();
        s.el("text").class("tick").n("x", x).n("y", chart_bottom + 13.0).a("text-anchor", "middle").text(label).end();
    }
    s.el("text")
        .class("tick")
        .n("x", x1)
        .n("y", chart_bottom + 13.0 + 14.0)
        .a("text-anchor", "end")
        .text(format!("time, s (window {}–{} s of {} s)", svg::fmt_num(from), svg::fmt_num(to), secs(c.stats.t_end)))
        .end();
    s.close();

    // Bars.
    s.el("g").class("bars").open();
    let visible = |b: &&Bar| (b.t1 > from && b.t0 < to) || (b.t0 == b.t1 && b.t0 >= from && b.t0 <= to);
    let mut order: Vec<&Bar> = c.bars.iter().filter(visible).collect();
    // Carry strips on top of the robots' action bars; moves below.
    order.sort_by_key(|b| match b.kind {
        BarKind::Move => 0,
        BarKind::Carry => 2,
        _ => 1,
    });
    let mut wstr = String::new();
    for b in order {
        let a = b.t0.max(from);
        let e = b.t1.min(to);
        let x = x0 + (a - from) * scale;
        let w = ((e - a) * scale).max(0.8);
        let y = row_y(b.row);
        let (bx, by, bh) = match (c.rows[b.row as usize].kind, b.kind) {
            (RowKind::Module(_), _) => (x, y + 2.0, row_h - 4.0),
            (RowKind::Arm { .. }, BarKind::Carry) => (x, y + row_h - 5.0, 3.0),
            (RowKind::Arm { .. }, _) => (x, y + 2.0, b.span as f64 * row_h - 8.0),
        };
        wstr.clear();
        if b.wafer != 0 {
            let _ = write!(wstr, "{}", b.wafer);
        }
        s.el("rect")
            .class(&format!("bar {}", b.kind.class()))
            .n("x", bx)
            .n("y", by)
            .n("width", w)
            .n("height", bh)
            .a_opt("data-w", if b.wafer != 0 { Some(wstr.as_str()) } else { None })
            .title(bar_title(c, b))
            .end();
        if b.kind == BarKind::Process && b.wafer != 0 && w >= 7.0 * wstr.len() as f64 + 4.0 && row_h >= 13.0 {
            s.el("text").class("wl").n("x", bx + 2.5).n("y", by + bh - 3.0).text(wstr.clone()).end();
        }
    }
    s.close();

    if o.stats {
        stats_svg(&mut s, c, 8.0, axis_bottom + 14.0, width);
    }
    s.finish()
}

fn stats_svg(s: &mut Svg, c: &Chart, x: f64, y: f64, width: f64) {
    let st = &c.stats;
    s.el("g").class("stats").open();
    let head = format!(
        "Whole run (0–{} s): {} wafer{}, UPEH {:.1} (wafers × 3600 / horizon {} s)",
        secs(st.t_end),
        st.wafers,
        if st.wafers == 1 { "" } else { "s" },
        st.upeh,
        svg::fmt_num(st.horizon)
    );
    s.el("text").class("grp").n("x", x).n("y", y + 6.0).text(head).end();
    let ty = y + 30.0;
    // Module groups.
    let cols = [0.0, 140.0, 200.0, 330.0, 450.0];
    let heads = ["module group", "modules", "utilisation", "blocking, s", "blocking share"];
    for (cx, h) in cols.iter().zip(heads) {
        s.el("text").class("th").n("x", x + cx).n("y", ty).text(h).end();
    }
    let max_blk = st.groups.iter().map(|g| g.blocking_share).fold(0.0, f64::max).max(1e-9);
    for (k, g) in st.groups.iter().enumerate() {
        let yy = ty + 16.0 * (k as f64 + 1.0);
        s.el("text").class("td").n("x", x).n("y", yy).text(format!("{} {}", g.step, g.name)).end();
        s.el("text")
            .class("td")
            .n("x", x + cols[1] + 30.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(g.modules.to_string())
            .end();
        s.el("rect").class("uback").n("x", x + cols[2]).n("y", yy - 9.0).n("width", 70.0).n("height", 10.0).end();
        s.el("rect")
            .class("ubar")
            .n("x", x + cols[2])
            .n("y", yy - 9.0)
            .n("width", 70.0 * g.utilisation.clamp(0.0, 1.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[2] + 118.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * g.utilisation))
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[3] + 70.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", g.blocking_s))
            .end();
        s.el("rect")
            .class("bbar")
            .n("x", x + cols[4])
            .n("y", yy - 9.0)
            .n("width", (60.0 * g.blocking_share / max_blk).max(0.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[4] + 110.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * g.blocking_share))
            .end();
    }
    // Robots.
    let (rx, ty) = if width >= x + ROBOT_TABLE_X + ROBOT_TABLE_W {
        (x + ROBOT_TABLE_X, ty)
    } else {
        (x, ty + 16.0 * (st.groups.len() as f64 + 2.0))
    };
    let rcols = [0.0, 80.0, 210.0, 300.0, 390.0];
    let rheads = ["robot", "utilisation", "travel, s", "pick/place, s", "transfers"];
    for (cx, h) in rcols.iter().zip(rheads) {
        s.el("text").class("th").n("x", rx + cx).n("y", ty).text(h).end();
    }
    for (k, r) in st.robots.iter().enumerate() {
        let yy = ty + 16.0 * (k as f64 + 1.0);
        s.el("text").class("td").n("x", rx).n("y", yy).text(r.name.clone()).end();
        s.el("rect").class("uback").n("x", rx + rcols[1]).n("y", yy - 9.0).n("width", 70.0).n("height", 10.0).end();
        s.el("rect")
            .class("ubar")
            .n("x", rx + rcols[1])
            .n("y", yy - 9.0)
            .n("width", 70.0 * r.utilisation.clamp(0.0, 1.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[1] + 118.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * r.utilisation))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[2] + 60.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", r.travel_s))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[3] + 70.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", r.handling_s))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[4] + 50.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(r.transfers.to_string())
            .end();
    }
    s.close();
}

/// The chart as a self-contained HTML page (wafer IDs on hover).
pub fn html(c: &Chart, o: &RenderOptions) -> String {
    let title = o.title.clone().unwrap_or_else(|| default_title(c));
    let mut body = String::new();
    page::note(&mut body, "Hover a bar for its wafer and times; every bar of that wafer is highlighted.");
    let mut o2 = o.clone();
    o2.title = Some(title.clone());
    body.push_str(&svg(c, &o2));
    page::html_page(&title, &body)
}

/// Runs `ctoolc gantt`.
pub fn gantt_cmd(input: &std::path::Path, output: Option<&std::path::Path>, o: &RenderOptions) -> i32 {
    let text = match std::fs::read_to_string(input) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", input.display());
            return crate::exit::USAGE;
        }
    };
    let log = match parse_log(&text) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: `{}` is not an event log: {e}", input.display());
            return crate::exit::INVALID;
        }
    };
    if let (Some(to), from) = (o.to, o.from) {
        if to <= from {
            eprintln!("error: --to ({to} s) must be after --from ({from} s)");
            return crate::exit::USAGE;
        }
    }
    let chart = build(&log);
    let text = if page::is_html(output) { html(&chart, o) } else { svg(&chart, o) };
    page::write_output(output, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_names() {
        assert_eq!(group_name(&["Chamber1.1", "Chamber1.2"]), "Chamber1.*");
        assert_eq!(group_name(&["UnitE.1", "UnitE.10"]), "UnitE.1*");
        assert_eq!(group_name(&["AL"]), "AL");
        assert_eq!(group_name(&["A", "B"]), "A .. B");
    }

    #[test]
    fn reentrant_steps_share_rows() {
        let text = r#"{"format":"ctool-log/1","tool":"re","horizon":10,"modules":[{"name":"LP","kind":"loadport"},{"name":"X.1","kind":"module"},{"name":"X.2","kind":"module"},{"name":"Y","kind":"module"},{"name":"Z","kind":"module"}],"robots":[{"name":"R","arms":2}],"recipe":[[0],[1,2],[3],[1,2],[0]]}"#;
        let c = build(&parse_log(text).unwrap());
        let heads: Vec<(&str, &str, u32)> =
            c.groups.iter().map(|g| (g.heading.as_str(), g.name.as_str(), g.rows)).collect();
        assert_eq!(heads, [("step 2, 4", "X.*", 2), ("step 3", "Y", 1), ("no step", "Z", 1), ("R", "", 2)]);
        assert_eq!(c.module_rows, 4);
        // Both visits count in the step statistics.
        assert_eq!(c.stats.groups.iter().map(|g| g.step).collect::<Vec<_>>(), [2, 3, 4]);
        assert_eq!(handling_time(&parse_log(text).unwrap()), 0.0);
    }
}
