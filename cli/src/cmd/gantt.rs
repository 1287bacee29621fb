//! `ctoolc gantt`: the Gantt chart ([`crate::chart`]) of an event log, as
//! SVG, or as a self-contained HTML page when the output ends in `.html`.

use super::Ctx;
use crate::chart;
use crate::error::{read_text, write_output, CliError};
use crate::page;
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
    if let Some(out) = &a.output {
        let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "svg" | "html") {
            return Err(CliError::Usage(format!(
                "`{}`: the chart is written as `.svg` or `.html`, not `.{ext}`",
                out.display()
            )));
        }
    }
    if !(a.width.is_finite() && (200.0..=100_000.0).contains(&a.width)) {
        return Err(CliError::Usage(format!("--width must be 200 to 100000 pixels, not {}", a.width)));
    }
    if !(a.from.is_finite() && a.from >= 0.0) {
        return Err(CliError::Usage(format!("--from must be a time >= 0 s, not {}", a.from)));
    }
    let o = chart::RenderOptions { from: a.from, to: a.to, width: a.width, ..Default::default() };
    let text = read_text(&a.log)?;
    let log = ctool_runtime::log::parse(&text)
        .map_err(|e| CliError::Input(format!("`{}` is not an event log: {e}", a.log.display())))?;
    if let Some(to) = o.to {
        if to <= o.from {
            return Err(CliError::Usage(format!("--to ({to} s) must be after --from ({} s)", o.from)));
        }
    }
    let end = log.footer.as_ref().map(|f| f.time).or_else(|| log.events.last().map(|e| e.t)).unwrap_or(0.0);
    if o.from >= end && end > 0.0 {
        return Err(CliError::Usage(format!(
            "--from {} s is past the end of the log (t = {end} s); choose a window inside it",
            o.from
        )));
    }
    let chart = chart::build(&log);
    let out = a.output.as_deref();
    let text = if page::is_html(out) { chart::html(&chart, &o) } else { chart::svg(&chart, &o) };
    write_output(out, &text)?;
    Ok(ExitCode::SUCCESS)
}
