//! Vectorised environments: the one batched interface of the runtime. The
//! trainer, the evaluation protocol ([`crate::eval`]) and the Python
//! package consume it.
//!
//! N independent [`Env`]s are stepped in parallel (rayon) into preallocated
//! buffers. Two drivers:
//!
//! * [`VecEnv::step`]: one decision per env in lockstep, ended episodes reset
//!   automatically (their last observation kept in `final_obs`, as
//!   Gymnasium's vector API does), optionally skipping forced decisions
//!   (only the no-op legal) and accumulating their discounted reward into the
//!   transition that led to them, as the trainer stores transitions.
//! * [`VecEnv::run_episodes`]: every env runs one whole episode under its own
//!   policy (evaluation).
//!
//! Results never depend on the number of threads: envs are independent and
//! every buffer is written by its own env only.

use crate::env::{Env, EnvConfig, EnvError, EnvSnapshot};
use crate::policy::Policy;
use ctool_program::{ActionId, Program, RobotId};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The seed of episode `k` of env `i` of a vectorised run seeded `seed`:
/// distinct for every (env, episode). The trainer's rollouts use it.
pub fn episode_seed(seed: u64, i: usize, k: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ ((i as u64) << 40) ^ k
}

/// How rewards of skipped forced decisions are discounted into the
/// transition before them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Discount {
    /// γ per sub-step.
    Substep(f64),
    /// γ per simulated second (γ^Δt for a sub-step that advances Δt).
    Time(f64),
}

impl Discount {
    /// The factor of one sub-step that advanced simulated time by `dt`.
    #[inline]
    pub fn factor(self, dt: f64) -> f64 {
        match self {
            Discount::Substep(g) => g,
            Discount::Time(g) => g.powf(dt),
        }
    }
}

/// Options of a [`VecEnv`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VecEnvOptions {
    /// After every step (and reset), step through decisions whose only legal
    /// action is the no-op: a learner need not see them.
    pub skip_forced: bool,
    /// Discount of the rewards accumulated over skipped sub-steps, and of
    /// the `discounts` output.
    pub discount: Discount,
}

impl Default for VecEnvOptions {
    fn default() -> Self {
        VecEnvOptions { skip_forced: false, discount: Discount::Substep(1.0) }
    }
}

/// Everything a [`VecEnv`] needs to continue exactly (resumable training).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VecEnvSnapshot {
    /// Every env.
    pub envs: Vec<EnvSnapshot>,
    /// Episodes finished per env.
    pub episodes: Vec<u64>,
    /// Return of the running episode per env (every sub-step's reward, the
    /// skipped ones included, undiscounted).
    pub returns: Vec<f64>,
}

/// N environments with flat buffers: `obs` is `n * obs_len` (f32), `masks`
/// is `n * n_actions`.
pub struct VecEnv {
    envs: Vec<Env>,
    /// Observations, env-major.
    pub obs: Vec<f32>,
    /// Masks of the current decision, env-major.
    pub masks: Vec<bool>,
    /// Current robot per env.
    pub robots: Vec<RobotId>,
    /// Reward of the last step per env, with the discounted rewards of the
    /// forced decisions skipped after it.
    pub rewards: Vec<f64>,
    /// Discount factor over the last step's sub-steps (γ^k, or γ^Δt).
    pub discounts: Vec<f64>,
    /// The last step ended the episode by itself.
    pub terminated: Vec<bool>,
    /// The last step hit the time limit.
    pub truncated: Vec<bool>,
    /// Observation at the end of the episode (before the automatic reset),
    /// valid where `terminated || truncated`.
    pub final_obs: Vec<f32>,
    /// Wafers completed in the episode that just ended, where it ended.
    pub final_wafers: Vec<u32>,
    /// Return (undiscounted, every sub-step) of the episode that just ended.
    pub final_returns: Vec<f64>,
    /// Sub-steps simulated by the last step (skipped ones and those after an
    /// automatic reset included).
    pub substeps: Vec<u32>,
    episodes: Vec<u64>,
    returns: Vec<f64>,
    seed: u64,
    opts: VecEnvOptions,
    obs_len: usize,
    n_actions: usize,
}

/// Per-env outputs of one step, borrowed from the buffers.
struct Out<'a> {
    obs: &'a mut [f32],
    mask: &'a mut [bool],
    robot: &'a mut RobotId,
    reward: &'a mut f64,
    discount: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    final_obs: &'a mut [f32],
    final_wafers: &'a mut u32,
    final_return: &'a mut f64,
    substeps: &'a mut u32,
    episode: &'a mut u64,
    ret: &'a mut f64,
}

impl VecEnv {
    /// `n` environments of `program`; env `i` uses generator stream `i` and
    /// episode seeds [`episode_seed`]`(seed, i, k)`.
    pub fn new(
        program: Arc<Program>,
        cfg: EnvConfig,
        n: usize,
        seed: u64,
        opts: VecEnvOptions,
    ) -> Result<VecEnv, EnvError> {
        let mut envs = Vec::with_capacity(n);
        for i in 0..n {
            let mut c = cfg.clone();
            c.stream = i as u64;
            envs.push(Env::new(program.clone(), c)?);
        }
        let mut v = VecEnv::from_envs(envs, seed, opts);
        v.reset();
        Ok(v)
    }

    /// Wraps environments for [`VecEnv::run_episodes`] (evaluation: each
    /// keeps its own configuration and stream).
    pub(crate) fn from_envs_for_eval(envs: Vec<Env>, opts: VecEnvOptions) -> VecEnv {
        VecEnv::from_envs(envs, 0, opts)
    }

    fn from_envs(envs: Vec<Env>, seed: u64, opts: VecEnvOptions) -> VecEnv {
        let n = envs.len();
        let obs_len = envs.first().map_or(0, |e| e.obs().len());
        let n_actions = envs.first().map_or(0, |e| e.mask().len());
        VecEnv {
            envs,
            obs: vec![0.0; n * obs_len],
            masks: vec![false; n * n_actions],
            robots: vec![RobotId(0); n],
            rewards: vec![0.0; n],
            discounts: vec![1.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![0.0; n * obs_len],
            final_wafers: vec![0; n],
            final_returns: vec![0.0; n],
            substeps: vec![0; n],
            episodes: vec![0; n],
            returns: vec![0.0; n],
            seed,
            opts,
            obs_len,
            n_actions,
        }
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
    /// The options.
    pub fn options(&self) -> VecEnvOptions {
        self.opts
    }
    /// Episodes finished per env.
    pub fn episodes(&self) -> &[u64] {
        &self.episodes
    }
    /// The seed of episode `k` of env `i`.
    pub fn episode_seed(&self, i: usize, k: u64) -> u64 {
        episode_seed(self.seed, i, k)
    }

    /// Resets every environment to the start of its current episode number
    /// (and skips forced decisions when asked).
    pub fn reset(&mut self) {
        let seed = self.seed;
        let opts = self.opts;
        self.for_each_env(|i, e, mut o| {
            *o.ret = 0.0;
            *o.substeps = 0;
            start_episode(e, &mut o, i, seed, opts);
            copy_out(e, &mut o);
        });
    }

    /// Steps env `i` with `actions[i]`, in parallel; ended episodes are reset
    /// (their last observation goes to `final_obs`).
    ///
    /// # Panics
    /// When `actions` does not have one action per env.
    pub fn step(&mut self, actions: &[ActionId]) {
        assert_eq!(actions.len(), self.envs.len(), "one action per env");
        let seed = self.seed;
        let opts = self.opts;
        self.for_each_env(|i, e, mut o| {
            let res = e.step(actions[i]);
            *o.ret += res.reward;
            *o.substeps = 1;
            let mut reward = res.reward;
            let mut disc = opts.discount.factor(res.time_advanced);
            let (mut term, mut trunc) = (res.terminated, res.truncated);
            while opts.skip_forced && !(term || trunc) && e.forced() {
                let r = e.step(e.noop());
                *o.ret += r.reward;
                *o.substeps += 1;
                reward += disc * r.reward;
                disc *= opts.discount.factor(r.time_advanced);
                term = r.terminated;
                trunc = r.truncated;
            }
            *o.reward = reward;
            *o.discount = disc;
            *o.terminated = term;
            *o.truncated = trunc;
            if term || trunc {
                for (d, s) in o.final_obs.iter_mut().zip(e.obs()) {
                    *d = *s as f32;
                }
                *o.final_wafers = e.done_count();
                *o.final_return = *o.ret;
                *o.ret = 0.0;
                *o.episode += 1;
                start_episode(e, &mut o, i, seed, opts);
            }
            copy_out(e, &mut o);
        });
    }

    /// Runs one whole episode in every env, env `i` under `policies[i]`
    /// from a reset with `seeds[i]` (no automatic reset, no skipping); the
    /// envs run in parallel. `on_step(i, env)` sees env `i` after each of
    /// its sub-steps. Returns each env's sum of rewards and the actions its
    /// policy chose that were masked.
    ///
    /// # Panics
    /// When `policies` or `seeds` do not have one entry per env.
    pub fn run_episodes<P: Policy>(
        &mut self,
        policies: &mut [P],
        seeds: &[u64],
        on_step: &(dyn Fn(usize, &Env) + Sync),
    ) -> Vec<(f64, u64)> {
        assert_eq!(policies.len(), self.envs.len(), "one policy per env");
        assert_eq!(seeds.len(), self.envs.len(), "one seed per env");
        self.envs
            .par_iter_mut()
            .zip(policies.par_iter_mut())
            .zip(seeds.par_iter())
            .enumerate()
            .map(|(i, ((env, pol), &seed))| run_episode(env, pol, seed, |e| on_step(i, e)))
            .collect()
    }

    /// A snapshot of every env and of the episode bookkeeping.
    pub fn snapshot(&self) -> VecEnvSnapshot {
        VecEnvSnapshot {
            envs: self.envs.iter().map(Env::snapshot).collect(),
            episodes: self.episodes.clone(),
            returns: self.returns.clone(),
        }
    }

    /// Restores a snapshot of a VecEnv of the same program and size, and
    /// refreshes the observation and mask buffers.
    pub fn restore(&mut self, s: &VecEnvSnapshot) -> Result<(), EnvError> {
        let n = self.envs.len();
        if s.envs.len() != n || s.episodes.len() != n || s.returns.len() != n {
            return Err(EnvError::Config(format!("the snapshot has {} environments, this one {n}", s.envs.len())));
        }
        for (e, snap) in self.envs.iter_mut().zip(&s.envs) {
            e.restore(snap)?;
        }
        self.episodes.copy_from_slice(&s.episodes);
        self.returns.copy_from_slice(&s.returns);
        self.for_each_env(|_, e, mut o| copy_out(e, &mut o));
        Ok(())
    }

    /// Runs `f(i, env, outputs)` for every env: in parallel, or on this
    /// thread when the pool has one thread (a hand-off to a single worker
    /// per step costs more than it saves, and moves the envs' memory
    /// between cores).
    fn for_each_env(&mut self, f: impl Fn(usize, &mut Env, Out<'_>) + Sync + Send) {
        let (ol, na) = (self.obs_len.max(1), self.n_actions.max(1));
        macro_rules! each {
            ($iter:ident, $chunks:ident) => {
                self.envs
                    .$iter()
                    .zip(self.obs.$chunks(ol))
                    .zip(self.final_obs.$chunks(ol))
                    .zip(self.masks.$chunks(na))
                    .zip(self.robots.$iter())
                    .zip(self.rewards.$iter().zip(self.discounts.$iter()))
                    .zip(self.terminated.$iter().zip(self.truncated.$iter()))
                    .zip(self.final_wafers.$iter().zip(self.final_returns.$iter()))
                    .zip(self.substeps.$iter())
                    .zip(self.episodes.$iter().zip(self.returns.$iter()))
                    .enumerate()
                    .for_each(
                        |(
                            i,
                            (
                                (
                                    (
                                        (
                                            (((((e, obs), final_obs), mask), robot), (reward, discount)),
                                            (terminated, truncated),
                                        ),
                                        (final_wafers, final_return),
                                    ),
                                    substeps,
                                ),
                                (episode, ret),
                            ),
                        )| {
                            let o = Out {
                                obs,
                                mask,
                                robot,
                                reward,
                                discount,
                                terminated,
                                truncated,
                                final_obs,
                                final_wafers,
                                final_return,
                                substeps,
                                episode,
                                ret,
                            };
                            f(i, e, o)
                        },
                    )
            };
        }
        if rayon::current_num_threads() > 1 && self.envs.len() > 1 {
            each!(par_iter_mut, par_chunks_mut);
        } else {
            each!(iter_mut, chunks_mut);
        }
    }
}

/// Resets `e` to episode `*o.episode` and skips its leading forced
/// decisions; an episode that ends during them (a degenerate tool) is
/// counted and the next one started.
fn start_episode(e: &mut Env, o: &mut Out<'_>, i: usize, seed: u64, opts: VecEnvOptions) {
    loop {
        e.reset(episode_seed(seed, i, *o.episode));
        let mut ended = false;
        while opts.skip_forced && !ended && e.forced() {
            let r = e.step(e.noop());
            *o.ret += r.reward;
            *o.substeps += 1;
            ended = r.terminated || r.truncated;
        }
        if !ended {
            return;
        }
        *o.ret = 0.0;
        *o.episode += 1;
    }
}

fn copy_out(e: &Env, o: &mut Out<'_>) {
    for (d, s) in o.obs.iter_mut().zip(e.obs()) {
        *d = *s as f32;
    }
    o.mask.copy_from_slice(e.mask());
    *o.robot = e.current_robot();
}

/// Runs one episode from `reset(seed)` to its end; `on_step` sees the env
/// after every sub-step. Returns the sum of rewards and the number of
/// masked actions the policy chose (ignored by the env).
pub(crate) fn run_episode<P: Policy + ?Sized>(
    env: &mut Env,
    policy: &mut P,
    seed: u64,
    mut on_step: impl FnMut(&Env),
) -> (f64, u64) {
    env.reset(seed);
    policy.reset(seed);
    let mut reward_sum = 0.0;
    let mut invalid = 0;
    loop {
        let a = policy.act(env);
        let r = env.step(a);
        reward_sum += r.reward;
        invalid += r.invalid as u64;
        on_step(env);
        if r.terminated || r.truncated {
            return (reward_sum, invalid);
        }
    }
}
