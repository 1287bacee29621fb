//! `ctoolc compile`: the program JSON, or a readable dump of it.

use super::Ctx;
use crate::args::MasksArg;
use crate::error::{write_output, CliError};
use crate::spec::{Checks, Spec};
use clap::ValueEnum;
use std::path::PathBuf;
use std::process::ExitCode;

/// What `--emit` prints.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Emit {
    /// The action table.
    Actions,
    /// The mask bytecode disassembly.
    Bytecode,
    /// The program as JSON (the default output).
    Program,
    /// The synthesised masks (`deadlock auto`), one state per line.
    Supervisor,
}

/// Compile a spec into a program (the runtime's and trainer's input).
///
/// Without --emit, writes the program as JSON to -o FILE (or stdout).
/// --emit actions|bytecode|program|supervisor prints a readable dump instead.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The `.ctool` file.
    pub file: PathBuf,
    /// What to print: the action table, the mask bytecode disassembly,
    /// or the program as JSON.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// Write the output to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Masks: spec (the spec's patterns, or `deadlock auto` where it says
    /// so) or auto (synthesised, in place of the spec's patterns).
    #[arg(long, value_enum, default_value_t = MasksArg::Spec)]
    pub masks: MasksArg,
}

/// Runs `compile`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let spec = Spec::load_with(&a.file, ctx.style, Checks::Full, a.masks.into())?;
    let p = &spec.compiled.program;
    let text = match a.emit {
        Some(Emit::Actions) => crate::dump::actions(p, &spec.name),
        Some(Emit::Bytecode) => crate::dump::bytecode(p, &spec.name),
        Some(Emit::Program) | None => p.to_json() + "\n",
        Some(Emit::Supervisor) => crate::dump::supervisor(p, &spec.name),
    };
    write_output(a.output.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}
