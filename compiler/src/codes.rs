//! Diagnostic codes in one place: every code of the compiler's diagnostics
//! is a constant here, one module per pass, with its one-line meaning, and
//! [`ALL`] lists them for the documentation (docs/language.md, section 13).
//! The syntax codes are in [`ctool_grammar::codes`].

ctool_grammar::diagnostic_codes! {
    /// Name resolution ([`crate::resolve`]): names, units, numbers, arities.
    mod resolve {
        /// a time, speed or percentage is written without its unit
        MISSING_UNIT = "ctool::resolve::missing-unit";
        /// the unit is unknown, or of the wrong kind (e.g. a time where a speed is needed)
        BAD_UNIT = "ctool::resolve::bad-unit";
        /// a unit on a reward weight, a padding or `random_init_states`
        UNEXPECTED_UNIT = "ctool::resolve::unexpected-unit";
        /// a count, arm number, step number, wafer supply, padding or `random_init_states` is not a whole number in range
        BAD_INTEGER = "ctool::resolve::bad-integer";
        /// a position does not have exactly three coordinates
        POSITION_ARITY = "ctool::resolve::position-arity";
        /// a module or robot name is declared twice (modules and robots share one namespace)
        DUPLICATE = "ctool::resolve::duplicate";
        /// the declared name of a module or robot contains `*`, the wildcard of patterns
        STAR_IN_NAME = "ctool::resolve::star-in-name";
        /// `at`, `process`, `wafers`, `arms` or `speed` is given twice in one declaration
        DUPLICATE_ATTRIBUTE = "ctool::resolve::duplicate-attribute";
        /// `handling`, `variation`, `start`, a settings block, or a key inside a block is given twice
        DUPLICATE_SETTING = "ctool::resolve::duplicate-setting";
        /// the tool declares no load port
        NO_LOADPORT = "ctool::resolve::no-loadport";
        /// the tool declares more than one load port
        MANY_LOADPORTS = "ctool::resolve::many-loadports";
        /// `process` on a load port
        LOADPORT_PROCESS = "ctool::resolve::loadport-process";
        /// `wafers` on something other than the load port
        WAFERS_NOT_LOADPORT = "ctool::resolve::wafers-not-loadport";
        /// `residency` on a load port
        LOADPORT_RESIDENCY = "ctool::resolve::loadport-residency";
        /// a `residency` limit that is not positive
        RESIDENCY_ZERO = "ctool::resolve::residency-zero";
        /// `clean` on a load port
        LOADPORT_CLEAN = "ctool::resolve::loadport-clean";
        /// `clean every 0 wafers`, or a cleaning of 0 s
        CLEAN_ZERO = "ctool::resolve::clean-zero";
        /// a module without `at`
        MISSING_POSITION = "ctool::resolve::missing-position";
        /// a `module` or `airlock` without `process`
        MISSING_PROCESS = "ctool::resolve::missing-process";
        /// a negative handling time, process time or `dt`
        NEGATIVE = "ctool::resolve::negative";
        /// a variation outside [0 %, 100 %), or a `horizon` that is not positive
        OUT_OF_RANGE = "ctool::resolve::out-of-range";
        /// the tool has no `handling` statement
        MISSING_HANDLING = "ctool::resolve::missing-handling";
        /// the tool has no `recipe`
        MISSING_RECIPE = "ctool::resolve::missing-recipe";
        /// the tool has more than one `recipe` and not every one names its wafer type (`recipe A: ...`)
        MANY_RECIPES = "ctool::resolve::many-recipes";
        /// two recipes name the same wafer type
        DUPLICATE_TYPE = "ctool::resolve::duplicate-type";
        /// a `mix` entry names no wafer type (or the tool's one recipe is unnamed)
        UNKNOWN_TYPE = "ctool::resolve::unknown-type";
        /// warning: a wafer type that the `mix` never releases
        TYPE_NOT_IN_MIX = "ctool::resolve::type-not-in-mix";
        /// a `mix` cycle longer than 255 wafers
        MIX_TOO_LONG = "ctool::resolve::mix-too-long";
        /// a robot lacks `arms`, `speed` or `at`
        MISSING_ATTRIBUTE = "ctool::resolve::missing-attribute";
        /// a robot with more than 2 arms
        TOO_MANY_ARMS = "ctool::resolve::too-many-arms";
        /// a robot speed that is zero or negative
        BAD_SPEED = "ctool::resolve::bad-speed";
        /// more than one `noop` clause in a robot
        DUPLICATE_NOOP = "ctool::resolve::duplicate-noop";
        /// an arm number larger than the robot's arm count, in an arm list or in `holding` (there, also 0 or a non-number)
        NO_SUCH_ARM = "ctool::resolve::no-such-arm";
        /// a pattern with text after its `*`
        BAD_PATTERN = "ctool::resolve::bad-pattern";
        /// a pattern that matches no module
        EMPTY_PATTERN = "ctool::resolve::empty-pattern";
        /// a name in a module list that is not a declared module (the message says if it is a robot)
        UNKNOWN_MODULE = "ctool::resolve::unknown-module";
        /// warning: a module appears twice in one reach clause (a duplicate action is kept) or in one recipe step (the repetition is dropped)
        DUPLICATE_TARGET = "ctool::resolve::duplicate-target";
        /// `holding`, `full` or `step` given twice in one deadlock pattern
        DUPLICATE_CLAUSE = "ctool::resolve::duplicate-clause";
        /// a deadlock pattern with no `holding` clause
        DEADLOCK_WITHOUT_HOLDING = "ctool::resolve::deadlock-without-holding";
        /// a deadlock pattern with no `step` clause
        DEADLOCK_WITHOUT_STEP = "ctool::resolve::deadlock-without-step";
        /// a `holding` item without a `.` (not `ROBOT.ARM`)
        BAD_ARM_REF = "ctool::resolve::bad-arm-ref";
        /// the robot part of a `holding` item names no robot
        UNKNOWN_ROBOT = "ctool::resolve::unknown-robot";
        /// a `step` number larger than the number of recipe steps
        NO_SUCH_STEP = "ctool::resolve::no-such-step";
        /// a key that its settings block does not know
        UNKNOWN_SETTING = "ctool::resolve::unknown-setting";
        /// a word where a setting needs a number
        EXPECTED_NUMBER = "ctool::resolve::expected-number";
        /// `selection` not `sequential`/`free`, or `pair_actions` not `on`/`off`
        BAD_VALUE = "ctool::resolve::bad-value";
        /// a negative reward weight
        NEGATIVE_WEIGHT = "ctool::resolve::negative-weight";
        /// a non-zero `units` or `robots` padding below the number of modules or robots
        PADDING_TOO_SMALL = "ctool::resolve::padding-too-small";
    }

    /// The graph checks ([`crate::flow`], [`crate::transfer`], [`crate::cycles`]).
    mod check {
        /// the recipe has no process step: every step is the load port
        RECIPE_TOO_SHORT = "ctool::check::recipe-too-short";
        /// the first or last recipe step is not the load port alone
        RECIPE_ENDS = "ctool::check::recipe-ends";
        /// the load port is a middle step of the recipe
        LOADPORT_MID_RECIPE = "ctool::check::loadport-mid-recipe";
        /// warning: a module that no recipe step lists
        UNUSED_MODULE = "ctool::check::unused-module";
        /// no robot can move wafers from one recipe step to the next
        UNSERVED_STEP = "ctool::check::unserved-step";
        /// a robot whose body has no `pick`, `place` or `move`, in a tool with unserved recipe steps: reported instead of them (they are checked once it has a body)
        IDLE_ROBOT = "ctool::check::idle-robot";
        /// warning: `start full` with fewer wafers in the load port than modules to fill
        START_FULL_SUPPLY = "ctool::check::start-full-supply";
        /// warning: no wafer can finish within the `run` block's horizon (the earliest return is later)
        NO_WAFER_IN_HORIZON = "ctool::check::no-wafer-in-horizon";
        /// wafers can never reach a module at its step: no path from the load port gets there
        UNREACHABLE_MODULE = "ctool::check::unreachable-module";
        /// wafers placed into a module at its step can never leave towards the load port
        DEAD_END_MODULE = "ctool::check::dead-end-module";
        /// warning: a reach clause makes picks or places that no wafer can use
        UNUSED_ACTION = "ctool::check::unused-action";
        /// warning (advice when a deadlock pattern mentions its modules): wafers can travel in a cycle
        CYCLE = "ctool::check::cycle";
        /// warning: a residency limit shorter than a pick, which every wafer of the module passes
        RESIDENCY_INFEASIBLE = "ctool::check::residency-infeasible";
    }

    /// What ctool supports ([`crate::limits`]): sizes and magnitudes.
    mod limits {
        /// a size or value beyond what ctool supports (too many modules, robots, actions or recipe steps; a coordinate, time, speed, wafer supply, padding or reward weight out of range); the message gives the limit
        TOO_LARGE = "ctool::limits::too-large";
        /// `random_init_states` on a tool whose even recipe steps do not all have two modules, or with wafer types
        RANDOM_INIT_STATES = "ctool::limits::random-init-states";
    }

    /// The deadlock analysis ([`crate::deadlock`]; docs/analysis.md, section 7).
    mod deadlock {
        /// a deadlock is reachable: no wafer can ever return to the load port
        REACHABLE = "ctool::deadlock::reachable";
        /// a wafer can get stuck while others still finish
        STUCK_WAFER = "ctool::deadlock::stuck-wafer";
        /// (decomposition) a reachable state in which no wafer can move on; only new wafers can enter
        BLOCKED = "ctool::deadlock::blocked";
        /// no wafer can ever finish from the initial state
        NO_PROGRESS = "ctool::deadlock::no-progress";
        /// warning: a deadlock pattern forbids no pick in any reachable state
        UNUSED_PATTERN = "ctool::deadlock::unused-pattern";
        /// warning: a deadlock pattern makes the tool dead by itself
        BLOCKING_PATTERN = "ctool::deadlock::blocking-pattern";
        /// warning: the analysis hit a limit or could not confirm a candidate; nothing is claimed
        NOT_PROVED = "ctool::deadlock::not-proved";
        /// warning: the analysis covers the empty start only; `random_init_states` starts are not analysed
        RANDOM_STARTS = "ctool::deadlock::random-starts-not-covered";
        /// `deadlock auto` / `--masks auto`: the abstract state space is over the limit or the budget, so no table was synthesised
        AUTO_TOO_LARGE = "ctool::deadlock::auto-too-large";
        /// `deadlock auto` / `--masks auto`: from the initial state the tool cannot be emptied, whatever the masks forbid
        AUTO_NOT_LIVE = "ctool::deadlock::auto-not-live";
        /// `deadlock auto` / `--masks auto` with `random_init_states`: the synthesis starts from the spec's start state only
        AUTO_RANDOM_STARTS = "ctool::deadlock::auto-random-starts";
    }

    /// `ctoolc import` of the reference JSON ([`crate::import`]); spans point into the JSON.
    mod import {
        /// the file is not valid JSON
        BAD_JSON = "ctool::import::bad-json";
        /// a JSON value of the wrong type (e.g. a string where a number goes)
        WRONG_TYPE = "ctool::import::wrong-type";
        /// a key given twice in one object, or a step number given twice in `waypoint_list`
        DUPLICATE_KEY = "ctool::import::duplicate-key";
        /// a key that its object does not take (the top level, `args`, a deadlock entry)
        UNKNOWN_KEY = "ctool::import::unknown-key";
        /// error: no `unit_list` or `waypoint_list`, or a deadlock entry without `transport` or `waypoint`; warning: no `args`
        MISSING_KEY = "ctool::import::missing-key";
        /// warning: `args` lacks an entry whose reference default differs from ctool's, or `reward_functions`
        MISSING_ARG = "ctool::import::missing-arg";
        /// warning: a non-zero `episode_log_periodic_count`, which only controls the reference's logging
        IGNORED_KEY = "ctool::import::ignored-key";
        /// an unknown term in `reward_functions`
        UNKNOWN_REWARD = "ctool::import::unknown-reward";
        /// warning: a negative reward weight, written as 0
        NEGATIVE_WEIGHT = "ctool::import::negative-weight";
        /// warning: the text after the `*` of a pattern is dropped (the reference matches by prefix)
        PATTERN_SUFFIX = "ctool::import::pattern-suffix";
        /// a unit, robot or target name that cannot be written as a `.ctool` name
        BAD_NAME = "ctool::import::bad-name";
        /// a position without three coordinates, or a list entry without its three fields
        ARITY = "ctool::import::arity";
        /// a `unit_list` type other than `unit`, `airlock` and `loadport`
        UNKNOWN_UNIT_TYPE = "ctool::import::unknown-unit-type";
        /// warning: the non-zero process time of a load port is ignored
        LOADPORT_PROCESS = "ctool::import::loadport-process";
        /// a `waypoint_list` key that is not a step number
        BAD_STEP = "ctool::import::bad-step";
        /// a recipe step that lists no unit, or a `waypoint_list` without steps
        EMPTY_STEP = "ctool::import::empty-step";
        /// the step numbers of `waypoint_list` are not 1, 2, ..., K
        STEP_GAP = "ctool::import::step-gap";
        /// `action_list` names a robot that `transport_robot_list` does not declare
        UNKNOWN_ROBOT = "ctool::import::unknown-robot";
        /// `action_list` lists the robots in another order than `transport_robot_list`
        ROBOT_ORDER = "ctool::import::robot-order";
        /// an action command other than `no_op`, `pick`, `place` and `move`
        UNKNOWN_COMMAND = "ctool::import::unknown-command";
        /// warning: the non-zero arm index of a `move` is dropped
        MOVE_ARM = "ctool::import::move-arm";
        /// warning: an action entry with no target is skipped
        NO_TARGETS = "ctool::import::no-targets";
        /// a robot with more than one `no_op`
        DUPLICATE_NOOP = "ctool::import::duplicate-noop";
        /// warning: a robot without a `no_op` entry gets one, first in its actions
        IMPLICIT_NOOP = "ctool::import::implicit-noop";
        /// warning: a deadlock entry with no robot arm or no waypoint is skipped (it can never apply)
        INERT_DEADLOCK = "ctool::import::inert-deadlock";
        /// the generated `.ctool` text does not parse: a bug in the importer
        INTERNAL = "ctool::import::internal";
    }
}

#[cfg(test)]
mod tests {
    use super::ALL;

    #[test]
    fn codes_are_unique_and_well_formed() {
        let mut seen = std::collections::BTreeSet::new();
        for c in ALL {
            assert!(seen.insert(c.code), "`{}` is defined twice", c.code);
            let family = c.code.strip_prefix("ctool::").and_then(|r| r.split_once("::")).map(|(f, _)| f);
            assert!(
                matches!(family, Some("resolve" | "limits" | "check" | "deadlock" | "import")),
                "`{}` is not a compiler code",
                c.code
            );
            assert!(!c.summary.is_empty() && !c.summary.contains('\n'), "`{}` needs a one-line summary", c.code);
        }
    }
}
