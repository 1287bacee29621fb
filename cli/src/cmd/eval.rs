//! `ctoolc eval`: trained policies beside the baselines and the ceiling,
//! under one protocol; several runs of one program (training seeds) also
//! give their mean and the 95% CI over the runs.

use super::simulate::{episode_notes, pct_of, run_protocol, Chosen};
use super::Ctx;
use crate::args::{Defaults, EpisodeArgs, Format};
use crate::error::CliError;
use crate::run_folder;
use ctool_runtime::eval::{mean_ci95, Evaluation};
use ctool_runtime::policy::{self, Policy};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Evaluate trained policies (run folders or shipped policy folders) beside the baselines and the ceiling.
///
/// The protocol defaults to the run's own evaluation protocol (the one
/// that selected its policy: dt 0.1 s, one hour for the shipped policies),
/// 5 episodes from seed 0, deterministic policy.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// Run folders (e.g. runs/radial or examples/policies/radial); with
    /// several runs of one program (training seeds), also their mean and
    /// 95% CI over the runs.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Episodes.
    #[command(flatten)]
    pub episodes: EpisodeArgs,
    /// A baseline to show beside the runs (repeatable; any `--policy` name
    /// of `simulate`, e.g. `rollout:base=lookahead,h=120,n=4`) [default:
    /// greedy, lookahead and, where it fits, paper-track]
    #[arg(long = "baseline")]
    pub baselines: Vec<String>,
    /// Write the event log of the first run's first episode.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Baselines `eval` shows beside a trained policy, for `program` (those that
/// fit it: `paper-track` is written for the reference's track tools).
pub fn comparison_baselines(program: &ctool_compiler::Program) -> Vec<&'static str> {
    policy::CATALOGUE.iter().filter(|e| e.compare && (e.fits)(program).is_ok()).map(|e| e.name).collect()
}

/// `± 1.2`, aligned; `±  n/a` for one episode.
fn pm(ci: Option<f64>) -> String {
    ci.map_or("±  n/a".to_string(), |c| format!("± {c:4.1}"))
}

/// Runs `eval`.
pub fn run(a: Args, ctx: &Ctx) -> Result<ExitCode, CliError> {
    let first = &a.runs[0];
    let spec = run_folder::spec(first, ctx.style)?;
    let program = spec.program.clone();
    let mut loaded = Vec::new();
    for dir in &a.runs {
        if dir != first {
            let other = run_folder::spec(dir, ctx.style)?;
            if other.program.hash != program.hash {
                return Err(CliError::Input(format!(
                    "`{}` was trained on another program than `{}`; evaluate them separately",
                    dir.display(),
                    first.display()
                )));
            }
        }
        let l = run_folder::policy(dir, &program)?;
        loaded.push((dir.clone(), l));
    }
    let (dt, horizon) = loaded[0].1.eval_protocol();
    let resolved = a.episodes.resolve(Defaults::Run { dt, horizon })?;
    let protocol = resolved.protocol;
    a.episodes.check_cost(&protocol, &program)?;
    let start = Instant::now();
    let mut rows: Vec<(String, Evaluation)> = Vec::new();
    for (k, (dir, l)) in loaded.iter().enumerate() {
        let base = l.policy();
        let chosen = Chosen {
            make: Box::new(move || Box::new(base.clone()) as Box<dyn Policy>),
            env: l.env_config(&program, protocol.dt, protocol.horizon),
        };
        let log = a.log.as_deref().filter(|_| k == 0);
        let e = run_protocol(&spec, &chosen, &protocol, &format!("{} ppo", program.tool), log)?;
        let name =
            if loaded.len() == 1 { format!("ppo ({})", l.stem) } else { format!("ppo {} ({})", dir.display(), l.stem) };
        rows.push((name, e));
    }
    let wall = start.elapsed().as_secs_f64();
    // Over training seeds: one value per run (its mean over the episodes).
    let across = (loaded.len() > 1).then(|| {
        let means: Vec<f64> = rows.iter().map(|(_, e)| e.upeh_mean).collect();
        (format!("ppo, {} runs", loaded.len()), means)
    });
    let benv = loaded[0].1.env_config(&program, protocol.dt, protocol.horizon);
    let mut baselines: Vec<(String, Evaluation)> = Vec::new();
    let names: Vec<String> = if a.baselines.is_empty() {
        comparison_baselines(&program).into_iter().map(str::to_string).collect()
    } else {
        a.baselines.clone()
    };
    for name in names {
        let chosen =
            Chosen { env: benv.clone(), ..super::simulate::choose_baseline(&name, &program, protocol.first_seed)? };
        let e = run_protocol(&spec, &chosen, &protocol, &name, None)?;
        baselines.push((name, e));
    }
    let ceiling = &spec.compiled.ceiling;
    // The bound for the episodes' horizon (docs/analysis.md, "Throughput bound").
    let bound = program.bound.as_ref().map(|b| b.wafers_per_hour_within(protocol.horizon));
    let mean_bound = program.bound.as_ref().and_then(|b| b.mean_wafers_per_hour_within(protocol.horizon));
    // Residency limits: the violations and scrapped wafers per episode.
    let residency = |e: &Evaluation| {
        let v = super::simulate::mean_of(&e.episodes, |x| x.residency_violations)?;
        let s = super::simulate::mean_of(&e.episodes, |x| x.scrapped)?;
        Some((v, s))
    };
    // Wafer types: the UPEH of each.
    let types = |e: &Evaluation| super::simulate::type_reports(&program, &e.episodes, protocol.horizon);
    let residency_text = |e: &Evaluation| {
        let mut t = residency(e)
            .map_or(String::new(), |(v, s)| format!("; {v:.1} residency violations, {s:.1} scrapped per episode"));
        let per: Vec<String> = types(e).iter().map(|x| format!("{} {:.1}", x.name, x.upeh_mean)).collect();
        if !per.is_empty() {
            t.push_str(&format!("; per type {}", per.join(", ")));
        }
        t
    };
    let of_bound = |m: f64| match (bound, mean_bound) {
        (Some(b), Some(e)) => format!(" ({:.0} % of bound, {:.0} % of mean bound)", pct_of(m, b), pct_of(m, e)),
        (Some(b), None) => format!(" ({:.0} % of bound)", pct_of(m, b)),
        _ => String::new(),
    };
    match a.format {
        Format::Json => {
            let row = |(n, e): &(String, Evaluation)| {
                let mut v = serde_json::json!({"policy": n, "upeh_mean": e.upeh_mean, "upeh_ci95": e.upeh_ci95, "episodes": e.upeh(),
                "pct_of_bound": bound.map(|b| pct_of(e.upeh_mean, b)),
                "pct_of_mean_bound": mean_bound.map(|b| pct_of(e.upeh_mean, b)),
                "residency_violations_mean": residency(e).map(|r| r.0), "scrapped_mean": residency(e).map(|r| r.1)});
                let t = types(e);
                if !t.is_empty() {
                    v["types"] = serde_json::json!(t);
                }
                v
            };
            let mut out: Vec<serde_json::Value> = rows.iter().chain(&baselines).map(row).collect();
            if let Some((n, v)) = &across {
                let (m, ci) = mean_ci95(v);
                out.insert(rows.len(), serde_json::json!({"policy": n, "upeh_mean": m, "upeh_ci95": ci, "runs": v}));
            }
            let doc = serde_json::json!({"tool": program.tool, "dt": protocol.dt, "horizon": protocol.horizon,
                "episodes": protocol.episodes, "first_seed": protocol.first_seed,
                "ceiling": ceiling.wafers_per_hour, "bound": bound, "mean_bound": mean_bound, "results": out, "ppo_wall_s": wall});
            crate::outln!("{}", serde_json::to_string_pretty(&doc).expect("serialisable"));
        }
        Format::Text => {
            let what = if loaded.len() == 1 { first.display().to_string() } else { format!("{} runs", loaded.len()) };
            crate::outln!("{what}: `{}`, {}, deterministic policy", program.tool, resolved.header);
            let width = rows.iter().chain(&baselines).map(|(n, _)| n.chars().count()).max().unwrap_or(20).max(20);
            for (n, e) in &rows {
                crate::outln!(
                    "  {n:<width$} {:6.1} {} UPEH{}{}",
                    e.upeh_mean,
                    pm(e.upeh_ci95),
                    of_bound(e.upeh_mean),
                    residency_text(e)
                );
                for line in episode_notes(&e.episodes) {
                    crate::outln!("  {:<width$}   note: {line}", "");
                }
            }
            if let Some((n, v)) = &across {
                let (m, ci) = mean_ci95(v);
                crate::outln!("  {n:<width$} {m:6.1} {} UPEH (95% CI over the runs' means){}", pm(ci), of_bound(m));
            }
            for (n, e) in &baselines {
                crate::outln!(
                    "  {n:<width$} {:6.1} {} UPEH{}{}",
                    e.upeh_mean,
                    pm(e.upeh_ci95),
                    of_bound(e.upeh_mean),
                    residency_text(e)
                );
            }
            crate::outln!(
                "  {:<width$} {:6.1} wafers/h (bottleneck {})",
                "ceiling",
                ceiling.wafers_per_hour,
                ceiling.bottleneck.join(", ")
            );
            if let Some(b) = bound {
                crate::outln!("  {:<width$} {b:6.1} wafers/h in {} s", "bound", protocol.horizon);
            }
            if let Some(b) = mean_bound {
                crate::outln!(
                    "  {:<width$} {b:6.1} wafers/h in {} s on average over draws",
                    "mean bound",
                    protocol.horizon
                );
            }
            crate::outln!("  policies evaluated in {wall:.2} s");
        }
    }
    Ok(ExitCode::SUCCESS)
}
