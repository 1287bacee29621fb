//! Vectorised environments: N independent [`Env`]s stepped in parallel
//! (rayon) into preallocated buffers, with automatic reset.

use crate::env::{Env, EnvConfig, EnvError};
use ctool_program::Program;
use rayon::prelude::*;
use std::sync::Arc;

/// N environments with flat buffers: `obs` is `n * obs_len` (f32, for the
/// trainer), `masks` is `n * n_actions`.
pub struct VecEnv {
    envs: Vec<Env>,
    /// Observations, env-major.
    pub obs: Vec<f32>,
    /// Masks of the current decision, env-major.
    pub masks: Vec<bool>,
    /// Reward of the last step per env.
    pub rewards: Vec<f64>,
    /// The last step ended the episode by itself.
    pub terminated: Vec<bool>,
    /// The last step hit the time limit.
    pub truncated: Vec<bool>,
    /// Observation at the end of the episode (before the automatic reset),
    /// valid where `terminated || truncated`.
    pub final_obs: Vec<f32>,
    /// Wafers completed in the episode that just ended, where it ended.
    pub final_wafers: Vec<u32>,
    /// Current robot per env.
    pub robots: Vec<u32>,
    episodes: Vec<u64>,
    seed: u64,
    obs_len: usize,
    n_actions: usize,
}

impl VecEnv {
    /// `n` environments; env `i` uses generator stream `i`.
    pub fn new(program: Arc<Program>, cfg: EnvConfig, n: usize, seed: u64) -> Result<VecEnv, EnvError> {
        let mut envs = Vec::with_capacity(n);
        for i in 0..n {
            let mut c = cfg.clone();
            c.stream = i as u64;
            envs.push(Env::new(program.clone(), c)?);
        }
        let obs_len = envs.first().map_or(0, |e| e.obs().len());
        let n_actions = program.actions.len();
        let mut v = VecEnv {
            envs,
            obs: vec![0.0; n * obs_len],
            masks: vec![false; n * n_actions],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![0.0; n * obs_len],
            final_wafers: vec![0; n],
            robots: vec![0; n],
            episodes: vec![0; n],
            seed,
            obs_len,
            n_actions,
        };
        v.reset();
        Ok(v)
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }
    /// Observation length.
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }
    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// The environments.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The seed of episode `k` of env `i`: distinct for every (env, episode).
    pub fn episode_seed(&self, i: usize, k: u64) -> u64 {
        self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ ((i as u64) << 40) ^ k
    }

    /// Resets every environment.
    pub fn reset(&mut self) {
        let seeds: Vec<u64> = (0..self.envs.len()).map(|i| self.episode_seed(i, self.episodes[i])).collect();
        let (ol, na) = (self.obs_len, self.n_actions);
        self.envs
            .par_iter_mut()
            .zip(self.obs.par_chunks_mut(ol.max(1)))
            .zip(self.masks.par_chunks_mut(na.max(1)))
            .zip(self.robots.par_iter_mut())
            .zip(seeds.par_iter())
            .for_each(|((((e, o), m), r), &s)| {
                e.reset(s);
                copy_out(e, o, m, r);
            });
    }

    /// Steps env `i` with `actions[i]`, in parallel; ended episodes are reset
    /// (their last observation goes to `final_obs`).
    pub fn step(&mut self, actions: &[usize]) {
        assert_eq!(actions.len(), self.envs.len(), "one action per env");
        let (ol, na) = (self.obs_len, self.n_actions);
        let base: Vec<u64> = (0..self.envs.len()).map(|i| self.episode_seed(i, 0)).collect();
        self.envs
            .par_iter_mut()
            .zip(self.obs.par_chunks_mut(ol.max(1)))
            .zip(self.final_obs.par_chunks_mut(ol.max(1)))
            .zip(self.masks.par_chunks_mut(na.max(1)))
            .zip(self.rewards.par_iter_mut())
            .zip(self.terminated.par_iter_mut())
            .zip(self.truncated.par_iter_mut())
            .zip(self.final_wafers.par_iter_mut())
            .zip(self.robots.par_iter_mut())
            .zip(self.episodes.par_iter_mut())
            .zip(actions.par_iter().zip(base.par_iter()))
            .for_each(|((((((((((e, o), fo), m), rw), te), tr), fw), rb), ep), (&a, &b))| {
                let res = e.step(a);
                *rw = res.reward;
                *te = res.terminated;
                *tr = res.truncated;
                if res.terminated || res.truncated {
                    for (d, s) in fo.iter_mut().zip(e.obs()) {
                        *d = *s as f32;
                    }
                    *fw = e.done_count();
                    *ep += 1;
                    e.reset(b ^ *ep);
                }
                copy_out(e, o, m, rb);
            });
    }
}

fn copy_out(e: &Env, o: &mut [f32], m: &mut [bool], r: &mut u32) {
    for (d, s) in o.iter_mut().zip(e.obs()) {
        *d = *s as f32;
    }
    m.copy_from_slice(e.mask());
    *r = e.current_robot() as u32;
}
