//! `ctoolc replay`: a recorded trace fed through the simulator. Two kinds:
//! a reference simulator trace (`ctool-reference-trace/1`: every recorded
//! value compared, sub-step by sub-step) and the counterexample that
//! `ctoolc check --trace` writes (`ctool-deadlock-trace/1`: its actions sent
//! in order, then the final state compared and, for a deadlock, the tool
//! checked to be frozen).

use super::Ctx;
use crate::error::{exit, read_text, CliError};
use crate::spec::{Checks, Spec};
use ctool_compiler::deadlock::{self, Kind, Phase};
use ctool_program::ActionId;
use ctool_runtime::trace::{replay, Tolerance, Trace};
use ctool_runtime::{Env, EnvConfig};
use std::path::PathBuf;
use std::process::ExitCode;

/// Replay a trace and compare: a reference trace sub-step by sub-step, or a
/// counterexample of `check --trace`.
///
/// Prints `identical` (exit 0) or the first difference (exit 1).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The spec (`.ctool`, or the reference `.json`).
    pub spec: PathBuf,
    /// The trace: ctool-reference-trace/1 JSON lines, or the
    /// ctool-deadlock-trace/1 JSON of `check --trace`.
    pub trace: PathBuf,
}

/// Runs `replay`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    // The reference's own configurations may deadlock, and a deadlock trace
    // is of a tool that does: both are replayed as they are.
    let spec = Spec::load_with(&a.spec, ctx.style, Checks::NoDeadlock, ctool_compiler::Masks::Spec)?;
    let text = read_text(&a.trace)?;
    let name = a.trace.display().to_string();
    if text.contains(deadlock::trace::FORMAT) && text.trim_start().starts_with('{') {
        if let Ok(t) = deadlock::Trace::from_json(&text) {
            return replay_counterexample(&spec, &t, &name);
        }
    }
    let trace = Trace::parse(&text).map_err(|e| {
        CliError::Input(format!("`{name}` is neither a reference trace nor a `check --trace` counterexample: {e}"))
    })?;
    match replay(spec.program.clone(), &trace, Tolerance::default()) {
        Ok(n) => {
            crate::outln!("identical ({n} sub-steps, {} wafers, t = {} s)", trace.footer.done, trace.footer.t_end);
            Ok(ExitCode::SUCCESS)
        }
        Err(m) => {
            crate::outln!("{m}");
            Ok(ExitCode::from(exit::INVALID))
        }
    }
}

/// Sub-steps to wait for an action to become valid before giving up.
const PATIENCE: usize = 2_000_000;

fn idle(env: &Env) -> bool {
    env.state().robots.iter().all(|r| r.remaining == 0.0 && r.action.is_none())
}

/// Sends the actions of a `check --trace` counterexample, then compares the
/// final state with the trace's.
fn replay_counterexample(spec: &Spec, t: &deadlock::Trace, name: &str) -> Result<ExitCode, CliError> {
    let p = &spec.program;
    if t.program_hash != p.hash {
        return Err(CliError::Input(format!(
            "`{name}` was written for another program (tool `{}`, hash {}); this spec is `{}` ({}): run \
             `ctoolc check --trace` on this spec",
            t.tool,
            t.program_hash.chars().take(12).collect::<String>(),
            p.tool,
            p.hash.chars().take(12).collect::<String>()
        )));
    }
    let mut cfg = EnvConfig::from_program(p);
    cfg.horizon = 1.0e7;
    cfg.dt = 1.0;
    let mut env = Env::new(p.clone(), cfg).map_err(|e| CliError::Input(e.to_string()))?;
    env.reset(1);
    let fail = |k: usize, why: String| {
        crate::outln!("step {}: {why}", k + 1);
        Ok(ExitCode::from(exit::INVALID))
    };
    for (k, x) in t.actions.iter().enumerate() {
        let Some(act) = p.actions.get(x.id as usize) else {
            return fail(k, format!("action {} is not in the action table", x.id));
        };
        let id = ActionId(x.id);
        let robot = act.robot;
        let mut sent = false;
        for _ in 0..PATIENCE {
            let ready = match x.phase {
                Phase::Atomic => idle(&env),
                Phase::Issue => true,
                Phase::Complete => {
                    // The action issued earlier completes: wait for its robot.
                    let r = env.state().robot(robot);
                    if r.action.is_none() && r.remaining == 0.0 {
                        sent = true;
                        break;
                    }
                    false
                }
            };
            if ready && env.current_robot() == robot && env.is_valid(id) {
                let r = env.step(id);
                if r.invalid {
                    return fail(k, format!("`{} {} arm {} {}` was refused", x.robot, x.command, x.arm, x.target));
                }
                sent = true;
                break;
            }
            let n = env.noop();
            env.step(n);
        }
        if !sent {
            return fail(k, format!("`{} {} arm {} {}` never became valid", x.robot, x.command, x.arm, x.target));
        }
    }
    for _ in 0..PATIENCE {
        if idle(&env) {
            break;
        }
        let n = env.noop();
        env.step(n);
    }
    let s = env.state();
    for w in &t.state {
        let (wafer, step) = if let Some(m) = p.modules.iter().position(|m| m.name == w.at) {
            (s.modules[m].slot.wafer, s.modules[m].slot.step)
        } else {
            let found = w.at.rsplit_once('.').and_then(|(r, arm)| {
                let r = p.robots.iter().position(|x| x.name == r)?;
                let arm: usize = arm.parse().ok().filter(|a: &usize| (1..=2).contains(a))?;
                Some(s.robots[r].arms[arm - 1])
            });
            match found {
                Some(slot) => (slot.wafer, slot.step),
                None => return fail(t.actions.len(), format!("the trace names `{}`, which this tool lacks", w.at)),
            }
        };
        if wafer == 0 || step != w.step as u32 {
            crate::outln!(
                "final state differs: `{}` should hold a step-{} wafer, but holds {}",
                w.at,
                w.step,
                if wafer == 0 { "none".to_string() } else { format!("a step-{step} wafer") }
            );
            return Ok(ExitCode::from(exit::INVALID));
        }
    }
    let what = match (t.kind, env.stuck()) {
        (Kind::Deadlock, true) => "; no action is possible there",
        (Kind::Deadlock, false) => "; from there no wafer can reach the load port again (the analysis' proof)",
        (Kind::StuckWafer, _) => "; the wafers marked stuck can never finish from there",
        (Kind::Blocked, _) => "",
    };
    crate::outln!(
        "identical ({} actions: the simulator reaches the trace's final state at t = {:.1} s{what})",
        t.actions.len(),
        env.time()
    );
    Ok(ExitCode::SUCCESS)
}
