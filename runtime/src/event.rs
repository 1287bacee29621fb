//! The events a sub-step produces, for logs (docs/logs.md): filled by the
//! environment only while recording.

use ctool_program::{ActionId, Command, ModuleId, RobotId};

/// Events a sub-step produced, for logs; filled only when recording.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A robot started an action.
    Issued {
        /// Robot.
        robot: RobotId,
        /// Action.
        action: ActionId,
        /// Busy time the action starts with, s (travel + handling).
        duration: f64,
    },
    /// A pick or place (or move) completed.
    Completed {
        /// Robot.
        robot: RobotId,
        /// Command.
        command: Command,
        /// Arm (0 for move).
        arm: u32,
        /// Target module.
        target: ModuleId,
        /// Wafer handed over (0 for move).
        wafer: u32,
    },
    /// A module started processing (or pumping back, for an airlock after a pick).
    ProcessStart {
        /// Module.
        module: ModuleId,
        /// Wafer (0 when an airlock pumps back empty).
        wafer: u32,
        /// Duration, s.
        duration: f64,
    },
    /// A wafer returned to the load port.
    WaferDone {
        /// Wafer.
        wafer: u32,
    },
    /// A finished wafer waited in its module past the module's residency
    /// limit (once per wafer and visit).
    Residency {
        /// Module.
        module: ModuleId,
        /// Wafer.
        wafer: u32,
        /// How long it had waited when the limit was passed, s.
        waited: f64,
        /// The module scraps such wafers (`residency ... scrap`).
        scrapped: bool,
    },
    /// A scrapped wafer returned to the load port (it does not count).
    ScrappedOut {
        /// Wafer.
        wafer: u32,
    },
    /// A module starts its cleaning (`clean every N wafers for T`) after
    /// the pick of its N-th wafer since the last one.
    Clean {
        /// Module.
        module: ModuleId,
        /// Duration, s.
        duration: f64,
    },
}
