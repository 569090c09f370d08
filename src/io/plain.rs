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

use super::trial_csv::{TrialStream, attribute, is_stream_header};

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
        let mut cells = line.split(|&b| b == b',');
        for _ in 0..k {
            locations.push(attribute(trim(cells.next()?))?);
        }
        successes.push(match trim(cells.next()?) {
            b"1" => true,
            b"0" => false,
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
        let mut cells = line.split(|&b| b == b',');
        for _ in 0..attributes.len() {
            points.push(attribute(trim(cells.next()?))?);
        }
        if cells.next().is_some() {
            return None;
        }
    }
    Some(points)
}

/// The non-empty lines of a plain file, or `None` if it is not plain.
fn lines(bytes: &[u8]) -> Option<impl Iterator<Item = &[u8]>> {
    let plain = bytes
        .iter()
        .all(|&b| matches!(b, b' '..=b'~' | b'\t' | b'\n' | b'\r') && b != b'"');
    plain.then(|| {
        bytes
            .split(|&b| b == b'\n' || b == b'\r')
            .filter(|line| !line.is_empty())
    })
}

fn header(line: &[u8]) -> Vec<String> {
    line.split(|&b| b == b',')
        .map(|cell| String::from_utf8_lossy(trim(cell)).into_owned())
        .collect()
}

/// Without leading and trailing spaces and tabs (the only whitespace a
/// plain line holds).
fn trim(cell: &[u8]) -> &[u8] {
    cell.trim_ascii()
}
