//! `ctoolc train`: autoregressive maskable PPO from the command line,
//! resumable and Ctrl-C safe.

use super::Ctx;
use crate::args::MasksArg;
use crate::error::{exit, read_text, CliError};
use crate::spec::{Checks, Spec};
use ctool_trainer::config::TrainConfig;
use ctool_trainer::run::{self, Progress};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Train a policy with autoregressive maskable PPO.
///
/// Writes the run folder: spec, config, metrics (CSV, JSON lines),
/// checkpoints, and the best policy by periodic evaluation. Ctrl-C
/// writes a final checkpoint; --resume continues exactly.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The spec to train on.
    pub spec: PathBuf,
    /// The run folder.
    #[arg(long)]
    pub out: PathBuf,
    /// A TOML file with configuration keys (see docs/training.md).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Continue the run in --out from its last good checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Configuration overrides.
    #[command(flatten)]
    pub ov: Overrides,
    /// Threads for the configuration's shards (`shards`, default 2): the
    /// rollout's inference, the environments' steps and the minibatch
    /// gradients. The results are the same at any thread count; one
    /// thread lets two runs share a 2-core machine.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Masks: spec (the spec's patterns, or `deadlock auto` where it says
    /// so) or auto (synthesised, in place of the spec's patterns).
    #[arg(long, value_enum, default_value_t = MasksArg::Spec)]
    pub masks: MasksArg,
}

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

impl Overrides {
    /// Applies the flags that were given to `cfg`.
    pub fn apply(&self, cfg: &mut TrainConfig) -> Result<(), CliError> {
        let ov = self;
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
                other => return Err(CliError::Usage(format!("--discount takes `substep` or `time`, not `{other}`"))),
            };
        }
        Ok(())
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

/// A configuration error; a value out of range names the file and the line
/// that sets it (the key may come from a flag instead, then it says so).
fn config_error(e: &ctool_trainer::config::ConfigError, file: Option<(&std::path::Path, &str)>) -> CliError {
    use ctool_trainer::config::ConfigError;
    let ConfigError::Value { key, message } = e else { return CliError::Usage(e.to_string()) };
    let line = file.and_then(|(p, text)| {
        text.lines()
            .position(|l| l.trim_start().strip_prefix(key).is_some_and(|r| r.trim_start().starts_with('=')))
            .map(|k| (p, k + 1, text.lines().nth(k).unwrap_or("").trim().to_string()))
    });
    match line {
        Some((p, n, written)) => CliError::Usage(format!("`{}` line {n} (`{written}`): {message}", p.display())),
        None => CliError::Usage(format!("{message} (set by a flag or the default)")),
    }
}

/// Runs `train`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let spec = Spec::load_with(&a.spec, ctx.style, Checks::Full, a.masks.into())?;
    let config_text = match &a.config {
        Some(p) => Some((p, read_text(p)?)),
        None => None,
    };
    let mut cfg = match &config_text {
        None => TrainConfig::default(),
        Some((p, text)) => {
            TrainConfig::from_toml(text).map_err(|e| CliError::Usage(format!("`{}`: {e}", p.display())))?
        }
    };
    if a.resume {
        // The run's own configuration is used; only the length may grow.
        if let Ok(text) = std::fs::read_to_string(a.out.join("config.toml")) {
            if let Ok(c) = TrainConfig::from_toml(&text) {
                cfg = c;
            }
        }
    }
    a.ov.apply(&mut cfg)?;
    cfg.validate().map_err(|e| config_error(&e, config_text.as_ref().map(|(p, t)| (p.as_path(), t.as_str()))))?;
    let rollout = (cfg.n_envs * cfg.n_steps) as u64;
    if !a.resume && cfg.total_steps % rollout != 0 {
        let runs = cfg.total_steps.div_ceil(rollout) * rollout;
        eprintln!(
            "note: training runs whole rollouts of {} envs x {} decisions = {rollout} transitions: {} transitions instead of {}",
            cfg.n_envs, cfg.n_steps, runs, cfg.total_steps
        );
    }
    if let Err(e) = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst)) {
        eprintln!("warning: cannot catch Ctrl-C: {e}");
    }
    let program = spec.program.clone();
    let out = &a.out;
    let total = cfg.total_steps;
    let tty = std::io::stderr().is_terminal();
    let pb = indicatif::ProgressBar::new(total);
    if tty {
        pb.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {human_pos}/{human_len} transitions, ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
    } else {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    pb.set_message(program.tool.clone());
    let mut last_line = std::time::Instant::now();
    let result = run::train(
        run::RunSpec { program: &program, text: &spec.src, source: &spec.name },
        out,
        cfg,
        a.resume,
        a.threads,
        &STOP,
        |p| match p {
            Progress::Update(s) => {
                pb.set_position(s.step.min(total));
                pb.set_message(format!("{} {:.0} transitions/s", program.tool, s.steps_per_s));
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
        },
    );
    pb.finish_and_clear();
    let t = result.map_err(|e| CliError::Input(e.to_string()))?;
    let interrupted = STOP.load(Ordering::SeqCst);
    crate::outln!(
        "{}: {} updates, {} transitions ({} sub-steps) in {:.1} s; best evaluation {}; run in {}",
        if interrupted { "interrupted, checkpoint written" } else { "done" },
        t.updates,
        t.steps,
        t.substeps,
        t.state().wall_s,
        t.best_upeh.map_or("-".into(), |u| format!("{u:.1} UPEH")),
        out.display()
    );
    Ok(ExitCode::from(if interrupted { exit::INTERRUPTED } else { exit::OK }))
}
