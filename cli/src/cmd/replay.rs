//! `ctoolc replay`: a reference trace fed through the simulator, every
//! recorded value compared.

use super::Ctx;
use crate::error::{read_text, CliError};
use crate::spec::{Checks, Spec};
use ctool_runtime::trace::{replay, Tolerance, Trace};
use std::path::PathBuf;
use std::process::ExitCode;

/// Replay a reference trace and compare every sub-step.
///
/// Prints `identical` (exit 0) or the first sub-step where the mask,
/// done count, distance, observation or reward differ (exit 1).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The spec (`.ctool`, or the reference `.json`).
    pub spec: PathBuf,
    /// The trace (ctool-reference-trace/1 JSON lines).
    pub trace: PathBuf,
}

/// Runs `replay`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    // The reference's own configurations may deadlock; a replay reproduces
    // them as they are.
    let spec = Spec::load_with(&a.spec, ctx.style, Checks::NoDeadlock)?;
    let text = read_text(&a.trace)?;
    let trace = Trace::parse(&text)
        .map_err(|e| CliError::Input(format!("`{}` is not a reference trace: {e}", a.trace.display())))?;
    match replay(spec.program.clone(), &trace, Tolerance::default()) {
        Ok(n) => {
            println!("identical ({n} sub-steps, {} wafers, t = {} s)", trace.footer.done, trace.footer.t_end);
            Ok(ExitCode::SUCCESS)
        }
        Err(m) => {
            println!("{m}");
            Ok(ExitCode::from(crate::error::exit::INVALID))
        }
    }
}
