//! `ctoolc fmt`: the canonical layout of specs (comments kept).

use super::Ctx;
use crate::error::{exit, read_text, CliError};
use std::path::PathBuf;
use std::process::ExitCode;

/// Format specs in the canonical style (comments are kept).
///
/// Prints the formatted text, or rewrites the files with --write, or
/// only reports files that are not formatted with --check (exit 1).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The `.ctool` files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Rewrite the files in place.
    #[arg(long, conflicts_with = "check")]
    pub write: bool,
    /// Only list the files that are not formatted (exit 1 if any).
    #[arg(long)]
    pub check: bool,
}

/// Runs `fmt`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let mut code = exit::OK;
    for path in &a.files {
        let src = read_text(path)?;
        let name = path.display().to_string();
        let file = match ctool_grammar::parse(&src) {
            Ok(f) => f,
            Err(d) => {
                eprint!("{}", crate::render::render_all(&d, &name, &src, ctx.style));
                code = exit::INVALID;
                continue;
            }
        };
        let formatted = ctool_grammar::format(&file, &src);
        if a.check {
            if formatted != src {
                crate::outln!("{name}: not formatted");
                code = exit::INVALID;
            }
        } else if a.write {
            if formatted != src {
                std::fs::write(path, &formatted).map_err(|e| CliError::write(path, e))?;
            }
        } else {
            crate::out!("{formatted}");
        }
    }
    Ok(ExitCode::from(code))
}
