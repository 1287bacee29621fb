//! Settings blocks: `run`, `reward`, `padding` and `options`. A setting with
//! a mistake is reported where it is written and leaves its default.

use super::units::Dim;
use super::{given_twice, Resolver, Statements};
use crate::codes;
use crate::model::{Options, Padding, RewardWeights, RunParams, RunWritten};
use ctool_grammar::ast::{self, Span};
use ctool_grammar::diag::{did_you_mean, Diagnostic};
use indexmap::IndexMap;

/// What the settings blocks of a tool say (defaults for those not given).
#[derive(Default)]
pub(super) struct Settings {
    pub(super) reward: RewardWeights,
    pub(super) padding: Padding,
    pub(super) run: RunParams,
    pub(super) run_written: RunWritten,
    pub(super) options: Options,
}

impl Resolver {
    /// One settings block; each kind of block is given at most once.
    pub(super) fn settings(&mut self, b: &ast::SettingsBlock, st: &mut Statements) {
        if !self.once(&mut st.seen, b.kind.keyword(), b.kind_span) {
            return;
        }
        let s = &mut st.settings;
        match b.kind {
            ast::SettingsKind::Reward => self.reward(b, &mut s.reward),
            ast::SettingsKind::Padding => self.padding(b, &mut s.padding),
            ast::SettingsKind::Run => self.run(b, &mut s.run, &mut s.run_written),
            ast::SettingsKind::Options => self.options(b, &mut s.options),
        }
    }

    /// A non-zero padding must leave room for every module and robot.
    pub(super) fn check_padding(&mut self, padding: &Padding, modules: usize, robots: usize) {
        if let Some(units) = padding.units {
            if (units as usize) < modules && units != 0 {
                self.err(
                    Diagnostic::error(
                        codes::resolve::PADDING_TOO_SMALL,
                        format!("padding for {units} modules is less than the {modules} declared"),
                    )
                    .with_primary(padding.units_span, "too small")
                    .with_help(format!("use at least `units {modules}`, or 0 for no padding")),
                );
            }
        }
        if let Some(n) = padding.robots {
            if (n as usize) < robots && n != 0 {
                self.err(
                    Diagnostic::error(
                        codes::resolve::PADDING_TOO_SMALL,
                        format!("padding for {n} robots is less than the {robots} declared"),
                    )
                    .with_primary(padding.robots_span, "too small")
                    .with_help(format!("use at least `robots {robots}`, or 0 for no padding")),
                );
            }
        }
    }

    /// Reports the keys of `b` that are not `known` or given twice.
    fn check_keys(&mut self, b: &ast::SettingsBlock, known: &[&str]) {
        let mut seen: IndexMap<&str, Span> = IndexMap::new();
        for e in &b.entries {
            if !known.contains(&e.key.text.as_str()) {
                let mut d = Diagnostic::error(
                    codes::resolve::UNKNOWN_SETTING,
                    format!("unknown setting `{}` in `{}`", e.key.text, b.kind.keyword()),
                )
                .with_primary(e.key.span, "unknown");
                let list = known.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                d = match did_you_mean(&e.key.text, known.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`? (`{}` takes {list})", b.kind.keyword())),
                    None => d.with_help(format!("`{}` takes {list}", b.kind.keyword())),
                };
                self.err(d);
            } else if let Some(first) = seen.get(e.key.text.as_str()) {
                self.err(given_twice(codes::resolve::DUPLICATE_SETTING, &e.key.text, None, e.key.span, *first));
            } else {
                seen.insert(&e.key.text, e.key.span);
            }
        }
    }

    /// The number of a setting that takes one.
    fn number_value<'a>(&mut self, e: &'a ast::Setting) -> Option<&'a ast::Quantity> {
        match &e.value {
            ast::SettingValue::Quantity(q) => Some(q),
            ast::SettingValue::Word(w) => {
                self.err(
                    Diagnostic::error(codes::resolve::EXPECTED_NUMBER, format!("`{}` takes a number", e.key.text))
                        .with_primary(w.span, "not a number")
                        .with_help(format!("write e.g. `{}`", number_example(&e.key.text))),
                );
                None
            }
        }
    }

    /// `reward { completion 1 ... }`: the weights of the reward terms.
    fn reward(&mut self, b: &ast::SettingsBlock, w: &mut RewardWeights) {
        self.check_keys(b, RewardWeights::KEYS);
        for e in &b.entries {
            if !RewardWeights::KEYS.contains(&e.key.text.as_str()) {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                continue;
            };
            match self.plain(q, "a reward weight") {
                Some(v) if v < 0.0 => {
                    self.err(
                        Diagnostic::error(
                            codes::resolve::NEGATIVE_WEIGHT,
                            format!("reward weight `{}` is negative", e.key.text),
                        )
                        .with_primary(q.span, "negative")
                        .with_help(
                            "weights are >= 0; penalties (`idle_move`, `pending_time`, `residency`) already subtract",
                        ),
                    );
                }
                Some(v) => w.set(&e.key.text, v),
                None => {}
            }
        }
    }

    /// `padding { units 60 robots 10 }`: the padded observation sizes.
    fn padding(&mut self, b: &ast::SettingsBlock, p: &mut Padding) {
        self.check_keys(b, &["units", "robots"]);
        for e in &b.entries {
            let key = e.key.text.as_str();
            if key != "units" && key != "robots" {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                continue;
            };
            if self.plain(q, "a padding").is_none() {
                continue;
            }
            match self.integer(&q.number, "a padding", 0) {
                Some(v) if key == "units" => {
                    p.units = Some(v as u32);
                    p.units_span = q.span;
                }
                Some(v) => {
                    p.robots = Some(v as u32);
                    p.robots_span = q.span;
                }
                None => {}
            }
        }
    }

    /// `run { horizon 1000 s dt 0.1 s }`: the episode length and time step.
    fn run(&mut self, b: &ast::SettingsBlock, r: &mut RunParams, written: &mut RunWritten) {
        self.check_keys(b, &["horizon", "dt"]);
        for e in &b.entries {
            let key = e.key.text.as_str();
            if key != "horizon" && key != "dt" {
                continue;
            }
            let Some(q) = self.number_value(e) else {
                continue;
            };
            let what = if key == "horizon" { "the episode length" } else { "the time step" };
            match self.quantity(q, Dim::Time, what) {
                Some(v) if key == "horizon" && v <= 0.0 => {
                    self.err(
                        Diagnostic::error(codes::resolve::OUT_OF_RANGE, "the episode length must be positive")
                            .with_primary(q.span, "not positive")
                            .with_help("write e.g. `horizon 1000 s`"),
                    );
                }
                Some(v) if v < 0.0 => {
                    self.negative(q, what);
                }
                Some(v) if key == "horizon" => (r.horizon, written.horizon) = (v, true),
                Some(v) => (r.dt, written.dt) = (v, true),
                None => {}
            }
        }
    }

    /// `options { selection free ... }`: the simulator switches.
    fn options(&mut self, b: &ast::SettingsBlock, o: &mut Options) {
        self.check_keys(b, &["selection", "pair_actions", "random_init_states"]);
        for e in &b.entries {
            match (e.key.text.as_str(), &e.value) {
                ("selection", ast::SettingValue::Word(w)) if w.text == "sequential" => o.sequential = true,
                ("selection", ast::SettingValue::Word(w)) if w.text == "free" => o.sequential = false,
                ("selection", v) => {
                    self.bad_word(v.span(), "selection", "`sequential` or `free`");
                }
                ("pair_actions", ast::SettingValue::Word(w)) if w.text == "on" => o.pair_actions = true,
                ("pair_actions", ast::SettingValue::Word(w)) if w.text == "off" => o.pair_actions = false,
                ("pair_actions", v) => {
                    self.bad_word(v.span(), "pair_actions", "`on` or `off`");
                }
                ("random_init_states", _) => {
                    let Some(q) = self.number_value(e) else {
                        continue;
                    };
                    if let Some(v) = self.plain(q, "a count").and_then(|_| self.integer(&q.number, "a count", 0)) {
                        o.random_init_states = v as u32;
                    }
                }
                _ => {}
            }
        }
    }

    /// A word that `key` does not take.
    fn bad_word(&mut self, span: Span, key: &str, allowed: &str) {
        self.err(
            Diagnostic::error(codes::resolve::BAD_VALUE, format!("`{key}` takes {allowed}"))
                .with_primary(span, "not allowed here")
                .with_help(format!("write `{key}` followed by {allowed}")),
        );
    }
}

/// A valid setting with a number, for the help of `expected-number`.
fn number_example(key: &str) -> String {
    match key {
        "horizon" => "horizon 1000 s".to_string(),
        "dt" => "dt 0.1 s".to_string(),
        "units" => "units 60".to_string(),
        "robots" => "robots 10".to_string(),
        "random_init_states" => "random_init_states 100".to_string(),
        // Reward weights are plain numbers.
        k => format!("{k} 1"),
    }
}
