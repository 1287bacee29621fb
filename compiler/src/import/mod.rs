//! `ctoolc import`: converts the reference simulator's JSON configuration
//! (semantics.md §1) into `.ctool` text.
//!
//! The JSON is read by a small scanner of its own ([`json`]) that keeps the
//! order of object keys (which defines IDs and the action order in the
//! reference format) and the byte span of every key and value, so that every
//! diagnostic points at the offending JSON text. `reader` and `lists`
//! read it into an intermediate model (`spec`) with a diagnostic for every
//! mistake, and `emit` writes the `.ctool` text of that model.
//!
//! The generated text is checked before it is returned: it is parsed and
//! resolved like any `.ctool` file, and whatever that finds (an unknown unit
//! name in a target list, an arm the robot does not have, ...) is reported
//! with its labels moved back onto the JSON values the text was made from.
//!
//! ```
//! let json = r#"{
//!   "args": {"pick_and_place_time": 1.5, "episode_done_time_sec": 1000,
//!            "timestep_interval_sec": 1.0, "wafer_count": 100,
//!            "use_sequential_action_selection": 1,
//!            "reward_functions": {"reward_when_each_wafer_done": 1,
//!                                 "reward_wafer_progressing": 0.01}},
//!   "unit_list": {"LP": ["loadport", [0, 0, 0], 0], "PM": ["unit", [1000, 0, 0], 30]},
//!   "transport_robot_list": {"R": [1, 1000, [500, 0, 0]]},
//!   "waypoint_list": {"1": ["LP"], "2": ["PM"], "3": ["LP"]},
//!   "action_list": {"R": [["no_op", 0, [""]], ["pick", 1, ["LP", "PM"]],
//!                         ["place", 1, ["LP", "PM"]]]},
//!   "deadlock": []
//! }"#;
//! let imported = ctool_compiler::import::import_json(json, "tiny").unwrap();
//! assert!(imported.text.contains("module PM at (1000, 0, 0) process 30 s"));
//! assert!(imported.warnings.is_empty());
//! ```

mod emit;
mod json;
mod lists;
mod reader;
mod spec;

use crate::codes;
use crate::resolve;
use ctool_grammar::ast::Span;
use ctool_grammar::diag::{Diagnostic, Diagnostics};
use ctool_grammar::KEYWORDS;

/// The result of a successful import.
#[derive(Clone, Debug)]
pub struct Imported {
    /// A complete `.ctool` file in the formatter's canonical layout.
    pub text: String,
    /// Warnings about the JSON (never errors); spans point into the JSON.
    pub warnings: Diagnostics,
    /// Errors that `ctoolc check` finds in the generated text (the graph
    /// checks and the deadlock analysis): the JSON describes a tool that
    /// names and numbers alone do not make invalid, but that does not pass.
    /// Spans point into the JSON. Empty when the result passes.
    pub check_errors: Diagnostics,
}

/// Converts the reference JSON `src` into `.ctool` text. The tool is named
/// after `file_stem` (made into a valid name by [`tool_name`]); the header
/// comment says the text was imported from `{file_stem}.json`.
///
/// On failure returns every error (and the warnings found on the way); every
/// label's span is a byte range of `src`.
pub fn import_json(src: &str, file_stem: &str) -> Result<Imported, Diagnostics> {
    import_inner(src, &tool_name(file_stem), &format!("{file_stem}.json"))
}

/// Like [`import_json`], given the JSON file's path (or name): the header
/// comment names the file, the tool is named after its stem.
pub fn import_json_file(src: &str, path: &str) -> Result<Imported, Diagnostics> {
    let p = std::path::Path::new(path);
    let file = p.file_name().map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    let stem = p.file_stem().map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    import_inner(src, &tool_name(&stem), &file)
}

/// Makes a valid `.ctool` tool name of a file stem: characters other than
/// ASCII letters, digits and `_` become `_`, a leading digit gets a `_` in
/// front, a keyword gets a `_` appended, and an empty stem becomes `imported`.
pub fn tool_name(stem: &str) -> String {
    let mut s: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.is_empty() {
        s = "imported".to_string();
    }
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    if KEYWORDS.contains(&s.as_str()) {
        s.push('_');
    }
    s
}

fn import_inner(src: &str, tool: &str, file: &str) -> Result<Imported, Diagnostics> {
    let root = json::parse(src).map_err(|d| Diagnostics(vec![d]))?;
    let (spec, mut diags) = reader::read(&root);
    if diags.has_errors() {
        return Err(diags);
    }
    let out = emit::generate(&spec, tool, file);
    let file_ast = match ctool_grammar::parse(&out.text) {
        Ok(f) => f,
        Err(ds) => {
            // Names and numbers are validated above, so this is a bug.
            for d in ds {
                diags.push(
                    Diagnostic::error(
                        codes::import::INTERNAL,
                        format!(
                            "the generated .ctool text does not parse ({}); this is a bug in ctoolc import",
                            d.message
                        ),
                    )
                    .with_primary(spec.top_span, "while importing this")
                    .with_help("please report it with the JSON file"),
                );
            }
            return Err(diags);
        }
    };
    let fallback = spec.units_span.unwrap_or(spec.top_span);
    let mut resolve_warnings = Vec::new();
    match resolve::resolve(&file_ast) {
        Ok((_, warnings)) => {
            for w in warnings {
                resolve_warnings.push(w.clone());
                diags.push(remap(w, &out.map, fallback));
            }
        }
        Err(ds) => {
            for d in ds {
                diags.push(remap(d, &out.map, fallback));
            }
            return Err(diags);
        }
    }
    // The rest of `check`: graph checks, limits, the deadlock analysis.
    let mut check_errors = Diagnostics::new();
    let checked = match crate::pipeline::analyse_source(&out.text, &crate::deadlock::Options::default()) {
        Ok(a) => a.compiled.warnings.into_iter().chain(a.analysis.diagnostics).collect::<Vec<_>>(),
        Err(ds) => ds.into_iter().collect(),
    };
    for d in checked {
        // Resolution warnings were reported above already.
        if d.is_error() {
            check_errors.push(remap(d, &out.map, fallback));
        } else if !resolve_warnings.contains(&d) {
            diags.push(remap(d, &out.map, fallback));
        }
    }
    let text = ctool_grammar::format(&file_ast, &out.text);
    Ok(Imported { text, warnings: diags, check_errors })
}

/// Moves the labels of a diagnostic about the generated text onto the JSON.
fn remap(d: Diagnostic, map: &[(Span, Span)], fallback: Span) -> Diagnostic {
    let message = if d.is_error() {
        format!("the JSON describes an invalid tool: {}", d.message)
    } else {
        format!("in the imported tool: {}", d.message)
    };
    const NOTE: &str = "found when checking the .ctool text generated from the JSON; fix the JSON";
    let help = Some(match d.help {
        Some(h) => format!("{h} ({NOTE})"),
        None => NOTE.to_string(),
    });
    let labels = d
        .labels
        .into_iter()
        .map(|mut l| {
            l.span = lookup(map, l.span).unwrap_or(fallback);
            l
        })
        .collect();
    Diagnostic { message, labels, help, ..d }
}

/// The JSON span of the smallest generated piece containing `s` (or, failing
/// that, overlapping it).
fn lookup(map: &[(Span, Span)], s: Span) -> Option<Span> {
    map.iter()
        .filter(|(g, _)| g.start <= s.start && s.end <= g.end)
        .min_by_key(|(g, _)| g.len())
        .or_else(|| map.iter().filter(|(g, _)| g.start < s.end && s.start < g.end).min_by_key(|(g, _)| g.len()))
        .map(|(_, j)| *j)
}
