//! # ctool-runtime
//!
//! The simulator that executes a compiled ctool [`Program`](ctool_program::Program):
//! the time model, the mask VM, observations and rewards of the reference
//! (semantics.md §2–§8), plus vectorised environments.
//!
//! ```
//! use std::sync::Arc;
//! use ctool_program::{ActionId, RobotId};
//! use ctool_runtime::{Env, EnvConfig};
//!
//! // A compiled program (`ctoolc compile examples/radial.ctool`).
//! let json = include_str!("../../examples/programs/radial.program.json");
//! let program = Arc::new(ctool_program::Program::from_json(json).unwrap());
//! let mut env = Env::new(program.clone(), EnvConfig::from_program(&program)).unwrap();
//! env.reset(7);
//! assert_eq!(env.obs().len(), 97);
//! // The ATM decides first; its no-op (action 0) is always valid.
//! assert_eq!(env.current_robot(), RobotId(0));
//! assert!(env.is_valid(env.noop()));
//! // Take the last valid action of each robot for a simulated minute.
//! while env.time() < 60.0 {
//!     let a = env.mask().iter().rposition(|&m| m).unwrap();
//!     env.step(ActionId::from_index(a));
//! }
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod env;
pub mod eval;
pub mod event;
pub mod log;
pub mod obs;
pub mod policy;
pub mod rng;
pub mod state;
pub mod trace;
pub mod vec_env;
pub mod vm;

pub use env::{Env, EnvConfig, EnvError, EnvSnapshot, Event, State, StepResult};
pub use eval::{evaluate, Evaluation, Protocol};
pub use obs::ObsKind;
pub use policy::{planner, Policy};
pub use rng::RngMode;
pub use vec_env::{VecEnv, VecEnvOptions};
