//! `ctoolc plot`: training curves of run folders.

use super::Ctx;
use crate::error::CliError;
use clap::ValueEnum;
use std::path::PathBuf;
use std::process::ExitCode;

/// The spread drawn over seeds.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BandArg {
    /// Minimum to maximum.
    MinMax,
    /// Mean ± one standard deviation.
    Sd,
}

/// Plot training curves of runs (runs/NAME/metrics.csv, eval.csv).
///
/// Several run folders are seeds of one experiment: their mean is drawn
/// with the spread as a band. A folder of run folders is one experiment;
/// several such folders are compared.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// Run folders.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Output: `.svg` or `.html`; stdout (SVG) without.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Spread over seeds: min-max or sd (mean ± one standard deviation).
    #[arg(long, value_enum, default_value_t = BandArg::MinMax)]
    pub band: BandArg,
    /// Rolling mean over this many updates.
    #[arg(long, default_value_t = 1)]
    pub smooth: usize,
}

/// Runs `plot`.
pub fn run(a: Args, _ctx: &Ctx) -> Result<ExitCode, CliError> {
    let band = match a.band {
        BandArg::MinMax => crate::plot::Band::MinMax,
        BandArg::Sd => crate::plot::Band::Sd,
    };
    let o = crate::plot::PlotOptions { band, smooth: a.smooth, ..Default::default() };
    let exps = crate::plot::experiments(&a.runs)?;
    let svg = crate::plot::plot_svg(&exps, &o);
    let out = a.output.as_deref();
    let text = if crate::page::is_html(out) {
        let title = o.title.clone().unwrap_or_else(|| "Training curves".into());
        crate::page::html_page(&title, &svg)
    } else {
        svg
    };
    crate::error::write_output(out, &text)?;
    Ok(ExitCode::SUCCESS)
}
