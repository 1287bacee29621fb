//! Baselines and trained policies acting on an `EnvCore`, and `evaluate`:
//! the runtime's one evaluation protocol ([`ctool_runtime::eval::evaluate`]),
//! what `ctoolc simulate` and `ctoolc eval` run.

use crate::config::{obs_kind, rng_mode};
use crate::env::EnvCore;
use crate::program::{compile_text, ProgramCore};
use ctool_runtime::eval::Hooks;
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{EnvConfig, Protocol};
use ctool_trainer::config::{env_config, TrainConfig};
use ctool_trainer::{LoadedPolicy, NetPolicy};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f`, turning a panic (a bug) into a `RuntimeError`.
fn guarded<T>(what: &str, f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|e| {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        PyRuntimeError::new_err(format!("{what} failed: {msg}"))
    })
}

/// The baselines: `(name, description)`.
#[pyfunction]
pub fn baselines() -> Vec<(&'static str, &'static str)> {
    policy::baselines().map(|e| (e.name, e.description)).collect()
}

/// The policy `name` for program `p` from the runtime's one catalogue (a
/// baseline or the rollout planner, as `ctoolc simulate --policy` takes
/// them), or why it cannot act there.
fn make_baseline(name: &str, p: &ctool_program::Program, seed: u64) -> Result<Box<dyn Policy>, String> {
    policy::resolve(name, p, seed).map_err(|e| e.to_string())
}

/// The runtime policy of a baseline for the program it last acted on,
/// and the episode it is in.
struct Acting {
    hash: String,
    policy: Box<dyn Policy>,
    env: (u64, u64),
}

/// A baseline scheduler by name (`random`, `greedy`, `lookahead`, `paper-track`).
#[pyclass(module = "ctool._core", frozen)]
pub struct BaselineCore {
    name: String,
    seed: u64,
    acting: Mutex<Option<Acting>>,
}

#[pymethods]
impl BaselineCore {
    /// The baseline `name`; `seed` seeds `random` (`evaluate` seeds it with
    /// the first episode's seed, as `ctoolc simulate` does).
    #[new]
    #[pyo3(signature = (name, seed=0))]
    fn new(name: &str, seed: u64) -> PyResult<Self> {
        // Known, and its options valid, here rather than at the first act.
        policy::check_name(name, seed).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(BaselineCore { name: name.to_string(), seed, acting: Mutex::new(None) })
    }
    /// Its name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
    /// Its seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }
    /// The action for `env`'s current decision (a legal one). The policy is
    /// prepared for the env's program on first use and reset at each of
    /// its episodes, as the evaluation protocol does.
    fn act(&self, env: PyRef<'_, EnvCore>) -> PyResult<usize> {
        if env.episode == 0 {
            return Err(PyRuntimeError::new_err("reset the env before asking a policy to act"));
        }
        let e = &env.env;
        let mut g = lock(&self.acting);
        let hash = &e.program().hash;
        if g.as_ref().is_none_or(|a| &a.hash != hash) {
            let policy = guarded("preparing the baseline", || make_baseline(&self.name, e.program(), self.seed))?
                .map_err(PyValueError::new_err)?;
            *g = Some(Acting { hash: hash.clone(), policy, env: (0, 0) });
        }
        let Some(a) = g.as_mut() else { return Err(PyRuntimeError::new_err("no policy")) };
        if a.env != (env.uid, env.episode) {
            a.policy.reset(e.seed());
            a.env = (env.uid, env.episode);
        }
        guarded("the baseline", || a.policy.act(e).index())
    }
    /// Resets the policy for an episode seeded `seed` (`act` does it by itself).
    fn reset(&self, seed: u64) {
        if let Some(a) = lock(&self.acting).as_mut() {
            a.policy.reset(seed);
        }
    }
}

/// A trained policy: the best weights of a run folder (or a shipped policy
/// folder such as `examples/policies/radial`), deterministic.
#[pyclass(module = "ctool._core", frozen)]
pub struct TrainedCore {
    path: String,
    stem: String,
    program: Py<ProgramCore>,
    config: TrainConfig,
    base: NetPolicy,
    acting: Mutex<NetPolicy>,
}

#[pymethods]
impl TrainedCore {
    /// Loads the policy of run folder `path` (it must hold `spec.ctool`).
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let spec = path.join("spec.ctool");
        if !spec.is_file() {
            return Err(PyFileNotFoundError::new_err(format!(
                "{}: not a run folder or policy folder (no spec.ctool)",
                path.display()
            )));
        }
        let text = std::fs::read_to_string(&spec)
            .map_err(|e| PyFileNotFoundError::new_err(format!("{}: {e}", spec.display())))?;
        // A run folder's spec is the text it was trained on (with
        // `deadlock auto` written in when trained with `--masks auto`).
        let program = compile_text(py, spec.display().to_string(), text, false, ctool_compiler::Masks::Spec)?;
        let p = program.program.clone();
        let l = py
            .detach(|| guarded("loading the policy", || LoadedPolicy::load(&path, &p)))?
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
        let base = l.policy();
        Ok(TrainedCore {
            path: path.display().to_string(),
            stem: l.stem.clone(),
            program: Py::new(py, program)?,
            config: l.sidecar.config.clone(),
            acting: Mutex::new(base.clone()),
            base,
        })
    }
    /// The folder.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }
    /// Which weights: `best` or a checkpoint's name.
    #[getter]
    fn stem(&self) -> &str {
        &self.stem
    }
    /// The program it was trained on (its `spec.ctool`, compiled).
    #[getter]
    fn program(&self, py: Python<'_>) -> Py<ProgramCore> {
        self.program.clone_ref(py)
    }
    /// The observation layout it was trained with.
    #[getter]
    fn obs(&self) -> String {
        self.config.obs.clone()
    }
    /// The run's own evaluation protocol: time step and horizon.
    #[getter]
    fn eval_protocol(&self) -> (f64, f64) {
        (self.config.eval_dt, self.config.eval_horizon)
    }
    /// The reward weights it was trained with.
    #[getter]
    fn reward(&self, py: Python<'_>) -> Vec<(&'static str, f64)> {
        let p = self.program.bind(py).get().program.clone();
        crate::config::weights_pairs(&env_config(&self.config, &p, 1.0, 1.0).reward)
    }
    /// The run's configuration (JSON).
    #[getter]
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.config).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    /// The deterministic action for `env`'s current decision. The env must
    /// be of the policy's program and observe in its layout.
    fn act(&self, py: Python<'_>, env: PyRef<'_, EnvCore>) -> PyResult<usize> {
        if env.episode == 0 {
            return Err(PyRuntimeError::new_err("reset the env before asking a policy to act"));
        }
        let e = &env.env;
        let mine = self.program.bind(py).get();
        if e.program().hash != mine.program.hash {
            return Err(PyValueError::new_err(format!(
                "this policy was trained on another program than the env's (`{}`, {})",
                mine.program.tool, self.path
            )));
        }
        let want = obs_kind(&self.config.obs)?;
        if e.config().obs != want {
            return Err(PyValueError::new_err(format!(
                "this policy observes in the {:?} layout; make the env with obs={:?}",
                self.config.obs, self.config.obs
            )));
        }
        let mut p = lock(&self.acting);
        guarded("the policy", || p.act(e).index())
    }
}

/// The most episodes of one evaluation (each holds an environment).
const MAX_EPISODES: u64 = 1 << 16;

/// Evaluates `policy` (a `BaselineCore` or `TrainedCore`) on `program` under
/// the protocol: `episodes` episodes seeded `seed`, `seed + 1`, ... of
/// `horizon` s at time step `dt`, in parallel with the GIL released.
/// Returns the runtime's `Evaluation` as JSON.
#[pyfunction]
#[pyo3(signature = (program, policy, episodes=5, dt=0.1, horizon=3600.0, seed=0, rng="seeded"))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    py: Python<'_>,
    program: Bound<'_, ProgramCore>,
    policy: &Bound<'_, PyAny>,
    episodes: u64,
    dt: f64,
    horizon: f64,
    seed: u64,
    rng: &str,
) -> PyResult<String> {
    if episodes == 0 || episodes > MAX_EPISODES {
        return Err(PyValueError::new_err(format!("episodes must be in 1..={MAX_EPISODES}, not {episodes}")));
    }
    let protocol = Protocol { dt, horizon, episodes, first_seed: seed, rng: rng_mode(rng)? };
    let p: Arc<ctool_program::Program> = program.get().program.clone();
    type Make = Box<dyn Fn() -> Box<dyn Policy> + Sync>;
    let (make, cfg): (Make, EnvConfig) = if let Ok(b) = policy.cast::<BaselineCore>() {
        let (name, pp) = (b.get().name.clone(), p.clone());
        // Checked once here, so that the factory below cannot fail.
        make_baseline(&name, &pp, seed).map_err(PyValueError::new_err)?;
        (Box::new(move || make_baseline(&name, &pp, seed).expect("checked above")), EnvConfig::from_program(&p))
    } else if let Ok(t) = policy.cast::<TrainedCore>() {
        let t = t.get();
        if t.program.bind(py).get().program.hash != p.hash {
            return Err(PyValueError::new_err(format!("{} was trained on another program than `{}`", t.path, p.tool)));
        }
        let base = t.base.clone();
        (Box::new(move || Box::new(base.clone()) as Box<dyn Policy>), env_config(&t.config, &p, dt, horizon))
    } else {
        return Err(PyTypeError::new_err("policy must be a baseline or a trained policy"));
    };
    let result = py.detach(|| {
        guarded("the evaluation", || ctool_runtime::evaluate(&p, &cfg, &protocol, make.as_ref(), Hooks::default()))
    })?;
    let e = result.map_err(|e| PyValueError::new_err(e.to_string()))?;
    serde_json::to_string(&e).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}
