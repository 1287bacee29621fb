//! `ctoolc check`: syntax, names, units, graph checks, deadlock analysis;
//! a summary and the throughput ceiling per file.

use super::Ctx;
use crate::args::{Format, MasksArg};
use crate::check;
use crate::error::{count_line, exit, read_text, CliError};
use std::path::PathBuf;
use std::process::ExitCode;

/// Check specs: syntax, names, units, graph checks, deadlock analysis; print a summary, the throughput ceiling and the throughput bound.
///
/// Exit status: 0 when every file is valid, 1 when one is invalid,
/// 2 on usage errors (missing or unreadable file).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The `.ctool` files (or reference `.json` configs, checked as `ctoolc import` translates them).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output format: text for people, json for scripts (one object per
    /// file; an array when several files are given).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Skip the deadlock analysis (docs/analysis.md).
    #[arg(long)]
    pub no_deadlock: bool,
    /// Propose deadlock patterns that make the tool deadlock-free.
    #[arg(long, conflicts_with = "no_deadlock")]
    pub suggest: bool,
    /// Write the counterexample of the analysis as a replayable action
    /// list (JSON, docs/analysis.md section 6); one spec only.
    #[arg(long, value_name = "FILE", conflicts_with = "no_deadlock")]
    pub trace: Option<PathBuf>,
    /// Wall time of the deadlock analysis (and of `--suggest`), s; it ends
    /// "not proved within budget" when spent.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub budget: f64,
    /// Memory of the deadlock analysis, MiB.
    #[arg(long, value_name = "MIB", default_value_t = 1024)]
    pub memory: u64,
    /// Masks: spec (the spec's patterns, or `deadlock auto` where it says
    /// so) or auto (synthesised, in place of the spec's patterns).
    #[arg(long, value_enum, default_value_t = MasksArg::Spec)]
    pub masks: MasksArg,
}

/// Runs `check`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    if a.trace.is_some() && a.files.len() != 1 {
        return Err(CliError::Usage("--trace takes exactly one spec".into()));
    }
    if !(a.budget.is_finite() && a.budget > 0.0 && a.budget <= 1.0e6) {
        return Err(CliError::Usage(format!("--budget must be a number of seconds in (0, 1e6], not {}", a.budget)));
    }
    if a.memory == 0 || a.memory > (1 << 24) {
        return Err(CliError::Usage(format!("--memory must be 1 to 16777216 MiB, not {}", a.memory)));
    }
    let budget = ctool_compiler::deadlock::budget::Budget {
        time: std::time::Duration::from_secs_f64(a.budget),
        memory: (a.memory as usize).saturating_mul(1 << 20),
    };
    let dl_args = crate::deadlock::Args { skip: a.no_deadlock, suggest: a.suggest, budget: Some(budget) };
    let mut code = exit::OK;
    let mut reports = Vec::new();
    for path in &a.files {
        // The budget is the file's: reading and compiling it count too.
        let started = std::time::Instant::now();
        let name = path.display().to_string();
        let text = read_text(path)?;
        // A reference JSON config is checked as the `.ctool` text it
        // translates to, as every command reads it (crate::spec), with the
        // diagnostics moved back onto the JSON.
        let translation = if path.extension().is_some_and(|e| e == "json") {
            match ctool_compiler::import::translate_json_file(&text, &name, a.masks.into()) {
                Ok(t) => Some(t),
                Err(d) => {
                    code = exit::INVALID;
                    let out = check::Outcome { tool: None, compiled: None, diagnostics: d };
                    match a.format {
                        Format::Json => reports.push(
                            serde_json::to_value(check::json_report(&name, &text, &text, &out)).expect("serialisable"),
                        ),
                        Format::Text => {
                            eprint!("{}", check::diagnostics_text(&out, &name, &text, ctx.style));
                            eprintln!("{}", count_line(&name, out.diagnostics.error_count()));
                        }
                    }
                    continue;
                }
            }
        } else {
            None
        };
        // A text that does not parse is checked as it is (its syntax errors).
        let src = match &translation {
            Some(t) => t.text.clone(),
            None => ctool_compiler::with_masks(&text, a.masks.into()).unwrap_or_else(|_| text.clone()),
        };
        let mut out = check::check_source_with(&src, &ctool_compiler::CompileOptions { budget });
        let mut file_args = dl_args.clone();
        file_args.budget = Some(ctool_compiler::deadlock::budget::Budget {
            time: budget.time.saturating_sub(started.elapsed()).max(std::time::Duration::from_millis(100)),
            ..budget
        });
        let dl = crate::deadlock::run(&mut out, &src, &file_args);
        let shown = match &translation {
            Some(t) => {
                let mut d = t.warnings.clone();
                d.extend(t.remap_all(std::mem::take(&mut out.diagnostics)));
                out.diagnostics = d;
                text.as_str()
            }
            None => src.as_str(),
        };
        if !out.ok() || dl.as_ref().is_some_and(|d| d.failed()) {
            code = exit::INVALID;
        }
        match a.format {
            Format::Json => {
                let mut v = serde_json::to_value(check::json_report(&name, &src, shown, &out)).expect("serialisable");
                crate::deadlock::add_json(&mut v, dl.as_ref());
                if let Some(cc) = out.compiled.as_ref().and_then(|c| c.compositional.as_ref()) {
                    crate::deadlock::add_compositional_json(&mut v, cc);
                }
                reports.push(v);
            }
            Format::Text => {
                if !out.diagnostics.is_empty() {
                    eprint!("{}", check::diagnostics_text(&out, &name, shown, ctx.style));
                }
                match (&out.tool, &out.compiled) {
                    (Some(t), Some(c)) => {
                        let verdict = if dl.as_ref().is_some_and(|d| d.failed()) {
                            "compiles, but its deadlock analysis failed (see the error)"
                        } else {
                            "is valid"
                        };
                        crate::out!("{}", check::summary_text_as(&check::summary(t, &src), &name, verdict));
                        crate::out!("{}", check::ceiling_text(&c.ceiling));
                        crate::out!("{}", check::bound_text(&c.program));
                        if let Some(r) = &dl {
                            crate::out!("{}", crate::deadlock::summary_text(t, r));
                            if let Some(cc) = &c.compositional {
                                crate::out!("{}", crate::deadlock::compositional_text(cc));
                            }
                            if let Some(s) = &r.suggestion {
                                crate::out!("{}", crate::deadlock::suggestion_text(s));
                            }
                            if r.failed() {
                                eprintln!("{}", count_line(&name, out.diagnostics.error_count()));
                            }
                        }
                    }
                    _ => eprintln!("{}", count_line(&name, out.diagnostics.error_count())),
                }
            }
        }
        if let Some(t) = &a.trace {
            match dl.as_ref().and_then(|r| r.trace.as_ref()) {
                Some(tr) => std::fs::write(t, tr.to_json()).map_err(|e| CliError::write(t, e))?,
                None => eprintln!("{name}: no counterexample; `{}` not written", t.display()),
            }
        }
    }
    if a.format == Format::Json {
        let text = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])
        } else {
            serde_json::to_string_pretty(&reports)
        };
        crate::outln!("{}", text.expect("serialisable"));
    }
    Ok(ExitCode::from(code))
}
