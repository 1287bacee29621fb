//! `ctoolc gantt`: the Gantt chart of an event log.

use super::Ctx;
use crate::error::CliError;
use std::path::PathBuf;
use std::process::ExitCode;

/// Draw the Gantt chart of an event log (`simulate --log`) as SVG or HTML.
///
/// One row per module (grouped by recipe step) and per robot arm; bars
/// for processing, finished-and-waiting (blocking), travel, pick/place.
/// Under the chart: UPEH, utilisation and blocking time of the whole run.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The event log (ctool-log/1 JSON lines).
    pub log: PathBuf,
    /// Output: `.svg` or `.html` (self-contained); stdout (SVG) without.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Window start, s.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub from: f64,
    /// Window end, s (default: --from + 600 s).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Width in pixels.
    #[arg(long, default_value_t = 1400.0, allow_negative_numbers = true)]
    pub width: f64,
}

/// Runs `gantt`.
pub fn run(a: Args, _ctx: &Ctx) -> Result<ExitCode, CliError> {
    let o = crate::gantt::RenderOptions { from: a.from, to: a.to, width: a.width, ..Default::default() };
    Ok(ExitCode::from(crate::gantt::gantt_cmd(&a.log, a.output.as_deref(), &o) as u8))
}
