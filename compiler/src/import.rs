//! `ctoolc import`: converts the reference simulator's JSON configuration
//! (semantics.md §1) into `.ctool` text.
//!
//! The JSON is read by a small scanner of its own ([`json`]) that keeps the
//! order of object keys (which defines IDs and the action order in the
//! reference format) and the byte span of every key and value, so that every
//! diagnostic points at the offending JSON text.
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

use crate::model::RewardWeights;
use crate::resolve;
use ctool_grammar::ast::Span;
use ctool_grammar::diag::{did_you_mean, Diagnostic, Diagnostics};
use json::{Kind, Member, Value};

/// The result of a successful import.
#[derive(Clone, Debug)]
pub struct Imported {
    /// A complete `.ctool` file in the formatter's canonical layout.
    pub text: String,
    /// Warnings about the JSON (never errors); spans point into the JSON.
    pub warnings: Diagnostics,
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

/// The keywords of the `.ctool` grammar; none of them can be a name.
const KEYWORDS: &[&str] = &[
    "tool",
    "handling",
    "variation",
    "start",
    "loadport",
    "airlock",
    "module",
    "buffer",
    "robot",
    "recipe",
    "deadlock",
    "reward",
    "padding",
    "run",
    "options",
    "at",
    "process",
    "wafers",
    "arms",
    "arm",
    "speed",
    "pick",
    "place",
    "move",
    "noop",
    "from",
    "into",
    "to",
    "holding",
    "full",
    "empty",
    "step",
    "none",
];

const TOP_KEYS: &[&str] = &["args", "unit_list", "transport_robot_list", "waypoint_list", "action_list", "deadlock"];

const ARG_KEYS: &[&str] = &[
    "pick_and_place_time",
    "unit_max_padding",
    "transport_max_padding",
    "episode_done_time_sec",
    "random_init_state_count",
    "enable_pair_action",
    "init_full_wafer",
    "wafer_count",
    "episode_log_periodic_count",
    "timestep_interval_sec",
    "use_sequential_action_selection",
    "reward_functions",
];

/// Reference reward terms, in the order of [`RewardWeights::KEYS`].
const REWARD_TERMS: &[&str] = &[
    "reward_when_each_wafer_done",
    "reward_wafer_progressing",
    "penalty_idle_move",
    "reward_for_prediction_move",
    "reward_parallel_processing",
    "penalty_pending_time",
];

const UNIT_TYPES: &[&str] = &["unit", "airlock", "loadport"];
const COMMANDS: &[&str] = &["no_op", "pick", "place", "move"];
const DEADLOCK_KEYS: &[&str] = &["transport", "unit", "waypoint"];

/// More module declarations than this are split into paragraphs by name
/// family (the text before the first `.`).
const PARAGRAPH_THRESHOLD: usize = 12;

// ------------------------------------------------------------ the spec read

#[derive(Clone, Copy, Debug)]
struct Num {
    v: f64,
    span: Span,
}

#[derive(Clone, Debug)]
struct Str {
    text: String,
    span: Span,
}

#[derive(Clone, Copy, Debug)]
struct Flag {
    on: bool,
    span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum UnitType {
    Unit,
    Airlock,
    LoadPort,
}

#[derive(Debug)]
struct Unit {
    name: String,
    key_span: Span,
    span: Span,
    kind: UnitType,
    pos: Vec<Num>,
    pos_span: Span,
    time: Num,
}

#[derive(Debug)]
struct Robot {
    name: String,
    key_span: Span,
    span: Span,
    arms: Num,
    speed: Num,
    pos: Vec<Num>,
    pos_span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cmd {
    NoOp,
    Pick,
    Place,
    Move,
}

#[derive(Debug)]
struct Entry {
    cmd: Cmd,
    arm: Num,
    targets: Vec<Str>,
    span: Span,
}

#[derive(Debug)]
struct RobotActions {
    name: String,
    key_span: Span,
    span: Span,
    entries: Vec<Entry>,
}

#[derive(Debug)]
struct Step {
    k: u64,
    key_span: Span,
    items: Vec<Str>,
    span: Span,
}

#[derive(Debug)]
struct Deadlock {
    holding: Vec<Str>,
    holding_span: Span,
    full: Vec<Str>,
    full_span: Span,
    steps: Vec<Num>,
    steps_span: Span,
    span: Span,
}

#[derive(Debug, Default)]
struct Args {
    handling: Option<Num>,
    units_padding: Option<Num>,
    robots_padding: Option<Num>,
    horizon: Option<Num>,
    random_init: Option<Num>,
    pair: Option<Flag>,
    start_full: Option<Flag>,
    wafers: Option<Num>,
    dt: Option<Num>,
    sequential: Option<Flag>,
    reward: Option<Span>,
    weights: [Option<Num>; 6],
}

#[derive(Debug, Default)]
struct Spec {
    top_span: Span,
    args_span: Option<Span>,
    args: Args,
    units_span: Option<Span>,
    units: Vec<Unit>,
    robots_span: Option<Span>,
    robots: Vec<Robot>,
    steps_span: Option<Span>,
    steps: Vec<Step>,
    actions_span: Option<Span>,
    actions: Vec<RobotActions>,
    deadlocks: Vec<Deadlock>,
}

// ---------------------------------------------------------------- importer

fn import_inner(src: &str, tool: &str, file: &str) -> Result<Imported, Diagnostics> {
    let root = json::parse(src).map_err(|d| Diagnostics(vec![d]))?;
    let mut r = Reader { diags: Diagnostics::new() };
    let spec = r.spec(&root);
    if r.diags.has_errors() {
        return Err(r.diags);
    }
    let out = generate(&spec, tool, file);
    let file_ast = match ctool_grammar::parse(&out.text) {
        Ok(f) => f,
        Err(ds) => {
            // Names and numbers are validated above, so this is a bug.
            for d in ds {
                r.diags.push(
                    Diagnostic::error(
                        "ctool::import::internal",
                        format!(
                            "the generated .ctool text does not parse ({}); this is a bug in ctoolc import",
                            d.message
                        ),
                    )
                    .with_primary(spec.top_span, "while importing this")
                    .with_help("please report it with the JSON file"),
                );
            }
            return Err(r.diags);
        }
    };
    let fallback = spec.units_span.unwrap_or(spec.top_span);
    match resolve::resolve(&file_ast) {
        Ok((_, warnings)) => {
            for w in warnings {
                r.diags.push(remap(w, &out.map, fallback));
            }
        }
        Err(ds) => {
            for d in ds {
                r.diags.push(remap(d, &out.map, fallback));
            }
            return Err(r.diags);
        }
    }
    let text = ctool_grammar::format(&file_ast, &out.text);
    Ok(Imported { text, warnings: r.diags })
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

struct Reader {
    diags: Diagnostics,
}

fn type_name(v: &Value) -> &'static str {
    match v.kind {
        Kind::Null => "null",
        Kind::Bool(_) => "a boolean",
        Kind::Number(_) => "a number",
        Kind::String(_) => "a string",
        Kind::Array(_) => "an array",
        Kind::Object(_) => "an object",
    }
}

/// True when `s` can be written as a `.ctool` name (or pattern, when
/// `pattern` is set).
fn is_name(s: &str, pattern: bool) -> bool {
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    if !(first.is_ascii_alphabetic() || first == '_' || first == '*') {
        return false;
    }
    if !s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '*')) {
        return false;
    }
    if !pattern && s.contains('*') {
        return false;
    }
    !KEYWORDS.contains(&s)
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v}")
    }
}

impl Reader {
    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn wrong_type(&mut self, v: &Value, what: &str, expected: &str, example: &str) {
        self.push(
            Diagnostic::error("ctool::import::wrong-type", format!("{what} must be {expected}, not {}", type_name(v)))
                .with_primary(v.span, format!("expected {expected}"))
                .with_help(format!("write {what} as {expected}, e.g. {example}")),
        );
    }

    /// The members of an object, skipping `#attribute` and reporting
    /// duplicate keys (the later one is dropped).
    fn members<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<Vec<&'v Member>> {
        let Kind::Object(ms) = &v.kind else {
            self.wrong_type(v, what, "an object", example);
            return None;
        };
        let mut out: Vec<&Member> = Vec::new();
        for m in ms {
            if m.key == "#attribute" {
                continue;
            }
            if let Some(first) = out.iter().find(|o| o.key == m.key) {
                let first = first.key_span;
                self.push(
                    Diagnostic::error("ctool::import::duplicate-key", format!("`{}` appears twice in {what}", m.key))
                        .with_primary(m.key_span, "given again here")
                        .with_label(first, "first given here")
                        .with_help(format!("keep one `{}`; JSON keys must be unique", m.key)),
                );
                continue;
            }
            out.push(m);
        }
        Some(out)
    }

    fn unknown_key(&mut self, m: &Member, section: &str, known: &[&str]) {
        let list = known.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        let help = match did_you_mean(&m.key, known.iter().copied()) {
            Some(s) => format!("did you mean `{s}`? ({section} takes {list})"),
            None => format!("{section} takes {list}"),
        };
        self.push(
            Diagnostic::error("ctool::import::unknown-key", format!("unknown key `{}` in {section}", m.key))
                .with_primary(m.key_span, "unknown key")
                .with_help(help),
        );
    }

    fn number(&mut self, v: &Value, what: &str, example: &str) -> Option<Num> {
        match v.kind {
            Kind::Number(x) => Some(Num { v: x, span: v.span }),
            _ => {
                self.wrong_type(v, what, "a number", example);
                None
            }
        }
    }

    /// A switch: `true`/`false` or a number (non-zero is on, as in Python).
    fn flag(&mut self, v: &Value, what: &str) -> Option<Flag> {
        match v.kind {
            Kind::Bool(b) => Some(Flag { on: b, span: v.span }),
            Kind::Number(x) => Some(Flag { on: x != 0.0, span: v.span }),
            _ => {
                self.wrong_type(v, what, "0 or 1", "`1`");
                None
            }
        }
    }

    fn string<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<&'v str> {
        match &v.kind {
            Kind::String(s) => Some(s),
            _ => {
                self.wrong_type(v, what, "a string", example);
                None
            }
        }
    }

    fn array<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<&'v [Value]> {
        match &v.kind {
            Kind::Array(a) => Some(a),
            _ => {
                self.wrong_type(v, what, "an array", example);
                None
            }
        }
    }

    /// A list of names or wildcard patterns. Text after a `*` is dropped
    /// with a warning (the reference ignores it).
    fn name_list(&mut self, v: &Value, what: &str, example: &str, pattern: bool) -> Option<Vec<Str>> {
        let items = self.array(v, what, example)?;
        let mut out = Vec::new();
        let mut ok = true;
        for it in items {
            let Some(s) = self.string(it, &format!("an item of {what}"), "\"Chamber1.*\"") else {
                ok = false;
                continue;
            };
            let mut text = s.to_string();
            if pattern {
                if let Some(star) = text.find('*') {
                    if star + 1 != text.len() {
                        self.push(
                            Diagnostic::warning(
                                "ctool::import::pattern-suffix",
                                format!("the text after the `*` of `{text}` is ignored"),
                            )
                            .with_primary(it.span, "matched by the prefix before `*` only")
                            .with_help(format!(
                                "the reference matches every unit whose name starts with `{}`; it is written as `{}*`",
                                &text[..star],
                                &text[..star]
                            )),
                        );
                        text.truncate(star + 1);
                    }
                }
            }
            if !is_name(&text, pattern) {
                self.bad_name(&text, it.span, what, pattern);
                ok = false;
                continue;
            }
            out.push(Str { text, span: it.span });
        }
        ok.then_some(out)
    }

    fn bad_name(&mut self, text: &str, span: Span, what: &str, pattern: bool) {
        let why = if text.is_empty() {
            "it is empty".to_string()
        } else if KEYWORDS.contains(&text) {
            format!("`{text}` is a .ctool keyword")
        } else if !pattern && text.contains('*') {
            "a `*` makes it a wildcard pattern".to_string()
        } else {
            "names start with a letter or `_` and contain only letters, digits, `_` and `.`".to_string()
        };
        self.push(
            Diagnostic::error(
                "ctool::import::bad-name",
                format!("`{text}` in {what} cannot be written as a .ctool name"),
            )
            .with_primary(span, "not a valid name")
            .with_help(format!("{why}; rename it in the JSON")),
        );
    }

    /// `[x, y, z]`
    fn position(&mut self, v: &Value, owner: &str) -> Option<Vec<Num>> {
        let what = format!("the position of `{owner}`");
        let items = self.array(v, &what, "`[1500, 600, 0]`")?;
        if items.len() != 3 {
            let n = items.len();
            self.push(
                Diagnostic::error(
                    "ctool::import::arity",
                    format!("{what} has {n} coordinate{}, not 3", if n == 1 { "" } else { "s" }),
                )
                .with_primary(v.span, format!("{n} coordinate{}", if n == 1 { "" } else { "s" }))
                .with_help("positions are [x, y, z] in mm, e.g. `[1500, 600, 0]`"),
            );
            return None;
        }
        let mut out = Vec::new();
        for it in items {
            out.push(self.number(it, &format!("a coordinate of `{owner}`"), "`1500`")?);
        }
        Some(out)
    }

    fn arity(&mut self, v: &Value, what: &str, n: usize, shape: &str, example: &str) {
        self.push(
            Diagnostic::error(
                "ctool::import::arity",
                format!("{what} has {n} field{}, not 3", if n == 1 { "" } else { "s" }),
            )
            .with_primary(v.span, format!("{n} field{}", if n == 1 { "" } else { "s" }))
            .with_help(format!("{shape}, e.g. {example}")),
        );
    }

    fn spec(&mut self, root: &Value) -> Spec {
        let mut spec = Spec { top_span: Span::new(root.span.start, root.span.start + 1), ..Spec::default() };
        let Some(members) = self.members(root, "the file", "`{\"args\": {...}, \"unit_list\": {...}}`") else {
            return spec;
        };
        let mut robots_v = None;
        let mut actions_v = None;
        for m in &members {
            match m.key.as_str() {
                "args" => {
                    spec.args_span = Some(m.value.span);
                    spec.args = self.args(&m.value);
                }
                "unit_list" => {
                    spec.units_span = Some(m.value.span);
                    spec.units = self.units(&m.value);
                }
                "transport_robot_list" => robots_v = Some(*m),
                "waypoint_list" => {
                    spec.steps_span = Some(m.value.span);
                    spec.steps = self.steps(&m.value);
                }
                "action_list" => actions_v = Some(*m),
                "deadlock" => spec.deadlocks = self.deadlocks(&m.value),
                _ => self.unknown_key(m, "the top-level object", TOP_KEYS),
            }
        }
        if let Some(m) = robots_v {
            spec.robots_span = Some(m.value.span);
            spec.robots = self.robots(&m.value);
        }
        if let Some(m) = actions_v {
            spec.actions_span = Some(m.value.span);
            spec.actions = self.actions(&m.value, &spec.robots);
        }
        for (key, what) in [("unit_list", "the units"), ("waypoint_list", "the recipe")] {
            if !members.iter().any(|m| m.key == key) {
                self.push(
                    Diagnostic::error("ctool::import::missing-key", format!("the file has no `{key}` ({what})"))
                        .with_primary(spec.top_span, format!("no `{key}` in this object"))
                        .with_help(format!("add `\"{key}\": {{...}}` (semantics.md §1 describes the format)")),
                );
            }
        }
        if spec.args_span.is_none() {
            self.push(
                Diagnostic::warning(
                    "ctool::import::missing-key",
                    "the file has no `args`; the reference's defaults are used",
                )
                .with_primary(spec.top_span, "no `args` in this object")
                .with_help("see the warnings about the single settings below"),
            );
        }
        self.missing_args(&spec);
        spec
    }

    /// Warnings for `args` entries whose absence means something other than
    /// ctool's default.
    fn missing_args(&mut self, spec: &Spec) {
        let span = spec.args_span.unwrap_or(spec.top_span);
        let a = &spec.args;
        let missing = |this: &mut Self, present: bool, key: &str, what: &str| {
            if !present {
                this.push(
                    Diagnostic::warning("ctool::import::missing-arg", format!("`args` has no `{key}`"))
                        .with_primary(span, format!("no `{key}` here"))
                        .with_help(what.to_string()),
                );
            }
        };
        missing(
            self,
            a.handling.is_some(),
            "pick_and_place_time",
            "the reference's default 0 s is written as `handling 0 s`",
        );
        missing(
            self,
            a.horizon.is_some(),
            "episode_done_time_sec",
            "the reference's default 0 s cannot be written (the horizon must be positive); ctool's default `horizon 1000 s` applies",
        );
        missing(
            self,
            a.dt.is_some(),
            "timestep_interval_sec",
            "the reference's default 0 s (event-driven time) is written as `dt 0 s`",
        );
        missing(
            self,
            a.wafers.is_some(),
            "wafer_count",
            "the reference's default 0 wafers cannot be written; ctool's default `wafers 1000` applies",
        );
        missing(
            self,
            a.sequential.is_some(),
            "use_sequential_action_selection",
            "the reference's default 0 is written as `options { selection free }`",
        );
        if spec.args_span.is_some() && a.reward.is_none() {
            self.push(
                Diagnostic::warning(
                    "ctool::import::missing-arg",
                    "`args` has no `reward_functions`; every reward weight is written as 0",
                )
                .with_primary(span, "no `reward_functions` here")
                .with_help("the reference needs at least `reward_wafer_progressing`; add the weights to the JSON"),
            );
        }
    }

    fn args(&mut self, v: &Value) -> Args {
        let mut a = Args::default();
        let Some(members) = self.members(v, "`args`", "`{\"pick_and_place_time\": 1.5}`") else {
            return a;
        };
        for m in members {
            let val = &m.value;
            match m.key.as_str() {
                "pick_and_place_time" => a.handling = self.number(val, "`pick_and_place_time`", "`1.5` (seconds)"),
                "unit_max_padding" => a.units_padding = self.number(val, "`unit_max_padding`", "`0`"),
                "transport_max_padding" => a.robots_padding = self.number(val, "`transport_max_padding`", "`0`"),
                "episode_done_time_sec" => a.horizon = self.number(val, "`episode_done_time_sec`", "`1000`"),
                "random_init_state_count" => a.random_init = self.number(val, "`random_init_state_count`", "`0`"),
                "enable_pair_action" => a.pair = self.flag(val, "`enable_pair_action`"),
                "init_full_wafer" => a.start_full = self.flag(val, "`init_full_wafer`"),
                "wafer_count" => a.wafers = self.number(val, "`wafer_count`", "`1000`"),
                "episode_log_periodic_count" => {
                    if let Some(n) = self.number(val, "`episode_log_periodic_count`", "`0`") {
                        if n.v != 0.0 {
                            self.push(
                                Diagnostic::warning(
                                    "ctool::import::ignored-key",
                                    "`episode_log_periodic_count` is ignored",
                                )
                                .with_primary(val.span, "only controls the reference's logging")
                                .with_help("ctool has no counterpart; the setting does not change the simulation"),
                            );
                        }
                    }
                }
                "timestep_interval_sec" => a.dt = self.number(val, "`timestep_interval_sec`", "`1.0` (seconds)"),
                "use_sequential_action_selection" => a.sequential = self.flag(val, "`use_sequential_action_selection`"),
                "reward_functions" => {
                    a.reward = Some(val.span);
                    self.rewards(val, &mut a.weights);
                }
                _ => self.unknown_key(m, "`args`", ARG_KEYS),
            }
        }
        a
    }

    fn rewards(&mut self, v: &Value, w: &mut [Option<Num>; 6]) {
        let Some(members) = self.members(
            v,
            "`reward_functions`",
            "`{\"reward_when_each_wafer_done\": 1, \"reward_wafer_progressing\": 0.01}`",
        ) else {
            return;
        };
        for m in members {
            let Some(i) = REWARD_TERMS.iter().position(|t| *t == m.key) else {
                let list = REWARD_TERMS.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                let help = match did_you_mean(&m.key, REWARD_TERMS.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`? (the reward terms are {list})"),
                    None => format!("the reward terms are {list}"),
                };
                self.push(
                    Diagnostic::error("ctool::import::unknown-reward", format!("unknown reward term `{}`", m.key))
                        .with_primary(m.key_span, "unknown term")
                        .with_help(help),
                );
                continue;
            };
            let Some(mut n) = self.number(&m.value, &format!("the weight of `{}`", m.key), "`0.01`") else {
                continue;
            };
            if n.v < 0.0 {
                self.push(
                    Diagnostic::warning(
                        "ctool::import::negative-weight",
                        format!("the weight of `{}` is negative; it is written as 0", m.key),
                    )
                    .with_primary(m.value.span, "negative")
                    .with_help("the reference skips every term whose weight is <= 0, so 0 behaves the same; penalties take positive weights"),
                );
                n.v = 0.0;
            }
            w[i] = Some(n);
        }
    }

    fn units(&mut self, v: &Value) -> Vec<Unit> {
        let mut out = Vec::new();
        let Some(members) = self.members(v, "`unit_list`", "`{\"PM1\": [\"unit\", [1500, 600, 0], 45]}`") else {
            return out;
        };
        const SHAPE: &str = "a unit_list entry is [type, [x, y, z], process_time]";
        const EXAMPLE: &str = "`\"PM1\": [\"unit\", [1500, 600, 0], 45]`";
        for m in members {
            let name_ok = is_name(&m.key, false);
            if !name_ok {
                self.bad_name(&m.key, m.key_span, "`unit_list`", false);
            }
            let what = format!("unit `{}`", m.key);
            let Some(fields) = self.array(&m.value, &what, EXAMPLE) else {
                continue;
            };
            if fields.len() != 3 {
                self.arity(&m.value, &what, fields.len(), SHAPE, EXAMPLE);
                continue;
            }
            let kind = match self.string(&fields[0], &format!("the type of {what}"), "`\"unit\"`") {
                Some("unit") => Some(UnitType::Unit),
                Some("airlock") => Some(UnitType::Airlock),
                Some("loadport") => Some(UnitType::LoadPort),
                Some(t) => {
                    let help = if t == "buffer" {
                        "the reference has no `buffer` type (it is commented out there): write a buffer as `[\"unit\", [x, y, z], 0]`".to_string()
                    } else {
                        match did_you_mean(t, UNIT_TYPES.iter().copied()) {
                            Some(s) => format!("did you mean `{s}`? (the types are `unit`, `airlock` and `loadport`)"),
                            None => "the types are `unit` (a process module or buffer), `airlock` and `loadport`"
                                .to_string(),
                        }
                    };
                    self.push(
                        Diagnostic::error(
                            "ctool::import::unknown-unit-type",
                            format!("unknown unit type `{t}` for {what}"),
                        )
                        .with_primary(fields[0].span, "unknown type")
                        .with_help(help),
                    );
                    None
                }
                None => None,
            };
            let pos = self.position(&fields[1], &m.key);
            let time = self.number(&fields[2], &format!("the process time of {what}"), "`45` (seconds)");
            let (Some(kind), Some(pos), Some(time)) = (kind, pos, time) else {
                continue;
            };
            if kind == UnitType::LoadPort && time.v != 0.0 {
                self.push(
                    Diagnostic::warning(
                        "ctool::import::loadport-process",
                        format!("the process time of load port `{}` is ignored", m.key),
                    )
                    .with_primary(time.span, "not 0")
                    .with_help(
                        "a load port hands wafers out and takes them back at once; ctool gives it no process time",
                    ),
                );
            }
            if !name_ok {
                continue;
            }
            out.push(Unit {
                name: m.key.clone(),
                key_span: m.key_span,
                span: m.value.span,
                kind,
                pos,
                pos_span: fields[1].span,
                time,
            });
        }
        out
    }

    fn robots(&mut self, v: &Value) -> Vec<Robot> {
        let mut out = Vec::new();
        let Some(members) = self.members(v, "`transport_robot_list`", "`{\"VTM\": [2, 1000, [2000, 1000, 0]]}`") else {
            return out;
        };
        const SHAPE: &str = "a transport_robot_list entry is [arm_count, speed_mm/s, [x, y, z]]";
        const EXAMPLE: &str = "`\"VTM\": [2, 1000, [2000, 1000, 0]]`";
        for m in members {
            let name_ok = is_name(&m.key, false);
            if !name_ok {
                self.bad_name(&m.key, m.key_span, "`transport_robot_list`", false);
            }
            let what = format!("robot `{}`", m.key);
            let Some(fields) = self.array(&m.value, &what, EXAMPLE) else {
                continue;
            };
            if fields.len() != 3 {
                self.arity(&m.value, &what, fields.len(), SHAPE, EXAMPLE);
                continue;
            }
            let arms = self.number(&fields[0], &format!("the arm count of {what}"), "`2`");
            let speed = self.number(&fields[1], &format!("the speed of {what}"), "`1000` (mm/s)");
            let pos = self.position(&fields[2], &m.key);
            let (Some(arms), Some(speed), Some(pos)) = (arms, speed, pos) else {
                continue;
            };
            if !name_ok {
                continue;
            }
            out.push(Robot {
                name: m.key.clone(),
                key_span: m.key_span,
                span: m.value.span,
                arms,
                speed,
                pos,
                pos_span: fields[2].span,
            });
        }
        out
    }

    fn steps(&mut self, v: &Value) -> Vec<Step> {
        let mut out: Vec<Step> = Vec::new();
        let Some(members) = self.members(
            v,
            "`waypoint_list`",
            "`{\"1\": [\"LoadPort\"], \"2\": [\"Chamber*\"], \"3\": [\"LoadPort\"]}`",
        ) else {
            return out;
        };
        let mut ok = true;
        for m in members {
            let Ok(k) = m.key.trim().parse::<u64>() else {
                self.push(
                    Diagnostic::error(
                        "ctool::import::bad-step",
                        format!("waypoint key `{}` is not a step number", m.key),
                    )
                    .with_primary(m.key_span, "expected a step number")
                    .with_help(
                        "the keys of waypoint_list are the recipe step numbers \"1\", \"2\", ..., in flow order",
                    ),
                );
                ok = false;
                continue;
            };
            if let Some(first) = out.iter().find(|s| s.k == k) {
                let first = first.key_span;
                self.push(
                    Diagnostic::error(
                        "ctool::import::duplicate-key",
                        format!("step {k} appears twice in `waypoint_list`"),
                    )
                    .with_primary(m.key_span, "given again here")
                    .with_label(first, "first given here")
                    .with_help("every step number appears once"),
                );
                ok = false;
                continue;
            }
            let what = format!("waypoint {}", m.key);
            let Some(items) = self.name_list(&m.value, &what, "`[\"Chamber1.*\"]`", true) else {
                ok = false;
                continue;
            };
            if items.is_empty() {
                self.push(
                    Diagnostic::error("ctool::import::empty-step", format!("step {k} lists no unit"))
                        .with_primary(m.value.span, "empty")
                        .with_help("list the units (names or patterns) a wafer visits at this step"),
                );
                ok = false;
                continue;
            }
            out.push(Step { k, key_span: m.key_span, items, span: m.value.span });
        }
        if !ok {
            return out;
        }
        if out.is_empty() {
            self.push(
                Diagnostic::error("ctool::import::empty-step", "`waypoint_list` lists no step")
                    .with_primary(v.span, "no steps")
                    .with_help("list the recipe steps as \"1\": [...], \"2\": [...], ..."),
            );
            return out;
        }
        out.sort_by_key(|s| s.k);
        for (i, s) in out.iter().enumerate() {
            let want = i as u64 + 1;
            if s.k != want {
                let (msg, label) = if i == 0 {
                    (format!("`waypoint_list` has no step 1 (it starts at {})", s.k), "the first step".to_string())
                } else {
                    (format!("`waypoint_list` has no step {want}"), format!("the step after {i}"))
                };
                self.push(
                    Diagnostic::error("ctool::import::step-gap", msg)
                        .with_primary(s.key_span, label)
                        .with_help("number the steps 1, 2, ..., K without gaps (the recipe is 1 -> 2 -> ... -> K)"),
                );
                break;
            }
        }
        out
    }

    fn actions(&mut self, v: &Value, robots: &[Robot]) -> Vec<RobotActions> {
        let mut out = Vec::new();
        let Some(members) =
            self.members(v, "`action_list`", "`{\"VTM\": [[\"no_op\", 0, [\"\"]], [\"pick\", 1, [\"Chamber*\"]]]}`")
        else {
            return out;
        };
        const SHAPE: &str = "an action entry is [command, arm_index, [targets]]";
        const EXAMPLE: &str = "`[\"pick\", 1, [\"Chamber*\"]]`";
        // (index in transport_robot_list, key span, name) of the previous robot.
        let mut last: Option<(usize, Span, String)> = None;
        for m in members {
            let ri = robots.iter().position(|r| r.name == m.key);
            match ri {
                None => {
                    let help = match did_you_mean(&m.key, robots.iter().map(|r| r.name.as_str())) {
                        Some(s) => {
                            format!("did you mean `{s}`? (action_list is keyed by the robots of transport_robot_list)")
                        }
                        None => "action_list is keyed by the robots of transport_robot_list; declare the robot there"
                            .to_string(),
                    };
                    self.push(
                        Diagnostic::error(
                            "ctool::import::unknown-robot",
                            format!(
                                "`action_list` names robot `{}`, which transport_robot_list does not declare",
                                m.key
                            ),
                        )
                        .with_primary(m.key_span, "unknown robot")
                        .with_help(help),
                    );
                }
                Some(ri) => {
                    if let Some((li, _, lname)) = &last {
                        if ri < *li {
                            let lname = lname.clone();
                            self.push(
                                Diagnostic::error(
                                    "ctool::import::robot-order",
                                    format!(
                                        "`action_list` lists robot `{}` after `{lname}`, but transport_robot_list declares it before",
                                        m.key
                                    ),
                                )
                                .with_primary(m.key_span, format!("out of order: comes after `{lname}` here"))
                                .with_label(robots[ri].key_span, format!("`{}` is declared before `{lname}` here", m.key))
                                .with_help("list the robots of action_list in the order of transport_robot_list: ctool's action order follows the robots' declaration (= decision) order, so it cannot keep a different one"),
                            );
                        }
                    }
                    if last.as_ref().is_none_or(|l| ri > l.0) {
                        last = Some((ri, m.key_span, m.key.clone()));
                    }
                }
            }
            let what = format!("the actions of `{}`", m.key);
            let Some(list) = self.array(&m.value, &what, &format!("`[{}]`", &EXAMPLE[1..EXAMPLE.len() - 1])) else {
                continue;
            };
            let mut entries = Vec::new();
            for e in list {
                let what = format!("an action of `{}`", m.key);
                let Some(fields) = self.array(e, &what, EXAMPLE) else {
                    continue;
                };
                if fields.len() != 3 {
                    self.arity(e, &what, fields.len(), SHAPE, EXAMPLE);
                    continue;
                }
                let cmd = match self.string(&fields[0], "a command", "`\"pick\"`") {
                    Some("no_op") => Some(Cmd::NoOp),
                    Some("pick") => Some(Cmd::Pick),
                    Some("place") => Some(Cmd::Place),
                    Some("move") => Some(Cmd::Move),
                    Some(c) => {
                        let help = match did_you_mean(c, COMMANDS.iter().copied()) {
                            Some(s) => {
                                format!("did you mean `{s}`? (the commands are `no_op`, `pick`, `place` and `move`)")
                            }
                            None => "the commands are `no_op`, `pick`, `place` and `move`".to_string(),
                        };
                        self.push(
                            Diagnostic::error(
                                "ctool::import::unknown-command",
                                format!("unknown command `{c}` in {what}"),
                            )
                            .with_primary(fields[0].span, "unknown command")
                            .with_help(help),
                        );
                        None
                    }
                    None => None,
                };
                let arm = self.number(&fields[1], "an arm index", "`1`");
                let targets = if cmd == Some(Cmd::NoOp) {
                    // The no-op's target list (`[""]`) is not a list of names.
                    self.array(&fields[2], "the targets of a no_op", "`[\"\"]`");
                    Some(Vec::new())
                } else {
                    self.name_list(&fields[2], "a target list", "`[\"Chamber*\"]`", true)
                };
                let (Some(cmd), Some(arm), Some(targets)) = (cmd, arm, targets) else {
                    continue;
                };
                if cmd == Cmd::Move && arm.v != 0.0 {
                    self.push(
                        Diagnostic::warning(
                            "ctool::import::move-arm",
                            format!("the arm index of a move of `{}` is dropped", m.key),
                        )
                        .with_primary(arm.span, "not 0")
                        .with_help("a ctool `move` carries no arm (its actions have arm 0, like the reference's shipped moves)"),
                    );
                }
                if cmd != Cmd::NoOp && targets.is_empty() {
                    self.push(
                        Diagnostic::warning(
                            "ctool::import::no-targets",
                            format!("an action entry of `{}` has no target and is skipped", m.key),
                        )
                        .with_primary(fields[2].span, "empty")
                        .with_help("an entry creates one action per target, so this one creates none"),
                    );
                    continue;
                }
                entries.push(Entry { cmd, arm, targets, span: e.span });
            }
            let noops: Vec<&Entry> = entries.iter().filter(|e| e.cmd == Cmd::NoOp).collect();
            if noops.len() > 1 {
                self.push(
                    Diagnostic::error(
                        "ctool::import::duplicate-noop",
                        format!("robot `{}` has more than one `no_op`", m.key),
                    )
                    .with_primary(noops[1].span, "second `no_op`")
                    .with_label(noops[0].span, "first `no_op`")
                    .with_help("ctool gives every robot exactly one no-op action; remove the others"),
                );
            }
            if ri.is_some() {
                out.push(RobotActions { name: m.key.clone(), key_span: m.key_span, span: m.value.span, entries });
            }
        }
        // A robot without a no_op gets one from ctool.
        for r in robots {
            let acts = out.iter().find(|a| a.name == r.name);
            if acts.is_some_and(|a| a.entries.iter().any(|e| e.cmd == Cmd::NoOp)) {
                continue;
            }
            let (span, what) = match acts {
                Some(a) => (a.key_span, "has no `no_op` entry"),
                None => (r.key_span, "has no entry in `action_list`"),
            };
            self.push(
                Diagnostic::warning(
                    "ctool::import::implicit-noop",
                    format!("robot `{}` {what}; ctool gives it a no-op action", r.name),
                )
                .with_primary(span, "no `no_op`")
                .with_help(format!(
                    "ctool gives every robot one no-op, first in its actions: the action indices of `{}` and of the robots after it are one higher than in the reference",
                    r.name
                )),
            );
        }
        out
    }

    fn deadlocks(&mut self, v: &Value) -> Vec<Deadlock> {
        let mut out = Vec::new();
        let example = "`[{\"transport\": [\"VTM.1\", \"VTM.2\"], \"unit\": [\"Chamber1.*\"], \"waypoint\": [2]}]`";
        let Some(list) = self.array(v, "`deadlock`", example) else {
            return out;
        };
        for e in list {
            let Some(members) = self.members(e, "a deadlock entry", &example[2..example.len() - 2]) else {
                continue;
            };
            let mut ok = true;
            let mut holding: Option<(Vec<Str>, Span)> = None;
            let mut full: Option<(Vec<Str>, Span)> = None;
            let mut steps: Option<(Vec<Num>, Span)> = None;
            for m in members {
                match m.key.as_str() {
                    "transport" => match self.name_list(&m.value, "`transport`", "`[\"VTM.1\", \"VTM.2\"]`", false) {
                        Some(v) => holding = Some((v, m.value.span)),
                        None => ok = false,
                    },
                    "unit" => match self.name_list(&m.value, "`unit`", "`[\"Chamber1.*\"]`", true) {
                        Some(v) => full = Some((v, m.value.span)),
                        None => ok = false,
                    },
                    "waypoint" => {
                        let Some(items) = self.array(&m.value, "`waypoint`", "`[2]`") else {
                            ok = false;
                            continue;
                        };
                        let mut v = Vec::new();
                        for it in items {
                            match self.number(it, "a waypoint of a deadlock entry", "`2`") {
                                Some(n) => v.push(n),
                                None => ok = false,
                            }
                        }
                        steps = Some((v, m.value.span));
                    }
                    _ => {
                        self.unknown_key(m, "a deadlock entry", DEADLOCK_KEYS);
                        ok = false;
                    }
                }
            }
            if !ok {
                continue;
            }
            let mut missing = false;
            for (present, key, ex) in [
                (holding.is_some(), "transport", "\"transport\": [\"VTM.1\", \"VTM.2\"]"),
                (steps.is_some(), "waypoint", "\"waypoint\": [2]"),
            ] {
                if !present {
                    self.push(
                        Diagnostic::error("ctool::import::missing-key", format!("a deadlock entry has no `{key}`"))
                            .with_primary(e.span, format!("no `{key}`"))
                            .with_help(format!("add e.g. `{ex}`")),
                    );
                    missing = true;
                }
            }
            if missing {
                continue;
            }
            let (holding, holding_span) = holding.unwrap_or_default();
            let (steps, steps_span) = steps.unwrap_or_default();
            let (full, full_span) = full.unwrap_or_default();
            if holding.is_empty() || steps.is_empty() {
                let (what, span) = if holding.is_empty() {
                    ("no robot arm: it applies to no robot", holding_span)
                } else {
                    ("no waypoint: it matches no pick", steps_span)
                };
                self.push(
                    Diagnostic::warning(
                        "ctool::import::inert-deadlock",
                        format!("a deadlock entry lists {what}, and is skipped"),
                    )
                    .with_primary(span, "empty")
                    .with_help("the reference never applies such an entry, so leaving it out changes nothing"),
                );
                continue;
            }
            out.push(Deadlock { holding, holding_span, full, full_span, steps, steps_span, span: e.span });
        }
        out
    }
}

// -------------------------------------------------------------- generation

/// Generated text and, for each piece of it, the JSON span it came from.
struct Out {
    text: String,
    map: Vec<(Span, Span)>,
}

impl Out {
    fn push(&mut self, s: &str) {
        self.text.push_str(s);
    }
    fn pos(&self) -> usize {
        self.text.len()
    }
    /// Writes `s` as coming from the JSON at `json`.
    fn tok(&mut self, s: &str, json: Span) {
        let start = self.pos();
        self.push(s);
        self.map.push((Span::new(start, self.pos()), json));
    }
    /// Records that the text from `start` to here came from `json`.
    fn from(&mut self, start: usize, json: Span) {
        self.map.push((Span::new(start, self.pos()), json));
    }
    /// Ends a paragraph: one blank line unless at the start of a block.
    fn blank(&mut self) {
        if !self.text.ends_with("{\n") && !self.text.ends_with("\n\n") {
            self.push("\n");
        }
    }
    fn names(&mut self, items: &[Str]) {
        for (i, s) in items.iter().enumerate() {
            if i > 0 {
                self.push(", ");
            }
            self.tok(&s.text, s.span);
        }
    }
    fn position(&mut self, pos: &[Num], span: Span) {
        let start = self.pos();
        self.push("(");
        for (i, c) in pos.iter().enumerate() {
            if i > 0 {
                self.push(", ");
            }
            self.tok(&fmt_num(c.v), c.span);
        }
        self.push(")");
        self.from(start, span);
    }
    /// `    key value` on a line of its own inside a settings block.
    fn setting(&mut self, key: &str, value: &str, json: Option<Span>, fallback: Span) {
        self.push("        ");
        let start = self.pos();
        self.push(key);
        self.push(" ");
        self.push(value);
        self.from(start, json.unwrap_or(fallback));
        self.push("\n");
    }
}

fn family(name: &str) -> &str {
    name.split('.').next().unwrap_or(name)
}

fn generate(spec: &Spec, tool: &str, file: &str) -> Out {
    let mut o = Out { text: String::new(), map: Vec::new() };
    let a = &spec.args;
    let args_span = spec.args_span.unwrap_or(spec.top_span);
    let comment_file: String = file.chars().map(|c| if c.is_control() { ' ' } else { c }).collect();
    o.push(&format!("// Imported from {comment_file} by ctoolc import.\n"));
    o.push("tool ");
    o.tok(tool, spec.units_span.unwrap_or(spec.top_span));
    o.push(" {\n");

    // Global settings.
    let line = |o: &mut Out, text: &str, json: Span| {
        o.push("    ");
        o.tok(text, json);
        o.push("\n");
    };
    let handling = a.handling.map_or(0.0, |n| n.v);
    line(&mut o, &format!("handling {} s", fmt_num(handling)), a.handling.map_or(args_span, |n| n.span));
    line(&mut o, "variation 10 %", args_span);
    let full = a.start_full.is_some_and(|f| f.on);
    line(&mut o, if full { "start full" } else { "start empty" }, a.start_full.map_or(args_span, |f| f.span));
    o.blank();

    let block_start = |o: &mut Out, kw: &str| -> usize {
        o.push("    ");
        let start = o.pos();
        o.push(kw);
        o.push(" {\n");
        start
    };
    let block_end = |o: &mut Out, start: usize, json: Span| {
        o.push("    }");
        o.from(start, json);
        o.push("\n");
    };

    // run
    let start = block_start(&mut o, "run");
    if let Some(h) = a.horizon {
        o.setting("horizon", &format!("{} s", fmt_num(h.v)), Some(h.span), args_span);
    }
    let dt = a.dt.map_or(0.0, |n| n.v);
    o.setting("dt", &format!("{} s", fmt_num(dt)), a.dt.map(|n| n.span), args_span);
    block_end(&mut o, start, args_span);

    // reward
    let reward_span = a.reward.unwrap_or(args_span);
    let start = block_start(&mut o, "reward");
    for (i, key) in RewardWeights::KEYS.iter().enumerate() {
        let w = a.weights[i];
        o.setting(key, &fmt_num(w.map_or(0.0, |n| n.v)), w.map(|n| n.span), reward_span);
    }
    block_end(&mut o, start, reward_span);

    // padding
    let units = a.units_padding.filter(|n| n.v != 0.0);
    let robots = a.robots_padding.filter(|n| n.v != 0.0);
    if units.is_some() || robots.is_some() {
        let start = block_start(&mut o, "padding");
        if let Some(n) = units {
            o.setting("units", &fmt_num(n.v), Some(n.span), args_span);
        }
        if let Some(n) = robots {
            o.setting("robots", &fmt_num(n.v), Some(n.span), args_span);
        }
        block_end(&mut o, start, args_span);
    }

    // options
    let sequential = a.sequential.is_some_and(|f| f.on);
    let pair = a.pair.is_some_and(|f| f.on);
    let random = a.random_init.filter(|n| n.v != 0.0);
    if !sequential || pair || random.is_some() {
        let start = block_start(&mut o, "options");
        if !sequential {
            o.setting("selection", "free", a.sequential.map(|f| f.span), args_span);
        }
        if pair {
            o.setting("pair_actions", "on", a.pair.map(|f| f.span), args_span);
        }
        if let Some(n) = random {
            o.setting("random_init_states", &fmt_num(n.v), Some(n.span), args_span);
        }
        block_end(&mut o, start, args_span);
    }
    o.blank();

    // Modules.
    let paragraphs = spec.units.len() > PARAGRAPH_THRESHOLD;
    for (i, u) in spec.units.iter().enumerate() {
        if paragraphs && i > 0 && family(&spec.units[i - 1].name) != family(&u.name) {
            o.blank();
        }
        o.push("    ");
        let start = o.pos();
        let kw = match u.kind {
            UnitType::LoadPort => "loadport",
            UnitType::Airlock => "airlock",
            UnitType::Unit if u.time.v == 0.0 => "buffer",
            UnitType::Unit => "module",
        };
        o.push(kw);
        o.push(" ");
        o.tok(&u.name, u.key_span);
        o.push(" at ");
        o.position(&u.pos, u.pos_span);
        match u.kind {
            UnitType::LoadPort => {
                if let Some(w) = a.wafers {
                    o.push(" ");
                    o.tok(&format!("wafers {}", fmt_num(w.v)), w.span);
                }
            }
            UnitType::Unit if u.time.v == 0.0 => {}
            _ => {
                o.push(" process ");
                o.tok(&format!("{} s", fmt_num(u.time.v)), u.time.span);
            }
        }
        o.from(start, u.span);
        o.push("\n");
    }
    o.blank();

    // Robots.
    for r in &spec.robots {
        o.push("    ");
        let start = o.pos();
        o.push("robot ");
        o.tok(&r.name, r.key_span);
        o.push(" arms ");
        o.tok(&fmt_num(r.arms.v), r.arms.span);
        o.push(" speed ");
        o.tok(&format!("{} mm/s", fmt_num(r.speed.v)), r.speed.span);
        o.push(" at ");
        o.position(&r.pos, r.pos_span);
        o.from(start, r.span);
        o.push(" {\n");
        if let Some(acts) = spec.actions.iter().find(|x| x.name == r.name) {
            reach(&mut o, acts);
        }
        o.push("    }");
        o.from(start, spec.actions.iter().find(|x| x.name == r.name).map_or(r.span, |x| x.span));
        o.push("\n");
    }
    o.blank();

    // Recipe.
    if !spec.steps.is_empty() {
        o.push("    ");
        let start = o.pos();
        o.push("recipe ");
        for (i, s) in spec.steps.iter().enumerate() {
            if i > 0 {
                o.push(" -> ");
            }
            let st = o.pos();
            if s.items.len() == 1 {
                o.names(&s.items);
            } else {
                o.push("[");
                o.names(&s.items);
                o.push("]");
            }
            o.from(st, s.span);
        }
        o.from(start, spec.steps_span.unwrap_or(spec.top_span));
        o.push("\n");
    }
    o.blank();

    // Deadlock patterns.
    for d in &spec.deadlocks {
        o.push("    ");
        let start = o.pos();
        o.push("deadlock {\n");
        o.push("        ");
        let c = o.pos();
        o.push("holding ");
        o.names(&d.holding);
        o.from(c, d.holding_span);
        o.push("\n");
        if !d.full.is_empty() {
            o.push("        ");
            let c = o.pos();
            o.push("full ");
            o.names(&d.full);
            o.from(c, d.full_span);
            o.push("\n");
        }
        o.push("        ");
        let c = o.pos();
        o.push("step ");
        for (i, n) in d.steps.iter().enumerate() {
            if i > 0 {
                o.push(", ");
            }
            o.tok(&fmt_num(n.v), n.span);
        }
        o.from(c, d.steps_span);
        o.push("\n");
        o.push("    }");
        o.from(start, d.span);
        o.push("\n");
    }
    while o.text.ends_with("\n\n") {
        o.text.pop();
    }
    o.push("}\n");
    o
}

/// The reach clauses of one robot: consecutive pick (place) entries with the
/// same target list become one clause with several arms; a leading `no_op`
/// is implicit, one elsewhere becomes `noop`.
fn reach(o: &mut Out, acts: &RobotActions) {
    let entries = &acts.entries;
    let mut i = 0;
    if entries.first().is_some_and(|e| e.cmd == Cmd::NoOp) {
        i = 1;
    }
    while i < entries.len() {
        let e = &entries[i];
        o.push("        ");
        let start = o.pos();
        match e.cmd {
            Cmd::NoOp => {
                o.push("noop");
                i += 1;
            }
            Cmd::Move => {
                o.push("move to ");
                o.names(&e.targets);
                i += 1;
            }
            Cmd::Pick | Cmd::Place => {
                let mut j = i + 1;
                while j < entries.len()
                    && entries[j].cmd == e.cmd
                    && entries[j].targets.len() == e.targets.len()
                    && entries[j].targets.iter().zip(&e.targets).all(|(a, b)| a.text == b.text)
                {
                    j += 1;
                }
                o.push(if e.cmd == Cmd::Pick { "pick arm " } else { "place arm " });
                for (k, x) in entries[i..j].iter().enumerate() {
                    if k > 0 {
                        o.push(", ");
                    }
                    o.tok(&fmt_num(x.arm.v), x.arm.span);
                }
                o.push(if e.cmd == Cmd::Pick { " from " } else { " into " });
                o.names(&e.targets);
                i = j;
            }
        }
        o.from(start, e.span);
        o.push("\n");
    }
}

// -------------------------------------------------------------------- JSON

/// A JSON reader that keeps key order and the byte span of every value.
mod json {
    use ctool_grammar::ast::Span;
    use ctool_grammar::diag::Diagnostic;

    /// What a value is.
    #[derive(Clone, Debug, PartialEq)]
    pub enum Kind {
        /// `null`
        Null,
        /// `true` / `false`
        Bool(bool),
        /// Any number, as `f64`.
        Number(f64),
        /// A string, escapes decoded.
        String(String),
        /// An array.
        Array(Vec<Value>),
        /// An object, members in source order (duplicates kept).
        Object(Vec<Member>),
    }

    /// A value and the bytes it was read from.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Value {
        /// The value.
        pub kind: Kind,
        /// From its first to one past its last byte (quotes and brackets included).
        pub span: Span,
    }

    /// `"key": value`
    #[derive(Clone, Debug, PartialEq)]
    pub struct Member {
        /// The key, escapes decoded.
        pub key: String,
        /// The key's span, quotes included.
        pub key_span: Span,
        /// The value.
        pub value: Value,
    }

    const MAX_DEPTH: usize = 128;

    /// Parses one JSON value (RFC 8259; a leading byte-order mark is skipped).
    pub fn parse(src: &str) -> Result<Value, Diagnostic> {
        let mut p = Parser { src, b: src.as_bytes(), pos: 0, depth: 0 };
        if src.starts_with('\u{feff}') {
            p.pos = 3;
        }
        p.ws();
        if p.pos >= p.b.len() {
            return Err(bad(
                Span::new(p.b.len(), p.b.len()),
                "the file is empty",
                "expected a JSON object",
                "the reference format is one JSON object with `args`, `unit_list`, ...",
            ));
        }
        let v = p.value()?;
        p.ws();
        if p.pos < p.b.len() {
            return Err(bad(
                p.token(p.pos),
                "unexpected text after the end of the JSON value",
                "after the end",
                "the file holds exactly one JSON object; remove what follows its closing `}`",
            ));
        }
        Ok(v)
    }

    fn bad(span: Span, msg: &str, label: &str, help: &str) -> Diagnostic {
        Diagnostic::error("ctool::import::bad-json", format!("invalid JSON: {msg}"))
            .with_primary(span, label)
            .with_help(help)
    }

    struct Parser<'a> {
        src: &'a str,
        b: &'a [u8],
        pos: usize,
        depth: usize,
    }

    impl Parser<'_> {
        fn peek(&self) -> Option<u8> {
            self.b.get(self.pos).copied()
        }

        fn ws(&mut self) {
            while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.peek() {
                self.pos += 1;
            }
        }

        /// The span of the token starting at `pos`: a word, a number-like
        /// run, or one character.
        fn token(&self, pos: usize) -> Span {
            if pos >= self.b.len() {
                return Span::new(self.b.len(), self.b.len());
            }
            if self.b[pos] == b'"' {
                let mut e = pos + 1;
                while e < self.b.len() && !matches!(self.b[e], b'"' | b'\n') {
                    e += if self.b[e] == b'\\' { 2 } else { 1 };
                }
                if e < self.b.len() && self.b[e] == b'"' {
                    return Span::new(pos, e + 1);
                }
            }
            let word = |c: u8| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'+' | b'-');
            if word(self.b[pos]) {
                let mut e = pos;
                while e < self.b.len() && word(self.b[e]) {
                    e += 1;
                }
                return Span::new(pos, e);
            }
            let len = self.src[pos..].chars().next().map_or(1, char::len_utf8);
            Span::new(pos, pos + len)
        }

        fn eof(&self, open: usize, what: char) -> Diagnostic {
            let close = if what == '{' { '}' } else { ']' };
            bad(
                Span::new(open, open + 1),
                &format!("the file ends before this `{what}` is closed"),
                &format!("this `{what}` is never closed"),
                &format!("add the missing `{close}`"),
            )
            .with_label(Span::new(self.b.len(), self.b.len()), "the file ends here")
        }

        fn enter(&mut self, open: usize) -> Result<(), Diagnostic> {
            self.depth += 1;
            if self.depth > MAX_DEPTH {
                return Err(bad(
                    Span::new(open, open + 1),
                    "nested too deeply",
                    "too deep",
                    &format!("at most {MAX_DEPTH} nested arrays and objects are read"),
                ));
            }
            Ok(())
        }

        fn value(&mut self) -> Result<Value, Diagnostic> {
            let start = self.pos;
            match self.peek() {
                None => Err(bad(
                    Span::new(start, start),
                    "unexpected end of file",
                    "expected a value",
                    "the file ends in the middle of the JSON text",
                )),
                Some(b'{') => self.object(),
                Some(b'[') => self.array(),
                Some(b'"') => {
                    let (s, span) = self.string()?;
                    Ok(Value { kind: Kind::String(s), span })
                }
                Some(b'-' | b'0'..=b'9') => self.number(),
                Some(c) if c.is_ascii_alphabetic() => {
                    let mut e = start;
                    while e < self.b.len() && (self.b[e].is_ascii_alphanumeric() || self.b[e] == b'_') {
                        e += 1;
                    }
                    let span = Span::new(start, e);
                    let kind = match &self.src[start..e] {
                        "true" => Kind::Bool(true),
                        "false" => Kind::Bool(false),
                        "null" => Kind::Null,
                        w => {
                            let help = match w {
                                "True" | "False" => "JSON writes booleans as `true` and `false`".to_string(),
                                "None" => "JSON writes `null`".to_string(),
                                "NaN" | "Infinity" => "JSON has no NaN or Infinity; write a number".to_string(),
                                _ => format!("a string is written in double quotes: \"{w}\""),
                            };
                            return Err(bad(span, &format!("`{w}` is not a JSON value"), "not a value", &help));
                        }
                    };
                    self.pos = e;
                    Ok(Value { kind, span })
                }
                Some(c) => {
                    let help = if c == b'\'' {
                        "JSON strings are written in double quotes"
                    } else {
                        "a value is an object `{...}`, an array `[...]`, a string `\"...\"`, a number, `true`, `false` or `null`"
                    };
                    Err(bad(self.token(start), "expected a value", "expected a value here", help))
                }
            }
        }

        fn object(&mut self) -> Result<Value, Diagnostic> {
            let open = self.pos;
            self.enter(open)?;
            self.pos += 1;
            let mut members = Vec::new();
            self.ws();
            if self.peek() == Some(b'}') {
                self.pos += 1;
                self.depth -= 1;
                return Ok(Value { kind: Kind::Object(members), span: Span::new(open, self.pos) });
            }
            let mut comma: Option<usize> = None;
            loop {
                self.ws();
                match self.peek() {
                    Some(b'"') => {}
                    Some(b'}') if comma.is_some() => {
                        let c = comma.unwrap_or(open);
                        return Err(bad(
                            Span::new(c, c + 1),
                            "trailing comma",
                            "no member follows this comma",
                            "JSON allows no comma after the last member of an object; remove it",
                        ));
                    }
                    None => return Err(self.eof(open, '{')),
                    Some(_) => {
                        return Err(bad(
                            self.token(self.pos),
                            "expected a key in double quotes",
                            "expected `\"key\"`",
                            "object members are written `\"key\": value`",
                        ))
                    }
                }
                let (key, key_span) = self.string()?;
                self.ws();
                match self.peek() {
                    Some(b':') => self.pos += 1,
                    None => return Err(self.eof(open, '{')),
                    Some(_) => {
                        return Err(bad(
                            self.token(self.pos),
                            "expected `:` after the key",
                            "expected `:`",
                            &format!("write `\"{key}\": value`"),
                        ))
                    }
                }
                self.ws();
                if self.peek().is_none() {
                    return Err(self.eof(open, '{'));
                }
                let value = self.value()?;
                members.push(Member { key, key_span, value });
                self.ws();
                match self.peek() {
                    Some(b',') => {
                        comma = Some(self.pos);
                        self.pos += 1;
                    }
                    Some(b'}') => {
                        self.pos += 1;
                        break;
                    }
                    None => return Err(self.eof(open, '{')),
                    Some(_) => {
                        return Err(bad(
                            self.token(self.pos),
                            "expected `,` or `}` after a member",
                            "expected `,` or `}`",
                            "separate the members of an object with commas",
                        ))
                    }
                }
            }
            self.depth -= 1;
            Ok(Value { kind: Kind::Object(members), span: Span::new(open, self.pos) })
        }

        fn array(&mut self) -> Result<Value, Diagnostic> {
            let open = self.pos;
            self.enter(open)?;
            self.pos += 1;
            let mut items = Vec::new();
            self.ws();
            if self.peek() == Some(b']') {
                self.pos += 1;
                self.depth -= 1;
                return Ok(Value { kind: Kind::Array(items), span: Span::new(open, self.pos) });
            }
            let mut comma: Option<usize> = None;
            loop {
                self.ws();
                match (self.peek(), comma) {
                    (None, _) => return Err(self.eof(open, '[')),
                    (Some(b']'), Some(c)) => {
                        return Err(bad(
                            Span::new(c, c + 1),
                            "trailing comma",
                            "no value follows this comma",
                            "JSON allows no comma after the last item of an array; remove it",
                        ))
                    }
                    _ => {}
                }
                items.push(self.value()?);
                self.ws();
                match self.peek() {
                    Some(b',') => {
                        comma = Some(self.pos);
                        self.pos += 1;
                    }
                    Some(b']') => {
                        self.pos += 1;
                        break;
                    }
                    None => return Err(self.eof(open, '[')),
                    Some(_) => {
                        return Err(bad(
                            self.token(self.pos),
                            "expected `,` or `]` after an item",
                            "expected `,` or `]`",
                            "separate the items of an array with commas",
                        ))
                    }
                }
            }
            self.depth -= 1;
            Ok(Value { kind: Kind::Array(items), span: Span::new(open, self.pos) })
        }

        fn string(&mut self) -> Result<(String, Span), Diagnostic> {
            let open = self.pos;
            self.pos += 1;
            let mut out = String::new();
            let mut run = self.pos;
            loop {
                let Some(c) = self.peek() else {
                    return Err(bad(
                        Span::new(open, self.b.len()),
                        "unterminated string",
                        "this string is never closed",
                        "end the string with `\"`",
                    ));
                };
                match c {
                    b'"' => {
                        out.push_str(&self.src[run..self.pos]);
                        self.pos += 1;
                        return Ok((out, Span::new(open, self.pos)));
                    }
                    b'\\' => {
                        out.push_str(&self.src[run..self.pos]);
                        let esc = self.pos;
                        self.pos += 1;
                        let e = self.peek();
                        self.pos += 1;
                        match e {
                            Some(b'"') => out.push('"'),
                            Some(b'\\') => out.push('\\'),
                            Some(b'/') => out.push('/'),
                            Some(b'b') => out.push('\u{8}'),
                            Some(b'f') => out.push('\u{c}'),
                            Some(b'n') => out.push('\n'),
                            Some(b'r') => out.push('\r'),
                            Some(b't') => out.push('\t'),
                            Some(b'u') => {
                                let hi = self.hex4(esc)?;
                                let ch = if (0xD800..0xDC00).contains(&hi)
                                    && self.b.get(self.pos) == Some(&b'\\')
                                    && self.b.get(self.pos + 1) == Some(&b'u')
                                {
                                    let save = self.pos;
                                    self.pos += 2;
                                    let lo = self.hex4(save)?;
                                    if (0xDC00..0xE000).contains(&lo) {
                                        char::from_u32(0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00))
                                    } else {
                                        self.pos = save;
                                        None
                                    }
                                } else {
                                    char::from_u32(hi)
                                };
                                out.push(ch.unwrap_or('\u{fffd}'));
                            }
                            _ => {
                                let end = (esc + 1 + self.src[esc + 1..].chars().next().map_or(0, char::len_utf8))
                                    .min(self.b.len());
                                return Err(bad(
                                    Span::new(esc, end),
                                    "invalid escape in a string",
                                    "invalid escape",
                                    "the escapes are \\\" \\\\ \\/ \\b \\f \\n \\r \\t and \\uXXXX",
                                ));
                            }
                        }
                        run = self.pos;
                    }
                    b'\n' => {
                        return Err(bad(
                            Span::new(open, self.pos),
                            "unterminated string",
                            "this string is never closed",
                            "end the string with `\"` on the same line (write a line break as \\n)",
                        ))
                    }
                    c if c < 0x20 => {
                        return Err(bad(
                            Span::new(self.pos, self.pos + 1),
                            "control character in a string",
                            "not allowed in a string",
                            "write it as an escape such as \\t",
                        ))
                    }
                    _ => self.pos += 1,
                }
            }
        }

        /// Four hex digits after `\u`; `esc` is the offset of the backslash.
        fn hex4(&mut self, esc: usize) -> Result<u32, Diagnostic> {
            let end = self.pos + 4;
            let digits = self.b.get(self.pos..end).filter(|d| d.iter().all(u8::is_ascii_hexdigit));
            match digits {
                Some(d) => {
                    let text = std::str::from_utf8(d).unwrap_or("0");
                    self.pos = end;
                    Ok(u32::from_str_radix(text, 16).unwrap_or(0xfffd))
                }
                None => Err(bad(
                    Span::new(esc, self.pos.min(self.b.len())),
                    "invalid \\u escape",
                    "expected four hex digits after \\u",
                    "write a character as \\uXXXX, e.g. \\u00e9",
                )),
            }
        }

        fn number(&mut self) -> Result<Value, Diagnostic> {
            let start = self.pos;
            let digits = |p: &mut Self| {
                let s = p.pos;
                while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                    p.pos += 1;
                }
                p.pos > s
            };
            let mut ok = true;
            if self.peek() == Some(b'-') {
                self.pos += 1;
            }
            match self.peek() {
                Some(b'0') => {
                    self.pos += 1;
                    if self.peek().is_some_and(|c| c.is_ascii_digit()) {
                        ok = false;
                    }
                }
                Some(b'1'..=b'9') => {
                    digits(self);
                }
                _ => ok = false,
            }
            if ok && self.peek() == Some(b'.') {
                self.pos += 1;
                ok = digits(self);
            }
            if ok && matches!(self.peek(), Some(b'e' | b'E')) {
                self.pos += 1;
                if matches!(self.peek(), Some(b'+' | b'-')) {
                    self.pos += 1;
                }
                ok = digits(self);
            }
            if ok && self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || c == b'.' || c == b'_') {
                ok = false;
            }
            let token = self.token(start);
            if !ok {
                let text = &self.src[token.start..token.end];
                return Err(bad(
                    token,
                    &format!("`{text}` is not a JSON number"),
                    "invalid number",
                    "numbers are written like `12`, `-0.5` or `1.5e3` (no leading zeros, no trailing `.`)",
                ));
            }
            let text = &self.src[start..self.pos];
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Value { kind: Kind::Number(v), span: Span::new(start, self.pos) }),
                _ => Err(bad(
                    Span::new(start, self.pos),
                    &format!("`{text}` is too large"),
                    "too large",
                    "write a number within the range of a 64-bit float",
                )),
            }
        }
    }
}
