//! A training run in a folder: the spec and program hash, the full
//! configuration, metrics (CSV and JSON lines), periodic checkpoints, the
//! best policy by periodic deterministic evaluation, and resumption.

use crate::checkpoint;
use crate::config::TrainConfig;
use crate::error::TrainError;
use crate::policy::{evaluate_net, LoadedPolicy};
use crate::ppo::{Trainer, UpdateStats};
use ctool_program::Program;
use ctool_runtime::{Protocol, RngMode};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// `run.json`: what the run is of.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunInfo {
    /// Tool name.
    pub tool: String,
    /// Program hash.
    pub program_hash: String,
    /// The spec as given on the command line.
    pub spec_source: String,
    /// ctool version that made the run.
    pub ctool_version: String,
}

/// What happens during a run, for progress displays.
pub enum Progress<'a> {
    /// An update finished.
    Update(&'a UpdateStats),
    /// A periodic evaluation finished.
    Eval {
        /// Transitions at the time.
        step: u64,
        /// Mean UPEH.
        upeh: f64,
        /// It is the best so far.
        best: bool,
    },
    /// A checkpoint was written.
    Checkpoint(&'a str),
    /// Something to tell the user.
    Warning(&'a str),
}

const METRICS_HEADER: &str =
    "step,episodes,return_mean,wafers_mean,policy_loss,value_loss,entropy,approx_kl,clip_frac,steps_per_s,wall_s,update";

fn io(e: std::io::Error, p: &Path) -> TrainError {
    TrainError::io(p, e)
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// Replaces a file's contents atomically (a temporary file, then a rename),
/// so that a run killed while it rewrites the file keeps the old contents.
fn replace(path: &Path, text: &str) -> Result<(), TrainError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, text).map_err(|e| io(e, &tmp))?;
    std::fs::rename(&tmp, path).map_err(|e| io(e, path))
}

/// Keeps the header of a CSV and those of its complete rows that `keep`
/// accepts (given the row's columns); a complete row has the header's number
/// of columns and ends with a newline (a row that a killed run was writing
/// may not). Rewrites the file atomically.
fn truncate_csv(path: &Path, keep: impl Fn(&[&str]) -> bool) -> Result<(), TrainError> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(()) };
    let mut lines = text.split_inclusive('\n');
    let Some(header) = lines.next() else { return Ok(()) };
    let n = header.trim_end().split(',').count();
    let mut out = header.to_string();
    for line in lines {
        let Some(row) = line.strip_suffix('\n') else { continue };
        let cols: Vec<&str> = row.split(',').collect();
        if cols.len() == n && keep(&cols) {
            out.push_str(line);
        }
    }
    replace(path, &out)
}

/// Keeps the complete lines of `metrics.jsonl` (ended by a newline) of
/// updates up to `updates`; rewrites the file atomically.
fn truncate_jsonl(path: &Path, updates: u64) -> Result<(), TrainError> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(()) };
    let kept: String = text
        .split_inclusive('\n')
        .filter(|l| {
            l.strip_suffix('\n')
                .is_some_and(|l| serde_json::from_str::<UpdateStats>(l).is_ok_and(|s| s.update <= updates))
        })
        .collect();
    replace(path, &kept)
}

/// Paths of a run folder.
pub struct RunDir {
    /// The folder.
    pub dir: PathBuf,
}

impl RunDir {
    /// `dir/checkpoints`.
    pub fn checkpoints(&self) -> PathBuf {
        self.dir.join("checkpoints")
    }
    /// The spec copy.
    pub fn spec(&self) -> PathBuf {
        self.dir.join("spec.ctool")
    }
}

/// The training-time evaluation: mean UPEH and wafers of the deterministic
/// policy over `eval_episodes` episodes from `eval_seed`.
fn periodic_eval(t: &Trainer, cfg: &TrainConfig) -> Result<(f64, f64), TrainError> {
    let protocol = Protocol {
        dt: cfg.eval_dt,
        horizon: cfg.eval_horizon,
        episodes: cfg.eval_episodes.max(1) as u64,
        first_seed: cfg.eval_seed,
        rng: RngMode::Seeded,
    };
    let e = evaluate_net(&t.net, &t.program, cfg, &protocol)?;
    Ok((e.upeh_mean, e.wafers_mean()))
}

/// What a run trains on: the compiled program and the spec it came from.
#[derive(Clone, Copy)]
pub struct RunSpec<'a> {
    /// The program.
    pub program: &'a Arc<Program>,
    /// The `.ctool` text (copied into the run folder).
    pub text: &'a str,
    /// Where it came from, as given on the command line.
    pub source: &'a str,
}

/// The lock file of a run folder. The process that trains in the folder
/// holds an exclusive advisory lock on it (`flock`) from before it reads or
/// tidies anything until it returns; the system releases it when the
/// process ends, however it ends (a SIGKILLed run leaves no stale lock).
pub const LOCK: &str = ".lock";

/// Takes the lock of run folder `out` (creating the folder), or says who
/// holds it. The lock lasts as long as the returned file is open.
pub fn lock(out: &Path) -> Result<std::fs::File, TrainError> {
    std::fs::create_dir_all(out).map_err(|e| io(e, out))?;
    let path = out.join(LOCK);
    let f =
        std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(&path).map_err(|e| io(e, &path))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(TrainError::Busy { folder: out.to_path_buf(), lock: path }),
        Err(std::fs::TryLockError::Error(e)) => Err(io(e, &path)),
    }
}

/// Trains (or resumes) a run in `out` on `threads` threads (the bits do
/// not depend on them: [`crate::shard`]). `stop` ends it cleanly: a final
/// checkpoint is written and the metrics flushed.
pub fn train(
    spec: RunSpec<'_>,
    out: &Path,
    cfg: TrainConfig,
    resume: bool,
    threads: usize,
    stop: &AtomicBool,
    mut on: impl FnMut(Progress<'_>),
) -> Result<Trainer, TrainError> {
    let (program, spec_text, spec_source) = (spec.program.clone(), spec.text, spec.source);
    if resume && !out.is_dir() {
        return Err(TrainError::Config(format!("`{}` does not exist: there is no run to resume", out.display())));
    }
    // Held until this function returns: a second process on the folder is
    // refused before it tidies or appends anything.
    let _lock = lock(out)?;
    let run = RunDir { dir: out.to_path_buf() };
    let ck = run.checkpoints();
    for p in checkpoint::tidy(out) {
        on(Progress::Warning(&format!("removed `{}`, left by an interrupted write", p.display())));
    }
    // A run killed before its first checkpoint starts over.
    let resume = resume && {
        let any = !checkpoint::list(&ck).is_empty();
        if !any && out.join("run.json").exists() {
            on(Progress::Warning(&format!(
                "`{}` holds no checkpoint yet: starting the run from the beginning",
                out.display()
            )));
        }
        any || !out.join("run.json").exists()
    };
    let mut trainer = if resume {
        let (mut t, stem, warnings) = checkpoint::resume(&ck, program.clone())?;
        t.set_threads(threads)?;
        // The run keeps its configuration; only its length may be extended.
        if cfg.total_steps != t.cfg.total_steps {
            t.cfg.total_steps = cfg.total_steps;
            replace(&out.join("config.toml"), &toml::to_string(&t.cfg).expect("serialisable"))?;
        }
        for w in &warnings {
            on(Progress::Warning(w));
        }
        on(Progress::Warning(&format!("resuming from {stem} ({} transitions)", t.steps)));
        let updates = t.updates;
        let steps = t.steps;
        truncate_csv(&out.join("metrics.csv"), |c| {
            c.last().and_then(|u| u.parse::<u64>().ok()).is_some_and(|u| u <= updates)
        })?;
        crate::hook::point("resume", None);
        truncate_jsonl(&out.join("metrics.jsonl"), updates)?;
        truncate_csv(&out.join("eval.csv"), |c| {
            c.first().and_then(|s| s.parse::<u64>().ok()).is_some_and(|s| s <= steps)
        })?;
        t
    } else {
        if ck.exists() && !checkpoint::list(&ck).is_empty() {
            return Err(TrainError::Config(format!(
                "`{}` already holds a run; continue it with --resume or choose another --out",
                out.display()
            )));
        }
        std::fs::create_dir_all(out).map_err(|e| io(e, out))?;
        std::fs::write(run.spec(), spec_text).map_err(|e| io(e, &run.spec()))?;
        let info = RunInfo {
            tool: program.tool.clone(),
            program_hash: program.hash.clone(),
            spec_source: spec_source.to_string(),
            ctool_version: env!("CARGO_PKG_VERSION").to_string(),
        };
        std::fs::write(out.join("run.json"), serde_json::to_string_pretty(&info).expect("serialisable"))
            .map_err(|e| io(e, out))?;
        std::fs::write(out.join("config.toml"), toml::to_string(&cfg).expect("serialisable"))
            .map_err(|e| io(e, out))?;
        std::fs::write(out.join("metrics.csv"), format!("{METRICS_HEADER}\n")).map_err(|e| io(e, out))?;
        std::fs::write(out.join("metrics.jsonl"), "").map_err(|e| io(e, out))?;
        std::fs::write(out.join("eval.csv"), "step,upeh,wafers,wall_s\n").map_err(|e| io(e, out))?;
        let mut t = Trainer::new(program.clone(), cfg.clone())?;
        t.set_threads(threads)?;
        if !cfg.init.is_empty() {
            let from = Path::new(&cfg.init);
            let l = LoadedPolicy::load(from, &program)?;
            if l.sidecar.config.obs != cfg.obs
                || l.sidecar.config.hidden != cfg.hidden
                || l.sidecar.config.shared != cfg.shared
            {
                return Err(TrainError::Config(format!(
                    "`init`: `{}` was trained with obs `{}`, hidden {:?}, shared {}; this run has obs `{}`, hidden {:?}, shared {}",
                    from.display(),
                    l.sidecar.config.obs,
                    l.sidecar.config.hidden,
                    l.sidecar.config.shared,
                    cfg.obs,
                    cfg.hidden,
                    cfg.shared
                )));
            }
            for ((_, dst), (_, src)) in t.net.named_vars().iter().zip(l.net.named_vars()) {
                dst.set(src.as_tensor())?;
            }
            on(Progress::Warning(&format!("starting from the policy of `{}` ({})", from.display(), l.stem)));
        }
        if !cfg.pretrain.is_empty() {
            let acc = t.pretrain_rounds(
                &cfg.pretrain,
                cfg.pretrain_decisions,
                cfg.pretrain_epochs,
                cfg.pretrain_lr,
                cfg.pretrain_rounds,
            )?;
            let rounds = match cfg.pretrain_rounds {
                0 | 1 => String::new(),
                r => format!(" per round, {r} rounds (DAgger)"),
            };
            on(Progress::Warning(&format!(
                "behaviour cloning of `{}`: {} decisions{rounds}, {} epochs, imitation accuracy {:.1} %",
                cfg.pretrain,
                cfg.pretrain_decisions,
                cfg.pretrain_epochs,
                100.0 * acc
            )));
            if cfg.eval_every > 0 {
                let (upeh, wafers) = periodic_eval(&t, &cfg)?;
                std::fs::write(out.join("eval.csv"), format!("step,upeh,wafers,wall_s\n0,{upeh},{wafers},0\n"))
                    .map_err(|e| io(e, out))?;
                t.best_upeh = Some(upeh);
                checkpoint::save_best(out, &t.net, &t.program, &cfg, Some(upeh))?;
                on(Progress::Eval { step: 0, upeh, best: true });
            }
        }
        t
    };
    let open = |name: &str| {
        std::fs::OpenOptions::new().append(true).create(true).open(out.join(name)).map_err(|e| io(e, &out.join(name)))
    };
    let mut csv = open("metrics.csv")?;
    let mut jsonl = open("metrics.jsonl")?;
    let mut evalcsv = open("eval.csv")?;
    let cfg = trainer.cfg.clone();
    let mut last_saved = trainer.updates;
    while trainer.steps < cfg.total_steps {
        crate::hook::point("update", Some(stop));
        let Some(stats) = trainer.update(stop)? else { break };
        // Each row in one write: a killed run leaves at most one partial
        // row, which a resume drops.
        let row = format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            stats.step,
            stats.episodes,
            opt(stats.return_mean),
            opt(stats.wafers_mean),
            stats.policy_loss,
            stats.value_loss,
            stats.entropy,
            stats.approx_kl,
            stats.clip_frac,
            stats.steps_per_s,
            stats.wall_s,
            stats.update
        );
        csv.write_all(row.as_bytes()).map_err(|e| io(e, out))?;
        crate::hook::point("metrics", None);
        let line = format!("{}\n", serde_json::to_string(&stats).expect("serialisable"));
        jsonl.write_all(line.as_bytes()).map_err(|e| io(e, out))?;
        on(Progress::Update(&stats));
        let last = trainer.steps >= cfg.total_steps;
        if cfg.eval_every > 0 && (trainer.updates % cfg.eval_every as u64 == 0 || last) {
            let (upeh, wafers) = periodic_eval(&trainer, &cfg)?;
            crate::hook::point("eval", None);
            let row = format!("{},{},{},{}\n", trainer.steps, upeh, wafers, trainer.wall_s());
            evalcsv.write_all(row.as_bytes()).map_err(|e| io(e, out))?;
            crate::hook::point("eval-row", None);
            let best = trainer.best_upeh.is_none_or(|b| upeh > b);
            if best {
                trainer.best_upeh = Some(upeh);
                checkpoint::save_best(out, &trainer.net, &trainer.program, &cfg, Some(upeh))?;
            }
            on(Progress::Eval { step: trainer.steps, upeh, best });
        }
        if cfg.checkpoint_every > 0 && trainer.updates % cfg.checkpoint_every as u64 == 0 {
            let stem = checkpoint::save_trainer(&ck, &trainer, trainer.state())?;
            last_saved = trainer.updates;
            on(Progress::Checkpoint(&stem));
        }
    }
    if trainer.updates != last_saved || checkpoint::list(&ck).is_empty() {
        let stem = checkpoint::save_trainer(&ck, &trainer, trainer.state())?;
        on(Progress::Checkpoint(&stem));
    }
    if !out.join("best.json").exists() {
        checkpoint::save_best(out, &trainer.net, &trainer.program, &cfg, None)?;
    }
    Ok(trainer)
}

#[cfg(test)]
mod tests {
    use super::{truncate_csv, truncate_jsonl};

    /// A run killed while it appended a row leaves a partial last line; a
    /// resume keeps only the complete rows it accepts, whatever their prefix
    /// would parse as.
    #[test]
    fn truncation_drops_partial_rows() {
        let d = std::env::temp_dir().join(format!("ctool-truncate-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let csv = d.join("eval.csv");
        std::fs::write(&csv, "step,upeh,wafers,wall_s\n64,1,1,0.5\n128,2,2,1.0\n192,3\n1").unwrap();
        truncate_csv(&csv, |c| c[0].parse::<u64>().is_ok_and(|s| s <= 192)).unwrap();
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), "step,upeh,wafers,wall_s\n64,1,1,0.5\n128,2,2,1.0\n");
        truncate_csv(&csv, |c| c[0].parse::<u64>().is_ok_and(|s| s <= 64)).unwrap();
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), "step,upeh,wafers,wall_s\n64,1,1,0.5\n");
        let jsonl = d.join("metrics.jsonl");
        let row = |u: u64| serde_json::to_string(&crate::ppo::UpdateStats { update: u, ..Default::default() }).unwrap();
        let partial = &row(3)[..20];
        std::fs::write(&jsonl, format!("{}\n{}\n{}\n{partial}", row(1), row(2), row(3))).unwrap();
        truncate_jsonl(&jsonl, 2).unwrap();
        assert_eq!(std::fs::read_to_string(&jsonl).unwrap(), format!("{}\n{}\n", row(1), row(2)));
        // No temporary file is left.
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 2, "{left:?}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
