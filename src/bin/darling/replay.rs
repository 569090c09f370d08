//! `darling replay`: offline evaluation of a logged trial stream.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::num::NonZeroUsize;
use std::path::PathBuf;

use anyhow::Context;
use darling_grasp::core::{Learner, Prediction};
use darling_grasp::io::{Queries, read_queries, read_stream};

use crate::learning_args::LearningArgs;

/// Learn a logged stream and print predictions on query points every N observations.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// Trials: a header, numeric attribute columns, then a last column `success` (0/1).
    #[arg(long, value_name = "S.csv")]
    pub stream: PathBuf,
    /// Query points: a header with the stream's attribute columns.
    #[arg(long, value_name = "Q.csv")]
    pub queries: PathBuf,
    /// Print the predictions after every N observations.
    #[arg(long, value_name = "N")]
    pub every: NonZeroUsize,
    #[command(flatten)]
    pub learning: LearningArgs,
}

/// Validates both files whole, then learns and prints
/// `step,stored,query,feasible,p_lower,p_upper` rows to stdout.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let params = args.learning.params()?;
    let stream_name = args.stream.display().to_string();
    let stream = read_stream(BufReader::new(open(&args.stream)?), &stream_name)?;
    let queries_name = args.queries.display().to_string();
    let queries = read_queries(
        BufReader::new(open(&args.queries)?),
        &queries_name,
        &stream.attributes,
    )?;
    let mut learner = Learner::new(stream.attributes.len(), params)?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::with_capacity(1 << 16, stdout.lock());
    writeln!(out, "step,stored,query,feasible,p_lower,p_upper")?;
    for i in 0..stream.len() {
        learner.observe_and_rebuild(stream.location(i), stream.successes[i])?;
        let step = i + 1;
        if step % args.every.get() == 0 {
            print_predictions(&mut out, step, &learner, &queries)?;
        }
    }
    out.flush().context("writing to stdout")?;
    Ok(())
}

fn open(path: &PathBuf) -> anyhow::Result<File> {
    File::open(path).with_context(|| format!("cannot open {}", path.display()))
}

fn print_predictions(
    out: &mut impl Write,
    step: usize,
    learner: &Learner,
    queries: &Queries,
) -> anyhow::Result<()> {
    let stored = learner.len();
    for q in 0..queries.len() {
        let p = learner.predict(queries.point(q))?;
        let (lower, upper) = bounds(&p);
        writeln!(
            out,
            "{step},{stored},{q},{},{lower},{upper}",
            u8::from(p.feasible)
        )?;
    }
    Ok(())
}

/// The interval as printed: `NaN` is written as `nan` where there is none.
fn bounds(p: &Prediction<'_>) -> (Bound, Bound) {
    match p.interval {
        Some(i) => (Bound(i.lower), Bound(i.upper)),
        None => (Bound(f64::NAN), Bound(f64::NAN)),
    }
}

struct Bound(f64);

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_nan() {
            f.write_str("nan")
        } else {
            write!(f, "{}", self.0)
        }
    }
}
