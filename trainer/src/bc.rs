//! Behaviour cloning: a warm start that imitates a baseline scheduler
//! before PPO. The teacher's episodes run on a one-env [`VecEnv`] with the
//! run's own options, so the stored decisions, rewards and discounts are
//! those PPO would store.

use crate::adam::Adam;
use crate::buffer::MinibatchRows;
use crate::config::env_config;
use crate::error::TrainError;
use crate::grad::{self, Minibatch};
use crate::policy::NetPolicy;
use crate::ppo::{vec_options, Trainer};
use ctool_runtime::{Policy, VecEnv};

/// The teacher's demonstrations: observations, masks, actions and the
/// discounted returns that followed each decision.
#[derive(Clone, Debug, Default)]
pub struct Demonstrations {
    /// Observations, row-major.
    pub obs: Vec<f32>,
    /// Masks, row-major.
    pub masks: Vec<bool>,
    /// The teacher's actions.
    pub actions: Vec<u32>,
    /// Discounted return from each decision to the end of its episode.
    pub returns: Vec<f32>,
    /// Whole episodes recorded.
    pub episodes: u64,
}

impl Demonstrations {
    /// Appends another set (DAgger's aggregation).
    pub fn extend(&mut self, o: Demonstrations) {
        self.obs.extend_from_slice(&o.obs);
        self.masks.extend_from_slice(&o.masks);
        self.actions.extend_from_slice(&o.actions);
        self.returns.extend_from_slice(&o.returns);
        self.episodes += o.episodes;
    }
}

/// Records whole episodes until `decisions` decisions are stored: the
/// teacher's action is stored at every decision; the action taken is the
/// teacher's, or `actor`'s when given (DAgger: the learner's states, the
/// teacher's labels). Episode `k` has seed `episode_seed(seed, 0, k)`.
fn record(
    vec: &mut VecEnv,
    teacher: &mut dyn Policy,
    mut actor: Option<&mut NetPolicy>,
    decisions: usize,
    l: usize,
    na: usize,
) -> Demonstrations {
    let mut d = Demonstrations::default();
    let (mut rewards, mut discounts) = (Vec::new(), Vec::new());
    teacher.reset(0);
    loop {
        let label = teacher.act(&vec.envs()[0]);
        let a = match actor.as_deref_mut() {
            Some(p) => p.act(&vec.envs()[0]),
            None => label,
        };
        d.obs.extend_from_slice(&vec.obs[..l]);
        d.masks.extend_from_slice(&vec.masks[..na]);
        d.actions.push(label.0);
        vec.step(&[a]);
        rewards.push(vec.rewards[0]);
        discounts.push(vec.discounts[0]);
        if vec.terminated[0] || vec.truncated[0] {
            // Discounted returns of the episode's decisions.
            let mut g = 0.0;
            let start = d.returns.len();
            d.returns.resize(start + rewards.len(), 0.0);
            for k in (0..rewards.len()).rev() {
                g = rewards[k] + discounts[k] * g;
                d.returns[start + k] = g as f32;
            }
            rewards.clear();
            discounts.clear();
            d.episodes += 1;
            if d.actions.len() >= decisions {
                return d;
            }
            teacher.reset(d.episodes);
        }
    }
}

impl Trainer {
    fn teacher(&self, teacher: &str) -> Result<Box<dyn Policy>, TrainError> {
        ctool_runtime::policy::resolve(teacher, &self.program, self.cfg.seed).map_err(|e| {
            TrainError::Config(format!(
                "`pretrain`: the teacher is a baseline or the rollout planner (`rollout:...`): {e}"
            ))
        })
    }

    /// Records at least `decisions` decisions (whole episodes) of baseline
    /// `teacher` at the run's training time step and episode length, skipping
    /// forced decisions as the rollouts do. Episode `k` has seed
    /// `episode_seed(seed ^ 0xbc, 0, k)`: apart from the rollouts' seeds.
    pub fn demonstrations(&self, teacher: &str, decisions: usize) -> Result<Demonstrations, TrainError> {
        self.labelled(teacher, false, decisions, 0)
    }

    /// [`Trainer::demonstrations`] of DAgger round `round`: with `learner`,
    /// the current network (arg-max) chooses the actions and `teacher`
    /// labels the states it visits. Round `r` uses the seeds
    /// `seed ^ 0xbc ^ (r << 32)`. The teacher runs on the trainer's threads
    /// (the rollout planner simulates on them).
    pub fn labelled(
        &self,
        teacher: &str,
        learner: bool,
        decisions: usize,
        round: u64,
    ) -> Result<Demonstrations, TrainError> {
        let p = self.program.clone();
        let (l, na) = (p.observation.len as usize, p.actions.len());
        let mut pol = self.teacher(teacher)?;
        let ecfg = env_config(&self.cfg, &p, self.cfg.dt, self.cfg.horizon);
        let seed = self.cfg.seed ^ 0xbc ^ (round << 32);
        let mut vec = VecEnv::new(p.clone(), ecfg, 1, seed, vec_options(&self.cfg))?;
        let mut actor = if learner { Some(NetPolicy::new(&self.net, "learner")?) } else { None };
        Ok(self.threads_handle().install(|| record(&mut vec, pol.as_mut(), actor.as_mut(), decisions, l, na)))
    }

    /// Behaviour cloning with DAgger (`rounds` >= 1): round 0 clones the
    /// teacher's own episodes; each further round runs the network so far,
    /// labels the states it visits with the teacher's choices, adds them to
    /// the data and fits again (`epochs` over all of it). Returns the final
    /// imitation accuracy (on the aggregated data).
    pub fn pretrain_rounds(
        &mut self,
        teacher: &str,
        decisions: usize,
        epochs: usize,
        lr: f64,
        rounds: usize,
    ) -> Result<f64, TrainError> {
        let mut d = self.demonstrations(teacher, decisions)?;
        let mut acc = self.fit(&d, epochs, lr)?;
        for r in 1..rounds.max(1) {
            let more = self.labelled(teacher, true, decisions, r as u64)?;
            d.extend(more);
            acc = self.fit(&d, epochs, lr)?;
        }
        // Fresh moments for PPO: the cloning steps used another learning rate.
        self.opt = Adam::new(self.net.named_vars(), self.cfg.lr, self.cfg.adam_eps)?;
        Ok(acc)
    }

    /// Behaviour cloning: imitates a baseline's decisions (cross-entropy of
    /// the masked policy on the teacher's action) and fits the critic to the
    /// teacher's discounted returns, on separate environments. Returns the
    /// final imitation accuracy.
    pub fn pretrain(&mut self, teacher: &str, decisions: usize, epochs: usize, lr: f64) -> Result<f64, TrainError> {
        self.pretrain_rounds(teacher, decisions, epochs, lr, 1)
    }

    /// `epochs` of cloning over `d`; the imitation accuracy of the last.
    fn fit(&mut self, d: &Demonstrations, epochs: usize, lr: f64) -> Result<f64, TrainError> {
        let (l, na) = (self.program.observation.len as usize, self.program.actions.len());
        let n = d.actions.len();
        let saved_lr = self.opt.lr;
        self.opt.lr = lr;
        let mut idx: Vec<u32> = (0..n as u32).collect();
        let mut acc = 0.0;
        let all = Minibatch {
            obs: &d.obs,
            masks: &d.masks,
            actions: &d.actions,
            old_logp: &[],
            adv: &[],
            returns: &d.returns,
        };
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
        Ok(acc)
    }
}
