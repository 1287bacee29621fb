//! Environment options from Python arguments: `dt`, `horizon`, `obs`, `rng`
//! and reward weights, validated into an [`EnvConfig`].

use ctool_program::{Program, RewardWeights};
use ctool_runtime::{EnvConfig, EnvError, ObsKind, RngMode};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::HashMap;

/// Parses an observation layout name.
pub fn obs_kind(s: &str) -> PyResult<ObsKind> {
    ObsKind::parse(s).ok_or_else(|| PyValueError::new_err(format!("obs must be 'time-left' or 'reference', not {s:?}")))
}

/// The name of an observation layout.
pub fn obs_name(k: ObsKind) -> &'static str {
    match k {
        ObsKind::Reference => "reference",
        ObsKind::TimeLeft => "time-left",
    }
}

/// Parses a generator name.
pub fn rng_mode(s: &str) -> PyResult<RngMode> {
    match s {
        "seeded" => Ok(RngMode::Seeded),
        "reference" => Ok(RngMode::Reference),
        _ => Err(PyValueError::new_err(format!("rng must be 'seeded' or 'reference', not {s:?}"))),
    }
}

/// The name of a generator.
pub fn rng_name(r: RngMode) -> &'static str {
    match r {
        RngMode::Seeded => "seeded",
        RngMode::Reference => "reference",
    }
}

/// `base` with the weights of `over` replaced (keys of [`RewardWeights::KEYS`]).
pub fn reward_weights(base: RewardWeights, over: Option<HashMap<String, f64>>) -> PyResult<RewardWeights> {
    let mut w = base;
    for (k, v) in over.unwrap_or_default() {
        if !RewardWeights::KEYS.contains(&k.as_str()) {
            return Err(PyValueError::new_err(format!(
                "unknown reward weight {k:?}; the weights are {}",
                RewardWeights::KEYS.join(", ")
            )));
        }
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!("the reward weight {k} must be finite, not {v}")));
        }
        w.set(&k, v);
    }
    Ok(w)
}

/// The weights as a dict-friendly list.
pub fn weights_pairs(w: &RewardWeights) -> Vec<(&'static str, f64)> {
    vec![
        ("completion", w.completion),
        ("progress", w.progress),
        ("idle_move", w.idle_move),
        ("prediction_move", w.prediction_move),
        ("parallel_processing", w.parallel_processing),
        ("pending_time", w.pending_time),
        ("residency", w.residency),
    ]
}

/// The options of `ctool.Env` / `ctool.VecEnv`, each `None` for the
/// program's value (its `run` block, reward weights).
pub struct EnvArgs {
    /// Time step, s.
    pub dt: Option<f64>,
    /// Episode length, s.
    pub horizon: Option<f64>,
    /// Observation layout.
    pub obs: String,
    /// Generator.
    pub rng: String,
    /// Reward weights to override.
    pub reward: Option<HashMap<String, f64>>,
}

impl EnvArgs {
    /// The configuration for `p` (validated further by `Env::new`).
    pub fn config(self, p: &Program) -> PyResult<EnvConfig> {
        let mut c = EnvConfig::from_program(p);
        if let Some(dt) = self.dt {
            c.dt = dt;
        }
        if let Some(h) = self.horizon {
            c.horizon = h;
        }
        c.obs = obs_kind(&self.obs)?;
        c.rng = rng_mode(&self.rng)?;
        c.reward = reward_weights(c.reward, self.reward)?;
        Ok(c)
    }
}

/// An environment that cannot be built, as a `ValueError`.
pub fn env_error(e: EnvError) -> PyErr {
    PyValueError::new_err(e.to_string())
}
