//! # ctool-python
//!
//! The native half of the `ctool` Python package (`ctool._core`): compiled
//! programs, one environment, a batched environment over
//! [`ctool_runtime::VecEnv`], baselines, trained policies and the one
//! evaluation protocol. The Gymnasium classes are thin Python wrappers
//! (`python/ctool/`). Every error reaches Python as an exception; nothing
//! here panics on user input.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod config;
mod env;
mod policy;
mod program;
mod vec;

use pyo3::prelude::*;

pyo3::create_exception!(
    ctool,
    SpecError,
    pyo3::exceptions::PyValueError,
    "A spec that does not compile. `str(e)` and `e.diagnostics` hold the rendered diagnostics \
     (miette, as `ctoolc check` prints them), `e.codes` the codes of its errors."
);

/// The extension module `ctool._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SpecError", m.py().get_type::<SpecError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // python/test.sh builds the extension in the test profile (debug
    // assertions on): speed measurements should say so.
    m.add("DEBUG_BUILD", cfg!(debug_assertions))?;
    m.add_class::<program::ProgramCore>()?;
    m.add_class::<env::EnvCore>()?;
    m.add_class::<vec::VecEnvCore>()?;
    m.add_class::<policy::BaselineCore>()?;
    m.add_class::<policy::TrainedCore>()?;
    m.add_function(wrap_pyfunction!(program::compile, m)?)?;
    m.add_function(wrap_pyfunction!(policy::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(policy::baselines, m)?)?;
    Ok(())
}
