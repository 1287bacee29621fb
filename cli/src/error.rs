//! The CLI's errors and exit codes. Commands return a [`CliError`]; `main`
//! prints it once, in one format, and exits with its code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Process exit codes (documented in the README).
pub mod exit {
    /// Everything valid.
    pub const OK: u8 = 0;
    /// The input is wrong: a spec, trace, log, checkpoint or config
    /// (diagnostics were printed).
    pub const INVALID: u8 = 1;
    /// Usage or I/O error: bad arguments, a missing or unwritable file.
    pub const USAGE: u8 = 2;
    /// Training was interrupted (Ctrl-C); a checkpoint was written.
    pub const INTERRUPTED: u8 = 130;
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad arguments (exit 2).
    #[error("{0}")]
    Usage(String),
    /// A file cannot be read or written (exit 2).
    #[error("cannot {verb} `{}`: {source}", path.display())]
    Io {
        /// `read`, `write` or `create`.
        verb: &'static str,
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A spec has errors; its diagnostics were printed (exit 1).
    #[error("{}", count_line(name, *count))]
    Spec {
        /// The file as given.
        name: String,
        /// Errors found.
        count: usize,
    },
    /// Another input is wrong: a trace, log, checkpoint, run folder or
    /// configuration (exit 1).
    #[error("{0}")]
    Input(String),
}

impl CliError {
    /// The exit code.
    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(match self {
            CliError::Usage(_) | CliError::Io { .. } => exit::USAGE,
            CliError::Spec { .. } | CliError::Input(_) => exit::INVALID,
        })
    }

    /// A read error on `path`.
    pub fn read(path: &Path, source: std::io::Error) -> CliError {
        CliError::Io { verb: "read", path: path.to_path_buf(), source }
    }

    /// A write error on `path`.
    pub fn write(path: &Path, source: std::io::Error) -> CliError {
        CliError::Io { verb: "write", path: path.to_path_buf(), source }
    }

    /// Prints the error the way every command does: `error: ...` on stderr,
    /// except the error count of a spec, whose diagnostics precede it.
    pub fn print(&self) {
        use std::io::Write as _;
        // Not eprintln!: it panics when stderr is closed (an editor that quit
        // under `ctoolc lsp`), and the exit code must stay this error's.
        let mut err = std::io::stderr().lock();
        let _ = match self {
            CliError::Spec { .. } => writeln!(err, "{self}"),
            _ => writeln!(err, "error: {self}"),
        };
    }
}

/// `NAME: N error(s)`, the line after a spec's diagnostics.
pub fn count_line(name: &str, count: usize) -> String {
    format!("{name}: {count} error{}", if count == 1 { "" } else { "s" })
}

/// Reads a text file.
pub fn read_text(path: &Path) -> Result<String, CliError> {
    std::fs::read_to_string(path).map_err(|e| CliError::read(path, e))
}

/// Writes `text` to `path`, or to stdout without a path.
pub fn write_output(path: Option<&Path>, text: &str) -> Result<(), CliError> {
    match path {
        Some(p) => std::fs::write(p, text).map_err(|e| CliError::write(p, e)),
        None => {
            use std::io::Write as _;
            let mut out = std::io::stdout().lock();
            // A closed pipe (`| head`) is not an error of ours.
            let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
            Ok(())
        }
    }
}
