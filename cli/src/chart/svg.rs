//! Drawing a [`Chart`] as an SVG document: title and legend, the row groups,
//! the time axis of the window, the bars (each with its hover title) and the
//! statistics tables under the chart.

use super::model::{Bar, BarKind, Chart, RowKind};
use crate::svg::{self, Svg};
use ctool_runtime::log::Cmd;
use ctool_runtime::RngMode;
use std::fmt::Write as _;

/// The default window: the first 600 s, where bars are readable.
pub const DEFAULT_WINDOW: f64 = 600.0;

/// How to draw a chart.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Window start, s.
    pub from: f64,
    /// Window end, s (`None`: `from` + 600 s, at most the end of the run).
    pub to: Option<f64>,
    /// Width in pixels.
    pub width: f64,
    /// Prefix of element ids (charts sharing a page need distinct ones).
    pub id: String,
    /// Title (default: tool, policy, seed, settings).
    pub title: Option<String>,
    /// Draw the statistics under the chart.
    pub stats: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { from: 0.0, to: None, width: 1400.0, id: "gantt".into(), title: None, stats: true }
    }
}

impl RenderOptions {
    /// The window drawn: `from` to `to` (default `from` + 600 s), within the run.
    pub fn window(&self, chart: &Chart) -> (f64, f64) {
        let end = if chart.stats.t_end > 0.0 { chart.stats.t_end } else { chart.header.horizon.max(1.0) };
        let from = self.from.max(0.0);
        let to = self.to.unwrap_or(from + DEFAULT_WINDOW).min(end);
        (from, if to > from { to } else { from + 1.0 })
    }
}

/// The default title: tool, policy, seed and run settings.
pub fn default_title(chart: &Chart) -> String {
    let h = &chart.header;
    let mut t = format!("{} · {} · seed {}", h.tool, if h.policy.is_empty() { "?" } else { &h.policy }, h.seed);
    if h.dt > 0.0 {
        let _ = write!(t, " · dt {} s", h.dt);
    } else {
        t.push_str(" · event-driven");
    }
    if let Some(r) = h.rng {
        let r = match r {
            RngMode::Seeded => "seeded",
            RngMode::Reference => "reference",
        };
        let _ = write!(t, " · rng {r}");
    }
    t
}

const LABEL_W: f64 = 180.0;
const RIGHT_PAD: f64 = 24.0;

fn css(id: &str) -> String {
    format!(
        "#{id} .bar{{shape-rendering:crispEdges}}\
#{id} .process{{fill:#2b5c8f}}\
#{id} .pump{{fill:#a9c6e6}}\
#{id} .clean{{fill:#e0b040}}\
#{id} .wait{{fill:url(#{id}-hatch);stroke:#b23a1e;stroke-width:.7}}\
#{id} .travel{{fill:#cce8b5;stroke:#5e8f43;stroke-width:.6}}\
#{id} .move{{fill:#eef7e6;stroke:#5e8f43;stroke-width:.8;stroke-dasharray:2 1.5}}\
#{id} .pick{{fill:#1d4a2a}}\
#{id} .place{{fill:#1d4a2a;stroke:#1d4a2a;stroke-width:.6;fill:url(#{id}-dots)}}\
#{id} .carry{{fill:#7d7d7d}}\
#{id} text{{fill:#222}}\
#{id} .lbl{{font-size:11px}}\
#{id} .grp{{font-size:11px;font-weight:bold}}\
#{id} .sub{{font-size:10px;fill:#555}}\
#{id} .title{{font-size:15px;font-weight:bold}}\
#{id} .leg{{font-size:11px}}\
#{id} .wl{{font-size:9px;fill:#fff;pointer-events:none}}\
#{id} .tick{{font-size:10px;fill:#444}}\
#{id} .grid{{stroke:#d6d6d6;stroke-width:.6}}\
#{id} .sep{{stroke:#9a9a9a;stroke-width:.8}}\
#{id} .bandA{{fill:#f4f4f4}}\
#{id} .th{{font-size:11px;font-weight:bold}}\
#{id} .td{{font-size:11px}}\
#{id} .ubar{{fill:#2b5c8f}}\
#{id} .uback{{fill:#e3e3e3}}\
#{id} .bbar{{fill:url(#{id}-hatch);stroke:#b23a1e;stroke-width:.7}}\
#{id}.focus .bar:not(.hl){{opacity:.3}}\
#{id} .hl{{stroke:#000;stroke-width:1.4}}"
    )
}

fn defs(s: &mut Svg, id: &str) {
    s.raw(&format!(
        "<defs><pattern id=\"{id}-hatch\" patternUnits=\"userSpaceOnUse\" width=\"5\" height=\"5\" \
patternTransform=\"rotate(45)\"><rect width=\"5\" height=\"5\" fill=\"#fbe3d3\"/>\
<rect width=\"2\" height=\"5\" fill=\"#b23a1e\"/></pattern>\
<pattern id=\"{id}-dots\" patternUnits=\"userSpaceOnUse\" width=\"3\" height=\"3\">\
<rect width=\"3\" height=\"3\" fill=\"#1d4a2a\"/><rect width=\"1\" height=\"1\" fill=\"#cce8b5\"/></pattern></defs>\n"
    ));
}

fn secs(x: f64) -> String {
    format!("{x:.1}")
}

fn bar_title(c: &Chart, b: &Bar) -> String {
    let h = &c.header;
    let module = |m: u32| h.modules.get(m as usize).map_or("?", |m| m.name.as_str());
    let span = format!("{}–{} s ({} s)", secs(b.t0), secs(b.t1), secs(b.t1 - b.t0));
    let open = if b.open { ", still running at the end" } else { "" };
    let who = match c.rows[b.row as usize].kind {
        RowKind::Arm { robot, arm } => {
            if b.span > 1 {
                h.robots[robot as usize].name.clone()
            } else {
                format!("{} arm {arm}", h.robots[robot as usize].name)
            }
        }
        RowKind::Module(m) => module(m).to_string(),
    };
    let w = |w: u32| if w == 0 { String::new() } else { format!(" wafer {w}") };
    match b.kind {
        BarKind::Process => format!("{who} · wafer {} · processing {span}{open}", b.wafer),
        BarKind::Pump => format!("{who} · pumping back, empty · {span}{open}"),
        BarKind::Clean => format!("{who} · cleaning · {span}{open}"),
        BarKind::Waiting => format!(
            "{who} · wafer {} · finished, waiting to be picked {span}{}{open}",
            b.wafer,
            if b.initial { " (in the tool at the start)" } else { "" }
        ),
        BarKind::Travel => match (b.command, b.wafer) {
            (Some(Cmd::Pick), 0) => format!("{who} · travel to {} to pick · {span}{open}", module(b.module)),
            (Some(Cmd::Pick), x) => format!("{who} · travel to {} to pick wafer {x} · {span}{open}", module(b.module)),
            (_, 0) => format!("{who} · travel to {} to place · {span}{open}", module(b.module)),
            (_, x) => format!("{who} · travel to {} with wafer {x} · {span}{open}", module(b.module)),
        },
        BarKind::Move => format!("{who} · move to {} · {span}{open}", module(b.module)),
        BarKind::Pick => format!("{who} · pick{} from {} · {span}{open}", w(b.wafer), module(b.module)),
        BarKind::Place => format!("{who} · place{} into {} · {span}{open}", w(b.wafer), module(b.module)),
        BarKind::Carry => format!("{who} · carries wafer {} · {span}{open}", b.wafer),
    }
}

const ROBOT_TABLE_X: f64 = 620.0;
const ROBOT_TABLE_W: f64 = 450.0;

fn legend_item(k: BarKind) -> (&'static str, f64) {
    match k {
        BarKind::Pick => ("pick / place (dotted)", 11.0),
        BarKind::Carry => (k.legend(), 4.0),
        _ => (k.legend(), 11.0),
    }
}

/// Legend entries (kind, x, y) and the violation marker's position.
type Legend = (Vec<(BarKind, f64, f64)>, Option<(f64, f64)>);

/// The legend's label of the residency-violation marker.
const VIOLATION_LEGEND: &str = "residency limit passed";

/// Legend entries and their positions, wrapped to the plot's width; with
/// `violations`, the marker's position last.
fn legend_layout(x0: f64, x1: f64, y0: f64, clean: bool, violations: bool) -> Legend {
    let mut out = Vec::new();
    let (mut x, mut y) = (x0, y0);
    let extra = if clean { Some(BarKind::Clean) } else { None };
    for k in BarKind::ALL.into_iter().chain(extra) {
        if k == BarKind::Place {
            continue;
        }
        let w = 24.0 + 6.3 * legend_item(k).0.chars().count() as f64 + 16.0;
        if x > x0 && x + w > x1 {
            x = x0;
            y += 16.0;
        }
        out.push((k, x, y));
        x += w;
    }
    let marker = violations.then(|| {
        let w = 24.0 + 6.3 * VIOLATION_LEGEND.chars().count() as f64 + 16.0;
        if x > x0 && x + w > x1 {
            (x0, y + 16.0)
        } else {
            (x, y)
        }
    });
    (out, marker)
}

/// A marker of a residency violation at (x, y): a small red triangle
/// pointing down at the row.
fn violation_marker(s: &mut Svg, x: f64, y: f64, title: Option<String>) {
    let pts = format!("{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}", x - 4.0, y, x + 4.0, y, x, y + 6.0);
    let el = s.el("polygon").class("viol").a("points", &pts);
    match title {
        Some(t) => el.title(t).end(),
        None => el.end(),
    }
}

/// The chart as an SVG document.
pub fn svg(c: &Chart, o: &RenderOptions) -> String {
    let (from, to) = o.window(c);
    let width = o.width.max(LABEL_W + RIGHT_PAD + 200.0);
    let x0 = LABEL_W;
    let x1 = width - RIGHT_PAD;
    let scale = (x1 - x0) / (to - from);
    let n_rows = c.rows.len();
    let row_h: f64 = if n_rows > 40 { 13.0 } else { 18.0 };
    let robot_gap = 10.0;
    let title_h = 26.0;
    let (legend, marker) =
        legend_layout(x0, x1, title_h + 4.0, c.bars.iter().any(|b| b.kind == BarKind::Clean), !c.violations.is_empty());
    let legend_h = 22.0 + marker.map(|m| m.1).or(legend.last().map(|l| l.2)).map_or(0.0, |y| y - (title_h + 4.0));
    let axis_h = 18.0;
    let top = title_h + legend_h + axis_h;
    let row_y = |r: u32| top + r as f64 * row_h + if r >= c.module_rows { robot_gap } else { 0.0 };
    let chart_bottom = row_y(n_rows as u32) + if (n_rows as u32) <= c.module_rows { robot_gap } else { 0.0 };
    let axis_bottom = chart_bottom + axis_h;
    let side_by_side = width >= 8.0 + ROBOT_TABLE_X + ROBOT_TABLE_W;
    let (g_rows, r_rows) = (c.stats.groups.len() as f64 + 1.0, c.stats.robots.len() as f64 + 1.0);
    let stats_rows = if side_by_side { g_rows.max(r_rows) } else { g_rows + r_rows + 1.0 };
    let stats_h = if o.stats { 56.0 + 16.0 * stats_rows + 10.0 } else { 6.0 };
    let height = (axis_bottom + stats_h).ceil();
    let id = o.id.as_str();

    let mut s = Svg::with_id(width, height, Some(id), Some("gantt"));
    let mut style = css(id);
    if !c.violations.is_empty() {
        style.push_str(&format!("#{id} .viol{{fill:#d01c1c;stroke:#fff;stroke-width:.6}}"));
    }
    s.style(&style);
    defs(&mut s, id);
    s.el("rect").n("width", width).n("height", height).a("fill", "#fff").end();

    // Title and legend.
    let title = o.title.clone().unwrap_or_else(|| default_title(c));
    s.el("text").class("title").n("x", 8.0).n("y", 18.0).text(title).end();
    for &(k, lx, ly) in &legend {
        let (label, h) = legend_item(k);
        if k == BarKind::Pick {
            s.el("rect")
                .class(&format!("bar {}", k.class()))
                .n("x", lx)
                .n("y", ly)
                .n("width", 9.0)
                .n("height", h)
                .end();
            s.el("rect").class("bar place").n("x", lx + 10.0).n("y", ly).n("width", 9.0).n("height", h).end();
        } else {
            s.el("rect")
                .class(&format!("bar {}", k.class()))
                .n("x", lx)
                .n("y", ly + (11.0 - h) / 2.0)
                .n("width", 19.0)
                .n("height", h)
                .end();
        }
        s.el("text").class("leg").n("x", lx + 24.0).n("y", ly + 9.5).text(label).end();
    }
    if let Some((lx, ly)) = marker {
        violation_marker(&mut s, lx + 9.5, ly + 2.0, None);
        s.el("text").class("leg").n("x", lx + 24.0).n("y", ly + 9.5).text(VIOLATION_LEGEND).end();
    }

    // Group bands and labels.
    for (gi, g) in c.groups.iter().enumerate() {
        let y = row_y(g.first);
        let h = g.rows as f64 * row_h;
        if gi % 2 == 0 {
            s.el("rect").class("bandA").n("x", 0.0).n("y", y).n("width", x1).n("height", h).end();
        }
        s.el("line").class("sep").n("x1", 0.0).n("y1", y).n("x2", x1).n("y2", y).end();
        let cy = y + h / 2.0;
        if g.robot {
            s.el("text").class("grp").n("x", 8.0).n("y", cy + 4.0).text(g.heading.clone()).end();
        } else if g.rows >= 2 {
            s.el("text").class("grp").n("x", 8.0).n("y", cy - 1.5).text(g.heading.clone()).end();
            s.el("text").class("sub").n("x", 8.0).n("y", cy + 10.0).text(g.name.clone()).end();
        } else {
            s.el("text").class("grp").n("x", 8.0).n("y", cy + 4.0).text(g.heading.clone()).end();
        }
    }
    s.el("line").class("sep").n("x1", 0.0).n("y1", chart_bottom).n("x2", x1).n("y2", chart_bottom).end();
    for (r, row) in c.rows.iter().enumerate() {
        let y = row_y(r as u32);
        s.el("text")
            .class("lbl")
            .n("x", x0 - 6.0)
            .n("y", y + row_h / 2.0 + 4.0)
            .a("text-anchor", "end")
            .text(row.label.clone())
            .end();
    }

    // Time axis (top and bottom) and grid.
    let ticks = svg::ticks(from, to, ((x1 - x0) / 90.0).max(2.0) as usize);
    s.el("g").class("axis").open();
    for &t in &ticks {
        let x = x0 + (t - from) * scale;
        s.el("line").class("grid").n("x1", x).n("y1", top).n("x2", x).n("y2", chart_bottom).end();
        let label = svg::fmt_num(t);
        s.el("text").class("tick").n("x", x).n("y", top - 5.0).a("text-anchor", "middle").text(label.clone()).end();
        s.el("text").class("tick").n("x", x).n("y", chart_bottom + 13.0).a("text-anchor", "middle").text(label).end();
    }
    s.el("text")
        .class("tick")
        .n("x", x1)
        .n("y", chart_bottom + 13.0 + 14.0)
        .a("text-anchor", "end")
        .text(format!("time, s (window {}–{} s of {} s)", svg::fmt_num(from), svg::fmt_num(to), secs(c.stats.t_end)))
        .end();
    s.close();

    // Bars.
    s.el("g").class("bars").open();
    let visible = |b: &&Bar| (b.t1 > from && b.t0 < to) || (b.t0 == b.t1 && b.t0 >= from && b.t0 <= to);
    let mut order: Vec<&Bar> = c.bars.iter().filter(visible).collect();
    // Carry strips on top of the robots' action bars; moves below.
    order.sort_by_key(|b| match b.kind {
        BarKind::Move => 0,
        BarKind::Carry => 2,
        _ => 1,
    });
    let mut wstr = String::new();
    for b in order {
        let a = b.t0.max(from);
        let e = b.t1.min(to);
        let x = x0 + (a - from) * scale;
        let w = ((e - a) * scale).max(0.8);
        let y = row_y(b.row);
        let (bx, by, bh) = match (c.rows[b.row as usize].kind, b.kind) {
            (RowKind::Module(_), _) => (x, y + 2.0, row_h - 4.0),
            (RowKind::Arm { .. }, BarKind::Carry) => (x, y + row_h - 5.0, 3.0),
            (RowKind::Arm { .. }, _) => (x, y + 2.0, b.span as f64 * row_h - 8.0),
        };
        wstr.clear();
        if b.wafer != 0 {
            let _ = write!(wstr, "{}", b.wafer);
        }
        s.el("rect")
            .class(&format!("bar {}", b.kind.class()))
            .n("x", bx)
            .n("y", by)
            .n("width", w)
            .n("height", bh)
            .a_opt("data-w", if b.wafer != 0 { Some(wstr.as_str()) } else { None })
            .title(bar_title(c, b))
            .end();
        if b.kind == BarKind::Process && b.wafer != 0 && w >= 7.0 * wstr.len() as f64 + 4.0 && row_h >= 13.0 {
            s.el("text").class("wl").n("x", bx + 2.5).n("y", by + bh - 3.0).text(wstr.clone()).end();
        }
    }
    s.close();

    // Residency violations, over the bars.
    if !c.violations.is_empty() {
        s.el("g").class("violations").open();
        for v in c.violations.iter().filter(|v| v.t >= from && v.t <= to) {
            let name = c.rows.get(v.row as usize).map_or("", |r| r.label.as_str());
            let what = if v.scrapped { ", scrapped" } else { "" };
            let title = format!(
                "wafer {} in {name} passed its residency limit at {} s (waited {} s{what})",
                v.wafer,
                svg::fmt_num(v.t),
                svg::fmt_num(v.waited)
            );
            violation_marker(&mut s, x0 + (v.t - from) * scale, row_y(v.row) + 1.0, Some(title));
        }
        s.close();
    }

    if o.stats {
        stats_svg(&mut s, c, 8.0, axis_bottom + 14.0, width);
    }
    s.finish()
}

fn stats_svg(s: &mut Svg, c: &Chart, x: f64, y: f64, width: f64) {
    let st = &c.stats;
    s.el("g").class("stats").open();
    let head = format!(
        "Whole run (0–{} s): {} wafer{}, UPEH {:.1} (wafers × 3600 / horizon {} s)",
        secs(st.t_end),
        st.wafers,
        if st.wafers == 1 { "" } else { "s" },
        st.upeh,
        svg::fmt_num(st.horizon)
    );
    s.el("text").class("grp").n("x", x).n("y", y + 6.0).text(head).end();
    let ty = y + 30.0;
    // Module groups.
    let cols = [0.0, 140.0, 200.0, 330.0, 450.0];
    let heads = ["module group", "modules", "utilisation", "blocking, s", "blocking share"];
    for (cx, h) in cols.iter().zip(heads) {
        s.el("text").class("th").n("x", x + cx).n("y", ty).text(h).end();
    }
    let max_blk = st.groups.iter().map(|g| g.blocking_share).fold(0.0, f64::max).max(1e-9);
    for (k, g) in st.groups.iter().enumerate() {
        let yy = ty + 16.0 * (k as f64 + 1.0);
        s.el("text").class("td").n("x", x).n("y", yy).text(format!("{} {}", g.step, g.name)).end();
        s.el("text")
            .class("td")
            .n("x", x + cols[1] + 30.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(g.modules.to_string())
            .end();
        s.el("rect").class("uback").n("x", x + cols[2]).n("y", yy - 9.0).n("width", 70.0).n("height", 10.0).end();
        s.el("rect")
            .class("ubar")
            .n("x", x + cols[2])
            .n("y", yy - 9.0)
            .n("width", 70.0 * g.utilisation.clamp(0.0, 1.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[2] + 118.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * g.utilisation))
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[3] + 70.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", g.blocking_s))
            .end();
        s.el("rect")
            .class("bbar")
            .n("x", x + cols[4])
            .n("y", yy - 9.0)
            .n("width", (60.0 * g.blocking_share / max_blk).max(0.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", x + cols[4] + 110.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * g.blocking_share))
            .end();
    }
    // Robots.
    let (rx, ty) = if width >= x + ROBOT_TABLE_X + ROBOT_TABLE_W {
        (x + ROBOT_TABLE_X, ty)
    } else {
        (x, ty + 16.0 * (st.groups.len() as f64 + 2.0))
    };
    let rcols = [0.0, 80.0, 210.0, 300.0, 390.0];
    let rheads = ["robot", "utilisation", "travel, s", "pick/place, s", "transfers"];
    for (cx, h) in rcols.iter().zip(rheads) {
        s.el("text").class("th").n("x", rx + cx).n("y", ty).text(h).end();
    }
    for (k, r) in st.robots.iter().enumerate() {
        let yy = ty + 16.0 * (k as f64 + 1.0);
        s.el("text").class("td").n("x", rx).n("y", yy).text(r.name.clone()).end();
        s.el("rect").class("uback").n("x", rx + rcols[1]).n("y", yy - 9.0).n("width", 70.0).n("height", 10.0).end();
        s.el("rect")
            .class("ubar")
            .n("x", rx + rcols[1])
            .n("y", yy - 9.0)
            .n("width", 70.0 * r.utilisation.clamp(0.0, 1.0))
            .n("height", 10.0)
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[1] + 118.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1} %", 100.0 * r.utilisation))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[2] + 60.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", r.travel_s))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[3] + 70.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(format!("{:.1}", r.handling_s))
            .end();
        s.el("text")
            .class("td")
            .n("x", rx + rcols[4] + 50.0)
            .n("y", yy)
            .a("text-anchor", "end")
            .text(r.transfers.to_string())
            .end();
    }
    s.close();
}
