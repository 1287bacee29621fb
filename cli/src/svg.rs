//! A small typed SVG writer: elements are built with [`Svg::el`], numbers
//! are written with at most two decimals, text and attribute values are
//! escaped. Enough for Gantt charts and line plots, fast enough for tens of
//! thousands of elements, and deterministic (snapshot tests compare its text).

use std::fmt::Write as _;

/// An SVG document being written.
pub struct Svg {
    buf: String,
    open: Vec<&'static str>,
    width: f64,
    height: f64,
}

/// Writes `x` with at most two decimals, without trailing zeros (`-0` as `0`).
pub fn num(out: &mut String, x: f64) {
    if !x.is_finite() {
        out.push('0');
        return;
    }
    let r = (x * 100.0).round() as i64;
    if r == 0 {
        out.push('0');
        return;
    }
    if r < 0 {
        out.push('-');
    }
    let a = r.unsigned_abs();
    let _ = write!(out, "{}", a / 100);
    let frac = a % 100;
    if frac != 0 {
        if (frac / 10) * 10 == frac {
            let _ = write!(out, ".{}", frac / 10);
        } else {
            let _ = write!(out, ".{frac:02}");
        }
    }
}

/// `x` as [`num`] writes it.
pub fn fmt_num(x: f64) -> String {
    let mut s = String::new();
    num(&mut s, x);
    s
}

/// Appends `s` with `&`, `<`, `>` and `"` escaped (for text and attributes).
pub fn escape_into(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
}

/// `s`, escaped.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    escape_into(&mut o, s);
    o
}

impl Svg {
    /// A document of `width` x `height` user units (pixels).
    pub fn new(width: f64, height: f64) -> Svg {
        Svg::with_id(width, height, None, None)
    }

    /// A document whose root has an `id` and a `class` (to scope its CSS
    /// when several charts share an HTML page).
    pub fn with_id(width: f64, height: f64, id: Option<&str>, class: Option<&str>) -> Svg {
        let mut s = Svg { buf: String::with_capacity(1 << 16), open: Vec::new(), width, height };
        s.buf.push_str("<svg xmlns=\"http://www.w3.org/2000/svg\"");
        for (k, v) in [("id", id), ("class", class)] {
            if let Some(v) = v {
                s.buf.push(' ');
                s.buf.push_str(k);
                s.buf.push_str("=\"");
                escape_into(&mut s.buf, v);
                s.buf.push('"');
            }
        }
        s.el_attrs_only(width, height);
        s
    }

    fn el_attrs_only(&mut self, width: f64, height: f64) {
        self.buf.push_str(" width=\"");
        num(&mut self.buf, width);
        self.buf.push_str("\" height=\"");
        num(&mut self.buf, height);
        self.buf.push_str("\" viewBox=\"0 0 ");
        num(&mut self.buf, width);
        self.buf.push(' ');
        num(&mut self.buf, height);
        self.buf.push_str("\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n");
        self.open.push("svg");
    }

    /// Width of the document.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Height of the document.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Starts an element; finish it with [`El::end`] (a leaf), or
    /// [`El::open`] (children follow until [`Svg::close`]).
    pub fn el(&mut self, tag: &'static str) -> El<'_> {
        self.buf.push('<');
        self.buf.push_str(tag);
        El { svg: self, tag, title: None, text: None }
    }

    /// Closes the innermost element opened with [`El::open`].
    pub fn close(&mut self) {
        let tag = self.open.pop().expect("an open element");
        self.buf.push_str("</");
        self.buf.push_str(tag);
        self.buf.push_str(">\n");
    }

    /// Raw markup (for `<defs>` content written by hand).
    pub fn raw(&mut self, s: &str) {
        self.buf.push_str(s);
    }

    /// A `<style>` element with `css` (not escaped: a stylesheet's `>` is a
    /// selector).
    pub fn style(&mut self, css: &str) {
        self.buf.push_str("<style>");
        self.buf.push_str(css);
        self.buf.push_str("</style>\n");
    }

    /// Closes every open element and returns the text.
    pub fn finish(mut self) -> String {
        while !self.open.is_empty() {
            self.close();
        }
        self.buf
    }
}

/// An element being written (attributes first).
pub struct El<'a> {
    svg: &'a mut Svg,
    tag: &'static str,
    title: Option<String>,
    text: Option<String>,
}

impl<'a> El<'a> {
    /// A numeric attribute.
    pub fn n(self, name: &str, v: f64) -> Self {
        let b = &mut self.svg.buf;
        b.push(' ');
        b.push_str(name);
        b.push_str("=\"");
        num(b, v);
        b.push('"');
        self
    }

    /// A string attribute (escaped).
    pub fn a(self, name: &str, v: &str) -> Self {
        let b = &mut self.svg.buf;
        b.push(' ');
        b.push_str(name);
        b.push_str("=\"");
        escape_into(b, v);
        b.push('"');
        self
    }

    /// An attribute only when `v` is `Some`.
    pub fn a_opt(self, name: &str, v: Option<&str>) -> Self {
        match v {
            Some(v) => self.a(name, v),
            None => self,
        }
    }

    /// The `class` attribute.
    pub fn class(self, c: &str) -> Self {
        self.a("class", c)
    }

    /// A `<title>` child: the native tooltip of browsers.
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }

    /// Text content (for `<text>`, `<tspan>`), escaped.
    pub fn text(mut self, t: impl Into<String>) -> Self {
        self.text = Some(t.into());
        self
    }

    /// Writes the element without children (besides its title and text).
    pub fn end(self) {
        let El { svg, tag, title, text } = self;
        let b = &mut svg.buf;
        if title.is_none() && text.is_none() {
            b.push_str("/>\n");
            return;
        }
        b.push('>');
        if let Some(t) = title {
            b.push_str("<title>");
            escape_into(b, &t);
            b.push_str("</title>");
        }
        if let Some(t) = text {
            escape_into(b, &t);
        }
        b.push_str("</");
        b.push_str(tag);
        b.push_str(">\n");
    }

    /// Writes the start tag (and title); children follow until [`Svg::close`].
    pub fn open(self) {
        let El { svg, tag, title, text } = self;
        let b = &mut svg.buf;
        b.push_str(">\n");
        if let Some(t) = title {
            b.push_str("<title>");
            escape_into(b, &t);
            b.push_str("</title>\n");
        }
        if let Some(t) = text {
            escape_into(b, &t);
        }
        svg.open.push(tag);
    }
}

/// Path data built from numbers.
#[derive(Default)]
pub struct PathData(String);

impl PathData {
    /// An empty path.
    pub fn new() -> Self {
        PathData(String::new())
    }
    fn cmd(&mut self, c: char, x: f64, y: f64) {
        if !self.0.is_empty() {
            self.0.push(' ');
        }
        self.0.push(c);
        num(&mut self.0, x);
        self.0.push(',');
        num(&mut self.0, y);
    }
    /// Move to.
    pub fn m(&mut self, x: f64, y: f64) -> &mut Self {
        self.cmd('M', x, y);
        self
    }
    /// Line to.
    pub fn l(&mut self, x: f64, y: f64) -> &mut Self {
        self.cmd('L', x, y);
        self
    }
    /// Close the sub-path.
    pub fn z(&mut self) -> &mut Self {
        self.0.push_str(" Z");
        self
    }
    /// True when nothing was drawn.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    /// The `d` attribute's text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// "Nice" tick positions covering `[lo, hi]`, about `target` of them.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !lo.is_finite() || !hi.is_finite() || hi <= lo {
        return vec![lo];
    }
    let step = nice_step((hi - lo) / target.max(1) as f64);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).map(|x| if x.abs() < step * 1e-9 { 0.0 } else { x }).collect()
}

/// The smallest of 1, 2, 5 x 10^k that is at least `raw`.
pub fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * p >= raw * (1.0 - 1e-9) {
            return m * p;
        }
    }
    10.0 * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(-0.001), "0");
        assert_eq!(fmt_num(1.5), "1.5");
        assert_eq!(fmt_num(1.25), "1.25");
        assert_eq!(fmt_num(-3.1), "-3.1");
        assert_eq!(fmt_num(12.0), "12");
        assert_eq!(fmt_num(0.05), "0.05");
    }

    #[test]
    fn elements() {
        let mut s = Svg::new(10.0, 20.0);
        s.el("g").class("a").open();
        s.el("rect").n("x", 1.0).n("width", 2.5).title("w <1>").end();
        s.el("text").n("x", 0.0).text("a&b").end();
        let t = s.finish();
        assert!(t.contains("<rect x=\"1\" width=\"2.5\"><title>w &lt;1&gt;</title></rect>"), "{t}");
        assert!(t.contains("<text x=\"0\">a&amp;b</text>"));
        assert!(t.ends_with("</g>\n</svg>\n"));
    }

    #[test]
    fn nice_ticks() {
        assert_eq!(ticks(0.0, 600.0, 12), (0..=12).map(|k| k as f64 * 50.0).collect::<Vec<_>>());
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(ticks(95.0, 130.0, 4), vec![100.0, 110.0, 120.0, 130.0]);
    }
}
