//! `ctoolc lsp`: a language server for `.ctool` files over stdio, built on
//! rust-analyzer's `lsp-server` (synchronous, crossbeam channels) and
//! `lsp-types`, with full text sync.
//!
//! * diagnostics of every compiler pass on open and change; the deadlock
//!   analysis on save or once the document is idle, on a worker thread,
//!   its counterexample attached as related locations;
//! * hover, go to definition, find references, the outline, completion,
//!   formatting (`ctoolc fmt`) and a quick fix that pastes the patterns of
//!   `ctoolc check --suggest`.
//!
//! Modules, one concern each: [`transport`] (framing, malformed input),
//! [`server`] (life cycle and dispatch), [`document`] (text and compile
//! results), [`index`] (byte offsets and UTF-8/UTF-16 positions),
//! [`symbols`] (declarations and references), [`diagnostics`], [`hover`],
//! [`navigate`], [`complete`], [`edits`], [`worker`] (the analysis thread).
//! Setup for editors: docs/editors.md.

pub mod complete;
pub mod diagnostics;
pub mod document;
pub mod edits;
pub mod hover;
pub mod index;
pub mod navigate;
pub mod server;
pub mod symbols;
pub mod transport;
pub mod worker;

use std::io::{BufRead, Write};

/// Why the server could not run.
#[derive(Debug, thiserror::Error)]
pub enum LspError {
    /// A thread could not be started, or the output could not be written.
    #[error("language server: {0}")]
    Io(#[from] std::io::Error),
}

/// Serves one client over the given streams until it sends `exit` or
/// closes its end. `Ok(true)` when it sent `shutdown` first.
pub fn serve(input: Box<dyn BufRead + Send>, output: Box<dyn Write + Send>) -> Result<bool, LspError> {
    let (conn, threads) = transport::connect(input, output)?;
    let clean = server::Server::new(conn)?.run();
    match threads.join() {
        // The client closed its end before the server's last messages were
        // written (an editor that quits): it is gone, not a failure.
        Err(e) if closed(&e) => Ok(clean),
        r => r.map(|()| clean).map_err(LspError::from),
    }
}

/// A write failed because the other end of the stream is closed.
fn closed(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::BrokenPipe | std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::UnexpectedEof
    )
}

/// Serves one client over stdin and stdout.
pub fn serve_stdio() -> Result<bool, LspError> {
    serve(Box::new(std::io::BufReader::new(std::io::stdin())), Box::new(std::io::stdout()))
}
