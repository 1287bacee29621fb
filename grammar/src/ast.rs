//! Typed syntax tree of a `.ctool` file. Every node carries the byte span of
//! the source text it was parsed from, so later passes can point at it.

use serde::Serialize;

/// A byte range `start..end` in the source text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span from `start` to `end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }
    /// Number of bytes covered.
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    /// True for an empty span.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

/// 1-based line and column (in characters) of a byte offset in `src`.
///
/// One scan of the text; for many lookups use a [`LineIndex`].
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Line starts of a text, for many [`line_col`] lookups in O(log n) each
/// (a scan per lookup is quadratic on large files).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    /// Indexes `src`: a line starts at 0 and after every `\n`.
    pub fn new(src: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(src.bytes().enumerate().filter(|&(_, b)| b == b'\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    /// 0-based line of byte `offset`.
    pub fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset).saturating_sub(1)
    }

    /// Byte offset where 0-based line `line` starts (the text's length past the end).
    pub fn line_start(&self, line: usize, src: &str) -> usize {
        self.starts.get(line).copied().unwrap_or(src.len())
    }

    /// Number of lines (at least 1).
    pub fn lines(&self) -> usize {
        self.starts.len()
    }

    /// 1-based line and column (in characters) of `offset`, as [`line_col`].
    pub fn line_col(&self, src: &str, offset: usize) -> (usize, usize) {
        let offset = offset.min(src.len());
        let line = self.line(offset);
        let start = self.starts[line];
        (line + 1, src.get(start..offset).map_or(0, |l| l.chars().count()) + 1)
    }
}

/// A name as written (`Chamber1.1`), or a wildcard pattern (`Chamber*`), or an
/// arm reference (`VTM.1`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ident {
    /// The text exactly as written.
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

impl Ident {
    /// True when the text contains a `*` wildcard.
    pub fn is_pattern(&self) -> bool {
        self.text.contains('*')
    }
}

/// A numeric literal; `text` is kept so the formatter writes it back verbatim.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Number {
    /// The literal as written (`1.5`, `1_000`).
    pub text: String,
    /// Its value.
    pub value: f64,
    /// Where it was written.
    pub span: Span,
}

/// A number with an optional unit word (`1.5 s`, `1000 mm/s`, `10 %`).
/// Whether the unit is the right one is checked by the compiler.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quantity {
    /// The number.
    pub number: Number,
    /// The unit as written, if any.
    pub unit: Option<Ident>,
    /// Number and unit together.
    pub span: Span,
}

/// A parenthesised coordinate list `(x, y, z)` in millimetres.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Position {
    /// The coordinates as written (the compiler checks that there are three).
    pub coords: Vec<Number>,
    /// From `(` to `)`.
    pub span: Span,
}

/// A parsed `.ctool` file: exactly one `tool` block.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct File {
    /// The tool.
    pub tool: Tool,
}

/// `tool NAME { ... }`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tool {
    /// The tool's name.
    pub name: Ident,
    /// Its statements in source order.
    pub items: Vec<Item>,
    /// The whole block.
    pub span: Span,
}

/// One statement inside the tool block.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Item {
    /// `handling 1.5 s`: the time of every pick and every place.
    Handling(Handling),
    /// `variation 10 %` or `variation none`.
    Variation(Variation),
    /// `start empty` or `start full`.
    Start(Start),
    /// A load port, airlock, process module or buffer.
    Module(ModuleDecl),
    /// A transport robot and its reach.
    Robot(RobotDecl),
    /// The flow recipe (of one wafer type, when named).
    Recipe(Recipe),
    /// `mix A 2, B 1`: the load port's cycle of wafer types.
    Mix(Mix),
    /// A deadlock pattern.
    Deadlock(Deadlock),
    /// `deadlock auto`: the compiler synthesises the masks.
    DeadlockAuto(Span),
    /// `reward { ... }`, `padding { ... }`, `run { ... }`, `options { ... }`.
    Settings(SettingsBlock),
}

impl Item {
    /// The span of the whole statement.
    pub fn span(&self) -> Span {
        match self {
            Item::Handling(x) => x.span,
            Item::Variation(x) => x.span,
            Item::Start(x) => x.span,
            Item::Module(x) => x.span,
            Item::Robot(x) => x.span,
            Item::Recipe(x) => x.span,
            Item::Mix(x) => x.span,
            Item::Deadlock(x) => x.span,
            Item::DeadlockAuto(s) => *s,
            Item::Settings(x) => x.span,
        }
    }
}

/// `handling Q`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Handling {
    /// The time.
    pub value: Quantity,
    /// The statement.
    pub span: Span,
}

/// `variation Q` / `variation none`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Variation {
    /// `None` for `variation none`.
    pub value: Option<Quantity>,
    /// The statement.
    pub span: Span,
}

/// Initial fill of the tool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum StartState {
    /// Every module empty.
    Empty,
    /// Every non-loadport module holds a finished wafer.
    Full,
}

/// `start empty|full`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Start {
    /// The state.
    pub state: StartState,
    /// The statement.
    pub span: Span,
}

/// The kind keyword of a module declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum ModuleKind {
    /// `loadport`: the wafer supply and sink.
    LoadPort,
    /// `airlock`: processes after a place and pumps back after a pick.
    Airlock,
    /// `module`: a process module.
    Process,
    /// `buffer`: a process module whose process time defaults to 0 s.
    Buffer,
}

impl ModuleKind {
    /// The keyword that declares this kind.
    pub fn keyword(self) -> &'static str {
        match self {
            ModuleKind::LoadPort => "loadport",
            ModuleKind::Airlock => "airlock",
            ModuleKind::Process => "module",
            ModuleKind::Buffer => "buffer",
        }
    }
}

/// `module NAME at (x, y, z) process Q` (and the other kinds).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModuleDecl {
    /// Which keyword declared it.
    pub kind: ModuleKind,
    /// Span of the keyword.
    pub kind_span: Span,
    /// The module's name.
    pub name: Ident,
    /// Attributes in source order.
    pub attrs: Vec<ModuleAttr>,
    /// The statement.
    pub span: Span,
}

/// An attribute of a module declaration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum ModuleAttr {
    /// `at (x, y, z)`
    At(Position, Span),
    /// `process Q`
    Process(Quantity, Span),
    /// `wafers N` (load port only)
    Wafers(Number, Span),
    /// `residency Q [scrap]`: the longest a finished wafer may wait to be
    /// picked; with `scrap` a wafer that waits longer is scrapped.
    Residency {
        /// The limit.
        limit: Quantity,
        /// `scrap` written (its span).
        scrap: Option<Span>,
        /// The whole attribute.
        span: Span,
    },
    /// `clean every N wafers for T`: after every N wafers the module is
    /// cleaned for T.
    Clean {
        /// N.
        every: Number,
        /// T.
        time: Quantity,
        /// The whole attribute.
        span: Span,
    },
}

impl ModuleAttr {
    /// The attribute's span, keyword included.
    pub fn span(&self) -> Span {
        match self {
            ModuleAttr::At(_, s) | ModuleAttr::Process(_, s) | ModuleAttr::Wafers(_, s) => *s,
            ModuleAttr::Residency { span, .. } | ModuleAttr::Clean { span, .. } => *span,
        }
    }
}

/// `robot NAME arms N speed Q at (x, y, z) { reach... }`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotDecl {
    /// The robot's name.
    pub name: Ident,
    /// Attributes in source order.
    pub attrs: Vec<RobotAttr>,
    /// Reach clauses in source order; this order is the action order.
    pub reach: Vec<Reach>,
    /// The whole declaration.
    pub span: Span,
    /// From `{` to `}`.
    pub body_span: Span,
}

/// An attribute of a robot declaration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum RobotAttr {
    /// `arms N`
    Arms(Number, Span),
    /// `speed Q`
    Speed(Quantity, Span),
    /// `at (x, y, z)`
    At(Position, Span),
}

impl RobotAttr {
    /// The attribute's span, keyword included.
    pub fn span(&self) -> Span {
        match self {
            RobotAttr::Arms(_, s) | RobotAttr::Speed(_, s) | RobotAttr::At(_, s) => *s,
        }
    }
}

/// The command of a reach clause.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum ReachKind {
    /// `pick [arm N, ...] from TARGETS`
    Pick,
    /// `place [arm N, ...] into TARGETS`
    Place,
    /// `move to TARGETS`
    Move,
    /// `noop`: where the robot's no-op action goes (first when omitted).
    Noop,
}

impl ReachKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            ReachKind::Pick => "pick",
            ReachKind::Place => "place",
            ReachKind::Move => "move",
            ReachKind::Noop => "noop",
        }
    }
}

/// One clause of a robot body.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reach {
    /// The command.
    pub kind: ReachKind,
    /// `arm 1, 2`; `None` means every arm of the robot.
    pub arms: Option<Vec<Number>>,
    /// Target names and patterns (empty for `noop`).
    pub targets: Vec<Ident>,
    /// The clause.
    pub span: Span,
}

/// `recipe [TYPE:] STEP -> STEP -> ...`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Recipe {
    /// The wafer type it is the recipe of (`recipe A: ...`), if named.
    pub name: Option<Ident>,
    /// The steps in order; step k of the reference is `steps[k - 1]`.
    pub steps: Vec<RecipeStep>,
    /// The statement.
    pub span: Span,
}

/// `mix A 2, B 1`: the load port releases wafers in this cycle of types.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mix {
    /// The entries in order: a type and how many of it in a row (`None`: 1).
    pub entries: Vec<(Ident, Option<Number>)>,
    /// The statement.
    pub span: Span,
}

/// One recipe step: a module group given by names and patterns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecipeStep {
    /// One pattern, or several written as `[A, B]`.
    pub patterns: Vec<Ident>,
    /// True when written with brackets.
    pub bracketed: bool,
    /// The step as written.
    pub span: Span,
}

/// `deadlock "label" { holding R.a, ...  full M, ...  step k, ... }`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Deadlock {
    /// Optional human label (without quotes).
    pub label: Option<StringLit>,
    /// Clauses in source order.
    pub clauses: Vec<DeadlockClause>,
    /// The whole pattern.
    pub span: Span,
}

/// A string literal.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StringLit {
    /// The text between the quotes.
    pub text: String,
    /// Quotes included.
    pub span: Span,
}

/// A clause of a deadlock pattern.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum DeadlockClause {
    /// `holding VTM.1, VTM.2`: arms that hold a wafer.
    Holding(Vec<Ident>, Span),
    /// `full Chamber1.*`: modules that hold a wafer.
    Full(Vec<Ident>, Span),
    /// `step 2, 3`: recipe steps of the wafer to be picked.
    Step(Vec<Number>, Span),
    /// `empty Buffer`: modules that hold no wafer.
    Empty(Vec<Ident>, Span),
    /// `carrying 3, 5`: recipe steps the wafers on the `holding` arms are at.
    Carrying(Vec<Number>, Span),
}

impl DeadlockClause {
    /// The clause's span.
    pub fn span(&self) -> Span {
        match self {
            DeadlockClause::Holding(_, s)
            | DeadlockClause::Full(_, s)
            | DeadlockClause::Step(_, s)
            | DeadlockClause::Empty(_, s)
            | DeadlockClause::Carrying(_, s) => *s,
        }
    }
}

/// Which settings block.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum SettingsKind {
    /// `reward { ... }`
    Reward,
    /// `padding { ... }`
    Padding,
    /// `run { ... }`
    Run,
    /// `options { ... }`
    Options,
}

impl SettingsKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            SettingsKind::Reward => "reward",
            SettingsKind::Padding => "padding",
            SettingsKind::Run => "run",
            SettingsKind::Options => "options",
        }
    }
}

/// `reward { completion 1.0 ... }` and the other key/value blocks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettingsBlock {
    /// Which block.
    pub kind: SettingsKind,
    /// Span of the keyword.
    pub kind_span: Span,
    /// Entries in source order (keys are checked by the compiler).
    pub entries: Vec<Setting>,
    /// The whole block.
    pub span: Span,
}

/// `key value`
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// The key.
    pub key: Ident,
    /// The value.
    pub value: SettingValue,
    /// Key and value.
    pub span: Span,
}

/// The value of a setting.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum SettingValue {
    /// A number, optionally with a unit.
    Quantity(Quantity),
    /// A bare word such as `on`, `off`, `sequential`.
    Word(Ident),
}

impl SettingValue {
    /// The value's span.
    pub fn span(&self) -> Span {
        match self {
            SettingValue::Quantity(q) => q.span,
            SettingValue::Word(w) => w.span,
        }
    }
}
