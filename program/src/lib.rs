//! # ctool-program
//!
//! The compiled form of a `.ctool` spec: everything the runtime and the
//! trainer need, in one self-contained, serialisable, versioned value
//! ([`Program`]), and nothing else. The compiler (`ctool-compiler`) produces
//! it; the simulator (`ctool-runtime`) and the trainer (`ctool-trainer`)
//! consume it and never see the source text, the parser or the graph
//! checks.
//!
//! * [`program`]: the program (modules, robots, the action table in the
//!   reference order, the recipe, observation layout, progress constants,
//!   reward weights, run parameters, deadlock patterns) and its JSON form
//!   with a content hash.
//! * [`bytecode`]: the mask programs, one short guard list per action.
//! * [`supervisor`]: the table of synthesised masks (`deadlock auto`).
//! * [`interp`]: the one interpreter of the bytecode, over any state that
//!   says what the guards read ([`interp::GuardState`]).
//! * [`model`]: the span-free vocabulary shared with the compiler.
//! * [`ids`]: typed indices into the program's tables.
//!
//! ```
//! use ctool_program::{Command, Program};
//!
//! let json = include_str!("../../examples/programs/radial.program.json");
//! let program = Program::from_json(json).expect("a valid program");
//! assert_eq!(program.tool, "radial");
//! assert_eq!(program.actions.len(), 35);
//! // Action 0 is the first robot's no-op; its mask program is empty.
//! assert_eq!(program.actions[0].command, Command::NoOp);
//! assert!(program.masks.program(0).is_empty());
//! // Tampering is detected by the content hash.
//! let edited = json.replacen("\"radial\"", "\"other\"", 1);
//! assert!(Program::from_json(&edited).is_err());
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bound;
pub mod bytecode;
pub mod ids;
pub mod interp;
pub mod model;
pub mod numeric;
pub mod program;
pub mod supervisor;

pub use bound::{BoundLine, BoundResource, ThroughputBound};
pub use ids::{ActionId, ModuleId, RobotId};
pub use model::{Command, ModuleKind, Options, RewardWeights, RunParams, StartState};
pub use numeric::{distance, py_round};
pub use program::{
    ObsLayout, ProgAction, ProgDeadlock, ProgModule, ProgRobot, ProgType, Program, ProgramError, Progress,
};
pub use supervisor::{Supervisor, SupervisorStats, Twins};
