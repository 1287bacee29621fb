//! The throughput bound (docs/analysis.md, "Throughput bound"): a linear
//! program over module and robot time whose optimum no schedule of the
//! simulator can beat, in steady state and within a horizon H.
//!
//! * Module m (not the load port) holds a wafer from the start of its place
//!   handling to the end of its pick: at least `c_m = (1 - v) P_m + 2 h`
//!   per wafer, plus the pump-back `(1 - v) P_m` of an airlock before the
//!   next place may start, and the exchange of a module one single-arm
//!   robot serves alone (it must put the wafer down and fetch the next
//!   one while the module stands empty). Variables `y[m, k]` (wafers of step k through m)
//!   with `sum_m y[m, k] = lambda` and `sum_k c_m y[m, k] <= 1`.
//! * Robot r moving a wafer along transfer edge e (module m at step k to
//!   n at step k + 1) spends one pick and one place handling and the edge's
//!   loaded crossing (divided by its arms: a leg carries at most that
//!   many wafers). Variables `f[e]` with `sum_e f[e] = lambda` per
//!   transfer, the flows into and out of every module step equal to its
//!   `y[m, k]`, and `sum_e w[e] f[e] <= 1` per robot. A single-arm robot
//!   also travels from where it last placed to the pick.
//!
//! The horizon bound prices the same resources with the optimal shadow
//! prices: each resource's work for the wafers finished by H must fit into
//! the window in which it can serve them, and every wafer costs at least
//! the least priced way through the transfer graph (`Paths`; weak duality:
//! the prices are re-checked here, so any non-negative prices give a valid
//! bound).

use crate::model::{ModuleKind, StartState, Tool};
use crate::transfer::{targets, TransferGraph};
use ctool_program::{BoundLine, BoundResource, Command, ThroughputBound};
use good_lp::{
    clarabel, variable, DualValues, Expression, ProblemVariables, Solution, SolutionWithDual, SolverModel, Variable,
};
use std::collections::BTreeMap;

/// Why no bound was computed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BoundError {
    /// The recipe is not `LoadPort -> ... -> LoadPort` with the load port only at its ends.
    #[error("the recipe does not start and end at the load port alone")]
    Shape,
    /// The LP solver failed.
    #[error("the LP solver failed: {0}")]
    Solver(String),
}

const INF: f64 = f64::INFINITY;

/// One transfer edge: from `m` at step `k` to `n` at step `k + 1` by `r`.
#[derive(Clone, Copy, Debug)]
struct Edge {
    m: usize,
    k: u32,
    n: usize,
    r: usize,
}

/// A priced resource: its work per wafer of each step (module: per module
/// step; robot: per transfer) and its window `H - offset + bonus`.
#[derive(Clone, Debug)]
struct Resource {
    name: String,
    /// The module's or robot's index.
    index: usize,
    /// Module resource (else a robot).
    module: bool,
    /// (step or transfer k, work per wafer s, LP variable).
    work: Vec<(u32, f64, Variable)>,
    /// A robot's transfer edges of each work entry (indices into the
    /// edges): one, or every edge of a transfer with more than `MAX_EDGES`.
    edges: Vec<Vec<usize>>,
    /// The window is `H - offset + bonus` (offset: time before and after
    /// in which it cannot serve a wafer that finishes; bonus: the airlock's
    /// last pump-back).
    offset: f64,
    bonus: f64,
}

/// `x` rounded to `digits` significant digits.
fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// A robot's empty approach from its last place at `from` (its start
/// position for `None`) to a pick at `m`: the crossing, or, where it placed
/// into the very module it now picks from (not the load port), the process
/// `pmin` of the wafer it just placed there (a module holds one wafer).
fn approach(tool: &Tool, r: usize, from: Option<usize>, m: usize, pmin: f64) -> f64 {
    let robot = &tool.robots[r];
    let at = tool.modules[m].position;
    match from {
        Some(n) if n == m && m != tool.loadport() => pmin,
        Some(n) => ctool_program::distance(tool.modules[n].position, at) / robot.speed,
        None => ctool_program::distance(robot.position, at) / robot.speed,
    }
}

/// A robot's transfer edges of one transfer beyond which they are priced
/// together, at the cheapest (a transfer between two groups of n chambers
/// has n^2 edges: the LP would grow with the square of the tool).
const MAX_EDGES: usize = 1024;

/// Least priced cost of a wafer's way through the transfer graph: a module
/// step costs its module's price times its work, a leg its robot's price
/// times its work. `tail[(m, k)]`: the least cost from a wafer at module m
/// at step k (that step not counted) to its return.
struct Paths {
    tail: BTreeMap<(usize, u32), f64>,
}

/// A robot work entry as a leg of the ways: (transfer, pick modules, place
/// modules, resource, work per wafer), every pair of modules joined.
type Leg = (u32, Vec<usize>, Vec<usize>, usize, f64);

/// The legs of the robots' work entries.
fn legs(res: &[Resource], edges: &[Edge]) -> Vec<Leg> {
    let mut legs = Vec::new();
    for (i, r) in res.iter().enumerate().filter(|(_, r)| !r.module) {
        for (es, &(k, w, _)) in r.edges.iter().zip(&r.work) {
            let from = dedup(es.iter().map(|&e| edges[e].m));
            let to = dedup(es.iter().map(|&e| edges[e].n));
            legs.push((k, from, to, i, w));
        }
    }
    legs
}

impl Paths {
    fn new(res: &[Resource], legs: &[Leg], y: &[f64], segments: &[(u32, u32)], lp: usize) -> Paths {
        let mut node: BTreeMap<(usize, u32), f64> = BTreeMap::new();
        for (i, r) in res.iter().enumerate().filter(|(_, r)| r.module) {
            for &(k, c, _) in &r.work {
                let x = node.entry((r.index, k)).or_insert(INF);
                *x = x.min(y[i] * c);
            }
        }
        // Per transfer: its legs and their priced costs.
        let mut arcs: BTreeMap<u32, Vec<(&Leg, f64)>> = BTreeMap::new();
        for leg in legs {
            arcs.entry(leg.0).or_default().push((leg, y[leg.3] * leg.4));
        }
        let mut tail: BTreeMap<(usize, u32), f64> = BTreeMap::new();
        for &(f, l) in segments {
            tail.insert((lp, l), 0.0);
            for k in (f..l).rev() {
                for &((_, from, to, _, _), c) in arcs.get(&k).map_or(&[][..], |v| v) {
                    let on = |b: usize| {
                        let here = if k + 1 == l { (b == lp).then_some(0.0) } else { node.get(&(b, k + 1)).copied() };
                        here.zip(tail.get(&(b, k + 1))).map_or(INF, |(x, t)| x + t)
                    };
                    let best = to.iter().map(|&b| on(b)).fold(INF, f64::min);
                    if best.is_finite() {
                        for &a in from {
                            let x = tail.entry((a, k)).or_insert(INF);
                            *x = x.min(c + best);
                        }
                    }
                }
            }
        }
        Paths { tail }
    }

    /// Least cost from a wafer at (m, s) (its own step not counted) to its return.
    fn tail(&self, m: usize, s: u32) -> f64 {
        self.tail.get(&(m, s)).copied().unwrap_or(INF)
    }
}

/// The sorted distinct values.
fn dedup(it: impl Iterator<Item = usize>) -> Vec<usize> {
    it.collect::<std::collections::BTreeSet<_>>().into_iter().collect()
}

/// The exchange at module `m` (docs/analysis.md §9, "The exchange"): when one single-arm
/// robot does every pick from and place into `m`, after it takes a wafer
/// out it must put that wafer down elsewhere (a place), fetch the next one
/// (a pick) and bring it, so `m` stands empty for at least two handlings
/// and three crossings `m -> n -> s -> m`. Over every transfer edge, not
/// only those of finishing wafers: the next wafer need not finish. Zero
/// where another robot or a second arm could bring the next wafer, or
/// where a wafer may go from `m` straight back into `m`.
fn exchange(tool: &Tool, edges: &[Edge], m: usize) -> f64 {
    let out: Vec<&Edge> = edges.iter().filter(|e| e.m == m).collect();
    let into: Vec<&Edge> = edges.iter().filter(|e| e.n == m).collect();
    let Some(r) = out.first().map(|e| e.r) else { return 0.0 };
    if tool.robots[r].arms != 1 || out.iter().chain(&into).any(|e| e.r != r || e.n == e.m) {
        return 0.0;
    }
    let d = |a: usize, b: usize| ctool_program::distance(tool.modules[a].position, tool.modules[b].position);
    let crossing =
        out.iter().flat_map(|o| into.iter().map(move |i| d(m, o.n) + d(o.n, i.m) + d(i.m, m))).fold(INF, f64::min);
    if crossing.is_finite() {
        2.0 * tool.handling + crossing / tool.robots[r].speed
    } else {
        0.0
    }
}

/// The horizon lines of price set `y` for a tool with wafer types
/// (docs/analysis.md §9, "Wafer types"). A wafer of type t costs d_t, the
/// priced work of its steps, and `d = sum_t s_t d_t`. Of the R wafers the
/// load port has released by H, at least `s_t R - e_t` are of type t (e_t:
/// the cycle's largest shortfall of t over any stretch of it), and of those
/// `W_t <= H_t` are still in the tool (the modules with a step of t and the
/// arms of the robots that pick at one; `sum_t W_t` at most what the tool
/// holds). So the M wafers returned satisfy `M d <= capacity + sum_t d_t
/// e_t + max_W sum_t (d_t - d)^+ W_t`; and `M min_t d_t <= capacity`
/// always. The wafers a full start puts into the tool count one each,
/// unpriced.
fn typed_lines(tool: &Tool, label: &str, res: &[Resource], y: &[f64], cost: Vec<f64>, lp: usize) -> Vec<BoundLine> {
    let shares = tool.shares();
    let in_mix: Vec<usize> = (0..cost.len()).filter(|&t| shares[t] > 0.0).collect();
    let mean: f64 = in_mix.iter().map(|&t| shares[t] * cost[t]).sum();
    let least = in_mix.iter().map(|&t| cost[t]).fold(INF, f64::min);
    if !(mean.is_finite() && mean > 0.0) {
        return Vec::new();
    }
    let priced: Vec<(&Resource, f64)> = res.iter().zip(y.iter().copied()).filter(|&(_, p)| p > 0.0).collect();
    let rate = priced.iter().map(|&(_, p)| p).sum::<f64>();
    let window = priced.iter().map(|&(r, p)| p * (r.bonus - r.offset)).sum::<f64>();
    let valid_from = priced.iter().map(|&(r, _)| r.offset - r.bonus).fold(0.0, f64::max);
    // H_t: modules with a step of type t, and the arms of the robots that
    // pick at one; the tool as a whole holds at most `capacity` wafers.
    let holds = |t: &crate::model::WaferType| {
        let of_t = |k: &u32| (t.first..=t.last).contains(k);
        let modules = tool.modules.iter().enumerate().filter(|&(m, md)| m != lp && md.steps.iter().any(of_t)).count();
        let arms: usize = (0..tool.robots.len())
            .filter(|&r| {
                targets(tool, r, Command::Pick).iter().any(|&m| crate::transfer::source_steps(tool, m).iter().any(of_t))
            })
            .map(|r| tool.robots[r].arms as usize)
            .sum();
        (modules + arms) as f64
    };
    let stations = tool.modules.iter().enumerate().filter(|&(m, md)| m != lp && !md.steps.is_empty()).count();
    let capacity = (stations + tool.robots.iter().map(|r| r.arms as usize).sum::<usize>()) as f64;
    let initial = match tool.start {
        StartState::Full => (stations as f64).min(tool.wafers as f64),
        StartState::Empty => 0.0,
    };
    // e_t: over every stretch of the cycle (any start, any length up to
    // its period), the most by which type t falls short of its share.
    let p = tool.mix.len();
    let shortfall = |t: usize| {
        let mut worst = 0.0f64;
        for start in 0..p {
            let mut count = 0.0;
            for n in 1..=p {
                if tool.mix[(start + n - 1) % p] == t {
                    count += 1.0;
                }
                worst = worst.max(shares[t] * n as f64 - count);
            }
        }
        worst
    };
    let mut slack: f64 = in_mix.iter().map(|&t| cost[t] * shortfall(t)).sum();
    // The wafers in the tool, the dearest types first.
    let mut dear: Vec<usize> = in_mix.iter().copied().filter(|&t| cost[t] > mean).collect();
    dear.sort_by(|&a, &b| cost[b].total_cmp(&cost[a]).then(a.cmp(&b)));
    let mut room = capacity;
    for t in dear {
        let w = holds(&tool.types[t]).min(room);
        slack += (cost[t] - mean) * w;
        room -= w;
    }
    let mut lines = vec![BoundLine {
        label: label.to_string(),
        per_second: rate / mean,
        intercept: (window + slack) / mean + initial,
        valid_from_s: valid_from,
        initial: Vec::new(),
    }];
    if least > 0.0 {
        lines.push(BoundLine {
            label: format!("{label}, cheapest type"),
            per_second: rate / least,
            intercept: window / least + initial,
            valid_from_s: valid_from,
            initial: Vec::new(),
        });
    }
    lines
}

/// Computes the bound of a checked tool, with its mean bound when the
/// process times vary.
pub fn compute(tool: &Tool, g: &TransferGraph, src: &str) -> Result<ThroughputBound, BoundError> {
    let mut bound = compute_as(tool, g, src, false)?;
    if tool.variation > 0.0 {
        // The mean of a count never exceeds its largest value
        // (`ThroughputBound::mean_wafers_within` takes the least of both).
        let mut mean = compute_as(tool, g, src, true)?;
        mean.steady_wafers_per_hour = mean.steady_wafers_per_hour.min(bound.steady_wafers_per_hour);
        bound.mean = Some(Box::new(mean));
    }
    Ok(bound)
}

/// The bound, or with `mean` the bound on the expected count (docs/analysis.md
/// §9, "The mean bound"): every module's work per wafer at its mean draws, and its window
/// widened by what the last, unfinished draw can add (Wald's identity). The
/// time offsets stay at the shortest draws, valid for every draw.
fn compute_as(tool: &Tool, g: &TransferGraph, src: &str, mean: bool) -> Result<ThroughputBound, BoundError> {
    let lp = tool.loadport();
    let step = |k: u32| &tool.recipe[(k - 1) as usize].modules;
    let segments = tool.segments();
    let shape_ok = |&(f, l): &(u32, u32)| {
        l > f && step(f) == &vec![lp] && step(l) == &vec![lp] && (f + 1..l).all(|k| !step(k).contains(&lp))
    };
    if !segments.iter().all(shape_ok) {
        return Err(BoundError::Shape);
    }
    // Steps a module serves (each recipe's inner steps) and the transfers
    // k -> k + 1 (every step but each recipe's last); with wafer types each
    // carries its type's share of the wafers.
    let inner: Vec<u32> = segments.iter().flat_map(|&(f, l)| f + 1..l).collect();
    let transfers = tool.transitions();
    let last = |k: u32| tool.is_last_step(k);
    let h = tool.handling;
    let v = tool.variation;
    let pmin = |m: usize| tool.modules[m].process_time * (1.0 - v);
    let gap = |m: usize| if tool.modules[m].kind == ModuleKind::Airlock { pmin(m) } else { 0.0 };
    let airlock = |m: usize| tool.modules[m].kind == ModuleKind::Airlock;
    // `x`: the exchange, the least time the module stands empty between
    // one wafer's pick and the next wafer's place (zero unless one
    // single-arm robot serves it alone; docs/analysis.md §9, "The exchange"). An
    // airlock pumps back meanwhile, so its gap is the larger of both; the
    // mean bound keeps the airlock's pump-back draw alone (a valid, looser
    // term).
    // Cleaning (T after every N-th pick, after the pump-back): the gap
    // after that pick is max(g + T, x) instead of max(g, x) (the robot's
    // exchange runs meanwhile), so each wafer costs 1 / N of the excess
    // and the window gains one excess (n wafers need only floor((n - 1) /
    // N) cleanings). The mean bound's airlock counts T after its pump draw.
    let excess = |m: usize, g: f64, x: f64| {
        tool.modules[m].clean.map_or((0.0, 0.0), |c| {
            let e = ((g + c.time).max(x) - g.max(x)).max(0.0);
            (e / c.every as f64, e)
        })
    };
    let cycle = |m: usize, x: f64| match (mean, airlock(m)) {
        // The airlock's pump-back is a second draw per wafer.
        (true, true) => tool.modules[m].process_time * 2.0 + 2.0 * h + excess(m, 0.0, 0.0).0,
        (true, false) => tool.modules[m].process_time + 2.0 * h + x + excess(m, 0.0, x).0,
        (false, _) => pmin(m) + 2.0 * h + gap(m).max(x) + excess(m, gap(m), x).0,
    };
    // A unit's window gains the last draw's excess over the mean, v P; an
    // airlock's its last pump-back and both draws' excess, (1 + 3 v) P.
    // N wafers need N - 1 exchanges: the window gains one.
    let bonus = |m: usize, x: f64| match (mean, airlock(m)) {
        (true, false) => v * tool.modules[m].process_time + x + excess(m, 0.0, x).1,
        (true, true) => (1.0 + 3.0 * v) * tool.modules[m].process_time + excess(m, 0.0, 0.0).1,
        (false, _) => gap(m).max(x) + excess(m, gap(m), x).1,
    };
    // Steps at which module m may hold a finished wafer at reset: its first
    // step with `start full`; any of its steps with random initial states.
    let full = tool.start == StartState::Full;
    let random = !full && tool.options.random_init_states > 0;
    let init_steps = |m: usize| -> Vec<u32> {
        let steps = tool.modules[m].steps.iter().copied().filter(|&s| !last(s));
        match m != lp {
            true if full => steps.take(1).collect(),
            true if random => steps.collect(),
            _ => Vec::new(),
        }
    };
    let initial = |m: usize| !init_steps(m).is_empty();
    let travel = |e: &Edge| {
        ctool_program::distance(tool.modules[e.m].position, tool.modules[e.n].position) / tool.robots[e.r].speed
    };

    let mut edges = Vec::new();
    for e in g.graph.edge_indices() {
        let (a, b) = g.graph.edge_endpoints(e).expect("edge");
        let ((m, k), (n, _)) = (g.graph[a], g.graph[b]);
        for &r in &g.graph[e] {
            edges.push(Edge { m, k, n, r });
        }
    }
    edges.sort_by_key(|e| (e.k, e.m, e.n, e.r));

    // Earliest pick completion of a wafer at (m, k) and place completion into (n, k).
    let mut pick: BTreeMap<(usize, u32), f64> = BTreeMap::new();
    let mut place: BTreeMap<(usize, u32), f64> = BTreeMap::new();
    for &(f, _) in &segments {
        pick.insert((lp, f), h);
    }
    for &k in &transfers {
        for e in edges.iter().filter(|e| e.k == k) {
            let Some(&t) = pick.get(&(e.m, k)) else { continue };
            let p = place.entry((e.n, k + 1)).or_insert(INF);
            *p = p.min(t + travel(e) + h);
        }
        if !last(k + 1) {
            for &n in step(k + 1) {
                let mut t = place.get(&(n, k + 1)).map_or(INF, |&p| p + pmin(n) + h);
                if init_steps(n).contains(&(k + 1)) {
                    t = t.min(h);
                }
                if t.is_finite() {
                    pick.insert((n, k + 1), t);
                }
            }
        }
    }
    let first_done = segments.iter().map(|&(_, l)| place.get(&(lp, l)).copied().unwrap_or(INF)).fold(INF, f64::min);
    // Least time from a pick completion at (m, k) / place completion into (n, k) to the finish.
    let mut after_pick: BTreeMap<(usize, u32), f64> = BTreeMap::new();
    let mut after_place: BTreeMap<(usize, u32), f64> = BTreeMap::new();
    for &(_, l) in &segments {
        after_place.insert((lp, l), 0.0);
    }
    for &k in transfers.iter().rev() {
        for e in edges.iter().filter(|e| e.k == k) {
            let Some(&t) = after_place.get(&(e.n, k + 1)) else { continue };
            let p = after_pick.entry((e.m, k)).or_insert(INF);
            *p = p.min(travel(e) + h + t);
        }
        if !tool.is_first_step(k) {
            for &m in step(k) {
                if let Some(&t) = after_pick.get(&(m, k)) {
                    after_place.insert((m, k), pmin(m) + h + t);
                }
            }
        }
    }
    // A finished wafer only uses edges between nodes it can reach and finish from.
    let usable = |e: &Edge| pick.contains_key(&(e.m, e.k)) && after_place.contains_key(&(e.n, e.k + 1));
    let exchanges: Vec<f64> = (0..tool.modules.len()).map(|m| exchange(tool, &edges, m)).collect();
    let edges: Vec<Edge> = edges.into_iter().filter(usable).collect();

    let mut vars = ProblemVariables::new();
    let lambda = vars.add(variable().min(0.0).max(1000.0));
    let mut res: Vec<Resource> = Vec::new();
    // Modules.
    for (m, module) in tool.modules.iter().enumerate() {
        if m == lp {
            continue;
        }
        let steps: Vec<u32> = module
            .steps
            .iter()
            .copied()
            .filter(|&k| place.get(&(m, k)).is_some_and(|t| t.is_finite()) && after_pick.contains_key(&(m, k)))
            .collect();
        if steps.is_empty() {
            continue;
        }
        let start = steps.iter().map(|&k| place[&(m, k)] - h).fold(if initial(m) { 0.0 } else { INF }, f64::min);
        let end = steps.iter().map(|&k| after_pick[&(m, k)]).fold(INF, f64::min);
        let x = exchanges[m];
        let work = steps.iter().map(|&k| (k, cycle(m, x), vars.add(variable().min(0.0)))).collect();
        res.push(Resource {
            name: module.name.clone(),
            index: m,
            module: true,
            work,
            edges: Vec::new(),
            offset: start.max(0.0) + end,
            bonus: bonus(m, x),
        });
    }
    // Robots: one variable per transfer edge (its wafers per second), so the
    // flows into and out of every module step balance and each leg is priced
    // at its own crossing.
    for (r, robot) in tool.robots.iter().enumerate() {
        let mine: Vec<usize> = (0..edges.len()).filter(|&i| edges[i].r == r).collect();
        if mine.is_empty() {
            continue;
        }
        let single = robot.arms == 1;
        let places = targets(tool, r, Command::Place);
        let gap = |n: Option<usize>, m: usize| approach(tool, r, n, m, pmin(m));
        // The least approach to a pick at m: from any place it can make, or its start.
        let mut least: BTreeMap<usize, f64> = BTreeMap::new();
        for &i in &mine {
            let m = edges[i].m;
            least.entry(m).or_insert_with(|| {
                places.iter().map(|&n| Some(n)).chain([None]).map(|n| gap(n, m)).fold(INF, f64::min)
            });
        }
        let cost = |e: &Edge| {
            // A single-arm robot alternates pick and place, so before every
            // pick it comes from its last place.
            let empty = if single { least[&e.m] } else { 0.0 };
            2.0 * h + travel(e) / robot.arms.max(1) as f64 + empty
        };
        let (mut work, mut entries) = (Vec::new(), Vec::new());
        let (mut start, mut end) = (INF, INF);
        for &k in &transfers {
            let ek: Vec<usize> = mine.iter().copied().filter(|&i| edges[i].k == k).collect();
            if ek.len() > MAX_EDGES {
                let w = ek.iter().map(|&i| cost(&edges[i])).fold(INF, f64::min);
                work.push((k, w, vars.add(variable().min(0.0))));
                entries.push(ek.clone());
            } else {
                for &i in &ek {
                    work.push((k, cost(&edges[i]), vars.add(variable().min(0.0))));
                    entries.push(vec![i]);
                }
            }
            for &i in &ek {
                let e = &edges[i];
                start = start.min(pick[&(e.m, e.k)] - h);
                end = end.min(after_place[&(e.n, e.k + 1)]);
            }
        }
        let start = if single { 0.0 } else { start.max(0.0) };
        res.push(Resource {
            name: robot.name.clone(),
            index: r,
            module: false,
            work,
            edges: entries,
            offset: start + end,
            bonus: 0.0,
        });
    }

    // The steady-state LP.
    let mut model = vars.maximise(lambda).using(clarabel);
    model.settings().verbose(false);
    let flows = inner.iter().map(|&k| (true, k)).chain(transfers.iter().map(|&k| (false, k)));
    for (module, k) in flows {
        let mut sum = Expression::from(0.0);
        for r in res.iter().filter(|r| r.module == module) {
            for &(j, _, x) in &r.work {
                if j == k {
                    sum += x;
                }
            }
        }
        // Without types the share is 1 and the constraint the one of old.
        let share = tool.step_share(k);
        if share == 1.0 {
            model.add_constraint((sum - lambda).eq(0.0));
        } else {
            model.add_constraint((sum - share * lambda).eq(0.0));
        }
    }
    // Every wafer placed into a module at a step is picked from it at that
    // step: the edge flows in and out of a module step are its flow.
    // (A module step that a transfer priced together reaches is left free
    // on that side.)
    let mut into: BTreeMap<(usize, u32), Option<Expression>> = BTreeMap::new();
    let mut out: BTreeMap<(usize, u32), Option<Expression>> = BTreeMap::new();
    for q in res.iter().filter(|q| !q.module) {
        for (es, &(_, _, f)) in q.edges.iter().zip(&q.work) {
            for &i in es {
                let e = &edges[i];
                for (side, key) in [(&mut into, (e.n, e.k + 1)), (&mut out, (e.m, e.k))] {
                    let sum = side.entry(key).or_insert_with(|| Some(Expression::from(0.0)));
                    match (es.len(), sum.as_mut()) {
                        (1, Some(x)) => *x += f,
                        _ => *sum = None,
                    }
                }
            }
        }
    }
    for r in res.iter().filter(|r| r.module) {
        for &(k, _, y) in &r.work {
            for side in [&mut into, &mut out] {
                if let Some(sum) = side.remove(&(r.index, k)).unwrap_or_else(|| Some(Expression::from(0.0))) {
                    model.add_constraint((sum - y).eq(0.0));
                }
            }
        }
    }
    let caps: Vec<_> = res
        .iter()
        .map(|r| {
            let mut sum = Expression::from(0.0);
            for &(_, w, x) in &r.work {
                sum += w * x;
            }
            model.add_constraint(sum.leq(1.0))
        })
        .collect();
    let mut sol = model.solve().map_err(|e| BoundError::Solver(e.to_string()))?;
    let used: Vec<f64> = res.iter().map(|r| r.work.iter().map(|&(_, w, x)| w * sol.value(x)).sum()).collect();
    let dual = sol.compute_dual();
    // Rounded to 6 significant digits: any non-negative prices give a valid
    // bound, and rounded ones make the program the same on every machine.
    let prices: Vec<f64> = caps.into_iter().map(|c| significant(dual.dual(c).max(0.0), 6)).collect();
    let used: Vec<f64> = used.iter().map(|&u| (u * 1e4).round() / 1e4).collect();

    // Lines: the LP prices, then every step's module group and every robot alone.
    let legs = legs(&res, &edges);
    let mut lines = Vec::new();
    let mut price_sets: Vec<(String, Vec<f64>)> = vec![("LP".into(), prices.clone())];
    for &k in &inner {
        let y =
            res.iter()
                .map(|r| if r.module && r.work.iter().any(|w| w.0 == k) { 1.0 / r.work[0].1.max(1e-9) } else { 0.0 });
        price_sets.push((format!("step {k}"), y.collect()));
    }
    for (i, r) in res.iter().enumerate().filter(|(_, r)| !r.module) {
        price_sets.push((r.name.clone(), (0..res.len()).map(|j| if j == i { 1.0 } else { 0.0 }).collect()));
    }
    for (label, y) in price_sets {
        let paths = Paths::new(&res, &legs, &y, &segments, lp);
        if !tool.types.is_empty() {
            let cost = tool.types.iter().map(|t| paths.tail(lp, t.first)).collect();
            lines.extend(typed_lines(tool, &label, &res, &y, cost, lp));
            continue;
        }
        let d = paths.tail(lp, segments[0].0);
        if !(d.is_finite() && d > 0.0) {
            continue;
        }
        let priced: Vec<(&Resource, f64)> = res.iter().zip(y.iter().copied()).filter(|&(_, p)| p > 0.0).collect();
        let per_second = priced.iter().map(|&(_, p)| p).sum::<f64>() / d;
        let intercept = priced.iter().map(|&(r, p)| p * (r.bonus - r.offset)).sum::<f64>() / d;
        let valid_from = priced.iter().map(|&(r, _)| r.offset - r.bonus).fold(0.0, f64::max);
        let mut init = Vec::new();
        for m in 0..tool.modules.len() {
            // One wafer per module at most: its earliest return and its largest credit.
            let (mut first, mut credit) = (INF, 0.0f64);
            for s in init_steps(m) {
                let Some(&rest) = after_pick.get(&(m, s)) else { continue };
                first = first.min(h + rest);
                credit = credit.max(1.0 - paths.tail(m, s) / d);
            }
            if first.is_finite() && credit > 0.0 {
                init.push([first, credit]);
            }
        }
        lines.push(BoundLine { label, per_second, intercept, valid_from_s: valid_from, initial: init });
    }
    let steady = lines.iter().map(|l| l.per_second).fold(1000.0, f64::min) * 3600.0;
    // Keep the lines that are the least at some horizon of a grid (the
    // minimum over fewer valid lines is still a bound), the LP's first.
    let grid = [first_done, 60.0, 300.0, 1000.0, 3600.0, 36_000.0];
    let mut keep = vec![false; lines.len()];
    for &t in grid.iter().filter(|t| t.is_finite()) {
        let best = (0..lines.len()).min_by(|&a, &b| lines[a].at(t).total_cmp(&lines[b].at(t)));
        if let Some(i) = best {
            keep[i] = true;
        }
    }
    if let Some(i) = (0..lines.len()).min_by(|&a, &b| lines[a].per_second.total_cmp(&lines[b].per_second)) {
        keep[i] = true;
    }
    let lines: Vec<BoundLine> = lines.into_iter().zip(keep).filter(|(_, k)| *k).map(|(l, _)| l).collect();

    // Limiting resources: priced ones, a step's whole module group as written.
    let total: f64 = prices.iter().sum();
    let tight: Vec<bool> = prices.iter().map(|&p| total > 0.0 && p > 1e-6 * total).collect();
    let mut limiting = Vec::new();
    let mut covered = vec![false; res.len()];
    for &k in &inner {
        let members: Vec<usize> =
            (0..res.len()).filter(|&i| res[i].module && res[i].work.iter().any(|w| w.0 == k)).collect();
        if members.len() > 1 && members.iter().all(|&i| tight[i] && !covered[i]) {
            let span = tool.recipe[(k - 1) as usize].span;
            let util = members.iter().map(|&i| used[i]).fold(0.0, f64::max);
            limiting.push(BoundResource { name: src[span.start..span.end].to_string(), utilization: util });
            for i in members {
                covered[i] = true;
            }
        }
    }
    for i in 0..res.len() {
        if tight[i] && !covered[i] {
            limiting.push(BoundResource { name: res[i].name.clone(), utilization: used[i] });
        }
    }
    Ok(ThroughputBound {
        steady_wafers_per_hour: steady,
        limiting,
        variation: v,
        first_done_s: first_done,
        wafers: tool.wafers,
        lines,
        mean: None,
    })
}
