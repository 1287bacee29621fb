//! `ctoolc simulate`: a tool under a baseline or a trained policy; UPEH
//! with its confidence interval, utilisation, the ceiling.

use super::{with_progress, Ctx};
use crate::args::{EpisodeArgs, Format, MasksArg};
use crate::error::CliError;
use crate::spec::{Checks, Spec};
use ctool_program::Program;
use ctool_runtime::eval::{evaluate, EpisodeStats, Evaluation, Hooks};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{EnvConfig, RngMode};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Simulate a tool under a baseline scheduler or a trained policy and report its UPEH.
///
/// UPEH = wafers returned to the load port in the horizon, scaled to one
/// hour; mean and 95% CI over the episodes. The time step and horizon
/// default to the spec's `run` block, else the paper's evaluation
/// protocol (dt 0.1 s, one hour, 5 episodes).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The spec (`.ctool`, or a reference `.json` imported on the fly).
    pub spec: PathBuf,
    /// Scheduler: random, greedy, lookahead, paper-track, the rollout
    /// planner (`rollout` or `rollout:base=lookahead,h=120,n=4`: base policy
    /// greedy|lookahead, continuation length h in simulated s, n sampled
    /// continuations per candidate; also w=WEIGHT, seed=SEED, moves=on|off,
    /// ev=on|off), the cyclic scheduler of single-arm robots (`cyclic` or
    /// `cyclic:h=900`: each order simulated h s), or a run folder with a
    /// trained policy (e.g. examples/policies/radial).
    #[arg(long, default_value = "greedy")]
    pub policy: String,
    /// Episodes.
    #[command(flatten)]
    pub episodes: EpisodeArgs,
    /// Write the event log of the first episode (JSON lines, docs/logs.md).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Masks: spec (the spec's patterns, or `deadlock auto` where it says
    /// so) or auto (synthesised, in place of the spec's patterns).
    #[arg(long, value_enum, default_value_t = MasksArg::Spec)]
    pub masks: MasksArg,
}

/// The report of `simulate`.
#[derive(Serialize)]
pub struct SimReport {
    /// Tool name.
    pub tool: String,
    /// Program hash.
    pub program_hash: String,
    /// Policy name.
    pub policy: String,
    /// Time step, s.
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// Generator.
    pub rng: RngMode,
    /// Mean UPEH.
    pub upeh_mean: f64,
    /// Half-width of the 95% confidence interval (`null` for one episode).
    pub upeh_ci95: Option<f64>,
    /// The throughput ceiling of `check`.
    pub ceiling: f64,
    /// The throughput bound for this horizon, wafers per hour (`null` when
    /// the program has none; docs/analysis.md, "Throughput bound").
    pub bound: Option<f64>,
    /// The steady-state bound, wafers per hour.
    pub bound_steady: Option<f64>,
    /// With variation: the bound on the mean over draws for this horizon,
    /// wafers per hour (docs/analysis.md §9, "The mean bound"); compare with `upeh_mean`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_bound: Option<f64>,
    /// Mean moving distance per episode, mm.
    pub moving_dist_mean: f64,
    /// Utilisation per recipe step group (mean over its modules and the episodes).
    pub groups: Vec<(String, f64)>,
    /// Utilisation per robot.
    pub robots: Vec<(String, f64)>,
    /// With residency limits: the mean violations per episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residency_violations_mean: Option<f64>,
    /// With residency limits: the mean scrapped wafers back per episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scrapped_mean: Option<f64>,
    /// With wafer types: per type (declaration order), its name, mean
    /// wafers per episode and UPEH.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub types: Vec<TypeReport>,
    /// Every episode.
    pub episodes: Vec<EpisodeStats>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Sub-steps per second of wall time.
    pub substeps_per_s: f64,
}

/// A policy chosen by name or run folder: how to make one per episode and
/// the environment it expects.
pub struct Chosen {
    /// Makes a fresh policy.
    pub make: Box<dyn Fn() -> Box<dyn Policy> + Sync>,
    /// Its environment configuration (the protocol's values are applied later).
    pub env: EnvConfig,
}

/// The policy `name` for `spec`: a baseline, or the trained policy of a run
/// folder (which must have been trained on this very program; it observes
/// as it was trained).
pub fn choose(name: &str, spec: &Spec, seed: u64) -> Result<Chosen, CliError> {
    let program = spec.program.clone();
    let dir = Path::new(name);
    if crate::run_folder::is_run(dir) {
        let l = crate::run_folder::policy(dir, &program)?;
        let env = l.env_config(&program, program.run.dt, program.run.horizon);
        let base = l.policy();
        return Ok(Chosen { make: Box::new(move || Box::new(base.clone()) as Box<dyn Policy>), env });
    }
    choose_baseline(name, &program, seed)
}

/// A baseline or planner by name (`policy::by_name`) for `program`, with
/// the usage error that says what is wrong with the name.
pub fn choose_baseline(
    name: &str,
    program: &std::sync::Arc<ctool_compiler::Program>,
    seed: u64,
) -> Result<Chosen, CliError> {
    policy::resolve(name, program, seed).map_err(|e| {
        CliError::Usage(match e {
            policy::PolicyError::Unknown { .. } => format!("{e}, or a run folder"),
            policy::PolicyError::DoesNotFit { .. } => format!("{e}; use greedy or lookahead"),
            policy::PolicyError::Options { .. } => e.to_string(),
        })
    })?;
    let n = name.to_string();
    let p = program.clone();
    Ok(Chosen {
        make: Box::new(move || policy::resolve(&n, &p, seed).expect("resolved above")),
        env: EnvConfig::from_program(program),
    })
}

/// Evaluates `chosen` under the protocol, with a progress bar on long runs
/// and the event log of the first episode when asked.
pub fn run_protocol(
    spec: &Spec,
    chosen: &Chosen,
    protocol: &ctool_runtime::Protocol,
    label: &str,
    log: Option<&Path>,
) -> Result<Evaluation, CliError> {
    let program = &spec.program;
    let total = protocol.substeps_per_episode(program).map(|n| n * protocol.episodes);
    let log_file = match log {
        Some(path) => Some(std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| CliError::write(path, e))?)),
        None => None,
    };
    with_progress(total, label, |counter| {
        let hooks =
            Hooks { progress: Some(counter), log: log_file.map(|f| Box::new(f) as Box<dyn std::io::Write + Send>) };
        evaluate(program, &chosen.env, protocol, chosen.make.as_ref(), hooks)
    })
    .map_err(|e| match e {
        ctool_runtime::eval::EvalError::Log(io) => CliError::write(log.unwrap_or(Path::new("log")), io),
        other => CliError::Input(other.to_string()),
    })
}

/// Runs `simulate`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let spec = Spec::load_with(&a.spec, ctx.style, Checks::Full, a.masks.into())?;
    let resolved = a.episodes.resolve(spec.run)?;
    let protocol = resolved.protocol;
    a.episodes.check_cost(&protocol, &spec.program)?;
    let chosen = choose(&a.policy, &spec, protocol.first_seed)?;
    let start = Instant::now();
    let label = format!("{} {}", spec.program.tool, a.policy);
    let e = run_protocol(&spec, &chosen, &protocol, &label, a.log.as_deref())?;
    let wall = start.elapsed().as_secs_f64();
    let report = sim_report(&spec, &a.policy, &e, wall);
    match a.format {
        Format::Json => crate::outln!("{}", serde_json::to_string_pretty(&report).expect("serialisable")),
        Format::Text => crate::out!("{}", report_text(&report, &spec, &resolved.header)),
    }
    Ok(ExitCode::SUCCESS)
}

fn sim_report(spec: &Spec, policy: &str, e: &Evaluation, wall: f64) -> SimReport {
    let program = &spec.program;
    let c = &spec.compiled;
    let groups = program
        .recipe
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.iter().all(|&m| m == program.loadport))
        .map(|(k, s)| {
            let u = s.iter().map(|&m| e.module_busy[m.index()]).sum::<f64>() / s.len() as f64;
            (format!("{} {}", k + 1, step_text(c, k)), u)
        })
        .collect();
    let robots = program.robots.iter().zip(&e.robot_busy).map(|(rb, &u)| (rb.name.clone(), u)).collect();
    SimReport {
        tool: program.tool.clone(),
        program_hash: program.hash.clone(),
        policy: policy.to_string(),
        dt: e.protocol.dt,
        horizon: e.protocol.horizon,
        rng: e.protocol.rng,
        upeh_mean: e.upeh_mean,
        upeh_ci95: e.upeh_ci95,
        ceiling: c.ceiling.wafers_per_hour,
        bound: program.bound.as_ref().map(|b| b.wafers_per_hour_within(e.protocol.horizon)),
        bound_steady: program.bound.as_ref().map(|b| b.steady_wafers_per_hour),
        mean_bound: program.bound.as_ref().and_then(|b| b.mean_wafers_per_hour_within(e.protocol.horizon)),
        moving_dist_mean: e.moving_dist_mean,
        groups,
        robots,
        residency_violations_mean: mean_of(&e.episodes, |x| x.residency_violations),
        scrapped_mean: mean_of(&e.episodes, |x| x.scrapped),
        types: type_reports(program, &e.episodes, e.protocol.horizon),
        episodes: e.episodes.clone(),
        wall_s: wall,
        substeps_per_s: e.substeps as f64 / wall.max(1e-9),
    }
}

/// One wafer type's share of an evaluation.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TypeReport {
    /// The type's name.
    pub name: String,
    /// Mean wafers of this type per episode.
    pub wafers_mean: f64,
    /// Its UPEH: `wafers_mean * 3600 / horizon`.
    pub upeh_mean: f64,
}

/// Per-type means of `episodes` (empty without wafer types).
pub fn type_reports(program: &Program, episodes: &[EpisodeStats], horizon: f64) -> Vec<TypeReport> {
    let n = episodes.len().max(1) as f64;
    program
        .types
        .iter()
        .enumerate()
        .map(|(t, ty)| {
            let sum: u32 =
                episodes.iter().map(|e| e.wafers_by_type.as_ref().and_then(|w| w.get(t).copied()).unwrap_or(0)).sum();
            let mean = sum as f64 / n;
            TypeReport { name: ty.name.clone(), wafers_mean: mean, upeh_mean: mean * 3600.0 / horizon }
        })
        .collect()
}

/// The mean of a per-episode count that only programs with residency
/// limits have (`None` without them).
pub fn mean_of(episodes: &[EpisodeStats], f: impl Fn(&EpisodeStats) -> Option<u32>) -> Option<f64> {
    let xs: Option<Vec<u32>> = episodes.iter().map(f).collect();
    xs.filter(|x| !x.is_empty()).map(|x| x.iter().map(|&v| v as f64).sum::<f64>() / x.len() as f64)
}

/// Step `k` (0-based) as the recipe names it: its modules, abbreviated.
fn step_text(c: &ctool_compiler::Compiled, k: usize) -> String {
    let mods = &c.tool.recipe[k].modules;
    let names: Vec<&str> = mods.iter().map(|&m| c.tool.modules[m].name.as_str()).collect();
    if names.len() <= 2 {
        names.join(", ")
    } else {
        format!("{} .. {} ({})", names[0], names[names.len() - 1], names.len())
    }
}

/// What ended an episode early or starved it, one line per kind: deadlocks
/// (frozen with wafers in the tool) and the wafer supply running out.
pub fn episode_notes(episodes: &[EpisodeStats]) -> Vec<String> {
    let mut out = Vec::new();
    let dead: Vec<String> =
        episodes.iter().filter_map(|e| e.deadlocked_at.map(|t| format!("seed {} at t = {t:.1} s", e.seed))).collect();
    if !dead.is_empty() {
        out.push(format!(
            "deadlocked (no action possible since the last handover): {}; `ctoolc check` finds such states",
            dead.join(", ")
        ));
    }
    let dry: Vec<String> = episodes
        .iter()
        .filter(|e| e.supply_exhausted_at.is_some_and(|t| t < e.time))
        .map(|e| format!("seed {} at t = {:.1} s", e.seed, e.supply_exhausted_at.unwrap_or(0.0)))
        .collect();
    if !dry.is_empty() {
        out.push(format!(
            "wafer supply exhausted (the load port had no unprocessed wafer left): {}; raise `wafers` on the load port",
            dry.join(", ")
        ));
    }
    out
}

/// `x` as a percentage of `of` (0 when `of` is 0).
pub fn pct_of(x: f64, of: f64) -> f64 {
    if of > 0.0 {
        100.0 * x / of
    } else {
        0.0
    }
}

/// `± 1.2` or `± n/a` (one episode has no confidence interval).
pub fn ci_text(ci: Option<f64>) -> String {
    ci.map_or("± n/a".to_string(), |c| format!("± {c:.1}"))
}

fn report_text(r: &SimReport, spec: &Spec, header: &str) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "{}: `{}` under `{}`, {header}", spec.name, r.tool, r.policy);
    let wafers: Vec<String> = r.episodes.iter().map(|e| e.wafers.to_string()).collect();
    let _ = writeln!(
        o,
        "  UPEH        {:.1} {} (95% CI; wafers per episode: {})",
        r.upeh_mean,
        ci_text(r.upeh_ci95),
        wafers.join(", ")
    );
    let _ = writeln!(
        o,
        "  ceiling     {:.1} wafers/h (bottleneck {}), reached {:.0} %",
        r.ceiling,
        spec.compiled.ceiling.bottleneck.join(", "),
        100.0 * r.upeh_mean / r.ceiling
    );
    if let (Some(b), Some(steady)) = (r.bound, r.bound_steady) {
        let _ = writeln!(
            o,
            "  bound       {b:.1} wafers/h in {} s (steady {steady:.1}), reached {:.0} %",
            r.horizon,
            pct_of(r.upeh_mean, b)
        );
    }
    if let Some(m) = r.mean_bound {
        let _ = writeln!(
            o,
            "  mean bound  {m:.1} wafers/h in {} s on average, reached {:.0} %",
            r.horizon,
            pct_of(r.upeh_mean, m)
        );
    }
    if let (Some(v), Some(sc)) = (r.residency_violations_mean, r.scrapped_mean) {
        let per: Vec<String> = r.episodes.iter().map(|e| e.residency_violations.unwrap_or(0).to_string()).collect();
        let _ = writeln!(
            o,
            "  residency   {v:.1} violations per episode ({}), {sc:.1} scrapped wafers back per episode",
            per.join(", ")
        );
    }
    if !r.types.is_empty() {
        let per: Vec<String> =
            r.types.iter().map(|t| format!("{} {:.1} ({:.1} wafers)", t.name, t.upeh_mean, t.wafers_mean)).collect();
        let _ = writeln!(o, "  per type    {} UPEH", per.join(", "));
    }
    for line in episode_notes(&r.episodes) {
        let _ = writeln!(o, "  note        {line}");
    }
    let _ = writeln!(o, "  moving      {:.0} mm per episode", r.moving_dist_mean);
    let _ = writeln!(o, "  utilisation (share of the episode busy)");
    let w = r.groups.iter().map(|g| g.0.len()).chain(r.robots.iter().map(|g| g.0.len())).max().unwrap_or(0);
    for (g, u) in &r.groups {
        let _ = writeln!(o, "    step {g:<w$}  {:5.1} %", 100.0 * u);
    }
    for (g, u) in &r.robots {
        let _ = writeln!(o, "    robot {g:<w$} {:5.1} %", 100.0 * u);
    }
    let _ = writeln!(o, "  wall        {:.3} s ({:.2} M sub-steps/s)", r.wall_s, r.substeps_per_s / 1e6);
    o
}
