//! Run folders and checkpoints: weights and optimiser moments as
//! safetensors, with a JSON sidecar naming the program, the action table,
//! the observation layout, the configuration and the trainer's state. A
//! truncated or corrupted file is detected by the sidecar's SHA-256.

use crate::config::TrainConfig;
use crate::error::TrainError;
use crate::net::ActorCritic;
use crate::ppo::{Trainer, TrainerState};
use candle_core::{Device, Tensor};
use ctool_program::Program;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Format name of sidecars.
pub const FORMAT: &str = "ctool-checkpoint/1";

/// The sidecar of a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Sidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// Tool name.
    pub tool: String,
    /// The program's content hash.
    pub program_hash: String,
    /// SHA-256 of the action table (`ROBOT:command:arm:target` lines).
    pub action_table_hash: String,
    /// Observation layout name.
    pub obs: String,
    /// Observation length.
    pub obs_len: u32,
    /// Number of actions.
    pub n_actions: u32,
    /// The run's configuration.
    pub config: TrainConfig,
    /// SHA-256 of the safetensors file.
    pub weights_sha256: String,
    /// Trainer state (absent for policy-only files such as `best`).
    pub state: Option<TrainerState>,
    /// Evaluation UPEH of these weights, when known.
    pub eval_upeh: Option<f64>,
}

/// SHA-256 of the action table.
pub fn action_table_hash(p: &Program) -> String {
    let mut h = Sha256::new();
    for a in &p.actions {
        let r = &p.robot(a.robot).name;
        let t = a.target.map_or("", |m| p.module(m).name.as_str());
        h.update(format!("{r}:{}:{}:{t}\n", a.command.reference_name(), a.arm).as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn sha256_file(path: &Path) -> Result<String, TrainError> {
    let bytes = std::fs::read(path).map_err(|e| TrainError::io(path, e))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

fn io(e: std::io::Error, what: &Path) -> TrainError {
    TrainError::io(what, e)
}

/// What a checkpoint or policy file holds.
pub struct Contents<'a> {
    /// The network.
    pub net: &'a ActorCritic,
    /// The optimiser (its moments), for resumable checkpoints.
    pub opt: Option<&'a crate::adam::Adam>,
    /// The program it is trained on.
    pub program: &'a Program,
    /// The run's configuration.
    pub cfg: &'a TrainConfig,
    /// The trainer's state, for resumable checkpoints.
    pub state: Option<TrainerState>,
    /// Evaluation UPEH of these weights, when known.
    pub eval_upeh: Option<f64>,
}

/// Writes `dir/best` (a policy-only file) for `net`.
pub fn save_best(
    dir: &Path,
    net: &ActorCritic,
    program: &Program,
    cfg: &TrainConfig,
    eval_upeh: Option<f64>,
) -> Result<PathBuf, TrainError> {
    save(dir, "best", Contents { net, opt: None, program, cfg, state: None, eval_upeh })
}

/// Writes `stem.safetensors` and `stem.json` atomically (temporary file, then rename).
pub fn save(dir: &Path, stem: &str, c: Contents<'_>) -> Result<PathBuf, TrainError> {
    let Contents { net, opt, program, cfg, state, eval_upeh } = c;
    std::fs::create_dir_all(dir).map_err(|e| io(e, dir))?;
    let mut tensors: BTreeMap<String, Tensor> = BTreeMap::new();
    for (name, var) in net.named_vars() {
        tensors.insert(name, var.as_tensor().clone());
    }
    if let Some(opt) = opt {
        for (i, (name, _)) in opt.vars.iter().enumerate() {
            let (m, v) = opt.moments(i)?;
            tensors.insert(format!("adam.m.{name}"), m);
            tensors.insert(format!("adam.v.{name}"), v);
        }
    }
    let weights = dir.join(format!("{stem}.safetensors"));
    let tmp = dir.join(format!(".{stem}.safetensors.tmp"));
    let map: std::collections::HashMap<String, Tensor> = tensors.into_iter().collect();
    candle_core::safetensors::save(&map, &tmp)?;
    let kind = if stem.starts_with("ckpt-") { "ckpt" } else { "best" };
    crate::hook::point(&format!("{kind}-weights"), None);
    std::fs::rename(&tmp, &weights).map_err(|e| io(e, &weights))?;
    let sidecar = Sidecar {
        format: FORMAT.into(),
        tool: program.tool.clone(),
        program_hash: program.hash.clone(),
        action_table_hash: action_table_hash(program),
        obs: cfg.obs.clone(),
        obs_len: program.observation.len,
        n_actions: program.actions.len() as u32,
        config: cfg.clone(),
        weights_sha256: sha256_file(&weights)?,
        state,
        eval_upeh,
    };
    let json = dir.join(format!("{stem}.json"));
    let tmp = dir.join(format!(".{stem}.json.tmp"));
    std::fs::write(&tmp, serde_json::to_string_pretty(&sidecar).expect("serialisable")).map_err(|e| io(e, &tmp))?;
    crate::hook::point(&format!("{kind}-sidecar"), None);
    std::fs::rename(&tmp, &json).map_err(|e| io(e, &json))?;
    Ok(weights)
}

/// Reads and verifies a sidecar and its weights file; checks that it was
/// made for `program` when given.
pub fn load_sidecar(dir: &Path, stem: &str, program: Option<&Program>) -> Result<Sidecar, TrainError> {
    let json = dir.join(format!("{stem}.json"));
    let text = std::fs::read_to_string(&json).map_err(|e| io(e, &json))?;
    let s: Sidecar = serde_json::from_str(&text)
        .map_err(|e| TrainError::Checkpoint(format!("`{}` is corrupted: {e}", json.display())))?;
    if s.format != FORMAT {
        return Err(TrainError::Checkpoint(format!("`{}` is not a {FORMAT} sidecar", json.display())));
    }
    let weights = dir.join(format!("{stem}.safetensors"));
    let h = sha256_file(&weights)?;
    if h != s.weights_sha256 {
        return Err(TrainError::Checkpoint(format!(
            "`{}` is truncated or corrupted (its SHA-256 does not match the sidecar)",
            weights.display()
        )));
    }
    if let Some(p) = program {
        if s.program_hash != p.hash {
            let why = if s.action_table_hash != action_table_hash(p) {
                "a different action table"
            } else {
                "the same action table but other physics or settings"
            };
            return Err(TrainError::WrongProgram(Box::new(crate::error::WrongProgram {
                path: json,
                trained: s.program_hash.chars().take(12).collect(),
                tool: s.tool.clone(),
                given: p.hash.chars().take(12).collect(),
                given_tool: p.tool.clone(),
                why,
            })));
        }
    }
    Ok(s)
}

/// Loads the weights (and optimiser moments when `opt` is given) of a
/// verified checkpoint into a network built from its sidecar's configuration.
pub fn load_net(
    dir: &Path,
    stem: &str,
    sidecar: &Sidecar,
) -> Result<(ActorCritic, BTreeMap<String, Tensor>), TrainError> {
    let weights = dir.join(format!("{stem}.safetensors"));
    let dev = Device::Cpu;
    let tensors = candle_core::safetensors::load(&weights, &dev)
        .map_err(|e| TrainError::Checkpoint(format!("`{}` cannot be read: {e}", weights.display())))?;
    let mut rng = crate::rng::Rng::new(0, 0);
    let net = ActorCritic::new(
        sidecar.obs_len as usize,
        sidecar.n_actions as usize,
        &sidecar.config.hidden,
        sidecar.config.shared,
        &mut rng,
        &dev,
    )?;
    for (name, var) in net.named_vars() {
        let t = tensors
            .get(&name)
            .ok_or_else(|| TrainError::Checkpoint(format!("`{}` has no tensor `{name}`", weights.display())))?;
        if t.dims() != var.as_tensor().dims() {
            return Err(TrainError::Checkpoint(format!(
                "`{}`: tensor `{name}` has the wrong shape",
                weights.display()
            )));
        }
        // NaN or infinite weights (a diverged run, a corrupted file whose
        // hash was recomputed) would evaluate to nonsense without a word.
        let values = t.flatten_all()?.to_dtype(candle_core::DType::F32)?.to_vec1::<f32>()?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(TrainError::Checkpoint(format!(
                "`{}`: tensor `{name}` holds a non-finite value ({} at index {k}); the run diverged or the file is corrupted",
                weights.display(),
                values[k]
            )));
        }
        var.set(t)?;
    }
    Ok((net, tensors.into_iter().collect()))
}

/// Periodic checkpoints of a run, newest first.
pub fn list(dir: &Path) -> Vec<String> {
    let mut stems: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".json").map(str::to_string))
        .filter(|n| n.starts_with("ckpt-"))
        .collect();
    stems.sort();
    stems.reverse();
    stems
}

/// Saves the trainer as periodic checkpoint `ckpt-UPDATES`, keeping the
/// newest `keep`.
pub fn save_trainer(dir: &Path, t: &Trainer, state: TrainerState) -> Result<String, TrainError> {
    let stem = format!("ckpt-{:07}", state.updates);
    let c = Contents {
        net: &t.net,
        opt: Some(&t.opt),
        program: &t.program,
        cfg: &t.cfg,
        state: Some(state),
        eval_upeh: None,
    };
    save(dir, &stem, c)?;
    for old in list(dir).into_iter().skip(t.cfg.keep_checkpoints.max(1)) {
        let _ = std::fs::remove_file(dir.join(format!("{old}.json")));
        crate::hook::point("prune", None);
        let _ = std::fs::remove_file(dir.join(format!("{old}.safetensors")));
    }
    Ok(stem)
}

/// Removes what a killed run can leave behind in a run folder `out`:
/// temporary files of an unfinished write (`.NAME.tmp`, in `out` and its
/// `checkpoints`) and the weights of a checkpoint whose sidecar was already
/// removed when old checkpoints were pruned. Returns the files removed.
pub fn tidy(out: &Path) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    for dir in [out.to_path_buf(), out.join("checkpoints")] {
        for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let Ok(name) = e.file_name().into_string() else { continue };
            let temporary = name.starts_with('.') && name.ends_with(".tmp");
            let orphan = name.starts_with("ckpt-")
                && name.strip_suffix(".safetensors").is_some_and(|stem| !dir.join(format!("{stem}.json")).exists());
            if (temporary || orphan) && std::fs::remove_file(e.path()).is_ok() {
                removed.push(e.path());
            }
        }
    }
    removed
}

/// Restores a trainer from the newest good checkpoint of `dir`; returns the
/// trainer, the checkpoint used, and a warning per bad checkpoint skipped.
pub fn resume(dir: &Path, program: std::sync::Arc<Program>) -> Result<(Trainer, String, Vec<String>), TrainError> {
    let mut warnings = Vec::new();
    for stem in list(dir) {
        let side = match load_sidecar(dir, &stem, Some(&program)) {
            Ok(s) => s,
            Err(e @ (TrainError::Checkpoint(_) | TrainError::Io { .. })) => {
                warnings.push(format!("skipping checkpoint {stem}: {e}"));
                continue;
            }
            Err(e) => return Err(e),
        };
        let Some(state) = side.state.clone() else {
            warnings.push(format!("skipping {stem}: it holds no trainer state"));
            continue;
        };
        let (net, tensors) = match load_net(dir, &stem, &side) {
            Ok(x) => x,
            Err(e) => {
                warnings.push(format!("skipping checkpoint {stem}: {e}"));
                continue;
            }
        };
        let mut t = Trainer::new(program.clone(), side.config.clone())?;
        for ((_, dst), (_, src)) in t.net.named_vars().iter().zip(net.named_vars().iter()) {
            dst.set(src.as_tensor())?;
        }
        for (i, (name, _)) in t.opt.vars.clone().iter().enumerate() {
            match (tensors.get(&format!("adam.m.{name}")), tensors.get(&format!("adam.v.{name}"))) {
                (Some(m), Some(v)) => t.opt.set_moments(i, m, v)?,
                _ => return Err(TrainError::Checkpoint(format!("{stem} has no optimiser state for `{name}`"))),
            }
        }
        t.restore(&state)?;
        return Ok((t, stem, warnings));
    }
    Err(TrainError::Checkpoint(format!(
        "no usable checkpoint in `{}`{}",
        dir.display(),
        if warnings.is_empty() { String::new() } else { format!(" ({})", warnings.join("; ")) }
    )))
}
