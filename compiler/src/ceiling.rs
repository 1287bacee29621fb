//! The throughput ceiling (semantics §12): an upper bound on steady-state
//! wafers per hour that no scheduler can beat.
//!
//! * A module's cycle per wafer is at least `P + pick + place` (the pick may
//!   only start when processing ends, the next place only when the pick is
//!   done); an airlock also pumps back after the pick: `2P + pick + place`.
//!   A group of modules serving one step handles `sum 3600 / cycle` wafers/h.
//!   Modules that serve several steps (re-entrant flows) share their time: a
//!   set of steps whose modules overlap handles at most
//!   `3600 * modules / sum_k min cycle in step k`.
//! * A robot that alone serves a move from step k to k + 1 spends at least one
//!   pick, one place and `1 / arms` of the shortest crossing per wafer on it.
//!
//! Everything is in continuous time (the quantisation of a time step is not
//! included), with nominal process times.

use crate::model::{ModuleKind, Tool};
use crate::transfer::TransferGraph;
use serde::Serialize;
use std::collections::BTreeSet;

/// Capacity of one module group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupBound {
    /// Recipe steps (1-based) the group serves.
    pub steps: Vec<u32>,
    /// The steps as written in the recipe, joined by ` + `.
    pub written: String,
    /// Modules in the group.
    pub modules: usize,
    /// Shortest module cycle in the group, s.
    pub min_cycle: f64,
    /// Longest module cycle in the group, s.
    pub max_cycle: f64,
    /// Wafers per hour the group can handle.
    pub capacity: f64,
}

/// Minimum busy time of one robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotBound {
    /// Robot name.
    pub robot: String,
    /// Steps k whose move k -> k + 1 only this robot makes.
    pub moves: Vec<u32>,
    /// Picks and places per wafer on those moves.
    pub handlings: u32,
    /// Handling time per wafer, s.
    pub handling_time: f64,
    /// Lower bound on travel time per wafer, s.
    pub travel_time: f64,
    /// Wafers per hour the robot can handle (infinite when it has no move of its own).
    pub capacity: Option<f64>,
}

/// The ceiling of a tool.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ceiling {
    /// Module groups in recipe order.
    pub groups: Vec<GroupBound>,
    /// Robots in declaration order.
    pub robots: Vec<RobotBound>,
    /// The ceiling in wafers per hour.
    pub wafers_per_hour: f64,
    /// What binds: group `written` texts or robot names (several on a tie).
    pub bottleneck: Vec<String>,
}

fn module_cycle(tool: &Tool, m: usize) -> f64 {
    let module = &tool.modules[m];
    let h2 = 2.0 * tool.handling;
    // A cleaning of T after every N wafers costs T / N per wafer.
    let clean = module.clean.map_or(0.0, |c| c.time / c.every as f64);
    clean
        + match module.kind {
            ModuleKind::Airlock => 2.0 * module.process_time + h2,
            _ => module.process_time + h2,
        }
}

/// Computes the ceiling.
pub fn compute(tool: &Tool, g: &TransferGraph, src: &str) -> Ceiling {
    let lp = tool.loadport();
    let k_max = tool.recipe.len() as u32;
    let text = |k: u32| {
        let s = tool.recipe[(k - 1) as usize].span;
        src[s.start..s.end].to_string()
    };
    // Group the process steps (not the load port's) into components that
    // share modules.
    let process_steps: Vec<u32> =
        (1..=k_max).filter(|&k| !tool.recipe[(k - 1) as usize].modules.iter().all(|&m| m == lp)).collect();
    let mut comp: Vec<Vec<u32>> = Vec::new();
    for &k in &process_steps {
        let mods: BTreeSet<usize> =
            tool.recipe[(k - 1) as usize].modules.iter().copied().filter(|&m| m != lp).collect();
        let mut merged = vec![k];
        comp.retain(|c| {
            let overlaps = c.iter().any(|&j| tool.recipe[(j - 1) as usize].modules.iter().any(|m| mods.contains(m)));
            if overlaps {
                merged.extend(c.iter().copied());
            }
            !overlaps
        });
        merged.sort_unstable();
        comp.push(merged);
    }
    comp.sort();
    let mut groups = Vec::new();
    for steps in comp {
        let mods: BTreeSet<usize> = steps
            .iter()
            .flat_map(|&k| tool.recipe[(k - 1) as usize].modules.iter().copied())
            .filter(|&m| m != lp)
            .collect();
        let cycles: Vec<f64> = mods.iter().map(|&m| module_cycle(tool, m)).collect();
        let min_cycle = cycles.iter().copied().fold(f64::INFINITY, f64::min);
        let max_cycle = cycles.iter().copied().fold(0.0, f64::max);
        // With wafer types a step carries its type's share of the wafers.
        let capacity = if steps.len() == 1 {
            cycles.iter().map(|c| 3600.0 / c).sum::<f64>() / tool.step_share(steps[0])
        } else {
            let demand: f64 = steps
                .iter()
                .map(|&k| {
                    tool.step_share(k)
                        * tool.recipe[(k - 1) as usize]
                            .modules
                            .iter()
                            .filter(|&&m| m != lp)
                            .map(|&m| module_cycle(tool, m))
                            .fold(f64::INFINITY, f64::min)
                })
                .sum();
            3600.0 * mods.len() as f64 / demand
        };
        groups.push(GroupBound {
            written: steps.iter().map(|&k| text(k)).collect::<Vec<_>>().join(" + "),
            steps,
            modules: mods.len(),
            min_cycle,
            max_cycle,
            capacity,
        });
    }

    let mut robots = Vec::new();
    for (r, robot) in tool.robots.iter().enumerate() {
        let mut moves = Vec::new();
        let mut travel = 0.0;
        let mut handling_time = 0.0;
        for k in tool.transitions() {
            let servers = g.robots_between(k);
            if servers.len() != 1 || !servers.contains(&r) {
                continue;
            }
            moves.push(k);
            // Shortest crossing this robot can make for this move.
            let mut best = f64::INFINITY;
            for e in g.graph.edge_indices() {
                let (a, b) = g.graph.edge_endpoints(e).expect("edge");
                if g.graph[a].1 == k && g.graph[e].contains(&r) {
                    best = best.min(ctool_program::distance(
                        tool.modules[g.graph[a].0].position,
                        tool.modules[g.graph[b].0].position,
                    ));
                }
            }
            travel += tool.step_share(k) * best / robot.speed / robot.arms as f64;
            handling_time += tool.step_share(k) * 2.0 * tool.handling;
        }
        let handlings = 2 * moves.len() as u32;
        // The mean per wafer with types; without, the same sum written exactly.
        if tool.types.is_empty() {
            handling_time = handlings as f64 * tool.handling;
        }
        let busy = handling_time + travel;
        robots.push(RobotBound {
            robot: robot.name.clone(),
            moves,
            handlings,
            handling_time,
            travel_time: travel,
            capacity: (busy > 0.0).then(|| 3600.0 / busy),
        });
    }

    let mut best = f64::INFINITY;
    for g in &groups {
        best = best.min(g.capacity);
    }
    for r in &robots {
        if let Some(c) = r.capacity {
            best = best.min(c);
        }
    }
    let tie = |c: f64| (c - best).abs() <= 1e-9 * best.max(1.0);
    let mut bottleneck: Vec<String> = groups.iter().filter(|g| tie(g.capacity)).map(|g| g.written.clone()).collect();
    bottleneck.extend(robots.iter().filter(|r| r.capacity.is_some_and(tie)).map(|r| r.robot.clone()));
    Ceiling { groups, robots, wafers_per_hour: best, bottleneck }
}
