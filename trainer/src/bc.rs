//! Behaviour cloning: a warm start that imitates a baseline scheduler
//! before PPO. The teacher's episodes run on a one-env [`VecEnv`] with the
//! run's own options, so the stored decisions, rewards and discounts are
//! those PPO would store.

use crate::adam::Adam;
use crate::buffer::MinibatchRows;
use crate::config::env_config;
use crate::error::TrainError;
use crate::grad::{self, Minibatch};
use crate::ppo::{vec_options, Trainer};
use ctool_runtime::VecEnv;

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

impl Trainer {
    /// Records at least `decisions` decisions (whole episodes) of baseline
    /// `teacher` at the run's training time step and episode length, skipping
    /// forced decisions as the rollouts do. Episode `k` has seed
    /// `episode_seed(seed ^ 0xbc, 0, k)`: apart from the rollouts' seeds.
    pub fn demonstrations(&self, teacher: &str, decisions: usize) -> Result<Demonstrations, TrainError> {
        let p = self.program.clone();
        let (l, na) = (p.observation.len as usize, p.actions.len());
        let Some(mut pol) = ctool_runtime::policy::by_name(teacher, &p, self.cfg.seed) else {
            let names: Vec<&str> = ctool_runtime::policy::BASELINES.iter().map(|b| b.0).collect();
            return Err(TrainError::Config(format!(
                "unknown teacher `{teacher}` for `pretrain`; baselines: {}",
                names.join(", ")
            )));
        };
        let ecfg = env_config(&self.cfg, &p, self.cfg.dt, self.cfg.horizon);
        let mut vec = VecEnv::new(p.clone(), ecfg, 1, self.cfg.seed ^ 0xbc, vec_options(&self.cfg))?;
        let mut d = Demonstrations::default();
        let (mut rewards, mut discounts) = (Vec::new(), Vec::new());
        pol.reset(0);
        loop {
            let a = pol.act(&vec.envs()[0]);
            d.obs.extend_from_slice(&vec.obs[..l]);
            d.masks.extend_from_slice(&vec.masks[..na]);
            d.actions.push(a.0);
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
                    return Ok(d);
                }
                pol.reset(d.episodes);
            }
        }
    }

    /// Behaviour cloning: imitates a baseline's decisions (cross-entropy of
    /// the masked policy on the teacher's action) and fits the critic to the
    /// teacher's discounted returns, on separate environments. Returns the
    /// final imitation accuracy.
    pub fn pretrain(&mut self, teacher: &str, decisions: usize, epochs: usize, lr: f64) -> Result<f64, TrainError> {
        let d = self.demonstrations(teacher, decisions)?;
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
        // Fresh moments for PPO: the cloning steps used another learning rate.
        self.opt = Adam::new(self.net.named_vars(), self.cfg.lr, self.cfg.adam_eps)?;
        Ok(acc)
    }
}
