//! Replay of reference traces (`ctool-reference-trace/1`, see
//! tests/data/reference/traces/README.md): feed the recorded actions into the
//! simulator and compare every recorded value.

use crate::env::{Env, EnvConfig};
use crate::obs::ObsKind;
use crate::rng::RngMode;
use ctool_program::{ActionId, Program, RobotId};
use serde_json::Value;
use std::sync::Arc;

/// A parsed trace.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Time step, s.
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// `ref` (the reference's variation) or `none`.
    pub variation: String,
    /// Action strings `ROBOT:command:arm:target` in action order.
    pub actions: Vec<String>,
    /// Robot names in decision order.
    pub robots: Vec<String>,
    /// Observation after reset.
    pub obs_reset: Vec<f64>,
    /// One record per sub-step.
    pub records: Vec<Record>,
    /// Footer totals.
    pub footer: Footer,
}

/// One recorded sub-step.
#[derive(Clone, Debug)]
pub struct Record {
    /// Sub-step index.
    pub i: u64,
    /// Time before the step.
    pub t: f64,
    /// Robot whose turn it is.
    pub robot: RobotId,
    /// Mask before the step.
    pub mask: Vec<bool>,
    /// Action taken.
    pub a: ActionId,
    /// Reward of the step.
    pub r: f64,
    /// Done count after the step.
    pub done: u32,
    /// Cumulative moving distance after the step.
    pub dist: u64,
    /// Terminated flag after the step.
    pub term: bool,
    /// Observation after the step, where recorded.
    pub obs: Option<Vec<f64>>,
}

/// The footer line.
#[derive(Clone, Debug)]
pub struct Footer {
    /// Final done count.
    pub done: u32,
    /// Number of records.
    pub steps: u64,
    /// Final time.
    pub t_end: f64,
    /// Final moving distance.
    pub moving_dist: u64,
    /// Sum of rewards as accumulated by the reference.
    pub reward_sum: f64,
}

/// Why a trace file cannot be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct TraceError {
    /// 1-based line of the file (0: the file as a whole).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn f(v: &Value, k: &str) -> Result<f64, String> {
    v.get(k).and_then(Value::as_f64).ok_or_else(|| format!("missing number `{k}`"))
}

fn decode_mask(hex: &str, n: usize) -> Result<Vec<bool>, String> {
    let bytes: Vec<u8> = (0..hex.len() / 2)
        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    Ok((0..n).map(|k| bytes.get(k / 8).is_some_and(|b| b >> (k % 8) & 1 == 1)).collect())
}

/// Encodes a mask as the trace format's hex string.
pub fn encode_mask(mask: &[bool]) -> String {
    let mut out = String::new();
    for chunk in mask.chunks(8) {
        let b = chunk.iter().enumerate().fold(0u8, |b, (i, &m)| b | ((m as u8) << i));
        out.push_str(&format!("{b:02x}"));
    }
    out
}

impl Trace {
    /// Parses a trace file's text.
    pub fn parse(text: &str) -> Result<Trace, TraceError> {
        let at = |line: usize| move |message: String| TraceError { line, message };
        let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l)).filter(|(_, l)| !l.trim().is_empty());
        let (hl, first) = lines.next().ok_or(TraceError { line: 0, message: "empty trace".into() })?;
        let header: Value = serde_json::from_str(first).map_err(|e| at(hl)(e.to_string()))?;
        if header.get("format").and_then(Value::as_str) != Some("ctool-reference-trace/1") {
            return Err(at(hl)("not a ctool-reference-trace/1 file".into()));
        }
        let strings = |k: &str| -> Result<Vec<String>, TraceError> {
            Ok(header
                .get(k)
                .and_then(Value::as_array)
                .ok_or_else(|| at(hl)(format!("missing `{k}`")))?
                .iter()
                .map(|v| v.as_str().unwrap_or_default().to_string())
                .collect())
        };
        let actions = strings("actions")?;
        let n = actions.len();
        let obs_reset = header
            .get("obs_reset")
            .and_then(Value::as_array)
            .ok_or_else(|| at(hl)("missing `obs_reset`".into()))?
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect();
        let mut records = Vec::new();
        let mut footer = None;
        for (ln, line) in lines {
            let v: Value = serde_json::from_str(line).map_err(|e| at(ln)(e.to_string()))?;
            let e = at(ln);
            if v.get("footer").is_some() {
                footer = Some(Footer {
                    done: f(&v, "done").map_err(e)? as u32,
                    steps: f(&v, "steps").map_err(e)? as u64,
                    t_end: f(&v, "t_end").map_err(e)?,
                    moving_dist: f(&v, "moving_dist").map_err(e)? as u64,
                    reward_sum: f(&v, "reward_sum").map_err(e)?,
                });
                continue;
            }
            let mask = v.get("mask").and_then(Value::as_str).ok_or_else(|| e("missing `mask`".into()))?;
            records.push(Record {
                i: f(&v, "i").map_err(e)? as u64,
                t: f(&v, "t").map_err(e)?,
                robot: RobotId(f(&v, "robot").map_err(e)? as u32),
                mask: decode_mask(mask, n).map_err(e)?,
                a: ActionId(f(&v, "a").map_err(e)? as u32),
                r: f(&v, "r").map_err(e)?,
                done: f(&v, "done").map_err(e)? as u32,
                dist: f(&v, "dist").map_err(e)? as u64,
                term: v.get("term").and_then(Value::as_bool).ok_or_else(|| e("missing `term`".into()))?,
                obs: v
                    .get("obs")
                    .and_then(Value::as_array)
                    .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect()),
            });
        }
        let last = text.lines().count();
        let eh = at(hl);
        Ok(Trace {
            dt: f(&header, "dt").map_err(eh)?,
            horizon: f(&header, "horizon_s").map_err(eh)?,
            variation: header.get("variation").and_then(Value::as_str).unwrap_or("ref").to_string(),
            actions,
            robots: strings("robots")?,
            obs_reset,
            records,
            footer: footer.ok_or(TraceError { line: last, message: "missing footer (truncated trace?)".into() })?,
        })
    }

    /// The environment configuration that reproduces the recording: the
    /// trace's time step and horizon, CPython's generator, the reference's
    /// quirks (first-step progress spike included).
    pub fn env_config(&self, p: &Program) -> EnvConfig {
        EnvConfig {
            dt: self.dt,
            horizon: self.horizon,
            rng: RngMode::Reference,
            stream: 0,
            reward: p.reward,
            variation: if self.variation == "none" { 0.0 } else { p.variation },
            reference_quirks: true,
            reservations: true,
            obs: ObsKind::Reference,
        }
    }
}

/// The first difference found by [`replay`].
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// Sub-step index (`None`: at reset or in the header/footer).
    pub step: Option<u64>,
    /// What differs.
    pub what: String,
    /// The trace's value.
    pub expected: String,
    /// Ours.
    pub actual: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.step {
            Some(i) => write!(f, "sub-step {i}: {} differs: trace {}, ctool {}", self.what, self.expected, self.actual),
            None => write!(f, "{} differs: trace {}, ctool {}", self.what, self.expected, self.actual),
        }
    }
}

/// How closely rewards must agree (everything else must be identical).
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Absolute tolerance on each reward and on the reward sum.
    pub reward: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { reward: 0.0 }
    }
}

/// A value as a mismatch shows it: `IDX:no_op:0:`, `12.5`, `none`.
fn show<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or("none (missing)".to_string(), |v| {
        let s = v.to_string();
        if s.is_empty() {
            "\"\"".to_string()
        } else {
            s
        }
    })
}

fn mm(step: Option<u64>, what: impl Into<String>, e: impl std::fmt::Display, a: impl std::fmt::Display) -> Mismatch {
    Mismatch { step, what: what.into(), expected: show(Some(e)), actual: show(Some(a)) }
}

/// Replays `trace` on `program`; `Ok(sub-steps)` when every value matches.
pub fn replay(program: Arc<Program>, trace: &Trace, tol: Tolerance) -> Result<u64, Mismatch> {
    let ours: Vec<String> = program
        .actions
        .iter()
        .map(|a| {
            let r = &program.robots[a.robot.index()].name;
            let t = a.target.map_or("", |m| program.modules[m.index()].name.as_str());
            format!("{r}:{}:{}:{t}", a.command.reference_name(), a.arm)
        })
        .collect();
    if ours != trace.actions {
        let i =
            ours.iter().zip(&trace.actions).position(|(a, b)| a != b).unwrap_or(ours.len().min(trace.actions.len()));
        return Err(Mismatch {
            step: None,
            what: format!(
                "action table (first difference at action {i}; the trace has {} actions, the spec {}): the spec \
                 is not the one the trace was recorded on",
                trace.actions.len(),
                ours.len()
            ),
            expected: show(trace.actions.get(i)),
            actual: show(ours.get(i)),
        });
    }
    let cfg = trace.env_config(&program);
    let mut env = Env::new(program, cfg).map_err(|e| mm(None, "environment", "", e.to_string()))?;
    env.reset(0);
    if let Some(k) = first_diff(env.obs(), &trace.obs_reset) {
        return Err(obs_mismatch(&env, None, k, &trace.obs_reset));
    }
    let mut sum = 0.0;
    for rec in &trace.records {
        let i = Some(rec.i);
        if env.time() != rec.t {
            return Err(mm(i, "time before the step", rec.t, env.time()));
        }
        if env.current_robot() != rec.robot {
            return Err(mm(i, "current robot", rec.robot, env.current_robot()));
        }
        if env.mask() != rec.mask.as_slice() {
            let k = env.mask().iter().zip(&rec.mask).position(|(a, b)| a != b).unwrap_or(0);
            return Err(mm(
                i,
                format!("mask (action {k}: {})", trace.actions[k]),
                encode_mask(&rec.mask),
                encode_mask(env.mask()),
            ));
        }
        let res = env.step(rec.a);
        sum += res.reward;
        if (res.reward - rec.r).abs() > tol.reward || res.reward.is_nan() {
            return Err(mm(i, "reward", rec.r, res.reward));
        }
        if env.done_count() != rec.done {
            return Err(mm(i, "done count", rec.done, env.done_count()));
        }
        if env.state().moving_dist != rec.dist {
            return Err(mm(i, "moving distance", rec.dist, env.state().moving_dist));
        }
        if (res.terminated || res.truncated) != rec.term {
            return Err(mm(i, "terminated", rec.term, res.terminated || res.truncated));
        }
        if let Some(o) = &rec.obs {
            if let Some(k) = first_diff(env.obs(), o) {
                return Err(obs_mismatch(&env, i, k, o));
            }
        }
    }
    let ft = &trace.footer;
    if ft.done != env.done_count() {
        return Err(mm(None, "final done count", ft.done, env.done_count()));
    }
    if ft.t_end != env.time() {
        return Err(mm(None, "final time", ft.t_end, env.time()));
    }
    if ft.moving_dist != env.state().moving_dist {
        return Err(mm(None, "final moving distance", ft.moving_dist, env.state().moving_dist));
    }
    if (ft.reward_sum - sum).abs() > tol.reward.max(1e-9 * ft.reward_sum.abs()) {
        return Err(mm(None, "reward sum", ft.reward_sum, sum));
    }
    Ok(trace.records.len() as u64)
}

fn first_diff(a: &[f64], b: &[f64]) -> Option<usize> {
    if a.len() != b.len() {
        return Some(a.len().min(b.len()));
    }
    a.iter().zip(b).position(|(x, y)| x != y)
}

fn obs_mismatch(env: &Env, step: Option<u64>, k: usize, expected: &[f64]) -> Mismatch {
    let p = env.program();
    let name = if k < p.observation.len as usize {
        p.observation.field_name(k, p)
    } else {
        format!("length {}", env.obs().len())
    };
    Mismatch {
        step,
        what: format!("observation[{k}] ({name})"),
        expected: show(expected.get(k)),
        actual: show(env.obs().get(k)),
    }
}
