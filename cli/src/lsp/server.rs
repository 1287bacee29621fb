//! The server loop: the protocol's life cycle (initialize, shutdown, exit),
//! the open documents, and dispatch of requests and notifications. Every
//! request gets an answer, an error for one that is malformed, early or
//! unknown; nothing a client sends ends the loop except `exit`.

use super::document::{DeadlockResult, DeadlockState, Document};
use super::index::Encoding;
use super::worker::{self, CheckDone, CheckJob, DeadlockDone, DeadlockJob, Key, Lane, Outcome, Snapshot, Versions};
use super::{complete, edits, hover, navigate};
use crossbeam_channel::Receiver;
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::{self as notif, Notification as _};
use lsp_types::request::{self as req, Request as _};
use lsp_types::{
    CodeActionOptions, CodeActionOrCommand, CodeActionProviderCapability, CompletionOptions, DocumentSymbolResponse,
    GotoDefinitionResponse, Hover, HoverContents, HoverProviderCapability, InitializeParams, InitializeResult,
    MarkupContent, MarkupKind, MessageType, OneOf, PositionEncodingKind, PublishDiagnosticsParams, SaveOptions,
    ServerCapabilities, ServerInfo, TextDocumentIdentifier, TextDocumentSyncCapability, TextDocumentSyncKind,
    TextDocumentSyncOptions, TextDocumentSyncSaveOptions, Uri,
};
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::collections::{HashMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// How long a document must stay unchanged before its deadlock analysis
/// runs, unless the client says otherwise (`deadlockIdleMs`).
pub const DEFAULT_IDLE: Duration = Duration::from_millis(1500);

/// A change of a large document is parsed once no other change has come for
/// this long (or at once when a request needs it): parsing 5 MB takes about
/// a second, and a burst of changes should cost one parse, not one each.
const DEBOUNCE: Duration = Duration::from_millis(300);

/// Where the session is in the protocol's life cycle.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Waiting for `initialize`.
    Uninitialized,
    /// Serving.
    Running,
    /// `shutdown` received; waiting for `exit`.
    ShuttingDown,
}

/// An error answer to a request.
struct Failure(ErrorCode, String);

type Answer = Result<Value, Failure>;

fn params<P: DeserializeOwned>(v: Value) -> Result<P, Failure> {
    serde_json::from_value(v).map_err(|e| Failure(ErrorCode::InvalidParams, format!("invalid params: {e}")))
}

fn json(v: impl serde::Serialize) -> Answer {
    serde_json::to_value(v).map_err(|e| Failure(ErrorCode::InternalError, e.to_string()))
}

/// The server's state.
pub struct Server {
    conn: Connection,
    phase: Phase,
    encoding: Encoding,
    hierarchical_symbols: bool,
    idle: Option<Duration>,
    docs: HashMap<Uri, Document>,
    /// Documents waiting to be idle long enough for the analysis.
    idle_since: HashMap<Uri, Instant>,
    versions: Versions,
    checker: Lane<CheckJob>,
    checked: Receiver<CheckDone>,
    analyser: Lane<DeadlockJob>,
    analysed: Receiver<DeadlockDone>,
    /// The message being handled is a change that another change of the
    /// same document follows at once.
    more_changes: bool,
    /// Documents with a text that is not parsed yet.
    unparsed: Vec<Uri>,
    /// When to parse them at the latest.
    parse_at: Option<Instant>,
    /// Code-action requests that arrived after the analysis found a
    /// deadlock and before its suggestion: answered when it comes (or
    /// when the document changes), so that a client asking at once gets
    /// the quick fix instead of nothing.
    deferred: Vec<Request>,
}

/// The document a `didChange` notification is about.
fn change_of(m: &Message) -> Option<&str> {
    match m {
        Message::Notification(n) if n.method == notif::DidChangeTextDocument::METHOD => {
            n.params.get("textDocument")?.get("uri")?.as_str()
        }
        _ => None,
    }
}

impl Server {
    /// A server on a connection.
    pub fn new(conn: Connection) -> std::io::Result<Server> {
        let versions = Versions::default();
        let (checker, checked) = Lane::start("ctool-check", versions.clone(), worker::check)?;
        let (analyser, analysed) = Lane::start("ctool-deadlock", versions.clone(), worker::analyse)?;
        Ok(Server {
            conn,
            phase: Phase::Uninitialized,
            encoding: Encoding::Utf16,
            hierarchical_symbols: false,
            idle: Some(DEFAULT_IDLE),
            docs: HashMap::new(),
            idle_since: HashMap::new(),
            versions,
            checker,
            checked,
            analyser,
            analysed,
            more_changes: false,
            unparsed: Vec::new(),
            parse_at: None,
            deferred: Vec::new(),
        })
    }

    /// Serves until `exit` (or the client goes away). True when `shutdown`
    /// came first, as the protocol asks of a clean exit.
    pub fn run(mut self) -> bool {
        loop {
            // Overdue work first: a client that never stops sending must not
            // starve the timers.
            if self.next_deadline().is_some_and(|d| d <= Instant::now()) {
                self.on_idle();
            }
            let wait =
                self.next_deadline().map_or(Duration::from_secs(3600), |d| d.saturating_duration_since(Instant::now()));
            crossbeam_channel::select! {
                recv(self.conn.receiver) -> m => match m {
                    Ok(m) => {
                        // Everything already read: changes of one document
                        // that follow each other are parsed once, so that a
                        // server behind a fast typist on a large document
                        // catches up instead of parsing every keystroke.
                        let mut batch: VecDeque<Message> = VecDeque::from([m]);
                        batch.extend(self.conn.receiver.try_iter());
                        while let Some(m) = batch.pop_front() {
                            self.more_changes = change_of(&m).is_some() && change_of(&m) == batch.front().and_then(change_of);
                            if let Some(clean) = self.handle(m) {
                                return clean;
                            }
                        }
                        self.more_changes = false;
                    }
                    Err(_) => return self.phase == Phase::ShuttingDown,
                },
                recv(self.checked) -> r => {
                    if let Ok(r) = r {
                        self.on_checked(r);
                    }
                },
                recv(self.analysed) -> r => {
                    if let Ok(r) = r {
                        self.on_analysed(r);
                    }
                },
                default(wait) => self.on_idle(),
            }
        }
    }

    fn send(&self, m: impl Into<Message>) {
        // The writer only goes away with the process.
        let _ = self.conn.sender.send(m.into());
    }

    fn notify<N: notif::Notification>(&self, params: N::Params) {
        self.send(Notification::new(N::METHOD.to_string(), params));
    }

    fn log(&self, typ: MessageType, message: String) {
        self.notify::<notif::LogMessage>(lsp_types::LogMessageParams { typ, message });
    }

    /// Handles one message; `Some(clean)` when the session is over.
    fn handle(&mut self, m: Message) -> Option<bool> {
        // Requests, and the analysis a save asks for, need the current text
        // parsed; other notifications do not.
        let needs_parse = match &m {
            Message::Request(_) => true,
            Message::Notification(n) => n.method == notif::DidSaveTextDocument::METHOD,
            Message::Response(_) => false,
        };
        if needs_parse {
            self.parse_pending();
        }
        match m {
            Message::Request(r) if self.waits_for_suggestion(&r) => {
                self.deferred.push(r);
                None
            }
            Message::Request(r) => {
                let id = r.id.clone();
                let answer = match catch_unwind(AssertUnwindSafe(|| self.request(r))) {
                    Ok(a) => a,
                    Err(_) => {
                        Err(Failure(ErrorCode::InternalError, "the server failed on this request (a bug)".into()))
                    }
                };
                self.answer(id, answer);
                None
            }
            Message::Notification(n) => {
                if n.method == notif::Exit::METHOD {
                    return Some(self.phase == Phase::ShuttingDown);
                }
                if self.phase == Phase::Running {
                    let method = n.method.clone();
                    if catch_unwind(AssertUnwindSafe(|| self.notification(n))).is_err() {
                        self.log(MessageType::ERROR, format!("the server failed on `{method}` (a bug)"));
                    }
                    // A change ends the wait of a deferred quick fix.
                    self.flush_deferred();
                }
                None
            }
            Message::Response(_) => None,
        }
    }

    /// A code-action request for a document whose analysis found the tool
    /// not proved and whose suggestion is still being computed.
    fn waits_for_suggestion(&self, r: &Request) -> bool {
        if self.phase != Phase::Running || r.method != req::CodeActionRequest::METHOD {
            return false;
        }
        let Some(uri) = r.params.get("textDocument").and_then(|t| t.get("uri")).and_then(|u| u.as_str()) else {
            return false;
        };
        self.docs.values().any(|d| {
            d.uri.as_str() == uri
                && matches!(&d.deadlock, DeadlockState::Done(x)
                    if !x.proved && x.suggestion.is_none() && !x.suggestion_failed && !x.diagnostics.is_empty())
        })
    }

    /// Answers the deferred requests that no longer wait.
    fn flush_deferred(&mut self) {
        let waiting = std::mem::take(&mut self.deferred);
        for r in waiting {
            if self.waits_for_suggestion(&r) {
                self.deferred.push(r);
                continue;
            }
            let id = r.id.clone();
            let answer = match catch_unwind(AssertUnwindSafe(|| self.request(r))) {
                Ok(a) => a,
                Err(_) => Err(Failure(ErrorCode::InternalError, "the server failed on this request (a bug)".into())),
            };
            self.answer(id, answer);
        }
    }

    fn answer(&self, id: RequestId, a: Answer) {
        let r = match a {
            Ok(v) => Response { id, response_result: Ok(v) },
            Err(Failure(code, message)) => Response::new_err(id, code as i32, message),
        };
        self.send(r);
    }

    fn request(&mut self, r: Request) -> Answer {
        match (self.phase, r.method.as_str()) {
            (Phase::Uninitialized, req::Initialize::METHOD) => self.initialize(params(r.params)?),
            (Phase::Uninitialized, _) => {
                Err(Failure(ErrorCode::ServerNotInitialized, format!("`{}` before `initialize`", r.method)))
            }
            (Phase::ShuttingDown, _) => {
                Err(Failure(ErrorCode::InvalidRequest, format!("`{}` after `shutdown`", r.method)))
            }
            (Phase::Running, req::Initialize::METHOD) => {
                Err(Failure(ErrorCode::InvalidRequest, "the server is already initialized".into()))
            }
            (Phase::Running, req::Shutdown::METHOD) => {
                self.phase = Phase::ShuttingDown;
                Ok(Value::Null)
            }
            (Phase::Running, _) => self.feature(r),
        }
    }

    fn initialize(&mut self, p: InitializeParams) -> Answer {
        let offered = p.capabilities.general.as_ref().and_then(|g| g.position_encodings.as_ref());
        let utf8 = offered.is_some_and(|v| v.contains(&PositionEncodingKind::UTF8));
        self.encoding = if utf8 { Encoding::Utf8 } else { Encoding::Utf16 };
        self.hierarchical_symbols = p
            .capabilities
            .text_document
            .as_ref()
            .and_then(|t| t.document_symbol.as_ref())
            .and_then(|s| s.hierarchical_document_symbol_support)
            .unwrap_or(false);
        if let Some(ms) =
            p.initialization_options.as_ref().and_then(|o| o.get("deadlockIdleMs")).and_then(Value::as_u64)
        {
            self.idle = (ms > 0).then(|| Duration::from_millis(ms));
        }
        self.phase = Phase::Running;
        let capabilities = ServerCapabilities {
            position_encoding: Some(if utf8 { PositionEncodingKind::UTF8 } else { PositionEncodingKind::UTF16 }),
            text_document_sync: Some(TextDocumentSyncCapability::Options(TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(TextDocumentSyncKind::FULL),
                save: Some(TextDocumentSyncSaveOptions::SaveOptions(SaveOptions { include_text: Some(false) })),
                ..Default::default()
            })),
            hover_provider: Some(HoverProviderCapability::Simple(true)),
            definition_provider: Some(OneOf::Left(true)),
            references_provider: Some(OneOf::Left(true)),
            document_symbol_provider: Some(OneOf::Left(true)),
            completion_provider: Some(CompletionOptions {
                trigger_characters: Some(vec![".".to_string()]),
                ..Default::default()
            }),
            document_formatting_provider: Some(OneOf::Left(true)),
            code_action_provider: Some(CodeActionProviderCapability::Options(CodeActionOptions {
                code_action_kinds: Some(vec![lsp_types::CodeActionKind::QUICKFIX]),
                ..Default::default()
            })),
            ..Default::default()
        };
        json(InitializeResult {
            capabilities,
            server_info: Some(ServerInfo { name: "ctoolc".into(), version: Some(env!("CARGO_PKG_VERSION").into()) }),
        })
    }

    fn doc(&self, id: &TextDocumentIdentifier) -> Result<&Document, Failure> {
        self.docs.get(&id.uri).ok_or_else(|| {
            Failure(ErrorCode::InvalidParams, format!("unknown document `{}` (not opened)", id.uri.as_str()))
        })
    }

    fn feature(&mut self, r: Request) -> Answer {
        let enc = self.encoding;
        match r.method.as_str() {
            req::HoverRequest::METHOD => {
                let p: lsp_types::HoverParams = params(r.params)?;
                let doc = self.doc(&p.text_document_position_params.text_document)?;
                let off = doc.offset(p.text_document_position_params.position, enc);
                let found = match doc.symbols.at(off) {
                    Some(o) => hover::symbol(doc, &o.sym).map(|t| (t, o.span)),
                    None => doc.symbols.number_at(off).and_then(|n| hover::number(n).map(|t| (t, n.span))),
                };
                json(found.map(|(value, span)| Hover {
                    contents: HoverContents::Markup(MarkupContent { kind: MarkupKind::Markdown, value }),
                    range: Some(doc.range(span, enc)),
                }))
            }
            req::GotoDefinition::METHOD => {
                let p: lsp_types::GotoDefinitionParams = params(r.params)?;
                let doc = self.doc(&p.text_document_position_params.text_document)?;
                let off = doc.offset(p.text_document_position_params.position, enc);
                let locs = navigate::definition(doc, off, enc);
                json((!locs.is_empty()).then_some(GotoDefinitionResponse::Array(locs)))
            }
            req::References::METHOD => {
                let p: lsp_types::ReferenceParams = params(r.params)?;
                let doc = self.doc(&p.text_document_position.text_document)?;
                let off = doc.offset(p.text_document_position.position, enc);
                json(navigate::references(doc, off, p.context.include_declaration, enc))
            }
            req::DocumentSymbolRequest::METHOD => {
                let p: lsp_types::DocumentSymbolParams = params(r.params)?;
                let doc = self.doc(&p.text_document)?;
                let symbols = navigate::document_symbols(doc, enc);
                json(if self.hierarchical_symbols {
                    DocumentSymbolResponse::Nested(symbols)
                } else {
                    DocumentSymbolResponse::Flat(navigate::flatten(doc, symbols, None))
                })
            }
            req::Completion::METHOD => {
                let p: lsp_types::CompletionParams = params(r.params)?;
                let doc = self.doc(&p.text_document_position.text_document)?;
                json(complete::complete(doc, p.text_document_position.position, enc))
            }
            req::Formatting::METHOD => {
                let p: lsp_types::DocumentFormattingParams = params(r.params)?;
                let doc = self.doc(&p.text_document)?;
                edits::format(doc, enc).map_err(|e| Failure(ErrorCode::RequestFailed, e.to_string())).and_then(json)
            }
            req::CodeActionRequest::METHOD => {
                let p: lsp_types::CodeActionParams = params(r.params)?;
                let doc = self.doc(&p.text_document)?;
                let actions: Vec<CodeActionOrCommand> = edits::suggest_action(doc, enc, &p.context.diagnostics)
                    .into_iter()
                    .map(CodeActionOrCommand::CodeAction)
                    .collect();
                json(actions)
            }
            m => Err(Failure(ErrorCode::MethodNotFound, format!("unknown method `{m}`"))),
        }
    }

    fn notification(&mut self, n: Notification) {
        let method = n.method.clone();
        let parsed = match method.as_str() {
            notif::DidOpenTextDocument::METHOD => params(n.params).map(|p| self.did_open(p)),
            notif::DidChangeTextDocument::METHOD => params(n.params).map(|p| self.did_change(p)),
            notif::DidSaveTextDocument::METHOD => params(n.params).map(|p| self.did_save(p)),
            notif::DidCloseTextDocument::METHOD => params(n.params).map(|p| self.did_close(p)),
            _ => Ok(()), // `initialized`, `$/cancelRequest`, settings: nothing to do
        };
        if let Err(Failure(_, why)) = parsed {
            self.log(MessageType::WARNING, format!("`{method}` ignored: {why}"));
        }
    }

    fn did_open(&mut self, p: lsp_types::DidOpenTextDocumentParams) {
        let t = p.text_document;
        let doc = Document::new(t.uri.clone(), t.version, t.text, self.encoding);
        self.docs.insert(t.uri.clone(), doc);
        self.changed(&t.uri);
    }

    fn did_change(&mut self, p: lsp_types::DidChangeTextDocumentParams) {
        let uri = p.text_document.uri;
        let Some(doc) = self.docs.get_mut(&uri) else {
            self.log(MessageType::WARNING, format!("change of unknown document `{}` ignored", uri.as_str()));
            return;
        };
        doc.apply(p.text_document.version, p.content_changes, self.encoding);
        let large = doc.is_large();
        if !self.unparsed.contains(&uri) {
            self.unparsed.push(uri);
        }
        if large {
            self.parse_at = Some(Instant::now() + DEBOUNCE);
        } else if !self.more_changes {
            self.parse_pending();
        }
    }

    fn did_save(&mut self, p: lsp_types::DidSaveTextDocumentParams) {
        self.analyse(&p.text_document.uri);
    }

    fn did_close(&mut self, p: lsp_types::DidCloseTextDocumentParams) {
        let uri = p.text_document.uri;
        self.docs.remove(&uri);
        self.idle_since.remove(&uri);
        self.versions.set(&uri, None);
        self.notify::<notif::PublishDiagnostics>(PublishDiagnosticsParams {
            uri,
            diagnostics: Vec::new(),
            version: None,
        });
    }

    /// Parses the documents whose last change was not parsed (every request
    /// sees the current text parsed).
    fn parse_pending(&mut self) {
        self.parse_at = None;
        for uri in std::mem::take(&mut self.unparsed) {
            if let Some(doc) = self.docs.get_mut(&uri) {
                doc.parse(self.encoding);
                self.changed(&uri);
            }
        }
    }

    fn snapshot(&self, doc: &Document) -> Snapshot {
        Snapshot {
            key: Key { uri: doc.uri.clone(), version: doc.version },
            text: doc.text.clone(),
            index: doc.index.clone(),
            encoding: self.encoding,
        }
    }

    /// After a new text: the syntax errors are published at once; a text
    /// that parses goes to the compiler. The idle clock starts either way.
    fn changed(&mut self, uri: &Uri) {
        let Some(doc) = self.docs.get(uri) else { return };
        self.versions.set(uri, Some(doc.version));
        if doc.checked.is_some() {
            self.publish(uri);
        } else {
            self.checker.submit(CheckJob(self.snapshot(doc)));
        }
        match self.idle {
            Some(_) => self.idle_since.insert(uri.clone(), Instant::now()),
            None => self.idle_since.remove(uri),
        };
    }

    fn publish(&self, uri: &Uri) {
        let Some(d) = self.docs.get(uri) else { return };
        let Some(diagnostics) = d.all_diagnostics() else { return };
        self.notify::<notif::PublishDiagnostics>(PublishDiagnosticsParams {
            uri: uri.clone(),
            diagnostics,
            version: Some(d.version),
        });
    }

    /// Sends the current version of a document to the analysis, unless it
    /// has errors or its analysis is already running or done; while the
    /// compiler runs, the analysis waits for it.
    fn analyse(&mut self, uri: &Uri) {
        self.idle_since.remove(uri);
        let Some(doc) = self.docs.get(uri) else { return };
        if !matches!(doc.deadlock, DeadlockState::NotRun | DeadlockState::Wanted) {
            return;
        }
        let next = match &doc.checked {
            None => DeadlockState::Wanted,
            Some(c) if c.has_errors => DeadlockState::NotRun,
            Some(c) => match c.compiled.clone() {
                Some(compiled) => {
                    self.analyser.submit(DeadlockJob { snapshot: self.snapshot(doc), compiled });
                    DeadlockState::Queued
                }
                None => DeadlockState::NotRun,
            },
        };
        if let Some(doc) = self.docs.get_mut(uri) {
            doc.deadlock = next;
        }
    }

    fn next_deadline(&self) -> Option<Instant> {
        let idle = self.idle.and_then(|idle| self.idle_since.values().min().map(|t| *t + idle));
        [idle, self.parse_at].into_iter().flatten().min()
    }

    fn on_idle(&mut self) {
        if self.parse_at.is_some_and(|t| t <= Instant::now()) {
            self.parse_pending();
        }
        let Some(idle) = self.idle else { return };
        let now = Instant::now();
        let due: Vec<Uri> = self.idle_since.iter().filter(|(_, t)| **t + idle <= now).map(|(u, _)| u.clone()).collect();
        for uri in due {
            self.analyse(&uri);
        }
    }

    /// The document of a result, if the result is for its current version.
    fn current(&mut self, key: &Key) -> Option<&mut Document> {
        self.docs.get_mut(&key.uri).filter(|d| d.version == key.version)
    }

    fn on_checked(&mut self, r: CheckDone) {
        let Some(doc) = self.current(&r.key) else { return }; // stale
        doc.checked = Some(r.checked);
        let wanted = matches!(doc.deadlock, DeadlockState::Wanted);
        self.publish(&r.key.uri);
        if wanted {
            self.analyse(&r.key.uri);
        }
    }

    fn on_analysed(&mut self, r: DeadlockDone) {
        let Some(doc) = self.current(&r.key) else { return }; // stale
        match r.outcome {
            Outcome::Analysis { diagnostics, proved } => {
                doc.deadlock = DeadlockState::Done(DeadlockResult {
                    diagnostics,
                    proved,
                    suggestion: None,
                    suggestion_failed: false,
                });
                self.publish(&r.key.uri);
            }
            Outcome::Suggestion(s) => {
                if let DeadlockState::Done(d) = &mut doc.deadlock {
                    d.suggestion = Some(s);
                }
            }
            Outcome::Failed(why) => {
                if let DeadlockState::Done(d) = &mut doc.deadlock {
                    // The suggestion failed: the analysis stands, no fix.
                    d.suggestion_failed = true;
                } else {
                    doc.deadlock = DeadlockState::Done(DeadlockResult::default());
                }
                self.log(MessageType::ERROR, format!("{}: {why}", r.key.uri.as_str()));
            }
        }
        self.flush_deferred();
    }
}
