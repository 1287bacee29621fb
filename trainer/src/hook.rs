//! A pause point for the crash tests (`cli/tests/crash.rs`). With
//! `CTOOL_TEST_PAUSE=POINT:N` in the environment, the N-th passage (1-based,
//! counted from the start of the process) through the named point prints
//! `ctool-test: paused at POINT N` on stderr and waits there until `stop` is
//! raised (Ctrl-C, SIGTERM) or the process is killed. A test can so SIGKILL a
//! run inside a checkpoint write or an evaluation, windows too short to hit by
//! timing. Unset (always, outside the tests) a point costs one atomic load.
//!
//! The points, in the order a run passes them:
//!
//! | point | where |
//! |---|---|
//! | `update` | before each update (rollout and PPO epochs) |
//! | `metrics` | between the `metrics.csv` row and the `metrics.jsonl` row of an update |
//! | `eval` | a periodic evaluation done, its `eval.csv` row not yet written |
//! | `eval-row` | its row written, the best policy not yet saved |
//! | `best-weights`, `ckpt-weights` | the weights written to the temporary file, not yet renamed |
//! | `best-sidecar`, `ckpt-sidecar` | the weights in place, the sidecar in its temporary file |
//! | `prune` | an old checkpoint's sidecar removed, its weights not yet |
//! | `resume` | a resumed run, between rewriting `metrics.csv` and `metrics.jsonl` |

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};

/// The environment variable.
pub const VAR: &str = "CTOOL_TEST_PAUSE";

fn target() -> &'static Option<(String, u64)> {
    static T: OnceLock<Option<(String, u64)>> = OnceLock::new();
    T.get_or_init(|| {
        let v = std::env::var(VAR).ok()?;
        let (p, n) = v.rsplit_once(':')?;
        Some((p.to_string(), n.parse().ok()?))
    })
}

/// Passes the named point (see the module documentation).
pub fn point(name: &str, stop: Option<&AtomicBool>) {
    let Some((p, n)) = target() else { return };
    if p != name {
        return;
    }
    static COUNT: Mutex<u64> = Mutex::new(0);
    let k = {
        let mut c = COUNT.lock().unwrap_or_else(|e| e.into_inner());
        *c += 1;
        *c
    };
    if k != *n {
        return;
    }
    eprintln!("ctool-test: paused at {name} {k}");
    while !stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}
