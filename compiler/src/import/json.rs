//! A JSON reader of its own, because the importer needs what general-purpose
//! readers drop: the order of object keys (which defines IDs and the action
//! order in the reference format), duplicate keys (to report them), and the
//! byte span of every key and value (so that every diagnostic points at the
//! offending JSON text). RFC 8259; a leading byte-order mark is skipped.

use crate::codes;
use ctool_grammar::ast::Span;
use ctool_grammar::diag::Diagnostic;

/// What a value is.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `null`
    Null,
    /// `true` / `false`
    Bool(bool),
    /// Any number, as `f64`.
    Number(f64),
    /// A string, escapes decoded.
    String(String),
    /// An array.
    Array(Vec<Value>),
    /// An object, members in source order (duplicates kept).
    Object(Vec<Member>),
}

/// A value and the bytes it was read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    /// The value.
    pub kind: Kind,
    /// From its first to one past its last byte (quotes and brackets included).
    pub span: Span,
}

/// `"key": value`
#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    /// The key, escapes decoded.
    pub key: String,
    /// The key's span, quotes included.
    pub key_span: Span,
    /// The value.
    pub value: Value,
}

const MAX_DEPTH: usize = 128;

/// Parses one JSON value (RFC 8259; a leading byte-order mark is skipped).
pub fn parse(src: &str) -> Result<Value, Diagnostic> {
    let mut p = Parser { src, b: src.as_bytes(), pos: 0, depth: 0 };
    if src.starts_with('\u{feff}') {
        p.pos = 3;
    }
    p.ws();
    if p.pos >= p.b.len() {
        return Err(bad(
            Span::new(p.b.len(), p.b.len()),
            "the file is empty",
            "expected a JSON object",
            "the reference format is one JSON object with `args`, `unit_list`, ...",
        ));
    }
    let v = p.value()?;
    p.ws();
    if p.pos < p.b.len() {
        return Err(bad(
            p.token(p.pos),
            "unexpected text after the end of the JSON value",
            "after the end",
            "the file holds exactly one JSON object; remove what follows its closing `}`",
        ));
    }
    Ok(v)
}

fn bad(span: Span, msg: &str, label: &str, help: &str) -> Diagnostic {
    Diagnostic::error(codes::import::BAD_JSON, format!("invalid JSON: {msg}")).with_primary(span, label).with_help(help)
}

struct Parser<'a> {
    src: &'a str,
    b: &'a [u8],
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }

    fn ws(&mut self) {
        while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.peek() {
            self.pos += 1;
        }
    }

    /// The span of the token starting at `pos`: a word, a number-like
    /// run, or one character.
    fn token(&self, pos: usize) -> Span {
        if pos >= self.b.len() {
            return Span::new(self.b.len(), self.b.len());
        }
        if self.b[pos] == b'"' {
            let mut e = pos + 1;
            while e < self.b.len() && !matches!(self.b[e], b'"' | b'\n') {
                e += if self.b[e] == b'\\' { 2 } else { 1 };
            }
            if e < self.b.len() && self.b[e] == b'"' {
                return Span::new(pos, e + 1);
            }
        }
        let word = |c: u8| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'+' | b'-');
        if word(self.b[pos]) {
            let mut e = pos;
            while e < self.b.len() && word(self.b[e]) {
                e += 1;
            }
            return Span::new(pos, e);
        }
        let len = self.src[pos..].chars().next().map_or(1, char::len_utf8);
        Span::new(pos, pos + len)
    }

    fn eof(&self, open: usize, what: char) -> Diagnostic {
        let close = if what == '{' { '}' } else { ']' };
        bad(
            Span::new(open, open + 1),
            &format!("the file ends before this `{what}` is closed"),
            &format!("this `{what}` is never closed"),
            &format!("add the missing `{close}`"),
        )
        .with_label(Span::new(self.b.len(), self.b.len()), "the file ends here")
    }

    fn enter(&mut self, open: usize) -> Result<(), Diagnostic> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(bad(
                Span::new(open, open + 1),
                "nested too deeply",
                "too deep",
                &format!("at most {MAX_DEPTH} nested arrays and objects are read"),
            ));
        }
        Ok(())
    }

    fn value(&mut self) -> Result<Value, Diagnostic> {
        let start = self.pos;
        match self.peek() {
            None => Err(bad(
                Span::new(start, start),
                "unexpected end of file",
                "expected a value",
                "the file ends in the middle of the JSON text",
            )),
            Some(b'{') => self.object(),
            Some(b'[') => self.array(),
            Some(b'"') => {
                let (s, span) = self.string()?;
                Ok(Value { kind: Kind::String(s), span })
            }
            Some(b'-' | b'0'..=b'9') => self.number(),
            Some(c) if c.is_ascii_alphabetic() => {
                let mut e = start;
                while e < self.b.len() && (self.b[e].is_ascii_alphanumeric() || self.b[e] == b'_') {
                    e += 1;
                }
                let span = Span::new(start, e);
                let kind = match &self.src[start..e] {
                    "true" => Kind::Bool(true),
                    "false" => Kind::Bool(false),
                    "null" => Kind::Null,
                    w => {
                        let help = match w {
                            "True" | "False" => "JSON writes booleans as `true` and `false`".to_string(),
                            "None" => "JSON writes `null`".to_string(),
                            "NaN" | "Infinity" => "JSON has no NaN or Infinity; write a number".to_string(),
                            _ => format!("a string is written in double quotes: \"{w}\""),
                        };
                        return Err(bad(span, &format!("`{w}` is not a JSON value"), "not a value", &help));
                    }
                };
                self.pos = e;
                Ok(Value { kind, span })
            }
            Some(c) => {
                let help = if c == b'\'' {
                    "JSON strings are written in double quotes"
                } else {
                    "a value is an object `{...}`, an array `[...]`, a string `\"...\"`, a number, `true`, `false` or `null`"
                };
                Err(bad(self.token(start), "expected a value", "expected a value here", help))
            }
        }
    }

    fn object(&mut self) -> Result<Value, Diagnostic> {
        let open = self.pos;
        self.enter(open)?;
        self.pos += 1;
        let mut members = Vec::new();
        self.ws();
        if self.peek() == Some(b'}') {
            self.pos += 1;
            self.depth -= 1;
            return Ok(Value { kind: Kind::Object(members), span: Span::new(open, self.pos) });
        }
        let mut comma: Option<usize> = None;
        loop {
            self.ws();
            match self.peek() {
                Some(b'"') => {}
                Some(b'}') if comma.is_some() => {
                    let c = comma.unwrap_or(open);
                    return Err(bad(
                        Span::new(c, c + 1),
                        "trailing comma",
                        "no member follows this comma",
                        "JSON allows no comma after the last member of an object; remove it",
                    ));
                }
                None => return Err(self.eof(open, '{')),
                Some(_) => {
                    return Err(bad(
                        self.token(self.pos),
                        "expected a key in double quotes",
                        "expected `\"key\"`",
                        "object members are written `\"key\": value`",
                    ))
                }
            }
            let (key, key_span) = self.string()?;
            self.ws();
            match self.peek() {
                Some(b':') => self.pos += 1,
                None => return Err(self.eof(open, '{')),
                Some(_) => {
                    return Err(bad(
                        self.token(self.pos),
                        "expected `:` after the key",
                        "expected `:`",
                        &format!("write `\"{key}\": value`"),
                    ))
                }
            }
            self.ws();
            if self.peek().is_none() {
                return Err(self.eof(open, '{'));
            }
            let value = self.value()?;
            members.push(Member { key, key_span, value });
            self.ws();
            match self.peek() {
                Some(b',') => {
                    comma = Some(self.pos);
                    self.pos += 1;
                }
                Some(b'}') => {
                    self.pos += 1;
                    break;
                }
                None => return Err(self.eof(open, '{')),
                Some(_) => {
                    return Err(bad(
                        self.token(self.pos),
                        "expected `,` or `}` after a member",
                        "expected `,` or `}`",
                        "separate the members of an object with commas",
                    ))
                }
            }
        }
        self.depth -= 1;
        Ok(Value { kind: Kind::Object(members), span: Span::new(open, self.pos) })
    }

    fn array(&mut self) -> Result<Value, Diagnostic> {
        let open = self.pos;
        self.enter(open)?;
        self.pos += 1;
        let mut items = Vec::new();
        self.ws();
        if self.peek() == Some(b']') {
            self.pos += 1;
            self.depth -= 1;
            return Ok(Value { kind: Kind::Array(items), span: Span::new(open, self.pos) });
        }
        let mut comma: Option<usize> = None;
        loop {
            self.ws();
            match (self.peek(), comma) {
                (None, _) => return Err(self.eof(open, '[')),
                (Some(b']'), Some(c)) => {
                    return Err(bad(
                        Span::new(c, c + 1),
                        "trailing comma",
                        "no value follows this comma",
                        "JSON allows no comma after the last item of an array; remove it",
                    ))
                }
                _ => {}
            }
            items.push(self.value()?);
            self.ws();
            match self.peek() {
                Some(b',') => {
                    comma = Some(self.pos);
                    self.pos += 1;
                }
                Some(b']') => {
                    self.pos += 1;
                    break;
                }
                None => return Err(self.eof(open, '[')),
                Some(_) => {
                    return Err(bad(
                        self.token(self.pos),
                        "expected `,` or `]` after an item",
                        "expected `,` or `]`",
                        "separate the items of an array with commas",
                    ))
                }
            }
        }
        self.depth -= 1;
        Ok(Value { kind: Kind::Array(items), span: Span::new(open, self.pos) })
    }

    fn string(&mut self) -> Result<(String, Span), Diagnostic> {
        let open = self.pos;
        self.pos += 1;
        let mut out = String::new();
        let mut run = self.pos;
        loop {
            let Some(c) = self.peek() else {
                return Err(bad(
                    Span::new(open, self.b.len()),
                    "unterminated string",
                    "this string is never closed",
                    "end the string with `\"`",
                ));
            };
            match c {
                b'"' => {
                    out.push_str(&self.src[run..self.pos]);
                    self.pos += 1;
                    return Ok((out, Span::new(open, self.pos)));
                }
                b'\\' => {
                    out.push_str(&self.src[run..self.pos]);
                    let esc = self.pos;
                    self.pos += 1;
                    let e = self.peek();
                    self.pos += 1;
                    match e {
                        Some(b'"') => out.push('"'),
                        Some(b'\\') => out.push('\\'),
                        Some(b'/') => out.push('/'),
                        Some(b'b') => out.push('\u{8}'),
                        Some(b'f') => out.push('\u{c}'),
                        Some(b'n') => out.push('\n'),
                        Some(b'r') => out.push('\r'),
                        Some(b't') => out.push('\t'),
                        Some(b'u') => {
                            let hi = self.hex4(esc)?;
                            let ch = if (0xD800..0xDC00).contains(&hi)
                                && self.b.get(self.pos) == Some(&b'\\')
                                && self.b.get(self.pos + 1) == Some(&b'u')
                            {
                                let save = self.pos;
                                self.pos += 2;
                                let lo = self.hex4(save)?;
                                if (0xDC00..0xE000).contains(&lo) {
                                    char::from_u32(0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00))
                                } else {
                                    self.pos = save;
                                    None
                                }
                            } else {
                                char::from_u32(hi)
                            };
                            out.push(ch.unwrap_or('\u{fffd}'));
                        }
                        _ => {
                            let end = (esc + 1 + self.src[esc + 1..].chars().next().map_or(0, char::len_utf8))
                                .min(self.b.len());
                            return Err(bad(
                                Span::new(esc, end),
                                "invalid escape in a string",
                                "invalid escape",
                                "the escapes are \\\" \\\\ \\/ \\b \\f \\n \\r \\t and \\uXXXX",
                            ));
                        }
                    }
                    run = self.pos;
                }
                b'\n' => {
                    return Err(bad(
                        Span::new(open, self.pos),
                        "unterminated string",
                        "this string is never closed",
                        "end the string with `\"` on the same line (write a line break as \\n)",
                    ))
                }
                c if c < 0x20 => {
                    return Err(bad(
                        Span::new(self.pos, self.pos + 1),
                        "control character in a string",
                        "not allowed in a string",
                        "write it as an escape such as \\t",
                    ))
                }
                _ => self.pos += 1,
            }
        }
    }

    /// Four hex digits after `\u`; `esc` is the offset of the backslash.
    fn hex4(&mut self, esc: usize) -> Result<u32, Diagnostic> {
        let end = self.pos + 4;
        let digits = self.b.get(self.pos..end).filter(|d| d.iter().all(u8::is_ascii_hexdigit));
        match digits {
            Some(d) => {
                let text = std::str::from_utf8(d).unwrap_or("0");
                self.pos = end;
                Ok(u32::from_str_radix(text, 16).unwrap_or(0xfffd))
            }
            None => Err(bad(
                Span::new(esc, self.pos.min(self.b.len())),
                "invalid \\u escape",
                "expected four hex digits after \\u",
                "write a character as \\uXXXX, e.g. \\u00e9",
            )),
        }
    }

    fn number(&mut self) -> Result<Value, Diagnostic> {
        let start = self.pos;
        let digits = |p: &mut Self| {
            let s = p.pos;
            while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                p.pos += 1;
            }
            p.pos > s
        };
        let mut ok = true;
        if self.peek() == Some(b'-') {
            self.pos += 1;
        }
        match self.peek() {
            Some(b'0') => {
                self.pos += 1;
                if self.peek().is_some_and(|c| c.is_ascii_digit()) {
                    ok = false;
                }
            }
            Some(b'1'..=b'9') => {
                digits(self);
            }
            _ => ok = false,
        }
        if ok && self.peek() == Some(b'.') {
            self.pos += 1;
            ok = digits(self);
        }
        if ok && matches!(self.peek(), Some(b'e' | b'E')) {
            self.pos += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.pos += 1;
            }
            ok = digits(self);
        }
        if ok && self.peek().is_some_and(|c| c.is_ascii_alphanumeric() || c == b'.' || c == b'_') {
            ok = false;
        }
        let token = self.token(start);
        if !ok {
            let text = &self.src[token.start..token.end];
            return Err(bad(
                token,
                &format!("`{text}` is not a JSON number"),
                "invalid number",
                "numbers are written like `12`, `-0.5` or `1.5e3` (no leading zeros, no trailing `.`)",
            ));
        }
        let text = &self.src[start..self.pos];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Value { kind: Kind::Number(v), span: Span::new(start, self.pos) }),
            _ => Err(bad(
                Span::new(start, self.pos),
                &format!("`{text}` is too large"),
                "too large",
                "write a number within the range of a 64-bit float",
            )),
        }
    }
}
