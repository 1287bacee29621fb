//! Loading a spec: the one validation path every command that takes a
//! spec goes through. A `.ctool` file, or a reference `.json` config
//! imported on the fly, is read, checked and compiled, and the deadlock
//! analysis runs as `ctoolc check` runs it; the warnings are printed once; a
//! spec with errors (a deadlock included) is refused with its diagnostics,
//! so that every command accepts exactly what `check` accepts.

use crate::args::Defaults;
use crate::error::{read_text, CliError};
use crate::render::{render_all, Style};
use ctool_compiler::{Compiled, Masks, Program};
use std::path::Path;
use std::sync::Arc;

/// A checked, compiled spec.
pub struct Spec {
    /// The file as given on the command line.
    pub name: String,
    /// The `.ctool` text (the imported text for a `.json` config).
    pub src: String,
    /// The compiled tool (program, ceiling, resolved tool, warnings).
    pub compiled: Compiled,
    /// The program, shared with the runtime.
    pub program: Arc<Program>,
    /// The values its `run` block writes (each `None` when not written).
    pub run: Defaults,
    /// The deadlock analysis ([`Checks::Full`] only).
    pub analysis: Option<ctool_compiler::deadlock::Analysis>,
}

/// What [`Spec::load_with`] checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Checks {
    /// Everything `check` checks, the deadlock analysis included.
    Full,
    /// Everything but the deadlock analysis: for `replay`, which reproduces
    /// the reference simulator on its own configurations (some of which can
    /// deadlock; the reference has no such analysis).
    NoDeadlock,
}

impl Spec {
    /// Reads, imports (`.json`), checks (as `check` does) and compiles
    /// `path`; prints the diagnostics (warnings too) to stderr.
    pub fn load(path: &Path, style: Style) -> Result<Spec, CliError> {
        Spec::load_with(path, style, Checks::Full, Masks::Spec)
    }

    /// As [`Spec::load`], with the given checks and masks.
    pub fn load_with(path: &Path, style: Style, checks: Checks, masks: Masks) -> Result<Spec, CliError> {
        let name = path.display().to_string();
        let text = read_text(path)?;
        Spec::from_text(name, text, path.extension().is_some_and(|e| e == "json"), style, checks, masks)
    }

    /// As [`Spec::load_with`] for a text already read; `json` says whether it
    /// is a reference config. With [`Masks::Auto`], `src` is the text with
    /// `deadlock auto` in place of its patterns ([`ctool_compiler::with_masks`]).
    pub fn from_text(
        name: String,
        text: String,
        json: bool,
        style: Style,
        checks: Checks,
        masks: Masks,
    ) -> Result<Spec, CliError> {
        // A JSON config is translated, then checked once as a `.ctool` text
        // would be; its diagnostics are moved back onto the JSON.
        let refuse = |d: &ctool_compiler::Diagnostics, on: &str| {
            eprint!("{}", render_all(d, &name, on, style));
            CliError::Spec { name: name.clone(), count: d.error_count() }
        };
        let (src, translation) = if json {
            match ctool_compiler::import::translate_json_file(&text, &name, masks) {
                Ok(t) => {
                    if !t.warnings.is_empty() {
                        eprint!("{}", render_all(&t.warnings, &name, &text, style));
                    }
                    (t.text.clone(), Some(t))
                }
                Err(d) => return Err(refuse(&d, &text)),
            }
        } else {
            match ctool_compiler::with_masks(&text, masks) {
                Ok(s) => (s, None),
                Err(d) => return Err(refuse(&d, &text)),
            }
        };
        // Where the diagnostics point: the JSON, or the text itself.
        let shown = |d: ctool_compiler::Diagnostics| match &translation {
            Some(t) => (t.remap_all(d), text.as_str()),
            None => (d, src.as_str()),
        };
        match ctool_compiler::compile_source(&src) {
            Ok(compiled) => {
                let mut diags = compiled.warnings.clone();
                let mut analysis = None;
                if checks == Checks::Full {
                    let opts = ctool_compiler::deadlock::Options::default();
                    let mut a = ctool_compiler::deadlock::analyse(&compiled.tool, &compiled.program, &src, &opts);
                    diags.extend(std::mem::take(&mut a.diagnostics));
                    analysis = Some(a);
                }
                let (diags, on) = shown(diags);
                if diags.has_errors() {
                    return Err(refuse(&diags, on));
                }
                if !diags.is_empty() {
                    eprint!("{}", render_all(&diags, &name, on, style));
                }
                let program = Arc::new(compiled.program.clone());
                let w = compiled.tool.run_written;
                let run = Defaults::Spec {
                    dt: w.dt.then_some(compiled.program.run.dt),
                    horizon: w.horizon.then_some(compiled.program.run.horizon),
                };
                Ok(Spec { name, src, compiled, program, run, analysis })
            }
            Err(d) => {
                let (d, on) = shown(d);
                Err(refuse(&d, on))
            }
        }
    }
}
