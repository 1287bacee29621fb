//! The trainer's errors.

use std::path::PathBuf;

/// Why training, loading or evaluating a policy failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A tensor operation failed.
    #[error("tensor error: {0}")]
    Candle(Box<candle_core::Error>),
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
    #[error("{0}")]
    WrongProgram(Box<WrongProgram>),
    /// The losses became NaN or infinite: the run diverged.
    #[error(
        "training diverged at update {update}: {what}; lower the learning rate (`lr`) or check the reward weights and the spec's magnitudes"
    )]
    Diverged {
        /// The update (1-based) whose minibatch gave the non-finite loss.
        update: u64,
        /// The losses.
        what: String,
    },
    /// Another process trains in the run folder (it holds the folder's lock).
    #[error(
        "`{}` is in use by another `ctoolc train` (it holds `{}`); wait for it to end, or train into another --out",
        folder.display(),
        lock.display()
    )]
    Busy {
        /// The run folder.
        folder: PathBuf,
        /// Its lock file.
        lock: PathBuf,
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

impl From<candle_core::Error> for TrainError {
    fn from(e: candle_core::Error) -> Self {
        TrainError::Candle(Box::new(e))
    }
}

/// A checkpoint trained on another program than the one given.
#[derive(Debug, thiserror::Error)]
#[error(
    "`{}` was trained on program {trained} of tool `{tool}`, not on this one ({given} of `{given_tool}`: {why}); train a new policy for this spec",
    path.display()
)]
pub struct WrongProgram {
    /// The sidecar.
    pub path: PathBuf,
    /// Its program hash (abbreviated).
    pub trained: String,
    /// Its tool.
    pub tool: String,
    /// The given program's hash (abbreviated).
    pub given: String,
    /// The given program's tool.
    pub given_tool: String,
    /// What differs.
    pub why: &'static str,
}
