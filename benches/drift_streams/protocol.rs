//! How a learner is scored on a stream: three protocols in one pass.
//!
//! - *Prequential* (progressive validation): each observation is predicted
//!   before it is learned; the error is the fraction predicted wrong. This is
//!   what a robot meets: every answer is given before its outcome is known.
//! - *Every 10*: after observations 5, 15, 25, … (never right after one of
//!   the paper's rebuilds, which fall on multiples of 100) the error on
//!   [`SLICE`] of the fixed query points, the slices taken in turn, so every
//!   50 observations score every query once.
//! - *Every 100, the paper's protocol*: after observations 100, 200, …, the
//!   error on all query points.
//!
//! The query errors use the truth of the phase of the last observation
//! learned. Throughput counts the predict-then-learn loop only.
//! `bench/river/common.py` implements the same schedule for River.

use std::error::Error;
use std::time::{Duration, Instant};

use darling_grasp::core::{Learner, LearnerValidParams};

use crate::streams::Stream;

/// Observations between two query checkpoints of the every-10 protocol.
pub const CHECK_EVERY: usize = 10;
/// A checkpoint falls this many observations after a multiple of `CHECK_EVERY`.
pub const CHECK_OFFSET: usize = 5;
/// Query points scored at each every-10 checkpoint.
pub const SLICE: usize = 100;
/// Observations between two checkpoints of the paper's protocol.
pub const PAPER_EVERY: usize = 100;

/// One query checkpoint.
pub struct Point {
    pub obs: usize,
    pub error: f64,
    pub store: usize,
}

/// Everything one pass over a stream measured.
pub struct Scores {
    /// Observations predicted wrong before they were learned.
    pub prequential_wrong: usize,
    pub observations: usize,
    pub every10: Vec<Point>,
    pub every100: Vec<Point>,
    pub obs_per_s: f64,
    pub store_max: usize,
    pub store_end: usize,
}

impl Scores {
    pub fn prequential(&self) -> f64 {
        self.prequential_wrong as f64 / self.observations as f64
    }
}

/// Runs `params` over `s`; with `queries` false only prequentially (streams
/// without query points).
pub fn run(s: &Stream, params: LearnerValidParams, queries: bool) -> Result<Scores, Box<dyn Error>> {
    let mut learner = Learner::new(s.dims, params)?;
    let mut scores = Scores {
        prequential_wrong: 0,
        observations: s.len(),
        every10: Vec::new(),
        every100: Vec::new(),
        obs_per_s: 0.0,
        store_max: 0,
        store_end: 0,
    };
    let mut busy = Duration::ZERO;
    for i in 0..s.len() {
        let start = Instant::now();
        let x = s.x(i);
        scores.prequential_wrong += usize::from(learner.predict(x)?.feasible != s.successes[i]);
        learner.observe_and_rebuild(x, s.successes[i])?;
        busy += start.elapsed();
        scores.store_max = scores.store_max.max(learner.len());
        let seen = i + 1;
        if !queries {
            continue;
        }
        let phase = usize::from(s.phases[i]);
        if seen % CHECK_EVERY == CHECK_OFFSET {
            let k = seen / CHECK_EVERY;
            let slices = s.truth[phase].len() / SLICE;
            let first = (k % slices) * SLICE;
            scores.every10.push(Point {
                obs: seen,
                error: error(&learner, s, phase, first..first + SLICE)?,
                store: learner.len(),
            });
        }
        if seen % PAPER_EVERY == 0 {
            scores.every100.push(Point {
                obs: seen,
                error: error(&learner, s, phase, 0..s.truth[phase].len())?,
                store: learner.len(),
            });
        }
    }
    scores.store_end = learner.len();
    scores.obs_per_s = s.len() as f64 / busy.as_secs_f64();
    Ok(scores)
}

/// The fraction of the query points in `range` whose predicted feasibility
/// differs from the truth of `phase`.
fn error(
    learner: &Learner,
    s: &Stream,
    phase: usize,
    range: std::ops::Range<usize>,
) -> Result<f64, Box<dyn Error>> {
    let mut wrong = 0;
    for q in range.clone() {
        wrong += usize::from(learner.predict(s.query(q))?.feasible != s.truth[phase][q]);
    }
    Ok(wrong as f64 / range.len() as f64)
}
