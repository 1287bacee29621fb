//! `ctoolc lsp`: the language server (docs/editors.md).

use super::Ctx;
use crate::error::{exit, CliError};
use std::process::ExitCode;

/// Run the language server over stdin and stdout (for editors; docs/editors.md).
///
/// Exit status: 0 after `shutdown` and `exit`, 1 when the client exits or
/// goes away without `shutdown`. A client that closes the streams while the
/// server still writes to them (an editor that quits) has gone away: that is
/// no failure of the server's (no exit 2, nothing printed to a closed stderr).
#[derive(Clone, Debug, clap::Args)]
pub struct Args {}

/// Runs `lsp`.
pub fn run(_a: Args, _ctx: &Ctx) -> Result<ExitCode, CliError> {
    match crate::lsp::serve_stdio() {
        Ok(true) => Ok(ExitCode::from(exit::OK)),
        Ok(false) => Ok(ExitCode::from(exit::INVALID)),
        // An I/O failure: exit 2, like every command's.
        Err(e) => Err(CliError::Usage(e.to_string())),
    }
}
