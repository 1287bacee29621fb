//! Trained policies as runtime [`Policy`]s: the deterministic network policy
//! ([`NetPolicy`]), and a policy loaded from a run folder or a shipped
//! policy folder together with the environment it expects
//! ([`LoadedPolicy`]).

use crate::checkpoint::{self, Sidecar};
use crate::config::{env_config, TrainConfig};
use crate::error::TrainError;
use crate::net::{self, ActorCritic};
use ctool_program::{ActionId, Program};
use ctool_runtime::eval::{evaluate, Hooks};
use ctool_runtime::{Env, EnvConfig, Evaluation, Policy, Protocol};
use std::path::Path;
use std::sync::Arc;

/// The deterministic policy: arg-max over the legal actions of the network's
/// logits (forced decisions skip the network). Inference runs in plain Rust
/// on a copy of the actor's weights.
#[derive(Clone)]
pub struct NetPolicy {
    actor: Arc<net::FastActor>,
    obs: Vec<f32>,
    scratch: Vec<f32>,
    logits: Vec<f32>,
    out: Vec<usize>,
    name: String,
}

impl NetPolicy {
    /// Wraps a network.
    pub fn new(net: &ActorCritic, name: impl Into<String>) -> Result<Self, TrainError> {
        let actor = net::FastActor::new(net)?;
        Ok(NetPolicy {
            actor: Arc::new(actor),
            obs: Vec::new(),
            scratch: Vec::new(),
            logits: Vec::new(),
            out: Vec::new(),
            name: name.into(),
        })
    }
}

impl Policy for NetPolicy {
    fn act(&mut self, env: &Env) -> ActionId {
        if env.forced() {
            return env.noop();
        }
        self.obs.clear();
        self.obs.extend(env.obs().iter().map(|&v| v as f32));
        // Only the current robot's block can be legal.
        let block = env.program().robot_actions(env.current_robot());
        self.actor.logits_range(&self.obs, block.clone(), &mut self.scratch, &mut self.logits);
        // The arg-max of the masked distribution is the arg-max of the
        // logits over the valid actions.
        net::argmax(&self.logits, &env.mask()[block.clone()], block.len(), &mut self.out);
        ActionId::from_index(block.start + self.out[0])
    }
    fn name(&self) -> &str {
        &self.name
    }
}

/// A trained policy as found in a run folder (or a shipped policy folder):
/// the best weights, or the newest checkpoint when no best was kept.
pub struct LoadedPolicy {
    /// The network.
    pub net: ActorCritic,
    /// Its sidecar (program, layout, the run's configuration).
    pub sidecar: Sidecar,
    /// Which file was used (`best` or a checkpoint stem).
    pub stem: String,
    policy: NetPolicy,
}

impl LoadedPolicy {
    /// Loads the policy of run folder `dir`; `program` must be the one it was
    /// trained on (the compiled `dir/spec.ctool`).
    pub fn load(dir: &Path, program: &Program) -> Result<LoadedPolicy, TrainError> {
        let (base, stem) = if dir.join("best.json").exists() {
            (dir.to_path_buf(), "best".to_string())
        } else {
            let ck = dir.join("checkpoints");
            let stem = checkpoint::list(&ck).into_iter().next().ok_or_else(|| {
                TrainError::Checkpoint(format!(
                    "`{}` holds no policy (no best.json, no checkpoint); is it a run folder?",
                    dir.display()
                ))
            })?;
            (ck, stem)
        };
        let sidecar = checkpoint::load_sidecar(&base, &stem, Some(program))?;
        let (net, _) = checkpoint::load_net(&base, &stem, &sidecar)?;
        let policy = NetPolicy::new(&net, "ppo")?;
        Ok(LoadedPolicy { net, sidecar, stem, policy })
    }

    /// The environment the policy observes as it was trained (layout, reward
    /// weights), at time step `dt` and episode length `horizon`.
    pub fn env_config(&self, program: &Program, dt: f64, horizon: f64) -> EnvConfig {
        env_config(&self.sidecar.config, program, dt, horizon)
    }

    /// The run's own evaluation protocol: time step and episode length of
    /// its periodic evaluation (the one that selected `best`).
    pub fn eval_protocol(&self) -> (f64, f64) {
        (self.sidecar.config.eval_dt, self.sidecar.config.eval_horizon)
    }

    /// A fresh copy of the deterministic policy (cheap: the weights are shared).
    pub fn policy(&self) -> NetPolicy {
        self.policy.clone()
    }
}

/// Evaluates network `net` of a run configured by `cfg` deterministically
/// under `protocol` (the runtime's one evaluation function).
pub fn evaluate_net(
    net: &ActorCritic,
    program: &Arc<Program>,
    cfg: &TrainConfig,
    protocol: &Protocol,
) -> Result<Evaluation, TrainError> {
    let base = NetPolicy::new(net, "ppo")?;
    let ecfg = env_config(cfg, program, protocol.dt, protocol.horizon);
    let make = || Box::new(base.clone()) as Box<dyn Policy>;
    Ok(evaluate(program, &ecfg, protocol, &make, Hooks::default())?)
}
