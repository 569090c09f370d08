//! Which query points a learner answers wrongly, and what its store holds
//! around them: trains a variant on a stream written by the drift-stream
//! benchmark up to observation N, then prints every wrong query with its
//! nearest stored exemplars.
//!
//! ```text
//! cargo bench --bench drift_streams -- --out DIR
//! cargo run --release --example wrong_queries -- DIR STREAM N [paper|improved]
//! ```
//!
//! `DIR/STREAM_stream.csv` holds `x0..,success,phase` rows and
//! `DIR/STREAM_queries.csv` holds `x0..,truth0,truth1` rows; the truth of the
//! phase of observation N is used.

use std::error::Error;

use darling_grasp::core::{Learner, LearnerParams, Variant};

/// Numeric rows of a CSV file with a header line.
fn rows(path: &str) -> Result<Vec<Vec<f64>>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let parse = |line: &str| line.split(',').map(str::parse).collect::<Result<Vec<f64>, _>>();
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(parse).collect::<Result<_, _>>()?;
    match rows.first().map(Vec::len) {
        Some(width) if width >= 3 && rows.iter().all(|r| r.len() == width) => Ok(rows),
        _ => Err(format!("{path}: expected rows of attributes and two more columns, all alike").into()),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, stream, n, rest @ ..] = args.as_slice() else {
        return Err("usage: wrong_queries DIR STREAM N [paper|improved]".into());
    };
    let variant = match rest.first().map(String::as_str) {
        None | Some("improved") => Variant::Improved,
        Some("paper") => Variant::Paper,
        Some(other) => return Err(format!("unknown variant {other:?}").into()),
    };
    let observations = rows(&format!("{dir}/{stream}_stream.csv"))?;
    let queries = rows(&format!("{dir}/{stream}_queries.csv"))?;
    let dims = observations[0].len() - 2;
    if queries[0].len() != dims + 2 {
        return Err(format!(
            "{stream}: the queries have {} columns, the stream {dims} attributes",
            queries[0].len()
        )
        .into());
    }
    let n: usize = n.parse::<usize>()?.clamp(1, observations.len());
    let mut learner = Learner::new(dims, LearnerParams::default().variant(variant).check()?)?;
    for row in &observations[..n] {
        learner.observe_and_rebuild(&row[..dims], row[dims] > 0.5)?;
    }
    let phase = match observations[n - 1][dims + 1] {
        0.0 => 0,
        1.0 => 1,
        other => return Err(format!("{stream}: phase {other} at observation {n}, expected 0 or 1").into()),
    };
    let mut store = learner.store().clone();
    let mut wrong = 0;
    for q in &queries {
        let truth = q[dims + phase] > 0.5;
        if learner.predict(&q[..dims])?.feasible == truth {
            continue;
        }
        wrong += 1;
        let nearest: Vec<String> = store
            .nearest(&q[..dims], 9)?
            .iter()
            .map(|e| format!("{}{:.5?}", if e.success { "S" } else { "F" }, e.location))
            .collect();
        println!(
            "query {:.5?} truth {truth}: nearest {}",
            &q[..dims],
            nearest.join(" ")
        );
    }
    println!(
        "{wrong} of {} queries wrong after {n} observations, {} stored",
        queries.len(),
        learner.len()
    );
    Ok(())
}
