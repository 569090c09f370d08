//! Hostile values shared by the targets: special floats, absurd sizes,
//! unicode and huge strings, random bytes, and mutations of valid inputs
//! (so that a case gets past the first check and reaches the deeper ones).

use proptest::prelude::*;
use proptest::sample::{Index, select};

/// Floats that break naive checks, mixed with plausible object extents.
pub fn hostile_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.005f64..0.08,
        2 => select(vec![
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::EPSILON,
            1e150,
            1e151,
            1e200,
            1e300,
            100.0,
            100.000_000_000_001,
            -1.0,
            1.0,
            1e-300,
        ]),
        1 => any::<f64>(),
        1 => -1e6f64..1e6,
    ]
}

/// A string of one character repeated 1 K to 256 K times.
pub fn huge_string() -> impl Strategy<Value = String> {
    (1usize << 10..1 << 18, any::<char>()).prop_map(|(n, c)| std::iter::repeat_n(c, n).collect())
}

/// Rarely (1 in `one_in`) a huge string, else empty: huge inputs are slow
/// to build, and a few thousand of them per 100,000 cases are enough.
pub fn rarely_huge(one_in: u32) -> impl Strategy<Value = String> {
    prop_oneof![one_in - 1 => Just(String::new()), 1 => huge_string()]
}

/// Names: mostly `known` ones, else near misses, empty, unicode, huge.
pub fn hostile_name(known: &'static [&'static str]) -> impl Strategy<Value = String> {
    let known_s = select(known).prop_map(str::to_owned);
    let near = (select(known), 0usize..8, any::<char>()).prop_map(|(k, how, c)| match how {
        0 => k.to_uppercase(),
        1 => format!("{k} "),
        2 => format!(" {k}"),
        3 => format!("{k}\0"),
        4 => format!("{k}{c}"),
        5 => {
            let mut s = k.to_owned();
            s.pop();
            s
        }
        6 => format!("{c}{k}"),
        _ => k.replace('_', "-"),
    });
    prop_oneof![
        6 => known_s,
        2 => near,
        1 => Just(String::new()),
        2 => any::<String>(),
        1 => "[a-z_/~*.]{0,12}",
        1 => "\\PC{0,40}",
        1 => rarely_huge(100),
    ]
}

/// Random bytes, short or long.
pub fn random_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        4 => prop::collection::vec(any::<u8>(), 0..64),
        1 => prop::collection::vec(any::<u8>(), 0..4096),
    ]
}

/// One edit of a byte buffer.
#[derive(Debug, Clone)]
pub enum ByteEdit {
    /// Overwrite one byte.
    Set(Index, u8),
    /// Overwrite 4 bytes with a (little-endian) u32, e.g. a huge length.
    SetU32(Index, u32),
    /// Cut the buffer here.
    Truncate(Index),
    /// Insert bytes here.
    Insert(Index, Vec<u8>),
    /// Remove a span.
    Remove(Index, usize),
}

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        4 => (any::<Index>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Set(i, b)),
        2 => (
            any::<Index>(),
            prop_oneof![Just(u32::MAX), Just(0x8000_0000), Just(0x0100_0000), Just(0), any::<u32>()]
        )
            .prop_map(|(i, v)| ByteEdit::SetU32(i, v)),
        1 => any::<Index>().prop_map(ByteEdit::Truncate),
        1 => (any::<Index>(), prop::collection::vec(any::<u8>(), 1..16)).prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        1 => (any::<Index>(), 1usize..16).prop_map(|(i, n)| ByteEdit::Remove(i, n)),
    ]
}

/// Applies `edits` to `bytes`.
pub fn apply_byte_edits(mut bytes: Vec<u8>, edits: &[ByteEdit]) -> Vec<u8> {
    for e in edits {
        let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
        match e {
            ByteEdit::Set(i, b) => {
                if !bytes.is_empty() {
                    let k = at(i, bytes.len());
                    bytes[k] = *b;
                }
            }
            ByteEdit::SetU32(i, v) => {
                if bytes.len() >= 4 {
                    let k = at(i, bytes.len() - 3);
                    bytes[k..k + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
            ByteEdit::Truncate(i) => {
                let k = at(i, bytes.len() + 1);
                bytes.truncate(k);
            }
            ByteEdit::Insert(i, b) => {
                let k = at(i, bytes.len() + 1);
                bytes.splice(k..k, b.iter().copied());
            }
            ByteEdit::Remove(i, n) => {
                let k = at(i, bytes.len() + 1);
                let end = (k + n).min(bytes.len());
                bytes.drain(k..end);
            }
        }
    }
    bytes
}

/// Up to 6 byte edits.
pub fn byte_edits() -> impl Strategy<Value = Vec<ByteEdit>> {
    prop::collection::vec(byte_edit(), 1..6)
}

/// One edit of a text, at a character position.
#[derive(Debug, Clone)]
pub enum TextEdit {
    /// Insert a snippet (from the target's dictionary or random).
    Insert(Index, String),
    /// Delete a span of characters.
    Delete(Index, usize),
    /// Duplicate a span of characters in place.
    Duplicate(Index, usize),
    /// Replace one character.
    Replace(Index, char),
}

/// Up to 6 text edits whose inserted snippets come mostly from `dictionary`.
pub fn text_edits(dictionary: &'static [&'static str]) -> impl Strategy<Value = Vec<TextEdit>> {
    let snippet = prop_oneof![
        6 => select(dictionary).prop_map(str::to_owned),
        1 => any::<String>(),
        1 => rarely_huge(50),
    ];
    let edit = prop_oneof![
        4 => (any::<Index>(), snippet).prop_map(|(i, s)| TextEdit::Insert(i, s)),
        2 => (any::<Index>(), 1usize..24).prop_map(|(i, n)| TextEdit::Delete(i, n)),
        1 => (any::<Index>(), 1usize..64).prop_map(|(i, n)| TextEdit::Duplicate(i, n)),
        2 => (any::<Index>(), any::<char>()).prop_map(|(i, c)| TextEdit::Replace(i, c)),
    ];
    prop::collection::vec(edit, 1..6)
}

/// Applies `edits` to `text`.
pub fn apply_text_edits(text: &str, edits: &[TextEdit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for e in edits {
        let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
        match e {
            TextEdit::Insert(i, s) => {
                let k = at(i, chars.len() + 1);
                chars.splice(k..k, s.chars());
            }
            TextEdit::Delete(i, n) => {
                let k = at(i, chars.len() + 1);
                let end = (k + n).min(chars.len());
                chars.drain(k..end);
            }
            TextEdit::Duplicate(i, n) => {
                let k = at(i, chars.len() + 1);
                let end = (k + n).min(chars.len());
                let span: Vec<char> = chars[k..end].to_vec();
                chars.splice(k..k, span);
            }
            TextEdit::Replace(i, c) => {
                if !chars.is_empty() {
                    let k = at(i, chars.len());
                    chars[k] = *c;
                }
            }
        }
    }
    chars.into_iter().collect()
}
