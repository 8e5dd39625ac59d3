//! A cursor over a whole file in memory for text formats with embedded binary blocks (legacy
//! VTK) and plain text formats (TetGen): whitespace tokens, lines, raw bytes, with every error
//! naming the file and the place (line for text, byte offset inside binary data).
//!
//! Counts read from a file are checked against the bytes that remain before anything is
//! allocated: an ASCII value needs at least two bytes (a digit and a separator, the last one
//! one), a binary value its width.

use std::path::Path;

use crate::error::{Error, Place, Result};

pub(crate) struct Scanner<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    /// Report places as byte offsets (binary files) rather than line numbers.
    pub binary: bool,
}

impl<'a> Scanner<'a> {
    pub fn new(path: &'a Path, data: &'a [u8]) -> Scanner<'a> {
        Scanner {
            path,
            data,
            pos: 0,
            binary: false,
        }
    }

    pub fn pos(&self) -> usize {
        self.pos
    }

    /// The file this scanner reads, for errors.
    pub fn path(&self) -> &'a Path {
        self.path
    }

    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    pub fn at_end(&mut self) -> bool {
        self.skip_whitespace();
        self.pos >= self.data.len()
    }

    /// The place of byte offset `at`: its line in a text file, the offset in a binary one.
    pub fn place(&self, at: usize) -> Place {
        if self.binary {
            Place::Byte(at)
        } else {
            let at = at.min(self.data.len());
            Place::Line(1 + self.data[..at].iter().filter(|&&b| b == b'\n').count())
        }
    }

    pub fn error_at(&self, at: usize, message: impl Into<String>) -> Error {
        Error::parse(self.path, self.place(at), message)
    }

    /// Skips blanks, and `#` comments to the end of their line when `comments` is set.
    fn skip(&mut self, comments: bool) {
        while let Some(&b) = self.data.get(self.pos) {
            if b.is_ascii_whitespace() {
                self.pos += 1;
            } else if comments && b == b'#' {
                while self.data.get(self.pos).is_some_and(|&b| b != b'\n') {
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
    }

    pub fn skip_whitespace(&mut self) {
        self.skip(false);
    }

    /// Skips whitespace and `#` comments: the position is then that of the next token.
    pub fn skip_whitespace_and_comments(&mut self) {
        self.skip(true);
    }

    fn token_impl(&mut self, comments: bool) -> Option<(&'a [u8], usize)> {
        self.skip(comments);
        let start = self.pos;
        while self
            .data
            .get(self.pos)
            .is_some_and(|b| !(b.is_ascii_whitespace() || (comments && *b == b'#')))
        {
            self.pos += 1;
        }
        (self.pos > start).then(|| (&self.data[start..self.pos], start))
    }

    /// The next whitespace-separated token and its offset, or None at the end.
    pub fn token(&mut self) -> Option<(&'a [u8], usize)> {
        self.token_impl(false)
    }

    /// The next token, skipping `#` comments (TetGen).
    pub fn token_skipping_comments(&mut self) -> Option<(&'a [u8], usize)> {
        self.token_impl(true)
    }

    /// The next token without consuming it.
    pub fn peek_token(&mut self) -> Option<&'a [u8]> {
        let saved = self.pos;
        let token = self.token().map(|(t, _)| t);
        self.pos = saved;
        token
    }

    /// The next token as text; errors at the end of the file or on non-UTF-8 bytes.
    pub fn expect_token(&mut self, what: &str) -> Result<(&'a str, usize)> {
        let at = self.pos;
        let (bytes, start) = self
            .token()
            .ok_or_else(|| self.error_at(at, format!("unexpected end of file: expected {what}")))?;
        let text = std::str::from_utf8(bytes)
            .map_err(|_| self.error_at(start, format!("expected {what}, found non-UTF-8 bytes")))?;
        Ok((text, start))
    }

    /// The next token as a name: any bytes, those that are not UTF-8 shown as U+FFFD (as
    /// ParaView reads names in whatever encoding a writer used).
    pub fn expect_name(&mut self, what: &str) -> Result<(String, usize)> {
        let at = self.pos;
        let (bytes, start) = self
            .token()
            .ok_or_else(|| self.error_at(at, format!("unexpected end of file: expected {what}")))?;
        Ok((String::from_utf8_lossy(bytes).into_owned(), start))
    }

    /// The next token parsed as a count or index.
    pub fn expect_usize(&mut self, what: &str) -> Result<usize> {
        let (text, at) = self.expect_token(what)?;
        text.parse::<usize>().map_err(|_| {
            self.error_at(
                at,
                format!("expected {what} (a non-negative integer), found '{text}'"),
            )
        })
    }

    /// The rest of the current line (without the newline), consumed with the newline.
    pub fn line(&mut self) -> Option<(&'a [u8], usize)> {
        if self.pos >= self.data.len() {
            return None;
        }
        let start = self.pos;
        let end = self.data[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(self.data.len(), |i| start + i);
        self.pos = (end + 1).min(self.data.len());
        let line = &self.data[start..end];
        Some((line.strip_suffix(b"\r").unwrap_or(line), start))
    }

    /// Moves past the newline that ends the current line.
    pub fn skip_to_next_line(&mut self) {
        let _ = self.line();
    }

    /// Binary data starts right after the newline of the keyword line before it: moves
    /// there unless the cursor is already at the start of a line.
    pub fn start_binary_block(&mut self) {
        if self.pos > 0 && self.data[self.pos - 1] != b'\n' {
            self.skip_to_next_line();
        }
    }

    /// Checks that `count` values of `width` bytes each (width 0: ASCII) can still be in the
    /// file, before anything of that size is allocated.
    pub fn check_room(&self, count: usize, width: usize, what: &str) -> Result<()> {
        let remaining = self.remaining();
        let fits = if width == 0 {
            count <= remaining / 2 + 1
        } else {
            count.checked_mul(width).is_some_and(|n| n <= remaining)
        };
        if fits {
            Ok(())
        } else {
            Err(self.error_at(
                self.pos,
                format!(
                    "{what}: {count} values announced but only {remaining} bytes remain in the file"
                ),
            ))
        }
    }

    /// The next `n` raw bytes.
    pub fn bytes(&mut self, n: usize, what: &str) -> Result<(&'a [u8], usize)> {
        self.check_room(n, 1, what)?;
        let start = self.pos;
        self.pos += n;
        Ok((&self.data[start..self.pos], start))
    }

    /// Peeks at the bytes from offset `at` on (for width inference).
    pub fn bytes_from(&self, at: usize) -> &'a [u8] {
        &self.data[at.min(self.data.len())..]
    }
}
