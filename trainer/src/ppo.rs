//! Autoregressive maskable PPO: one transition per robot decision, the
//! current robot's mask selecting its block of the shared action table.

use crate::adam::Adam;
use crate::buffer::{gae, Buffer};
use crate::config::{Discount, TrainConfig};
use crate::grad::{self, Minibatch};
use crate::net::{self, ActorCritic};
use crate::rng::Rng;
use candle_core::{Device, Tensor};
use ctool_program::model::{Command, RewardWeights};
use ctool_program::Program;
use ctool_runtime::{Env, EnvConfig, EnvSnapshot, ObsKind, RngMode};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// A trainer error.
#[derive(Debug)]
pub enum TrainError {
    /// A tensor operation failed.
    Candle(candle_core::Error),
    /// Bad configuration or environment.
    Config(String),
    /// Reading or writing run files failed.
    Io(String),
    /// A checkpoint is unusable.
    Checkpoint(String),
}

impl std::fmt::Display for TrainError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrainError::Candle(e) => write!(f, "tensor error: {e}"),
            TrainError::Config(e) => write!(f, "{e}"),
            TrainError::Io(e) => write!(f, "{e}"),
            TrainError::Checkpoint(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TrainError {}

impl From<candle_core::Error> for TrainError {
    fn from(e: candle_core::Error) -> Self {
        TrainError::Candle(e)
    }
}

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

/// The rows of one minibatch, gathered from the rollout buffer into
/// reused vectors.
struct MinibatchRows {
    obs: Vec<f32>,
    masks: Vec<bool>,
    actions: Vec<u32>,
    old_logp: Vec<f32>,
    adv: Vec<f32>,
    returns: Vec<f32>,
}

impl MinibatchRows {
    fn with_capacity(b: usize, l: usize, na: usize) -> Self {
        MinibatchRows {
            obs: Vec::with_capacity(b * l),
            masks: Vec::with_capacity(b * na),
            actions: Vec::with_capacity(b),
            old_logp: Vec::with_capacity(b),
            adv: Vec::with_capacity(b),
            returns: Vec::with_capacity(b),
        }
    }

    /// Copies `rows` of `src` (row-major, `l` observations and `na` mask
    /// entries per row); the per-row fields that `src` leaves empty stay empty.
    fn gather(&mut self, src: &Minibatch<'_>, rows: &[u32], l: usize, na: usize) {
        self.obs.clear();
        self.masks.clear();
        self.actions.clear();
        self.old_logp.clear();
        self.adv.clear();
        self.returns.clear();
        let pick = |v: &[f32], k: usize, out: &mut Vec<f32>| {
            if !v.is_empty() {
                out.push(v[k]);
            }
        };
        for &k in rows {
            let k = k as usize;
            self.obs.extend_from_slice(&src.obs[k * l..(k + 1) * l]);
            self.masks.extend_from_slice(&src.masks[k * na..(k + 1) * na]);
            self.actions.push(src.actions[k]);
            pick(src.old_logp, k, &mut self.old_logp);
            pick(src.adv, k, &mut self.adv);
            pick(src.returns, k, &mut self.returns);
        }
    }

    /// The gathered rows as a minibatch.
    fn view(&self) -> Minibatch<'_> {
        Minibatch {
            obs: &self.obs,
            masks: &self.masks,
            actions: &self.actions,
            old_logp: &self.old_logp,
            adv: &self.adv,
            returns: &self.returns,
        }
    }
}

/// Normalises advantages to mean 0 and (sample) standard deviation 1.
pub fn normalise(a: &mut [f32]) {
    let n = a.len() as f32;
    let mean = a.iter().sum::<f32>() / n;
    let var = a.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / (n - 1.0);
    let sd = var.sqrt() + 1e-8;
    for x in a.iter_mut() {
        *x = (*x - mean) / sd;
    }
}

/// The seed of episode `k` of env `i`.
pub fn episode_seed(seed: u64, i: usize, k: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ ((i as u64) << 40) ^ k
}

/// The reward weights of a run.
pub fn reward_weights(cfg: &TrainConfig, p: &Program) -> RewardWeights {
    match cfg.reward {
        None => p.reward,
        Some(r) => RewardWeights {
            completion: r.completion,
            progress: r.progress,
            idle_move: r.idle_move,
            prediction_move: r.prediction_move,
            parallel_processing: r.parallel_processing,
            pending_time: r.pending_time,
        },
    }
}

/// The environment configuration of a run (training or evaluation).
pub fn env_config(cfg: &TrainConfig, p: &Program, dt: f64, horizon: f64) -> EnvConfig {
    let mut c = EnvConfig::from_program(p);
    c.dt = dt;
    c.horizon = horizon;
    c.rng = RngMode::Seeded;
    c.reward = reward_weights(cfg, p);
    c.obs = ObsKind::parse(&cfg.obs).unwrap_or_default();
    c
}

/// The no-op of the current robot.
pub fn noop_of(env: &Env) -> usize {
    let p = env.program();
    p.robot_actions(env.current_robot()).find(|&a| p.actions[a].command == Command::NoOp).unwrap_or(0)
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
    envs: Vec<Env>,
    rng: Rng,
    dev: Device,
    /// Updates done.
    pub updates: u64,
    /// Stored transitions.
    pub steps: u64,
    /// Sub-steps simulated.
    pub substeps: u64,
    episodes: Vec<u64>,
    ep_returns: Vec<f64>,
    /// Best evaluation UPEH so far.
    pub best_upeh: Option<f64>,
    wall_before: f64,
    buf: Buffer,
    final_obs: Vec<(usize, Vec<f32>)>,
    finished: Vec<(f64, u32)>,
}

impl Trainer {
    /// A fresh trainer: networks initialised from the seed, envs reset.
    pub fn new(program: Arc<Program>, cfg: TrainConfig) -> Result<Self, TrainError> {
        cfg.validate().map_err(TrainError::Config)?;
        let dev = Device::Cpu;
        let mut rng = Rng::new(cfg.seed, 0x7a1);
        let obs_len = program.observation.len as usize;
        let n_act = program.actions.len();
        let net = ActorCritic::new(obs_len, n_act, &cfg.hidden, cfg.shared, &mut rng, &dev)?;
        let opt = Adam::new(net.named_vars(), cfg.lr, cfg.adam_eps)?;
        let ecfg = env_config(&cfg, &program, cfg.dt, cfg.horizon);
        let mut envs = Vec::with_capacity(cfg.n_envs);
        for i in 0..cfg.n_envs {
            let mut c = ecfg.clone();
            c.stream = i as u64;
            let mut e = Env::new(program.clone(), c).map_err(|e| TrainError::Config(e.to_string()))?;
            e.reset(episode_seed(cfg.seed, i, 0));
            envs.push(e);
        }
        let mut t = Trainer {
            episodes: vec![0; cfg.n_envs],
            ep_returns: vec![0.0; cfg.n_envs],
            cfg,
            program,
            net,
            opt,
            envs,
            rng,
            dev,
            updates: 0,
            steps: 0,
            substeps: 0,
            best_upeh: None,
            wall_before: 0.0,
            buf: Buffer::default(),
            final_obs: Vec::new(),
            finished: Vec::new(),
        };
        for i in 0..t.envs.len() {
            t.skip_forced_at_start(i);
        }
        Ok(t)
    }

    /// Wall seconds spent in rollouts and updates so far (earlier sessions
    /// of a resumed run included; evaluations and checkpoints excluded).
    pub fn wall_s(&self) -> f64 {
        self.wall_before
    }

    /// The device (CPU).
    pub fn device(&self) -> &Device {
        &self.dev
    }

    /// The state to checkpoint.
    pub fn state(&self) -> TrainerState {
        TrainerState {
            updates: self.updates,
            steps: self.steps,
            substeps: self.substeps,
            adam_t: self.opt.t,
            rng: self.rng.clone(),
            envs: self.envs.iter().map(Env::snapshot).collect(),
            episodes: self.episodes.clone(),
            ep_returns: self.ep_returns.clone(),
            best_upeh: self.best_upeh,
            wall_s: self.wall_before,
        }
    }

    /// Restores a checkpointed state (the weights and moments are loaded
    /// separately into `net` and `opt`).
    pub fn restore(&mut self, s: &TrainerState) -> Result<(), TrainError> {
        if s.envs.len() != self.envs.len() {
            return Err(TrainError::Checkpoint(format!(
                "the checkpoint has {} environments, the configuration {}",
                s.envs.len(),
                self.envs.len()
            )));
        }
        for (e, snap) in self.envs.iter_mut().zip(&s.envs) {
            e.restore(snap).map_err(|e| TrainError::Checkpoint(e.to_string()))?;
        }
        self.updates = s.updates;
        self.steps = s.steps;
        self.substeps = s.substeps;
        self.opt.t = s.adam_t;
        self.rng = s.rng.clone();
        self.episodes = s.episodes.clone();
        self.ep_returns = s.ep_returns.clone();
        self.best_upeh = s.best_upeh;
        self.wall_before = s.wall_s;
        Ok(())
    }

    fn step_discount(&self, time_advanced: f64) -> f64 {
        match self.cfg.discount {
            Discount::Substep => self.cfg.gamma,
            Discount::Time => self.cfg.gamma.powf(time_advanced),
        }
    }

    fn skip_forced_at_start(&mut self, i: usize) {
        if !self.cfg.skip_forced {
            return;
        }
        while !self.envs[i].ended() && self.envs[i].forced() {
            let a = noop_of(&self.envs[i]);
            let r = self.envs[i].step(a);
            self.substeps += 1;
            self.ep_returns[i] += r.reward;
            if r.terminated || r.truncated {
                self.end_episode(i);
                return;
            }
        }
    }

    fn end_episode(&mut self, i: usize) {
        self.finished.push((self.ep_returns[i], self.envs[i].done_count()));
        self.ep_returns[i] = 0.0;
        self.episodes[i] += 1;
        let seed = episode_seed(self.cfg.seed, i, self.episodes[i]);
        self.envs[i].reset(seed);
        self.skip_forced_at_start(i);
    }

    fn obs_tensor(&self, rows: &[f32]) -> Result<Tensor, TrainError> {
        let l = self.program.observation.len as usize;
        Ok(Tensor::from_slice(rows, (rows.len() / l, l), &self.dev)?)
    }

    /// Collects one rollout; `Ok(false)` when `stop` was raised (the envs are
    /// then restored to where the rollout began).
    fn rollout(&mut self, stop: &AtomicBool) -> Result<bool, TrainError> {
        let n = self.envs.len();
        let l = self.program.observation.len as usize;
        let na = self.program.actions.len();
        let before: Vec<EnvSnapshot> = self.envs.iter().map(Env::snapshot).collect();
        let (rng0, rets0, eps0, sub0, steps0) =
            (self.rng.clone(), self.ep_returns.clone(), self.episodes.clone(), self.substeps, self.steps);
        self.buf.clear();
        self.final_obs.clear();
        self.finished.clear();
        let mut obs = vec![0.0f32; n * l];
        let mut masks = vec![false; n * na];
        let mut actions = Vec::with_capacity(n);
        for _t in 0..self.cfg.n_steps {
            if stop.load(Ordering::Relaxed) {
                for (e, s) in self.envs.iter_mut().zip(&before) {
                    e.restore(s).map_err(|e| TrainError::Config(e.to_string()))?;
                }
                self.rng = rng0;
                self.ep_returns = rets0;
                self.episodes = eps0;
                self.substeps = sub0;
                self.steps = steps0;
                self.finished.clear();
                return Ok(false);
            }
            for (i, e) in self.envs.iter().enumerate() {
                for (d, s) in obs[i * l..(i + 1) * l].iter_mut().zip(e.obs()) {
                    *d = *s as f32;
                }
                masks[i * na..(i + 1) * na].copy_from_slice(e.mask());
            }
            let (logp, values) = self.net.infer(&self.obs_tensor(&obs)?, &masks)?;
            net::sample(&logp, &masks, na, &mut self.rng, &mut actions);
            for i in 0..n {
                let a = actions[i];
                self.buf.obs.extend_from_slice(&obs[i * l..(i + 1) * l]);
                self.buf.masks.extend_from_slice(&masks[i * na..(i + 1) * na]);
                self.buf.actions.push(a as u32);
                self.buf.logp.push(logp[i * na + a]);
                self.buf.values.push(values[i]);
                let res = self.envs[i].step(a);
                self.substeps += 1;
                self.ep_returns[i] += res.reward;
                let mut reward = res.reward;
                let mut disc = self.step_discount(res.time_advanced);
                let (mut term, mut trunc) = (res.terminated, res.truncated);
                while self.cfg.skip_forced && !(term || trunc) && self.envs[i].forced() {
                    let a = noop_of(&self.envs[i]);
                    let r = self.envs[i].step(a);
                    self.substeps += 1;
                    self.ep_returns[i] += r.reward;
                    reward += disc * r.reward;
                    disc *= self.step_discount(r.time_advanced);
                    term = r.terminated;
                    trunc = r.truncated;
                }
                self.buf.rewards.push(reward as f32);
                self.buf.discounts.push(disc as f32);
                self.buf.terminated.push(term);
                self.buf.truncated.push(trunc);
                self.buf.final_values.push(0.0);
                if trunc {
                    let k = self.buf.len() - 1;
                    self.final_obs.push((k, self.envs[i].obs().iter().map(|&v| v as f32).collect()));
                }
                if term || trunc {
                    self.end_episode(i);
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
        let n = self.envs.len();
        let l = self.program.observation.len as usize;
        let na = self.program.actions.len();
        // Values for bootstrapping: the last observations and the final
        // observations of truncated episodes.
        let mut last = Vec::with_capacity(n * l);
        for e in &self.envs {
            last.extend(e.obs().iter().map(|&v| v as f32));
        }
        let last_values = self.net.value(&self.obs_tensor(&last)?)?.to_vec1::<f32>()?;
        if !self.final_obs.is_empty() {
            let rows: Vec<f32> = self.final_obs.iter().flat_map(|(_, o)| o.iter().copied()).collect();
            let v = self.net.value(&self.obs_tensor(&rows)?)?.to_vec1::<f32>()?;
            for ((k, _), v) in self.final_obs.iter().zip(v) {
                self.buf.final_values[*k] = v;
            }
        }
        let (adv, ret) = gae(&self.buf, n, &last_values, self.cfg.gae_lambda as f32);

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
                let (grads, st) =
                    grad::ppo_grads(&self.net, &mb.view(), clip, self.cfg.ent_coef as f32, self.cfg.vf_coef as f32)?;
                self.opt.step_flat(grads.into_iter().map(Some).collect(), Some(self.cfg.max_grad_norm))?;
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

impl Trainer {
    /// Behaviour cloning: imitates a baseline's decisions (cross-entropy of
    /// the masked policy on the teacher's action) and fits the critic to the
    /// teacher's discounted returns, on separate environments. Returns the
    /// final imitation accuracy.
    pub fn pretrain(&mut self, teacher: &str, decisions: usize, epochs: usize, lr: f64) -> Result<f64, TrainError> {
        let p = self.program.clone();
        let l = p.observation.len as usize;
        let na = p.actions.len();
        let Some(mut pol) = ctool_runtime::policy::by_name(teacher, &p, self.cfg.seed) else {
            return Err(TrainError::Config(format!("unknown teacher `{teacher}`")));
        };
        let ecfg = env_config(&self.cfg, &p, self.cfg.dt, self.cfg.horizon);
        let mut env = Env::new(p.clone(), ecfg).map_err(|e| TrainError::Config(e.to_string()))?;
        let (mut obs, mut masks, mut acts, mut rets) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut episode = 0u64;
        while acts.len() < decisions {
            env.reset(episode_seed(self.cfg.seed ^ 0xbc, 0, episode));
            pol.reset(episode);
            episode += 1;
            let start = acts.len();
            let mut rewards: Vec<f64> = Vec::new();
            let mut discounts: Vec<f64> = Vec::new();
            loop {
                let a = pol.act(&env);
                let store = !(self.cfg.skip_forced && env.forced());
                if store {
                    obs.extend(env.obs().iter().map(|&v| v as f32));
                    masks.extend_from_slice(env.mask());
                    acts.push(a as u32);
                    rewards.push(0.0);
                    discounts.push(1.0);
                }
                let r = env.step(a);
                if let (Some(rw), Some(d)) = (rewards.last_mut(), discounts.last_mut()) {
                    *rw += *d * r.reward;
                    *d *= self.step_discount(r.time_advanced);
                }
                if r.terminated || r.truncated {
                    break;
                }
            }
            // Discounted returns of the stored decisions.
            let mut g = 0.0;
            let mut ep_rets = vec![0.0f32; rewards.len()];
            for k in (0..rewards.len()).rev() {
                g = rewards[k] + discounts[k] * g;
                ep_rets[k] = g as f32;
            }
            debug_assert_eq!(acts.len() - start, ep_rets.len());
            rets.extend(ep_rets);
        }
        let n = acts.len();
        let saved_lr = self.opt.lr;
        self.opt.lr = lr;
        let mut idx: Vec<u32> = (0..n as u32).collect();
        let mut acc = 0.0;
        let all = Minibatch { obs: &obs, masks: &masks, actions: &acts, old_logp: &[], adv: &[], returns: &rets };
        let mut mb = MinibatchRows::with_capacity(self.cfg.batch_size, l, na);
        for _ in 0..epochs {
            self.rng.shuffle(&mut idx);
            let (mut hits, mut seen) = (0usize, 0usize);
            for chunk in idx.chunks(self.cfg.batch_size) {
                mb.gather(&all, chunk, l, na);
                let (grads, h) = grad::clone_grads(
                    &self.net,
                    &mb.obs,
                    &mb.masks,
                    &mb.actions,
                    &mb.returns,
                    self.cfg.vf_coef as f32,
                )?;
                self.opt.step_flat(grads.into_iter().map(Some).collect(), Some(self.cfg.max_grad_norm))?;
                hits += h;
                seen += chunk.len();
            }
            acc = hits as f64 / seen.max(1) as f64;
        }
        self.opt.lr = saved_lr;
        // Fresh moments for PPO: the cloning steps used another learning rate.
        self.opt = Adam::new(self.net.named_vars(), self.cfg.lr, self.cfg.adam_eps)?;
        Ok(acc)
    }
}

/// The deterministic policy: arg-max over the legal actions of the network's
/// logits (forced decisions skip the network). Inference runs in plain Rust
/// on a copy of the actor's weights.
pub struct NetPolicy {
    actor: net::FastActor,
    obs: Vec<f32>,
    scratch: Vec<f32>,
    logits: Vec<f32>,
    out: Vec<usize>,
    name: String,
}

impl NetPolicy {
    /// Wraps a network.
    pub fn new(net: ActorCritic, name: impl Into<String>) -> Self {
        let actor = net::FastActor::new(&net).expect("the actor's weights are f32 matrices");
        NetPolicy {
            actor,
            obs: Vec::new(),
            scratch: Vec::new(),
            logits: Vec::new(),
            out: Vec::new(),
            name: name.into(),
        }
    }

    fn choose(&mut self, env: &Env) -> usize {
        if env.forced() {
            return noop_of(env);
        }
        self.obs.clear();
        self.obs.extend(env.obs().iter().map(|&v| v as f32));
        // Only the current robot's block can be legal.
        let block = env.program().robot_actions(env.current_robot());
        self.actor.logits_range(&self.obs, block.clone(), &mut self.scratch, &mut self.logits);
        // The arg-max of the masked distribution is the arg-max of the
        // logits over the valid actions.
        net::argmax(&self.logits, &env.mask()[block.clone()], block.len(), &mut self.out);
        block.start + self.out[0]
    }
}

impl ctool_runtime::Policy for NetPolicy {
    fn act(&mut self, env: &Env) -> usize {
        self.choose(env)
    }
    fn name(&self) -> &str {
        &self.name
    }
}

/// Evaluates a network deterministically: `episodes` episodes at `dt` and
/// `horizon`, seeds `first_seed`, `first_seed + 1`, ...
pub fn evaluate(
    net: &ActorCritic,
    program: &Arc<Program>,
    cfg: &TrainConfig,
    dt: f64,
    horizon: f64,
    episodes: usize,
    first_seed: u64,
) -> Result<Vec<ctool_runtime::eval::EpisodeStats>, TrainError> {
    let ecfg = env_config(cfg, program, dt, horizon);
    let mut env = Env::new(program.clone(), ecfg).map_err(|e| TrainError::Config(e.to_string()))?;
    let mut pol = NetPolicy::new(net.clone(), "ppo");
    Ok((0..episodes as u64)
        .map(|k| ctool_runtime::eval::run_episode(&mut env, &mut pol, first_seed + k, |_, _| {}))
        .collect())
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
