//! # ctool-trainer
//!
//! Autoregressive, action-masked PPO written with candle: one transition per
//! robot decision, one network over the whole action table whose current
//! robot's block the mask selects, separate actor and critic MLPs by default.
//!
//! ```no_run
//! use std::sync::{Arc, atomic::AtomicBool};
//! use ctool_trainer::{config::TrainConfig, ppo::Trainer};
//!
//! let json = std::fs::read_to_string("examples/programs/radial.program.json").unwrap();
//! let program = Arc::new(ctool_program::Program::from_json(&json).unwrap());
//! let cfg = TrainConfig { n_envs: 4, n_steps: 64, total_steps: 10_000, ..TrainConfig::default() };
//! let mut trainer = Trainer::new(program, cfg).unwrap();
//! let stop = AtomicBool::new(false);
//! while trainer.steps < trainer.cfg.total_steps {
//!     let stats = trainer.update(&stop).unwrap().unwrap();
//!     println!("{} transitions, entropy {:.3}", stats.step, stats.entropy);
//! }
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod adam;
pub mod bc;
pub mod buffer;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod fastmath;
pub mod grad;
pub mod hook;
pub mod net;
pub mod policy;
pub mod ppo;
pub mod rng;
pub mod run;
pub mod shard;

pub use error::TrainError;
pub use policy::{LoadedPolicy, NetPolicy};
