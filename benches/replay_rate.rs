//! End-to-end rate of `darling replay` on the paper's gripper stream, with
//! the naive store and tree as a baseline measured in the same run.
//!
//! Writes 2,000,000 trials (z-up / z-approach, attributes a_x, a_y, the
//! finger jammed halfway, as in §3.1 but a thousand times longer) and 1000
//! query objects as S.csv and Q.csv in a temporary directory, then:
//!
//! 1. runs the `darling` binary itself, `darling replay --every 100000`
//!    (20 rounds of 1000 predictions), output to a file; the wall time of the
//!    whole process — CSV parsing and validation, learning, printing — is the
//!    end-to-end rate. The binary is the one Cargo builds for this bench
//!    with the same profile (`CARGO_BIN_EXE_darling`, set for benches as for
//!    integration tests), so the rate never comes from a stale or debug
//!    build;
//! 2. splits that time in-process along the path the command takes:
//!    `read_stream` (parse and validate), then `Learner::observe_and_rebuild`
//!    for every trial;
//! 3. runs the baseline — [`NaiveStore`] forgetting plus a [`NaiveTree`]
//!    rebuilt every 100 observations — and the optimised learner on the same
//!    first 200,000 trials (the naive store sorts every distance on every
//!    observation; the whole stream would take minutes).
//!
//! `DARLING_REPLAY_TRIALS` overrides the stream length. Run with
//! `cargo bench --features test-utils --bench replay_rate`.

use std::error::Error;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use darling_grasp::core::{Learner, LearnerValidParams};
use darling_grasp::io::read_stream;
use darling_grasp::test_utils::{
    GRIPPER_ATTRIBUTES, NaiveStore, NaiveTree, Sample, gripper_queries, gripper_stream,
};

const TRIALS: usize = 2_000_000;
const QUERIES: usize = 1000;
const ROUNDS: usize = 20;
const BASELINE_TRIALS: usize = 200_000;
const RUNS: usize = 3;

fn main() -> Result<(), Box<dyn Error>> {
    let trials = match std::env::var("DARLING_REPLAY_TRIALS") {
        Ok(v) => v.parse()?,
        Err(_) => TRIALS,
    };
    let stream = gripper_stream(trials, Some(trials / 2), 1);
    let queries = gripper_queries(QUERIES, 1);
    let dir = tempfile::tempdir()?;
    let s_csv = dir.path().join("S.csv");
    let q_csv = dir.path().join("Q.csv");
    write_csv(&s_csv, |w| stream.write_stream_csv(w, &GRIPPER_ATTRIBUTES))?;
    write_csv(&q_csv, |w| queries.write_queries_csv(w, &GRIPPER_ATTRIBUTES))?;
    let every = (trials / ROUNDS).max(1);

    let exe = Path::new(env!("CARGO_BIN_EXE_darling"));
    println!(
        "replay_rate: {trials} trials, {QUERIES} queries, --every {every}; binary {}",
        exe.display()
    );
    let mut times = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        times.push(run_replay(
            exe,
            &s_csv,
            &q_csv,
            every,
            &dir.path().join("out.csv"),
        )?);
    }
    let rows = BufReader::new(File::open(dir.path().join("out.csv"))?)
        .lines()
        .count();
    assert_eq!(
        rows,
        1 + (trials / every) * QUERIES,
        "darling replay printed every round"
    );
    times.sort_by(f64::total_cmp);
    let t = times[RUNS / 2];
    println!(
        "darling replay, end to end:   {:>10.0} obs/s  ({t:.3} s, median of {RUNS}: {times:.3?})",
        trials as f64 / t
    );

    let started = Instant::now();
    let parsed = read_stream(BufReader::new(File::open(&s_csv)?), "S.csv")?;
    let parse = started.elapsed().as_secs_f64();
    let params = LearnerValidParams::default();
    let (learn, stored) = learn_ours(&parsed.locations, &parsed.successes, &params);
    println!(
        "  of which read_stream:       {:>10.0} obs/s  ({parse:.3} s)",
        trials as f64 / parse
    );
    println!(
        "  of which learning:          {:>10.0} obs/s  ({learn:.3} s, {stored} exemplars stored at the end)",
        trials as f64 / learn
    );

    let n = BASELINE_TRIALS.min(trials);
    let prefix = &stream.locations[..2 * n];
    let (ours, _) = learn_ours(prefix, &stream.successes[..n], &params);
    let (naive, naive_stored) = learn_naive(&stream, n, &params);
    println!(
        "first {n} trials, learning only: ours {:.0} obs/s, naive {:.0} obs/s ({naive_stored} stored): ours/naive = {:.1}x",
        n as f64 / ours,
        n as f64 / naive,
        naive / ours
    );
    Ok(())
}

fn write_csv(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    write(&mut w)?;
    w.flush()
}

/// Wall time of one `darling replay` process, output to `out`.
fn run_replay(exe: &Path, s: &Path, q: &Path, every: usize, out: &Path) -> Result<f64, Box<dyn Error>> {
    let started = Instant::now();
    let status = Command::new(exe)
        .arg("replay")
        .arg("--stream")
        .arg(s)
        .arg("--queries")
        .arg(q)
        .arg("--every")
        .arg(every.to_string())
        .stdout(Stdio::from(File::create(out)?))
        .status()?;
    let t = started.elapsed().as_secs_f64();
    if !status.success() {
        return Err(format!("darling replay failed: {status}").into());
    }
    Ok(t)
}

/// Seconds to learn the stream with the optimised learner, and the final store size.
fn learn_ours(locations: &[f64], successes: &[bool], params: &LearnerValidParams) -> (f64, usize) {
    let mut learner = Learner::new(2, params.clone()).expect("two attributes");
    let started = Instant::now();
    for (p, &s) in locations.chunks_exact(2).zip(successes) {
        learner.observe_and_rebuild(p, s).expect("valid point");
    }
    (started.elapsed().as_secs_f64(), learner.len())
}

/// Seconds to learn the first `n` trials with the naive store, rebuilding a
/// naive tree on the same schedule, and the final store size.
fn learn_naive(stream: &Sample, n: usize, params: &LearnerValidParams) -> (f64, usize) {
    let mut store = NaiveStore::new(2);
    let mut tree = None;
    let started = Instant::now();
    for i in 0..n {
        store.observe(stream.location(i), stream.successes[i], params);
        if (i + 1) % params.rebuild_every().get() == 0 {
            tree = Some(NaiveTree::build(&store.training_set(), params));
        }
    }
    let t = started.elapsed().as_secs_f64();
    assert!(tree.is_some() || n < params.rebuild_every().get());
    (t, store.len())
}
