//! The simulator: one environment executing a compiled program exactly as
//! the reference simulator does (semantics.md §2–§8), driven only by the
//! [`Program`].
//!
//! One [`Env::step`] is one robot decision (a sub-step); robots decide in
//! declaration order and time advances by `dt` after the last robot's
//! decision. Nothing in `step` allocates.

pub use crate::event::Event;
use crate::obs::{self, ObsKind};
use crate::rng::{Noise, PyRandom, RngMode, Xoshiro};
pub use crate::state::{ModuleState, RobotState, Running, Slot, State};
use crate::vm;
use ctool_program::bytecode::Op;
use ctool_program::model::{Clean, Residency};
use ctool_program::{ActionId, Command, ModuleId, ModuleKind, Program, RewardWeights, RobotId, StartState};
use std::sync::Arc;

mod complete;
mod start;

/// How an environment runs.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// Time step in s; 0 selects the event-driven mode (semantics §2.6).
    pub dt: f64,
    /// Episode length in s: the episode ends at the first sub-step after
    /// which simulated time is at least this.
    pub horizon: f64,
    /// Which generator draws the variation factors.
    pub rng: RngMode,
    /// Stream of the seeded generator (one per vectorised env).
    pub stream: u64,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Process-time variation v (factors from U[1 - v, 1 + v]); 0 = none.
    pub variation: f64,
    /// Reproduce the reference's quirks that ctool fixes: the first-step
    /// progress spike (Φ_prev = 0 at reset), idle-move bookkeeping that
    /// survives resets, and the time limit reported as `terminated`.
    pub reference_quirks: bool,
    /// Reserve a module for a robot whose pick or place targets it (masked
    /// for the other robots). The reference has none; it changes nothing on
    /// tools where each (module, command) has one owner robot.
    pub reservations: bool,
    /// Observation layout.
    pub obs: ObsKind,
}

impl EnvConfig {
    /// The program's defaults: its `run` block, reward weights and variation,
    /// the seeded generator, quirks fixed, reservations on.
    pub fn from_program(p: &Program) -> Self {
        EnvConfig {
            dt: p.run.dt,
            horizon: p.run.horizon,
            rng: RngMode::Seeded,
            stream: 0,
            reward: p.reward,
            variation: p.variation,
            reference_quirks: false,
            reservations: true,
            obs: ObsKind::Reference,
        }
    }
}

/// Why an environment cannot be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EnvError {
    /// The program uses a reference feature the runtime does not support.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A bad configuration value.
    #[error("bad configuration: {0}")]
    Config(String),
}

/// The outcome of one sub-step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepResult {
    /// Reward of this sub-step.
    pub reward: f64,
    /// The episode ended by itself (the tool ran empty; with reference quirks
    /// also the time limit).
    pub terminated: bool,
    /// The episode hit its time limit.
    pub truncated: bool,
    /// Simulated seconds this sub-step advanced (0 except on a round's last).
    pub time_advanced: f64,
    /// The action was masked; it was ignored (as the reference does).
    pub invalid: bool,
}

/// What an action did to the idle-move bookkeeping (semantics §7.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MoveNote {
    Ok,
    IdleMove,
    HitTheMove,
}

/// Static per-module data, precomputed from the program.
#[derive(Clone, Debug)]
struct ModInfo {
    kind: ModuleKind,
    pos: [f64; 3],
    process: f64,
    residency: Option<Residency>,
    clean: Option<Clean>,
}

/// Everything that changes while an environment runs: restoring it
/// continues the episode exactly (used by resumable training).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSnapshot {
    /// The state.
    pub state: State,
    /// The variation generator.
    pub noise: Noise,
    /// Potential at the previous sub-step.
    pub phi_prev: f64,
    /// Done count at the previous sub-step.
    pub done_prev: u32,
    /// Seed of the last reset.
    pub seed: u64,
    /// The episode has ended.
    pub ended: bool,
}

/// One simulated cluster tool.
#[derive(Clone, Debug)]
pub struct Env {
    p: Arc<Program>,
    cfg: EnvConfig,
    info: Vec<ModInfo>,
    s: State,
    noise: Noise,
    /// Per module, a generator of its own that replaces `noise` when set
    /// (the rollout planner's continuations: common random numbers).
    module_noise: Vec<Xoshiro>,
    obs: Vec<f64>,
    mask: Vec<bool>,
    /// Mask range currently set (so clearing it is cheap).
    mask_range: (usize, usize),
    phi_prev: f64,
    done_prev: u32,
    /// Per step k: AP_{k-1} + AM_k (value at placement, before process terms).
    place_base: Vec<f64>,
    /// Per step k: AP_k + AM_k (value on a robot, last taken from step k).
    carried: Vec<f64>,
    /// With wafer types: the value of a finished wafer of each type.
    done_values: Vec<f64>,
    lp: usize,
    /// Each robot's no-op.
    noops: Vec<ActionId>,
    /// Per action: its program tests that its own robot is idle, so it is
    /// invalid while the robot is busy (the mask skips its program then).
    needs_idle: Vec<bool>,
    /// Picks and places completed (to date the last handover).
    handovers: u64,
    seed: u64,
    record: bool,
    events: Vec<Event>,
    ended: bool,
}

impl Env {
    /// A new environment (call [`Env::reset`] before stepping).
    pub fn new(program: Arc<Program>, cfg: EnvConfig) -> Result<Env, EnvError> {
        let p = &program;
        if let Some(t) = &p.masks.supervisor {
            t.validate(p.modules.len(), p.robots.len(), p.actions.len())
                .map_err(|e| EnvError::Config(format!("the program's supervisor table is malformed: {e}")))?;
            // The table reads the state as if every transfer in flight were
            // done, which holds only while their targets are reserved.
            if !cfg.reservations {
                return Err(EnvError::Unsupported(
                    "synthesised masks (`deadlock auto`) without reservations: they are proved with them".into(),
                ));
            }
            if p.options.random_init_states > 0 {
                return Err(EnvError::Unsupported(
                    "synthesised masks (`deadlock auto`) with random initial states: the synthesis starts from the \
                     spec's start state only"
                        .into(),
                ));
            }
        }
        if p.options.random_init_states > 0 && p.start == StartState::Empty {
            if cfg.rng == RngMode::Reference {
                return Err(EnvError::Unsupported(
                    "random initial states (`options { random_init_states N }`) with the reference generator: the \
                     reference draws its samples from an unseeded generator, so they cannot be reproduced"
                        .into(),
                ));
            }
            for (k, step) in p.recipe.iter().enumerate().skip(1).step_by(2) {
                let n = step.iter().filter(|&&m| m != p.loadport).count();
                if n < 2 && k + 1 < p.recipe.len() {
                    return Err(EnvError::Config(format!(
                        "random initial states fill two modules of every even recipe step, but step {} has {n}",
                        k + 1
                    )));
                }
            }
        }
        if !(cfg.dt >= 0.0 && cfg.dt.is_finite()) {
            return Err(EnvError::Config(format!("the time step must be >= 0 s, not {}", cfg.dt)));
        }
        if !(cfg.horizon > 0.0 && cfg.horizon.is_finite()) {
            return Err(EnvError::Config(format!("the episode length must be > 0 s, not {}", cfg.horizon)));
        }
        if !(0.0..1.0).contains(&cfg.variation) {
            return Err(EnvError::Config(format!("the variation must be in [0, 1), not {}", cfg.variation)));
        }
        let info = p
            .modules
            .iter()
            .map(|m| ModInfo {
                kind: m.kind,
                pos: m.position,
                process: m.process_time,
                residency: m.residency,
                clean: m.clean,
            })
            .collect();
        let k_max = p.recipe.len();
        let pr = &p.progress;
        let mut place_base = vec![0.0; k_max + 2];
        let mut carried = vec![0.0; k_max + 2];
        // With wafer types each recipe's potential starts at 0 at its first
        // step: the running sums less their value there.
        let start = |k: usize| {
            let f = p.first_step(p.step_type(k as u32)) as usize;
            if p.types.is_empty() {
                0.0
            } else {
                pr.ap[f - 1] + pr.am[f - 1]
            }
        };
        for k in 1..=k_max {
            place_base[k] = pr.ap[k - 1] + pr.am[k - 1] - start(k);
            carried[k] = pr.ap[k] + pr.am[k - 1] - start(k);
        }
        let done_values = p
            .types
            .iter()
            .map(|t| pr.ap[t.last as usize] + pr.am[t.last as usize - 1] - start(t.last as usize))
            .collect();
        let n_actions = p.actions.len();
        let obs_len = obs::len(p, cfg.obs);
        let lp = p.loadport.index();
        let noops = p
            .robot_ids()
            .map(|r| {
                let range = p.robot_actions(r);
                let first = range.start;
                ActionId::from_index(
                    range.into_iter().find(|&a| p.actions[a].command == Command::NoOp).unwrap_or(first),
                )
            })
            .collect();
        let mut env = Env {
            info,
            s: State::initial(p),
            noise: Noise::Xo(Xoshiro::new(0, cfg.stream)),
            module_noise: Vec::new(),
            obs: vec![0.0; obs_len],
            mask: vec![false; n_actions],
            mask_range: (0, 0),
            phi_prev: 0.0,
            done_prev: 0,
            place_base,
            carried,
            done_values,
            lp,
            noops,
            needs_idle: (0..n_actions)
                .map(|a| {
                    let own = p.actions[a].robot;
                    p.masks.program(a).iter().any(|i| matches!(i.op, Op::RobotIdle { robot } if robot == own))
                })
                .collect(),
            handovers: 0,
            seed: 0,
            record: false,
            events: Vec::new(),
            ended: false,
            cfg,
            p: program,
        };
        obs::write_static(&env.p, &mut env.obs);
        env.reset(0);
        Ok(env)
    }

    /// A snapshot of everything that changes while the environment runs.
    pub fn snapshot(&self) -> EnvSnapshot {
        EnvSnapshot {
            state: self.s.clone(),
            noise: self.noise.clone(),
            phi_prev: self.phi_prev,
            done_prev: self.done_prev,
            seed: self.seed,
            ended: self.ended,
        }
    }

    /// Writes a snapshot into `snap`, reusing its buffers (no allocation
    /// once `snap` has held a snapshot of this tool).
    pub fn snapshot_into(&self, snap: &mut EnvSnapshot) {
        snap.state.clone_from(&self.s);
        snap.noise.clone_from(&self.noise);
        snap.phi_prev = self.phi_prev;
        snap.done_prev = self.done_prev;
        snap.seed = self.seed;
        snap.ended = self.ended;
    }

    /// Restores a snapshot taken from an environment of the same program
    /// (without allocating: the state's buffers are reused).
    pub fn restore(&mut self, snap: &EnvSnapshot) -> Result<(), EnvError> {
        if snap.state.modules.len() != self.s.modules.len() || snap.state.robots.len() != self.s.robots.len() {
            return Err(EnvError::Config("the snapshot is of another tool".into()));
        }
        self.s.clone_from(&snap.state);
        self.noise.clone_from(&snap.noise);
        self.module_noise.clear();
        self.phi_prev = snap.phi_prev;
        self.done_prev = snap.done_prev;
        self.seed = snap.seed;
        self.ended = snap.ended;
        self.events.clear();
        self.write_obs();
        self.update_mask();
        Ok(())
    }

    /// Replaces the variation generator by a fresh seeded one, keeping the
    /// state (fresh futures from the same present). No allocation in the
    /// seeded mode. Ends per-module draws.
    pub fn reseed_noise(&mut self, seed: u64, stream: u64) {
        self.noise = Noise::Xo(Xoshiro::new(seed, stream));
        self.module_noise.clear();
    }

    /// Draws every later variation factor of module `m` from a generator of
    /// its own, `(seed, stream)` = `(seed, m)`, instead of the env's shared
    /// one, until the next [`Env::reseed_noise`] or [`Env::reset`]: the n-th
    /// process of a module gets the same factor whatever order the modules
    /// are served in (common random numbers for the rollout planner). No
    /// allocation once set.
    pub fn reseed_noise_per_module(&mut self, seed: u64) {
        let n = self.info.len();
        self.module_noise.clear();
        self.module_noise.extend((0..n).map(|m| Xoshiro::new(seed, m as u64)));
    }

    fn write_obs(&mut self) {
        obs::write(&self.p, &self.s, self.cfg.obs, self.cfg.horizon, &mut self.obs);
    }

    /// True when the current robot's only valid action is its no-op (a
    /// forced decision that a learner need not see).
    pub fn forced(&self) -> bool {
        let (a, b) = self.mask_range;
        let mut valid = self.mask[a..b].iter().filter(|&&m| m);
        valid.next().is_some() && valid.next().is_none() && {
            let first = (a..b).find(|&i| self.mask[i]).unwrap_or(a);
            self.p.actions[first].command == Command::NoOp
        }
    }

    /// The program.
    pub fn program(&self) -> &Arc<Program> {
        &self.p
    }
    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    /// The state.
    pub fn state(&self) -> &State {
        &self.s
    }
    /// The observation after the last reset or step.
    pub fn obs(&self) -> &[f64] {
        &self.obs
    }
    /// Validity of every action for the current decision.
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }
    /// The robot whose turn it is.
    pub fn current_robot(&self) -> RobotId {
        self.s.current
    }
    /// The current robot's no-op.
    pub fn noop(&self) -> ActionId {
        self.noops[self.s.current.index()]
    }
    /// Wafers returned to the load port.
    pub fn done_count(&self) -> u32 {
        self.s.after
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.s.time
    }
    /// The seed of the last reset.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// True once the episode has ended (terminated or truncated).
    pub fn ended(&self) -> bool {
        self.ended
    }
    /// Turns event recording on or off (off by default: the hot loop).
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
        self.events.clear();
    }
    /// Events of the last sub-step (or reset) when recording.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Starts a new episode. `seed` seeds the default generator; in
    /// reference mode the generator is seeded with 42 as the reference does.
    pub fn reset(&mut self, seed: u64) -> &[f64] {
        self.seed = seed;
        self.ended = false;
        self.events.clear();
        self.module_noise.clear();
        self.noise = match self.cfg.rng {
            RngMode::Reference => Noise::Py(Box::new(PyRandom::new(42))),
            RngMode::Seeded => Noise::Xo(Xoshiro::new(seed, self.cfg.stream)),
        };
        let s = &mut self.s;
        s.time = 0.0;
        s.current = RobotId(0);
        s.before = self.p.wafers;
        s.after = 0;
        s.done_by_type.fill(0);
        s.residency_violations = 0;
        s.scrapped = 0;
        s.moving_dist = 0;
        s.substeps = 0;
        s.last_handover = 0.0;
        s.supply_exhausted_at = (self.p.wafers == 0).then_some(0.0);
        for m in &mut s.modules {
            *m = ModuleState::default();
        }
        for (r, rb) in s.robots.iter_mut().zip(&self.p.robots) {
            r.remaining = 0.0;
            r.pos = rb.position;
            r.action = None;
            r.arms = [Slot::default(); 2];
            r.selected = false;
            r.busy_time = 0.0;
            if !self.cfg.reference_quirks {
                r.idle_flag = false;
                r.last_move = None;
                r.last_pick_place = None;
            }
        }
        if self.p.start == StartState::Full {
            self.fill();
        } else if self.p.options.random_init_states > 0 {
            self.random_fill();
        }
        self.done_prev = 0;
        self.phi_prev = if self.cfg.reference_quirks { 0.0 } else { self.potential() };
        self.write_obs();
        self.update_mask();
        &self.obs
    }

    fn noise_u64(&mut self) -> u64 {
        match &mut self.noise {
            Noise::Xo(x) => x.next_u64(),
            Noise::Py(p) => p.next_u32() as u64,
        }
    }

    fn draw_factor(&mut self, m: usize) -> f64 {
        let v = self.cfg.variation;
        if v == 0.0 {
            return 1.0;
        }
        match self.module_noise.get_mut(m) {
            Some(x) => (1.0 - v) + 2.0 * v * x.random(),
            None => self.noise.uniform(1.0 - v, 1.0 + v),
        }
    }

    /// The progress potential Φ, evaluated in the reference's exact order (§7.1).
    pub fn potential(&self) -> f64 {
        let mut sum = 0.0;
        for (m, ms) in self.s.modules.iter().enumerate() {
            if m == self.lp || !ms.slot.full() {
                continue;
            }
            let k = ms.slot.step as usize;
            sum += (self.place_base[k] + self.info[m].process) - ms.remaining;
        }
        if self.done_values.is_empty() {
            sum += self.s.after as f64 * self.p.progress.done_value;
        } else {
            for (n, v) in self.s.done_by_type.iter().zip(&self.done_values) {
                sum += *n as f64 * v;
            }
        }
        for r in &self.s.robots {
            for a in &r.arms {
                if a.full() {
                    sum += self.carried[a.step as usize];
                }
            }
        }
        sum
    }

    /// True when `a` is valid now.
    pub fn is_valid(&self, a: ActionId) -> bool {
        self.mask.get(a.index()).copied().unwrap_or(false)
    }

    /// Takes the current robot's decision `action` and advances the
    /// simulation by one sub-step.
    pub fn step(&mut self, action: ActionId) -> StepResult {
        if self.record {
            self.events.clear();
        }
        let violations_before = self.s.residency_violations;
        let n = self.s.robots.len();
        let valid = self.is_valid(action);
        let mut note = MoveNote::Ok;
        if valid {
            note = self.set_action(action);
        }
        self.s.current = RobotId::from_index((self.s.current.index() + 1) % n);
        let all = self.s.robots.iter().all(|r| r.selected);
        let frame = if all { self.frame_length() } else { 0.0 };
        let handovers = self.handovers;
        self.advance(frame);
        self.s.time += frame;
        self.s.substeps += 1;
        if self.handovers != handovers {
            self.s.last_handover = self.s.time;
            if self.s.before == 0 && self.s.supply_exhausted_at.is_none() {
                self.s.supply_exhausted_at = Some(self.s.time);
            }
        }

        // Reward, in the reference's order of terms.
        let w = self.cfg.reward;
        let mut r = 0.0;
        let phi = if w.progress > 0.0 { self.potential() } else { 0.0 };
        if w.completion > 0.0 {
            r += w.completion * (self.s.after - self.done_prev) as f64;
        }
        if w.prediction_move > 0.0 && note == MoveNote::HitTheMove {
            r += w.prediction_move;
        }
        if w.progress > 0.0 {
            r += w.progress * (phi - self.phi_prev);
        }
        if w.parallel_processing > 0.0 && frame > 0.0 {
            let busy = self.s.modules.iter().filter(|m| m.remaining > 0.0).count();
            r += w.parallel_processing * busy as f64;
        }
        if w.pending_time > 0.0 {
            let pending: f64 = self.s.modules.iter().map(|m| m.pending).sum();
            r += w.pending_time * (-(pending * frame));
        }
        if w.idle_move > 0.0 && note == MoveNote::IdleMove {
            r -= w.idle_move;
        }
        if w.residency > 0.0 {
            r -= w.residency * (self.s.residency_violations - violations_before) as f64;
        }
        self.phi_prev = phi;
        self.done_prev = self.s.after;

        let time_up = self.s.time >= self.cfg.horizon;
        let empty = self.tool_empty();
        let (terminated, truncated) =
            if self.cfg.reference_quirks { (time_up || empty, false) } else { (empty, time_up && !empty) };
        self.ended = terminated || truncated;
        self.write_obs();
        self.update_mask();
        StepResult { reward: r, terminated, truncated, time_advanced: frame, invalid: !valid }
    }

    fn tool_empty(&self) -> bool {
        self.s.before == 0
            && self.s.modules.iter().enumerate().all(|(m, ms)| m == self.lp || (!ms.slot.full() && ms.remaining == 0.0))
            && self.s.robots.iter().all(|r| !r.arms[0].full() && !r.arms[1].full())
    }

    /// The frame length when every robot has chosen (semantics §2.6).
    fn frame_length(&self) -> f64 {
        if self.cfg.dt > 0.0 {
            return self.cfg.dt;
        }
        let left = self.cfg.horizon - self.s.time;
        let mut m = f64::INFINITY;
        for r in &self.s.robots {
            if r.remaining > 0.0 {
                m = m.min(r.remaining);
            }
        }
        for ms in &self.s.modules {
            if ms.remaining > 0.0 {
                m = m.min(ms.remaining);
            }
        }
        let mut x = if m.is_finite() { m.min(left) } else { left };
        x = (x * 1000.0).ceil() / 1000.0;
        if x <= 0.0 {
            x = 0.1;
        }
        ctool_program::py_round(x, 5)
    }

    fn set_action(&mut self, a: ActionId) -> MoveNote {
        let act = &self.p.actions[a.index()];
        let r = act.robot.index();
        let mut note = MoveNote::Ok;
        match act.command {
            Command::NoOp => {}
            Command::Move => {
                let t = act.target.expect("moves have targets");
                let rs = &mut self.s.robots[r];
                if rs.idle_flag && rs.last_move != Some(t) {
                    note = MoveNote::IdleMove;
                }
                rs.idle_flag = true;
                rs.last_move = Some(t);
                let q = self.info[t.index()].pos;
                rs.action = Some(Running { command: Command::Move, arm: 0, target: t, wafer: 0 });
                rs.remaining = ctool_program::distance(rs.pos, q) / self.p.robots[r].speed;
                let duration = rs.remaining;
                if self.record {
                    self.events.push(Event::Issued { robot: act.robot, action: a, duration });
                }
                self.progress(r, 0.0);
            }
            Command::Pick | Command::Place => {
                let t = act.target.expect("picks and places have targets");
                let q = self.info[t.index()].pos;
                // Wafer types: the pick reserves the next wafer of the cycle.
                let wafer = if act.command == Command::Pick && t == self.p.loadport && !self.p.mix.is_empty() {
                    self.p.wafers - self.s.before + 1 + self.s.loadport_picks_in_flight(&self.p)
                } else {
                    0
                };
                let rs = &mut self.s.robots[r];
                if rs.idle_flag {
                    if rs.pos == q {
                        note = MoveNote::HitTheMove;
                    } else if rs.last_move != Some(t) {
                        note = MoveNote::IdleMove;
                    }
                }
                rs.idle_flag = false;
                rs.action = Some(Running { command: act.command, arm: act.arm, target: t, wafer });
                rs.remaining = ctool_program::distance(rs.pos, q) / self.p.robots[r].speed + self.p.handling;
                let duration = rs.remaining;
                if self.record {
                    self.events.push(Event::Issued { robot: act.robot, action: a, duration });
                }
                // The load port (a cassette without a capacity limit) is
                // never reserved.
                if self.cfg.reservations && t.index() != self.lp {
                    self.s.modules[t.index()].reserved_by = Some(act.robot);
                }
                self.progress(r, 0.0);
            }
        }
        self.s.robots[r].selected = true;
        note
    }

    /// Advances modules, then robots, by a frame of length `dt` (semantics §2.4, §2.5).
    fn advance(&mut self, dt: f64) {
        let lp = self.lp;
        for (m, ms) in self.s.modules.iter_mut().enumerate() {
            let ready = if m == lp {
                self.s.before > 0
            } else {
                ms.busy_time += ms.remaining.min(dt);
                ms.remaining = (ms.remaining - dt).max(0.0);
                ms.slot.full() && ms.remaining == 0.0
            };
            if ready {
                ms.pending += dt;
            } else {
                ms.pending = 0.0;
            }
            // Residency (docs/semantics.md): the wait is the module's
            // pending time, counted once per wafer and visit.
            if let Some(r) = self.info[m].residency {
                if ready && !ms.violated && ms.pending > r.limit + 1e-9 {
                    ms.violated = true;
                    ms.slot.scrapped |= r.scrap;
                    self.s.residency_violations += 1;
                    if self.record {
                        self.events.push(Event::Residency {
                            module: ModuleId::from_index(m),
                            wafer: ms.slot.wafer,
                            waited: ms.pending,
                            scrapped: r.scrap,
                        });
                    }
                }
            }
        }
        for r in 0..self.s.robots.len() {
            self.progress(r, dt);
        }
    }

    fn progress(&mut self, r: usize, dt: f64) {
        let speed = self.p.robots[r].speed;
        let rs = &mut self.s.robots[r];
        if dt > 0.0 {
            rs.selected = false;
            rs.busy_time += rs.remaining.min(dt);
        }
        rs.remaining = (rs.remaining - dt).max(0.0);
        let old = rs.pos;
        let Some(run) = rs.action else { return };
        let q = self.info[run.target.index()].pos;
        if rs.remaining == 0.0 {
            rs.pos = q;
            rs.action = None;
            self.complete(r, run);
        } else {
            let p = rs.pos;
            let rho = ctool_program::distance(p, q);
            let s = speed * dt;
            if s >= rho {
                rs.pos = q;
            } else {
                for i in 0..3 {
                    rs.pos[i] = (p[i] + (q[i] - p[i]) / rho * s).trunc();
                }
            }
        }
        let new = self.s.robots[r].pos;
        self.s.moving_dist += ctool_program::distance(old, new) as u64;
    }

    /// True when the tool is frozen with wafers in it: every robot idle, no
    /// module processing or pumping, and no pick or place valid for any
    /// robot (whatever the turn): nothing can ever move again, a deadlock.
    pub fn stuck(&self) -> bool {
        let s = &self.s;
        if self.tool_empty()
            || s.robots.iter().any(|r| r.remaining > 0.0)
            || s.modules.iter().any(|m| m.remaining > 0.0)
        {
            return false;
        }
        !self
            .p
            .actions
            .iter()
            .enumerate()
            .any(|(a, act)| matches!(act.command, Command::Pick | Command::Place) && vm::eval(&self.p, s, a).is_ok())
    }

    /// Recomputes the mask of the current decision (benchmarks); returns the
    /// number of action programs run.
    pub fn recompute_mask(&mut self) -> usize {
        self.update_mask();
        let (a, b) = self.mask_range;
        b - a
    }

    fn update_mask(&mut self) {
        let (a, b) = self.mask_range;
        for m in &mut self.mask[a..b] {
            *m = false;
        }
        if self.p.options.sequential {
            let r = self.s.current;
            let range = self.p.robot_actions(r);
            if !self.s.robot(r).selected {
                // A busy robot fails the idle test of all but its no-op:
                // the verdict of `vm::eval` without running the programs.
                let busy = self.s.robot(r).remaining != 0.0;
                for i in range.clone() {
                    self.mask[i] = !(busy && self.needs_idle[i]) && vm::eval(&self.p, &self.s, i).is_ok();
                }
            }
            self.mask_range = (range.start, range.end);
        } else {
            for r in self.p.robot_ids() {
                if self.s.robot(r).selected {
                    continue;
                }
                let busy = self.s.robot(r).remaining != 0.0;
                for i in self.p.robot_actions(r) {
                    self.mask[i] = !(busy && self.needs_idle[i]) && vm::eval(&self.p, &self.s, i).is_ok();
                }
            }
            self.mask_range = (0, self.mask.len());
        }
    }
}
