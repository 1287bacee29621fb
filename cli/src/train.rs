//! `ctoolc train` and `ctoolc eval`: the PPO trainer from the command line.

use crate::exit;
use crate::render::Style;
use crate::sim;
use ctool_runtime::eval::{mean_ci95, run_episode};
use ctool_runtime::log::EventLog;
use ctool_runtime::policy;
use ctool_trainer::config::TrainConfig;
use ctool_trainer::ppo::{env_config, NetPolicy};
use ctool_trainer::run::{self, Progress};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Flags of `train` that override the configuration (file or defaults).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Overrides {
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Total transitions (robot decisions) to train for.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Parallel environments.
    #[arg(long)]
    pub envs: Option<usize>,
    /// Learning rate.
    #[arg(long)]
    pub lr: Option<f64>,
    /// Observation layout: reference or time-left.
    #[arg(long)]
    pub obs: Option<String>,
    /// Evaluate (and keep the best policy) every N updates; 0 = never.
    #[arg(long)]
    pub eval_every: Option<usize>,
    /// Skip decisions whose only legal action is the no-op.
    #[arg(long)]
    pub skip_forced: Option<bool>,
    /// Discount per `substep` or per simulated second (`time`).
    #[arg(long)]
    pub discount: Option<String>,
    /// Entropy bonus coefficient.
    #[arg(long)]
    pub ent_coef: Option<f64>,
    /// Behaviour cloning of a baseline before PPO (greedy, paper-track, none).
    #[arg(long)]
    pub pretrain: Option<String>,
    /// Start from the best policy of another run folder (fine-tuning).
    #[arg(long)]
    pub init: Option<String>,
    /// Training time step, s (the paper trains at 1 s).
    #[arg(long)]
    pub dt: Option<f64>,
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Runs `train`.
pub fn train(spec: &Path, out: &Path, config: Option<&Path>, ov: &Overrides, resume: bool, style: Style) -> i32 {
    let spec_text = match std::fs::read_to_string(spec) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", spec.display());
            return exit::USAGE;
        }
    };
    let c = match sim::load(spec, style) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let mut cfg = match config {
        None => TrainConfig::default(),
        Some(p) => match std::fs::read_to_string(p).map_err(|e| e.to_string()).and_then(|t| TrainConfig::from_toml(&t))
        {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: `{}`: {e}", p.display());
                return exit::USAGE;
            }
        },
    };
    if resume {
        // The run's own configuration is used; only the length may grow.
        if let Ok(text) = std::fs::read_to_string(out.join("config.toml")) {
            if let Ok(c) = TrainConfig::from_toml(&text) {
                cfg = c;
            }
        }
    }
    if let Some(s) = ov.seed {
        cfg.seed = s;
    }
    if let Some(s) = ov.steps {
        cfg.total_steps = s;
    }
    if let Some(n) = ov.envs {
        cfg.n_envs = n;
    }
    if let Some(x) = ov.lr {
        cfg.lr = x;
    }
    if let Some(o) = &ov.obs {
        cfg.obs = o.clone();
    }
    if let Some(e) = ov.eval_every {
        cfg.eval_every = e;
    }
    if let Some(b) = ov.skip_forced {
        cfg.skip_forced = b;
    }
    if let Some(x) = ov.ent_coef {
        cfg.ent_coef = x;
    }
    if let Some(t) = &ov.pretrain {
        cfg.pretrain = if t == "none" { String::new() } else { t.clone() };
    }
    if let Some(i) = &ov.init {
        cfg.init = i.clone();
    }
    if let Some(d) = ov.dt {
        cfg.dt = d;
    }
    if let Some(d) = &ov.discount {
        cfg.discount = match d.as_str() {
            "substep" => ctool_trainer::config::Discount::Substep,
            "time" => ctool_trainer::config::Discount::Time,
            other => {
                eprintln!("error: --discount takes `substep` or `time`, not `{other}`");
                return exit::USAGE;
            }
        };
    }
    if let Err(e) = cfg.validate() {
        eprintln!("error: {e}");
        return exit::USAGE;
    }
    if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
        eprintln!("warning: cannot catch Ctrl-C: {e}");
    }
    let program = Arc::new(c.program.clone());
    let total = cfg.total_steps;
    let tty = std::io::stderr().is_terminal();
    let pb = indicatif::ProgressBar::new(total);
    if tty {
        pb.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} transitions, {per_sec}, ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
    } else {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    pb.set_message(program.tool.clone());
    let mut last_line = std::time::Instant::now();
    let result =
        run::train(program.clone(), &spec_text, &spec.display().to_string(), out, cfg, resume, &STOP, |p| match p {
            Progress::Update(s) => {
                pb.set_position(s.step.min(total));
                if !tty && last_line.elapsed().as_secs_f64() > 10.0 {
                    last_line = std::time::Instant::now();
                    eprintln!(
                        "update {} step {} wafers/episode {} return {} entropy {:.3} kl {:.4} {:.0} transitions/s",
                        s.update,
                        s.step,
                        s.wafers_mean.map_or("-".into(), |w| format!("{w:.1}")),
                        s.return_mean.map_or("-".into(), |w| format!("{w:.2}")),
                        s.entropy,
                        s.approx_kl,
                        s.steps_per_s
                    );
                }
            }
            Progress::Eval { step, upeh, best } => {
                let line =
                    format!("eval at {step} transitions: {upeh:.1} UPEH{}", if best { " (best so far)" } else { "" });
                if tty {
                    pb.println(line);
                } else {
                    eprintln!("{line}");
                }
            }
            Progress::Checkpoint(stem) => pb.set_message(format!("{} ({stem})", program.tool)),
            Progress::Warning(w) => {
                if tty {
                    pb.println(format!("note: {w}"));
                } else {
                    eprintln!("note: {w}");
                }
            }
        });
    pb.finish_and_clear();
    match result {
        Ok(t) => {
            let interrupted = STOP.load(Ordering::SeqCst);
            println!(
                "{}: {} updates, {} transitions ({} sub-steps) in {:.1} s; best evaluation {}; run in {}",
                if interrupted { "interrupted, checkpoint written" } else { "done" },
                t.updates,
                t.steps,
                t.substeps,
                t.state().wall_s,
                t.best_upeh.map_or("-".into(), |u| format!("{u:.1} UPEH")),
                out.display()
            );
            if interrupted {
                130
            } else {
                exit::OK
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            exit::INVALID
        }
    }
}

/// Runs `eval`: the trained policy beside the baselines and the ceiling.
pub fn eval(
    runs: &[PathBuf],
    dt: f64,
    horizon: f64,
    episodes: u64,
    log: Option<&Path>,
    json: bool,
    style: Style,
) -> i32 {
    let Some(first) = runs.first() else {
        eprintln!("error: no run folder given");
        return exit::USAGE;
    };
    let c = match sim::load(&first.join("spec.ctool"), style) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let program = Arc::new(c.program.clone());
    let hash = program.content_hash();
    let mut loaded = Vec::new();
    for run_dir in runs {
        if run_dir != first {
            match sim::load(&run_dir.join("spec.ctool"), style) {
                Ok(other) if other.program.content_hash() == hash => {}
                Ok(_) => {
                    eprintln!(
                        "error: `{}` was trained on another program than `{}`; evaluate them separately",
                        run_dir.display(),
                        first.display()
                    );
                    return exit::INVALID;
                }
                Err(code) => return code,
            }
        }
        match run::load_policy(run_dir, Some(&program)) {
            Ok(l) => loaded.push((run_dir.clone(), l)),
            Err(e) => {
                eprintln!("error: {e}");
                return exit::INVALID;
            }
        }
    }
    let env_of = |cfg: &TrainConfig| ctool_runtime::Env::new(program.clone(), env_config(cfg, &program, dt, horizon));
    let start = std::time::Instant::now();
    let mut rows: Vec<(String, Vec<f64>)> = Vec::new();
    for (k, (run_dir, l)) in loaded.iter().enumerate() {
        let mut env = match env_of(&l.sidecar.config) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("error: {e}");
                return exit::INVALID;
            }
        };
        let mut pol = NetPolicy::new(l.net.clone(), "ppo");
        let mut ppo = Vec::new();
        for s in 0..episodes {
            let stats = match log.filter(|_| s == 0 && k == 0) {
                Some(path) => {
                    env.set_recording(true);
                    env.reset(s);
                    let f = match std::fs::File::create(path) {
                        Ok(f) => f,
                        Err(e) => {
                            eprintln!("error: cannot write `{}`: {e}", path.display());
                            return exit::USAGE;
                        }
                    };
                    let mut lg = EventLog::new(std::io::BufWriter::new(f), &env, "ppo", s).expect("log header");
                    let mut t_before = 0.0;
                    let st = run_episode(&mut env, &mut pol, s, |e, _| {
                        let _ = lg.record(e, t_before);
                        t_before = e.time();
                    });
                    let _ = lg.finish(&st);
                    env.set_recording(false);
                    st
                }
                None => run_episode(&mut env, &mut pol, s, |_, _| {}),
            };
            ppo.push(stats.upeh);
        }
        let name = if loaded.len() == 1 {
            format!("ppo ({})", l.stem)
        } else {
            format!("ppo {} ({})", run_dir.display(), l.stem)
        };
        rows.push((name, ppo));
    }
    let wall = start.elapsed().as_secs_f64();
    // Over training seeds: one value per run (its mean over the episodes).
    let across = (loaded.len() > 1).then(|| {
        let means: Vec<f64> = rows.iter().map(|(_, v)| mean_ci95(v).0).collect();
        (format!("ppo, {} runs", loaded.len()), means)
    });
    let ecfg = env_config(&loaded[0].1.sidecar.config, &program, dt, horizon);
    let mut baselines: Vec<(String, Vec<f64>)> = Vec::new();
    for name in ["greedy", "lookahead", "paper-track"] {
        let Some(mut b) = policy::by_name(name, &program, 0) else { continue };
        if name == "paper-track" && program.robots.len() < 3 {
            continue;
        }
        let mut benv = ctool_runtime::Env::new(program.clone(), ecfg.clone()).expect("same config");
        let v: Vec<f64> = (0..episodes).map(|s| run_episode(&mut benv, b.as_mut(), s, |_, _| {}).upeh).collect();
        baselines.push((name.to_string(), v));
    }
    if json {
        let row = |(n, v): &(String, Vec<f64>)| {
            let (m, ci) = mean_ci95(v);
            serde_json::json!({"policy": n, "upeh_mean": m, "upeh_ci95": ci, "episodes": v})
        };
        let mut out: Vec<serde_json::Value> = rows.iter().chain(&baselines).map(row).collect();
        if let Some((n, v)) = &across {
            let (m, ci) = mean_ci95(v);
            out.insert(rows.len(), serde_json::json!({"policy": n, "upeh_mean": m, "upeh_ci95": ci, "runs": v}));
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"tool": program.tool, "dt": dt, "horizon": horizon,
                "ceiling": c.ceiling.wafers_per_hour, "results": out, "ppo_wall_s": wall}))
            .expect("serialisable")
        );
    } else {
        let what = if loaded.len() == 1 { first.display().to_string() } else { format!("{} runs", loaded.len()) };
        println!(
            "{what}: `{}`, dt {dt} s, horizon {horizon} s, {episodes} episode{} (seeds 0..{}), deterministic policy",
            program.tool,
            if episodes == 1 { "" } else { "s" },
            episodes.saturating_sub(1)
        );
        let width = rows.iter().chain(&baselines).map(|(n, _)| n.chars().count()).max().unwrap_or(20).max(20);
        for (n, v) in &rows {
            let (m, ci) = mean_ci95(v);
            println!("  {n:<width$} {m:6.1} ± {ci:4.1} UPEH");
        }
        if let Some((n, v)) = &across {
            let (m, ci) = mean_ci95(v);
            println!("  {n:<width$} {m:6.1} ± {ci:4.1} UPEH (95% CI over the runs' means)");
        }
        for (n, v) in &baselines {
            let (m, ci) = mean_ci95(v);
            println!("  {n:<width$} {m:6.1} ± {ci:4.1} UPEH");
        }
        println!(
            "  {:<width$} {:6.1} wafers/h (bottleneck {})",
            "ceiling",
            c.ceiling.wafers_per_hour,
            c.ceiling.bottleneck.join(", ")
        );
        println!("  policies evaluated in {wall:.2} s");
    }
    exit::OK
}
