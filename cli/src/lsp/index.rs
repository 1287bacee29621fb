//! Byte offsets of the source text and LSP positions, both ways.
//!
//! LSP counts a position's `character` in UTF-16 code units unless the
//! client and the server agree on UTF-8 (`positionEncoding`); the compiler's
//! spans are byte offsets. The index stores the byte offset of every line
//! start once per document version, so a conversion is a binary search plus
//! a walk over one line, never a scan of the file.

use lsp_types::{Position, Range};

/// How a position's `character` counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-8 code units (bytes).
    Utf8,
    /// UTF-16 code units, the protocol's default.
    Utf16,
}

/// The line starts of one text.
#[derive(Clone, Debug)]
pub struct LineIndex {
    /// Byte offset of the first character of each line; `starts[0] == 0`.
    starts: Vec<usize>,
    /// Byte length of the text.
    len: usize,
}

impl LineIndex {
    /// Indexes `text`. A line ends at `\n`, `\r\n` or a lone `\r`, as the
    /// protocol defines.
    pub fn new(text: &str) -> LineIndex {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'\n' => starts.push(i + 1),
                b'\r' if bytes.get(i + 1) != Some(&b'\n') => starts.push(i + 1),
                _ => {}
            }
            i += 1;
        }
        LineIndex { starts, len: text.len() }
    }

    /// Number of lines (a text ending in a line break has an empty last line).
    pub fn line_count(&self) -> usize {
        self.starts.len()
    }

    /// Byte range of line `line` without its line break.
    fn line_bounds(&self, text: &str, line: usize) -> (usize, usize) {
        let start = self.starts[line];
        let mut end = self.starts.get(line + 1).copied().unwrap_or(self.len);
        let b = text.as_bytes();
        if end > start && b.get(end - 1) == Some(&b'\n') {
            end -= 1;
        }
        if end > start && b.get(end - 1) == Some(&b'\r') {
            end -= 1;
        }
        (start, end)
    }

    /// The position of byte `offset` (clamped to the text, and moved back to
    /// the start of the character it falls into).
    pub fn position(&self, text: &str, offset: usize, enc: Encoding) -> Position {
        let mut offset = offset.min(self.len).min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.starts.partition_point(|&s| s <= offset).saturating_sub(1);
        let (start, end) = self.line_bounds(text, line);
        let prefix = &text[start..offset.min(end).max(start)];
        let character = match enc {
            Encoding::Utf8 => prefix.len(),
            Encoding::Utf16 => prefix.chars().map(char::len_utf16).sum(),
        };
        Position { line: clamp_u32(line), character: clamp_u32(character) }
    }

    /// The byte offset of `pos`. A line past the end gives the end of the
    /// text; a character past the end of its line gives the end of the line;
    /// a position inside a character (half a surrogate pair, a byte inside a
    /// UTF-8 sequence) gives the start of that character.
    pub fn offset(&self, text: &str, pos: Position, enc: Encoding) -> usize {
        let line = pos.line as usize;
        if line >= self.starts.len() {
            return self.len;
        }
        let (start, end) = self.line_bounds(text, line);
        let want = pos.character as usize;
        let mut units = 0;
        for (i, c) in text[start..end].char_indices() {
            let w = match enc {
                Encoding::Utf8 => c.len_utf8(),
                Encoding::Utf16 => c.len_utf16(),
            };
            if units + w > want {
                return start + i;
            }
            units += w;
        }
        end
    }

    /// The range of the byte span `start..end`.
    pub fn range(&self, text: &str, start: usize, end: usize, enc: Encoding) -> Range {
        Range { start: self.position(text, start, enc), end: self.position(text, end.max(start), enc) }
    }

    /// The range of the whole text.
    pub fn full_range(&self, text: &str, enc: Encoding) -> Range {
        self.range(text, 0, self.len, enc)
    }
}

fn clamp_u32(x: usize) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::{Encoding, LineIndex};
    use lsp_types::Position;

    fn pos(line: u32, character: u32) -> Position {
        Position { line, character }
    }

    #[test]
    fn ascii_positions_are_the_same_in_both_encodings() {
        let text = "tool t {\n  handling 1 s\n}\n";
        let ix = LineIndex::new(text);
        assert_eq!(ix.line_count(), 4);
        let off = text.find("handling").unwrap();
        for enc in [Encoding::Utf8, Encoding::Utf16] {
            assert_eq!(ix.position(text, off, enc), pos(1, 2));
            assert_eq!(ix.offset(text, pos(1, 2), enc), off);
        }
        assert_eq!(ix.position(text, text.len(), Encoding::Utf16), pos(3, 0));
    }

    #[test]
    fn non_ascii_shifts_utf16_and_utf8_differently() {
        // `é` is 2 bytes and 1 UTF-16 unit; `😀` is 4 bytes and 2 units.
        let text = "// é 😀 x\nPM";
        let ix = LineIndex::new(text);
        let x = text.find('x').unwrap();
        assert_eq!(ix.position(text, x, Encoding::Utf8), pos(0, 11));
        assert_eq!(ix.position(text, x, Encoding::Utf16), pos(0, 8));
        assert_eq!(ix.offset(text, pos(0, 8), Encoding::Utf16), x);
        assert_eq!(ix.offset(text, pos(0, 11), Encoding::Utf8), x);
        // Inside the surrogate pair, inside the UTF-8 sequence: the character's start.
        let emoji = text.find('😀').unwrap();
        assert_eq!(ix.offset(text, pos(0, 6), Encoding::Utf16), emoji);
        assert_eq!(ix.offset(text, pos(0, 7), Encoding::Utf8), emoji);
        assert_eq!(ix.position(text, emoji + 1, Encoding::Utf8), pos(0, 6));
        // The next line is not shifted at all.
        let pm = text.find("PM").unwrap();
        assert_eq!(ix.position(text, pm, Encoding::Utf16), pos(1, 0));
    }

    #[test]
    fn line_breaks_of_every_kind_and_out_of_range_positions() {
        let text = "a\r\nbc\rd\n";
        let ix = LineIndex::new(text);
        assert_eq!(ix.line_count(), 4);
        assert_eq!(ix.position(text, text.find('b').unwrap(), Encoding::Utf16), pos(1, 0));
        assert_eq!(ix.position(text, text.find('d').unwrap(), Encoding::Utf16), pos(2, 0));
        // The `\r` of `\r\n` belongs to no column of its line.
        assert_eq!(ix.offset(text, pos(0, 5), Encoding::Utf16), 1);
        assert_eq!(ix.offset(text, pos(9, 0), Encoding::Utf16), text.len());
        assert_eq!(ix.position(text, 999, Encoding::Utf8), pos(3, 0));
    }
}
