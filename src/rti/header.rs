//! A reader for the ASCII headers of PTM and RTI files: whitespace-separated tokens,
//! followed by binary payload. Tracks the line number for error messages.

use super::error::ParseError;

/// Longest header token accepted; anything longer is binary data or a corrupt file.
const MAX_TOKEN: usize = 64;

pub struct HeaderReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> HeaderReader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0, line: 1 }
    }

    pub fn line(&self) -> usize {
        self.line
    }

    fn place(&self, what: &str) -> String {
        format!("header line {} ({what})", self.line)
    }

    fn skip_whitespace(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The next whitespace-separated token; `what` names it for errors.
    pub fn token(&mut self, what: &str) -> Result<&'a str, ParseError> {
        self.skip_whitespace();
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
            if self.pos - start > MAX_TOKEN {
                return Err(ParseError::new(
                    self.place(what),
                    "unreadable header: expected a short text field, found binary data",
                ));
            }
        }
        if start == self.pos {
            return Err(ParseError::new(
                self.place(what),
                "file ends inside the header (truncated?)",
            ));
        }
        std::str::from_utf8(&self.bytes[start..self.pos]).map_err(|_| {
            ParseError::new(self.place(what), "header field is not text (corrupt file?)")
        })
    }

    /// The rest of the current line (for comment lines), without the newline.
    pub fn rest_of_line(&mut self) -> &'a [u8] {
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                return &self.bytes[start..self.pos - 1];
            }
        }
        &self.bytes[start..]
    }

    /// Peek at the next non-whitespace byte.
    pub fn peek_nonspace(&mut self) -> Option<u8> {
        self.skip_whitespace();
        self.bytes.get(self.pos).copied()
    }

    pub fn usize(&mut self, what: &str, max: usize) -> Result<usize, ParseError> {
        let token = self.token(what)?;
        let value: usize = token.parse().map_err(|_| {
            ParseError::new(self.place(what), format!("'{token}' is not a whole number"))
        })?;
        if value > max {
            return Err(ParseError::new(
                self.place(what),
                format!("{value} is out of range (at most {max})"),
            ));
        }
        Ok(value)
    }

    pub fn i32(&mut self, what: &str) -> Result<i32, ParseError> {
        let token = self.token(what)?;
        token
            .parse()
            .map_err(|_| ParseError::new(self.place(what), format!("'{token}' is not an integer")))
    }

    /// A finite float.
    pub fn f32(&mut self, what: &str) -> Result<f32, ParseError> {
        let token = self.token(what)?;
        let value: f32 = token
            .parse()
            .map_err(|_| ParseError::new(self.place(what), format!("'{token}' is not a number")))?;
        if !value.is_finite() {
            return Err(ParseError::new(
                self.place(what),
                format!("'{token}' is not a finite number"),
            ));
        }
        Ok(value)
    }

    /// End the header: skip spaces, tabs and CR to the end of the line, then that one
    /// newline. Binary data starts right after. Returns the payload offset.
    pub fn end_of_header_line(&mut self) -> usize {
        while let Some(&b) = self.bytes.get(self.pos) {
            match b {
                b' ' | b'\t' | b'\r' => self.pos += 1,
                b'\n' => {
                    self.pos += 1;
                    self.line += 1;
                    break;
                }
                _ => break,
            }
        }
        self.pos
    }
}

/// Check that `bytes` from `offset` hold at least `needed` bytes.
pub fn require_payload(
    file_len: usize,
    offset: usize,
    needed: usize,
    what: &str,
) -> Result<(), ParseError> {
    let have = file_len.saturating_sub(offset);
    if have < needed {
        return Err(ParseError::new(
            "payload",
            format!(
                "{what} needs {needed} bytes but the file has {have} after its header \
                 (truncated file, or a header that overstates the size)"
            ),
        ));
    }
    Ok(())
}

/// `width × height × per_pixel`, refusing products that overflow.
pub fn checked_size(width: usize, height: usize, per_pixel: usize) -> Result<usize, ParseError> {
    width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(per_pixel))
        .ok_or_else(|| ParseError::new("header", format!("size {width}x{height} overflows")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_across_lines_and_trailing_spaces() {
        let mut r = HeaderReader::new(b"PTM_1.2\nA\n8 5 \n0.5 \n\x01\x02");
        assert_eq!(r.token("v").unwrap(), "PTM_1.2");
        assert_eq!(r.token("f").unwrap(), "A");
        assert_eq!(r.usize("w", 100).unwrap(), 8);
        assert_eq!(r.usize("h", 100).unwrap(), 5);
        assert_eq!(r.f32("s").unwrap(), 0.5);
        let off = r.end_of_header_line();
        assert_eq!(off, 20);
        assert_eq!(&b"PTM_1.2\nA\n8 5 \n0.5 \n\x01\x02"[off..], b"\x01\x02");
    }

    #[test]
    fn rejects_nan_and_garbage() {
        assert!(HeaderReader::new(b"NaN").f32("s").is_err());
        assert!(HeaderReader::new(b"inf").f32("s").is_err());
        assert!(HeaderReader::new(b"x1").usize("w", 10).is_err());
        assert!(HeaderReader::new(b"11").usize("w", 10).is_err());
        assert!(HeaderReader::new(b"").token("w").is_err());
        assert!(HeaderReader::new(&[b'a'; 100]).token("w").is_err());
    }
}
