//! End-to-end tests of `ctoolc lsp`: a client that spawns the binary and
//! speaks Content-Length framed JSON-RPC over its stdin and stdout, as an
//! editor does.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
const URI: &str = "file:///work/demo.ctool";
/// Long enough for a slow CI machine; every wait ends as soon as the answer is there.
const PATIENCE: Duration = Duration::from_secs(60);
/// The tests that measure latency take turns, so that they measure the
/// server and not each other.
static TIMED: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A client of one server process.
struct Client {
    child: Child,
    /// `None` once the client has closed its end.
    stdin: Option<ChildStdin>,
    rx: Receiver<Value>,
    /// Notifications read while waiting for something else.
    backlog: Vec<Value>,
    next_id: i64,
}

fn read_message(r: &mut impl BufRead) -> Option<Value> {
    let mut len = None;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length: ") {
            len = v.parse::<usize>().ok();
        }
    }
    let mut body = vec![0; len?];
    r.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

impl Client {
    fn start() -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_ctoolc"))
            .arg("lsp")
            .current_dir(ROOT)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("ctoolc lsp starts");
        let stdin = child.stdin.take();
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            while let Some(m) = read_message(&mut stdout) {
                if tx.send(m).is_err() {
                    return;
                }
            }
        });
        Client { child, stdin, rx, backlog: Vec::new(), next_id: 1 }
    }

    /// Starts a server and initializes it with these client capabilities
    /// and options; returns the `initialize` result.
    fn initialized(capabilities: Value, options: Value) -> (Client, Value) {
        let mut c = Client::start();
        let r = c.request(
            "initialize",
            json!({"processId": null, "rootUri": null, "capabilities": capabilities, "initializationOptions": options}),
        );
        c.notify("initialized", json!({}));
        (c, r["result"].clone())
    }

    fn send_raw(&mut self, bytes: &[u8]) {
        let stdin = self.stdin.as_mut().expect("the input is open");
        stdin.write_all(bytes).unwrap();
        stdin.flush().unwrap();
    }

    fn send(&mut self, v: &Value) {
        let body = serde_json::to_vec(v).unwrap();
        let mut frame = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
        frame.extend(body);
        self.send_raw(&frame);
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.send(&json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    fn next(&mut self, deadline: Instant) -> Option<Value> {
        match self.rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            Ok(m) => Some(m),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => panic!("the server closed its output"),
        }
    }

    /// The next message with this id (responses), keeping notifications.
    fn response(&mut self, id: &Value) -> Value {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let m = self.next(deadline).unwrap_or_else(|| panic!("no response to request {id}"));
            if m.get("id") == Some(id) && m.get("method").is_none() {
                return m;
            }
            self.backlog.push(m);
        }
    }

    /// Sends a request and waits for its response (the whole message).
    fn request(&mut self, method: &str, params: Value) -> Value {
        let id = json!(self.next_id);
        self.next_id += 1;
        self.send(&json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        self.response(&id)
    }

    /// The first notification (backlog first) for which `pick` is true.
    fn notification(&mut self, what: &str, pick: impl Fn(&Value) -> bool) -> Value {
        if let Some(i) = self.backlog.iter().position(&pick) {
            return self.backlog.remove(i);
        }
        let deadline = Instant::now() + PATIENCE;
        loop {
            let m = self.next(deadline).unwrap_or_else(|| panic!("no {what}"));
            if pick(&m) {
                return m;
            }
            self.backlog.push(m);
        }
    }

    /// The diagnostics published for `version` of the document; `with` says
    /// which of several publications of that version to take.
    fn diagnostics_where(&mut self, version: i64, with: impl Fn(&[Value]) -> bool) -> Vec<Value> {
        let n = self.notification(&format!("diagnostics for version {version}"), |m| {
            m["method"] == "textDocument/publishDiagnostics"
                && m["params"]["uri"] == URI
                && m["params"]["version"] == version
                && with(m["params"]["diagnostics"].as_array().map_or(&[][..], |v| v))
        });
        n["params"]["diagnostics"].as_array().unwrap().clone()
    }

    fn diagnostics(&mut self, version: i64) -> Vec<Value> {
        self.diagnostics_where(version, |_| true)
    }

    fn open(&mut self, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": URI, "languageId": "ctool", "version": 1, "text": text}}),
        );
    }

    fn change(&mut self, version: i64, text: &str) {
        self.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": URI, "version": version}, "contentChanges": [{"text": text}]}),
        );
    }

    fn at(&mut self, method: &str, pos: (usize, usize), extra: Value) -> Value {
        let mut p = json!({"textDocument": {"uri": URI}, "position": {"line": pos.0, "character": pos.1}});
        if let (Some(p), Some(e)) = (p.as_object_mut(), extra.as_object()) {
            p.extend(e.clone());
        }
        self.request(method, p)
    }

    /// Shuts the server down and returns its exit status.
    fn shutdown(mut self) -> i32 {
        let r = self.request("shutdown", Value::Null);
        assert_eq!(r["result"], Value::Null, "{r}");
        self.notify("exit", Value::Null);
        let deadline = Instant::now() + PATIENCE;
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s.code().expect("exited normally");
            }
            assert!(Instant::now() < deadline, "the server did not exit");
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Client {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The (line, UTF-16 column) of the `nth` match of `needle` in `text`.
fn pos16(text: &str, needle: &str, nth: usize) -> (usize, usize) {
    let off = text.match_indices(needle).nth(nth).unwrap_or_else(|| panic!("`{needle}` #{nth}")).0;
    let line = text[..off].matches('\n').count();
    let start = text[..off].rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..off].encode_utf16().count())
}

fn range_start(v: &Value) -> (usize, usize) {
    (v["start"]["line"].as_u64().unwrap() as usize, v["start"]["character"].as_u64().unwrap() as usize)
}

/// A valid tool with non-ASCII comments before names on the same line.
const GOOD: &str = "// Démo: one robot, two chambers 😀
tool demo {
    handling 1500 ms
    loadport LP at (0, 0, 0)
    /* Kammer Ä */ module PM.1 at (1000, 500, 0) process 30 s
    module PM.2 at (1000, -500, 0) process 30 s
    robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
        pick from LP, PM.*
        place into LP, PM.*
        move to LP, PM.*
    }
    /* é */ recipe LP -> PM.* -> LP
    deadlock \"R keeps an arm free\" {
        holding R.1, R.2
        full PM.*
        step 1
    }
}
";

fn code_of(d: &Value) -> &str {
    d["code"].as_str().unwrap_or("")
}

#[test]
fn diagnostics_follow_the_edits() {
    let (mut c, init) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    assert_eq!(init["capabilities"]["positionEncoding"], "utf-16", "{init}");
    assert_eq!(init["serverInfo"]["name"], "ctoolc");
    // An unknown module after a non-ASCII comment on the same line.
    let broken = GOOD.replace("recipe LP -> PM.* -> LP", "recipe LP -> PM.3 -> LP");
    c.open(&broken);
    let d = c.diagnostics(1);
    let unknown: Vec<&Value> = d.iter().filter(|d| code_of(d) == "ctool::resolve::unknown-module").collect();
    assert_eq!(unknown.len(), 1, "{d:?}");
    let (line, col) = pos16(&broken, "PM.3", 0);
    assert_eq!(range_start(&unknown[0]["range"]), (line, col));
    assert_eq!(unknown[0]["range"]["end"]["character"], col + 4);
    assert_eq!(unknown[0]["severity"], 1);
    assert_eq!(unknown[0]["source"], "ctool");
    assert!(unknown[0]["message"].as_str().unwrap().contains("help:"), "{}", unknown[0]);
    // Fixed: no diagnostics left.
    c.change(2, GOOD);
    assert_eq!(c.diagnostics(2), Vec::<Value>::new());
    // A duplicate: the other declaration is a related location.
    let dup = GOOD.replace("module PM.2", "module PM.1");
    c.change(3, &dup);
    let d = c.diagnostics(3);
    let dup_d = d.iter().find(|d| code_of(d) == "ctool::resolve::duplicate").expect("a duplicate error");
    let related = dup_d["relatedInformation"].as_array().expect("related information");
    assert_eq!(related[0]["location"]["uri"], URI);
    assert_eq!(range_start(&related[0]["location"]["range"]), pos16(&dup, "PM.1", 0), "{dup_d}");
    // A syntax error.
    c.change(4, &GOOD.replace("pick from", "pik from"));
    let d = c.diagnostics(4);
    assert_eq!(code_of(&d[0]), "ctool::syntax::unexpected", "{d:?}");
    assert_eq!(range_start(&d[0]["range"]), pos16(GOOD, "pick from", 0));
    // A client that sends ranges anyway (UTF-16, after a non-ASCII comment).
    c.change(5, GOOD);
    c.diagnostics(5);
    let (l, col) = pos16(GOOD, "PM.* -> LP", 0);
    let range = json!({"start": {"line": l, "character": col}, "end": {"line": l, "character": col + 4}});
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 6}, "contentChanges": [{"range": range, "text": "PM.9"}]}),
    );
    let d = c.diagnostics(6);
    assert_eq!(code_of(&d[0]), "ctool::resolve::unknown-module", "{d:?}");
    assert_eq!(range_start(&d[0]["range"]), (l, col));
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn hover_definition_references_symbols() {
    let caps = json!({"textDocument": {"documentSymbol": {"hierarchicalDocumentSymbolSupport": true}}});
    let (mut c, _) = Client::initialized(caps, json!({"deadlockIdleMs": 0}));
    c.open(GOOD);
    assert!(c.diagnostics(1).is_empty());

    let h = c.at("textDocument/hover", pos16(GOOD, "PM.*", 3), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    assert!(text.contains("group") && text.contains("PM.1") && text.contains("PM.2"), "{text}");
    let h = c.at("textDocument/hover", pos16(GOOD, "PM.1", 0), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    for want in [
        "process module",
        "recipe step 2",
        "process time 30 s",
        "wafers/h",
        "%",
        "throughput bound (robots included)",
        "mean bound (on average over the process-time draws)",
    ] {
        assert!(text.contains(want), "`{want}` missing from {text}");
    }
    assert_eq!(range_start(&h["result"]["range"]), pos16(GOOD, "PM.1", 0));
    let h = c.at("textDocument/hover", pos16(GOOD, "R arms", 0), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    for want in ["robot", "2 arms", "1000 mm/s", "pick from", "`LP`"] {
        assert!(text.contains(want), "`{want}` missing from {text}");
    }
    let h = c.at("textDocument/hover", pos16(GOOD, "1500", 0), json!({}));
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("= 1.5 s"), "{h}");
    let h = c.at("textDocument/hover", pos16(GOOD, "mm/s", 0), json!({}));
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("= 1 m/s"), "{h}");

    // Definition: a name, a group (every member), an arm.
    let d = c.at("textDocument/definition", pos16(GOOD, "PM.*", 3), json!({}));
    let locs = d["result"].as_array().expect("locations");
    assert_eq!(locs.len(), 2, "{d}");
    assert_eq!(range_start(&locs[0]["range"]), pos16(GOOD, "PM.1", 0));
    let d = c.at("textDocument/definition", pos16(GOOD, "LP", 2), json!({}));
    assert_eq!(range_start(&d["result"][0]["range"]), pos16(GOOD, "LP", 0), "{d}");
    let (l, col) = pos16(GOOD, "R.2", 0);
    let d = c.at("textDocument/definition", (l, col + 2), json!({}));
    assert_eq!(range_start(&d["result"][0]["range"]), pos16(GOOD, "2 speed", 0), "{d}");
    let d = c.at("textDocument/definition", pos16(GOOD, "R.1", 0), json!({}));
    assert_eq!(range_start(&d["result"][0]["range"]), pos16(GOOD, "R arms", 0), "{d}");

    // References of PM.2: its declaration and the five `PM.*`.
    let r = c.at("textDocument/references", pos16(GOOD, "PM.2", 0), json!({"context": {"includeDeclaration": true}}));
    assert_eq!(r["result"].as_array().unwrap().len(), 6, "{r}");
    let r = c.at("textDocument/references", pos16(GOOD, "LP", 1), json!({"context": {"includeDeclaration": false}}));
    assert_eq!(r["result"].as_array().unwrap().len(), 5, "{r}");
    let r = c.at("textDocument/references", pos16(GOOD, "PM.*", 0), json!({"context": {"includeDeclaration": false}}));
    assert_eq!(r["result"].as_array().unwrap().len(), 5, "{r}");

    let s = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    let tool = &s["result"][0];
    assert_eq!(tool["name"], "demo");
    let names: Vec<&str> = tool["children"].as_array().unwrap().iter().map(|x| x["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["LP", "PM.1", "PM.2", "R", "recipe", "R keeps an arm free"]);
    assert_eq!(range_start(&tool["children"][1]["selectionRange"]), pos16(GOOD, "PM.1", 0));
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn completion_and_formatting() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    c.open(GOOD);
    let labels = |v: &Value| -> Vec<String> {
        v["result"]["items"].as_array().unwrap().iter().map(|i| i["label"].as_str().unwrap().to_string()).collect()
    };
    // After a number: units first.
    let (l, col) = pos16(GOOD, "s\n    module PM.2", 0);
    let r = c.at("textDocument/completion", (l, col), json!({}));
    let items = labels(&r);
    for want in ["s", "ms", "min", "mm/s", "m/s", "%"] {
        assert!(items.contains(&want.to_string()), "{items:?}");
    }
    // A name: keywords and declared names, the edit replacing the dotted word.
    let (l, col) = pos16(GOOD, "PM.*\n        move", 0);
    let r = c.at("textDocument/completion", (l, col + 3), json!({}));
    let items = labels(&r);
    for want in ["module", "recipe", "PM.1", "PM.*", "R", "R.2", "LP"] {
        assert!(items.contains(&want.to_string()), "`{want}` missing: {items:?}");
    }
    let pm1 = r["result"]["items"].as_array().unwrap().iter().find(|i| i["label"] == "PM.1").unwrap();
    assert_eq!(range_start(&pm1["textEdit"]["range"]), (l, col), "{pm1}");

    // Formatting gives what `ctoolc fmt` writes.
    let messy =
        GOOD.replace("    handling 1500 ms", "handling   1500ms").replace("pick from LP, PM.*", "pick from LP,PM.*");
    c.change(2, &messy);
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": URI}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    let edits = r["result"].as_array().expect("edits");
    assert_eq!(edits.len(), 1, "{r}");
    let formatted = apply(&messy, &edits[0]);
    let file = ctool_grammar::parse(&messy).unwrap();
    assert_eq!(formatted, ctool_grammar::format(&file, &messy));
    c.change(3, &formatted);
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": URI}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert_eq!(r["result"], json!([]), "{r}");
    // A file with syntax errors is not formatted.
    c.change(4, "tool t {");
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": URI}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert!(r["error"]["message"].as_str().unwrap().contains("syntax"), "{r}");
    assert_eq!(c.shutdown(), 0);
}

/// Applies one text edit with a UTF-16 range.
fn apply(text: &str, edit: &Value) -> String {
    let offset = |p: &Value| {
        let (line, ch) = (p["line"].as_u64().unwrap() as usize, p["character"].as_u64().unwrap() as usize);
        let start: usize = text.split_inclusive('\n').take(line).map(str::len).sum();
        let mut units = 0;
        for (i, c) in text[start..].char_indices() {
            if units >= ch || c == '\n' {
                return start + i;
            }
            units += c.len_utf16();
        }
        text.len()
    };
    let (a, b) = (offset(&edit["range"]["start"]), offset(&edit["range"]["end"]));
    format!("{}{}{}", &text[..a], edit["newText"].as_str().unwrap(), &text[b..])
}

#[test]
fn deadlock_analysis_on_save_and_its_quick_fix() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let spec = std::fs::read_to_string(format!("{ROOT}/tests/fixtures/deadlock/single-arm-two-stages.ctool")).unwrap();
    c.open(&spec);
    assert!(c.diagnostics(1).iter().all(|d| d["severity"] != 1), "the spec compiles");
    // Nothing to fix before the analysis has run.
    let none = c.request("textDocument/codeAction", json!({"textDocument": {"uri": URI}, "range": {"start": {"line": 0, "character": 0}, "end": {"line": 0, "character": 0}}, "context": {"diagnostics": []}}));
    assert_eq!(none["result"], json!([]), "{none}");
    c.notify("textDocument/didSave", json!({"textDocument": {"uri": URI}}));
    let d = c.diagnostics_where(1, |d| d.iter().any(|d| d["code"] == "ctool::deadlock::reachable"));
    let dead = d.iter().find(|d| code_of(d) == "ctool::deadlock::reachable").unwrap();
    assert_eq!(dead["severity"], 1);
    let related = dead["relatedInformation"].as_array().expect("the counterexample");
    let steps: Vec<&str> = related
        .iter()
        .filter_map(|r| r["message"].as_str())
        .filter(|m| m.starts_with("counterexample action"))
        .collect();
    assert!(steps.len() >= 3, "{related:?}");
    assert!(steps[0].starts_with("counterexample action 1: R pick"), "{steps:?}");
    assert!(dead["message"].as_str().unwrap().contains("--suggest"), "{dead}");

    // Asked at once, while the suggestion is still being computed: the
    // answer waits for it and holds the quick fix.
    let params = json!({"textDocument": {"uri": URI}, "range": dead["range"], "context": {"diagnostics": [dead]}});
    let r = c.request("textDocument/codeAction", params.clone());
    let action =
        r["result"].as_array().and_then(|a| a.first()).cloned().unwrap_or_else(|| panic!("no code action: {r}"));
    assert_eq!(action["kind"], "quickfix");
    assert_eq!(action["diagnostics"][0]["code"], "ctool::deadlock::reachable");
    let edits = action["edit"]["changes"][URI].as_array().expect("edits");
    let fixed = apply(&spec, &edits[0]);
    assert!(fixed.contains("// suggested by `ctoolc check --suggest`\n    deadlock \""), "{fixed}");
    // With the patterns the tool is proved: the analysis finds nothing.
    c.change(2, &fixed);
    assert!(c.diagnostics(2).is_empty());
    c.notify("textDocument/didSave", json!({"textDocument": {"uri": URI}}));
    let analysed = c.notification("the analysis of the fixed spec", |m| {
        m["method"] == "textDocument/publishDiagnostics" && m["params"]["version"] == 2
    });
    assert_eq!(analysed["params"]["diagnostics"], json!([]), "{analysed}");
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn the_analysis_runs_when_idle_never_on_errors_and_never_publishes_stale_results() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 50}));
    let spec = std::fs::read_to_string(format!("{ROOT}/tests/fixtures/deadlock/single-arm-two-stages.ctool")).unwrap();
    // A document with errors, saved and left idle: no analysis.
    c.open(&spec.replace("recipe LP -> S1", "recipe LP -> S9"));
    assert!(c.diagnostics(1).iter().any(|d| d["severity"] == 1));
    c.notify("textDocument/didSave", json!({"textDocument": {"uri": URI}}));
    std::thread::sleep(Duration::from_millis(200));
    // Version 2 is saved (analysis queued), version 3 follows at once and is
    // analysed once idle.
    c.change(2, &spec);
    c.notify("textDocument/didSave", json!({"textDocument": {"uri": URI}}));
    c.change(3, &spec.replace("process 30 s", "process 31 s"));
    c.diagnostics_where(3, |d| d.iter().any(|d| d["code"] == "ctool::deadlock::reachable"));
    std::thread::sleep(Duration::from_millis(300));
    let r = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    assert!(r["result"].is_array());
    let publications: Vec<(i64, bool)> = c
        .backlog
        .iter()
        .filter(|m| m["method"] == "textDocument/publishDiagnostics")
        .map(|m| {
            let dl = m["params"]["diagnostics"]
                .as_array()
                .unwrap()
                .iter()
                .any(|d| code_of(d).starts_with("ctool::deadlock"));
            (m["params"]["version"].as_i64().unwrap(), dl)
        })
        .collect();
    assert!(!publications.iter().any(|&(v, dl)| v == 1 && dl), "a document with errors was analysed: {publications:?}");
    // Once version 3 is out, nothing older follows.
    if let Some(first3) = publications.iter().position(|&(v, _)| v == 3) {
        assert!(publications[first3..].iter().all(|&(v, _)| v == 3), "{publications:?}");
    }
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn malformed_and_early_messages_get_errors_not_a_crash() {
    let mut c = Client::start();
    // Before `initialize`.
    let r = c.at("textDocument/hover", (0, 0), json!({}));
    assert_eq!(r["error"]["code"], -32002, "{r}");
    let r = c.request("initialize", json!({"capabilities": "not an object"}));
    assert_eq!(r["error"]["code"], -32602, "{r}");
    let r = c.request("initialize", json!({"capabilities": {}}));
    assert!(r["result"]["capabilities"].is_object(), "{r}");
    c.notify("initialized", json!({}));
    let r = c.request("initialize", json!({"capabilities": {}}));
    assert_eq!(r["error"]["code"], -32600, "{r}");

    // Bodies that are not JSON, or no message; an id that is neither a number nor a string.
    let error_for = |c: &mut Client, body: &[u8]| {
        let mut frame = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
        frame.extend(body);
        c.send_raw(&frame);
        c.response(&Value::Null)
    };
    assert_eq!(error_for(&mut c, b"{\"jsonrpc\": \"2.0\", \"id\": 7, \"method\": ")["error"]["code"], -32700);
    assert_eq!(error_for(&mut c, b"[1, 2, 3]")["error"]["code"], -32600);
    assert_eq!(error_for(&mut c, br#"{"jsonrpc": "2.0", "id": [1], "method": "shutdown"}"#)["error"]["code"], -32600);
    assert_eq!(error_for(&mut c, "\u{fffe}\u{0}".as_bytes())["error"]["code"], -32700);
    // Bad headers: a length that is not a number, no length at all, a header
    // line without a colon. Each gets an error; the server then skips to the
    // next `Content-Length` header and answers the next request.
    let bad: [&[u8]; 3] =
        [b"Content-Length: twelve\r\n\r\n{\"x\": 1}", b"Content-Type: application/json\r\n\r\n{}", b"garbage\r\n"];
    for b in bad {
        c.send_raw(b);
        assert_eq!(c.response(&Value::Null)["error"]["code"], -32700);
        let r = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
        assert_eq!(r["error"]["code"], -32602, "the server reads on after a bad header: {r}");
    }

    // Unknown methods, unknown documents, bad params.
    let r = c.request("textDocument/frobnicate", json!({}));
    assert_eq!(r["error"]["code"], -32601, "{r}");
    let r = c.at("textDocument/hover", (0, 0), json!({}));
    assert_eq!(r["error"]["code"], -32602, "{r}");
    assert!(r["error"]["message"].as_str().unwrap().contains("unknown document"), "{r}");
    let r = c.request("textDocument/hover", json!({"textDocument": 5}));
    assert_eq!(r["error"]["code"], -32602, "{r}");
    c.notify("textDocument/didOpen", json!({"textDocument": {"uri": 12}}));
    let log = c.notification("a log message", |m| m["method"] == "window/logMessage");
    assert!(log["params"]["message"].as_str().unwrap().contains("didOpen"), "{log}");
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 2}, "contentChanges": [{"text": "x"}]}),
    );
    c.notify("$/unknownNotification", json!({}));
    // Positions far outside the document, a document that is not a tool.
    c.open("not a tool at all é\n");
    assert_eq!(code_of(&c.diagnostics(1)[0]), "ctool::syntax::unexpected");
    for (l, ch) in [(0, 999), (99, 0), (u32::MAX as usize, u32::MAX as usize)] {
        for m in ["textDocument/hover", "textDocument/definition", "textDocument/completion"] {
            let r = c.at(m, (l, ch), json!({}));
            assert!(r.get("error").is_none(), "{m} at {l}:{ch}: {r}");
        }
    }
    let r = c.at("textDocument/references", (0, 0), json!({"context": {"includeDeclaration": true}}));
    assert_eq!(r["result"], json!([]), "{r}");

    // After `shutdown` only `exit` is accepted.
    let r = c.request("shutdown", Value::Null);
    assert_eq!(r["result"], Value::Null);
    let r = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    assert_eq!(r["error"]["code"], -32600, "{r}");
    c.notify("exit", Value::Null);
    let status = c.child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
}

#[test]
fn exit_without_shutdown_is_status_1() {
    let (mut c, _) = Client::initialized(json!({}), json!({}));
    c.notify("exit", Value::Null);
    assert_eq!(c.child.wait().unwrap().code(), Some(1));
    // And a client that just goes away.
    let (mut c, _) = Client::initialized(json!({}), json!({}));
    c.stdin = None;
    assert_eq!(c.child.wait().unwrap().code(), Some(1));
}

#[test]
fn utf8_positions_when_the_client_offers_them() {
    let caps = json!({"general": {"positionEncodings": ["utf-16", "utf-8"]}});
    let (mut c, init) = Client::initialized(caps, json!({"deadlockIdleMs": 0}));
    assert_eq!(init["capabilities"]["positionEncoding"], "utf-8", "{init}");
    let broken = GOOD.replace("recipe LP -> PM.* -> LP", "recipe LP -> PM.3 -> LP");
    c.open(&broken);
    let d = c.diagnostics(1);
    let off = broken.find("PM.3").unwrap();
    let line_start = broken[..off].rfind('\n').unwrap() + 1;
    let (line, _) = pos16(&broken, "PM.3", 0);
    assert_eq!(range_start(&d[0]["range"]), (line, off - line_start), "{d:?}");
    // UTF-8 columns in requests too: the hover on `PM.1` after `Ä`.
    let off = GOOD.find("PM.1").unwrap();
    let (line, _) = pos16(GOOD, "PM.1", 0);
    c.change(2, GOOD);
    let col = off - (GOOD[..off].rfind('\n').unwrap() + 1);
    let h = c.at("textDocument/hover", (line, col), json!({}));
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("`PM.1`"), "{h}");
    assert_eq!(range_start(&h["result"]["range"]), (line, col));
    assert_eq!(c.shutdown(), 0);
}

/// A tool of `n` generated process modules (about 70 bytes each).
fn generated(n: usize) -> String {
    let mut s = String::from(
        "// generated: many modules, one robot\ntool big {\n    handling 1 s\n    loadport LP at (0, 0, 0)\n",
    );
    for i in 0..n {
        s.push_str(&format!("    module PM.{i} at ({}, {}, 0) process 30 s  // station {i}\n", 1000 + i, i % 977));
    }
    s.push_str("    robot R arms 2 speed 1000 mm/s at (500, 0, 0) {\n        pick from LP, PM.*\n        place into LP, PM.*\n    }\n");
    s.push_str("    recipe LP -> PM.* -> LP\n}\n");
    s
}

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

/// Times one request.
fn timed(c: &mut Client, method: &str, pos: (usize, usize), extra: Value) -> (Value, Duration) {
    let t = Instant::now();
    let r = c.at(method, pos, extra);
    (r, t.elapsed())
}

/// A 5 MB document (more modules than ctool supports, so the compiler refuses
/// it), but the server does not wait for the compiler.
/// A syntax error is reported within 2 s of the change, also at the end of a
/// burst of changes (they are parsed once), and requests are answered within
/// 2 s while the compiler still runs on an older version.
#[test]
fn a_5_mb_document_stays_responsive() {
    let _turn = TIMED.lock().unwrap_or_else(|e| e.into_inner());
    let n = 5_000_000 / 69;
    let text = generated(n);
    assert!(text.len() >= 5_000_000, "{} bytes", text.len());
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let t = Instant::now();
    c.open(&text);
    // A request answered after the open: the server has read and parsed it.
    let (r, _) = timed(&mut c, "textDocument/hover", (0, 0), json!({}));
    assert!(r.get("error").is_none(), "{r}");
    let open = t.elapsed();

    let broken = |v: usize| text.replacen(&format!("    module PM.{v} at"), &format!("    module PM.{v} att"), 1);
    let t = Instant::now();
    c.change(2, &broken(17));
    let d = c.diagnostics(2);
    let syntax = t.elapsed();
    assert_eq!(code_of(&d[0]), "ctool::syntax::unexpected", "{d:?}");
    assert_eq!(range_start(&d[0]["range"]).0, pos16(&broken(17), "att", 0).0);

    // A burst of ten changes, as from typing, the last one a syntax error.
    let t = Instant::now();
    for v in 3..=12 {
        c.change(v, &text.replacen("station 4711\n", &format!("station 4711 edit {v}\n"), 1));
    }
    c.change(13, &broken(23));
    let d = c.diagnostics(13);
    let burst = t.elapsed();
    assert_eq!(range_start(&d[0]["range"]).0, pos16(&broken(23), "att", 0).0);

    // A valid text: the compiler starts on it; requests do not wait for it.
    let t = Instant::now();
    c.change(14, &text);
    let (h, _) = timed(&mut c, "textDocument/hover", pos16(&text, "PM.4711 ", 0), json!({}));
    let after_change = t.elapsed();
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("`PM.4711`"), "{h}");
    let (h, hover) = timed(&mut c, "textDocument/hover", pos16(&text, "PM.4711 ", 0), json!({}));
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("`PM.4711`"), "{h}");
    let (r, definition) = timed(&mut c, "textDocument/definition", pos16(&text, "LP ->", 0), json!({}));
    assert_eq!(range_start(&r["result"][0]["range"]), pos16(&text, "LP at", 0), "{r}");
    let (l, col) = pos16(&text, "PM.*\n        place", 0);
    let (r, completion) = timed(&mut c, "textDocument/completion", (l, col + 4), json!({}));
    assert_eq!(r["result"]["isIncomplete"], true, "a long list is cut and completed on the server");
    // Answers of many thousand locations: measured, not bounded.
    let (r, group) = timed(&mut c, "textDocument/definition", pos16(&text, "PM.*", 0), json!({}));
    assert_eq!(r["result"].as_array().map(Vec::len), Some(n));
    let t = Instant::now();
    let r = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    let outline = t.elapsed();
    assert!(r["result"].as_array().is_some_and(|a| a.len() > n), "every module is in the outline");
    eprintln!(
        "5 MB document ({} bytes, {n} modules): open {:.2} s; syntax error diagnostics {:.2} s after a change, {:.2} s after a burst of 11; \
         a hover right after a change {:.2} s; then hover {:.2} s, definition {:.2} s, completion {:.2} s; \
         definition of `PM.*` ({n} locations) {:.2} s, outline {:.2} s",
        text.len(),
        secs(open),
        secs(syntax),
        secs(burst),
        secs(after_change),
        secs(hover),
        secs(definition),
        secs(completion),
        secs(group),
        secs(outline)
    );
    let bounded = [
        ("syntax diagnostics", syntax),
        ("diagnostics after a burst", burst),
        ("hover", hover),
        ("definition", definition),
        ("completion", completion),
    ];
    for (what, d) in bounded {
        assert!(d < Duration::from_secs(2), "{what} took {d:?}");
    }
    assert_eq!(c.shutdown(), 0);
}

/// The compiler's diagnostics after a change, on the largest generated tool
/// whose compile meets 2 s in the test build (see docs/editors.md for the
/// compiler's times). `CTOOL_LSP_BIG_MODULES`
/// sets the number of modules, for measuring.
#[test]
fn compiler_diagnostics_of_a_large_document_within_2_s() {
    let _turn = TIMED.lock().unwrap_or_else(|e| e.into_inner());
    let n: usize = std::env::var("CTOOL_LSP_BIG_MODULES").ok().and_then(|v| v.parse().ok()).unwrap_or(2_500);
    let text = generated(n);
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let t = Instant::now();
    c.open(&text);
    let d = c.diagnostics(1);
    let open = t.elapsed();
    assert!(d.iter().all(|d| d["severity"] != 1), "{:?}", &d[..d.len().min(3)]);
    // A change that breaks module 1, then one that fixes it again.
    let broken = text.replacen("process 30 s  // station 1\n", "process 30  // station 1\n", 1);
    let t = Instant::now();
    c.change(2, &broken);
    let d = c.diagnostics(2);
    let broke = t.elapsed();
    assert!(d.iter().any(|d| code_of(d) == "ctool::resolve::missing-unit"), "{:?}", &d[..d.len().min(3)]);
    let t = Instant::now();
    c.change(3, &text);
    let d = c.diagnostics(3);
    let fixed = t.elapsed();
    assert!(d.iter().all(|d| d["severity"] != 1));
    let h = c.at("textDocument/hover", pos16(&text, "PM.5 ", 0), json!({}));
    assert!(h["result"]["contents"]["value"].as_str().unwrap().contains("wafers/h"), "{h}");
    eprintln!(
        "large document ({} bytes, {n} modules): diagnostics {:.2} s after opening, {:.2} s and {:.2} s after a change",
        text.len(),
        secs(open),
        secs(broke),
        secs(fixed)
    );
    assert!(
        broke < Duration::from_secs(2) && fixed < Duration::from_secs(2),
        "diagnostics took {broke:?} and {fixed:?}"
    );
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn the_grammar_knows_every_keyword_and_the_extension_ships_it() {
    let grammar = std::fs::read_to_string(format!("{ROOT}/editors/ctool.tmLanguage.json")).unwrap();
    let shipped = std::fs::read_to_string(format!("{ROOT}/editors/vscode/syntaxes/ctool.tmLanguage.json")).unwrap();
    assert_eq!(
        grammar, shipped,
        "editors/vscode/syntaxes/ctool.tmLanguage.json must be a copy of editors/ctool.tmLanguage.json"
    );
    let g: Value = serde_json::from_str(&grammar).unwrap();
    assert_eq!(g["scopeName"], "source.ctool");
    let keywords = g["repository"]["keywords"]["patterns"].to_string();
    for kw in ctool_grammar::KEYWORDS {
        assert!(
            keywords.contains(&format!("({kw}|"))
                || keywords.contains(&format!("|{kw}|"))
                || keywords.contains(&format!("|{kw})")),
            "the grammar does not highlight the keyword `{kw}`"
        );
    }
    let package: Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{ROOT}/editors/vscode/package.json")).unwrap()).unwrap();
    assert_eq!(package["contributes"]["grammars"][0]["path"], "./syntaxes/ctool.tmLanguage.json");
    assert_eq!(package["contributes"]["languages"][0]["extensions"][0], ".ctool");
    let ext = std::fs::read_to_string(format!("{ROOT}/editors/vscode/extension.js")).unwrap();
    assert!(ext.contains("args: [\"lsp\"]"));
}

/// An editor that quits closes the server's output and error streams before
/// the server has written everything: the server still ends as the session
/// says (0 after `shutdown` and `exit`), not with a broken pipe (exit 2) or
/// a panic writing its error to a closed stderr (exit 101).
#[test]
fn a_closed_output_ends_the_session_cleanly() {
    fn frame(v: &Value) -> Vec<u8> {
        let b = v.to_string();
        format!("Content-Length: {}\r\n\r\n{b}", b.len()).into_bytes()
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_ctoolc"))
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin
        .write_all(&frame(&json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}})))
        .unwrap();
    stdin.flush().unwrap();
    // The answer to `initialize` is read; then the editor is gone.
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert!(line.starts_with("Content-Length"), "{line}");
    drop(out);
    drop(child.stderr.take());
    for m in [
        json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
        json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": URI, "languageId": "ctool", "version": 1, "text": "tool t {\n"}}}),
        json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown"}),
        json!({"jsonrpc": "2.0", "method": "exit"}),
    ] {
        // The server may already have stopped reading: a failed write is fine.
        let _ = stdin.write_all(&frame(&m));
    }
    drop(stdin);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}");
}

/// Hover on `deadlock auto` tells what the synthesised masks forbid, and
/// the outline lists the statement.
#[test]
fn hover_on_deadlock_auto_shows_the_table() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let spec = std::fs::read_to_string(format!("{ROOT}/tests/fixtures/pass/deadlock-auto.ctool")).unwrap();
    c.open(&spec);
    assert!(c.diagnostics(1).iter().all(|d| d["severity"] != 1), "the spec compiles");
    let h = c.at("textDocument/hover", pos16(&spec, "deadlock auto", 1), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    assert!(text.contains("maximally permissive") && text.contains("137 are reachable"), "{text}");
    let outline = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    assert!(outline.to_string().contains("deadlock auto"), "{outline}");
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn hover_on_deadlock_auto_of_a_large_tool_shows_the_compositional_patterns() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let track = std::fs::read_to_string(format!("{ROOT}/examples/track.ctool")).unwrap();
    let spec = ctool_compiler::with_masks(&track, ctool_compiler::Masks::Auto).unwrap();
    c.open(&spec);
    assert!(c.diagnostics(1).iter().all(|d| d["severity"] != 1), "the spec compiles");
    let h = c.at("textDocument/hover", pos16(&spec, "deadlock auto", 0), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    assert!(text.contains("compositional synthesis") && text.contains("7 deadlock patterns"), "{text}");
    assert!(text.contains("carrying 4"), "{text}");
    assert_eq!(c.shutdown(), 0);
}

#[test]
fn wafer_types_hover_complete_and_outline() {
    let (mut c, _) = Client::initialized(json!({}), json!({"deadlockIdleMs": 0}));
    let spec = std::fs::read_to_string(format!("{ROOT}/tests/fixtures/pass/wafer-types.ctool")).unwrap();
    c.open(&spec);
    assert!(c.diagnostics(1).iter().all(|d| d["severity"] != 1), "the spec compiles");
    // The type's name in the mix: its steps and its share of the cycle.
    let h = c.at("textDocument/hover", pos16(&spec, "B\n", 0), json!({}));
    let text = h["result"]["contents"]["value"].as_str().unwrap_or_default().to_string();
    assert!(text.contains("wafer type") && text.contains("steps 5 to 8") && text.contains("1 of every 3"), "{text}");
    // Go to definition: the recipe that names it.
    let d = c.at("textDocument/definition", pos16(&spec, "A 2", 0), json!({}));
    assert_eq!(range_start(&d["result"][0]["range"]), pos16(&spec, "A: LP", 0), "{d}");
    // Completion offers the types.
    let items = c.at("textDocument/completion", pos16(&spec, "A 2", 0), json!({}));
    assert!(items.to_string().contains("\"wafer type\""), "{items}");
    let outline = c.request("textDocument/documentSymbol", json!({"textDocument": {"uri": URI}}));
    assert!(outline.to_string().contains("recipe A") && outline.to_string().contains("\"mix\""), "{outline}");
    assert_eq!(c.shutdown(), 0);
}
