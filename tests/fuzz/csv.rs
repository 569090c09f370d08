//! Target `csv`: trial-stream and query files through [`read_stream`] and
//! [`read_queries`], then learned the way `darling replay` learns them.
//!
//! `replay` promises to validate both files whole before learning, so a
//! file that reads must learn without a single error, leaving only sound
//! weights; a file that does not read gets an error naming it.

use darling_grasp::core::{Learner, LearnerParams};
use darling_grasp::io::{read_queries, read_stream};
use proptest::prelude::*;
use proptest::sample::select;

use crate::generators::{
    apply_byte_edits, apply_text_edits, byte_edits, hostile_f64, random_bytes, text_edits,
};
use crate::{check, check_reason, fuzz};

const CSV_DICTIONARY: &[&str] = &[
    ",", "\n", "\r\n", "\"", "\"\"", " ", "\t", "NaN", "nan", "inf", "-inf", "infinity", "1e200", "1e150",
    "-1e151", "1e-320", "0x10", "1_000", "+1", "-0", "0", "1", "2", "success", "a_x", "\u{feff}", "\u{0}",
    "#",
];

fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => hostile_f64().prop_map(|v| v.to_string()),
        1 => select(CSV_DICTIONARY).prop_map(str::to_owned),
    ]
}

/// A file with `k` attribute columns, plus `success` when `outcomes`, and rows.
fn file_text(k: usize, outcomes: bool) -> impl Strategy<Value = String> {
    let outcome = select(&["0", "1", "1", "0", "2", ""][..]);
    prop::collection::vec((prop::collection::vec(cell(), k), outcome), 0..24).prop_map(move |rows| {
        let mut header: Vec<String> = (0..k).map(|i| format!("a{i}")).collect();
        if outcomes {
            header.push("success".into());
        }
        let mut text = header.join(",") + "\n";
        for (mut cells, outcome) in rows {
            if outcomes {
                cells.push(outcome.to_owned());
            }
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        text
    })
}

fn bytes(k: usize, outcomes: bool) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        3 => file_text(k, outcomes).prop_map(String::into_bytes),
        4 => (file_text(k, outcomes), text_edits(CSV_DICTIONARY))
            .prop_map(|(t, e)| apply_text_edits(&t, &e).into_bytes()),
        1 => (file_text(k, outcomes), byte_edits()).prop_map(|(t, e)| apply_byte_edits(t.into_bytes(), &e)),
        1 => random_bytes(),
    ]
}

#[test]
fn csv() {
    let params = LearnerParams::default()
        .rebuild_every(7)
        .bin_size(2)
        .check()
        .expect("valid");
    let files = (1usize..4).prop_flat_map(|k| (bytes(k, true), bytes(k, false)));
    fuzz("csv", files, |(stream_bytes, query_bytes)| {
        let stream = match read_stream(&stream_bytes[..], "fuzz/S.csv") {
            Ok(s) => s,
            Err(e) => return check_reason(&e.to_string(), &["fuzz/S.csv"]),
        };
        let k = stream.attributes.len();
        check(k >= 1 && stream.locations.len() == k * stream.len(), || {
            "inconsistent stream".into()
        })?;
        let queries = match read_queries(&query_bytes[..], "fuzz/Q.csv", &stream.attributes) {
            Ok(q) => Some(q),
            Err(e) => {
                check_reason(&e.to_string(), &["fuzz/Q.csv"])?;
                None
            }
        };
        let mut learner = Learner::new(k, params.clone()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for i in 0..stream.len() {
            learner
                .observe_and_rebuild(stream.location(i), stream.successes[i])
                .map_err(|e| TestCaseError::fail(format!("row {i} was read but cannot be learned: {e}")))?;
        }
        let theta = params.theta();
        check(
            learner.exemplars().all(|e| e.weight >= theta && e.weight <= 1.0),
            || "a weight left [theta, 1]".into(),
        )?;
        if let Some(q) = queries {
            for i in 0..q.len() {
                learner.predict(q.point(i)).map_err(|e| {
                    TestCaseError::fail(format!("query {i} was read but cannot be answered: {e}"))
                })?;
            }
        }
        Ok(())
    });
}
