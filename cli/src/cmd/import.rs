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
            write_output(a.output.as_deref(), &imported.text)?;
            Ok(ExitCode::SUCCESS)
        }
        Err(d) => {
            eprint!("{}", render_all(&d, &name, &src, ctx.style));
            Err(CliError::Spec { name, count: d.error_count() })
        }
    }
}
