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
mod map;
mod reader;
mod spec;

use crate::codes;
use crate::pipeline::{CompileOptions, Masks};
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

/// A JSON config translated to `.ctool` text, not yet checked: the commands
/// that take a spec run the pipeline once on [`Translation::text`] and move
/// its diagnostics onto the JSON with [`Translation::remap`].
#[derive(Clone, Debug)]
pub struct Translation {
    /// A complete `.ctool` file in the formatter's canonical layout.
    pub text: String,
    /// Warnings about the JSON itself; spans point into the JSON.
    pub warnings: Diagnostics,
    map: map::SpanMap,
}

impl Translation {
    /// A diagnostic about [`Translation::text`], its labels moved onto the
    /// JSON text the `.ctool` text was made from, saying so.
    pub fn remap(&self, d: Diagnostic) -> Diagnostic {
        self.map.remap(d)
    }

    /// [`Translation::remap`] on each diagnostic.
    pub fn remap_all(&self, ds: Diagnostics) -> Diagnostics {
        Diagnostics(ds.into_iter().map(|d| self.remap(d)).collect())
    }
}

/// Converts the reference JSON `src` into `.ctool` text. The tool is named
/// after `file_stem` (made into a valid name by [`tool_name`]); the header
/// comment says the text was imported from `{file_stem}.json`. The text is
/// checked as `ctoolc check` checks it, once.
///
/// On failure returns every error (and the warnings found on the way); every
/// label's span is a byte range of `src`.
pub fn import_json(src: &str, file_stem: &str) -> Result<Imported, Diagnostics> {
    checked(translate_inner(src, &tool_name(file_stem), &format!("{file_stem}.json"), Masks::Spec)?)
}

/// Like [`import_json`], given the JSON file's path (or name): the header
/// comment names the file, the tool is named after its stem.
pub fn import_json_file(src: &str, path: &str) -> Result<Imported, Diagnostics> {
    checked(translate_json_file(src, path, Masks::Spec)?)
}

/// Translates the JSON `src` (read from `path`) into `.ctool` text with
/// `masks` (for [`Masks::Auto`], `deadlock auto` in place of the JSON's
/// patterns), without checking the text. Errors are about the JSON itself
/// (its syntax, keys, arities, numbers and names).
pub fn translate_json_file(src: &str, path: &str, masks: Masks) -> Result<Translation, Diagnostics> {
    let p = std::path::Path::new(path);
    let file = p.file_name().map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    let stem = p.file_stem().map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    translate_inner(src, &tool_name(&stem), &file, masks)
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

fn translate_inner(src: &str, tool: &str, file: &str, masks: Masks) -> Result<Translation, Diagnostics> {
    let root = json::parse(src).map_err(|d| Diagnostics(vec![d]))?;
    let (spec, mut diags) = reader::read(&root);
    if diags.has_errors() {
        return Err(diags);
    }
    let out = emit::generate(&spec, tool, file, masks == Masks::Auto);
    let fallback = spec.units_span.unwrap_or(spec.top_span);
    let (text, align) = match ctool_grammar::parse(&out.text) {
        Ok(ast) => {
            let formatted = ctool_grammar::format(&ast, &out.text);
            match map::Align::new(&formatted, &out.text) {
                Some(a) => (formatted, Some(a)),
                // The formatter changes only whitespace; if not, keep the
                // generated layout rather than misplace the labels.
                None => (out.text, None),
            }
        }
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
    Ok(Translation { text, warnings: diags, map: map::SpanMap { align, pieces: out.map, fallback } })
}

/// Checks a translation as `ctoolc check` does (front end, every pass, the
/// deadlock analysis: each once). A front-end error (a name, an arm, a step
/// the JSON gets wrong) is an `Err`; the later passes' errors are
/// [`Imported::check_errors`], as the text is still worth writing.
fn checked(t: Translation) -> Result<Imported, Diagnostics> {
    let mut warnings = t.warnings.clone();
    let checked = match crate::pipeline::check_source(&t.text) {
        Ok(c) => c,
        Err(ds) => {
            warnings.extend(t.remap_all(ds));
            return Err(warnings);
        }
    };
    let mut found = Diagnostics::new();
    let opts = crate::deadlock::Options::default();
    match crate::pipeline::compile_checked(checked, &t.text, &CompileOptions { budget: opts.budget }) {
        Ok(c) => {
            found.extend(c.warnings);
            found.extend(crate::deadlock::analyse(&c.tool, &c.program, &t.text, &opts).diagnostics);
        }
        Err(ds) => found.extend(ds),
    }
    let mut check_errors = Diagnostics::new();
    for d in t.remap_all(found) {
        if d.is_error() {
            check_errors.push(d);
        } else {
            warnings.push(d);
        }
    }
    Ok(Imported { text: t.text, warnings, check_errors })
}
