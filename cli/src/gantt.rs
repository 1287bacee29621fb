//! `ctoolc gantt`: the Gantt chart ([`crate::chart`]) of an event log, as
//! SVG, or as a self-contained HTML page when the output ends in `.html`.

use crate::chart::{self, RenderOptions};
use crate::page;
use std::path::Path;

/// Runs `ctoolc gantt`.
pub fn gantt_cmd(input: &Path, output: Option<&Path>, o: &RenderOptions) -> i32 {
    let text = match std::fs::read_to_string(input) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", input.display());
            return crate::exit::USAGE;
        }
    };
    let log = match ctool_runtime::log::parse(&text) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: `{}` is not an event log: {e}", input.display());
            return crate::exit::INVALID;
        }
    };
    if let (Some(to), from) = (o.to, o.from) {
        if to <= from {
            eprintln!("error: --to ({to} s) must be after --from ({from} s)");
            return crate::exit::USAGE;
        }
    }
    let chart = chart::build(&log);
    let text = if page::is_html(output) { chart::html(&chart, o) } else { chart::svg(&chart, o) };
    page::write_output(output, &text)
}
