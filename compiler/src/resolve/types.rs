//! The tool's flow: its one recipe, or one named recipe per wafer type
//! (`recipe A: ...`) with the load port's `mix` of types. The recipes'
//! steps are numbered one after the other, so that a wafer's step number
//! also tells its type (docs/language.md §7.1).

use super::{Resolver, Statements};
use crate::codes;
use crate::model::{Step, WaferType};
use ctool_grammar::ast;
use ctool_grammar::diag::{did_you_mean, Diagnostic};

/// The longest supply cycle a `mix` may write out.
pub const MAX_MIX: u64 = 255;

/// The resolved flow.
pub(super) struct Flow {
    /// Every step, the recipes one after the other.
    pub steps: Vec<Step>,
    /// Wafer types (empty for one unnamed recipe).
    pub types: Vec<WaferType>,
    /// The supply cycle (type indices; empty without types).
    pub mix: Vec<usize>,
    /// Every recipe resolved without a mistake (its step numbers are final).
    pub ok: bool,
}

impl Resolver {
    /// The recipes and the mix of `s`; a missing recipe is reported here.
    pub(super) fn flow(&mut self, t: &ast::Tool, s: &mut Statements) -> Flow {
        let recipes = std::mem::take(&mut s.recipes);
        let mix = s.mix.take();
        let mut flow = Flow { steps: Vec::new(), types: Vec::new(), mix: Vec::new(), ok: true };
        if recipes.is_empty() {
            self.err(
                Diagnostic::error(codes::resolve::MISSING_RECIPE, format!("tool `{}` has no recipe", t.name.text))
                    .with_primary(t.name.span, "declared here")
                    .with_help("add the flow, e.g. `recipe LoadPort -> Chamber* -> LoadPort`"),
            );
            flow.ok = false;
            return flow;
        }
        let named = recipes.iter().all(|r| r.0.is_some());
        if recipes.len() > 1 && !named {
            let (i, unnamed) = recipes.iter().enumerate().find(|(_, r)| r.0.is_none()).expect("an unnamed recipe");
            let other = recipes.iter().enumerate().find(|&(j, _)| j != i).expect("a second recipe").1;
            self.err(
                Diagnostic::error(codes::resolve::MANY_RECIPES, "a tool with several recipes names the wafer type of each")
                    .with_primary(unnamed.2, "this recipe names no wafer type")
                    .with_label(other.2, "another recipe")
                    .with_help(
                        "write `recipe A: LoadPort -> ...` for each wafer type, or join the recipes into one linear recipe `A -> B -> ...`",
                    ),
            );
        }
        for (name, steps, _) in &recipes {
            let first = flow.steps.len() as u32 + 1;
            match steps {
                Some(st) if !st.is_empty() => flow.steps.extend(st.iter().cloned()),
                _ => flow.ok = false,
            }
            if let (true, Some(n)) = (named, name) {
                if let Some(prev) = flow.types.iter().find(|x| x.name == n.text) {
                    self.err(
                        Diagnostic::error(
                            codes::resolve::DUPLICATE_TYPE,
                            format!("wafer type `{}` has two recipes", n.text),
                        )
                        .with_primary(n.span, "named again here")
                        .with_label(prev.span, "first recipe of this type")
                        .with_help("give each wafer type one recipe, or rename one of them"),
                    );
                    flow.ok = false;
                }
                flow.types.push(WaferType { name: n.text.clone(), span: n.span, first, last: flow.steps.len() as u32 });
            }
        }
        if !named {
            if let Some(m) = mix {
                self.err(
                    Diagnostic::error(codes::resolve::UNKNOWN_TYPE, "`mix` needs named wafer types")
                        .with_primary(m.span, "the recipe names no wafer type")
                        .with_help("name each recipe's wafer type, `recipe A: LoadPort -> ...`, or remove the mix"),
                );
            }
            flow.types.clear();
            return flow;
        }
        let errors = self.diags.iter().filter(|d| d.is_error()).count();
        flow.mix = match mix {
            None => (0..flow.types.len()).collect(),
            Some(m) => self.mix(&m, &flow.types),
        };
        // A mix with a mistake leaves types out: no warning on top.
        let mix_ok = self.diags.iter().filter(|d| d.is_error()).count() == errors;
        if mix_ok && !flow.mix.is_empty() {
            for (i, ty) in flow.types.iter().enumerate() {
                if !flow.mix.contains(&i) {
                    self.diags.push(
                        Diagnostic::warning(
                            codes::resolve::TYPE_NOT_IN_MIX,
                            format!("the mix never releases wafer type `{}`", ty.name),
                        )
                        .with_primary(ty.span, "no wafer of this type enters the tool")
                        .with_help(format!("add `{}` to the `mix`, or remove its recipe", ty.name)),
                    );
                }
            }
        }
        flow
    }

    /// The supply cycle a `mix` writes: each entry's type, its count times.
    fn mix(&mut self, m: &ast::Mix, types: &[WaferType]) -> Vec<usize> {
        let mut cycle = Vec::new();
        let mut total: u64 = 0;
        for (name, count) in &m.entries {
            let ty = types.iter().position(|t| t.name == name.text);
            if ty.is_none() {
                let mut d =
                    Diagnostic::error(codes::resolve::UNKNOWN_TYPE, format!("no wafer type is named `{}`", name.text))
                        .with_primary(name.span, "not the name of a recipe");
                let known: Vec<&str> = types.iter().map(|t| t.name.as_str()).collect();
                d = match did_you_mean(&name.text, known.iter().copied()) {
                    Some(close) => d.with_help(format!("did you mean `{close}`?")),
                    None => d.with_help(format!("the wafer types are {}", quoted(&known))),
                };
                self.err(d);
            }
            let n = match count {
                Some(c) => self.integer(c, "a mix count", 1),
                None => Some(1),
            };
            let (Some(ty), Some(n)) = (ty, n) else { continue };
            total = total.saturating_add(n);
            if total > MAX_MIX {
                self.err(
                    Diagnostic::error(codes::resolve::MIX_TOO_LONG, format!("the mix cycle is longer than {MAX_MIX} wafers"))
                        .with_primary(count.as_ref().map_or(name.span, |c| c.span), "reaches the limit here")
                        .with_help("write the ratio in its lowest terms, e.g. `mix A 2, B 1` for 200 : 100 (the deadlock analysis follows the cycle wafer by wafer)"),
                );
                return Vec::new();
            }
            cycle.extend(std::iter::repeat_n(ty, n as usize));
        }
        cycle
    }
}

/// `` `A`, `B` and `C` ``.
fn quoted(names: &[&str]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match q.len() {
        0 => "none".into(),
        1 => q[0].clone(),
        n => format!("{} and {}", q[..n - 1].join(", "), q[n - 1]),
    }
}
