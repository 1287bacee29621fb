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
pub mod model;
pub mod program;

pub use bound::{BoundLine, BoundResource, ThroughputBound};
pub use ids::{ActionId, ModuleId, RobotId};
pub use model::{Command, ModuleKind, Options, RewardWeights, RunParams, StartState};
pub use program::{ObsLayout, ProgAction, ProgDeadlock, ProgModule, ProgRobot, Program, ProgramError, Progress};

/// The straight-line distance between two positions (mm): travel times,
/// the policies' nearest-first rules and the bounds all measure with it.
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Python's `round(x, digits)` for the values the reference rounds: the
/// correctly rounded decimal (ties to even on the exact binary value).
pub fn py_round(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().expect("a formatted float parses")
}

#[cfg(test)]
mod tests {
    use super::distance;

    #[test]
    fn distance_in_three_dimensions() {
        assert_eq!(distance([0.0, 0.0, 0.0], [300.0, 400.0, 1200.0]), 1300.0);
        assert_eq!(distance([300.0, 400.0, 1200.0], [0.0, 0.0, 0.0]), 1300.0);
        assert_eq!(distance([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), 0.0);
        assert_eq!(distance([-3.0, 0.0, 500.0], [0.0, -4.0, 500.0]), 5.0);
        assert_eq!(distance([0.0, 0.0, 1000.0], [0.0, 0.0, 2500.0]), 1500.0);
        assert_eq!(distance([0.0, 7.0, -20.0], [0.0, 3.0, -23.0]), 5.0);
    }
}
