//! Content-Length framed JSON-RPC over a byte stream (stdin/stdout).
//!
//! lsp-server's own stdio transport stops reading at the first malformed
//! message, which ends the session; this one answers a malformed message
//! with a JSON-RPC error (id `null`) and goes on: after a bad header it skips
//! to the next `Content-Length` header, a body that is not JSON is a parse
//! error (-32700), JSON that is no message an invalid request (-32600).

use crossbeam_channel::{Receiver, Sender};
use lsp_server::{Connection, ErrorCode, Message};
use serde_json::{json, Value};
use std::io::{self, BufRead, Write};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::{self, JoinHandle};

/// A body larger than this is refused (its header is treated as broken):
/// a wrong length must not make the server allocate without bound.
const MAX_BODY: usize = 256 << 20;

/// The threads that move the bytes. Only the writer is joined: the reader
/// may stay blocked on stdin after the server has finished.
pub struct IoThreads {
    writer: JoinHandle<io::Result<()>>,
}

impl IoThreads {
    /// Waits until everything the server sent is written.
    pub fn join(self) -> io::Result<()> {
        self.writer.join().unwrap_or_else(|_| Err(io::Error::other("the writer thread panicked")))
    }
}

/// One frame of the input.
enum Frame {
    /// A body.
    Body(Vec<u8>),
    /// A header that cannot be used; the reader skips to the next header.
    Bad(String),
    /// End of input.
    Eof,
}

fn write_frame(w: &Mutex<Box<dyn Write + Send>>, body: &[u8]) -> io::Result<()> {
    let mut w = w.lock().unwrap_or_else(PoisonError::into_inner);
    write!(w, "Content-Length: {}\r\n\r\n", body.len())?;
    w.write_all(body)?;
    w.flush()
}

/// Reads one frame. With `resync`, lines are skipped up to one that holds a
/// `Content-Length` header (a message body and the next header share a line,
/// so the header may start in the middle of one).
fn read_frame(r: &mut dyn BufRead, resync: &mut bool) -> io::Result<Frame> {
    let mut length: Option<usize> = None;
    let mut first = true;
    let mut line = Vec::new();
    loop {
        line.clear();
        if r.read_until(b'\n', &mut line)? == 0 {
            return Ok(Frame::Eof);
        }
        let mut text = String::from_utf8_lossy(&line).into_owned();
        if *resync {
            match text.to_ascii_lowercase().find("content-length:") {
                Some(i) => {
                    text = text[i..].to_string();
                    *resync = false;
                }
                None => continue,
            }
        }
        let header = text.trim_end_matches(['\r', '\n']);
        if header.is_empty() {
            if first {
                continue; // stray line breaks between messages
            }
            break;
        }
        first = false;
        let Some((name, value)) = header.split_once(':') else {
            *resync = true;
            return Ok(Frame::Bad(format!("malformed header line {header:?}")));
        };
        if name.trim().eq_ignore_ascii_case("content-length") {
            match value.trim().parse::<usize>() {
                Ok(n) if n <= MAX_BODY => length = Some(n),
                Ok(n) => {
                    *resync = true;
                    return Ok(Frame::Bad(format!("Content-Length {n} is larger than {MAX_BODY} bytes")));
                }
                Err(_) => {
                    *resync = true;
                    return Ok(Frame::Bad(format!("bad Content-Length {:?}", value.trim())));
                }
            }
        }
    }
    let Some(n) = length else {
        *resync = true;
        return Ok(Frame::Bad("a message without a Content-Length header".into()));
    };
    let mut body = vec![0; n];
    r.read_exact(&mut body)?;
    Ok(Frame::Body(body))
}

fn error(code: ErrorCode, message: String) -> Value {
    json!({"jsonrpc": "2.0", "id": null, "error": {"code": code as i32, "message": message}})
}

/// A message, or the error response to send back for a body that is none.
fn decode(body: &[u8]) -> Result<Option<Message>, Value> {
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| error(ErrorCode::ParseError, format!("the message is not valid JSON: {e}")))?;
    let is_object = value.is_object();
    let has = |k: &str| value.get(k).is_some();
    if is_object && (has("result") || has("error")) && !has("method") {
        // A response to a request of ours; the server sends none.
        return Ok(None);
    }
    if !is_object || !has("method") {
        return Err(error(ErrorCode::InvalidRequest, "the message is no JSON-RPC request or notification".into()));
    }
    let is_request = has("id");
    let m: Message = serde_json::from_value(value)
        .map_err(|e| error(ErrorCode::InvalidRequest, format!("the message is no valid JSON-RPC message: {e}")))?;
    match (&m, is_request) {
        (Message::Request(_), true) | (Message::Notification(_), false) => Ok(Some(m)),
        // An `id` that is neither a number nor a string.
        _ => Err(error(ErrorCode::InvalidRequest, "the request id must be an integer or a string".into())),
    }
}

fn reader_loop(mut input: Box<dyn BufRead + Send>, to_server: Sender<Message>, out: Arc<Mutex<Box<dyn Write + Send>>>) {
    let mut resync = false;
    loop {
        let frame = match read_frame(&mut *input, &mut resync) {
            Ok(f) => f,
            Err(_) => return, // the input is gone; the server sees the channel close
        };
        let reply = match frame {
            Frame::Eof => return,
            Frame::Bad(why) => error(ErrorCode::ParseError, why),
            Frame::Body(body) => match decode(&body) {
                Ok(Some(m)) => {
                    let exit = matches!(&m, Message::Notification(n) if n.method == "exit");
                    if to_server.send(m).is_err() || exit {
                        return;
                    }
                    continue;
                }
                Ok(None) => continue,
                Err(reply) => reply,
            },
        };
        let body = serde_json::to_vec(&reply).unwrap_or_default();
        if write_frame(&out, &body).is_err() {
            return;
        }
    }
}

fn writer_loop(from_server: Receiver<Message>, out: Arc<Mutex<Box<dyn Write + Send>>>) -> io::Result<()> {
    for m in from_server {
        let mut v = serde_json::to_value(&m)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("jsonrpc".into(), json!("2.0"));
        }
        write_frame(&out, &serde_json::to_vec(&v)?)?;
    }
    Ok(())
}

/// A connection over any byte streams (stdio in the server, pipes in tests).
pub fn connect(input: Box<dyn BufRead + Send>, output: Box<dyn Write + Send>) -> io::Result<(Connection, IoThreads)> {
    let (to_server, receiver) = crossbeam_channel::unbounded();
    let (sender, from_server) = crossbeam_channel::unbounded();
    let out = Arc::new(Mutex::new(output));
    let out2 = out.clone();
    thread::Builder::new().name("ctool-lsp-reader".into()).spawn(move || reader_loop(input, to_server, out2))?;
    let writer = thread::Builder::new().name("ctool-lsp-writer".into()).spawn(move || writer_loop(from_server, out))?;
    Ok((Connection { sender, receiver }, IoThreads { writer }))
}

#[cfg(test)]
mod tests {
    use super::{decode, read_frame, Frame};

    fn frames(input: &str) -> Vec<Result<String, String>> {
        let mut r = input.as_bytes();
        let mut resync = false;
        let mut out = Vec::new();
        loop {
            match read_frame(&mut r, &mut resync) {
                Ok(Frame::Body(b)) => out.push(Ok(String::from_utf8(b).unwrap())),
                Ok(Frame::Bad(why)) => out.push(Err(why)),
                Ok(Frame::Eof) | Err(_) => return out,
            }
        }
    }

    #[test]
    fn bad_headers_are_skipped_to_the_next_message() {
        let ok = r#"{"jsonrpc":"2.0","method":"x"}"#;
        let input = format!(
            "Content-Length: abc\r\n\r\n{ok}Content-Length: {}\r\n\r\n{ok}garbage\r\nContent-Length: {}\r\n\r\n{ok}",
            ok.len(),
            ok.len()
        );
        let f = frames(&input);
        assert_eq!(f.len(), 4, "{f:?}");
        assert!(f[0].is_err());
        assert_eq!(f[1].as_deref(), Ok(ok));
        assert!(f[2].is_err(), "{f:?}");
        assert_eq!(f[3].as_deref(), Ok(ok));
    }

    #[test]
    fn bodies_that_are_no_messages_get_errors() {
        let code = |v: serde_json::Value| v["error"]["code"].as_i64();
        assert_eq!(decode(b"{not json").map_err(code).unwrap_err(), Some(-32700));
        assert_eq!(decode(b"[1, 2]").map_err(code).unwrap_err(), Some(-32600));
        assert_eq!(decode(br#"{"id": null, "method": "x"}"#).map_err(code).unwrap_err(), Some(-32600));
        assert!(decode(br#"{"id": 1, "result": null}"#).unwrap().is_none());
        assert!(decode(br#"{"id": "a", "method": "x", "params": {}}"#).unwrap().is_some());
    }
}
