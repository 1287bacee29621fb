//! Observations. The `reference` layout is the reference's vector exactly
//! (semantics §6): 8 values per module row, 20 per robot row, the time, each
//! rounded to 4 decimals as numpy does (`rint(x * 1e4) / 1e4`).

use crate::state::State;
use ctool_program::Command;
use ctool_program::Program;
use serde::{Deserialize, Serialize};

/// Which observation layout an environment produces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsKind {
    /// The reference vector, bit for bit (time value `round(t / 10, 2)`).
    #[default]
    Reference,
    /// The reference vector with the time value replaced by the time left in
    /// the episode as a fraction of its length (1 at reset, 0 at the end), so
    /// it stays in [0, 1] whatever the horizon.
    TimeLeft,
}

impl ObsKind {
    /// Parses `reference` / `time-left`.
    pub fn parse(s: &str) -> Option<ObsKind> {
        match s {
            "reference" => Some(ObsKind::Reference),
            "time-left" | "time_left" => Some(ObsKind::TimeLeft),
            _ => None,
        }
    }
}

/// Length of the observation of `p` in layout `kind`.
pub fn len(p: &Program, _kind: ObsKind) -> usize {
    p.observation.len as usize
}

#[inline]
fn r4(x: f64) -> f64 {
    (x * 10000.0).round_ties_even() / 10000.0
}

/// Python's `round(x, 2)` (correctly rounded): the fast product rounding is
/// exact except within a hair of a tie, where the decimal path decides.
fn py_round2(x: f64) -> f64 {
    let y = x * 100.0;
    let f = y - y.floor();
    if (f - 0.5).abs() < 1e-6 {
        ctool_program::py_round(x, 2)
    } else {
        y.round_ties_even() / 100.0
    }
}

/// Writes the observation of state `s` of program `p` in layout `kind`
/// into `o` (of length [`len`]); `horizon` is the episode length (the
/// `time-left` value). Padding rows are never written: they stay zero.
pub fn write(p: &Program, s: &State, kind: ObsKind, horizon: f64, o: &mut [f64]) {
    let lay = &p.observation;
    let ts = lay.time_scale;
    let ws = lay.waypoint_scale;
    let ps = lay.position_scale;
    let ids = lay.wafer_id_scale;
    let lp = p.loadport.index();
    let bool01 = |b: bool| if b { 1.0 } else { 0.0 };
    for (m, ms) in s.modules.iter().enumerate() {
        let row = &mut o[m * 8..m * 8 + 8];
        let pos = p.modules[m].position;
        if m == lp {
            row[0] = 0.0;
            row[1] = if s.before > 0 { r4(ws) } else { 0.0 };
            row[2] = bool01(s.before > 0);
            row[3] = bool01(s.before + s.after < p.wafers);
            row[4] = r4((p.wafers - s.before + 1) as f64 * ids);
        } else {
            row[0] = r4(ms.remaining * ts);
            row[1] = r4(ms.slot.step as f64 * ws);
            let idle = ms.remaining == 0.0;
            row[2] = bool01(ms.slot.full() && idle);
            row[3] = bool01(!ms.slot.full() && idle);
            row[4] = r4(ms.slot.wafer as f64 * ids);
        }
        row[5] = r4(pos[0] * ps);
        row[6] = r4(pos[1] * ps);
        row[7] = r4(pos[2] * ps);
    }
    let base = lay.robot_offset as usize;
    for (r, rs) in s.robots.iter().enumerate() {
        let row = &mut o[base + r * 20..base + r * 20 + 20];
        let arms = p.robots[r].arms as usize;
        row[0] = bool01(rs.selected);
        row[1] = r4(rs.remaining * ts);
        let cmd = rs.action.map_or(Command::NoOp, |a| a.command);
        row[2] = bool01(cmd == Command::NoOp);
        row[3] = bool01(cmd == Command::Pick);
        row[4] = bool01(cmd == Command::Place);
        row[5] = bool01(cmd == Command::Move);
        match rs.action {
            Some(a) => {
                let q = p.module(a.target).position;
                row[6] = r4(q[0] * ps);
                row[7] = r4(q[1] * ps);
                row[8] = r4(q[2] * ps);
            }
            None => {
                row[6] = 0.0;
                row[7] = 0.0;
                row[8] = 0.0;
            }
        }
        row[9] = r4(rs.pos[0] * ps);
        row[10] = r4(rs.pos[1] * ps);
        row[11] = r4(rs.pos[2] * ps);
        let idle = rs.remaining == 0.0;
        for i in 0..2 {
            let real = i < arms;
            let slot = rs.arms[i];
            row[12 + i] = bool01(real && idle && !slot.full());
            row[14 + i] = bool01(real && idle && slot.full());
            row[16 + i] = r4(slot.step as f64 * ws);
            row[18 + i] = r4(slot.wafer as f64 * ids);
        }
    }
    let t = lay.time_offset as usize;
    o[t] = match kind {
        ObsKind::Reference => r4(py_round2(s.time / 10.0)),
        ObsKind::TimeLeft => r4(((horizon - s.time) / horizon).clamp(0.0, 1.0)),
    };
}
