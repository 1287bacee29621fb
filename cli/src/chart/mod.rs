//! Gantt charts of an event log (`ctool-log/1`, written by `ctoolc simulate
//! --log`, read with [`ctool_runtime::log::parse`]); `ctoolc gantt` is
//! [`crate::gantt`].
//!
//! The chart model is rebuilt from the events alone:
//!
//! * module rows, grouped by the recipe step they first serve: *processing*
//!   (a `process` event with a wafer, for its duration), *pumping* (an airlock
//!   pumping back empty after a pick), and *finished, waiting to be picked*
//!   (from the end of processing until the pick completes: the blocking time;
//!   a module holding a wafer at the start (`start full`) waits from 0);
//! * one row per robot arm: *travel* and *pick/place* for every `issue`
//!   (the issue's `duration` is travel + handling; the handling is its last
//!   `handling` seconds), *moves* over all the robot's arm rows, and a thin
//!   strip while the arm *carries* a wafer (pick completed until place completed).
//!
//! Under the chart: UPEH, utilisation per recipe-step group and per robot, and
//! the blocking time per group, all computed from the same events over the
//! whole run (whatever window is drawn).
//!
//! [`model`] builds the chart, [`svg`](mod@svg) draws it and
//! [`html`](mod@html) puts it on a page.

pub mod html;
pub mod model;
pub mod svg;

pub use self::html::html;
pub use self::model::{
    build, group_name, handling_time, Bar, BarKind, Chart, Group, GroupStats, RobotStats, Row, RowKind, Stats, NO_EVENT,
};
pub use self::svg::{default_title, svg, RenderOptions, DEFAULT_WINDOW};
/// The log a chart is built from, and its reader (the runtime's).
pub use ctool_runtime::log::{parse as parse_log, Log};
