//! The chart model of an event log: rows (modules grouped by the recipe step
//! they first serve, then one row per robot arm), the bars drawn from the
//! events, and the statistics of the whole run.

use ctool_runtime::log::{Cmd, EventKind, Header, Log};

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
    /// A module being cleaned (`clean every N wafers for T`); in the legend
    /// only of charts that have one.
    Clean,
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
            BarKind::Clean => "clean",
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
            BarKind::Clean => "cleaning",
        }
    }
}

/// No event (in [`Bar::src`]).
pub const NO_EVENT: u32 = u32::MAX;

/// A module's bar from `t0` for `duration` (processing, pumping back or
/// cleaning), cut at the chart's end `t_end`; `n` is its event.
#[allow(clippy::too_many_arguments)]
fn module_bar(row: u32, module: u32, wafer: u32, kind: BarKind, t0: f64, duration: f64, t_end: f64, n: u32) -> Bar {
    Bar {
        row,
        span: 1,
        t0,
        t1: (t0 + duration).min(t_end),
        kind,
        wafer,
        module,
        src: [n, NO_EVENT, NO_EVENT],
        open: t0 + duration > t_end,
        initial: false,
        command: None,
    }
}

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

/// A wafer that waited past its module's residency limit: a marker on the
/// module's row at the moment it passed the limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// The module's row.
    pub row: u32,
    /// When the limit passed, s.
    pub t: f64,
    /// The wafer.
    pub wafer: u32,
    /// How long it had waited, s.
    pub waited: f64,
    /// It was scrapped.
    pub scrapped: bool,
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
    /// Residency violations, in log order.
    pub violations: Vec<Violation>,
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
    let mut violations = Vec::new();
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
                let kind = if wafer == 0 { BarKind::Pump } else { BarKind::Process };
                if duration > 0.0 {
                    bars.push(module_bar(module_row[m], module, wafer, kind, e.t, duration, t_end, n));
                }
                if wafer != 0 {
                    occupant[m] = Some((wafer, e.t + duration, n));
                }
            }
            EventKind::Done { wafer } => last_done = Some((wafer, e.i, n)),
            EventKind::Clean { module, duration } if duration > 0.0 => {
                bars.push(module_bar(module_row[module as usize], module, 0, BarKind::Clean, e.t, duration, t_end, n))
            }
            EventKind::Residency { module, wafer, waited, scrapped } => {
                if let Some(&row) = module_row.get(module as usize) {
                    violations.push(Violation { row, t: e.t, wafer, waited, scrapped });
                }
            }
            // Not drawn: the scrapped wafer's return is an ordinary place.
            EventKind::Scrap { .. } | EventKind::Clean { .. } => {}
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
    Chart { header: log.header.clone(), handling, rows, module_rows, groups, bars, violations, stats }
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
            BarKind::Process | BarKind::Pump | BarKind::Clean => busy[b.module as usize] += d,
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

#[cfg(test)]
mod tests {
    use super::*;
    use ctool_runtime::log::parse as parse_log;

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
