//! `ctoolc plot`: training curves of trainer runs (`runs/NAME/metrics.csv`,
//! `runs/NAME/eval.csv`), like the paper's Fig. 3: episode return and wafers
//! per episode against environment steps, and the periodic evaluations' UPEH
//! when `eval.csv` exists.
//!
//! Several runs of one experiment (seeds) are drawn as their mean with the
//! spread over seeds as a band (min–max, or ± one standard deviation), the
//! single seeds as thin lines. A directory without `metrics.csv` whose
//! sub-directories have one is an experiment of those seeds; several such
//! directories are compared, one colour each.
//!
//! `metrics.csv`: a header line, then one row per PPO update with the columns
//! `step,episodes,return_mean,wafers_mean,policy_loss,value_loss,entropy,
//! approx_kl,clip_frac,steps_per_s,wall_s` (found by name, in any order; empty
//! fields are missing values). `eval.csv`: `step,upeh,wafers,wall_s`.

use crate::error::CliError;
use crate::svg::{self, PathData, Svg};
use std::path::{Path, PathBuf};

/// A CSV table of numbers (empty or unparsable fields are NaN).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, as many values as columns.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Parses CSV text with a header line (no quoting; numbers only).
    pub fn parse(text: &str) -> Result<Table, CliError> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let head = lines.next().ok_or_else(|| CliError::Input("empty file (no header line)".into()))?;
        let columns: Vec<String> = head.split(',').map(|c| c.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (k, line) in lines.enumerate() {
            let mut row: Vec<f64> = line.split(',').map(|f| f.trim().parse::<f64>().unwrap_or(f64::NAN)).collect();
            if row.len() > columns.len() {
                return Err(CliError::Input(format!(
                    "line {}: {} fields, the header has {}",
                    k + 2,
                    row.len(),
                    columns.len()
                )));
            }
            row.resize(columns.len(), f64::NAN);
            rows.push(row);
        }
        Ok(Table { columns, rows })
    }

    /// The index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The finite `(x, y)` points of two columns, in file order.
    pub fn points(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        let (Some(i), Some(j)) = (self.col(x), self.col(y)) else { return Vec::new() };
        self.rows.iter().map(|r| (r[i], r[j])).filter(|(a, b)| a.is_finite() && b.is_finite()).collect()
    }
}

/// One training run (one seed).
#[derive(Clone, Debug)]
pub struct Run {
    /// Its directory.
    pub dir: PathBuf,
    /// Its name (the directory's).
    pub name: String,
    /// `metrics.csv`.
    pub metrics: Table,
    /// `eval.csv`, when present.
    pub eval: Option<Table>,
}

/// Runs drawn as one curve (seeds of one configuration).
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Legend name.
    pub name: String,
    /// Its runs.
    pub runs: Vec<Run>,
}

fn read_table(path: &Path) -> Result<Table, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::read(path, e))?;
    Table::parse(&text).map_err(|e| CliError::Input(format!("`{}`: {e}", path.display())))
}

fn dir_name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// Reads one run directory (or its `metrics.csv`).
pub fn read_run(path: &Path) -> Result<Run, CliError> {
    let dir = if path.is_file() { path.parent().unwrap_or(Path::new(".")).to_path_buf() } else { path.to_path_buf() };
    let metrics = read_table(&dir.join("metrics.csv"))?;
    let eval_path = dir.join("eval.csv");
    let eval = if eval_path.exists() { Some(read_table(&eval_path)?) } else { None };
    Ok(Run { name: dir_name(&dir), dir, metrics, eval })
}

fn common_name(names: &[String]) -> String {
    if names.len() == 1 {
        return names[0].clone();
    }
    let first = &names[0];
    let mut n = first.len();
    for s in &names[1..] {
        n = n.min(first.bytes().zip(s.bytes()).take_while(|(a, b)| a == b).count());
    }
    while !first.is_char_boundary(n) {
        n -= 1;
    }
    let p = first[..n].trim_end_matches(['-', '_', '.', ' ']);
    if p.is_empty() {
        format!("{} runs", names.len())
    } else {
        p.to_string()
    }
}

/// The experiments the paths name: run directories given together are the
/// seeds of one experiment; a directory of run directories is one
/// experiment; several of those are compared.
pub fn experiments(paths: &[PathBuf]) -> Result<Vec<Experiment>, CliError> {
    let mut plain = Vec::new();
    let mut nested = Vec::new();
    for p in paths {
        if p.is_file() || p.join("metrics.csv").exists() {
            plain.push(read_run(p)?);
            continue;
        }
        if !p.is_dir() {
            return Err(CliError::Usage(format!("`{}`: no such run directory", p.display())));
        }
        let mut subs: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| CliError::read(p, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|d| d.join("metrics.csv").exists())
            .collect();
        subs.sort();
        if subs.is_empty() {
            return Err(CliError::Usage(format!(
                "`{}` has no metrics.csv (nor sub-directories with one)",
                p.display()
            )));
        }
        let runs = subs.iter().map(|d| read_run(d)).collect::<Result<Vec<_>, _>>()?;
        nested.push(Experiment { name: dir_name(p), runs });
    }
    let mut out = Vec::new();
    if !plain.is_empty() {
        if nested.is_empty() {
            let names: Vec<String> = plain.iter().map(|r| r.name.clone()).collect();
            out.push(Experiment { name: common_name(&names), runs: plain });
        } else {
            out.extend(plain.into_iter().map(|r| Experiment { name: r.name.clone(), runs: vec![r] }));
        }
    }
    out.extend(nested);
    Ok(out)
}

/// How the spread over seeds is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Band {
    /// Minimum to maximum.
    MinMax,
    /// Mean ± one standard deviation.
    Sd,
}

/// Plot settings.
#[derive(Clone, Debug)]
pub struct PlotOptions {
    /// Spread over seeds.
    pub band: Band,
    /// Rolling mean over this many updates (1 = none).
    pub smooth: usize,
    /// Width of one panel, px.
    pub panel_width: f64,
    /// Height of one panel, px.
    pub panel_height: f64,
    /// Title.
    pub title: Option<String>,
    /// Root element id.
    pub id: String,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            band: Band::MinMax,
            smooth: 1,
            panel_width: 460.0,
            panel_height: 300.0,
            title: None,
            id: "curve".into(),
        }
    }
}

/// A mean curve with its spread.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    /// x (steps).
    pub x: Vec<f64>,
    /// Mean over seeds.
    pub mean: Vec<f64>,
    /// Lower edge of the band.
    pub lo: Vec<f64>,
    /// Upper edge of the band.
    pub hi: Vec<f64>,
    /// Each seed's (smoothed) points.
    pub seeds: Vec<Vec<(f64, f64)>>,
}

/// Rolling mean over the last `k` points.
pub fn smooth(pts: &[(f64, f64)], k: usize) -> Vec<(f64, f64)> {
    if k <= 1 {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(pts.len());
    let mut sum = 0.0;
    for (i, &(x, y)) in pts.iter().enumerate() {
        sum += y;
        if i >= k {
            sum -= pts[i - k].1;
        }
        out.push((x, sum / (i + 1).min(k) as f64));
    }
    out
}

fn interp(pts: &[(f64, f64)], x: f64) -> f64 {
    if pts.is_empty() {
        return f64::NAN;
    }
    let k = pts.partition_point(|p| p.0 < x);
    if k < pts.len() && pts[k].0 == x {
        return pts[k].1;
    }
    if k == 0 || k == pts.len() {
        return f64::NAN;
    }
    let (x0, y0) = pts[k - 1];
    let (x1, y1) = pts[k];
    if x1 == x0 {
        return y1;
    }
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// The mean and spread of `y` against `x` over the runs of one experiment:
/// the seeds are interpolated at the first seed's x values where all seeds
/// have data.
pub fn curve(runs: &[&Table], x: &str, y: &str, band: Band, k: usize) -> Curve {
    let seeds: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|t| {
            let mut p = t.points(x, y);
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            smooth(&p, k)
        })
        .filter(|p| !p.is_empty())
        .collect();
    if seeds.is_empty() {
        return Curve::default();
    }
    let lo_x = seeds.iter().map(|p| p[0].0).fold(f64::NEG_INFINITY, f64::max);
    let hi_x = seeds.iter().map(|p| p[p.len() - 1].0).fold(f64::INFINITY, f64::min);
    let mut c = Curve { seeds: seeds.clone(), ..Default::default() };
    for &(gx, _) in &seeds[0] {
        if gx < lo_x || gx > hi_x {
            continue;
        }
        let v: Vec<f64> = seeds.iter().map(|p| interp(p, gx)).filter(|v| v.is_finite()).collect();
        if v.is_empty() {
            continue;
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let (lo, hi) = match band {
            Band::MinMax => {
                (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            }
            Band::Sd => {
                let sd = if v.len() > 1 {
                    (v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
                } else {
                    0.0
                };
                (mean - sd, mean + sd)
            }
        };
        c.x.push(gx);
        c.mean.push(mean);
        c.lo.push(lo);
        c.hi.push(hi);
    }
    c
}

/// Colours of the experiments: distinct hues and lightness (greyscale-safe),
/// with a dash pattern each.
const COLOURS: [(&str, &str); 5] =
    [("#1f4e79", ""), ("#e07b00", "6 3"), ("#2e7d32", "2 2"), ("#8e24aa", "8 3 2 3"), ("#555555", "1 2")];

/// Step counts as `250k`, `1.5M`.
pub fn fmt_steps(x: f64) -> String {
    let a = x.abs();
    if a >= 1e9 {
        format!("{}G", svg::fmt_num(x / 1e9))
    } else if a >= 1e6 {
        format!("{}M", svg::fmt_num(x / 1e6))
    } else if a >= 1e3 {
        format!("{}k", svg::fmt_num(x / 1e3))
    } else {
        svg::fmt_num(x)
    }
}

struct Panel<'a> {
    title: &'a str,
    ylabel: &'a str,
    curves: Vec<Curve>,
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    (lo, hi)
}

fn draw_panel(s: &mut Svg, p: &Panel, x: f64, y: f64, w: f64, h: f64, o: &PlotOptions) {
    let (l, r, t, b) = (56.0, 12.0, 24.0, 40.0);
    let (px0, px1, py0, py1) = (x + l, x + w - r, y + t, y + h - b);
    s.el("text").class("ptitle").n("x", px0).n("y", y + 15.0).text(p.title).end();
    let (xlo, xhi) = range(p.curves.iter().flat_map(|c| c.seeds.iter().flatten().map(|q| q.0)));
    let (ylo, yhi) =
        range(p.curves.iter().flat_map(|c| {
            c.seeds.iter().flatten().map(|q| q.1).chain(c.lo.iter().copied()).chain(c.hi.iter().copied())
        }));
    let pad = (yhi - ylo) * 0.05;
    let (ylo, yhi) = (ylo - pad, yhi + pad);
    let xlo = xlo.min(0.0);
    let sx = |v: f64| px0 + (v - xlo) / (xhi - xlo).max(1e-12) * (px1 - px0);
    let sy = |v: f64| py1 - (v - ylo) / (yhi - ylo).max(1e-12) * (py1 - py0);
    s.el("rect").class("frame").n("x", px0).n("y", py0).n("width", px1 - px0).n("height", py1 - py0).end();
    for v in svg::ticks(ylo, yhi, 5) {
        let yy = sy(v);
        s.el("line").class("grid").n("x1", px0).n("y1", yy).n("x2", px1).n("y2", yy).end();
        s.el("text")
            .class("tick")
            .n("x", px0 - 4.0)
            .n("y", yy + 3.5)
            .a("text-anchor", "end")
            .text(svg::fmt_num(v))
            .end();
    }
    for v in svg::ticks(xlo, xhi, 5) {
        let xx = sx(v);
        s.el("line").class("grid").n("x1", xx).n("y1", py0).n("x2", xx).n("y2", py1).end();
        s.el("text").class("tick").n("x", xx).n("y", py1 + 13.0).a("text-anchor", "middle").text(fmt_steps(v)).end();
    }
    s.el("text")
        .class("axl")
        .n("x", (px0 + px1) / 2.0)
        .n("y", py1 + 30.0)
        .a("text-anchor", "middle")
        .text("environment steps")
        .end();
    s.el("text")
        .class("axl")
        .n("x", x + 12.0)
        .n("y", (py0 + py1) / 2.0)
        .a("text-anchor", "middle")
        .a("transform", &format!("rotate(-90 {} {})", svg::fmt_num(x + 12.0), svg::fmt_num((py0 + py1) / 2.0)))
        .text(p.ylabel)
        .end();
    if p.curves.iter().all(|c| c.seeds.is_empty()) {
        s.el("text")
            .class("tick")
            .n("x", (px0 + px1) / 2.0)
            .n("y", (py0 + py1) / 2.0)
            .a("text-anchor", "middle")
            .text("no data")
            .end();
        return;
    }
    for (k, c) in p.curves.iter().enumerate() {
        let (col, dash) = COLOURS[k % COLOURS.len()];
        let many = c.seeds.len() > 1;
        if many && !c.x.is_empty() {
            let mut d = PathData::new();
            for (i, (&xx, &hi)) in c.x.iter().zip(&c.hi).enumerate() {
                if i == 0 {
                    d.m(sx(xx), sy(hi));
                } else {
                    d.l(sx(xx), sy(hi));
                }
            }
            for (&xx, &lo) in c.x.iter().zip(&c.lo).rev() {
                d.l(sx(xx), sy(lo));
            }
            d.z();
            s.el("path").a("d", d.as_str()).a("fill", col).n("fill-opacity", 0.18).a("stroke", "none").end();
            for seed in &c.seeds {
                let mut d = PathData::new();
                for (i, &(xx, yy)) in seed.iter().enumerate() {
                    if i == 0 {
                        d.m(sx(xx), sy(yy));
                    } else {
                        d.l(sx(xx), sy(yy));
                    }
                }
                s.el("path")
                    .a("d", d.as_str())
                    .a("fill", "none")
                    .a("stroke", col)
                    .n("stroke-opacity", 0.35)
                    .n("stroke-width", 0.8)
                    .end();
            }
        }
        let pts: Vec<(f64, f64)> =
            if many { c.x.iter().copied().zip(c.mean.iter().copied()).collect() } else { c.seeds[0].clone() };
        let mut d = PathData::new();
        for (i, &(xx, yy)) in pts.iter().enumerate() {
            if i == 0 {
                d.m(sx(xx), sy(yy));
            } else {
                d.l(sx(xx), sy(yy));
            }
        }
        let mut el = s.el("path").a("d", d.as_str()).a("fill", "none").a("stroke", col).n("stroke-width", 2.0);
        if !dash.is_empty() {
            el = el.a("stroke-dasharray", dash);
        }
        el.end();
        if pts.len() == 1 {
            s.el("circle").n("cx", sx(pts[0].0)).n("cy", sy(pts[0].1)).n("r", 3.0).a("fill", col).end();
        }
    }
    let _ = o;
}

/// The training curves as an SVG document.
pub fn plot_svg(exps: &[Experiment], o: &PlotOptions) -> String {
    fn tables(e: &Experiment) -> Vec<&Table> {
        e.runs.iter().map(|r| &r.metrics).collect()
    }
    fn evals(e: &Experiment) -> Vec<&Table> {
        e.runs.iter().filter_map(|r| r.eval.as_ref()).collect()
    }
    let mut panels = vec![
        Panel {
            title: "Episode return",
            ylabel: "return (mean over the update's episodes)",
            curves: exps.iter().map(|e| curve(&tables(e), "step", "return_mean", o.band, o.smooth)).collect(),
        },
        Panel {
            title: "Wafers per episode",
            ylabel: "wafers",
            curves: exps.iter().map(|e| curve(&tables(e), "step", "wafers_mean", o.band, o.smooth)).collect(),
        },
    ];
    if exps.iter().any(|e| !evals(e).is_empty()) {
        panels.push(Panel {
            title: "Evaluation (deterministic policy)",
            ylabel: "UPEH",
            curves: exps.iter().map(|e| curve(&evals(e), "step", "upeh", o.band, 1)).collect(),
        });
    }
    let (pw, ph) = (o.panel_width, o.panel_height);
    let legend_h = 22.0 * exps.len() as f64 + 10.0;
    let width = pw * panels.len() as f64 + 16.0;
    let height = 34.0 + ph + legend_h;
    let id = o.id.as_str();
    let mut s = Svg::with_id(width, height, Some(id), Some("curves"));
    s.style(&format!(
        "#{id} text{{fill:#222}}#{id} .title{{font-size:15px;font-weight:bold}}#{id} .ptitle{{font-size:13px;font-weight:bold}}\
#{id} .tick{{font-size:10px;fill:#444}}#{id} .axl{{font-size:11px;fill:#333}}#{id} .leg{{font-size:12px}}\
#{id} .grid{{stroke:#e2e2e2;stroke-width:.6}}#{id} .frame{{fill:none;stroke:#999;stroke-width:.8}}"
    ));
    s.el("rect").n("width", width).n("height", height).a("fill", "#fff").end();
    let title = o.title.clone().unwrap_or_else(|| {
        format!("Training curves: {}", exps.iter().map(|e| e.name.as_str()).collect::<Vec<_>>().join(" vs "))
    });
    s.el("text").class("title").n("x", 8.0).n("y", 20.0).text(title).end();
    for (k, p) in panels.iter().enumerate() {
        draw_panel(&mut s, p, 8.0 + k as f64 * pw, 30.0, pw, ph, o);
    }
    let ly = 34.0 + ph + 8.0;
    for (k, e) in exps.iter().enumerate() {
        let (col, dash) = COLOURS[k % COLOURS.len()];
        let y = ly + 22.0 * k as f64;
        let mut el =
            s.el("line").n("x1", 64.0).n("y1", y).n("x2", 100.0).n("y2", y).a("stroke", col).n("stroke-width", 2.0);
        if !dash.is_empty() {
            el = el.a("stroke-dasharray", dash);
        }
        el.end();
        let n = e.runs.len();
        let spread = match o.band {
            Band::MinMax => "band: min–max over seeds",
            Band::Sd => "band: ± 1 sd over seeds",
        };
        let smooth = if o.smooth > 1 { format!(", rolling mean over {} updates", o.smooth) } else { String::new() };
        let label = if n > 1 {
            format!(
                "{} — mean of {n} seeds ({}); {spread}{smooth}",
                e.name,
                e.runs.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", ")
            )
        } else {
            format!("{} — 1 run{smooth}", e.name)
        };
        s.el("text").class("leg").n("x", 108.0).n("y", y + 4.0).text(label).end();
    }
    s.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_gaps() {
        let t = Table::parse("step,return_mean,wafers_mean\n100,,\n200,1.5,3\n").unwrap();
        assert_eq!(t.points("step", "return_mean"), vec![(200.0, 1.5)]);
        assert_eq!(t.rows[0].len(), 3);
    }

    #[test]
    fn mean_and_band() {
        let a = Table::parse("step,y\n0,1\n10,3\n20,5\n").unwrap();
        let b = Table::parse("step,y\n0,3\n10,5\n20,9\n").unwrap();
        let c = curve(&[&a, &b], "step", "y", Band::MinMax, 1);
        assert_eq!(c.x, vec![0.0, 10.0, 20.0]);
        assert_eq!(c.mean, vec![2.0, 4.0, 7.0]);
        assert_eq!(c.lo, vec![1.0, 3.0, 5.0]);
        assert_eq!(c.hi, vec![3.0, 5.0, 9.0]);
        // Interpolation at the first seed's steps.
        let d = Table::parse("step,y\n0,0\n20,20\n").unwrap();
        let c = curve(&[&a, &d], "step", "y", Band::Sd, 1);
        assert_eq!(c.mean[1], (3.0 + 10.0) / 2.0);
    }

    #[test]
    fn rolling_mean() {
        assert_eq!(smooth(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)], 2), vec![(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)]);
    }
}
