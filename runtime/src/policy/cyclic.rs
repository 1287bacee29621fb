//! A cyclic scheduler for tools of single-arm robots: the 1-unit cycles of
//! the robotic-cell literature (Sethi et al.; Dawande et al.), chosen by
//! simulation.
//!
//! A robot's **transfers** are the recipe steps it moves wafers between: a
//! pick of a wafer at step `w` and its place into a module of step `w + 1`.
//! A **cyclic order** is a sequence of the robot's transfers that it
//! repeats: it makes transfer after transfer in that order, waiting (at the
//! module, pre-positioned) for a wafer that is still processing. On a
//! single-arm robot the order decides everything the greedy rules get
//! wrong: which chamber idles through the exchange and which empty moves
//! the robot makes. A transfer with no wafer at its step (the start of an
//! empty tool, the end of the lot) or whose pick the masks forbid is
//! skipped, so every order runs from any state.
//!
//! * **Choice of the order.** At the first decision of an episode,
//!   [`Cyclic`] simulates every combination of the robots' orders (each
//!   robot's `(n - 1)!` cyclic orders of its `n` transfers) for `horizon`
//!   seconds from the episode's present state, event-driven, with a fresh
//!   generator of its own (seeded by its seed; it never sees the episode's
//!   future draws), and keeps the combination that completes the most
//!   wafers (ties: the first in a fixed enumeration). The simulations run in
//!   parallel and are reduced in order, so the choice does not depend on
//!   the thread count.
//! * **Within a transfer.** Picks take the oldest wafer (FIFO over parallel
//!   chambers), and only a wafer that a module of the next step can take
//!   now (a single arm holding one could only wait, for a module being
//!   cleaned say, while the rest of the tool starves); places go into the
//!   nearest free module of the next step.
//! * **Never stuck.** When the order leaves the robot nothing to do and the
//!   whole tool is frozen, it takes greedy's action.
//!
//! Options, as a policy name: `cyclic` or `cyclic:h=900,seed=0`.

use super::{Greedy, Policy};
use crate::env::Env;
use ctool_program::{ActionId, Command, Program, RobotId};
use rayon::prelude::*;

/// The most order combinations [`Cyclic`] simulates.
pub const MAX_ORDERS: usize = 720;

/// The most decisions one candidate's simulation takes.
const MAX_DECISIONS: u64 = 2_000_000;

/// The scheduler's options.
#[derive(Clone, Debug, PartialEq)]
pub struct CyclicOptions {
    /// Simulated seconds each candidate order runs.
    pub horizon: f64,
    /// Seed of its own generator.
    pub seed: u64,
}

impl CyclicOptions {
    /// Parses `cyclic` or `cyclic:h=SECONDS,seed=SEED` (defaults: 900 s,
    /// seed `seed`).
    pub fn parse(name: &str, seed: u64) -> Result<CyclicOptions, String> {
        let rest = match name.strip_prefix("cyclic") {
            Some("") => "",
            Some(r) => r.strip_prefix(':').ok_or("not a cyclic scheduler name (`cyclic` or `cyclic:h=900`)")?,
            None => return Err("not a cyclic scheduler name (`cyclic` or `cyclic:h=900`)".into()),
        };
        let mut o = CyclicOptions { horizon: 900.0, seed };
        for item in rest.split(',').filter(|s| !s.is_empty()) {
            let (key, value) = item.split_once('=').unwrap_or((item, ""));
            match key {
                "h" | "horizon" => {
                    o.horizon = value.parse().ok().filter(|h: &f64| *h > 0.0 && h.is_finite()).ok_or_else(|| {
                        format!("bad cyclic option `h={value}`: the search length is a number of simulated seconds > 0")
                    })?
                }
                "seed" => {
                    o.seed = value
                        .parse()
                        .map_err(|_| format!("bad cyclic option `seed={value}`: the seed is an unsigned integer"))?
                }
                _ => return Err(format!("unknown cyclic option `{key}` (known: h, seed)")),
            }
        }
        Ok(o)
    }
}

/// One robot's part: its transfers, the actions it takes them with, its
/// candidate orders and where it is in the chosen one.
#[derive(Clone, Debug)]
struct RobotPlan {
    /// Its transfers (the step of the wafer picked), ascending.
    transfers: Vec<u32>,
    /// Per module: its pick, place and move action (arm 1).
    pick: Vec<Option<usize>>,
    place: Vec<Option<usize>>,
    moves: Vec<Option<usize>>,
    /// The chosen order (indices into `transfers`).
    order: Vec<usize>,
    /// The position in `order` of the transfer it is making or waiting for.
    next: usize,
}

/// The cyclic scheduler (see the module docs).
#[derive(Clone, Debug)]
pub struct Cyclic {
    opts: CyclicOptions,
    plans: Vec<RobotPlan>,
    /// Every robot's candidate orders (each starts with its first transfer).
    orders: Vec<Vec<Vec<usize>>>,
    /// The episode's order has been chosen.
    chosen: bool,
    greedy: Greedy,
}

/// Why [`Cyclic`] cannot schedule a program.
pub fn fits(p: &Program) -> Result<(), String> {
    if let Some(r) = p.robots.iter().find(|r| r.arms != 1) {
        return Err(format!("it schedules single-arm robots; `{}` has {} arms", r.name, r.arms));
    }
    let plans = plans(p);
    let mut owners = vec![0usize; p.recipe.len() + 1];
    for pl in &plans {
        for &w in &pl.transfers {
            owners[w as usize] += 1;
        }
    }
    if let Some(w) = (1..p.recipe.len()).find(|&w| !p.is_last_step(w as u32) && owners[w] > 1) {
        return Err(format!("step {w}'s wafers can be moved on by {} robots; it needs one per transfer", owners[w]));
    }
    match combinations(&plans) {
        Some(n) if n <= MAX_ORDERS => {}
        Some(n) => {
            return Err(format!(
                "its robots' cyclic orders make {n} combinations, more than the {MAX_ORDERS} it simulates"
            ))
        }
        None => return Err(format!("its robots' cyclic orders are far more than the {MAX_ORDERS} it simulates")),
    }
    Ok(())
}

/// Each robot's transfers and actions.
fn plans(p: &Program) -> Vec<RobotPlan> {
    let n = p.modules.len();
    (0..p.robots.len())
        .map(|r| {
            let mut pl = RobotPlan {
                transfers: Vec::new(),
                pick: vec![None; n],
                place: vec![None; n],
                moves: vec![None; n],
                order: Vec::new(),
                next: 0,
            };
            for a in p.robot_actions(RobotId::from_index(r)) {
                let act = &p.actions[a];
                let (Some(t), 1) = (act.target, act.arm.max(1)) else { continue };
                let slot = match act.command {
                    Command::Pick => &mut pl.pick[t.index()],
                    Command::Place => &mut pl.place[t.index()],
                    Command::Move => &mut pl.moves[t.index()],
                    _ => continue,
                };
                slot.get_or_insert(a);
            }
            for w in 1..p.recipe.len() as u32 {
                if p.is_last_step(w) {
                    continue;
                }
                let picks = p.recipe[w as usize - 1].iter().any(|m| pl.pick[m.index()].is_some());
                let places = p.recipe[w as usize].iter().any(|m| pl.place[m.index()].is_some());
                if picks && places {
                    pl.transfers.push(w);
                }
            }
            pl.order = (0..pl.transfers.len()).collect();
            pl
        })
        .collect()
}

fn factorial(n: usize) -> Option<usize> {
    (1..=n).try_fold(1usize, |a, k| a.checked_mul(k))
}

/// How many order combinations the robots have.
fn combinations(plans: &[RobotPlan]) -> Option<usize> {
    plans.iter().try_fold(1usize, |a, pl| a.checked_mul(factorial(pl.transfers.len().saturating_sub(1))?))
}

/// The cyclic orders of `0..n` that start with 0, in lexicographic order.
fn cyclic_orders(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    let mut rest: Vec<usize> = (1..n).collect();
    loop {
        let mut o = vec![0];
        o.extend(&rest);
        out.push(o);
        // Next permutation of `rest`.
        let Some(i) = (1..rest.len()).rev().find(|&i| rest[i - 1] < rest[i]) else { break };
        let j = (i..rest.len()).rev().find(|&j| rest[j] > rest[i - 1]).expect("a larger element");
        rest.swap(i - 1, j);
        rest[i..].reverse();
    }
    out
}

impl Cyclic {
    /// Prepares the scheduler for a program that [`fits`].
    pub fn new(p: &Program, opts: CyclicOptions) -> Cyclic {
        let plans = plans(p);
        let orders = plans.iter().map(|pl| cyclic_orders(pl.transfers.len())).collect();
        Cyclic { opts, plans, orders, chosen: false, greedy: Greedy::new(p) }
    }

    /// The canonical name: `cyclic:h=900,seed=0`.
    pub fn full_name(&self) -> String {
        format!("cyclic:h={},seed={}", self.opts.horizon, self.opts.seed)
    }

    /// The chosen order of each robot, as the steps of the wafers it picks
    /// (empty before the first decision of an episode).
    pub fn chosen_orders(&self) -> Vec<Vec<u32>> {
        if !self.chosen {
            return Vec::new();
        }
        self.plans.iter().map(|pl| pl.order.iter().map(|&i| pl.transfers[i]).collect()).collect()
    }

    /// The `k`-th combination of the robots' orders (robot 0 varies slowest).
    fn set_combination(&mut self, mut k: usize) {
        for r in (0..self.plans.len()).rev() {
            let n = self.orders[r].len();
            self.plans[r].order = self.orders[r][k % n].clone();
            self.plans[r].next = 0;
            k /= n;
        }
    }

    /// Simulates every combination from `env`'s present state and keeps the
    /// best.
    fn choose(&mut self, env: &Env) {
        self.chosen = true;
        let total = combinations(&self.plans).unwrap_or(1).max(1);
        if total == 1 {
            self.set_combination(0);
            return;
        }
        let mut cfg = env.config().clone();
        cfg.dt = 0.0;
        let snap = env.snapshot();
        let base = match Env::new(env.program().clone(), cfg) {
            Ok(e) => e,
            Err(_) => env.clone(),
        };
        let seed = self.opts.seed;
        let horizon = self.opts.horizon;
        let scores: Vec<(u32, i64)> = (0..total)
            .into_par_iter()
            .map(|k| {
                let mut e = base.clone();
                e.set_recording(false);
                e.restore(&snap).expect("a snapshot of the same tool");
                e.reseed_noise_per_module(seed ^ 0x6379_636c_6963);
                let mut me = self.clone();
                me.chosen = true;
                me.set_combination(k);
                let t_end = e.time() + horizon;
                // A budget of decisions besides the simulated time: an
                // event-driven clock could stand still on a frozen tool.
                let mut budget = MAX_DECISIONS;
                while !e.ended() && e.time() < t_end && budget > 0 {
                    let a = me.decide(&e);
                    e.step(a);
                    budget -= 1;
                }
                let done = e.done_count();
                // The potential breaks ties between equal counts, in
                // millionths of a wafer so the comparison is exact.
                let dv = e.program().progress.done_value;
                let partial = if dv > 0.0 { (e.potential() / dv * 1e6) as i64 } else { 0 };
                (done, partial)
            })
            .collect();
        let best = (0..total).fold(0, |b, k| if scores[k] > scores[b] { k } else { b });
        self.set_combination(best);
    }

    /// The order's action for the current robot.
    fn decide(&mut self, env: &Env) -> ActionId {
        let noop = env.noop();
        let p = env.program();
        let s = env.state();
        let r = env.current_robot();
        let rs = s.robot(r);
        if rs.remaining > 0.0 {
            return noop;
        }
        let mask = env.mask();
        let pl = &mut self.plans[r.index()];
        let n = pl.order.len();
        let mut choice = None;
        if rs.arms[0].full() {
            // Place the held wafer into the nearest free module of its next step.
            let w = rs.arms[0].step as usize;
            let mut best: Option<(f64, usize)> = None;
            for m in p.recipe.get(w).into_iter().flatten() {
                let Some(a) = pl.place[m.index()].filter(|&a| mask[a]) else { continue };
                let d = ctool_program::distance(rs.pos, p.modules[m.index()].position);
                if best.is_none_or(|(bd, _)| d < bd - 1e-9) {
                    best = Some((d, a));
                }
            }
            if let Some((_, a)) = best {
                if let Some(i) = pl.order.iter().position(|&i| pl.transfers[i] == w as u32) {
                    pl.next = (i + 1) % n.max(1);
                }
                choice = Some(a);
            }
        } else {
            for i in 0..n {
                let at = (pl.next + i) % n;
                let w = pl.transfers[pl.order[at]];
                let from = &p.recipe[w as usize - 1];
                // The oldest finished wafer of step w it may pick now.
                let mut pick: Option<(u32, usize)> = None;
                // The module whose step-w wafer finishes first.
                let mut wait: Option<(f64, usize)> = None;
                for &m in from {
                    let Some(a) = pl.pick[m.index()] else { continue };
                    if m == p.loadport {
                        if mask[a] && s.pick_step(p, m) == w {
                            pick = pick.or(Some((0, a)));
                        }
                        continue;
                    }
                    let ms = s.module(m);
                    if !ms.slot.full() || ms.slot.step != w {
                        continue;
                    }
                    if mask[a] {
                        if pick.is_none_or(|(id, _)| ms.slot.wafer < id) {
                            pick = Some((ms.slot.wafer, a));
                        }
                    } else if ms.remaining > 0.0 && wait.is_none_or(|(t, _)| ms.remaining < t) {
                        wait = Some((ms.remaining, m.index()));
                    }
                }
                // Never a wafer it cannot put down at once: a single arm
                // holding it could only wait (for a module being cleaned,
                // say) while the rest of the tool starves.
                let deliverable = p
                    .recipe
                    .get(w as usize)
                    .is_some_and(|to| to.iter().any(|&m| pl.place[m.index()].is_some() && s.ready_to_place(p, m)));
                if let Some((_, a)) = pick.filter(|_| deliverable) {
                    pl.next = at;
                    choice = Some(a);
                    break;
                }
                // Wait for a wafer still processing only while its step's
                // modules are all taken: a step with a free module fills
                // first (how a cycle reaches its work in process from an
                // empty tool).
                let taken = from.iter().all(|&m| m != p.loadport && !s.ready_to_place(p, m));
                if let Some((_, m)) = wait.filter(|_| taken) {
                    pl.next = at;
                    let there = rs.pos == p.modules[m].position;
                    choice = pl.moves[m].filter(|&a| mask[a] && !there).or(Some(noop.index()));
                    break;
                }
            }
        }
        match choice {
            Some(a) if a != noop.index() => ActionId::from_index(a),
            _ if super::frozen(env) => self.greedy.act(env),
            _ => noop,
        }
    }
}

impl Policy for Cyclic {
    fn act(&mut self, env: &Env) -> ActionId {
        if !self.chosen {
            self.choose(env);
        }
        self.decide(env)
    }
    fn reset(&mut self, _seed: u64) {
        self.chosen = false;
        for pl in &mut self.plans {
            pl.next = 0;
        }
    }
    fn name(&self) -> &str {
        "cyclic"
    }
}

#[cfg(test)]
mod tests {
    use super::cyclic_orders;

    #[test]
    fn cyclic_orders_are_the_permutations_after_the_first() {
        assert_eq!(cyclic_orders(1), vec![vec![0]]);
        assert_eq!(cyclic_orders(3), vec![vec![0, 1, 2], vec![0, 2, 1]]);
        assert_eq!(cyclic_orders(5).len(), 24);
    }
}
