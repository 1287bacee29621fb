//! One module per command; each has its clap `Args` and
//! `run(args, &Ctx) -> Result<ExitCode, CliError>`. They print their
//! reports to stdout; errors go back to `main`, which prints them.

pub mod bench;
pub mod check;
pub mod compile;
pub mod eval;
pub mod fmt;
pub mod gantt;
pub mod import;
pub mod lsp;
pub mod plot;
pub mod replay;
pub mod report;
pub mod simulate;
pub mod suite;
pub mod train;

use crate::render::Style;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// What every command gets besides its arguments.
#[derive(Clone, Copy, Debug)]
pub struct Ctx {
    /// How to render diagnostics.
    pub style: Style,
}

/// Runs `f` with a sub-step counter and, on a terminal, a progress bar with
/// an ETA drawn from it once the run has taken more than a second.
/// `total` is the expected number of sub-steps (unknown when event-driven).
pub fn with_progress<R>(total: Option<u64>, label: &str, f: impl FnOnce(&AtomicU64) -> R) -> R {
    let counter = AtomicU64::new(0);
    if !std::io::stderr().is_terminal() {
        return f(&counter);
    }
    let done = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (counter, done) = (&counter, &done);
        s.spawn(move || {
            let start = Instant::now();
            let mut bar: Option<indicatif::ProgressBar> = None;
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                if bar.is_none() && start.elapsed() > Duration::from_secs(1) {
                    let pb = match total {
                        Some(t) => indicatif::ProgressBar::new(t).with_style(
                            indicatif::ProgressStyle::with_template(
                                "{msg} [{bar:30}] {human_pos}/{human_len} sub-steps, ETA {eta}",
                            )
                            .expect("valid template")
                            .progress_chars("=> "),
                        ),
                        None => indicatif::ProgressBar::new_spinner().with_style(
                            indicatif::ProgressStyle::with_template("{msg} {spinner} {human_pos} sub-steps")
                                .expect("valid template"),
                        ),
                    };
                    pb.set_message(label.to_string());
                    bar = Some(pb);
                }
                if let Some(pb) = &bar {
                    pb.set_position(counter.load(Ordering::Relaxed));
                }
            }
            if let Some(pb) = bar {
                pb.finish_and_clear();
            }
        });
        let r = f(counter);
        done.store(true, Ordering::Relaxed);
        r
    })
}
