//! The time and memory budget of one analysis (or one `--suggest`): every
//! search loop asks [`over`] now and then, and stops when the analysis has
//! run past its wall time or a search structure past its share of the
//! memory. The first reason is kept ([`reason`]) and the analysis ends with
//! "not proved within budget: ...". Kept per thread, so that nested calls
//! (the analyses `--suggest` runs) share the budget of the outermost.

use std::cell::RefCell;
use std::time::{Duration, Instant};

/// Time and memory the deadlock analysis may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    /// Wall time.
    pub time: Duration,
    /// Memory, bytes (of the search structures: states, edges, parents).
    pub memory: usize,
}

impl Default for Budget {
    /// 10 s and 1 GiB.
    fn default() -> Self {
        Budget { time: Duration::from_secs(10), memory: 1 << 30 }
    }
}

impl Budget {
    /// No limit (tests that cross-check engines).
    pub const UNLIMITED: Budget = Budget { time: Duration::MAX, memory: usize::MAX };
}

struct Meter {
    start: Instant,
    budget: Budget,
    exhausted: Option<String>,
}

thread_local! {
    static METER: RefCell<Option<Meter>> = const { RefCell::new(None) };
}

/// While alive, the thread's searches are metered against a budget; the
/// outermost guard owns it (inner ones leave it as it is).
pub struct Guard {
    outer: bool,
}

impl Drop for Guard {
    fn drop(&mut self) {
        if self.outer {
            METER.with(|m| *m.borrow_mut() = None);
        }
    }
}

/// Starts metering `budget` on this thread (unless a budget is already
/// running: nested analyses share it).
pub fn start(budget: Budget) -> Guard {
    METER.with(|m| {
        let mut m = m.borrow_mut();
        if m.is_some() {
            Guard { outer: false }
        } else {
            *m = Some(Meter { start: Instant::now(), budget, exhausted: None });
            Guard { outer: true }
        }
    })
}

/// Share of the memory budget one search structure may take: several are
/// alive at once (the two-phase and atomic graphs, a graph without one
/// pattern, the stuck-wafer product).
const SHARES: usize = 4;

/// Bytes a search structure of `states` states of `len` bytes and `edges`
/// edges takes, counted generously (allocation and hash-table overhead).
pub fn bytes(states: usize, len: usize, edges: usize) -> usize {
    states.saturating_mul(len.saturating_add(96)).saturating_add(edges.saturating_mul(32))
}

/// True when the budget is spent: the wall time has passed, or `bytes` (of
/// the caller's structure) is over its share of the memory. Sticky: once
/// true, true for the rest of the analysis. Without a running budget, false.
pub fn over(bytes: usize, what: &str) -> bool {
    METER.with(|m| {
        let mut m = m.borrow_mut();
        let Some(meter) = m.as_mut() else { return false };
        if meter.exhausted.is_some() {
            return true;
        }
        let elapsed = meter.start.elapsed();
        if elapsed >= meter.budget.time {
            meter.exhausted =
                Some(format!("the {what} ran past the time budget of {:.1} s", meter.budget.time.as_secs_f64()));
            return true;
        }
        if bytes > meter.budget.memory / SHARES {
            meter.exhausted = Some(format!(
                "the {what} would need more than {} MiB, past its share of the memory budget of {} MiB",
                bytes >> 20,
                meter.budget.memory >> 20
            ));
            return true;
        }
        false
    })
}

/// Why the budget ran out, if it did.
pub fn reason() -> Option<String> {
    METER.with(|m| m.borrow().as_ref().and_then(|m| m.exhausted.clone()))
}
