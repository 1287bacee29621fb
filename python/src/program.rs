//! `ctool.compile`: a spec (a `.ctool` file, a reference `.json` config, a
//! run folder or `.ctool` text) checked and compiled the way the CLI does,
//! its diagnostics rendered with miette as `ctoolc check` prints them.

use crate::SpecError;
use ctool_compiler::{Compiled, Diagnostics, Program};
use ctool_grammar::render::{render_all, Style};
use ctool_program::Command;
use pyo3::exceptions::{PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A compiled program, its throughput ceiling and its warnings.
#[pyclass(module = "ctool._core", frozen)]
pub struct ProgramCore {
    /// The program, shared with every environment built from it.
    pub program: Arc<Program>,
    ceiling_wph: f64,
    bottleneck: Vec<String>,
    ceiling_json: String,
    name: String,
    source: String,
    warnings: String,
    warning_codes: Vec<String>,
}

impl ProgramCore {
    /// Wraps a compiled tool.
    fn new(c: Compiled, name: String, source: String, warnings: String, warning_codes: Vec<String>) -> Self {
        ProgramCore {
            ceiling_wph: c.ceiling.wafers_per_hour,
            bottleneck: c.ceiling.bottleneck.clone(),
            ceiling_json: serde_json::to_string(&c.ceiling).unwrap_or_else(|_| "{}".into()),
            program: Arc::new(c.program),
            name,
            source,
            warnings,
            warning_codes,
        }
    }
}

/// `ROBOT command [arm N] [TARGET]`, as `ctoolc compile --emit actions` names actions.
pub fn action_text(p: &Program, a: usize) -> String {
    let act = &p.actions[a];
    let robot = &p.robots[act.robot.index()].name;
    let target = act.target.map_or(String::new(), |t| p.modules[t.index()].name.clone());
    match act.command {
        Command::NoOp => format!("{robot} no_op"),
        Command::Move => format!("{robot} move {target}"),
        Command::Pick => format!("{robot} pick arm {} {target}", act.arm),
        Command::Place => format!("{robot} place arm {} {target}", act.arm),
    }
}

#[pymethods]
impl ProgramCore {
    /// The tool's name.
    #[getter]
    fn tool(&self) -> &str {
        &self.program.tool
    }
    /// The program's content hash (SHA-256, hex).
    #[getter]
    fn hash(&self) -> &str {
        &self.program.hash
    }
    /// The file the spec came from (`<string>` for text).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// The `.ctool` text (the imported text for a reference `.json`).
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }
    /// Rendered warnings and advice (empty when none).
    #[getter]
    fn warnings(&self) -> &str {
        &self.warnings
    }
    /// Codes of the warnings.
    #[getter]
    fn warning_codes(&self) -> Vec<String> {
        self.warning_codes.clone()
    }
    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.program.actions.len()
    }
    /// Observation length.
    #[getter]
    fn obs_len(&self) -> usize {
        self.program.observation.len as usize
    }
    /// Robot names in decision order.
    #[getter]
    fn robots(&self) -> Vec<String> {
        self.program.robots.iter().map(|r| r.name.clone()).collect()
    }
    /// Wafer types (named recipes) in declaration order; empty for one
    /// unnamed recipe.
    #[getter]
    fn wafer_types(&self) -> Vec<String> {
        self.program.types.iter().map(|t| t.name.clone()).collect()
    }
    /// Module names in declaration order.
    #[getter]
    fn modules(&self) -> Vec<String> {
        self.program.modules.iter().map(|m| m.name.clone()).collect()
    }
    /// Per robot, its actions `[start, end)`.
    #[getter]
    fn robot_actions(&self) -> Vec<(usize, usize)> {
        self.program.robot_ids().map(|r| self.program.robot_actions(r)).map(|r| (r.start, r.end)).collect()
    }
    /// The `run` block's time step and horizon (the program's defaults
    /// where the block does not set them).
    #[getter]
    fn run(&self) -> (f64, f64) {
        (self.program.run.dt, self.program.run.horizon)
    }
    /// The reward weights.
    #[getter]
    fn reward(&self) -> Vec<(&'static str, f64)> {
        crate::config::weights_pairs(&self.program.reward)
    }
    /// Process-time variation.
    #[getter]
    fn variation(&self) -> f64 {
        self.program.variation
    }
    /// Wafers in the load port at reset.
    #[getter]
    fn wafers(&self) -> u32 {
        self.program.wafers
    }
    /// The action table: `(robot, command, arm, target)`; arm 0 and target
    /// `None` where they do not apply.
    #[getter]
    fn actions(&self) -> Vec<(String, &'static str, u32, Option<String>)> {
        let p = &self.program;
        p.actions
            .iter()
            .map(|a| {
                (
                    p.robots[a.robot.index()].name.clone(),
                    a.command.reference_name(),
                    a.arm,
                    a.target.map(|t| p.modules[t.index()].name.clone()),
                )
            })
            .collect()
    }
    /// Every action as text, e.g. `VTM pick arm 1 Chamber1.1`.
    #[getter]
    fn action_strings(&self) -> Vec<String> {
        (0..self.program.actions.len()).map(|a| action_text(&self.program, a)).collect()
    }
    /// The name of every observation value, e.g. `unit[Chamber1.1].waypoint`.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        let l = &self.program.observation;
        (0..l.len as usize).map(|o| l.field_name(o, &self.program)).collect()
    }
    /// The compiler's throughput ceiling: wafers per hour, bottleneck, and
    /// the whole computation as JSON.
    #[getter]
    fn ceiling(&self) -> (f64, Vec<String>, String) {
        (self.ceiling_wph, self.bottleneck.clone(), self.ceiling_json.clone())
    }
    /// The robot-aware throughput bound as JSON (`None` when the compiler
    /// could not compute one).
    #[getter]
    fn bound_json(&self) -> Option<String> {
        self.program.bound.as_ref().and_then(|b| serde_json::to_string(b).ok())
    }
    /// The most wafers per hour any schedule can finish within `horizon`
    /// seconds from the spec's start state (`None` without a bound).
    fn bound_within(&self, horizon: f64) -> Option<f64> {
        self.program.bound.as_ref().map(|b| b.wafers_per_hour_within(horizon))
    }
    /// With variation: the most wafers per hour any schedule that does not
    /// know the draws to come finishes within `horizon` seconds on average
    /// (`None` without variation or bound).
    fn mean_bound_within(&self, horizon: f64) -> Option<f64> {
        self.program.bound.as_ref().and_then(|b| b.mean_wafers_per_hour_within(horizon))
    }
    /// The program as JSON (`ctoolc compile`'s output).
    fn to_json(&self) -> String {
        self.program.to_json()
    }
}

fn io_error(path: &Path, e: std::io::Error) -> PyErr {
    let msg = format!("{}: {e}", path.display());
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
        std::io::ErrorKind::IsADirectory => PyIsADirectoryError::new_err(msg),
        _ => PyOSError::new_err(msg),
    }
}

/// Reads a spec file; a folder with a `spec.ctool` (a run folder) stands for it.
fn read(path: &Path) -> PyResult<(String, String, bool)> {
    let mut p = path.to_path_buf();
    if p.is_dir() && p.join("spec.ctool").is_file() {
        p = p.join("spec.ctool");
    }
    let text = std::fs::read_to_string(&p).map_err(|e| io_error(&p, e))?;
    let json = p.extension().is_some_and(|e| e == "json");
    Ok((p.display().to_string(), text, json))
}

fn rendered(d: &Diagnostics, name: &str, src: &str) -> String {
    render_all(d, name, src, Style::PLAIN)
}

fn spec_error(py: Python<'_>, name: &str, d: &Diagnostics, src: &str) -> PyErr {
    let text = rendered(d, name, src);
    let codes: Vec<String> = d.iter().filter(|x| x.is_error()).map(|x| x.code.clone()).collect();
    let n = d.error_count();
    let err = SpecError::new_err(format!("{name}: {n} error{}\n\n{text}", if n == 1 { "" } else { "s" }));
    let v = err.value(py);
    // Setting attributes on a fresh exception instance does not fail; if it
    // did, the message still carries the diagnostics.
    let _ = v.setattr("diagnostics", text);
    let _ = v.setattr("codes", codes);
    let _ = v.setattr("file", name.to_string());
    err
}

/// Compiles `.ctool` text (or imports a reference JSON first) with `masks`.
pub fn compile_text(
    py: Python<'_>,
    name: String,
    text: String,
    json: bool,
    masks: ctool_compiler::Masks,
) -> PyResult<ProgramCore> {
    let mut warnings = Vec::new();
    let mut codes = Vec::new();
    // A JSON config is translated and compiled once, its diagnostics moved
    // back onto the JSON.
    let (src, translation) = if json {
        match ctool_compiler::import::translate_json_file(&text, &name, masks) {
            Ok(t) => {
                if !t.warnings.is_empty() {
                    warnings.push(rendered(&t.warnings, &name, &text));
                    codes.extend(t.warnings.iter().map(|d| d.code.clone()));
                }
                (t.text.clone(), Some(t))
            }
            Err(d) => return Err(spec_error(py, &name, &d, &text)),
        }
    } else {
        // A text that does not parse reports its syntax errors below.
        (ctool_compiler::with_masks(&text, masks).unwrap_or_else(|_| text.clone()), None)
    };
    let shown = |d: Diagnostics| match &translation {
        Some(t) => (t.remap_all(d), text.as_str()),
        None => (d, src.as_str()),
    };
    match py.detach(|| ctool_compiler::compile_source(&src)) {
        Ok(c) => {
            if !c.warnings.is_empty() {
                let (w, on) = shown(c.warnings.clone());
                warnings.push(rendered(&w, &name, on));
                codes.extend(w.iter().map(|d| d.code.clone()));
            }
            Ok(ProgramCore::new(c, name, src, warnings.join("\n"), codes))
        }
        Err(d) => {
            let (d, on) = shown(d);
            Err(spec_error(py, &name, &d, on))
        }
    }
}

/// Compiles a spec: a path (`str` or `os.PathLike`) to a `.ctool` file, a
/// reference `.json` config or a run folder, or `.ctool` text (a `str`
/// with a newline or a `{`). `masks` is `"spec"` (the masks it declares)
/// or `"auto"` (synthesised, in place of its patterns). Raises `SpecError`
/// with the diagnostics.
#[pyfunction]
#[pyo3(signature = (spec, masks="spec"))]
pub fn compile(py: Python<'_>, spec: &Bound<'_, PyAny>, masks: &str) -> PyResult<ProgramCore> {
    let Some(masks) = ctool_compiler::Masks::parse(masks) else {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "masks must be \"spec\" or \"auto\", not {masks:?}"
        )));
    };
    let (name, text, json) = match spec.extract::<String>() {
        Ok(s) if s.contains('\n') || s.contains('{') => ("<string>".to_string(), s, false),
        Ok(s) => read(Path::new(&s))?,
        Err(_) => read(&spec.extract::<PathBuf>()?)?,
    };
    compile_text(py, name, text, json, masks)
}
