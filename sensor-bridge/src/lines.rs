//! Lines out of a byte stream, each of bounded length, whatever comes in: a
//! stream without newlines (a hostile sender, `/dev/zero`, a binary file) costs
//! one line's worth of memory, not the stream's.

/// The longest line kept (bytes, newline included): NMEA 0183 allows 82
/// characters, and a canboat line of the largest fast packet (223 data bytes at
/// three characters each, after its time, priority, PGN and addresses) is under 800.
pub const MAX_LINE_BYTES: usize = 1024;

/// One line as it came: its bytes without the newline, or too long to keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line<'a> {
    /// A line of at most [`MAX_LINE_BYTES`].
    Kept(&'a [u8]),
    /// A longer line, cut: its length in bytes, newline included.
    TooLong(usize),
}

impl Line<'_> {
    /// Bytes on the wire, newline included (for pacing an untimed log).
    pub fn wire_len(&self) -> usize {
        match self {
            Line::Kept(b) => b.len() + 1,
            Line::TooLong(n) => *n,
        }
    }
}

/// Splits chunks of a stream into lines, holding at most one line.
#[derive(Debug)]
pub struct Lines {
    line: Vec<u8>,
    /// Bytes of the current line so far, once it is too long to keep.
    overlong: Option<usize>,
}

impl Default for Lines {
    fn default() -> Self {
        Lines {
            line: Vec::with_capacity(MAX_LINE_BYTES),
            overlong: None,
        }
    }
}

impl Lines {
    /// Takes the next bytes of the stream, handing each line they end to `f`.
    pub fn push(&mut self, mut chunk: &[u8], f: &mut impl FnMut(Line<'_>)) {
        while !chunk.is_empty() {
            let (part, ends) = match chunk.iter().position(|b| *b == b'\n') {
                Some(i) => (&chunk[..=i], true),
                None => (chunk, false),
            };
            chunk = &chunk[part.len()..];
            self.take(part);
            if ends {
                self.end(f);
            }
        }
    }

    /// The stream ended: a last line without its newline is a line too.
    pub fn finish(&mut self, f: &mut impl FnMut(Line<'_>)) {
        if !self.line.is_empty() || self.overlong.is_some() {
            self.line.push(b'\n');
            self.overlong = self.overlong.map(|n| n + 1);
            self.end(f);
        }
    }

    fn take(&mut self, part: &[u8]) {
        match &mut self.overlong {
            Some(n) => *n += part.len(),
            None if self.line.len() + part.len() <= MAX_LINE_BYTES => {
                self.line.extend_from_slice(part);
            }
            None => {
                self.overlong = Some(self.line.len() + part.len());
                self.line.clear();
            }
        }
    }

    /// `self.line` ends with its newline, or the line was too long.
    fn end(&mut self, f: &mut impl FnMut(Line<'_>)) {
        match self.overlong.take() {
            Some(n) => f(Line::TooLong(n)),
            None => f(Line::Kept(&self.line[..self.line.len() - 1])),
        }
        self.line.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(chunks: &[&[u8]]) -> Vec<Result<Vec<u8>, usize>> {
        let mut out = Vec::new();
        let mut lines = Lines::default();
        let mut f = |l: Line<'_>| {
            out.push(match l {
                Line::Kept(b) => Ok(b.to_vec()),
                Line::TooLong(n) => Err(n),
            })
        };
        for c in chunks {
            lines.push(c, &mut f);
        }
        lines.finish(&mut f);
        out
    }

    #[test]
    fn lines_are_cut_at_newlines_across_chunks() {
        let got = split(&[b"$A*00\r\n$B", b"*00\n\n", b"$C"]);
        let want: Vec<Result<Vec<u8>, usize>> = vec![
            Ok(b"$A*00\r".to_vec()),
            Ok(b"$B*00".to_vec()),
            Ok(Vec::new()),
            Ok(b"$C".to_vec()),
        ];
        assert_eq!(got, want);
    }

    /// A megabyte without a newline is one line too long, counted with its
    /// length, and the line after it is read as it is.
    #[test]
    fn a_stream_without_newlines_is_one_line_too_long() {
        let zeros = vec![0u8; 1 << 20];
        let got = split(&[&zeros[..1000], &zeros[1000..], b"\n$OK\n"]);
        assert_eq!(got, vec![Err((1 << 20) + 1), Ok(b"$OK".to_vec())]);
        let exact = vec![b'x'; MAX_LINE_BYTES - 1];
        assert_eq!(split(&[&exact, b"\n"]), vec![Ok(exact.clone())]);
        let over = vec![b'x'; MAX_LINE_BYTES];
        assert_eq!(split(&[&over, b"\n"]), vec![Err(MAX_LINE_BYTES + 1)]);
    }

    #[test]
    fn nothing_in_is_no_line() {
        assert!(split(&[]).is_empty());
        assert!(split(&[b""]).is_empty());
    }
}
