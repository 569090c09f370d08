//! Drift streams: the paper and improved variants on four seeded streams,
//! and the streams written out so that other learners (River, in
//! `bench/river/`) are scored on exactly the same observations and queries.
//!
//! Streams (`streams.rs`): the paper's gripper jam, an abrupt 90° rotation of
//! a 4-D half-space, the fig. 5 disc under 20 % label noise, and a sampling
//! shift (only region A, then only region B, of a fixed concept).
//!
//! Every learner is fed test-then-train: each observation is first predicted,
//! then learned. Every 100 observations the error — the fraction of the fixed
//! query points whose predicted feasibility differs from the truth of the
//! current phase — is recorded with the store size. Throughput counts the
//! test-then-train loop only, not the error measurement.
//!
//! Writes to `--out DIR` (default `target/drift_streams`): per stream
//! `<name>_stream.csv` (x0.., success, phase) and `<name>_queries.csv` (x0..,
//! truth0, truth1); `streams.csv` (name, dims, observations, change_at);
//! `curves_rust.csv` (stream, learner, obs, error, store); `throughput_rust.csv`
//! (stream, learner, obs_per_s); `exploration.csv`, the learning curve of
//! grasp choice with and without the exploration answer (`exploration.rs`). `bench/river/run.sh` runs this and the River
//! learners and prints the summary table.
//!
//! Run alone with `cargo bench --bench drift_streams -- --out DIR [--seed S]
//! [--tau T] [--beta B]` (τ and β of both variants; the defaults otherwise).

mod exploration;
mod streams;

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use darling_grasp::core::{Learner, LearnerParams, LearnerValidParams, Variant};
use streams::Stream;

const EVAL_EVERY: usize = 100;

struct Point {
    obs: usize,
    error: f64,
    store: usize,
}

/// Command line: where to write, the streams' seed, and the learners'
/// parameters (the library's defaults unless `--tau` or `--beta` is given;
/// both variants get the same ones).
struct Args {
    out: PathBuf,
    seed: u64,
    params: LearnerParams,
}

fn main() -> Result<(), Box<dyn Error>> {
    let Args {
        out,
        seed,
        params: base,
    } = parse_args()?;
    std::fs::create_dir_all(&out)?;
    let streams = streams::all(seed);
    let mut meta = BufWriter::new(File::create(out.join("streams.csv"))?);
    writeln!(meta, "name,dims,observations,change_at")?;
    let mut curves = BufWriter::new(File::create(out.join("curves_rust.csv"))?);
    writeln!(curves, "stream,learner,obs,error,store")?;
    let mut rates = BufWriter::new(File::create(out.join("throughput_rust.csv"))?);
    writeln!(rates, "stream,learner,obs_per_s")?;
    for s in &streams {
        write_stream(&out, s)?;
        let change = s.change_at.map_or(String::new(), |c| c.to_string());
        writeln!(meta, "{},{},{},{change}", s.name, s.dims, s.len())?;
        for variant in Variant::ALL {
            let params = base.clone().variant(variant).check()?;
            let (curve, rate) = run(s, params)?;
            for p in &curve {
                writeln!(curves, "{},{variant},{},{},{}", s.name, p.obs, p.error, p.store)?;
            }
            writeln!(rates, "{},{variant},{rate:.0}", s.name)?;
            let mean = curve.iter().map(|p| p.error).sum::<f64>() / curve.len() as f64;
            let last = curve.last().expect("at least one point");
            println!(
                "{:<15} {variant:<9} mean error {mean:.4}  end error {:.4}  store {:>5}  {rate:>9.0} obs/s",
                s.name, last.error, last.store
            );
        }
    }
    let mut f = BufWriter::new(File::create(out.join("exploration.csv"))?);
    exploration::compare(&mut f, 10)?;
    println!("wrote {}", out.display());
    Ok(())
}

fn parse_args() -> Result<Args, Box<dyn Error>> {
    let mut parsed = Args {
        out: PathBuf::from("target/drift_streams"),
        seed: 0,
        params: LearnerValidParams::default().to_params(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--out" => parsed.out = value()?.into(),
            "--seed" => parsed.seed = value()?.parse()?,
            "--tau" => parsed.params = parsed.params.tau(value()?.parse()?),
            "--beta" => parsed.params = parsed.params.beta(value()?.parse()?),
            "--bench" => {}
            other => return Err(format!("unknown argument {other:?}").into()),
        }
    }
    parsed.params.clone().check()?;
    Ok(parsed)
}

/// Test-then-train over the stream; the curve and the observations per second.
fn run(s: &Stream, params: LearnerValidParams) -> Result<(Vec<Point>, f64), Box<dyn Error>> {
    let mut learner = Learner::new(s.dims, params)?;
    let mut curve = Vec::new();
    let mut busy = Duration::ZERO;
    let mut agree = 0usize;
    for i in 0..s.len() {
        let start = Instant::now();
        let x = s.x(i);
        agree += usize::from(learner.predict(x)?.feasible == s.successes[i]);
        learner.observe_and_rebuild(x, s.successes[i])?;
        busy += start.elapsed();
        if (i + 1) % EVAL_EVERY == 0 {
            curve.push(Point {
                obs: i + 1,
                error: error(&learner, s, usize::from(s.phases[i]))?,
                store: learner.len(),
            });
        }
    }
    std::hint::black_box(agree);
    Ok((curve, s.len() as f64 / busy.as_secs_f64()))
}

fn error(learner: &Learner, s: &Stream, phase: usize) -> Result<f64, Box<dyn Error>> {
    let mut wrong = 0;
    for (q, &truth) in s.truth[phase].iter().enumerate() {
        wrong += usize::from(learner.predict(s.query(q))?.feasible != truth);
    }
    Ok(wrong as f64 / s.truth[phase].len() as f64)
}

fn write_stream(out: &Path, s: &Stream) -> Result<(), Box<dyn Error>> {
    let names: Vec<String> = (0..s.dims).map(|d| format!("x{d}")).collect();
    let mut f = BufWriter::new(File::create(out.join(format!("{}_stream.csv", s.name)))?);
    writeln!(f, "{},success,phase", names.join(","))?;
    for i in 0..s.len() {
        write_row(&mut f, s.x(i))?;
        writeln!(f, ",{},{}", u8::from(s.successes[i]), s.phases[i])?;
    }
    let mut f = BufWriter::new(File::create(out.join(format!("{}_queries.csv", s.name)))?);
    writeln!(f, "{},truth0,truth1", names.join(","))?;
    for q in 0..s.truth[0].len() {
        write_row(&mut f, s.query(q))?;
        writeln!(f, ",{},{}", u8::from(s.truth[0][q]), u8::from(s.truth[1][q]))?;
    }
    Ok(())
}

/// Writes coordinates with Rust's shortest round-trip formatting, so Python's
/// `float()` reads back the very same doubles.
fn write_row(f: &mut impl Write, x: &[f64]) -> std::io::Result<()> {
    for (d, v) in x.iter().enumerate() {
        if d > 0 {
            write!(f, ",")?;
        }
        write!(f, "{v:?}")?;
    }
    Ok(())
}
