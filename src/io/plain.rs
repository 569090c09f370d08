//! The fast path of [`super::trial_csv`]: plain numeric CSV split by hand.
//!
//! "Plain" is printable ASCII, tabs and line ends, without a quote. There a
//! record is a line and a field what lies between commas, so splitting on
//! `\n`, `\r` and `,` and trimming spaces and tabs gives exactly the fields
//! the general reader gives (it also takes `\r`, `\n` and `\r\n` as line
//! ends, skips empty lines and trims ASCII whitespace). Anything this path
//! does not accept as valid — any other byte, a wrong column count, a bad
//! cell, a bad header — returns `None`, and the caller reads the file again
//! through the general reader, which names the problem.

use super::trial_csv::{TrialStream, attribute_of, is_stream_header};

/// The trials of a plain, valid stream file, or `None`.
pub(super) fn stream(bytes: &[u8]) -> Option<TrialStream> {
    let mut lines = lines(bytes)?;
    let header = header(lines.next()?);
    if !is_stream_header(&header) {
        return None;
    }
    let k = header.len() - 1;
    let mut locations = Vec::new();
    let mut successes = Vec::new();
    for line in lines {
        let mut cells = cells(line);
        for _ in 0..k {
            locations.push(attribute_of(trim(cells.next()?))?);
        }
        successes.push(match trim(cells.next()?) {
            "1" => true,
            "0" => false,
            _ => return None,
        });
        if cells.next().is_some() {
            return None;
        }
    }
    let attributes = header[..k].to_vec();
    Some(TrialStream {
        attributes,
        locations,
        successes,
    })
}

/// The row-major points of a plain, valid query file with exactly
/// `attributes` as its columns, or `None`.
pub(super) fn queries(bytes: &[u8], attributes: &[String]) -> Option<Vec<f64>> {
    let mut lines = lines(bytes)?;
    if header(lines.next()?) != attributes {
        return None;
    }
    let mut points = Vec::new();
    for line in lines {
        let mut cells = cells(line);
        for _ in 0..attributes.len() {
            points.push(attribute_of(trim(cells.next()?))?);
        }
        if cells.next().is_some() {
            return None;
        }
    }
    Some(points)
}

/// The non-empty lines of a plain file, or `None` if it is not plain.
///
/// The file is checked once, a block at a time without an early exit (so
/// the check is vectorised), and then read as text: its cells need no UTF-8
/// check of their own, and line ends are found by `memchr`.
fn lines(bytes: &[u8]) -> Option<Lines<'_>> {
    let plain = bytes
        .chunks(64)
        .all(|block| block.iter().fold(true, |ok, &b| ok & is_plain(b)));
    if !plain {
        return None;
    }
    let text = std::str::from_utf8(bytes).ok()?;
    Some(Lines { rest: text })
}

/// Printable ASCII but a quote, a tab, or a line end.
fn is_plain(b: u8) -> bool {
    (matches!(b, b' '..=b'~') && b != b'"') | (b == b'\t') | (b == b'\n') | (b == b'\r')
}

/// The non-empty lines of a plain text, split at `\n` and `\r`.
struct Lines<'a> {
    rest: &'a str,
}

impl<'a> Iterator for Lines<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        while !self.rest.is_empty() {
            let end = memchr::memchr2(b'\n', b'\r', self.rest.as_bytes()).unwrap_or(self.rest.len());
            // Line ends are ASCII, so both sides are on character boundaries.
            let (line, rest) = self.rest.split_at(end);
            self.rest = rest.get(1..).unwrap_or("");
            if !line.is_empty() {
                return Some(line);
            }
        }
        None
    }
}

fn header(line: &str) -> Vec<String> {
    cells(line).map(|cell| trim(cell).to_string()).collect()
}

/// The cells of a line, split at commas. A byte scan: cells are a few
/// bytes long, too short for `str::split`'s `memchr` calls to pay.
fn cells(line: &str) -> Cells<'_> {
    Cells { rest: Some(line) }
}

struct Cells<'a> {
    rest: Option<&'a str>,
}

impl<'a> Iterator for Cells<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        let rest = self.rest?;
        match rest.bytes().position(|b| b == b',') {
            Some(comma) => {
                // A comma is ASCII: both sides are on character boundaries.
                self.rest = Some(&rest[comma + 1..]);
                Some(&rest[..comma])
            }
            None => self.rest.take(),
        }
    }
}

/// Without leading and trailing spaces and tabs (the only whitespace a
/// plain line holds).
fn trim(cell: &str) -> &str {
    cell.trim_ascii()
}
