//! `ctoolc import`: a reference simulator config as a `.ctool` spec.

use super::Ctx;
use crate::error::{read_text, write_output, CliError};
use crate::render::render_all;
use std::path::PathBuf;
use std::process::ExitCode;

/// Convert a reference simulator JSON config into a `.ctool` spec.
///
/// Names, order, numbers and settings are preserved; the result is
/// checked before it is written.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The reference JSON file (e.g. radial_type/simulator.json).
    pub file: PathBuf,
    /// Write the spec to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `import`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let src = read_text(&a.file)?;
    let name = a.file.display().to_string();
    match ctool_compiler::import::import_json_file(&src, &name) {
        Ok(imported) => {
            if !imported.warnings.is_empty() {
                eprint!("{}", render_all(&imported.warnings, &name, &src, ctx.style));
            }
            // The text is written even when it does not pass `check`, so
            // that it can be fixed (a missing deadlock pattern, say).
            write_output(a.output.as_deref(), &imported.text)?;
            if imported.check_errors.is_empty() {
                return Ok(ExitCode::SUCCESS);
            }
            eprint!("{}", render_all(&imported.check_errors, &name, &src, ctx.style));
            let to = a.output.as_ref().map_or("stdout".to_string(), |o| format!("`{}`", o.display()));
            eprintln!(
                "{name}: the imported spec does not pass `ctoolc check`; it was written to {to} so that it can be fixed"
            );
            Err(CliError::Spec { name, count: imported.check_errors.error_count() })
        }
        Err(d) => {
            eprint!("{}", render_all(&d, &name, &src, ctx.style));
            Err(CliError::Spec { name, count: d.error_count() })
        }
    }
}
