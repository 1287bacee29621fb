//! Baseline schedulers, usable on any compiled tool.
//!
//! * [`RandomPolicy`]: uniform over the valid actions, seeded.
//! * [`Greedy`]: ctool's rule-based scheduler in the spirit of the paper's
//!   (§VI.C: current state only, no prediction, nearest module on ties).
//! * [`PaperTrack`]: the reference's Env B rule set (semantics §9.2),
//!   written against the roles the program gives each robot.
//!
//! They and the rollout planner ([`planner`]) are chosen by name through
//! the one [`catalogue`].

pub mod catalogue;
pub mod cyclic;
pub mod planner;

pub use catalogue::{baselines, check_name, resolve, Entry, Kind, PolicyError, CATALOGUE};

use crate::env::Env;
use crate::rng::Xoshiro;
use crate::state::RobotState;
use ctool_program::{ActionId, Command, ModuleId, Program, RobotId};

/// A scheduler: picks the current robot's action.
pub trait Policy: Send {
    /// The action for the current decision; must be valid under `env.mask()`.
    fn act(&mut self, env: &Env) -> ActionId;
    /// Called at every reset.
    fn reset(&mut self, _seed: u64) {}
    /// A short name.
    fn name(&self) -> &str;
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn act(&mut self, env: &Env) -> ActionId {
        (**self).act(env)
    }
    fn reset(&mut self, seed: u64) {
        (**self).reset(seed)
    }
    fn name(&self) -> &str {
        (**self).name()
    }
}

/// A policy of the [`CATALOGUE`] by name, without checking that it fits the
/// program ([`resolve`] does); `None` for an unknown name or bad options.
pub fn by_name(name: &str, program: &Program, seed: u64) -> Option<Box<dyn Policy>> {
    let e = check_name(name, seed).ok()?;
    Some((e.make)(name, program, seed))
}

/// Whether policy `name` of the [`CATALOGUE`] can schedule `program`
/// (`paper-track` is written for the reference's track tools); `Err` says
/// why not (an unknown name or bad options included).
pub fn fits(name: &str, program: &Program) -> Result<(), String> {
    let e = check_name(name, 0).map_err(|e| e.to_string())?;
    (e.fits)(program)
}

/// Uniform over the valid actions of the current robot.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    rng: Xoshiro,
    seed: u64,
}

impl RandomPolicy {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        RandomPolicy { rng: Xoshiro::new(seed, 0x5eed), seed }
    }
}

impl Policy for RandomPolicy {
    fn act(&mut self, env: &Env) -> ActionId {
        let range = env.program().robot_actions(env.current_robot());
        let mask = env.mask();
        let n = range.clone().filter(|&a| mask[a]).count();
        if n == 0 {
            return ActionId::from_index(range.start);
        }
        let k = (self.rng.next_u64() % n as u64) as usize;
        ActionId::from_index(range.filter(|&a| mask[a]).nth(k).expect("k < n"))
    }
    fn reset(&mut self, seed: u64) {
        self.rng = Xoshiro::new(self.seed ^ seed, 0x5eed);
    }
    fn name(&self) -> &str {
        "random"
    }
}

fn ready_to_place(env: &Env, m: usize) -> bool {
    env.state().ready_to_place(env.program(), ModuleId::from_index(m))
}

fn ready_to_pick(env: &Env, m: usize) -> bool {
    env.state().ready_to_pick(env.program(), ModuleId::from_index(m))
}

/// `m` can take a wafer from robot `r` (free, and not reserved by another robot).
fn free_for(env: &Env, m: usize, r: RobotId) -> bool {
    let by = env.state().modules[m].reserved_by;
    ready_to_place(env, m) && by.is_none_or(|b| b == r)
}

/// The swap: robot `rs` (placing into the modules `places` per step) holds
/// on one of its `arms` a wafer whose next step module `t` serves, so that
/// after it picks the wafer of `t` it can put the held one into `t` at
/// once. A pick with the last free arm is then no dead end.
fn swaps_into(places: &[Vec<usize>], rs: &RobotState, arms: usize, t: usize) -> bool {
    rs.arms[..arms].iter().any(|x| x.full() && places.get(x.step as usize + 1).is_some_and(|ms| ms.contains(&t)))
}

/// Lookahead's residency rule: a wafer may be taken towards step `k`
/// whose modules have residency limits only when every wafer at step `k`
/// or on its way there (this one included) will find a module of step
/// `k + 1` empty or done before it finishes; else it would wait for one
/// past its limit. Always true for steps without limits and before the
/// load port.
fn drainable(env: &Env, k: u32) -> bool {
    let p = env.program();
    let s = env.state();
    let Some(group) = p.recipe.get((k as usize).wrapping_sub(1)) else { return true };
    if !group.iter().any(|m| p.module(*m).residency.is_some()) {
        return true;
    }
    let Some(next) = p.recipe.get(k as usize) else { return true };
    if next.contains(&p.loadport) {
        return true;
    }
    let process = group.iter().map(|m| p.module(*m).process_time).fold(f64::INFINITY, f64::min);
    let in_group = group.iter().filter(|m| s.module(**m).slot.full() && s.module(**m).slot.step == k).count();
    let on_arms = s.robots.iter().flat_map(|r| r.arms.iter()).filter(|a| a.full() && (a.step == k || a.step + 1 == k));
    let ahead = in_group + on_arms.count() + 1;
    let slots = next.iter().filter(|n| !s.module(**n).slot.full() || s.module(**n).remaining < process).count();
    ahead <= slots
}

/// Whether the residency rule admits action `a` of the current robot: a
/// pick (not from a limited module) towards a limited step that could not
/// be drained in time is refused ([`drainable`]); everything else passes.
/// Lookahead and the rollout planner's candidates use it.
pub(crate) fn residency_admits(env: &Env, a: usize) -> bool {
    let p = env.program();
    let act = &p.actions[a];
    match act.target {
        Some(t) if act.command == Command::Pick && p.module(t).residency.is_none() => {
            drainable(env, env.state().pick_step(p, t) + 1)
        }
        _ => true,
    }
}

/// True when some wafer in a module or on an arm is at `step`.
fn wafer_at_step(env: &Env, step: u32) -> bool {
    let s = env.state();
    let lp = env.program().loadport.index();
    s.modules.iter().enumerate().any(|(m, ms)| m != lp && ms.slot.full() && ms.slot.step == step)
        || s.robots.iter().any(|r| r.arms.iter().any(|a| a.full() && a.step == step))
}

/// ctool's rule-based scheduler. For the current robot, if it is idle:
///
/// 1. place a held wafer if it can (the most downstream step first), but not
///    an upstream wafer into a re-entrant module while a wafer that needs
///    its later step is waiting anywhere (the hold-back);
/// 2. otherwise pick (a new wafer only while the tool holds fewer than the
///    wafer limit, on tools with re-entrant modules), the most downstream wafer first, but only a wafer the
///    robot can get rid of: it either keeps a free arm after the pick, or the
///    wafer's next step has a module this robot can place into that is free
///    now (a robot never fills its last arm with a wafer it cannot deliver),
///    or it swaps: another arm holds a wafer for the module it empties;
/// 3. ties go to the nearest module; no moves, no prediction;
/// 4. otherwise no-op; but when nothing at all is running (every robot and
///    module idle), the best action the masks allow, rules aside.
///
/// Under synthesised masks (`deadlock auto`) the hold-back and the wafer
/// limit are off: they only keep out of deadlocks, which those masks prevent.
#[derive(Clone, Debug)]
pub struct Greedy {
    /// Per robot: modules it can place into, per step.
    places: Vec<Vec<Vec<usize>>>,
    /// Most wafers in the tool (modules and arms) before a new one may
    /// leave the load port.
    wip_cap: u32,
}

impl Greedy {
    /// Prepares the rules for a program.
    pub fn new(p: &Program) -> Self {
        let k = p.recipe.len() + 2;
        let mut places = vec![vec![Vec::new(); k]; p.robots.len()];
        for a in &p.actions {
            if let (Command::Place, Some(t)) = (a.command, a.target) {
                for &st in &p.modules[t.index()].steps {
                    let v = &mut places[a.robot.index()][st as usize];
                    if !v.contains(&t.index()) {
                        v.push(t.index());
                    }
                }
            }
        }
        // A module that serves several steps (a re-entrant flow) can be
        // taken by an incoming wafer while an outgoing one waits for it; keep
        // one wafer of slack per such module so the flow cannot lock up.
        let lp = p.loadport.index();
        let stations =
            p.modules.iter().enumerate().filter(|(m, _)| *m != lp && !p.modules[*m].steps.is_empty()).count();
        // Re-entrant: two steps of one recipe (a module that serves two
        // wafer types is not).
        let reentrant = |steps: &[u32]| {
            steps.iter().enumerate().any(|(i, &a)| steps[i + 1..].iter().any(|&b| p.step_type(a) == p.step_type(b)))
        };
        let shared = p.modules.iter().enumerate().filter(|(m, md)| *m != lp && reentrant(&md.steps)).count();
        let wip_cap = if shared == 0 { u32::MAX } else { (stations - shared).max(1) as u32 };
        Greedy { places, wip_cap }
    }
}

impl Policy for Greedy {
    fn act(&mut self, env: &Env) -> ActionId {
        self.act_with(env, false)
    }
    fn name(&self) -> &str {
        "greedy"
    }
}

impl Greedy {
    /// Greedy's decision, with lookahead's residency rule when `residency`.
    fn act_with(&mut self, env: &Env, residency: bool) -> ActionId {
        let noop = env.noop();
        if env.state().robot(env.current_robot()).remaining > 0.0 {
            return noop;
        }
        // The wafer limit and the re-entrant hold-back exist to keep out of
        // deadlocks that deadlock patterns do not prevent; synthesised masks
        // (`deadlock auto`) prevent every one, so there only the last-arm
        // rule stays (a pick into a dead end blocks the arm: throughput).
        let auto = env.program().masks.supervisor.is_some();
        let rules = Rules { wip_cap: !auto, hold_back: !auto, last_arm: true, residency };
        // When the rules leave nothing and the tool is frozen (no robot and
        // no module busy), waiting changes nothing ever: take the best
        // action the masks allow. Masks that keep every state live always
        // leave one for some robot.
        self.choose(env, rules)
            .or_else(|| if frozen(env) { self.choose(env, Rules::NONE) } else { None })
            .unwrap_or(noop)
    }
}

/// Which of greedy's own rules apply (see [`Greedy`]).
#[derive(Clone, Copy, Debug)]
struct Rules {
    /// No new wafer while the tool holds `wip_cap` wafers.
    wip_cap: bool,
    /// No upstream wafer into a re-entrant module a later wafer waits for.
    hold_back: bool,
    /// No pick with the last free arm of a wafer that cannot be delivered.
    last_arm: bool,
    /// Residency limits (lookahead): finished wafers of limited modules are
    /// picked first, and no wafer is taken towards a limited step that
    /// could not be drained in time ([`drainable`]).
    residency: bool,
}

impl Rules {
    /// The masks alone.
    const NONE: Rules = Rules { wip_cap: false, hold_back: false, last_arm: false, residency: false };
}

/// Nothing runs: every robot idle, no module processing or pumping.
fn frozen(env: &Env) -> bool {
    let s = env.state();
    s.robots.iter().all(|r| r.remaining == 0.0) && s.modules.iter().all(|m| m.remaining == 0.0)
}

impl Greedy {
    /// The best action of the current robot that the masks and `rules` allow.
    fn choose(&self, env: &Env, rules: Rules) -> Option<ActionId> {
        let p = env.program();
        let r = env.current_robot();
        let range = p.robot_actions(r);
        let rs = env.state().robot(r);
        let mask = env.mask();
        let arms = p.robot(r).arms as usize;
        let held = rs.arms[..arms].iter().filter(|s| s.full()).count();
        let mut best: Option<(i64, f64, usize)> = None; // (priority, distance, action)
        for a in range.clone() {
            if !mask[a] {
                continue;
            }
            let act = &p.actions[a];
            let Some(t) = act.target else { continue };
            let t = t.index();
            let d = ctool_program::distance(rs.pos, p.modules[t].position);
            let prio = match act.command {
                Command::Place => {
                    let w = rs.arms[(act.arm - 1) as usize].step;
                    // A re-entrant module is kept for the wafers that come
                    // back to it: no upstream wafer goes in while a wafer
                    // that needs its later step is waiting anywhere.
                    let ty = p.step_type(w + 1);
                    let later = p.modules[t]
                        .steps
                        .iter()
                        .any(|&j| j > w + 1 && p.step_type(j) == ty && wafer_at_step(env, j - 1));
                    if later && rules.hold_back {
                        continue;
                    }
                    1000 + w as i64
                }
                Command::Pick => {
                    if t == p.loadport.index() && rules.wip_cap && env.state().in_tool(p) >= self.wip_cap {
                        continue;
                    }
                    let w = env.state().pick_step(p, ModuleId::from_index(t));
                    let limited = rules.residency && p.modules[t].residency.is_some();
                    if rules.residency && !residency_admits(env, a) {
                        continue;
                    }
                    let keeps_free_arm = held + 1 < arms;
                    let deliverable = self.places[r.index()]
                        .get(w as usize + 1)
                        .is_some_and(|ms| ms.iter().any(|&n| n != t && free_for(env, n, r)));
                    if rules.last_arm
                        && !keeps_free_arm
                        && !deliverable
                        && !swaps_into(&self.places[r.index()], rs, arms, t)
                    {
                        continue;
                    }
                    // A waiting wafer of a limited module before any other.
                    w as i64 + if limited { 500 } else { 0 }
                }
                _ => continue,
            };
            // Places: the nearest first (a swap puts the held wafer into the
            // module just emptied), downstream on ties; picks: downstream
            // first, nearest on ties.
            let better = match best {
                None => true,
                Some((bp, bd, _)) => {
                    let (place, bplace) = (prio >= 1000, bp >= 1000);
                    if place != bplace {
                        place
                    } else if place {
                        d < bd - 1e-9 || ((d - bd).abs() <= 1e-9 && prio > bp)
                    } else {
                        prio > bp || (prio == bp && d < bd)
                    }
                }
            };
            if better {
                best = Some((prio, d, a));
            }
        }
        best.map(|b| ActionId::from_index(b.2))
    }
}

/// One move `k -> k + 1` a robot makes: the modules it picks from at step k
/// and places into at step k + 1.
#[derive(Clone, Debug)]
struct Transfer {
    from_step: u32,
    from: Vec<usize>,
    to: Vec<usize>,
    from_loadport: bool,
    to_loadport: bool,
}

/// The reference's Env B heuristic (semantics §9.2), generalised through
/// robot roles: every robot moves wafers in pairs (pick arm 1, pick arm 2,
/// place arm 1, place arm 2), FIFO (smallest wafer ID) from its sources,
/// into the first free destination in declaration order, never moving.
/// A robot with one transfer starts a pair whenever one source wafer is
/// ready; a robot with several starts one only when two source wafers are
/// ready (the load port: one) and two destinations are free (the load port
/// always is), trying its transfers upstream first when it serves the load
/// port (the indexer: loading before unloading) and downstream first
/// otherwise (floor robots: empty the last stage first).
#[derive(Clone, Debug)]
pub struct PaperTrack {
    transfers: Vec<Vec<Transfer>>,
    /// Action lookup: (robot, command, arm, target) -> action.
    lookup: std::collections::BTreeMap<(usize, u8, u32, usize), usize>,
    masked: u64,
}

impl PaperTrack {
    /// Derives the roles from a program.
    pub fn new(p: &Program) -> Self {
        let lp = p.loadport.index();
        let k_max = p.recipe.len() as u32;
        let mut transfers = Vec::new();
        let mut lookup = std::collections::BTreeMap::new();
        for (r, _) in p.robots.iter().enumerate() {
            let mut picks: Vec<usize> = Vec::new();
            let mut places: Vec<usize> = Vec::new();
            for a in p.robot_actions(RobotId::from_index(r)) {
                let act = &p.actions[a];
                let code = match act.command {
                    Command::Pick => 1,
                    Command::Place => 2,
                    _ => continue,
                };
                let t = act.target.expect("target").index();
                lookup.entry((r, code, act.arm, t)).or_insert(a);
                let v = if code == 1 { &mut picks } else { &mut places };
                if !v.contains(&t) {
                    v.push(t);
                }
            }
            let mut list = Vec::new();
            for k in 1..k_max {
                let from: Vec<usize> = picks
                    .iter()
                    .copied()
                    .filter(|&m| if m == lp { p.is_first_step(k) } else { p.modules[m].steps.contains(&k) })
                    .collect();
                let to: Vec<usize> =
                    places.iter().copied().filter(|&m| p.modules[m].steps.contains(&(k + 1))).collect();
                if !from.is_empty() && !to.is_empty() {
                    list.push(Transfer {
                        from_step: k,
                        from_loadport: from.contains(&lp),
                        to_loadport: to.contains(&lp),
                        from,
                        to,
                    });
                }
            }
            transfers.push(list);
        }
        PaperTrack { transfers, lookup, masked: 0 }
    }

    /// Whether the rule set fits the tool: it moves wafers in pairs, so every
    /// robot with a transfer needs two arms, and every recipe transition must
    /// be some robot's transfer. `Err` says what does not fit.
    pub fn fits(p: &Program) -> Result<(), String> {
        if !p.types.is_empty() {
            return Err("its rules are written for one recipe, and this tool has wafer types".into());
        }
        let rules = PaperTrack::new(p);
        for (r, ts) in rules.transfers.iter().enumerate() {
            if !ts.is_empty() && p.robots[r].arms < 2 {
                return Err(format!(
                    "it moves wafers in pairs, but robot `{}` has {} arm",
                    p.robots[r].name, p.robots[r].arms
                ));
            }
        }
        for k in 1..p.recipe.len() as u32 {
            if !rules.transfers.iter().flatten().any(|t| t.from_step == k) {
                return Err(format!("no robot has a transfer from recipe step {k} to step {}", k + 1));
            }
        }
        Ok(())
    }

    /// How many chosen actions were masked and replaced by a no-op.
    pub fn masked(&self) -> u64 {
        self.masked
    }

    fn oldest_ready(env: &Env, group: &[usize]) -> Option<usize> {
        let s = env.state();
        let lp = (env.program().loadport).index();
        let mut best: Option<(u32, usize)> = None;
        for &m in group {
            if !ready_to_pick(env, m) {
                continue;
            }
            let id = if m == lp { env.program().wafers - s.before + 1 } else { s.modules[m].slot.wafer };
            if best.is_none_or(|(b, _)| id < b) {
                best = Some((id, m));
            }
        }
        best.map(|b| b.1)
    }

    fn first_free(env: &Env, group: &[usize]) -> Option<usize> {
        group.iter().copied().find(|&m| ready_to_place(env, m))
    }
}

impl Policy for PaperTrack {
    fn act(&mut self, env: &Env) -> ActionId {
        let r = env.current_robot().index();
        let noop = env.noop();
        let rs = &env.state().robots[r];
        if rs.remaining > 0.0 {
            return noop;
        }
        let ts = &self.transfers[r];
        let held: Vec<usize> = (0..2).filter(|&i| rs.arms[i].full()).collect();
        let pick = |arm: u32, m: usize| self.lookup.get(&(r, 1, arm, m)).copied();
        let place = |arm: u32, m: usize| self.lookup.get(&(r, 2, arm, m)).copied();
        let choice: Option<usize> = match held.len() {
            0 => {
                if ts.len() == 1 {
                    Self::oldest_ready(env, &ts[0].from).and_then(|m| pick(1, m))
                } else {
                    let indexer = ts.iter().any(|t| t.from_loadport || t.to_loadport);
                    let order: Vec<&Transfer> = if indexer { ts.iter().collect() } else { ts.iter().rev().collect() };
                    let mut c = None;
                    for t in order {
                        let ready = t.from.iter().filter(|&&m| ready_to_pick(env, m)).count();
                        let free = t.to.iter().filter(|&&m| ready_to_place(env, m)).count();
                        let src_ok = if t.from_loadport { ready >= 1 } else { ready >= 2 };
                        let dst_ok = t.to_loadport || free >= 2;
                        if src_ok && dst_ok {
                            c = Self::oldest_ready(env, &t.from).and_then(|m| pick(1, m));
                            break;
                        }
                    }
                    c
                }
            }
            1 => {
                let w = rs.arms[held[0]].step;
                match ts.iter().find(|t| t.from_step == w) {
                    None => None,
                    Some(t) => match rs.last_pick_place {
                        Some(Command::Pick) => Self::oldest_ready(env, &t.from).and_then(|m| pick(2, m)),
                        Some(Command::Place) => Self::first_free(env, &t.to).and_then(|m| place(2, m)),
                        _ => None,
                    },
                }
            }
            _ => {
                let w = rs.arms[0].step;
                ts.iter()
                    .find(|t| t.from_step == w)
                    .and_then(|t| Self::first_free(env, &t.to))
                    .and_then(|m| place(1, m))
            }
        };
        match choice {
            Some(a) if env.mask()[a] => ActionId::from_index(a),
            Some(_) => {
                self.masked += 1;
                noop
            }
            None => noop,
        }
    }
    fn name(&self) -> &str {
        "paper-track"
    }
}

/// [`Greedy`] plus pre-positioning: when greedy would wait, an idle robot
/// moves to where it will be needed next, the module whose processing ends
/// first among those it will pick from (a wafer it could deliver) or, when
/// it holds a wafer, the busy destination that frees first. This is ctool's
/// own stronger heuristic (it predicts, which the paper's rule does not).
#[derive(Clone, Debug)]
pub struct Lookahead {
    greedy: Greedy,
}

impl Lookahead {
    /// Prepares the rules for a program.
    pub fn new(p: &Program) -> Self {
        Lookahead { greedy: Greedy::new(p) }
    }
}

impl Policy for Lookahead {
    fn act(&mut self, env: &Env) -> ActionId {
        let a = self.greedy.act_with(env, true);
        let p = env.program();
        if p.action(a).command != Command::NoOp {
            return a;
        }
        let r = env.current_robot();
        let s = env.state();
        let rs = s.robot(r);
        if rs.remaining > 0.0 {
            return a;
        }
        let mask = env.mask();
        let arms = p.robot(r).arms as usize;
        let held = rs.arms[..arms].iter().filter(|x| x.full()).count();
        // (remaining time, action) of the best move.
        let mut best: Option<(f64, usize)> = None;
        for m_act in p.robot_actions(r) {
            let act = &p.actions[m_act];
            if act.command != Command::Move || !mask[m_act] {
                continue;
            }
            let t = act.target.expect("moves have targets").index();
            let ms = &s.modules[t];
            if ms.remaining <= 0.0 || t == p.loadport.index() {
                continue;
            }
            let useful = if ms.slot.full() {
                // A wafer being processed that this robot will pick.
                let can_pick = p.robot_actions(r).any(|x| {
                    let pa = &p.actions[x];
                    pa.command == Command::Pick && pa.target == Some(ModuleId::from_index(t))
                });
                let w = ms.slot.step as usize;
                let deliverable =
                    self.greedy.places[r.index()].get(w + 1).is_some_and(|d| d.iter().any(|&n| free_for(env, n, r)));
                let swap = swaps_into(&self.greedy.places[r.index()], rs, arms, t);
                can_pick && (held + 1 < arms || deliverable || swap) && held < arms
            } else {
                // An airlock pumping back that a held wafer is waiting for.
                held > 0
                    && rs.arms[..arms].iter().any(|x| x.full() && p.modules[t].steps.contains(&(x.step + 1)))
                    && p.robot_actions(r).any(|x| {
                        p.actions[x].command == Command::Place && p.actions[x].target == Some(ModuleId::from_index(t))
                    })
            };
            if useful && best.is_none_or(|(b, _)| ms.remaining < b) {
                best = Some((ms.remaining, m_act));
            }
        }
        match best {
            Some((_, mv)) => {
                let t = (p.actions[mv].target.expect("target")).index();
                if rs.pos == p.modules[t].position {
                    a
                } else {
                    ActionId::from_index(mv)
                }
            }
            None => a,
        }
    }
    fn name(&self) -> &str {
        "lookahead"
    }
}
