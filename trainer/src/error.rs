//! The trainer's errors.

use std::path::PathBuf;

/// Why training, loading or evaluating a policy failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A tensor operation failed.
    #[error("tensor error: {0}")]
    Candle(#[from] candle_core::Error),
    /// A bad configuration value (the message names the key).
    #[error("{0}")]
    Config(String),
    /// Reading or writing a run file failed.
    #[error("`{}`: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint or policy file is unusable (corrupted, truncated, missing).
    #[error("{0}")]
    Checkpoint(String),
    /// The checkpoint was trained on another program.
    #[error(
        "`{}` was trained on program {trained} of tool `{tool}`, not on this one ({given} of `{given_tool}`: {why}); train a new policy for this spec",
        path.display()
    )]
    WrongProgram {
        /// The sidecar.
        path: PathBuf,
        /// Its program hash (abbreviated).
        trained: String,
        /// Its tool.
        tool: String,
        /// The given program's hash (abbreviated).
        given: String,
        /// The given program's tool.
        given_tool: String,
        /// What differs.
        why: &'static str,
    },
    /// The environment refused the configuration.
    #[error(transparent)]
    Env(#[from] ctool_runtime::EnvError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] ctool_runtime::eval::EvalError),
}

impl TrainError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> TrainError {
        TrainError::Io { path: path.into(), source }
    }
}
