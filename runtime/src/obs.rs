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

/// `rint`: round half to even, as `f64::round_ties_even`, without the libm
/// call (a quarter of the simulator's instructions went to it). Adding
/// 1.5 * 2^52 rounds to an integer in the default rounding mode for
/// |y| < 2^51; the sign is copied back so that -0.3 gives -0.0 as rint does.
#[inline]
pub fn rint(y: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    if y.abs() < 2_251_799_813_685_248.0 {
        ((y + MAGIC) - MAGIC).copysign(y)
    } else {
        y.round_ties_even()
    }
}

/// numpy's `round(x, 4)`: `rint(x * 1e4) / 1e4`.
#[inline]
fn r4(x: f64) -> f64 {
    rint(x * 10000.0) / 10000.0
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

/// Writes the values that never change into `o` (of length [`len`]): the
/// module positions (values 5..8 of each module row). [`write`] leaves them
/// as they are; padding rows stay zero.
pub fn write_static(p: &Program, o: &mut [f64]) {
    let ps = p.observation.position_scale;
    for (m, md) in p.modules.iter().enumerate() {
        let row = &mut o[m * 8..m * 8 + 8];
        for i in 0..3 {
            row[5 + i] = r4(md.position[i] * ps);
        }
    }
}

/// Writes the observation of state `s` of program `p` in layout `kind`
/// into `o`, which [`write_static`] has prepared; `horizon` is the episode
/// length (the `time-left` value).
pub fn write(p: &Program, s: &State, kind: ObsKind, horizon: f64, o: &mut [f64]) {
    let lay = &p.observation;
    let ts = lay.time_scale;
    let ws = lay.waypoint_scale;
    let ps = lay.position_scale;
    let ids = lay.wafer_id_scale;
    let lp = p.loadport.index();
    let bool01 = |b: bool| if b { 1.0 } else { 0.0 };
    for (m, ms) in s.modules.iter().enumerate() {
        let row = &mut o[m * 8..m * 8 + 5];
        if m == lp {
            row[0] = 0.0;
            row[1] = if s.before > 0 { r4(ws) } else { 0.0 };
            row[2] = bool01(s.before > 0);
            row[3] = bool01(s.before + s.after + s.scrapped < p.wafers);
            row[4] = r4((p.wafers - s.before + 1) as f64 * ids);
        } else {
            row[0] = r4(ms.remaining * ts);
            row[1] = r4(ms.slot.step as f64 * ws);
            let idle = ms.remaining == 0.0;
            row[2] = bool01(ms.slot.full() && idle);
            row[3] = bool01(!ms.slot.full() && idle);
            row[4] = r4(ms.slot.wafer as f64 * ids);
        }
    }
    let base = lay.robot_offset as usize;
    for (r, rs) in s.robots.iter().enumerate() {
        // The target's position is its module row's (static) position.
        let target = rs.action.map(|a| {
            let t = a.target.index() * 8 + 5;
            [o[t], o[t + 1], o[t + 2]]
        });
        let row = &mut o[base + r * 20..base + r * 20 + 20];
        let arms = p.robots[r].arms as usize;
        row[0] = bool01(rs.selected);
        row[1] = r4(rs.remaining * ts);
        let cmd = rs.action.map_or(Command::NoOp, |a| a.command);
        row[2] = bool01(cmd == Command::NoOp);
        row[3] = bool01(cmd == Command::Pick);
        row[4] = bool01(cmd == Command::Place);
        row[5] = bool01(cmd == Command::Move);
        row[6..9].copy_from_slice(&target.unwrap_or([0.0; 3]));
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
    // Residency: the time left before the limit as a fraction of it, for a
    // finished wafer waiting (0 once passed); 1 for a module with a limit
    // and no waiting wafer, 0 for one without a limit.
    if let Some(off) = lay.residency_offset {
        for (m, (ms, md)) in s.modules.iter().zip(&p.modules).enumerate() {
            o[off as usize + m] = match md.residency {
                Some(r) if ms.slot.full() && ms.remaining == 0.0 => {
                    r4(((r.limit - ms.pending) / r.limit).clamp(0.0, 1.0))
                }
                Some(_) => 1.0,
                None => 0.0,
            };
        }
    }
    // Cleaning: how much of its cleaning interval each module has used.
    if let Some(off) = lay.clean_offset {
        for (m, (ms, md)) in s.modules.iter().zip(&p.modules).enumerate() {
            o[off as usize + m] = md.clean.map_or(0.0, |c| r4(ms.since_clean as f64 / c.every as f64));
        }
    }
    // Wafer types: each module's wafer, then each robot's two arms, as
    // (type + 1) / types; 0 when empty.
    if let Some(off) = lay.type_offset {
        let off = off as usize;
        let n = p.types.len() as f64;
        let ty = |slot: &crate::state::Slot| {
            if slot.full() {
                r4((p.step_type(slot.step) + 1) as f64 / n)
            } else {
                0.0
            }
        };
        for (m, ms) in s.modules.iter().enumerate() {
            o[off + m] = if m == p.loadport.index() { 0.0 } else { ty(&ms.slot) };
        }
        let arms = off + lay.unit_rows as usize;
        for (r, rs) in s.robots.iter().enumerate() {
            for i in 0..2 {
                o[arms + 2 * r + i] = ty(&rs.arms[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::rint;

    #[test]
    fn rint_is_round_half_to_even() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let check = |y: f64| assert_eq!(rint(y).to_bits(), y.round_ties_even().to_bits(), "{y:e}");
        for y in [0.0, -0.0, 0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 4503599627370495.5, 1e300, -1e300] {
            check(y);
        }
        for _ in 0..1_000_000 {
            let r = next();
            // Halves, small values with many fractional bits, any bit pattern.
            check((r % 20_000_001) as f64 / 2.0 - 5_000_000.0);
            check(((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e7);
            let y = f64::from_bits(r);
            if y.is_finite() {
                check(y);
            }
        }
    }
}
