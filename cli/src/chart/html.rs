//! A chart as a self-contained HTML page: a note and the SVG, in the page
//! shell of [`crate::page`] (whose script highlights a hovered wafer).

use super::model::Chart;
use super::svg::{default_title, svg, RenderOptions};
use crate::page;

/// The chart as a self-contained HTML page (wafer IDs on hover).
pub fn html(c: &Chart, o: &RenderOptions) -> String {
    let title = o.title.clone().unwrap_or_else(|| default_title(c));
    let mut body = String::new();
    page::note(&mut body, "Hover a bar for its wafer and times; every bar of that wafer is highlighted.");
    let mut o2 = o.clone();
    o2.title = Some(title.clone());
    body.push_str(&svg(c, &o2));
    page::html_page(&title, &body)
}
