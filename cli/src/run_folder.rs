//! Run folders as every command reads them (`eval`, `report`, `simulate
//! --policy RUN`): the spec it was trained on (`spec.ctool`, checked and
//! compiled as every spec is, by [`Spec::load`]) and its trained policy
//! (`LoadedPolicy`, which checks that it was trained on that very program).

use crate::error::CliError;
use crate::render::Style;
use crate::spec::Spec;
use ctool_compiler::Program;
use ctool_trainer::LoadedPolicy;
use std::path::Path;

/// True when `dir` looks like a run folder (it holds `spec.ctool`).
pub fn is_run(dir: &Path) -> bool {
    dir.join("spec.ctool").is_file()
}

/// True when the run folder holds a policy (its best one or a checkpoint).
pub fn has_policy(dir: &Path) -> bool {
    dir.join("best.json").exists() || dir.join("checkpoints").exists()
}

/// The spec of run folder `dir`, checked as `ctoolc check` checks it.
pub fn spec(dir: &Path, style: Style) -> Result<Spec, CliError> {
    if !is_run(dir) {
        // A bad argument, as a missing file is (exit 2).
        return Err(CliError::Usage(format!(
            "`{}` is not a run folder: it has no spec.ctool (`ctoolc train SPEC --out DIR` makes one)",
            dir.display()
        )));
    }
    Spec::load(&dir.join("spec.ctool"), style)
}

/// The trained policy of run folder `dir`, which must have been trained on
/// `program`.
pub fn policy(dir: &Path, program: &Program) -> Result<LoadedPolicy, CliError> {
    LoadedPolicy::load(dir, program).map_err(|e| CliError::Input(e.to_string()))
}
