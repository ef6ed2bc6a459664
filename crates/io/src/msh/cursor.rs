//! A cursor over the bytes of an MSH file: whitespace-separated ASCII tokens and fixed-size
//! binary values, with positions for error messages. No allocation per token, no panics.

use super::error::{Location, MshError, Problem};

/// Longest excerpt of offending text quoted in a message.
const EXCERPT: usize = 40;

/// Reading position in a mesh file plus how its binary data is encoded.
pub(crate) struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    source: &'a str,
    /// True for binary files (`file-type` 1): errors then give byte offsets.
    pub binary: bool,
    big_endian: bool,
    /// Bytes of a binary `size_t` (MSH 4.1 `data-size`), 4 or 8.
    size_t: usize,
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | b'\x0b' | b'\x0c')
}

/// Printable excerpt of raw bytes for messages.
pub(crate) fn excerpt(bytes: &[u8]) -> String {
    let cut = bytes.get(..EXCERPT).unwrap_or(bytes);
    let mut s = String::from_utf8_lossy(cut).into_owned();
    if bytes.len() > EXCERPT {
        s.push('…');
    }
    s
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `bytes`, which came from `source` (a path, for messages).
    pub fn new(bytes: &'a [u8], source: &'a str) -> Self {
        Cursor {
            bytes,
            pos: 0,
            source,
            binary: false,
            big_endian: false,
            size_t: 8,
        }
    }

    /// Total length of the file in bytes.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// Switch to binary mode with the given endianness and `size_t` width.
    pub fn set_binary(&mut self, big_endian: bool, size_t: usize) {
        self.binary = true;
        self.big_endian = big_endian;
        self.size_t = size_t;
    }

    /// Location of byte offset `pos` as reported in messages.
    pub fn location(&self, pos: usize) -> Location {
        if self.binary {
            Location::Offset(pos)
        } else {
            let upto = self.bytes.get(..pos).unwrap_or(self.bytes);
            Location::Line(1 + upto.iter().filter(|&&b| b == b'\n').count())
        }
    }

    /// An error at byte offset `pos`.
    pub fn error_at(&self, pos: usize, problem: Problem) -> MshError {
        MshError::Format {
            file: self.source.to_string(),
            at: self.location(pos),
            problem,
        }
    }

    fn truncated(&self, expected: &str) -> MshError {
        self.error_at(
            self.bytes.len(),
            Problem::Truncated {
                expected: expected.to_string(),
            },
        )
    }

    /// Offset where the next item starts: in ASCII files past the whitespace, so that a
    /// message gives the item's own line; in binary files the current offset.
    pub fn mark(&mut self) -> usize {
        if !self.binary {
            self.skip_ws();
        }
        self.pos
    }

    /// Skip whitespace (ASCII parts only).
    pub fn skip_ws(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !is_space(b) {
                break;
            }
            self.pos += 1;
        }
    }

    /// True if only whitespace remains.
    pub fn at_end(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.bytes.len()
    }

    /// Skip the rest of the current line including its `\n` (before binary data, which may
    /// begin with bytes that look like whitespace).
    pub fn skip_line(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                break;
            }
        }
    }

    /// Next whitespace-separated token and its start offset; `expected` names it in errors.
    pub fn token(&mut self, expected: &str) -> Result<(usize, &'a [u8]), MshError> {
        self.skip_ws();
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if is_space(b) {
                break;
            }
            self.pos += 1;
        }
        match self.bytes.get(start..self.pos) {
            Some(t) if !t.is_empty() => Ok((start, t)),
            _ => Err(self.truncated(expected)),
        }
    }

    /// Read the token `marker` (e.g. `$EndNodes`) or fail naming what was found.
    pub fn expect(&mut self, marker: &str) -> Result<(), MshError> {
        let (at, t) = self.token(marker)?;
        if t == marker.as_bytes() {
            Ok(())
        } else if self.pos >= self.bytes.len() && marker.as_bytes().starts_with(t) {
            Err(self.truncated(marker))
        } else {
            Err(self.error_at(
                at,
                Problem::Unexpected {
                    expected: marker.to_string(),
                    found: excerpt(t),
                },
            ))
        }
    }

    fn malformed(&self, at: usize, expected: &str, t: &[u8]) -> MshError {
        self.error_at(
            at,
            Problem::MalformedNumber {
                expected: expected.to_string(),
                found: excerpt(t),
            },
        )
    }

    /// An ASCII integer.
    pub fn ascii_i64(&mut self, expected: &str) -> Result<i64, MshError> {
        let (at, t) = self.token(expected)?;
        parse_i64(t).ok_or_else(|| self.malformed(at, expected, t))
    }

    /// An ASCII non-negative integer (a count or a tag).
    pub fn ascii_u64(&mut self, expected: &str) -> Result<u64, MshError> {
        let (at, t) = self.token(expected)?;
        parse_i64(t)
            .and_then(|v| u64::try_from(v).ok())
            .ok_or_else(|| self.malformed(at, expected, t))
    }

    /// An ASCII finite floating-point number.
    pub fn ascii_f64(&mut self, expected: &str) -> Result<f64, MshError> {
        let (at, t) = self.token(expected)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.malformed(at, expected, t))
    }

    /// `n` raw bytes.
    pub fn take(&mut self, n: usize, expected: &str) -> Result<&'a [u8], MshError> {
        let end = self
            .pos
            .checked_add(n)
            .ok_or_else(|| self.truncated(expected))?;
        let s = self
            .bytes
            .get(self.pos..end)
            .ok_or_else(|| self.truncated(expected))?;
        self.pos = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, expected: &str) -> Result<[u8; N], MshError> {
        let s = self.take(N, expected)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if self.big_endian {
            a.reverse();
        }
        Ok(a)
    }

    /// A binary 4-byte signed integer.
    pub fn bin_i32(&mut self, expected: &str) -> Result<i32, MshError> {
        Ok(i32::from_le_bytes(self.array::<4>(expected)?))
    }

    /// A binary finite 8-byte float.
    pub fn bin_f64(&mut self, expected: &str) -> Result<f64, MshError> {
        let at = self.pos;
        let a = self.array::<8>(expected)?;
        let v = f64::from_le_bytes(a);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.malformed(at, expected, v.to_string().as_bytes()))
        }
    }

    /// A binary `size_t` (4 or 8 bytes, per `data-size`).
    pub fn bin_size(&mut self, expected: &str) -> Result<u64, MshError> {
        if self.size_t == 4 {
            Ok(u64::from(u32::from_le_bytes(self.array::<4>(expected)?)))
        } else {
            Ok(u64::from_le_bytes(self.array::<8>(expected)?))
        }
    }

    /// An `int` of MSH 4.1: ASCII or 4-byte binary, per the file type.
    pub fn int(&mut self, expected: &str) -> Result<i64, MshError> {
        if self.binary {
            self.bin_i32(expected).map(i64::from)
        } else {
            self.ascii_i64(expected)
        }
    }

    /// A `size_t` of MSH 4.1: ASCII or binary, per the file type.
    pub fn size(&mut self, expected: &str) -> Result<u64, MshError> {
        if self.binary {
            self.bin_size(expected)
        } else {
            self.ascii_u64(expected)
        }
    }

    /// A `double`: ASCII or binary, per the file type.
    pub fn real(&mut self, expected: &str) -> Result<f64, MshError> {
        if self.binary {
            self.bin_f64(expected)
        } else {
            self.ascii_f64(expected)
        }
    }

    /// A double-quoted string on the current line (physical names), without the quotes; a bare
    /// token if there is no opening quote.
    pub fn quoted(&mut self, expected: &str) -> Result<&'a [u8], MshError> {
        self.skip_ws();
        if self.bytes.get(self.pos) != Some(&b'"') {
            return self.token(expected).map(|(_, t)| t);
        }
        let start = self.pos + 1;
        let mut end = start;
        loop {
            match self.bytes.get(end) {
                Some(b'"') => break,
                Some(b'\n') | None => {
                    return Err(self.error_at(
                        self.pos,
                        Problem::Unexpected {
                            expected: format!("closing quote of {expected}"),
                            found: excerpt(self.bytes.get(start..end).unwrap_or_default()),
                        },
                    ))
                }
                Some(_) => end += 1,
            }
        }
        let s = self.bytes.get(start..end).unwrap_or_default();
        self.pos = end + 1;
        Ok(s)
    }

    /// Move past the line `$End<section>` of an unknown section, searching for it.
    pub fn skip_section(&mut self, section: &str, header_at: usize) -> Result<(), MshError> {
        let marker = format!("$End{section}");
        let needle = marker.as_bytes();
        let rest = self.bytes.get(self.pos..).unwrap_or_default();
        match rest.windows(needle.len()).position(|w| w == needle) {
            Some(i) => {
                self.pos += i + needle.len();
                Ok(())
            }
            None => Err(self.error_at(
                header_at,
                Problem::MissingEnd {
                    section: section.to_string(),
                },
            )),
        }
    }

    /// Upper bound on how many items of at least `min_bytes` each the rest of the file can
    /// hold: caps pre-allocation driven by counts read from the (untrusted) file.
    pub fn capacity_for(&self, declared: u64, min_bytes: usize) -> usize {
        let most = self.remaining() / min_bytes.max(1) + 1;
        usize::try_from(declared).map_or(most, |d| d.min(most))
    }
}

/// Parse an ASCII integer with optional sign, checking overflow.
fn parse_i64(t: &[u8]) -> Option<i64> {
    let (neg, digits) = match t.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, t),
    };
    if digits.is_empty() {
        return None;
    }
    let mut v: i64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        let digit = i64::from(d - b'0');
        v = v.checked_mul(10)?;
        v = if neg {
            v.checked_sub(digit)?
        } else {
            v.checked_add(digit)?
        };
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_parse_with_sign_and_overflow_check() {
        assert_eq!(parse_i64(b"42"), Some(42));
        assert_eq!(parse_i64(b"-7"), Some(-7));
        assert_eq!(parse_i64(b"+3"), Some(3));
        assert_eq!(parse_i64(b"-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_i64(b"9223372036854775808"), None);
        assert_eq!(parse_i64(b"1.0"), None);
        assert_eq!(parse_i64(b"-"), None);
    }

    #[test]
    fn tokens_and_lines() {
        let mut c = Cursor::new(b"a 12\n  3.5e0 \"x y\"\n", "t");
        assert_eq!(c.token("a").unwrap().1, b"a");
        assert_eq!(c.ascii_i64("n").unwrap(), 12);
        assert_eq!(c.ascii_f64("x").unwrap(), 3.5);
        assert_eq!(c.quoted("name").unwrap(), b"x y");
        assert!(c.at_end());
        let e = c.ascii_i64("count").unwrap_err();
        assert_eq!(e.location(), Some(Location::Line(3)));
    }
}
