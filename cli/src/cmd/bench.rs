//! `ctoolc bench`: simulator speed, sub-steps per second and nanoseconds
//! per mask.

use super::Ctx;
use crate::args::{Defaults, Format, MasksArg};
use crate::error::CliError;
use crate::spec::{Checks, Spec};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{Env, EnvConfig};
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Measure simulator speed: sub-steps/s with the random policy (one
/// thread, observation and mask every sub-step) and ns per mask.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The spec.
    pub spec: PathBuf,
    /// Sub-steps to time.
    #[arg(long, default_value_t = 2_000_000)]
    pub steps: u64,
    /// Time step, s (0 = event-driven) [default: the spec's `run` block, or 0.1]
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Masks: spec (the spec's patterns, or `deadlock auto` where it says
    /// so) or auto (synthesised, in place of the spec's patterns).
    #[arg(long, value_enum, default_value_t = MasksArg::Spec)]
    pub masks: MasksArg,
}

/// The report of `bench`.
#[derive(Serialize)]
pub struct BenchReport {
    /// Tool.
    pub tool: String,
    /// Time step, s.
    pub dt: f64,
    /// Sub-steps simulated.
    pub substeps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Sub-steps per second (random policy; observation and mask every sub-step).
    pub substeps_per_s: f64,
    /// Nanoseconds per mask evaluation (one action's program).
    pub ns_per_mask: f64,
    /// Nanoseconds per full mask of the current robot.
    pub ns_per_robot_mask: f64,
}

/// Runs `bench`: the random policy on one thread.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let spec = Spec::load_with(&a.spec, ctx.style, Checks::Full, a.masks.into())?;
    let dt = match (a.dt, spec.run) {
        (Some(d), _) => d,
        (None, Defaults::Spec { dt: Some(d), .. }) => d,
        _ => ctool_runtime::Protocol::PAPER.dt,
    };
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(CliError::Usage(format!("--dt must be a time step >= 0 s (0 = event-driven), not {dt}")));
    }
    let program = spec.program.clone();
    let mut cfg = EnvConfig::from_program(&program);
    cfg.dt = dt;
    cfg.horizon = 1.0e9;
    let mut env = Env::new(program.clone(), cfg).map_err(|e| CliError::Input(e.to_string()))?;
    let mut pol = policy::RandomPolicy::new(1);
    env.reset(1);
    // Warm up.
    for _ in 0..10_000 {
        let a = pol.act(&env);
        env.step(a);
    }
    let start = Instant::now();
    for _ in 0..a.steps {
        let act = pol.act(&env);
        std::hint::black_box(env.step(act));
        std::hint::black_box(env.obs());
    }
    let wall = start.elapsed().as_secs_f64();
    // Mask evaluation alone, on the states of a short run.
    let (mut evals, mut robot_masks, mut t_mask) = (0u64, 0u64, 0.0);
    env.reset(2);
    for _ in 0..20_000 {
        let t0 = Instant::now();
        for _ in 0..8 {
            evals += env.recompute_mask() as u64;
            robot_masks += 1;
        }
        t_mask += t0.elapsed().as_secs_f64();
        let act = pol.act(&env);
        env.step(act);
    }
    let r = BenchReport {
        tool: program.tool.clone(),
        dt,
        substeps: a.steps,
        wall_s: wall,
        substeps_per_s: a.steps as f64 / wall,
        ns_per_mask: t_mask * 1e9 / evals.max(1) as f64,
        ns_per_robot_mask: t_mask * 1e9 / robot_masks.max(1) as f64,
    };
    match a.format {
        Format::Json => crate::outln!("{}", serde_json::to_string_pretty(&r).expect("serialisable")),
        Format::Text => {
            crate::outln!(
                "{}: {} sub-steps in {:.3} s = {:.0} sub-steps/s (dt {dt} s, random policy, one thread, observation and mask every sub-step)",
                r.tool, r.substeps, r.wall_s, r.substeps_per_s
            );
            crate::outln!(
                "  mask: {:.1} ns per action program, {:.1} ns per robot decision",
                r.ns_per_mask,
                r.ns_per_robot_mask
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
