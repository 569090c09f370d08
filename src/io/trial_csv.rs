//! CSV logs of trials and query points, validated into memory before any learning.
//!
//! A stream file has a header, numeric attribute columns, and a last column
//! `success` holding 0 or 1. A query file has a header with the same attribute
//! columns. Reading validates every row (count, finiteness, 0/1) and names
//! the file, line and column of the first problem, so a bad log is refused
//! whole instead of being half-learned.
//!
//! A file is read into memory whole. Plain numeric files (printable ASCII, no
//! quotes) are split by hand (module `plain`: the bulk of logs, at several
//! times the general reader's rate per row, docs/BENCHMARKS.md); anything
//! else, and every file with a problem, goes through the general CSV
//! reader, which gives the same values and names the problem.

use std::io::Read;

use thiserror::Error;

use crate::core::exemplar::MAX_ABS_ATTRIBUTE;

/// A problem in a CSV file, with its place.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CsvError {
    /// The file has no header line.
    #[error("{file}: empty file, expected a header line")]
    Empty {
        /// File name as given.
        file: String,
    },
    /// The header does not have the expected shape.
    #[error("{file}:1: {reason}")]
    Header {
        /// File name.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A row with the wrong number of columns.
    #[error("{file}:{line}: expected {expected} columns, got {got}")]
    ColumnCount {
        /// File name.
        file: String,
        /// 1-based line number.
        line: u64,
        /// Columns in the header.
        expected: usize,
        /// Columns in the row.
        got: usize,
    },
    /// A cell that is not what its column needs.
    #[error("{file}:{line}: column {column} ({name}): expected {expected}, got {value:?}")]
    Cell {
        /// File name.
        file: String,
        /// 1-based line number.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// Column name from the header.
        name: String,
        /// What the column needs.
        expected: &'static str,
        /// The cell as written (cut to 40 characters).
        value: String,
    },
    /// The CSV layer itself failed (I/O error, invalid UTF-8, broken quoting).
    #[error("{file}:{line}: {reason}")]
    Syntax {
        /// File name.
        file: String,
        /// 1-based line number (0 when unknown).
        line: u64,
        /// The reader's message.
        reason: String,
    },
}

/// A validated stream of trials.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialStream {
    /// Attribute column names.
    pub attributes: Vec<String>,
    /// Row-major attribute values, `attributes.len()` per trial.
    pub locations: Vec<f64>,
    /// Outcomes.
    pub successes: Vec<bool>,
}

impl TrialStream {
    /// Number of trials.
    pub fn len(&self) -> usize {
        self.successes.len()
    }
    /// Whether there are no trials.
    pub fn is_empty(&self) -> bool {
        self.successes.is_empty()
    }
    /// Attributes of trial `i`.
    pub fn location(&self, i: usize) -> &[f64] {
        let k = self.attributes.len();
        &self.locations[i * k..(i + 1) * k]
    }
}

/// A validated set of query points.
#[derive(Debug, Clone, PartialEq)]
pub struct Queries {
    /// Attribute column names.
    pub attributes: Vec<String>,
    /// Row-major values.
    pub points: Vec<f64>,
}

impl Queries {
    /// Number of queries.
    pub fn len(&self) -> usize {
        self.points.len() / self.attributes.len().max(1)
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
    /// Query `i`.
    pub fn point(&self, i: usize) -> &[f64] {
        let k = self.attributes.len();
        &self.points[i * k..(i + 1) * k]
    }
}

/// Reads a trial stream; `file` names it in errors.
pub fn read_stream(input: impl Read, file: &str) -> Result<TrialStream, CsvError> {
    let bytes = read_all(input, file)?;
    if let Some(plain) = super::plain::stream(&bytes) {
        return Ok(plain);
    }
    read_stream_csv(&bytes[..], file)
}

/// Reads query points whose columns must be exactly `attributes`.
pub fn read_queries(input: impl Read, file: &str, attributes: &[String]) -> Result<Queries, CsvError> {
    let bytes = read_all(input, file)?;
    if let Some(points) = super::plain::queries(&bytes, attributes) {
        return Ok(Queries {
            attributes: attributes.to_vec(),
            points,
        });
    }
    read_queries_csv(&bytes[..], file, attributes)
}

fn read_all(mut input: impl Read, file: &str) -> Result<Vec<u8>, CsvError> {
    let mut bytes = Vec::new();
    input.read_to_end(&mut bytes).map_err(|e| CsvError::Syntax {
        file: file.into(),
        line: 0,
        reason: format!("read error: {e}"),
    })?;
    Ok(bytes)
}

/// [`read_stream`] through the general CSV reader alone.
fn read_stream_csv(input: impl Read, file: &str) -> Result<TrialStream, CsvError> {
    let mut rows = Rows::new(input, file)?;
    let header = rows.header.clone();
    if !is_stream_header(&header) {
        return Err(CsvError::Header {
            file: file.into(),
            reason: format!("expected attribute columns then a last column `success`, got {header:?}"),
        });
    }
    let attributes = header[..header.len() - 1].to_vec();
    let k = attributes.len();
    let mut stream = TrialStream {
        attributes,
        locations: Vec::new(),
        successes: Vec::new(),
    };
    let mut record = csv::ByteRecord::new();
    while rows.next_record(&mut record)? {
        for c in 0..k {
            stream.locations.push(rows.number(&record, c)?);
        }
        stream.successes.push(rows.outcome(&record, k)?);
    }
    Ok(stream)
}

/// Attribute columns, then a last column `success`.
pub(super) fn is_stream_header(header: &[String]) -> bool {
    header.len() >= 2 && header.last().map(String::as_str) == Some("success")
}

/// An attribute value as the learner takes it: finite, at most
/// [`MAX_ABS_ATTRIBUTE`] in magnitude.
pub(super) fn attribute(cell: &[u8]) -> Option<f64> {
    std::str::from_utf8(cell).ok().and_then(attribute_of)
}

/// [`attribute`] of a cell already known to be text.
pub(super) fn attribute_of(cell: &str) -> Option<f64> {
    cell.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && v.abs() <= MAX_ABS_ATTRIBUTE)
}

/// [`read_queries`] through the general CSV reader alone.
fn read_queries_csv(input: impl Read, file: &str, attributes: &[String]) -> Result<Queries, CsvError> {
    let mut rows = Rows::new(input, file)?;
    if rows.header != attributes {
        return Err(CsvError::Header {
            file: file.into(),
            reason: format!(
                "expected the stream's attribute columns {attributes:?}, got {:?}",
                rows.header
            ),
        });
    }
    let mut queries = Queries {
        attributes: attributes.to_vec(),
        points: Vec::new(),
    };
    let mut record = csv::ByteRecord::new();
    while rows.next_record(&mut record)? {
        for c in 0..attributes.len() {
            queries.points.push(rows.number(&record, c)?);
        }
    }
    Ok(queries)
}

struct Rows<R: Read> {
    reader: csv::Reader<R>,
    file: String,
    header: Vec<String>,
}

impl<R: Read> Rows<R> {
    fn new(input: R, file: &str) -> Result<Self, CsvError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(input);
        let mut first = csv::StringRecord::new();
        let got = reader.read_record(&mut first).map_err(|e| syntax(file, &e))?;
        if !got {
            return Err(CsvError::Empty { file: file.into() });
        }
        let header = first.iter().map(str::to_string).collect();
        Ok(Self {
            reader,
            file: file.into(),
            header,
        })
    }

    /// Reads the next row into `record` (reused, so rows cost no allocation);
    /// `false` at the end of the file.
    fn next_record(&mut self, record: &mut csv::ByteRecord) -> Result<bool, CsvError> {
        if !self
            .reader
            .read_byte_record(record)
            .map_err(|e| syntax(&self.file, &e))?
        {
            return Ok(false);
        }
        if record.len() != self.header.len() {
            return Err(CsvError::ColumnCount {
                file: self.file.clone(),
                line: line_of(record),
                expected: self.header.len(),
                got: record.len(),
            });
        }
        Ok(true)
    }

    fn number(&self, record: &csv::ByteRecord, c: usize) -> Result<f64, CsvError> {
        attribute(&record[c])
            .ok_or_else(|| self.cell(record, c, "a finite number of magnitude at most 1e150"))
    }

    fn outcome(&self, record: &csv::ByteRecord, c: usize) -> Result<bool, CsvError> {
        match &record[c] {
            b"1" => Ok(true),
            b"0" => Ok(false),
            _ => Err(self.cell(record, c, "0 or 1")),
        }
    }

    fn cell(&self, record: &csv::ByteRecord, c: usize, expected: &'static str) -> CsvError {
        let value: String = String::from_utf8_lossy(&record[c]).chars().take(40).collect();
        CsvError::Cell {
            file: self.file.clone(),
            line: line_of(record),
            column: c + 1,
            name: self.header[c].clone(),
            expected,
            value,
        }
    }
}

fn line_of(record: &csv::ByteRecord) -> u64 {
    record.position().map_or(0, |p| p.line())
}

fn syntax(file: &str, e: &csv::Error) -> CsvError {
    let line = e.position().map_or(0, |p| p.line());
    let reason = match e.kind() {
        csv::ErrorKind::Utf8 { .. } => "invalid UTF-8".to_string(),
        csv::ErrorKind::Io(io) => format!("read error: {io}"),
        _ => e.to_string(),
    };
    CsvError::Syntax {
        file: file.into(),
        line,
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(text: &str) -> Result<TrialStream, CsvError> {
        read_stream(text.as_bytes(), "S.csv")
    }

    #[test]
    fn reads_a_valid_stream() {
        let s = stream("a_x,a_y,success\n0.01,0.02,1\n 0.03 , 0.04 ,0\n").unwrap();
        assert_eq!(s.attributes, vec!["a_x", "a_y"]);
        assert_eq!(s.location(1), &[0.03, 0.04]);
        assert_eq!(s.successes, vec![true, false]);
    }

    #[test]
    fn names_file_line_and_column() {
        let cases = [
            ("", "S.csv: empty file, expected a header line"),
            (
                "a,b\n1,1\n",
                "S.csv:1: expected attribute columns then a last column `success`, got [\"a\", \"b\"]",
            ),
            ("a,success\n1,1\n2\n", "S.csv:3: expected 2 columns, got 1"),
            (
                "a,success\n1,1\nNaN,0\n",
                "S.csv:3: column 1 (a): expected a finite number of magnitude at most 1e150, got \"NaN\"",
            ),
            (
                "a,success\ninf,0\n",
                "S.csv:2: column 1 (a): expected a finite number of magnitude at most 1e150, got \"inf\"",
            ),
            (
                "a,success\n1,2\n",
                "S.csv:2: column 2 (success): expected 0 or 1, got \"2\"",
            ),
            (
                "a,success\nx,1\n",
                "S.csv:2: column 1 (a): expected a finite number of magnitude at most 1e150, got \"x\"",
            ),
            (
                // Regression: finite but so large that forgetting's squared
                // distances overflowed and the replay learned NaN weights.
                "a,success\n1e200,1\n",
                "S.csv:2: column 1 (a): expected a finite number of magnitude at most 1e150, got \"1e200\"",
            ),
        ];
        for (text, message) in cases {
            assert_eq!(stream(text).unwrap_err().to_string(), message, "{text:?}");
        }
    }

    #[test]
    fn rejects_invalid_utf8_without_panicking() {
        let err = read_stream(&b"a,success\n\xff\xfe,1\n"[..], "S.csv").unwrap_err();
        assert!(err.to_string().starts_with("S.csv:2: column 1 (a)"), "{err}");
    }

    /// Text mostly like a numeric log, with the bytes where the fast path
    /// and the general reader could part: quotes, spaces, tabs, line ends,
    /// empty lines, form feeds, a byte-order mark, invalid UTF-8.
    fn loglike() -> impl proptest::strategy::Strategy<Value = Vec<u8>> {
        use proptest::prelude::*;
        let cell = prop_oneof![
            8 => "-?[0-9]{1,3}(\\.[0-9]{0,4})?(e-?[0-9])?",
            4 => "[01]",
            1 => "[ \t]{0,2}[0-9][ \t]{0,2}",
            1 => "(nan|inf|1e200|x|\"1\"|\"a,b\")",
            1 => Just(String::new()),
        ];
        let sep = prop_oneof![8 => Just(","), 3 => Just("\n"), 1 => Just("\r\n"), 1 => Just("\r"), 1 => Just("\n\n"), 1 => Just("\x0c")];
        let body = proptest::collection::vec((cell, sep), 0..40).prop_map(|parts| {
            parts
                .into_iter()
                .flat_map(|(c, s)| [c, s.to_string()])
                .collect::<String>()
        });
        let header = prop_oneof![
            Just("a,b,success\n"),
            Just("a, success \r\n"),
            Just("\n a,b\n"),
            Just("\u{feff}a,success\n"),
            Just("")
        ];
        (header, body, any::<bool>()).prop_map(|(h, b, bad_utf8)| {
            let mut bytes = format!("{h}{b}").into_bytes();
            if bad_utf8 {
                bytes.push(0xff);
            }
            bytes
        })
    }

    proptest::proptest! {
        /// The fast path reads what the general reader reads, and leaves
        /// every error to it.
        #[test]
        fn the_fast_path_agrees_with_the_csv_reader(bytes in loglike()) {
            let both = (read_stream(&bytes[..], "S.csv"), read_stream_csv(&bytes[..], "S.csv"));
            match both {
                (Ok(fast), Ok(general)) => proptest::prop_assert_eq!(fast, general),
                (Err(fast), Err(general)) => proptest::prop_assert_eq!(fast.to_string(), general.to_string()),
                (fast, general) => proptest::prop_assert!(false, "{fast:?} against {general:?}"),
            }
            let attrs = vec!["a".to_string(), "b".to_string()];
            let both = (read_queries(&bytes[..], "Q.csv", &attrs), read_queries_csv(&bytes[..], "Q.csv", &attrs));
            match both {
                (Ok(fast), Ok(general)) => proptest::prop_assert_eq!(fast, general),
                (Err(fast), Err(general)) => proptest::prop_assert_eq!(fast.to_string(), general.to_string()),
                (fast, general) => proptest::prop_assert!(false, "{fast:?} against {general:?}"),
            }
        }
    }

    #[test]
    fn plain_logs_take_the_fast_path() {
        let text = "a_x, a_y ,success\r\n0.01,2e-3,1\n\n -0.5\t,7,0\n";
        let fast = super::super::plain::stream(text.as_bytes()).expect("plain");
        assert_eq!(fast, read_stream_csv(text.as_bytes(), "S.csv").unwrap());
        assert_eq!(fast.locations, vec![0.01, 2e-3, -0.5, 7.0]);
        assert!(super::super::plain::stream(b"a,success\n\"1\",1\n").is_none());
    }

    #[test]
    fn queries_must_match_stream_columns() {
        let attrs = vec!["a_x".to_string(), "a_y".to_string()];
        let q = read_queries("a_x,a_y\n1,2\n".as_bytes(), "Q.csv", &attrs).unwrap();
        assert_eq!(q.len(), 1);
        let err = read_queries("a_y,a_x\n1,2\n".as_bytes(), "Q.csv", &attrs).unwrap_err();
        assert!(
            err.to_string()
                .contains("expected the stream's attribute columns"),
            "{err}"
        );
    }
}
