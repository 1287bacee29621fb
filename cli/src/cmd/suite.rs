//! `ctoolc suite`: the benchmark suite's table (docs/suite.md and
//! docs/suite.json): for every tool its shape, masks, ceiling and bounds,
//! and the baselines, the planner and any shipped policy trained on it,
//! under one fixed protocol; `--check` recomputes it and compares every
//! deterministic number with the committed JSON.

use super::simulate::{choose, run_protocol};
use super::Ctx;
use crate::error::{read_text, CliError};
use crate::spec::{Checks, Spec};
use ctool_compiler::deadlock::Method;
use ctool_compiler::Masks;
use ctool_runtime::eval::Evaluation;
use ctool_runtime::Protocol;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Build the benchmark suite's table: every tool's ceiling and bounds, and greedy, lookahead, the planner and shipped policies under one protocol.
///
/// The protocol is the paper's: dt 0.1 s, one hour, seeds 0-4, the seeded
/// generator. Every number but the wall times is deterministic, so
/// `--check` compares them with the committed table exactly (to the
/// printed precision).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// The tools: `.ctool` files, or folders whose `.ctool` files are taken
    /// (sorted by name).
    #[arg(default_values = ["suite", "examples"])]
    pub paths: Vec<PathBuf>,
    /// Write the table as Markdown here.
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// Write the table as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Recompute the table and compare it with this JSON (as `--json`
    /// wrote it): the columns it has, every number but the wall times;
    /// exit 1 on a difference.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["markdown", "json"])]
    pub check: Option<PathBuf>,
    /// The schedulers of the table (any `--policy` name of `simulate` but a
    /// run folder; a name's own options keep their commas:
    /// `greedy,rollout:h=60,n=1`).
    #[arg(long, value_delimiter = ',', default_value = "greedy,lookahead,rollout,rollout:h=60,n=1,w=1,ev=on,cyclic")]
    pub policies: Vec<String>,
    /// The planners whose continuations tick at the episode's dt (`rollout`
    /// without `ev=on`) run on tools with at most this many robots (one track
    /// episode takes `rollout` about 3 minutes); event-driven ones
    /// (`ev=on`) run on every tool.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub planner_robots: usize,
    /// Folders of shipped policies (repeatable): each policy trained on a
    /// tool's very program gets a column `ppo` in its row.
    #[arg(long, value_name = "DIR", default_values = ["examples/policies", "suite/policies"])]
    pub trained: Vec<PathBuf>,
}

/// The JSON of the suite.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Table {
    /// What produced it.
    pub protocol: Protocol,
    /// The schedulers asked for.
    pub policies: Vec<String>,
    /// One row per tool, in path order.
    pub rows: Vec<Row>,
}

/// One tool.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// File stem.
    pub tool: String,
    /// Path as given.
    pub path: String,
    /// The tool's leading comment.
    pub about: String,
    /// Modules (the load port included), robots, actions.
    pub modules: usize,
    /// Robots.
    pub robots: usize,
    /// Actions.
    pub actions: usize,
    /// `empty` or `full`.
    pub start: String,
    /// Process-time variation, %.
    pub variation: f64,
    /// `patterns` or `auto` (synthesised).
    pub masks: String,
    /// The constraints of the tool beyond the reference's, e.g.
    /// `residency, cleaning, 3 types` (empty for none).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub constraints: String,
    /// With wafer types: their names, in declaration order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub types: Vec<String>,
    /// How the deadlock analysis decided: `explicit`, `decomposition`, or
    /// `not proved`.
    pub proof: String,
    /// Throughput ceiling, wafers/h.
    pub ceiling: f64,
    /// Steady-state bound, wafers/h.
    pub bound_steady: f64,
    /// Bound within the protocol's horizon, wafers/h.
    pub bound: f64,
    /// Mean bound within the horizon (with variation), wafers/h.
    pub mean_bound: Option<f64>,
    /// The schedulers' results, in column order.
    pub results: Vec<Cell>,
    /// Wall times, s (not compared by `--check`).
    pub wall: Wall,
}

/// One scheduler on one tool.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Cell {
    /// The scheduler (`ppo` for a shipped policy).
    pub policy: String,
    /// The shipped policy's folder (`ppo` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub folder: Option<String>,
    /// Mean UPEH.
    pub upeh: f64,
    /// Wafers per episode, in seed order.
    pub wafers: Vec<u32>,
    /// Mean UPEH as % of the mean bound (with variation) or of the bound.
    pub of_bound: f64,
    /// With residency limits: violations per episode, in seed order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violations: Option<Vec<u32>>,
    /// With wafer types: per type, its wafers per episode in seed order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub by_type: Option<Vec<Vec<u32>>>,
}

/// Wall times of a row, s.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Wall {
    /// `check`: compile, bound, deadlock analysis (and synthesis).
    pub check: f64,
    /// Per cell, in column order: all episodes.
    pub results: Vec<f64>,
}

/// Rounded to 2 decimals: what the table prints and `--check` compares.
fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// The `.ctool` files of `paths`, folders expanded, in order.
fn tools(paths: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| CliError::Io { verb: "read", path: p.clone(), source: e })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "ctool"))
                .collect();
            files.sort();
            out.extend(files);
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(CliError::Usage(format!("`{}` is neither a .ctool file nor a folder", p.display())));
        }
    }
    if out.is_empty() {
        return Err(CliError::Usage("no .ctool file in the paths given".into()));
    }
    Ok(out)
}

/// The leading `//` comment of a spec, joined into one line.
fn about(src: &str) -> String {
    let lines: Vec<&str> = src
        .lines()
        .map_while(|l| l.trim_start().strip_prefix("//"))
        .map(str::trim)
        .filter(|l| !l.starts_with("Generated by"))
        .collect();
    lines.join(" ")
}

/// Shipped policies trained on `spec`'s very program.
fn trained_on(dir: &Path, spec: &Spec) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|d| crate::run_folder::is_run(d) && crate::run_folder::has_policy(d))
        .filter(|d| crate::run_folder::policy(d, &spec.program).is_ok())
        .collect();
    found.sort();
    found
}

/// Computes one row.
fn row(path: &Path, a: &Args, ctx: &Ctx, protocol: &Protocol) -> Result<Row, CliError> {
    let t0 = Instant::now();
    let spec = Spec::load_with(path, ctx.style, Checks::Full, Masks::Spec)?;
    let check = t0.elapsed().as_secs_f64();
    let p = &spec.program;
    let tool = &spec.compiled.tool;
    let b = p.bound.clone().ok_or_else(|| {
        CliError::Input(format!(
            "`{}`: no throughput bound (the recipe must start and end at the load port)",
            path.display()
        ))
    })?;
    let proof = match &spec.analysis {
        Some(an) if an.proved => match an.method {
            Method::Explicit { .. } => "explicit",
            Method::Decomposed { .. } => "decomposition",
        },
        _ => "not proved",
    };
    let h = protocol.horizon;
    let bound = b.wafers_within(h) * 3600.0 / h;
    let mean_bound = b.mean_wafers_within(h).map(|m| m * 3600.0 / h);
    let of = mean_bound.unwrap_or(bound);
    let mut results = Vec::new();
    let mut walls = Vec::new();
    let mut run = |label: String, folder: Option<String>, name: &str| -> Result<(), CliError> {
        let chosen = choose(name, &spec, 0)?;
        let t = Instant::now();
        let e: Evaluation = run_protocol(&spec, &chosen, protocol, &format!("{} {label}", spec.name), None)?;
        walls.push(r2(t.elapsed().as_secs_f64()));
        results.push(Cell {
            policy: label,
            folder,
            upeh: r2(e.upeh_mean),
            wafers: e.episodes.iter().map(|x| x.wafers).collect(),
            of_bound: r2(100.0 * e.upeh_mean / of),
            violations: e.episodes.iter().map(|x| x.residency_violations).collect(),
            by_type: (!p.types.is_empty()).then(|| {
                (0..p.types.len())
                    .map(|t| e.episodes.iter().map(|x| x.wafers_by_type.as_ref().map_or(0, |w| w[t])).collect())
                    .collect()
            }),
        });
        Ok(())
    };
    for name in &a.policies {
        if ticks_at_dt(name) && p.robots.len() > a.planner_robots {
            continue;
        }
        if ctool_runtime::policy::resolve(name, p, 0).is_err() {
            continue; // does not fit this tool (`paper-track` off the track tools)
        }
        run(name.clone(), None, name)?;
    }
    for dir in a.trained.iter().flat_map(|d| trained_on(d, &spec)) {
        let d = dir.display().to_string();
        run("ppo".into(), Some(d.clone()), &d)?;
    }
    Ok(Row {
        tool: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        path: path.display().to_string(),
        about: about(&spec.src),
        modules: p.modules.len(),
        robots: p.robots.len(),
        actions: p.actions.len(),
        start: format!("{:?}", tool.start).to_lowercase(),
        variation: r2(100.0 * tool.variation),
        masks: if tool.deadlock_auto.is_some() { "auto" } else { "patterns" }.into(),
        constraints: constraints(p),
        types: p.types.iter().map(|t| t.name.clone()).collect(),
        proof: proof.into(),
        ceiling: r2(spec.compiled.ceiling.wafers_per_hour),
        bound_steady: r2(b.steady_wafers_per_hour),
        bound: r2(bound),
        mean_bound: mean_bound.map(r2),
        results,
        wall: Wall { check: (check * 1000.0).round() / 1000.0, results: walls },
    })
}

/// The list of `--policies` split at its commas, with the options of a
/// name put back together: `rollout:h=60,n=1` is one name (a piece with `=`
/// and no `:` continues the name before it).
fn policy_names(raw: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for piece in raw {
        match out.last_mut() {
            Some(last) if piece.contains('=') && !piece.contains(':') && last.contains(':') => {
                last.push(',');
                last.push_str(piece);
            }
            _ => out.push(piece.clone()),
        }
    }
    out
}

/// A rollout planner whose continuations tick at the episode's dt (not
/// event-driven): many times the cost of an `ev=on` one on a large tool.
fn ticks_at_dt(name: &str) -> bool {
    ctool_runtime::policy::planner::RolloutOptions::parse(name, 0).is_ok_and(|o| !o.event)
}

/// `residency, cleaning, 2 types`: what the tool adds to the reference's model.
fn constraints(p: &ctool_program::Program) -> String {
    let mut c = Vec::new();
    if p.modules.iter().any(|m| m.residency.is_some()) {
        c.push("residency".to_string());
    }
    if p.modules.iter().any(|m| m.clean.is_some()) {
        c.push("cleaning".to_string());
    }
    if !p.types.is_empty() {
        c.push(format!("{} types", p.types.len()));
    }
    c.join(", ")
}

/// Runs `suite`.
pub fn run(mut a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    a.policies = policy_names(&a.policies);
    let files = tools(&a.paths)?;
    let committed: Option<Table> = match &a.check {
        Some(f) => Some(
            serde_json::from_str(&read_text(f)?)
                .map_err(|e| CliError::Input(format!("`{}` is not a suite table: {e}", f.display())))?,
        ),
        None => None,
    };
    let protocol = Protocol::PAPER;
    let mut rows = Vec::new();
    for f in &files {
        let r = row(f, &a, ctx, &protocol)?;
        eprintln!("{}: check {:.3} s, {}", r.tool, r.wall.check, cells_line(&r));
        rows.push(r);
    }
    let table = Table { protocol, policies: a.policies.clone(), rows };
    if let Some(old) = committed {
        let diffs = compare(&old, &table);
        if diffs.is_empty() {
            println!("suite: {} tools, every number as committed", table.rows.len());
            return Ok(ExitCode::SUCCESS);
        }
        for d in &diffs {
            println!("{d}");
        }
        println!("suite: {} differences from the committed table", diffs.len());
        return Ok(ExitCode::from(1));
    }
    let md = markdown(&table);
    if let Some(f) = &a.json {
        let text = serde_json::to_string_pretty(&table).expect("serialisable") + "\n";
        std::fs::write(f, text).map_err(|e| CliError::write(f, e))?;
    }
    match &a.markdown {
        Some(f) => std::fs::write(f, &md).map_err(|e| CliError::write(f, e))?,
        None if a.json.is_none() => print!("{md}"),
        None => {}
    }
    Ok(ExitCode::SUCCESS)
}

fn cells_line(r: &Row) -> String {
    let cells: Vec<String> =
        r.results.iter().zip(&r.wall.results).map(|(c, w)| format!("{} {:.1} ({w:.1} s)", c.policy, c.upeh)).collect();
    cells.join(", ")
}

/// Every deterministic difference between two tables (wall times and the
/// leading comments left out), one line each.
pub fn compare(old: &Table, new: &Table) -> Vec<String> {
    let mut out = Vec::new();
    if old.protocol != new.protocol {
        out.push(format!("protocol: committed {:?}, now {:?}", old.protocol, new.protocol));
    }
    for o in &old.rows {
        let Some(n) = new.rows.iter().find(|n| n.path == o.path) else {
            out.push(format!("{}: in the committed table, not in the suite", o.path));
            continue;
        };
        let fields = [
            ("modules", o.modules as f64, n.modules as f64),
            ("robots", o.robots as f64, n.robots as f64),
            ("actions", o.actions as f64, n.actions as f64),
            ("variation", o.variation, n.variation),
            ("ceiling", o.ceiling, n.ceiling),
            ("bound_steady", o.bound_steady, n.bound_steady),
            ("bound", o.bound, n.bound),
            ("mean_bound", o.mean_bound.unwrap_or(-1.0), n.mean_bound.unwrap_or(-1.0)),
        ];
        for (name, x, y) in fields {
            if x != y {
                out.push(format!("{}: {name} committed {x}, now {y}", o.tool));
            }
        }
        for (name, x, y) in [
            ("start", &o.start, &n.start),
            ("masks", &o.masks, &n.masks),
            ("proof", &o.proof, &n.proof),
            ("constraints", &o.constraints, &n.constraints),
        ] {
            if x != y {
                out.push(format!("{}: {name} committed {x}, now {y}", o.tool));
            }
        }
        for c in &o.results {
            // Only the columns asked for now are compared.
            if c.policy != "ppo" && !new.policies.contains(&c.policy) {
                continue;
            }
            match n.results.iter().find(|m| m.policy == c.policy && m.folder == c.folder) {
                None => out.push(format!("{}: {} committed, not computed now", o.tool, c.policy)),
                Some(m) if m.wafers != c.wafers => {
                    out.push(format!("{}: {} wafers committed {:?}, now {:?}", o.tool, c.policy, c.wafers, m.wafers))
                }
                Some(m) if m.violations != c.violations => out.push(format!(
                    "{}: {} residency violations committed {:?}, now {:?}",
                    o.tool, c.policy, c.violations, m.violations
                )),
                Some(m) if m.by_type != c.by_type => out.push(format!(
                    "{}: {} wafers per type committed {:?}, now {:?}",
                    o.tool, c.policy, c.by_type, m.by_type
                )),
                Some(_) => {}
            }
        }
    }
    for n in &new.rows {
        if !old.rows.iter().any(|o| o.path == n.path) {
            out.push(format!("{}: in the suite, not in the committed table", n.path));
        }
    }
    out
}

/// `12.3`, or `–` for none.
fn cell(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.1}"))
}

/// The table as Markdown (docs/suite.md).
pub fn markdown(t: &Table) -> String {
    let mut cols: Vec<String> = t.policies.clone();
    if t.rows.iter().any(|r| r.results.iter().any(|c| c.policy == "ppo")) {
        cols.push("ppo".into());
    }
    let mut s = String::new();
    let _ =
        writeln!(s, "<!-- Written by `ctoolc suite --markdown docs/suite.md --json docs/suite.json`; do not edit. -->");
    let _ = writeln!(s, "# The benchmark suite\n");
    let _ = writeln!(
        s,
        "{} tools (`suite/` and `examples/`), each checked as `ctoolc check` checks it and run under one protocol: \
         dt {} s, {} s, seeds {}-{}, the seeded generator. UPEH is the mean over the episodes; **% bound** is the \
         best scheduler's UPEH as a share of the mean bound (with variation) or of the bound (docs/analysis.md §9). \
         `ctoolc suite --check docs/suite.json` recomputes every number but the wall times and compares. The \
         planner `rollout` (default options) runs on tools with at most 4 robots (one track episode takes it about 3 \
         minutes), the event-driven `rollout:h=60,n=1,w=1,ev=on` on every tool; `cyclic` (the best cyclic order \
         of each single-arm robot's transfers, chosen by simulation) on the tools of single-arm robots; \
         `ppo` is a shipped policy of `examples/policies/` or `suite/policies/` trained on the tool's very program \
         (selected on seeds from 1000, never on the table's).\n",
        t.rows.len(),
        t.protocol.dt,
        t.protocol.horizon,
        t.protocol.first_seed,
        t.protocol.first_seed + t.protocol.episodes - 1
    );
    let mut head =
        "| tool | modules | robots | start | var % | masks | proof | ceiling | bound steady | bound | mean bound |"
            .to_string();
    let mut rule = "|---|---:|---:|---|---:|---|---|---:|---:|---:|---:|".to_string();
    for c in &cols {
        let _ = write!(head, " {c} |");
        rule += "---:|";
    }
    head += " best | % bound |";
    rule += "---|---:|";
    let _ = writeln!(s, "{head}\n{rule}");
    for r in &t.rows {
        let _ = write!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {} |",
            r.tool,
            r.modules,
            r.robots,
            r.start,
            r.variation,
            r.masks,
            r.proof,
            r.ceiling,
            r.bound_steady,
            r.bound,
            cell(r.mean_bound)
        );
        for c in &cols {
            let _ = write!(s, " {} |", cell(r.results.iter().find(|x| &x.policy == c).map(|x| x.upeh)));
        }
        // The first of the best (the cheapest scheduler on a tie).
        let best = r.results.iter().fold(None::<&Cell>, |b, c| match b {
            Some(b) if b.upeh >= c.upeh => Some(b),
            _ => Some(c),
        });
        match best {
            Some(b) => {
                let _ = writeln!(s, " {} | {:.1} |", b.policy, b.of_bound);
            }
            None => {
                let _ = writeln!(s, " – | – |");
            }
        }
    }
    // Residency violations and each wafer type's UPEH, where the tool has them.
    let special: Vec<&Row> =
        t.rows.iter().filter(|r| r.results.iter().any(|c| c.violations.is_some() || c.by_type.is_some())).collect();
    if !special.is_empty() {
        let _ = writeln!(s, "\n## Residency limits and wafer types\n");
        let _ = writeln!(
            s,
            "Per scheduler: residency violations per episode (mean) and each wafer type's UPEH, for the tools that \
             have them.\n"
        );
        let _ = writeln!(
            s,
            "| tool | constraints | scheduler | UPEH | violations | per type |\n|---|---|---|---:|---:|---|"
        );
        for r in special {
            for c in &r.results {
                let n = c.wafers.len().max(1) as f64;
                let v = c.violations.as_ref().map(|v| v.iter().sum::<u32>() as f64 / n);
                let per = c.by_type.as_ref().map_or("–".to_string(), |b| {
                    let h = t.protocol.horizon;
                    b.iter()
                        .zip(&r.types)
                        .map(|(w, name)| format!("{name} {:.1}", w.iter().sum::<u32>() as f64 / n * 3600.0 / h))
                        .collect::<Vec<_>>()
                        .join(", ")
                });
                let _ = writeln!(
                    s,
                    "| `{}` | {} | {} | {:.1} | {} | {per} |",
                    r.tool,
                    r.constraints,
                    c.policy,
                    c.upeh,
                    cell(v)
                );
            }
        }
    }
    let _ = writeln!(s, "\n## The tools\n");
    for r in &t.rows {
        let extra = if r.constraints.is_empty() { String::new() } else { format!("; {}", r.constraints) };
        let _ = writeln!(s, "* `{}` ({}, {} actions{extra}): {}", r.tool, r.path, r.actions, r.about);
    }
    let _ = writeln!(s, "\n## Wall times (s)\n");
    let _ = writeln!(s, "`check` (compile, bound, deadlock analysis) and each scheduler's {} episodes, on the machine and load that wrote this file.\n", t.protocol.episodes);
    let mut head = "| tool | check |".to_string();
    let mut rule = "|---|---:|".to_string();
    for c in &cols {
        let _ = write!(head, " {c} |");
        rule += "---:|";
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for r in &t.rows {
        let _ = write!(s, "| `{}` | {:.3} |", r.tool, r.wall.check);
        for c in &cols {
            let w = r.results.iter().zip(&r.wall.results).find(|(x, _)| &x.policy == c).map(|(_, w)| *w);
            let _ = write!(s, " {} |", w.map_or("–".into(), |w| format!("{w:.2}")));
        }
        let _ = writeln!(s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::policy_names;

    #[test]
    fn a_policy_name_keeps_the_commas_of_its_options() {
        let raw: Vec<String> =
            ["greedy", "rollout:h=60", "n=1", "ev=on", "cyclic", "rollout"].iter().map(|s| s.to_string()).collect();
        assert_eq!(policy_names(&raw), ["greedy", "rollout:h=60,n=1,ev=on", "cyclic", "rollout"]);
    }
}
