//! Training configuration: the paper's Table VIII by default, overridable
//! from a TOML file and from command-line flags.

use ctool_program::{Program, RewardWeights};
use ctool_runtime::{EnvConfig, ObsKind, RngMode};
use serde::{Deserialize, Serialize};

/// How rewards are discounted between two decisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Discount {
    /// γ per sub-step (the reference's: uneven per simulated second).
    Substep,
    /// γ per simulated second (`gamma` is then the per-second factor).
    Time,
}

/// How GAE's λ applies between two decisions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LambdaUnit {
    /// λ per decision (SB3's and the reference's).
    Decision,
    /// λ per unit of `discount` (a sub-step, or a simulated second): a
    /// transition discounted by γ^k carries λ^k.
    Discount,
}

/// Everything a run needs besides the spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Parallel environments.
    pub n_envs: usize,
    /// Decisions per env per rollout.
    pub n_steps: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Shards of the network's work (rollout inference and minibatch
    /// gradients), which `--threads` runs in parallel; part of the run's
    /// arithmetic, so a run gives the same bits at any thread count.
    /// Runs made before this key existed used 1.
    pub shards: usize,
    /// Epochs per update.
    pub n_epochs: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Learning-rate schedule: `constant`, or `linear` (from `lr` down to 0
    /// at `total_steps`, set at the start of every update).
    pub lr_schedule: String,
    /// Adam ε.
    pub adam_eps: f64,
    /// Discount factor.
    pub gamma: f64,
    /// How `gamma` applies.
    pub discount: Discount,
    /// GAE λ.
    pub gae_lambda: f64,
    /// How `gae_lambda` applies: per decision, or per unit of the discount
    /// (per simulated second with `discount = "time"`).
    pub gae_lambda_unit: LambdaUnit,
    /// PPO clip range.
    pub clip: f64,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value loss coefficient.
    pub vf_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch.
    pub norm_adv: bool,
    /// Total stored transitions (robot decisions) to train for.
    pub total_steps: u64,
    /// Hidden layer sizes.
    pub hidden: Vec<usize>,
    /// One shared trunk for actor and critic (default: separate networks).
    pub shared: bool,
    /// Take decisions whose only legal action is the no-op without the
    /// network, and do not store them.
    pub skip_forced: bool,
    /// Training time step, s.
    pub dt: f64,
    /// Training episode length, s.
    pub horizon: f64,
    /// Observation layout: `reference` or `time-left`.
    pub obs: String,
    /// Reward weights (`None` = the program's).
    pub reward: Option<RewardOverride>,
    /// Evaluate every this many updates (0 = never).
    pub eval_every: usize,
    /// Evaluation time step, s.
    pub eval_dt: f64,
    /// Evaluation length, s.
    pub eval_horizon: f64,
    /// Evaluation episodes during training (seeds `eval_seed`, `eval_seed + 1`, ...).
    pub eval_episodes: usize,
    /// First seed of the evaluations during training: apart from the seeds
    /// 0, 1, ... that `ctoolc eval` reports, so that picking the best
    /// checkpoint does not select on the reported episodes.
    pub eval_seed: u64,
    /// Write a checkpoint every this many updates.
    pub checkpoint_every: usize,
    /// Keep this many periodic checkpoints (the best one is kept apart).
    pub keep_checkpoints: usize,
    /// Seed of everything (initialisation, sampling, environments).
    pub seed: u64,
    /// Start from the policy of another run folder (its best weights) instead
    /// of a random initialisation: fine-tuning, e.g. at another time step.
    /// The run must be of the same program, layout and network shape.
    pub init: String,
    /// Behaviour cloning before PPO: the baseline to imitate (`greedy`,
    /// `paper-track`), or empty for none.
    pub pretrain: String,
    /// Teacher decisions to collect for behaviour cloning.
    pub pretrain_decisions: usize,
    /// Epochs of behaviour cloning over them.
    pub pretrain_epochs: usize,
    /// Learning rate of behaviour cloning.
    pub pretrain_lr: f64,
    /// Rounds of cloning: 1 clones the teacher's own episodes; each further
    /// round (DAgger) runs the network so far, labels the states it visits
    /// with the teacher's choices (another `pretrain_decisions`), adds them
    /// to the data and fits again.
    pub pretrain_rounds: usize,
}

/// Reward weights for a run (semantics §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardOverride {
    /// Per finished wafer.
    pub completion: f64,
    /// Progress potential.
    pub progress: f64,
    /// Idle-move penalty.
    pub idle_move: f64,
    /// Prediction-move bonus.
    pub prediction_move: f64,
    /// Busy-module bonus.
    pub parallel_processing: f64,
    /// Pending-time penalty.
    pub pending_time: f64,
    /// Penalty per residency violation (left out of the file when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub residency: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for RewardOverride {
    fn default() -> Self {
        RewardOverride {
            completion: 1.0,
            progress: 0.01,
            idle_move: 0.0,
            prediction_move: 0.0,
            parallel_processing: 0.0,
            pending_time: 0.0,
            residency: 0.0,
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            n_envs: 20,
            n_steps: 256,
            batch_size: 256,
            shards: 2,
            n_epochs: 10,
            lr: 5e-5,
            lr_schedule: "constant".into(),
            adam_eps: 1e-5,
            gamma: 0.995,
            discount: Discount::Substep,
            gae_lambda: 0.95,
            gae_lambda_unit: LambdaUnit::Decision,
            clip: 0.2,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            norm_adv: true,
            total_steps: 3_000_000,
            hidden: vec![256, 256],
            shared: false,
            skip_forced: true,
            dt: 1.0,
            horizon: 1000.0,
            obs: "reference".into(),
            reward: None,
            eval_every: 10,
            eval_dt: 0.1,
            eval_horizon: 3600.0,
            eval_episodes: 1,
            eval_seed: 1000,
            checkpoint_every: 10,
            keep_checkpoints: 3,
            seed: 0,
            init: String::new(),
            pretrain: String::new(),
            pretrain_decisions: 100_000,
            pretrain_epochs: 8,
            pretrain_lr: 1e-3,
            pretrain_rounds: 1,
        }
    }
}

impl TrainConfig {
    /// The learning rate of the update that starts after `steps` transitions.
    pub fn lr_at(&self, steps: u64) -> f64 {
        match self.lr_schedule.as_str() {
            "linear" => self.lr * (1.0 - steps as f64 / self.total_steps.max(1) as f64).max(0.0),
            _ => self.lr,
        }
    }

    /// Reads a TOML file's text (every key optional).
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml(e.to_string()))
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check().map_err(|(key, message)| ConfigError::Value { key, message })
    }

    fn check(&self) -> Result<(), (&'static str, String)> {
        let pos = |x: f64, key: &'static str| {
            if x > 0.0 && x.is_finite() {
                Ok(())
            } else {
                Err((key, format!("{key} must be a number > 0, not {x}")))
            }
        };
        for (key, v) in [
            ("n_envs", self.n_envs),
            ("n_steps", self.n_steps),
            ("batch_size", self.batch_size),
            ("n_epochs", self.n_epochs),
            ("shards", self.shards),
            ("pretrain_rounds", self.pretrain_rounds),
        ] {
            if v == 0 {
                return Err((key, format!("{key} must be >= 1")));
            }
        }
        pos(self.lr, "lr")?;
        if !matches!(self.lr_schedule.as_str(), "constant" | "linear") {
            return Err((
                "lr_schedule",
                format!("lr_schedule must be `constant` or `linear`, not `{}`", self.lr_schedule),
            ));
        }
        pos(self.horizon, "horizon")?;
        pos(self.eval_horizon, "eval_horizon")?;
        for (key, v) in [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err((key, format!("{key} must be in [0, 1], not {v}")));
            }
        }
        if self.gae_lambda_unit == LambdaUnit::Discount && !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err((
                "gae_lambda_unit",
                format!(
                    "gae_lambda_unit = \"discount\" needs 0 < gamma < 1 (a transition's length is read from its discount), not gamma = {}",
                    self.gamma
                ),
            ));
        }
        for (key, v) in [("dt", self.dt), ("eval_dt", self.eval_dt)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err((key, format!("{key} must be >= 0 s (0 = event-driven), not {v}")));
            }
        }
        for (key, v) in [("clip", self.clip), ("max_grad_norm", self.max_grad_norm), ("adam_eps", self.adam_eps)] {
            pos(v, key)?;
        }
        for (key, v) in [("ent_coef", self.ent_coef), ("vf_coef", self.vf_coef)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err((key, format!("{key} must be a number >= 0, not {v}")));
            }
        }
        if ctool_runtime::ObsKind::parse(&self.obs).is_none() {
            return Err(("obs", format!("obs must be `reference` or `time-left`, not `{}`", self.obs)));
        }
        if self.pretrain_rounds > 100 {
            return Err((
                "pretrain_rounds",
                format!("pretrain_rounds must be at most 100, not {}", self.pretrain_rounds),
            ));
        }
        if self.shards > 64 {
            return Err(("shards", format!("shards must be at most 64, not {}", self.shards)));
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(("hidden", "hidden needs at least one layer, each of at least one unit".into()));
        }
        Ok(())
    }
}

/// Why a configuration cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// Not valid TOML for a configuration (the message has the line and column).
    #[error("{0}")]
    Toml(String),
    /// A value out of range.
    #[error("{message}")]
    Value {
        /// The key.
        key: &'static str,
        /// What is wrong, naming the key.
        message: String,
    },
}

/// The reward weights of a run: its override, or the program's.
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
            residency: r.residency,
        },
    }
}

/// The environment a run trains in or is evaluated in: its observation
/// layout and reward weights, the seeded generator, time step `dt` and
/// episode length `horizon`.
pub fn env_config(cfg: &TrainConfig, p: &Program, dt: f64, horizon: f64) -> EnvConfig {
    let mut c = EnvConfig::from_program(p);
    c.dt = dt;
    c.horizon = horizon;
    c.rng = RngMode::Seeded;
    c.reward = reward_weights(cfg, p);
    c.obs = ObsKind::parse(&cfg.obs).unwrap_or_default();
    c
}

#[cfg(test)]
mod tests {
    use super::TrainConfig;

    #[test]
    fn learning_rate_schedules() {
        let mut c = TrainConfig { lr: 3e-4, total_steps: 1000, ..TrainConfig::default() };
        assert_eq!(c.lr_at(0), 3e-4);
        assert_eq!(c.lr_at(999), 3e-4);
        c.lr_schedule = "linear".into();
        assert_eq!(c.lr_at(0), 3e-4);
        assert!((c.lr_at(250) - 2.25e-4).abs() < 1e-12);
        assert_eq!(c.lr_at(1000), 0.0);
        assert_eq!(c.lr_at(5000), 0.0);
        c.lr_schedule = "cosine".into();
        assert!(c.validate().unwrap_err().to_string().contains("lr_schedule"));
        let t: TrainConfig = TrainConfig::from_toml("lr_schedule = \"linear\"").unwrap();
        assert_eq!(t.lr_schedule, "linear");
    }

    #[test]
    fn lambda_unit_key() {
        use super::LambdaUnit;
        assert_eq!(TrainConfig::default().gae_lambda_unit, LambdaUnit::Decision);
        let t = TrainConfig::from_toml("gae_lambda_unit = \"discount\"\ndiscount = \"time\"").unwrap();
        assert_eq!(t.gae_lambda_unit, LambdaUnit::Discount);
        let e = TrainConfig::from_toml("gae_lambda_unit = \"second\"").unwrap_err().to_string();
        assert!(e.contains("gae_lambda_unit") || e.contains("decision"), "{e}");
        let t = TrainConfig::from_toml("gae_lambda_unit = \"discount\"\ngamma = 1.0").unwrap();
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains("0 < gamma < 1"), "{e}");
    }
}
