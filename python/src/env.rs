//! `EnvCore`: one runtime [`Env`] for `ctool.Env` (the Gymnasium class is
//! `python/ctool/_env.py`). One `step` is one robot decision (a sub-step);
//! optionally the decisions whose only legal action is the no-op are
//! stepped through, their rewards discounted into the step before them as
//! [`ctool_runtime::VecEnvOptions::skip_forced`] does.

use crate::config::{env_error, obs_name, rng_name, EnvArgs};
use crate::program::ProgramCore;
use ctool_program::ActionId;
use ctool_runtime::Env;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

static NEXT_UID: AtomicU64 = AtomicU64::new(1);

/// A fresh id for an environment (policies notice a new episode by it).
pub fn next_uid() -> u64 {
    NEXT_UID.fetch_add(1, Ordering::Relaxed)
}

/// What `step` returns: observation, reward, terminated, truncated, the
/// action was masked, sub-steps taken.
type StepOut<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, bool, u32);

/// One simulated cluster tool.
#[pyclass(module = "ctool._core")]
pub struct EnvCore {
    /// The runtime environment.
    pub env: Env,
    /// Unique per environment object.
    pub uid: u64,
    /// Resets so far.
    pub episode: u64,
    skip_forced: bool,
    gamma: f64,
    program: Py<ProgramCore>,
}

/// Checks an action index from Python.
pub fn action_id(action: i64, n: usize) -> PyResult<ActionId> {
    if action < 0 || action as u64 >= n as u64 {
        return Err(PyValueError::new_err(format!("action {action} is out of range: the tool has {n} actions")));
    }
    Ok(ActionId::from_index(action as usize))
}

impl EnvCore {
    /// The program.
    pub fn program_ref(&self) -> &Py<ProgramCore> {
        &self.program
    }
}

#[pymethods]
impl EnvCore {
    /// A new environment of `program` (call `reset` before stepping).
    #[new]
    #[pyo3(signature = (program, dt=None, horizon=None, obs="time-left", rng="seeded", reward=None, skip_forced=false, gamma=1.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        program: Bound<'_, ProgramCore>,
        dt: Option<f64>,
        horizon: Option<f64>,
        obs: &str,
        rng: &str,
        reward: Option<HashMap<String, f64>>,
        skip_forced: bool,
        gamma: f64,
    ) -> PyResult<Self> {
        let p = program.get().program.clone();
        let args = EnvArgs { dt, horizon, obs: obs.to_string(), rng: rng.to_string(), reward };
        let cfg = args.config(&p)?;
        if !(gamma.is_finite() && gamma > 0.0 && gamma <= 1.0) {
            return Err(PyValueError::new_err(format!("gamma must be in (0, 1], not {gamma}")));
        }
        let env = Env::new(p, cfg).map_err(env_error)?;
        Ok(EnvCore { env, uid: next_uid(), episode: 0, skip_forced, gamma, program: program.unbind() })
    }

    /// Starts an episode seeded `seed`; returns the observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f32>> {
        self.env.reset(seed);
        self.episode += 1;
        if self.skip_forced {
            while !self.env.ended() && self.env.forced() {
                let noop = self.env.noop();
                self.env.step(noop);
            }
        }
        self.observation(py)
    }

    /// Takes the current robot's decision `action`: returns the observation,
    /// the reward, `terminated`, `truncated`, whether the action was masked
    /// (and so ignored, as the reference does) and the sub-steps taken.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepOut<'py>> {
        if self.episode == 0 {
            return Err(PyRuntimeError::new_err("call reset() before step()"));
        }
        if self.env.ended() {
            return Err(PyRuntimeError::new_err("the episode has ended; call reset()"));
        }
        let a = action_id(action, self.env.mask().len())?;
        let r = self.env.step(a);
        let (mut reward, mut disc, mut n) = (r.reward, self.gamma, 1u32);
        let (mut term, mut trunc) = (r.terminated, r.truncated);
        while self.skip_forced && !(term || trunc) && self.env.forced() {
            let noop = self.env.noop();
            let s = self.env.step(noop);
            reward += disc * s.reward;
            disc *= self.gamma;
            n += 1;
            term = s.terminated;
            trunc = s.truncated;
        }
        Ok((self.observation(py), reward, term, truncated_only(term, trunc), r.invalid, n))
    }

    /// The current observation (a new float32 array).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_iter(py, self.env.obs().iter().map(|&v| v as f32))
    }

    /// Validity of every action for the current decision (a new bool array).
    fn action_masks<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.env.mask())
    }

    /// True when the current robot's only legal action is its no-op.
    fn forced(&self) -> bool {
        self.env.forced()
    }
    /// The current robot's no-op.
    fn noop(&self) -> usize {
        self.env.noop().index()
    }
    /// The robot whose turn it is (index in decision order).
    #[getter]
    fn robot(&self) -> usize {
        self.env.current_robot().index()
    }
    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.env.time()
    }
    /// Wafers returned to the load port in this episode.
    #[getter]
    fn wafers_done(&self) -> u32 {
        self.env.done_count()
    }
    /// With wafer types: wafers returned per type (the program's
    /// `wafer_types` order); empty without types.
    #[getter]
    fn wafers_done_by_type(&self) -> Vec<u32> {
        self.env.state().done_by_type.clone()
    }
    /// Sub-steps taken in this episode.
    #[getter]
    fn substeps(&self) -> u64 {
        self.env.state().substeps
    }
    /// Robot travel in this episode, mm.
    #[getter]
    fn moving_dist(&self) -> u64 {
        self.env.state().moving_dist
    }
    /// The seed of the last reset.
    #[getter]
    fn seed(&self) -> u64 {
        self.env.seed()
    }
    /// Resets so far.
    #[getter]
    fn episode(&self) -> u64 {
        self.episode
    }
    /// True once the episode has ended.
    #[getter]
    fn ended(&self) -> bool {
        self.env.ended()
    }
    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.env.mask().len()
    }
    /// Observation length.
    #[getter]
    fn obs_len(&self) -> usize {
        self.env.obs().len()
    }
    /// Time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.env.config().dt
    }
    /// Episode length, s.
    #[getter]
    fn horizon(&self) -> f64 {
        self.env.config().horizon
    }
    /// Observation layout.
    #[getter]
    fn obs(&self) -> &'static str {
        obs_name(self.env.config().obs)
    }
    /// Generator.
    #[getter]
    fn rng(&self) -> &'static str {
        rng_name(self.env.config().rng)
    }
    /// Whether forced decisions are skipped.
    #[getter]
    fn skip_forced(&self) -> bool {
        self.skip_forced
    }
    /// The reward weights in use.
    #[getter]
    fn reward(&self) -> Vec<(&'static str, f64)> {
        crate::config::weights_pairs(&self.env.config().reward)
    }
    /// The program.
    #[getter]
    fn program(&self, py: Python<'_>) -> Py<ProgramCore> {
        self.program.clone_ref(py)
    }
}

/// `truncated` as the runtime reports it (never together with `terminated`).
fn truncated_only(term: bool, trunc: bool) -> bool {
    trunc && !term
}
