//! The slow work on threads of their own, so that the server answers while
//! it runs: the compiler (quadratic in places on very large tools) and the
//! deadlock analysis (no time budget). Each lane is one thread; jobs carry
//! the document version, a lane runs only the newest job of each document and
//! skips a job whose document has changed by the time it starts, and the
//! server drops a result whose version is no longer current.

use super::diagnostics::{self, Target};
use super::document::{self, Checked};
use super::index::{Encoding, LineIndex};
use crossbeam_channel::{Receiver, Sender};
use ctool_compiler::deadlock::{self, Options, Suggestion};
use ctool_compiler::Compiled;
use lsp_types::Uri;
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread;

/// The newest version of each open document, shared with the lanes.
#[derive(Clone, Default)]
pub struct Versions(Arc<Mutex<HashMap<Uri, i32>>>);

impl Versions {
    /// Records the newest version of a document (`None` once it is closed).
    pub fn set(&self, uri: &Uri, version: Option<i32>) {
        let mut m = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        match version {
            Some(v) => m.insert(uri.clone(), v),
            None => m.remove(uri),
        };
    }

    /// True when `version` is the newest version of the document.
    pub fn is_current(&self, uri: &Uri, version: i32) -> bool {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).get(uri) == Some(&version)
    }
}

/// What a job is about.
#[derive(Clone)]
pub struct Key {
    /// The document.
    pub uri: Uri,
    /// Its version.
    pub version: i32,
}

/// A job of a lane.
pub trait Job: Send + 'static {
    /// Its document and version.
    fn key(&self) -> &Key;
}

/// The sending end of a lane.
pub struct Lane<J> {
    jobs: Sender<J>,
}

impl<J: Job> Lane<J> {
    /// Starts a lane: `work` runs each job and sends its results; it returns
    /// false when the server is gone.
    pub fn start<R: Send + 'static>(
        name: &str,
        versions: Versions,
        mut work: impl FnMut(J, &Versions, &Sender<R>) -> bool + Send + 'static,
    ) -> std::io::Result<(Lane<J>, Receiver<R>)> {
        let (jobs, rx) = crossbeam_channel::unbounded::<J>();
        let (tx, results) = crossbeam_channel::unbounded();
        thread::Builder::new().name(name.to_string()).spawn(move || {
            while let Ok(first) = rx.recv() {
                // Only the newest job of each document matters.
                let mut queue = vec![first];
                while let Ok(next) = rx.try_recv() {
                    queue.retain(|j| j.key().uri != next.key().uri);
                    queue.push(next);
                }
                for job in queue {
                    let k = job.key().clone();
                    if versions.is_current(&k.uri, k.version) && !work(job, &versions, &tx) {
                        return;
                    }
                }
            }
        })?;
        Ok((Lane { jobs }, results))
    }

    /// Queues a job.
    pub fn submit(&self, job: J) {
        // The thread only stops when the server is gone.
        let _ = self.jobs.send(job);
    }
}

/// The text of one version of a document, as the workers need it.
pub struct Snapshot {
    /// The document and version.
    pub key: Key,
    /// The text.
    pub text: Arc<str>,
    /// Its line index.
    pub index: Arc<LineIndex>,
    /// The position encoding of the session.
    pub encoding: Encoding,
}

impl Snapshot {
    fn target(&self) -> Target<'_> {
        Target { uri: &self.key.uri, text: &self.text, index: &self.index, encoding: self.encoding }
    }
}

/// A compile to run.
pub struct CheckJob(pub Snapshot);

impl Job for CheckJob {
    fn key(&self) -> &Key {
        &self.0.key
    }
}

/// The compiler's result for one version.
pub struct CheckDone {
    /// The document and version.
    pub key: Key,
    /// The result.
    pub checked: Checked,
}

/// Runs a compile.
pub fn check(job: CheckJob, _: &Versions, out: &Sender<CheckDone>) -> bool {
    let checked = document::check(job.0.target());
    out.send(CheckDone { key: job.0.key, checked }).is_ok()
}

/// A deadlock analysis to run.
pub struct DeadlockJob {
    /// The text.
    pub snapshot: Snapshot,
    /// The compiled tool (the analysis never sees a document with errors).
    pub compiled: Arc<Compiled>,
}

impl Job for DeadlockJob {
    fn key(&self) -> &Key {
        &self.snapshot.key
    }
}

/// What an analysis produced; the suggestion comes in a second message,
/// since it analyses many candidate sets and can take much longer.
pub enum Outcome {
    /// The analysis: its diagnostics (converted) and whether it proved the tool.
    Analysis {
        /// The diagnostics.
        diagnostics: Vec<lsp_types::Diagnostic>,
        /// Proved free of deadlocks and stuck wafers.
        proved: bool,
    },
    /// What `check --suggest` proposes.
    Suggestion(Arc<Suggestion>),
    /// The analysis panicked (a bug); the message.
    Failed(String),
}

/// A result of the analysis of one version.
pub struct DeadlockDone {
    /// The document and version.
    pub key: Key,
    /// The result.
    pub outcome: Outcome,
}

/// Runs an analysis and, when the tool is not proved, the suggestion.
pub fn analyse(job: DeadlockJob, versions: &Versions, out: &Sender<DeadlockDone>) -> bool {
    let DeadlockJob { snapshot, compiled } = job;
    let c = &*compiled;
    let text: &str = &snapshot.text;
    let send = |outcome| out.send(DeadlockDone { key: snapshot.key.clone(), outcome }).is_ok();
    let opts = Options::default();
    let analysis = match catch_unwind(AssertUnwindSafe(|| deadlock::analyse(&c.tool, &c.program, text, &opts))) {
        Ok(a) => a,
        Err(_) => return send(Outcome::Failed("the deadlock analysis failed on this tool (a bug in ctool)".into())),
    };
    let diagnostics = diagnostics::convert_analysis(&c.tool, &analysis, snapshot.target());
    if !send(Outcome::Analysis { diagnostics, proved: analysis.proved }) {
        return false;
    }
    if analysis.proved || !versions.is_current(&snapshot.key.uri, snapshot.key.version) {
        return true;
    }
    match catch_unwind(AssertUnwindSafe(|| deadlock::suggest(&c.tool, &c.program, text, &opts))) {
        Ok(s) => send(Outcome::Suggestion(Arc::new(s))),
        Err(_) => send(Outcome::Failed("the suggestion failed on this tool (a bug in ctool)".into())),
    }
}
