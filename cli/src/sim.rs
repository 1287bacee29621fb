//! `ctoolc simulate`, `replay` and `bench`: the runtime from the command line.

use crate::exit;
use crate::render::{render_all, Style};
use ctool_compiler::{Compiled, Program};
use ctool_runtime::eval::{mean_ci95, run_episode, EpisodeStats};
use ctool_runtime::log::EventLog;
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::trace::{replay, Tolerance, Trace};
use ctool_runtime::{Env, EnvConfig, RngMode};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Reads and compiles a spec: a `.ctool` file, or a reference `.json`
/// config imported on the fly. Diagnostics are printed; `Err` is the exit code.
pub fn load(path: &Path, style: Style) -> Result<Compiled, i32> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        eprintln!("error: cannot read `{name}`: {e}");
        exit::USAGE
    })?;
    let src = if path.extension().is_some_and(|e| e == "json") {
        match ctool_compiler::import::import_json_file(&text, &name) {
            Ok(i) => i.text,
            Err(d) => {
                eprint!("{}", render_all(&d, &name, &text, style));
                return Err(exit::INVALID);
            }
        }
    } else {
        text
    };
    match ctool_compiler::compile_source(&src) {
        Ok(c) => Ok(c),
        Err(d) => {
            eprint!("{}", render_all(&d, &name, &src, style));
            let n = d.error_count();
            eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
            Err(exit::INVALID)
        }
    }
}

/// Options of `simulate`.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Baseline name.
    pub policy: String,
    /// Time step, s.
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// Number of seeds (episodes).
    pub seeds: u64,
    /// First seed.
    pub seed: u64,
    /// Generator.
    pub rng: RngMode,
    /// Event log of the first episode.
    pub log: Option<std::path::PathBuf>,
    /// JSON output.
    pub json: bool,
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
    /// Half-width of the 95% confidence interval.
    pub upeh_ci95: f64,
    /// The throughput ceiling of `check`.
    pub ceiling: f64,
    /// Mean moving distance per episode, mm.
    pub moving_dist_mean: f64,
    /// Utilisation per recipe step group (mean over its modules and the episodes).
    pub groups: Vec<(String, f64)>,
    /// Utilisation per robot.
    pub robots: Vec<(String, f64)>,
    /// Every episode.
    pub episodes: Vec<EpisodeStats>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Sub-steps per second of wall time.
    pub substeps_per_s: f64,
}

fn env_for(program: &Arc<Program>, dt: f64, horizon: f64, rng: RngMode) -> Result<Env, i32> {
    let mut cfg = EnvConfig::from_program(program);
    cfg.dt = dt;
    cfg.horizon = horizon;
    cfg.rng = rng;
    Env::new(program.clone(), cfg).map_err(|e| {
        eprintln!("error: {e}");
        exit::INVALID
    })
}

fn progress_bar(total: u64, what: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new(total);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} sub-steps, ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    // Only runs longer than a second show it.
    pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    Some(pb)
}

/// Runs `simulate`.
pub fn simulate(c: &Compiled, file: &str, o: &SimOptions) -> i32 {
    let program = Arc::new(c.program.clone());
    let mut env = match env_for(&program, o.dt, o.horizon, o.rng) {
        Ok(e) => e,
        Err(code) => return code,
    };
    let run_dir = Path::new(&o.policy);
    let mut pol: Box<dyn Policy> = if run_dir.join("spec.ctool").exists() {
        // A trained policy; it must have been trained on this very program.
        match ctool_trainer::run::load_policy(run_dir, Some(&program)) {
            Ok(l) => {
                // Observe as the policy was trained (layout, reward weights).
                let mut c = ctool_trainer::ppo::env_config(&l.sidecar.config, &program, o.dt, o.horizon);
                c.rng = o.rng;
                env = match Env::new(program.clone(), c) {
                    Ok(e) => e,
                    Err(e) => {
                        eprintln!("error: {e}");
                        return exit::INVALID;
                    }
                };
                Box::new(ctool_trainer::ppo::NetPolicy::new(l.net, "ppo"))
            }
            Err(e) => {
                eprintln!("error: {e}");
                return exit::INVALID;
            }
        }
    } else {
        match policy::by_name(&o.policy, &program, o.seed) {
            Some(p) => p,
            None => {
                eprintln!(
                    "error: unknown policy `{}`; baselines: {}, or a run folder",
                    o.policy,
                    policy::BASELINES.join(", ")
                );
                return exit::USAGE;
            }
        }
    };
    let rounds = if o.dt > 0.0 { (o.horizon / o.dt).ceil() as u64 + 1 } else { 0 };
    let per_episode = rounds * program.robots.len() as u64;
    let pb = progress_bar(per_episode * o.seeds, &format!("{} {}", program.tool, o.policy));
    let start = Instant::now();
    let mut episodes = Vec::new();
    for k in 0..o.seeds {
        let seed = o.seed + k;
        let mut log = match (&o.log, k) {
            (Some(path), 0) => {
                env.set_recording(true);
                let f = match std::fs::File::create(path) {
                    Ok(f) => f,
                    Err(e) => {
                        eprintln!("error: cannot write `{}`: {e}", path.display());
                        return exit::USAGE;
                    }
                };
                env.reset(seed);
                match EventLog::new(std::io::BufWriter::new(f), &env, pol.name(), seed) {
                    Ok(l) => Some(l),
                    Err(e) => {
                        eprintln!("error: cannot write `{}`: {e}", path.display());
                        return exit::USAGE;
                    }
                }
            }
            _ => {
                env.set_recording(false);
                None
            }
        };
        let mut t_before = 0.0;
        let mut io_err = None;
        let mut n = 0u64;
        let stats = run_episode(&mut env, pol.as_mut(), seed, |e, _| {
            if let Some(l) = log.as_mut() {
                if let Err(err) = l.record(e, t_before) {
                    io_err.get_or_insert(err);
                }
            }
            t_before = e.time();
            n += 1;
            if n % 65536 == 0 {
                if let Some(pb) = &pb {
                    if start.elapsed().as_secs_f64() > 1.0 && pb.is_hidden() {
                        pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                    }
                    pb.inc(65536);
                }
            }
        });
        if let Some(l) = log {
            if let Err(e) = io_err.map_or_else(|| l.finish(&stats).map(|_| ()), Err) {
                eprintln!("error: writing the log failed: {e}");
                return exit::USAGE;
            }
        }
        episodes.push(stats);
    }
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
    let wall = start.elapsed().as_secs_f64();
    let upeh: Vec<f64> = episodes.iter().map(|e| e.upeh).collect();
    let (mean, ci) = mean_ci95(&upeh);
    let substeps: u64 = episodes.iter().map(|e| e.substeps).sum();
    let n = episodes.len() as f64;
    let groups = program
        .recipe
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.iter().all(|&m| m == program.loadport))
        .map(|(k, s)| {
            let u: f64 = episodes
                .iter()
                .map(|e| s.iter().map(|&m| e.module_busy[m as usize]).sum::<f64>() / s.len() as f64)
                .sum::<f64>()
                / n;
            let written = c.tool.recipe[k].span;
            (format!("{}", k + 1) + " " + &step_text(c, written), u)
        })
        .collect();
    let robots = program
        .robots
        .iter()
        .enumerate()
        .map(|(r, rb)| (rb.name.clone(), episodes.iter().map(|e| e.robot_busy[r]).sum::<f64>() / n))
        .collect();
    let report = SimReport {
        tool: program.tool.clone(),
        program_hash: program.hash.clone(),
        policy: o.policy.clone(),
        dt: o.dt,
        horizon: o.horizon,
        rng: o.rng,
        upeh_mean: mean,
        upeh_ci95: ci,
        ceiling: c.ceiling.wafers_per_hour,
        moving_dist_mean: episodes.iter().map(|e| e.moving_dist as f64).sum::<f64>() / n,
        groups,
        robots,
        episodes,
        wall_s: wall,
        substeps_per_s: substeps as f64 / wall.max(1e-9),
    };
    if o.json {
        println!("{}", serde_json::to_string_pretty(&report).expect("serialisable"));
    } else {
        print!("{}", report_text(&report, file, c));
    }
    exit::OK
}

fn step_text(c: &Compiled, span: ctool_grammar::ast::Span) -> String {
    // The step as the recipe names it (module names when spans are unknown).
    let _ = span;
    let k = c.tool.recipe.iter().position(|s| s.span == span).unwrap_or(0);
    let mods = &c.tool.recipe[k].modules;
    let names: Vec<&str> = mods.iter().map(|&m| c.tool.modules[m].name.as_str()).collect();
    if names.len() <= 2 {
        names.join(", ")
    } else {
        format!("{} .. {} ({})", names[0], names[names.len() - 1], names.len())
    }
}

fn report_text(r: &SimReport, file: &str, c: &Compiled) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{file}: `{}` under `{}`, dt {} s, horizon {} s, {} episode{}, rng {}",
        r.tool,
        r.policy,
        r.dt,
        r.horizon,
        r.episodes.len(),
        if r.episodes.len() == 1 { "" } else { "s" },
        match r.rng {
            RngMode::Seeded => "seeded",
            RngMode::Reference => "reference",
        }
    );
    let wafers: Vec<String> = r.episodes.iter().map(|e| e.wafers.to_string()).collect();
    let _ = writeln!(
        o,
        "  UPEH        {:.1} ± {:.1} (95% CI; wafers per episode: {})",
        r.upeh_mean,
        r.upeh_ci95,
        wafers.join(", ")
    );
    let _ = writeln!(
        o,
        "  ceiling     {:.1} wafers/h (bottleneck {}), reached {:.0} %",
        r.ceiling,
        c.ceiling.bottleneck.join(", "),
        100.0 * r.upeh_mean / r.ceiling
    );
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

/// Runs `replay`.
pub fn replay_cmd(c: &Compiled, trace_path: &Path) -> i32 {
    let text = match std::fs::read_to_string(trace_path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", trace_path.display());
            return exit::USAGE;
        }
    };
    let trace = match Trace::parse(&text) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: `{}` is not a reference trace: {e}", trace_path.display());
            return exit::USAGE;
        }
    };
    match replay(Arc::new(c.program.clone()), &trace, Tolerance::default()) {
        Ok(n) => {
            println!("identical ({n} sub-steps, {} wafers, t = {} s)", trace.footer.done, trace.footer.t_end);
            exit::OK
        }
        Err(m) => {
            println!("{m}");
            exit::INVALID
        }
    }
}

/// The report of `bench`.
#[derive(Serialize)]
pub struct BenchReport {
    /// Tool.
    pub tool: String,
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
pub fn bench(c: &Compiled, substeps: u64, dt: f64, json: bool) -> i32 {
    let program = Arc::new(c.program.clone());
    let mut env = match env_for(&program, dt, 1.0e9, RngMode::Seeded) {
        Ok(e) => e,
        Err(code) => return code,
    };
    let mut pol = policy::RandomPolicy::new(1);
    env.reset(1);
    // Warm up.
    for _ in 0..10_000 {
        let a = pol.act(&env);
        env.step(a);
    }
    let start = Instant::now();
    for _ in 0..substeps {
        let a = pol.act(&env);
        std::hint::black_box(env.step(a));
        std::hint::black_box(env.obs());
    }
    let wall = start.elapsed().as_secs_f64();
    // Mask evaluation alone, on the states of a short run.
    let mut evals = 0u64;
    let mut robot_masks = 0u64;
    let mut t_mask = 0.0;
    env.reset(2);
    for _ in 0..20_000 {
        let t0 = Instant::now();
        for _ in 0..8 {
            evals += env.recompute_mask() as u64;
            robot_masks += 1;
        }
        t_mask += t0.elapsed().as_secs_f64();
        let a = pol.act(&env);
        env.step(a);
    }
    let r = BenchReport {
        tool: program.tool.clone(),
        substeps,
        wall_s: wall,
        substeps_per_s: substeps as f64 / wall,
        ns_per_mask: t_mask * 1e9 / evals.max(1) as f64,
        ns_per_robot_mask: t_mask * 1e9 / robot_masks.max(1) as f64,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&r).expect("serialisable"));
    } else {
        println!(
            "{}: {} sub-steps in {:.3} s = {:.0} sub-steps/s (random policy, one thread, observation and mask every sub-step)",
            r.tool, r.substeps, r.wall_s, r.substeps_per_s
        );
        println!(
            "  mask: {:.1} ns per action program, {:.1} ns per robot decision",
            r.ns_per_mask, r.ns_per_robot_mask
        );
    }
    exit::OK
}

/// Policies usable by `simulate` (for `--help`).
pub fn policy_names() -> String {
    policy::BASELINES.join(", ")
}
