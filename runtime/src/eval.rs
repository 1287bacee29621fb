//! Evaluation: run episodes under a policy and report UPEH (wafers completed
//! in the horizon, scaled to one hour), moving distance and utilisation.

use crate::env::Env;
use crate::policy::Policy;
use serde::Serialize;

/// Totals of one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
}

/// Runs one episode from `reset(seed)` to its end; `on_step` sees the env
/// after every sub-step (for logs and progress bars).
pub fn run_episode(
    env: &mut Env,
    policy: &mut dyn Policy,
    seed: u64,
    mut on_step: impl FnMut(&Env, usize),
) -> EpisodeStats {
    env.reset(seed);
    policy.reset(seed);
    let mut reward_sum = 0.0;
    let mut invalid = 0;
    loop {
        let a = policy.act(env);
        let r = env.step(a);
        reward_sum += r.reward;
        invalid += r.invalid as u64;
        on_step(env, a);
        if r.terminated || r.truncated {
            break;
        }
    }
    let s = env.state();
    let t = s.time.max(f64::MIN_POSITIVE);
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
        invalid_actions: invalid,
    }
}

/// Mean and the half-width of its 95% confidence interval (Student's t).
pub fn mean_ci95(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    // Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom.
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    let t = if n - 1 <= 30 { T[n - 2] } else { 1.96 };
    (mean, t * (var / n as f64).sqrt())
}
