//! Reading the reference JSON into the intermediate [`Spec`]: the typed
//! access to values with their diagnostics, the top-level object and `args`.
//! The five lists (`unit_list`, ...) are read in [`lists`](super::lists).
//!
//! Every mistake is reported with the span of the JSON text it is about;
//! reading goes on after a mistake so that one run reports them all.

use super::json::{Kind, Member, Value};
use super::spec::{Args, Flag, Num, Spec, Str};
use crate::codes;
use ctool_grammar::ast::Span;
use ctool_grammar::diag::{did_you_mean, Diagnostic, Diagnostics};
use ctool_grammar::KEYWORDS;

/// The keys of the top-level object.
const TOP_KEYS: &[&str] = &["args", "unit_list", "transport_robot_list", "waypoint_list", "action_list", "deadlock"];

/// The keys of `args`.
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

/// Reference reward terms, in the order of
/// [`RewardWeights::KEYS`](crate::model::RewardWeights::KEYS).
const REWARD_TERMS: &[&str] = &[
    "reward_when_each_wafer_done",
    "reward_wafer_progressing",
    "penalty_idle_move",
    "reward_for_prediction_move",
    "reward_parallel_processing",
    "penalty_pending_time",
];

/// Reads the parsed JSON `root`: the spec and every diagnostic about it.
pub(super) fn read(root: &Value) -> (Spec, Diagnostics) {
    let mut r = Reader { diags: Diagnostics::new() };
    let spec = r.spec(root);
    (spec, r.diags)
}

/// Collects the diagnostics while the JSON is read.
pub(super) struct Reader {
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
pub(super) fn is_name(s: &str, pattern: bool) -> bool {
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

impl Reader {
    pub(super) fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn wrong_type(&mut self, v: &Value, what: &str, expected: &str, example: &str) {
        self.push(
            Diagnostic::error(codes::import::WRONG_TYPE, format!("{what} must be {expected}, not {}", type_name(v)))
                .with_primary(v.span, format!("expected {expected}"))
                .with_help(format!("write {what} as {expected}, e.g. {example}")),
        );
    }

    /// The members of an object, skipping `#attribute` and reporting
    /// duplicate keys (the later one is dropped).
    pub(super) fn members<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<Vec<&'v Member>> {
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
                    Diagnostic::error(codes::import::DUPLICATE_KEY, format!("`{}` appears twice in {what}", m.key))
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

    pub(super) fn unknown_key(&mut self, m: &Member, section: &str, known: &[&str]) {
        let list = known.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        let help = match did_you_mean(&m.key, known.iter().copied()) {
            Some(s) => format!("did you mean `{s}`? ({section} takes {list})"),
            None => format!("{section} takes {list}"),
        };
        self.push(
            Diagnostic::error(codes::import::UNKNOWN_KEY, format!("unknown key `{}` in {section}", m.key))
                .with_primary(m.key_span, "unknown key")
                .with_help(help),
        );
    }

    pub(super) fn number(&mut self, v: &Value, what: &str, example: &str) -> Option<Num> {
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

    pub(super) fn string<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<&'v str> {
        match &v.kind {
            Kind::String(s) => Some(s),
            _ => {
                self.wrong_type(v, what, "a string", example);
                None
            }
        }
    }

    pub(super) fn array<'v>(&mut self, v: &'v Value, what: &str, example: &str) -> Option<&'v [Value]> {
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
    pub(super) fn name_list(&mut self, v: &Value, what: &str, example: &str, pattern: bool) -> Option<Vec<Str>> {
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
                                codes::import::PATTERN_SUFFIX,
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

    pub(super) fn bad_name(&mut self, text: &str, span: Span, what: &str, pattern: bool) {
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
                codes::import::BAD_NAME,
                format!("`{text}` in {what} cannot be written as a .ctool name"),
            )
            .with_primary(span, "not a valid name")
            .with_help(format!("{why}; rename it in the JSON")),
        );
    }

    /// `[x, y, z]`
    pub(super) fn position(&mut self, v: &Value, owner: &str) -> Option<Vec<Num>> {
        let what = format!("the position of `{owner}`");
        let items = self.array(v, &what, "`[1500, 600, 0]`")?;
        if items.len() != 3 {
            let n = items.len();
            self.push(
                Diagnostic::error(
                    codes::import::ARITY,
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

    pub(super) fn arity(&mut self, v: &Value, what: &str, n: usize, shape: &str, example: &str) {
        self.push(
            Diagnostic::error(
                codes::import::ARITY,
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
                    Diagnostic::error(codes::import::MISSING_KEY, format!("the file has no `{key}` ({what})"))
                        .with_primary(spec.top_span, format!("no `{key}` in this object"))
                        .with_help(format!("add `\"{key}\": {{...}}` (semantics.md §1 describes the format)")),
                );
            }
        }
        if spec.args_span.is_none() {
            self.push(
                Diagnostic::warning(
                    codes::import::MISSING_KEY,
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
                    Diagnostic::warning(codes::import::MISSING_ARG, format!("`args` has no `{key}`"))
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
                    codes::import::MISSING_ARG,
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
                                    codes::import::IGNORED_KEY,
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
                    Diagnostic::error(codes::import::UNKNOWN_REWARD, format!("unknown reward term `{}`", m.key))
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
                        codes::import::NEGATIVE_WEIGHT,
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
}
