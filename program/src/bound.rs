//! The throughput bound (docs/analysis.md, "Throughput bound"): an upper
//! bound on the wafers any schedule can return to the load port, in steady
//! state and within a horizon H, computed by the compiler and carried by the
//! program so that the runtime and the command line can evaluate it for any
//! episode length without the compiler.
//!
//! The bound is derived data: it is left out of the program's content hash,
//! so adding it does not change a program's identity.

use serde::{Deserialize, Serialize};

/// One affine bound: `wafers(H) <= intercept + per_second * H' + sum of the
/// credits of the initial wafers that can finish by H'`, with
/// `H' = max(H, valid_from_s)` (the count is non-decreasing in H, so below
/// `valid_from_s` the value there bounds it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundLine {
    /// What it is made of: "LP" (the optimal resource prices) or the one
    /// resource it prices.
    pub label: String,
    /// Wafers per second (the steady-state rate this line allows).
    pub per_second: f64,
    /// Wafers at H = 0 (negative: the time lost to ramp-up and drain).
    pub intercept: f64,
    /// Horizon from which every priced resource's window is non-empty, s.
    pub valid_from_s: f64,
    /// `start full`: per initial wafer that can finish, its earliest finish
    /// time (s) and the wafers it adds beyond the new ones (0..=1).
    pub initial: Vec<[f64; 2]>,
}

impl BoundLine {
    /// The bound of this line at horizon `h` (s), before the caps.
    pub fn at(&self, h: f64) -> f64 {
        let h = h.max(self.valid_from_s);
        let credit: f64 = self.initial.iter().filter(|c| c[0] <= h).map(|c| c[1]).sum();
        self.intercept + self.per_second * h + credit
    }
}

/// A resource of the bound and its use at the steady-state optimum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundResource {
    /// A module, a robot, or a module group as `Name.*`.
    pub name: String,
    /// Fraction of its time the optimum uses (1 = limiting).
    pub utilization: f64,
}

/// An upper bound on the throughput of a tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThroughputBound {
    /// Steady state: the most wafers per hour any schedule sustains.
    pub steady_wafers_per_hour: f64,
    /// The resources at 100 % at the steady-state optimum (positive price).
    pub limiting: Vec<BoundResource>,
    /// The variation v the bound assumes: process times at their minimum
    /// (1 - v) P. An episode with a larger variation is not bounded by it.
    pub variation: f64,
    /// Earliest time a wafer can return to the load port from the start
    /// state, s (no wafer finishes within a shorter horizon).
    pub first_done_s: f64,
    /// Wafers the load port can supply (the count never exceeds it).
    pub wafers: u32,
    /// The affine bounds; the bound is their minimum.
    pub lines: Vec<BoundLine>,
    /// With variation (v > 0): the bound on the *expected* count of any
    /// schedule that does not know the draws to come, over the draws
    /// (docs/analysis.md §9, "The mean bound"). It compares with a mean over episodes, not
    /// with one episode. Its own `mean` is `None`; read it through
    /// [`Self::mean_wafers_within`], which also applies this bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<Box<ThroughputBound>>,
}

impl ThroughputBound {
    /// With variation: the most wafers any schedule that does not know the
    /// draws to come finishes within `h` seconds on average over the draws
    /// (the least of [`Self::mean`]'s lines and this bound's).
    pub fn mean_wafers_within(&self, h: f64) -> Option<f64> {
        self.mean.as_ref().map(|m| m.wafers_within(h).min(self.wafers_within(h)))
    }

    /// [`Self::mean_wafers_within`] as wafers per hour over the horizon.
    pub fn mean_wafers_per_hour_within(&self, h: f64) -> Option<f64> {
        self.mean_wafers_within(h).map(|w| if h <= 0.0 { 0.0 } else { w * 3600.0 / h })
    }

    /// The most wafers any schedule can finish within `h` seconds.
    pub fn wafers_within(&self, h: f64) -> f64 {
        if h < self.first_done_s {
            return 0.0;
        }
        let mut best = self.wafers as f64;
        for l in &self.lines {
            best = best.min(l.at(h));
        }
        best.max(0.0)
    }

    /// [`Self::wafers_within`] as wafers per hour over the horizon.
    pub fn wafers_per_hour_within(&self, h: f64) -> f64 {
        if h <= 0.0 {
            return 0.0;
        }
        self.wafers_within(h) * 3600.0 / h
    }
}
