//! `VecEnvCore`: the runtime's [`VecEnv`] for `ctool.VecEnv`. Every output
//! lives in a numpy array allocated once and overwritten by each `reset` and
//! `step`; the envs step with the GIL released, in parallel (rayon).

use crate::config::{env_error, EnvArgs};
use crate::env::action_id;
use crate::program::ProgramCore;
use ctool_program::{ActionId, Program};
use ctool_runtime::vec_env::Discount;
use ctool_runtime::{EnvConfig, VecEnv, VecEnvOptions};
use numpy::{Element, PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

/// The most environments of one `VecEnvCore` (more is a typo, not a plan).
const MAX_ENVS: usize = 1 << 16;

/// N environments of one program stepped in lockstep.
#[pyclass(module = "ctool._core")]
pub struct VecEnvCore {
    vec: VecEnv,
    program: Arc<Program>,
    cfg: EnvConfig,
    opts: VecEnvOptions,
    seed: u64,
    actions: Vec<ActionId>,
    obs: Py<PyArray2<f32>>,
    masks: Py<PyArray2<bool>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    final_obs: Py<PyArray2<f32>>,
    robots: Py<PyArray1<i64>>,
    time: Py<PyArray1<f64>>,
    wafers: Py<PyArray1<i64>>,
    final_wafers: Py<PyArray1<i64>>,
    final_returns: Py<PyArray1<f64>>,
    substeps: Py<PyArray1<i64>>,
    discounts: Py<PyArray1<f64>>,
}

/// The numpy array `a` as a mutable slice of `len` elements (Python code
/// may have reshaped or resized it: a length mismatch is an error, not a
/// panic).
fn with_slice<T: Element, D: numpy::ndarray::Dimension>(
    a: &Bound<'_, PyArray<T, D>>,
    len: usize,
    f: impl FnOnce(&mut [T]),
) -> PyResult<()> {
    let mut rw = a.try_readwrite().map_err(|e| PyRuntimeError::new_err(format!("output array in use: {e}")))?;
    let dst = rw.as_slice_mut().map_err(|e| PyRuntimeError::new_err(format!("output array: {e}")))?;
    if dst.len() != len {
        return Err(PyRuntimeError::new_err("an output array was resized; create a new VecEnv"));
    }
    f(dst);
    Ok(())
}

/// Copies `src` into `a`.
fn fill<T: Element + Copy, D: numpy::ndarray::Dimension>(a: &Bound<'_, PyArray<T, D>>, src: &[T]) -> PyResult<()> {
    with_slice(a, src.len(), |d| d.copy_from_slice(src))
}

/// Writes `src` converted into `a`.
fn fill_map<T: Element + Copy, D: numpy::ndarray::Dimension>(
    a: &Bound<'_, PyArray<T, D>>,
    src: impl ExactSizeIterator<Item = T>,
) -> PyResult<()> {
    with_slice(a, src.len(), |d| {
        for (d, s) in d.iter_mut().zip(src) {
            *d = s;
        }
    })
}

impl VecEnvCore {
    fn copy_out(&self, py: Python<'_>) -> PyResult<()> {
        let v = &self.vec;
        fill(self.obs.bind(py), &v.obs)?;
        fill(self.masks.bind(py), &v.masks)?;
        fill(self.rewards.bind(py), &v.rewards)?;
        fill(self.terminated.bind(py), &v.terminated)?;
        fill(self.truncated.bind(py), &v.truncated)?;
        // Final observations only where an episode ended (the rest are stale).
        let ol = v.obs_len();
        with_slice(self.final_obs.bind(py), v.final_obs.len(), |d| {
            for (i, (t, u)) in v.terminated.iter().zip(&v.truncated).enumerate() {
                if *t || *u {
                    d[i * ol..(i + 1) * ol].copy_from_slice(&v.final_obs[i * ol..(i + 1) * ol]);
                }
            }
        })?;
        fill_map(self.robots.bind(py), v.robots.iter().map(|r| r.index() as i64))?;
        fill_map(self.time.bind(py), v.envs().iter().map(|e| e.time()))?;
        fill_map(self.wafers.bind(py), v.envs().iter().map(|e| e.done_count() as i64))?;
        fill_map(self.final_wafers.bind(py), v.final_wafers.iter().map(|&w| w as i64))?;
        fill(self.final_returns.bind(py), &v.final_returns)?;
        fill_map(self.substeps.bind(py), v.substeps.iter().map(|&s| s as i64))?;
        fill(self.discounts.bind(py), &v.discounts)?;
        Ok(())
    }
}

#[pymethods]
impl VecEnvCore {
    /// `num_envs` environments of `program`, reset with base seed `seed`
    /// (env `i`, episode `k` is seeded `episode_seed(seed, i, k)`).
    #[new]
    #[pyo3(signature = (program, num_envs, seed=0, dt=None, horizon=None, obs="time-left", rng="seeded", reward=None, skip_forced=false, gamma=1.0, discount="substep"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        program: Bound<'_, ProgramCore>,
        num_envs: usize,
        seed: u64,
        dt: Option<f64>,
        horizon: Option<f64>,
        obs: &str,
        rng: &str,
        reward: Option<HashMap<String, f64>>,
        skip_forced: bool,
        gamma: f64,
        discount: &str,
    ) -> PyResult<Self> {
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(PyValueError::new_err(format!("num_envs must be in 1..={MAX_ENVS}, not {num_envs}")));
        }
        if !(gamma.is_finite() && gamma > 0.0 && gamma <= 1.0) {
            return Err(PyValueError::new_err(format!("gamma must be in (0, 1], not {gamma}")));
        }
        let discount = match discount {
            "substep" => Discount::Substep(gamma),
            "time" => Discount::Time(gamma),
            _ => return Err(PyValueError::new_err(format!("discount must be 'substep' or 'time', not {discount:?}"))),
        };
        let p = program.get().program.clone();
        let cfg = EnvArgs { dt, horizon, obs: obs.to_string(), rng: rng.to_string(), reward }.config(&p)?;
        let opts = VecEnvOptions { skip_forced, discount };
        let (prog, c) = (p.clone(), cfg.clone());
        let vec = py.detach(move || VecEnv::new(prog, c, num_envs, seed, opts)).map_err(env_error)?;
        let (n, ol, na) = (num_envs, vec.obs_len(), vec.n_actions());
        let core = VecEnvCore {
            program: p,
            cfg,
            opts,
            seed,
            actions: vec![ActionId::from_index(0); n],
            obs: PyArray2::zeros(py, [n, ol], false).unbind(),
            masks: PyArray2::zeros(py, [n, na], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            final_obs: PyArray2::zeros(py, [n, ol], false).unbind(),
            robots: PyArray1::zeros(py, n, false).unbind(),
            time: PyArray1::zeros(py, n, false).unbind(),
            wafers: PyArray1::zeros(py, n, false).unbind(),
            final_wafers: PyArray1::zeros(py, n, false).unbind(),
            final_returns: PyArray1::zeros(py, n, false).unbind(),
            substeps: PyArray1::zeros(py, n, false).unbind(),
            discounts: PyArray1::zeros(py, n, false).unbind(),
            vec,
        };
        core.copy_out(py)?;
        Ok(core)
    }

    /// Restarts every env at episode 0 of base seed `seed` (`None`: the
    /// current base seed) and writes the outputs.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<()> {
        let seed = seed.unwrap_or(self.seed);
        let (p, c, n, opts) = (self.program.clone(), self.cfg.clone(), self.vec.len(), self.opts);
        self.vec = py.detach(move || VecEnv::new(p, c, n, seed, opts)).map_err(env_error)?;
        self.seed = seed;
        self.copy_out(py)
    }

    /// Steps env `i` with `actions[i]` (int64, one per env) with the GIL
    /// released; ended episodes restart at once, their last observation in
    /// `final_obs`. Writes the outputs.
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray1<'_, i64>) -> PyResult<()> {
        let n = self.vec.len();
        let a = actions.as_array();
        if a.len() != n {
            return Err(PyValueError::new_err(format!("expected {n} actions (one per env), got {}", a.len())));
        }
        let na = self.vec.n_actions();
        for (slot, &x) in self.actions.iter_mut().zip(a.iter()) {
            *slot = action_id(x, na)?;
        }
        let (vec, acts) = (&mut self.vec, &self.actions);
        py.detach(|| vec.step(acts));
        self.copy_out(py)
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.vec.len()
    }
    /// Observation length.
    #[getter]
    fn obs_len(&self) -> usize {
        self.vec.obs_len()
    }
    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.vec.n_actions()
    }
    /// The base seed of the last reset.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }
    /// Episodes finished per env since the last reset.
    #[getter]
    fn episodes(&self) -> Vec<u64> {
        self.vec.episodes().to_vec()
    }
    /// The seed of episode `k` of env `i`.
    fn episode_seed(&self, i: usize, k: u64) -> u64 {
        self.vec.episode_seed(i, k)
    }
    /// Observations, float32 `(num_envs, obs_len)`.
    #[getter]
    fn obs(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.obs.clone_ref(py)
    }
    /// Masks of the current decisions, bool `(num_envs, n_actions)`.
    #[getter]
    fn masks(&self, py: Python<'_>) -> Py<PyArray2<bool>> {
        self.masks.clone_ref(py)
    }
    /// Rewards of the last step (with the discounted rewards of skipped forced decisions).
    #[getter]
    fn rewards(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.rewards.clone_ref(py)
    }
    /// The last step ended the episode by itself.
    #[getter]
    fn terminated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.terminated.clone_ref(py)
    }
    /// The last step hit the time limit.
    #[getter]
    fn truncated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.truncated.clone_ref(py)
    }
    /// Last observation of the episodes that just ended (valid where
    /// `terminated | truncated`).
    #[getter]
    fn final_obs(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.final_obs.clone_ref(py)
    }
    /// The robot to act per env.
    #[getter]
    fn robots(&self, py: Python<'_>) -> Py<PyArray1<i64>> {
        self.robots.clone_ref(py)
    }
    /// Simulated time per env, s.
    #[getter]
    fn time(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.time.clone_ref(py)
    }
    /// Wafers done in the running episode per env.
    #[getter]
    fn wafers(&self, py: Python<'_>) -> Py<PyArray1<i64>> {
        self.wafers.clone_ref(py)
    }
    /// Wafers of the episodes that just ended.
    #[getter]
    fn final_wafers(&self, py: Python<'_>) -> Py<PyArray1<i64>> {
        self.final_wafers.clone_ref(py)
    }
    /// Undiscounted returns of the episodes that just ended.
    #[getter]
    fn final_returns(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.final_returns.clone_ref(py)
    }
    /// Sub-steps simulated per env by the last step.
    #[getter]
    fn substeps(&self, py: Python<'_>) -> Py<PyArray1<i64>> {
        self.substeps.clone_ref(py)
    }
    /// Discount over the last step's sub-steps per env.
    #[getter]
    fn discounts(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.discounts.clone_ref(py)
    }
}
