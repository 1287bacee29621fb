//! A rollout planner: policy improvement by simulation (issue 13).
//!
//! At every decision where the current robot has more than one candidate
//! action, [`Rollout`] scores each candidate by `samples` continuations of
//! the simulation, `horizon` simulated seconds long, in which the robot
//! first takes the candidate and then every robot follows the base policy
//! (`greedy` or `lookahead`); it takes the candidate with the best mean
//! score (ties go to the base policy's own action).
//!
//! * **What the planner observes.** The state of the environment as it is
//!   now, which is what the observation shows (positions, wafers, and the
//!   remaining time of every running process, which the observation
//!   carries too). It never sees the episode's future process-time draws:
//!   every continuation runs with a fresh generator of the planner's own,
//!   seeded by the planner's seed, the decision's sub-step count and the
//!   sample number. The remaining time of a process already running was
//!   drawn when it started and is part of the present state; continuations
//!   keep it.
//! * **Common random numbers.** Sample `k` of every candidate uses the same
//!   generators, one per module ([`Env::reseed_noise_per_module`]): the
//!   n-th process of a module gets the same factor under every candidate,
//!   whatever order the robots serve the modules in, so candidates are
//!   compared on the same futures.
//! * **Candidates.** The current robot's legal picks, places and no-op, and
//!   the base policy's own action (with `moves=on` also its legal moves:
//!   several times the cost). A decision with one candidate is the base
//!   policy's, without simulation.
//! * **Same dynamics.** Continuations run in clones of the episode's own
//!   environment (same time step, horizon, reward and reservations).
//! * **Value at the horizon.** Wafers completed plus `weight` times the
//!   progress of the wafers still in the tool, in wafers: the potential Φ
//!   of the program's progress constants (the reward's progress term)
//!   divided by the value of a completed wafer, minus the completed ones.
//! * **Deterministic.** Candidates × samples run in parallel (rayon) over a
//!   fixed set of preallocated workers, each restoring the decision's
//!   snapshot without allocating; the scores are reduced in a fixed order,
//!   so a decision does not depend on the thread count.
//!
//! Options, as a policy name: `rollout` or
//! `rollout:base=lookahead,h=60,n=2,w=1,seed=0,moves=off` (see
//! [`RolloutOptions::parse`]).

use super::{Greedy, Lookahead, Policy};
use crate::env::{Env, EnvSnapshot};
use ctool_program::{ActionId, Command, Program};
use rayon::prelude::*;
use std::sync::Arc;

/// The policy continuations follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// [`Greedy`].
    Greedy,
    /// [`Lookahead`].
    Lookahead,
}

impl Base {
    /// Its name as a baseline.
    pub fn name(self) -> &'static str {
        match self {
            Base::Greedy => "greedy",
            Base::Lookahead => "lookahead",
        }
    }
}

/// A base policy (both are stateless rule sets).
#[derive(Clone, Debug)]
enum BasePolicy {
    Greedy(Greedy),
    Lookahead(Lookahead),
}

impl BasePolicy {
    fn new(b: Base, p: &Program) -> Self {
        match b {
            Base::Greedy => BasePolicy::Greedy(Greedy::new(p)),
            Base::Lookahead => BasePolicy::Lookahead(Lookahead::new(p)),
        }
    }
    fn act(&mut self, env: &Env) -> ActionId {
        match self {
            BasePolicy::Greedy(g) => g.act(env),
            BasePolicy::Lookahead(l) => l.act(env),
        }
    }
}

/// The planner's options.
#[derive(Clone, Debug, PartialEq)]
pub struct RolloutOptions {
    /// The policy of the continuations.
    pub base: Base,
    /// Length of one continuation, simulated s.
    pub horizon: f64,
    /// Continuations per candidate.
    pub samples: usize,
    /// Weight of the in-tool progress (in wafers) in the score.
    pub weight: f64,
    /// Seed of the planner's own generator.
    pub seed: u64,
    /// Also consider the robot's legal moves as candidates (otherwise only
    /// its picks, places, the no-op and the base policy's action).
    pub moves: bool,
    /// Run the continuations event-driven (dt 0: time jumps to the next
    /// event instead of ticking by the episode's dt): the same rules on a
    /// continuous clock, many times fewer sub-steps.
    pub event: bool,
}

impl Default for RolloutOptions {
    fn default() -> Self {
        RolloutOptions {
            base: Base::Lookahead,
            horizon: 60.0,
            samples: 2,
            weight: 1.0,
            seed: 0,
            moves: false,
            event: false,
        }
    }
}

/// A malformed `rollout:...` policy name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RolloutError {
    /// Not a `rollout` name at all.
    #[error("not a rollout planner name (`rollout` or `rollout:KEY=VALUE,...`)")]
    NotRollout,
    /// An option the planner does not know.
    #[error("unknown rollout option `{0}` (known: base, h, n, w, seed, moves, ev)")]
    UnknownOption(String),
    /// A bad option value.
    #[error("bad rollout option `{key}={value}`: {why}")]
    BadValue {
        /// The option.
        key: String,
        /// Its value.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
}

fn on_off(v: &str) -> Option<bool> {
    match v {
        "on" | "true" | "1" => Some(true),
        "off" | "false" | "0" => Some(false),
        _ => None,
    }
}

impl RolloutOptions {
    /// Parses `rollout` or `rollout:base=greedy|lookahead,h=SECONDS,n=SAMPLES,
    /// w=WEIGHT,seed=SEED,moves=on|off,ev=on|off`, every option optional
    /// (defaults: lookahead, 60 s, 2 samples, weight 1, seed `seed`, moves
    /// off, continuations at the episode's dt).
    pub fn parse(name: &str, seed: u64) -> Result<RolloutOptions, RolloutError> {
        let rest = match name.strip_prefix("rollout") {
            Some("") => "",
            Some(r) => r.strip_prefix(':').ok_or(RolloutError::NotRollout)?,
            None => return Err(RolloutError::NotRollout),
        };
        let mut o = RolloutOptions { seed, ..RolloutOptions::default() };
        for item in rest.split(',').filter(|s| !s.is_empty()) {
            let (key, value) = item.split_once('=').unwrap_or((item, ""));
            let bad = |why| RolloutError::BadValue { key: key.to_string(), value: value.to_string(), why };
            match key {
                "base" => {
                    o.base = match value {
                        "greedy" => Base::Greedy,
                        "lookahead" => Base::Lookahead,
                        _ => return Err(bad("the base policy is greedy or lookahead")),
                    }
                }
                "h" | "horizon" => {
                    o.horizon = value
                        .parse()
                        .ok()
                        .filter(|h: &f64| *h > 0.0 && h.is_finite())
                        .ok_or_else(|| bad("the continuation length is a number of simulated seconds > 0"))?
                }
                "n" | "samples" => {
                    o.samples =
                        value.parse().ok().filter(|&n| n >= 1).ok_or_else(|| bad("samples is an integer >= 1"))?
                }
                "w" | "weight" => {
                    o.weight = value
                        .parse()
                        .ok()
                        .filter(|w: &f64| w.is_finite() && *w >= 0.0)
                        .ok_or_else(|| bad("the weight is a number >= 0"))?
                }
                "seed" => o.seed = value.parse().map_err(|_| bad("the seed is an unsigned integer"))?,
                "moves" => o.moves = on_off(value).ok_or_else(|| bad("moves is on or off"))?,
                "ev" | "event" => o.event = on_off(value).ok_or_else(|| bad("ev is on or off"))?,
                _ => return Err(RolloutError::UnknownOption(key.to_string())),
            }
        }
        Ok(o)
    }

    /// The canonical name: `rollout:base=lookahead,h=60,n=2,w=1,seed=0,moves=off`
    /// (and `,ev=on` when the continuations are event-driven).
    pub fn name(&self) -> String {
        format!(
            "rollout:base={},h={},n={},w={},seed={},moves={}{}",
            self.base.name(),
            self.horizon,
            self.samples,
            self.weight,
            self.seed,
            if self.moves { "on" } else { "off" },
            if self.event { ",ev=on" } else { "" }
        )
    }
}

/// Counters of a planner (for measurements).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RolloutStats {
    /// Decisions taken.
    pub decisions: u64,
    /// Decisions with two or more candidates (planned by simulation).
    pub planned: u64,
    /// Planned decisions where the planner overrode the base policy.
    pub overrides: u64,
    /// Continuations simulated.
    pub continuations: u64,
    /// Sub-steps simulated in continuations.
    pub substeps: u64,
}

/// One worker: an environment and a base policy of its own.
struct Worker {
    env: Env,
    base: BasePolicy,
}

/// The rollout planner (see the module documentation).
pub struct Rollout {
    opts: RolloutOptions,
    name: String,
    base: BasePolicy,
    /// Workers, built at the first decision from the episode's environment.
    workers: Vec<Worker>,
    program: Option<Arc<Program>>,
    /// The episode's configuration the workers were built for.
    config: Option<crate::env::EnvConfig>,
    snap: Option<EnvSnapshot>,
    candidates: Vec<ActionId>,
    /// Per (candidate, sample): score and sub-steps simulated.
    scores: Vec<(f64, u64)>,
    /// Per sample: its generator's (seed, stream).
    seeds: Vec<(u64, u64)>,
    stats: RolloutStats,
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rollout {
    /// A planner for `program` (the workers are built at the first decision).
    pub fn new(program: &Program, opts: RolloutOptions) -> Rollout {
        let name = opts.name();
        Rollout {
            base: BasePolicy::new(opts.base, program),
            opts,
            name,
            workers: Vec::new(),
            program: None,
            config: None,
            snap: None,
            candidates: Vec::new(),
            scores: Vec::new(),
            seeds: Vec::new(),
            stats: RolloutStats::default(),
        }
    }

    /// Its options.
    pub fn options(&self) -> &RolloutOptions {
        &self.opts
    }

    /// Counters since construction.
    pub fn stats(&self) -> RolloutStats {
        self.stats
    }

    /// The generator seed of sample `k` at a decision taken at sub-step
    /// `substep`: the planner's seed, the decision and the sample only.
    fn sample_seed(&self, substep: u64, k: usize) -> (u64, u64) {
        (mix(self.opts.seed ^ mix(substep.wrapping_add(0x51_7cc1_b727_220a))), k as u64)
    }

    fn ensure_workers(&mut self, env: &Env) {
        let same = self.program.as_ref().is_some_and(|p| Arc::ptr_eq(p, env.program()));
        if same && !self.workers.is_empty() && self.config.as_ref() == Some(env.config()) {
            return;
        }
        let n = rayon::current_num_threads().clamp(1, 64);
        let p = env.program().clone();
        let event = self.opts.event.then(|| {
            let mut c = env.config().clone();
            c.dt = 0.0;
            c
        });
        self.workers = (0..n)
            .map(|_| {
                // The episode's config with dt 0 is valid when the episode's is.
                let mut e = match &event {
                    Some(c) => Env::new(p.clone(), c.clone()).unwrap_or_else(|_| env.clone()),
                    None => env.clone(),
                };
                e.set_recording(false);
                Worker { env: e, base: BasePolicy::new(self.opts.base, &p) }
            })
            .collect();
        self.config = Some(env.config().clone());
        self.snap = Some(env.snapshot());
        self.program = Some(p);
    }

    /// The candidates of the current decision, the base policy's action first.
    fn collect_candidates(&mut self, env: &Env, base: ActionId) {
        self.candidates.clear();
        self.candidates.push(base);
        let p = env.program();
        let mask = env.mask();
        for a in p.robot_actions(env.current_robot()) {
            if !mask[a] || a == base.index() {
                continue;
            }
            let keep = match p.actions[a].command {
                Command::Move => self.opts.moves,
                // No candidate that would overfill a residency-limited step.
                _ => super::residency_admits(env, a),
            };
            if keep {
                self.candidates.push(ActionId::from_index(a));
            }
        }
    }
}

/// Runs one continuation: the candidate, then the base policy for
/// `horizon` simulated seconds (or to the episode's end); its score and
/// the sub-steps it took.
fn continuation(
    w: &mut Worker,
    snap: &EnvSnapshot,
    first: ActionId,
    seed: (u64, u64),
    o: &RolloutOptions,
) -> (f64, u64) {
    let env = &mut w.env;
    env.restore(snap).expect("a snapshot of the same tool");
    env.reseed_noise_per_module(mix(seed.0 ^ mix(seed.1)));
    let t_end = env.time() + o.horizon;
    let start = env.state().substeps;
    env.step(first);
    while !env.ended() && env.time() < t_end {
        let a = w.base.act(env);
        env.step(a);
    }
    let done = env.done_count() as f64;
    let dv = env.program().progress.done_value;
    let partial = if dv > 0.0 { (env.potential() / dv - done).max(0.0) } else { 0.0 };
    (done + o.weight * partial, env.state().substeps - start)
}

impl Policy for Rollout {
    fn act(&mut self, env: &Env) -> ActionId {
        self.stats.decisions += 1;
        let base = self.base.act(env);
        self.collect_candidates(env, base);
        let n_c = self.candidates.len();
        if n_c < 2 || env.ended() {
            return base;
        }
        self.ensure_workers(env);
        let n_s = self.opts.samples;
        let tasks = n_c * n_s;
        self.scores.clear();
        self.scores.resize(tasks, (0.0, 0));
        let substep = env.state().substeps;
        self.seeds.clear();
        for k in 0..n_s {
            let s = self.sample_seed(substep, k);
            self.seeds.push(s);
        }
        let snap = self.snap.as_mut().expect("built with the workers");
        env.snapshot_into(snap);
        let chunk = tasks.div_ceil(self.workers.len());
        let (snap, cands, opts, seeds) = (&*snap, &self.candidates, &self.opts, &self.seeds);
        self.workers.par_iter_mut().zip(self.scores.par_chunks_mut(chunk)).enumerate().for_each(|(i, (w, out))| {
            for (j, slot) in out.iter_mut().enumerate() {
                let t = i * chunk + j;
                let (c, k) = (t / n_s, t % n_s);
                *slot = continuation(w, snap, cands[c], seeds[k], opts);
            }
        });
        // Fixed-order reduction: candidate by candidate, samples in order.
        let mut best = (f64::NEG_INFINITY, 0);
        for c in 0..n_c {
            let mut sum = 0.0;
            for k in 0..n_s {
                let (s, n) = self.scores[c * n_s + k];
                sum += s;
                self.stats.substeps += n;
            }
            if sum > best.0 + 1e-9 {
                best = (sum, c);
            }
        }
        self.stats.planned += 1;
        self.stats.continuations += tasks as u64;
        if best.1 != 0 {
            self.stats.overrides += 1;
        }
        self.candidates[best.1]
    }

    /// The planner ignores the episode seed: its continuations are drawn
    /// from its own seed only, so the episode's future is not visible.
    fn reset(&mut self, _seed: u64) {}

    fn name(&self) -> &str {
        &self.name
    }
}
