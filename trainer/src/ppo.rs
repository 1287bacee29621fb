//! Autoregressive maskable PPO: one transition per robot decision, the
//! current robot's mask selecting its block of the shared action table.
//! Rollouts run on a [`VecEnv`] that skips forced decisions.

use crate::adam::Adam;
use crate::buffer::{gae, normalise, Buffer, Lambda, MinibatchRows};
use crate::config::env_config;
use crate::config::{Discount, TrainConfig};
use crate::error::TrainError;
use crate::grad::Minibatch;
use crate::net::{self, ActorCritic};
use crate::rng::Rng;
use crate::shard::{self, Threads};
use candle_core::{Device, Tensor};
use ctool_program::{ActionId, Program};
use ctool_runtime::vec_env::{self, VecEnvOptions, VecEnvSnapshot};
use ctool_runtime::{EnvSnapshot, VecEnv};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Statistics of one PPO update.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct UpdateStats {
    /// Updates done (1-based).
    pub update: u64,
    /// Stored transitions so far.
    pub step: u64,
    /// Simulator sub-steps so far (forced ones included).
    pub substeps: u64,
    /// Episodes finished in this update's rollout.
    pub episodes: u64,
    /// Mean return of those episodes.
    pub return_mean: Option<f64>,
    /// Mean wafers of those episodes.
    pub wafers_mean: Option<f64>,
    /// Mean clipped-surrogate loss.
    pub policy_loss: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean entropy of the masked policy.
    pub entropy: f64,
    /// Mean approximate KL (old || new).
    pub approx_kl: f64,
    /// Fraction of clipped ratios.
    pub clip_frac: f64,
    /// Transitions per second of wall time (rollout and update).
    pub steps_per_s: f64,
    /// Wall time of the run so far, s.
    pub wall_s: f64,
}

/// What the trainer saves to resume exactly.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrainerState {
    /// Updates done.
    pub updates: u64,
    /// Stored transitions.
    pub steps: u64,
    /// Sub-steps simulated.
    pub substeps: u64,
    /// Adam steps.
    pub adam_t: u64,
    /// The trainer's generator.
    pub rng: Rng,
    /// Every env.
    pub envs: Vec<EnvSnapshot>,
    /// Episodes finished per env.
    pub episodes: Vec<u64>,
    /// Return of the running episode per env.
    pub ep_returns: Vec<f64>,
    /// Best evaluation so far.
    pub best_upeh: Option<f64>,
    /// Wall seconds of earlier sessions.
    pub wall_s: f64,
}

/// A PPO trainer for one program.
pub struct Trainer {
    /// Configuration.
    pub cfg: TrainConfig,
    /// The program.
    pub program: Arc<Program>,
    /// The network.
    pub net: ActorCritic,
    /// The optimiser.
    pub opt: Adam,
    vec: VecEnv,
    pub(crate) rng: Rng,
    dev: Device,
    /// Updates done.
    pub updates: u64,
    /// Stored transitions.
    pub steps: u64,
    /// Sub-steps simulated.
    pub substeps: u64,
    /// Best evaluation UPEH so far.
    pub best_upeh: Option<f64>,
    wall_before: f64,
    buf: Buffer,
    final_obs: Vec<(usize, Vec<f32>)>,
    finished: Vec<(f64, u32)>,
    actions: Vec<usize>,
    ids: Vec<ActionId>,
    threads: Threads,
}

/// The rollout environments' options for a configuration.
pub fn vec_options(cfg: &TrainConfig) -> VecEnvOptions {
    VecEnvOptions {
        skip_forced: cfg.skip_forced,
        discount: match cfg.discount {
            Discount::Substep => vec_env::Discount::Substep(cfg.gamma),
            Discount::Time => vec_env::Discount::Time(cfg.gamma),
        },
    }
}

impl Trainer {
    /// A fresh trainer: networks initialised from the seed, envs reset.
    pub fn new(program: Arc<Program>, cfg: TrainConfig) -> Result<Self, TrainError> {
        cfg.validate().map_err(|e| TrainError::Config(e.to_string()))?;
        let dev = Device::Cpu;
        let mut rng = Rng::new(cfg.seed, 0x7a1);
        let obs_len = program.observation.len as usize;
        let n_act = program.actions.len();
        let net = ActorCritic::new(obs_len, n_act, &cfg.hidden, cfg.shared, &mut rng, &dev)?;
        let opt = Adam::new(net.named_vars(), cfg.lr, cfg.adam_eps)?;
        let ecfg = env_config(&cfg, &program, cfg.dt, cfg.horizon);
        let vec = VecEnv::new(program.clone(), ecfg, cfg.n_envs, cfg.seed, vec_options(&cfg))?;
        // The forced decisions skipped at the first reset count as simulated.
        let substeps = vec.substeps.iter().map(|&k| k as u64).sum();
        Ok(Trainer {
            cfg,
            program,
            net,
            opt,
            vec,
            rng,
            dev,
            updates: 0,
            steps: 0,
            substeps,
            best_upeh: None,
            wall_before: 0.0,
            buf: Buffer::default(),
            final_obs: Vec::new(),
            finished: Vec::new(),
            actions: Vec::new(),
            ids: Vec::new(),
            threads: Threads::default(),
        })
    }

    /// Wall seconds spent in rollouts and updates so far (earlier sessions
    /// of a resumed run included; evaluations and checkpoints excluded).
    pub fn wall_s(&self) -> f64 {
        self.wall_before
    }

    /// Runs the configuration's shards on `n` threads (default 1). The
    /// results do not depend on it (see [`crate::shard`]).
    pub fn set_threads(&mut self, n: usize) -> Result<(), TrainError> {
        self.threads = Threads::new(n).map_err(|e| TrainError::Config(format!("cannot start {n} threads: {e}")))?;
        Ok(())
    }

    /// The threads the shards run on.
    pub fn threads(&self) -> usize {
        self.threads.count()
    }

    pub(crate) fn threads_handle(&self) -> Threads {
        self.threads.clone()
    }

    /// The device (CPU).
    pub fn device(&self) -> &Device {
        &self.dev
    }

    /// The last rollout's transitions.
    pub fn buffer(&self) -> &Buffer {
        &self.buf
    }

    /// The last rollout's truncated transitions and the final observation of
    /// each (the value bootstrapped there).
    pub fn final_observations(&self) -> &[(usize, Vec<f32>)] {
        &self.final_obs
    }

    /// The state to checkpoint.
    pub fn state(&self) -> TrainerState {
        let v = self.vec.snapshot();
        TrainerState {
            updates: self.updates,
            steps: self.steps,
            substeps: self.substeps,
            adam_t: self.opt.t,
            rng: self.rng.clone(),
            envs: v.envs,
            episodes: v.episodes,
            ep_returns: v.returns,
            best_upeh: self.best_upeh,
            wall_s: self.wall_before,
        }
    }

    /// Restores a checkpointed state (the weights and moments are loaded
    /// separately into `net` and `opt`).
    pub fn restore(&mut self, s: &TrainerState) -> Result<(), TrainError> {
        if s.envs.len() != self.vec.len() {
            return Err(TrainError::Checkpoint(format!(
                "the checkpoint has {} environments, the configuration {}",
                s.envs.len(),
                self.vec.len()
            )));
        }
        let snap = VecEnvSnapshot { envs: s.envs.clone(), episodes: s.episodes.clone(), returns: s.ep_returns.clone() };
        self.vec.restore(&snap).map_err(|e| TrainError::Checkpoint(e.to_string()))?;
        self.updates = s.updates;
        self.steps = s.steps;
        self.substeps = s.substeps;
        self.opt.t = s.adam_t;
        self.rng = s.rng.clone();
        self.best_upeh = s.best_upeh;
        self.wall_before = s.wall_s;
        Ok(())
    }

    fn obs_tensor(&self, rows: &[f32]) -> Result<Tensor, TrainError> {
        let l = self.program.observation.len as usize;
        Ok(Tensor::from_slice(rows, (rows.len() / l, l), &self.dev)?)
    }

    /// Collects one rollout; `Ok(false)` when `stop` was raised (the envs are
    /// then restored to where the rollout began).
    fn rollout(&mut self, stop: &AtomicBool) -> Result<bool, TrainError> {
        let n = self.vec.len();
        let l = self.program.observation.len as usize;
        let na = self.program.actions.len();
        let before = self.vec.snapshot();
        let (rng0, sub0, steps0) = (self.rng.clone(), self.substeps, self.steps);
        self.buf.clear();
        self.final_obs.clear();
        self.finished.clear();
        self.ids.resize(n, ActionId(0));
        for _t in 0..self.cfg.n_steps {
            if stop.load(Ordering::Relaxed) {
                self.vec.restore(&before).map_err(|e| TrainError::Config(e.to_string()))?;
                self.rng = rng0;
                self.substeps = sub0;
                self.steps = steps0;
                self.finished.clear();
                return Ok(false);
            }
            let (logp, values) =
                shard::infer(&self.net, &self.threads, self.cfg.shards, &self.vec.obs, &self.vec.masks, l, na)?;
            net::sample(&logp, &self.vec.masks, na, &mut self.rng, &mut self.actions);
            for i in 0..n {
                let a = self.actions[i];
                self.buf.obs.extend_from_slice(&self.vec.obs[i * l..(i + 1) * l]);
                self.buf.masks.extend_from_slice(&self.vec.masks[i * na..(i + 1) * na]);
                self.buf.actions.push(a as u32);
                self.buf.logp.push(logp[i * na + a]);
                self.buf.values.push(values[i]);
                self.ids[i] = ActionId::from_index(a);
            }
            let (vec, ids) = (&mut self.vec, &self.ids);
            self.threads.install(|| vec.step(ids));
            // Transition `base + i` is env `i`'s decision of this round.
            let base = self.buf.len() - n;
            for i in 0..n {
                self.substeps += self.vec.substeps[i] as u64;
                let (term, trunc) = (self.vec.terminated[i], self.vec.truncated[i]);
                self.buf.rewards.push(self.vec.rewards[i] as f32);
                self.buf.discounts.push(self.vec.discounts[i] as f32);
                self.buf.terminated.push(term);
                self.buf.truncated.push(trunc);
                self.buf.final_values.push(0.0);
                if trunc {
                    self.final_obs.push((base + i, self.vec.final_obs[i * l..(i + 1) * l].to_vec()));
                }
                if term || trunc {
                    self.finished.push((self.vec.final_returns[i], self.vec.final_wafers[i]));
                }
            }
            self.steps += n as u64;
        }
        Ok(true)
    }

    /// One update: rollout, GAE, `n_epochs` of minibatch PPO. `Ok(None)` when
    /// `stop` interrupted the rollout (nothing changed).
    pub fn update(&mut self, stop: &AtomicBool) -> Result<Option<UpdateStats>, TrainError> {
        let t0 = Instant::now();
        let steps0 = self.steps;
        if !self.rollout(stop)? {
            return Ok(None);
        }
        let n = self.vec.len();
        let l = self.program.observation.len as usize;
        let na = self.program.actions.len();
        // Values for bootstrapping: the last observations and the final
        // observations of truncated episodes.
        let last_values = self.net.value(&self.obs_tensor(&self.vec.obs)?)?.to_vec1::<f32>()?;
        if !self.final_obs.is_empty() {
            let rows: Vec<f32> = self.final_obs.iter().flat_map(|(_, o)| o.iter().copied()).collect();
            let v = self.net.value(&self.obs_tensor(&rows)?)?.to_vec1::<f32>()?;
            for ((k, _), v) in self.final_obs.iter().zip(v) {
                self.buf.final_values[*k] = v;
            }
        }
        let lambda = Lambda::new(
            self.cfg.gae_lambda,
            self.cfg.gamma,
            self.cfg.gae_lambda_unit == crate::config::LambdaUnit::Discount,
        );
        let (adv, ret) = gae(&self.buf, n, &last_values, lambda);

        self.opt.lr = self.cfg.lr_at(steps0);
        let total = self.buf.len();
        let mut idx: Vec<u32> = (0..total as u32).collect();
        let (mut pl, mut vl, mut ent, mut kl, mut cf, mut nb) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let clip = self.cfg.clip as f32;
        let bs = self.cfg.batch_size;
        let mut mb = MinibatchRows::with_capacity(bs, l, na);
        let all = Minibatch {
            obs: &self.buf.obs,
            masks: &self.buf.masks,
            actions: &self.buf.actions,
            old_logp: &self.buf.logp,
            adv: &adv,
            returns: &ret,
        };
        for _ in 0..self.cfg.n_epochs {
            self.rng.shuffle(&mut idx);
            for chunk in idx.chunks(bs) {
                mb.gather(&all, chunk, l, na);
                if self.cfg.norm_adv && chunk.len() > 1 {
                    normalise(&mut mb.adv);
                }
                let coef = (clip, self.cfg.ent_coef as f32, self.cfg.vf_coef as f32);
                let (grads, st) = shard::ppo_grads(&self.net, &self.threads, self.cfg.shards, &mb.view(), coef, l, na)?;
                if !(st.policy_loss.is_finite() && st.value_loss.is_finite()) {
                    // Stop before the update writes NaN into the weights.
                    return Err(TrainError::Diverged {
                        update: self.updates + 1,
                        what: format!("policy loss {}, value loss {}", st.policy_loss, st.value_loss),
                    });
                }
                let (opt, max_norm) = (&mut self.opt, self.cfg.max_grad_norm);
                self.threads.install(|| opt.step_flat(grads.into_iter().map(Some).collect(), Some(max_norm)))?;
                pl += st.policy_loss;
                vl += st.value_loss;
                ent += st.entropy;
                kl += st.approx_kl;
                cf += st.clip_frac;
                nb += 1.0;
            }
        }
        self.updates += 1;
        let dt = t0.elapsed().as_secs_f64();
        self.wall_before += dt;
        let eps = self.finished.len() as u64;
        let mean =
            |f: &dyn Fn(&(f64, u32)) -> f64| (eps > 0).then(|| self.finished.iter().map(f).sum::<f64>() / eps as f64);
        Ok(Some(UpdateStats {
            update: self.updates,
            step: self.steps,
            substeps: self.substeps,
            episodes: eps,
            return_mean: mean(&|x| x.0),
            wafers_mean: mean(&|x| x.1 as f64),
            policy_loss: pl / nb,
            value_loss: vl / nb,
            entropy: ent / nb,
            approx_kl: kl / nb,
            clip_frac: cf / nb,
            steps_per_s: (self.steps - steps0) as f64 / dt,
            wall_s: self.wall_before,
        }))
    }
}

/// The softmax probabilities of the masked distribution for one observation
/// (tests and diagnostics).
pub fn probabilities(net: &ActorCritic, obs: &[f32], mask: &[bool]) -> Result<Vec<f32>, TrainError> {
    let dev = Device::Cpu;
    let x = Tensor::from_slice(obs, (1, obs.len()), &dev)?;
    let bias = net::mask_bias(mask, mask.len(), &dev)?;
    let f = net.forward(&x, &bias)?;
    Ok(f.logp.exp()?.squeeze(0)?.to_vec1::<f32>()?)
}
