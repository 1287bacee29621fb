//! `ctoolc report runs/NAME -o report.html`: one self-contained page with the
//! spec summary, the throughput ceiling, the evaluation table against the
//! baselines, the training curves and a Gantt chart of the evaluated policy
//! next to one of the `greedy` baseline.
//!
//! Inputs, all in the run directory: `spec.ctool` (required), `metrics.csv`
//! and `eval.csv` (optional; written by the trainer), the trained policy
//! (optional; [`trained_policy`]). The policy and the baselines are evaluated
//! with the runtime's one evaluation protocol ([`evaluate_with`]), as
//! `ctoolc simulate` and `ctoolc eval` do, and their event logs are drawn with
//! [`crate::chart`].

use crate::chart::{self, RenderOptions};
use crate::error::CliError;
use crate::page;
use crate::plot::{self, PlotOptions};
use crate::spec::Spec;
use crate::svg::escape;
use ctool_compiler::{Compiled, Program};
use ctool_runtime::eval::{evaluate, EpisodeStats, Hooks};
use ctool_runtime::policy::{self, Policy};
use ctool_runtime::{EnvConfig, Protocol, RngMode};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

/// How the report evaluates policies.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Episodes per policy (seeds `seed`, `seed + 1`, ...).
    pub seeds: u64,
    /// First seed.
    pub seed: u64,
    /// Time step, s.
    pub dt: f64,
    /// Episode length, s.
    pub horizon: f64,
    /// Variation generator.
    pub rng: RngMode,
    /// Baselines to evaluate (names of [`policy::by_name`]).
    pub baselines: Vec<String>,
    /// Gantt window start, s.
    pub from: f64,
    /// Gantt window end, s (default `from` + 600 s).
    pub to: Option<f64>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            seeds: 5,
            seed: 0,
            dt: 0.1,
            horizon: 3600.0,
            rng: RngMode::Seeded,
            baselines: policy::baselines().map(|e| e.name.to_string()).collect(),
            from: 0.0,
            to: None,
        }
    }
}

/// A policy's evaluation: every episode, and the event log of the first.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Policy name.
    pub policy: String,
    /// Episodes.
    pub episodes: Vec<EpisodeStats>,
    /// Mean UPEH and the half-width of its 95% confidence interval.
    pub upeh: (f64, Option<f64>),
    /// The first episode's event log (`ctool-log/1` text).
    pub log: String,
}

impl Evaluation {
    /// Mean UPEH and the half-width of its 95% confidence interval.
    pub fn upeh(&self) -> (f64, Option<f64>) {
        self.upeh
    }
}

/// A trained policy to evaluate, and the environment settings it was
/// trained with (its observation layout, say); `None` takes the program's.
pub struct Trained {
    /// Makes the policy (deterministic, for evaluation), one per episode.
    pub make: Box<dyn Fn() -> Box<dyn Policy> + Sync>,
    /// Its environment configuration; `dt`, `horizon` and `rng` are
    /// replaced by the report's.
    pub env: Option<EnvConfig>,
}

/// The trained policy of a run folder: its best weights (or newest
/// checkpoint) as the deterministic `NetPolicy`, with the environment
/// configuration it was trained under; `Ok(None)` when the folder holds no
/// policy. The report evaluates it with [`evaluate_with`] under the same
/// seeds and settings as the baselines, adds it to the evaluation table and
/// draws its Gantt chart next to `greedy`'s.
pub fn trained_policy(run_dir: &Path, program: &Arc<Program>) -> Result<Option<Trained>, CliError> {
    if !crate::run_folder::has_policy(run_dir) {
        return Ok(None);
    }
    let loaded = crate::run_folder::policy(run_dir, program)?;
    let (dt, horizon) = loaded.eval_protocol();
    let env = loaded.env_config(program, dt, horizon);
    let base = loaded.policy();
    Ok(Some(Trained { make: Box::new(move || Box::new(base.clone()) as Box<dyn Policy>), env: Some(env) }))
}

/// Evaluates a policy: `o.seeds` episodes from seed `o.seed` (the runtime's
/// one evaluation protocol), the first one with its event log recorded;
/// `cfg`'s dt, horizon and generator are replaced by `o`'s.
pub fn evaluate_with(
    program: &Arc<Program>,
    make: &(dyn Fn() -> Box<dyn Policy> + Sync),
    cfg: EnvConfig,
    o: &ReportOptions,
) -> Result<Evaluation, CliError> {
    let protocol = Protocol { dt: o.dt, horizon: o.horizon, episodes: o.seeds.max(1), first_seed: o.seed, rng: o.rng };
    let mut log = Vec::new();
    let hooks = Hooks { progress: None, log: Some(Box::new(&mut log)) };
    let e = evaluate(program, &cfg, &protocol, make, hooks).map_err(|e| CliError::Input(e.to_string()))?;
    Ok(Evaluation {
        policy: e.policy.clone(),
        upeh: (e.upeh_mean, e.upeh_ci95),
        episodes: e.episodes,
        log: String::from_utf8(log).map_err(|e| CliError::Input(e.to_string()))?,
    })
}

/// Evaluates a baseline by name.
pub fn evaluate_baseline(program: &Arc<Program>, name: &str, o: &ReportOptions) -> Result<Evaluation, CliError> {
    policy::check_name(name, o.seed).map_err(|e| CliError::Usage(e.to_string()))?;
    let (n, p, seed) = (name.to_string(), program.clone(), o.seed);
    let make = move || policy::by_name(&n, &p, seed).expect("a known policy");
    evaluate_with(program, &make, EnvConfig::from_program(program), o)
}

fn spec_section(o: &mut String, c: &Compiled, src: &str, spec_path: &Path) {
    let s = crate::check::summary(&c.tool, src);
    page::heading(o, "h2", "Spec");
    let _ = writeln!(
        o,
        "<p>Tool <b>{}</b> from <code>{}</code>: {} modules, {} robots, {} actions; program hash <code>{}</code>.</p>",
        escape(&s.tool),
        escape(&spec_path.display().to_string()),
        s.modules,
        s.robots.len(),
        s.actions,
        escape(&c.program.hash[..c.program.hash.len().min(16)])
    );
    o.push_str("<table><tr><th>step</th><th class=\"t\">written</th><th>modules</th><th>process time, s</th></tr>\n");
    for st in &s.recipe {
        let times: Vec<f64> = c
            .tool
            .recipe
            .get(st.step - 1)
            .map(|r| r.modules.iter().map(|&m| c.program.modules[m].process_time).collect())
            .unwrap_or_default();
        let (lo, hi) = times.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
        let t = if times.is_empty() || hi == 0.0 {
            "–".to_string()
        } else if (hi - lo).abs() < 1e-9 {
            format!("{lo}")
        } else {
            format!("{lo}–{hi}")
        };
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td class=\"t\"><code>{}</code></td><td>{}</td><td>{}</td></tr>",
            st.step,
            escape(&st.written),
            st.modules.len(),
            t
        );
    }
    o.push_str("</table>\n<p></p><table><tr><th>robot</th><th>arms</th><th>actions</th><th>pick</th><th>place</th><th>move</th></tr>\n");
    for r in &s.robots {
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&r.name),
            r.arms,
            r.actions,
            r.by_command[1],
            r.by_command[2],
            r.by_command[3]
        );
    }
    o.push_str("</table>\n<details><summary>spec source</summary><pre>");
    o.push_str(&escape(src));
    o.push_str("</pre></details>\n");
}

fn ceiling_section(o: &mut String, c: &Compiled) {
    let ce = &c.ceiling;
    page::heading(o, "h2", "Throughput ceiling");
    let _ = writeln!(
        o,
        "<p><b>{:.1} wafers/h</b>, bottleneck {} (module groups at their nominal process times).</p>",
        ce.wafers_per_hour,
        ce.bottleneck.iter().map(|b| format!("<code>{}</code>", escape(b))).collect::<Vec<_>>().join(", ")
    );
    if let Some(b) = &c.program.bound {
        let _ = writeln!(
            o,
            "<p>Throughput bound (modules, robots and the horizon; minimum process-time draws): <b>{:.1} wafers/h</b> steady, {:.1} wafers/h within 3600 s, limited by {}.</p>",
            b.steady_wafers_per_hour,
            b.wafers_per_hour_within(3600.0),
            b.limiting.iter().map(|r| format!("<code>{}</code>", escape(&r.name))).collect::<Vec<_>>().join(", ")
        );
        if let (Some(m), Some(within)) = (&b.mean, b.mean_wafers_within(3600.0)) {
            let _ = writeln!(
                o,
                "<p>Mean bound (no schedule that does not know the draws to come beats it on average over them): <b>{:.1} wafers/h</b> steady, {:.1} wafers/h within 3600 s.</p>",
                m.steady_wafers_per_hour,
                within
            );
        }
    }
    o.push_str("<table><tr><th>group</th><th>modules</th><th>cycle ≥, s</th><th>wafers/h</th></tr>\n");
    for g in &ce.groups {
        let _ = writeln!(
            o,
            "<tr><td><code>{}</code></td><td>{}</td><td>{:.1}</td><td>{:.1}</td></tr>",
            escape(&g.written),
            g.modules,
            g.min_cycle,
            g.capacity
        );
    }
    o.push_str("</table>\n<p></p><table><tr><th>robot</th><th>busy ≥ s/wafer</th><th>wafers/h</th></tr>\n");
    for r in &ce.robots {
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{:.2}</td><td>{}</td></tr>",
            escape(&r.robot),
            r.handling_time + r.travel_time,
            r.capacity.map_or("unbounded".to_string(), |x| format!("{x:.1}"))
        );
    }
    o.push_str("</table>\n");
}

/// One policy's row; with wafer types (`types`, their names) the wafers
/// per episode of each follow the total.
fn eval_row(o: &mut String, name: &str, source: &str, e: &Evaluation, ceiling: f64, types: &[String]) {
    let (m, ci) = e.upeh();
    let ci = ci.map_or("n/a".to_string(), |c| format!("{c:.1}"));
    let n = e.episodes.len() as f64;
    let mut wafers = format!("{:.1}", e.episodes.iter().map(|x| x.wafers as f64).sum::<f64>() / n);
    if !types.is_empty() {
        let per: Vec<String> = types
            .iter()
            .enumerate()
            .map(|(t, name)| {
                let sum: u32 = e.episodes.iter().filter_map(|x| x.wafers_by_type.as_ref()?.get(t).copied()).sum();
                format!("{} {:.1}", escape(name), sum as f64 / n)
            })
            .collect();
        wafers.push_str(&format!(" ({})", per.join(", ")));
    }
    let dist = e.episodes.iter().map(|x| x.moving_dist as f64).sum::<f64>() / n / 1000.0;
    let _ = writeln!(
        o,
        "<tr><td>{}</td><td class=\"t\">{}</td><td>{}</td><td><b>{m:.1}</b> ± {ci}</td><td>{:.0} %</td><td>{wafers}</td><td>{dist:.0}</td></tr>",
        escape(name),
        escape(source),
        e.episodes.len(),
        100.0 * m / ceiling
    );
}

/// Builds the report page of a run directory. `trained` is the trained
/// policy (see [`trained_policy`]); without it the report shows the
/// trainer's own `eval.csv` and leaves the chart's place marked.
pub fn build_report(
    run_dir: &Path,
    spec: &Spec,
    o: &ReportOptions,
    trained: Option<Trained>,
) -> Result<String, CliError> {
    let name = run_dir.file_name().map_or_else(|| run_dir.display().to_string(), |n| n.to_string_lossy().into_owned());
    let spec_path = run_dir.join("spec.ctool");
    let (src, c) = (&spec.src, &spec.compiled);
    let program = spec.program.clone();
    let ceiling = c.ceiling.wafers_per_hour;

    let mut baselines = Vec::new();
    let mut unfit = Vec::new();
    for b in &o.baselines {
        match policy::fits(b, &program) {
            Ok(()) => baselines.push(evaluate_baseline(&program, b, o)?),
            Err(why) => unfit.push(format!("{b}: {why}")),
        }
    }
    let trained_eval = match trained {
        Some(t) => {
            let cfg = t.env.unwrap_or_else(|| EnvConfig::from_program(&program));
            Some(evaluate_with(&program, t.make.as_ref(), cfg, o)?)
        }
        None => None,
    };
    let eval_csv = run_dir.join("eval.csv");
    let eval_table = if eval_csv.exists() {
        Some(
            plot::Table::parse(&std::fs::read_to_string(&eval_csv).map_err(|e| CliError::read(&eval_csv, e))?)
                .map_err(|e| CliError::Input(format!("`{}`: {e}", eval_csv.display())))?,
        )
    } else {
        None
    };

    let mut body = String::new();
    let title = format!("ctool run report: {name}");
    page::heading(&mut body, "h1", &title);
    let settings = format!(
        "Evaluations here: {} episode{} per policy (seeds {}–{}), dt {} s, horizon {} s, rng {}; UPEH = wafers returned in the horizon × 3600 / horizon, mean ± 95% CI.",
        o.seeds.max(1),
        if o.seeds.max(1) == 1 { "" } else { "s" },
        o.seed,
        o.seed + o.seeds.max(1) - 1,
        o.dt,
        o.horizon,
        match o.rng {
            RngMode::Seeded => "seeded",
            RngMode::Reference => "reference",
        }
    );
    page::note(&mut body, &settings);
    spec_section(&mut body, c, src, &spec_path);
    ceiling_section(&mut body, c);

    // Evaluation table.
    let types: Vec<String> = c.program.types.iter().map(|t| t.name.clone()).collect();
    page::heading(&mut body, "h2", "Evaluation");
    body.push_str("<table><tr><th>policy</th><th class=\"t\">source</th><th>episodes</th><th>UPEH</th><th>of ceiling</th><th>wafers/episode</th><th>travel, m/episode</th></tr>\n");
    if let Some(e) = &trained_eval {
        eval_row(&mut body, &format!("trained ({})", e.policy), "evaluated here", e, ceiling, &types);
    }
    if let Some(t) = &eval_table {
        let pts = t.points("step", "upeh");
        let wafers = t.points("step", "wafers");
        if let Some(&(step, upeh)) = pts.last() {
            let best = pts.iter().copied().fold((0.0, f64::NEG_INFINITY), |a, p| if p.1 > a.1 { p } else { a });
            let w = wafers.last().map_or(String::new(), |w| format!("{:.1}", w.1));
            let _ = writeln!(
                body,
                "<tr><td>trained</td><td class=\"t\">eval.csv, last evaluation (step {}; best {:.1} at step {})</td><td>–</td><td><b>{upeh:.1}</b></td><td>{:.0} %</td><td>{w}</td><td>–</td></tr>",
                plot::fmt_steps(step),
                best.1,
                plot::fmt_steps(best.0),
                100.0 * upeh / ceiling
            );
        }
    }
    for e in &baselines {
        let none = e.episodes.iter().all(|x| x.wafers == 0);
        let source = if none {
            "baseline, evaluated here (no wafer finished: a rule set for another tool?)"
        } else {
            "baseline, evaluated here"
        };
        eval_row(&mut body, &e.policy, source, e, ceiling, &types);
    }
    let _ = writeln!(body, "<tr><td>ceiling</td><td class=\"t\">compiler bound</td><td>–</td><td><b>{ceiling:.1}</b></td><td>100 %</td><td>–</td><td>–</td></tr>");
    body.push_str("</table>\n");
    if !unfit.is_empty() {
        page::note(
            &mut body,
            &escape(&format!("Not evaluated (the rule set does not fit this tool): {}.", unfit.join("; "))),
        );
    }
    if trained_eval.is_none() {
        page::note(&mut body, "<b>Trained policy: not evaluated here.</b> The run folder holds no policy yet (no <code>best.json</code>, no checkpoint); the table shows the run's own <code>eval.csv</code> when present.");
    }

    // Training curves.
    page::heading(&mut body, "h2", "Training");
    match plot::experiments(&[run_dir.to_path_buf()]) {
        Ok(exps) => {
            let po = PlotOptions {
                id: "report-curve".into(),
                title: Some(format!("Training curves: {name}")),
                ..Default::default()
            };
            body.push_str(&plot::plot_svg(&exps, &po));
        }
        Err(e) => {
            page::note(&mut body, &format!("No training curves: {}.", escape(&e.to_string())));
        }
    }

    // Gantt charts.
    page::heading(&mut body, "h2", "Schedules");
    let chart_svg = |log: &str, id: &str, title: String| -> Result<String, CliError> {
        let ro =
            RenderOptions { from: o.from, to: o.to, width: 1000.0, id: id.into(), title: Some(title), stats: true };
        Ok(chart::svg(&chart::build(&chart::parse_log(log).map_err(|x| CliError::Input(x.to_string()))?), &ro))
    };
    page::note(&mut body, "First episode of each evaluation, same window; hover a bar for its wafer.");
    body.push_str("<div class=\"pair\">\n");
    body.push_str("<div>\n");
    match &trained_eval {
        Some(e) => {
            body.push_str(&chart_svg(&e.log, "gantt-trained", format!("trained ({}) · seed {}", e.policy, o.seed))?);
        }
        None => {
            body.push_str("<div style=\"border:2px dashed #999;padding:24px;color:#555\"><b>Trained policy</b>: the run folder holds no policy yet, so there is no chart.</div>\n");
        }
    }
    body.push_str("</div>\n<div>\n");
    if let Some(g) = baselines.iter().find(|e| e.policy == "greedy") {
        body.push_str(&chart_svg(&g.log, "gantt-greedy", format!("greedy · seed {}", o.seed))?);
    } else {
        page::note(&mut body, "greedy was not evaluated (see --baselines).");
    }
    body.push_str("</div>\n</div>\n");
    Ok(page::html_page(&title, &body))
}
