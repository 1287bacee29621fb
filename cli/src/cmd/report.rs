//! `ctoolc report`: one self-contained HTML page about a run folder.

use super::Ctx;
use crate::args::{Defaults, EpisodeArgs};
use crate::error::CliError;
use std::path::PathBuf;
use std::process::ExitCode;

/// Write a self-contained HTML report of a run folder: spec, ceiling,
/// evaluation against the baselines, training curves, Gantt charts.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The run folder (holds spec.ctool; metrics.csv, eval.csv optional).
    pub run: PathBuf,
    /// Output HTML file; stdout without.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Episodes.
    #[command(flatten)]
    pub episodes: EpisodeArgs,
    /// A baseline to evaluate beside the run (repeatable; any `--policy`
    /// name of `simulate`, e.g. `rollout:base=lookahead,h=120,n=4`)
    /// [default: random, greedy, lookahead, paper-track]
    #[arg(long = "baseline")]
    pub baselines: Vec<String>,
    /// Gantt window start, s.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub from: f64,
    /// Gantt window end, s (default: --from + 600 s).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
}

/// Runs `report`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    // A run folder is evaluated under its own evaluation protocol by default.
    let spec = crate::run_folder::spec(&a.run, ctx.style)?;
    let defaults = match crate::run_folder::policy(&a.run, &spec.program) {
        Ok(l) => {
            let (dt, horizon) = l.eval_protocol();
            Defaults::Run { dt, horizon }
        }
        Err(_) => spec.run,
    };
    let p = a.episodes.resolve(defaults)?.protocol;
    a.episodes.check_cost(&p, &spec.program)?;
    let mut o = crate::report::ReportOptions {
        seeds: p.episodes,
        seed: p.first_seed,
        dt: p.dt,
        horizon: p.horizon,
        rng: p.rng,
        from: a.from,
        to: a.to,
        ..Default::default()
    };
    if !a.baselines.is_empty() {
        o.baselines = a.baselines.clone();
    }
    let trained = crate::report::trained_policy(&a.run, &spec.program)
        .map_err(|e| CliError::Input(format!("cannot load the trained policy of `{}`: {e}", a.run.display())))?;
    let page = crate::report::build_report(&a.run, &spec, &o, trained)?;
    crate::error::write_output(a.output.as_deref(), &page)?;
    Ok(ExitCode::SUCCESS)
}
