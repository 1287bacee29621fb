//! The evaluation protocol: run episodes under a policy and report UPEH
//! (wafers completed in the horizon, scaled to one hour), moving distance
//! and utilisation. Every command that evaluates (`simulate`, `eval`,
//! `report`, the trainer's periodic evaluation) calls [`evaluate`].

use crate::env::{Env, EnvConfig, EnvError};
use crate::log::{EventLog, Footer};
use crate::policy::Policy;
use crate::rng::RngMode;
use crate::vec_env::{VecEnv, VecEnvOptions};
use ctool_program::Program;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// How a policy is evaluated: `episodes` episodes of `horizon` seconds at
/// time step `dt`, seeds `first_seed`, `first_seed + 1`, ..., every episode
/// on generator stream 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// Time step, s (0 = event-driven).
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// Number of episodes.
    pub episodes: u64,
    /// Seed of the first episode.
    pub first_seed: u64,
    /// Which generator draws the variation factors.
    pub rng: RngMode,
}

impl Protocol {
    /// The paper's evaluation protocol: dt 0.1 s, one hour, 5 seeds from 0.
    pub const PAPER: Protocol = Protocol { dt: 0.1, horizon: 3600.0, episodes: 5, first_seed: 0, rng: RngMode::Seeded };

    /// The seeds of the episodes.
    pub fn seeds(&self) -> Vec<u64> {
        (0..self.episodes).map(|k| self.first_seed.wrapping_add(k)).collect()
    }

    /// `cfg` with this protocol's time step, horizon and generator.
    pub fn apply(&self, cfg: &EnvConfig) -> EnvConfig {
        let mut c = cfg.clone();
        c.dt = self.dt;
        c.horizon = self.horizon;
        c.rng = self.rng;
        c
    }

    /// Sub-steps of one episode at a fixed time step (`None` when
    /// event-driven): the rounds times the robots.
    pub fn substeps_per_episode(&self, p: &Program) -> Option<u64> {
        (self.dt > 0.0).then(|| ((self.horizon / self.dt).ceil() as u64 + 1) * p.robots.len() as u64)
    }
}

/// Totals of one episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Seed of the episode.
    pub seed: u64,
    /// Wafers returned to the load port.
    pub wafers: u32,
    /// Wafers per hour: `wafers * 3600 / horizon`.
    pub upeh: f64,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Sub-steps taken.
    pub substeps: u64,
    /// Robot travel, mm.
    pub moving_dist: u64,
    /// Sum of rewards.
    pub reward_sum: f64,
    /// Per module: fraction of the episode spent processing or pumping.
    pub module_busy: Vec<f64>,
    /// Per robot: fraction of the episode spent travelling or handling.
    pub robot_busy: Vec<f64>,
    /// Actions the policy chose that were masked (taken as ignored).
    pub invalid_actions: u64,
    /// When the episode ended frozen with wafers in the tool (no action
    /// possible: a deadlock), the time of the last handover, s.
    #[serde(default)]
    pub deadlocked_at: Option<f64>,
    /// When the load port ran out of unprocessed wafers, s.
    #[serde(default)]
    pub supply_exhausted_at: Option<f64>,
    /// Finished wafers that waited past their module's residency limit
    /// (only for programs with residency limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residency_violations: Option<u32>,
    /// Scrapped wafers returned to the load port (not in `wafers`; only for
    /// programs with residency limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scrapped: Option<u32>,
    /// With wafer types: wafers returned per type, in declaration order
    /// (they sum to `wafers`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wafers_by_type: Option<Vec<u32>>,
}

impl EpisodeStats {
    /// The totals of the episode `env` has just finished.
    pub fn of(env: &Env, seed: u64, reward_sum: f64, invalid_actions: u64) -> EpisodeStats {
        let s = env.state();
        let t = s.time.max(f64::MIN_POSITIVE);
        let limits = env.program().modules.iter().any(|m| m.residency.is_some());
        EpisodeStats {
            seed,
            wafers: s.after,
            upeh: s.after as f64 * 3600.0 / env.config().horizon,
            time: s.time,
            substeps: s.substeps,
            moving_dist: s.moving_dist,
            reward_sum,
            module_busy: s.modules.iter().map(|m| m.busy_time / t).collect(),
            robot_busy: s.robots.iter().map(|r| r.busy_time / t).collect(),
            invalid_actions,
            deadlocked_at: env.stuck().then_some(s.last_handover),
            supply_exhausted_at: s.supply_exhausted_at,
            residency_violations: limits.then_some(s.residency_violations),
            scrapped: limits.then_some(s.scrapped),
            wafers_by_type: (!s.done_by_type.is_empty()).then(|| s.done_by_type.clone()),
        }
    }
}

impl EpisodeStats {
    /// The totals an event log ends with.
    pub fn footer(&self) -> Footer {
        Footer {
            wafers: self.wafers,
            time: self.time,
            substeps: self.substeps,
            moving_dist: self.moving_dist,
            reward_sum: self.reward_sum,
            residency_violations: self.residency_violations.unwrap_or(0),
            scrapped: self.scrapped.unwrap_or(0),
        }
    }
}

/// The result of [`evaluate`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// The policy's name.
    pub policy: String,
    /// The protocol.
    pub protocol: Protocol,
    /// Every episode, in seed order.
    pub episodes: Vec<EpisodeStats>,
    /// Mean UPEH.
    pub upeh_mean: f64,
    /// Half-width of the 95% confidence interval of the mean (Student's t);
    /// `None` for a single episode.
    pub upeh_ci95: Option<f64>,
    /// Per module: mean share of the episode busy.
    pub module_busy: Vec<f64>,
    /// Per robot: mean share of the episode busy.
    pub robot_busy: Vec<f64>,
    /// Mean moving distance per episode, mm.
    pub moving_dist_mean: f64,
    /// Sub-steps simulated in all episodes.
    pub substeps: u64,
}

impl Evaluation {
    /// UPEH of every episode, in seed order.
    pub fn upeh(&self) -> Vec<f64> {
        self.episodes.iter().map(|e| e.upeh).collect()
    }
    /// Mean wafers per episode.
    pub fn wafers_mean(&self) -> f64 {
        self.episodes.iter().map(|e| e.wafers as f64).sum::<f64>() / self.episodes.len().max(1) as f64
    }
}

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The protocol or environment configuration is invalid.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The protocol asks for no episode.
    #[error("an evaluation needs at least one episode")]
    NoEpisodes,
    /// Writing the event log failed.
    #[error("writing the event log failed: {0}")]
    Log(#[from] std::io::Error),
}

/// Optional observers of an evaluation.
#[derive(Default)]
pub struct Hooks<'a> {
    /// Incremented with the sub-steps simulated, every few thousand (for
    /// progress bars on another thread).
    pub progress: Option<&'a AtomicU64>,
    /// Event log of the first episode (docs/logs.md).
    pub log: Option<Box<dyn std::io::Write + Send + 'a>>,
}

/// Sub-steps between two progress updates.
const PROGRESS_EVERY: u64 = 4096;

/// Evaluates a policy under `protocol`: one fresh policy from `make` per
/// episode, the episodes in parallel (rayon; the result does not depend on
/// the thread count). `cfg` gives everything but the protocol's values
/// (observation layout, reward weights, reservations, quirks).
pub fn evaluate(
    program: &Arc<Program>,
    cfg: &EnvConfig,
    protocol: &Protocol,
    make: &(dyn Fn() -> Box<dyn Policy> + Sync),
    hooks: Hooks<'_>,
) -> Result<Evaluation, EvalError> {
    if protocol.episodes == 0 {
        return Err(EvalError::NoEpisodes);
    }
    let mut c = protocol.apply(cfg);
    c.stream = 0;
    let seeds = protocol.seeds();
    let mut envs = Vec::with_capacity(seeds.len());
    for _ in &seeds {
        envs.push(Env::new(program.clone(), c.clone())?);
    }
    let mut policies: Vec<Box<dyn Policy>> = seeds.iter().map(|_| make()).collect();
    let name = policies[0].name().to_string();
    let mut log = None;
    if let Some(out) = hooks.log {
        // The header describes the first episode, written before it starts.
        envs[0].reset(seeds[0]);
        envs[0].set_recording(true);
        log = Some(Mutex::new((EventLog::new(out, &envs[0], &name, seeds[0])?, 0.0f64, None::<std::io::Error>)));
    }
    let mut vec = VecEnv::from_envs_for_eval(envs, VecEnvOptions::default());
    let progress = hooks.progress;
    let counters: Vec<AtomicU64> = seeds.iter().map(|_| AtomicU64::new(0)).collect();
    let on_step = |i: usize, e: &Env| {
        if i == 0 {
            if let Some(l) = &log {
                let mut g = l.lock().expect("log lock");
                let (lg, t_before, err) = &mut *g;
                if err.is_none() {
                    if let Err(x) = lg.record(e, *t_before) {
                        *err = Some(x);
                    }
                }
                *t_before = e.time();
            }
        }
        if let Some(p) = progress {
            let n = counters[i].fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_multiple_of(PROGRESS_EVERY) {
                p.fetch_add(PROGRESS_EVERY, Ordering::Relaxed);
            }
        }
    };
    let results = vec.run_episodes(&mut policies, &seeds, &on_step);
    let episodes: Vec<EpisodeStats> = vec
        .envs()
        .iter()
        .zip(&seeds)
        .zip(&results)
        .map(|((e, &seed), &(reward, invalid))| EpisodeStats::of(e, seed, reward, invalid))
        .collect();
    if let Some(l) = log {
        let (lg, _, err) = l.into_inner().expect("log lock");
        if let Some(e) = err {
            return Err(EvalError::Log(e));
        }
        lg.finish(episodes[0].footer())?;
    }
    Ok(summarise(name, *protocol, episodes))
}

/// Runs one episode from `reset(seed)` to its end and returns its totals;
/// `on_step` sees the env after every sub-step. [`evaluate`] runs its
/// episodes with this loop.
pub fn run_episode(env: &mut Env, policy: &mut dyn Policy, seed: u64, on_step: impl FnMut(&Env)) -> EpisodeStats {
    let (reward, invalid) = crate::vec_env::run_episode(env, policy, seed, on_step);
    EpisodeStats::of(env, seed, reward, invalid)
}

/// Means and confidence interval of a set of episodes.
pub fn summarise(policy: String, protocol: Protocol, episodes: Vec<EpisodeStats>) -> Evaluation {
    let n = episodes.len().max(1) as f64;
    let upeh: Vec<f64> = episodes.iter().map(|e| e.upeh).collect();
    let (mean, ci) = mean_ci95(&upeh);
    let width = |f: &dyn Fn(&EpisodeStats) -> usize| episodes.first().map_or(0, f);
    let mean_of = |k: usize, f: &dyn Fn(&EpisodeStats) -> &Vec<f64>| episodes.iter().map(|e| f(e)[k]).sum::<f64>() / n;
    let module_busy = (0..width(&|e| e.module_busy.len())).map(|k| mean_of(k, &|e| &e.module_busy)).collect();
    let robot_busy = (0..width(&|e| e.robot_busy.len())).map(|k| mean_of(k, &|e| &e.robot_busy)).collect();
    Evaluation {
        policy,
        protocol,
        upeh_mean: mean,
        upeh_ci95: ci,
        module_busy,
        robot_busy,
        moving_dist_mean: episodes.iter().map(|e| e.moving_dist as f64).sum::<f64>() / n,
        substeps: episodes.iter().map(|e| e.substeps).sum(),
        episodes,
    }
}

/// Mean and the half-width of its 95% confidence interval (Student's t);
/// `None` for the interval of fewer than two values, NaN mean for none.
pub fn mean_ci95(xs: &[f64]) -> (f64, Option<f64>) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, None);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, None);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    // Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom.
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    let t = if n - 1 <= 30 { T[n - 2] } else { 1.96 };
    (mean, Some(t * (var / n as f64).sqrt()))
}
