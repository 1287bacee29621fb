//! Residency limits no schedule can meet (docs/language.md, `residency`): a
//! pick is issued only once the wafer is finished and completes at least
//! one handling later, so a limit shorter than the handling time is passed
//! by every wafer of that module. A warning: the tool still runs and counts
//! the violations (or scraps every wafer).

use crate::codes;
use crate::model::Tool;
use crate::{Diagnostic, Diagnostics};

/// The residency limits of `tool` that every wafer must pass.
pub fn check(tool: &Tool) -> Diagnostics {
    let mut d = Diagnostics::default();
    for m in &tool.modules {
        let Some(r) = m.residency else { continue };
        if r.limit < tool.handling {
            d.push(
                Diagnostic::warning(
                    codes::check::RESIDENCY_INFEASIBLE,
                    format!(
                        "no schedule can meet the residency limit of `{}`: {} s, shorter than a pick ({} s of handling)",
                        m.name,
                        r.limit,
                        tool.handling
                    ),
                )
                .with_primary(m.span, "every wafer here will wait too long")
                .with_help(format!(
                    "a robot picks a wafer only once it is finished, and the pick takes the handling time; \
                     raise the limit to at least {} s",
                    tool.handling
                )),
            );
        }
    }
    d
}
