//! Drift streams: the paper and improved variants on four seeded tuning
//! streams, and the streams written out so that other learners (River, in
//! `bench/river/`) are scored on exactly the same observations and queries.
//!
//! Streams (`streams.rs`): the paper's gripper jam, an abrupt 90° rotation of
//! a 4-D half-space, the fig. 5 disc under 20 % label noise, and a sampling
//! shift (only region A, then only region B, of a fixed concept). They are
//! the tuning set (seeds 0 and 1): the rules of the improved variant were
//! chosen on them. The held-out suite is River's (`bench/river/heldout.py`),
//! replayed here with `--replay DIR`.
//!
//! Every learner is scored in one pass by three protocols (`protocol.rs`):
//! prequentially, at query checkpoints every 10 observations that never
//! follow a rebuild, and every 100 observations right after the rebuild (the
//! paper's protocol).
//!
//! Writes to `--out DIR` (default `target/drift_streams`): per stream
//! `<name>_stream.csv` (x0.., success, phase) and `<name>_queries.csv` (x0..,
//! truth0, truth1), with `<name>` = `<stream>_s<seed>`; `manifest.csv` (name,
//! stream, seed, dims, observations, change_at); `prequential_rust.csv`
//! (name, learner, wrong, observations, obs_per_s, store_max, store_end);
//! `curves_rust.csv` (name, learner, protocol, obs, error, store);
//! `exploration.csv`, the learning curve of grasp choice with and without the
//! exploration answer (`exploration.rs`). `bench/river/run.sh` runs this and
//! the River learners and prints the tables.
//!
//! Run alone with `cargo bench --bench drift_streams -- --out DIR [--seeds
//! 0,1] [--tau T] [--beta B]` (τ and β of both variants; the defaults
//! otherwise), `-- --replay DIR` for streams written elsewhere, or `--
//! --sensitivity` for the grid of the improved variant's rule constants and
//! learner parameters on the tuning streams (`sensitivity.rs`).

mod exploration;
mod protocol;
mod replay;
mod sensitivity;
mod streams;

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use darling_grasp::core::{LearnerParams, LearnerValidParams, Variant};
use streams::Stream;

/// Command line: where to write (or what to replay), the streams' seeds,
/// and the learners' parameters (the library's defaults unless `--tau` or
/// `--beta` is given; both variants get the same ones).
struct Args {
    out: PathBuf,
    replay: Option<PathBuf>,
    sensitivity: bool,
    seeds: Vec<u64>,
    params: LearnerParams,
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = parse_args()?;
    if let Some(dir) = &args.replay {
        return replay::all(dir, &args.params);
    }
    if args.sensitivity {
        return sensitivity::grid(&args.out, &args.seeds, &args.params);
    }
    let out = &args.out;
    std::fs::create_dir_all(out)?;
    let mut meta = BufWriter::new(File::create(out.join("manifest.csv"))?);
    writeln!(meta, "name,stream,seed,dims,observations,change_at")?;
    let mut curves = BufWriter::new(File::create(out.join("curves_rust.csv"))?);
    writeln!(curves, "name,learner,protocol,obs,error,store")?;
    let mut preq = BufWriter::new(File::create(out.join("prequential_rust.csv"))?);
    writeln!(
        preq,
        "name,learner,wrong,observations,obs_per_s,store_max,store_end"
    )?;
    for &seed in &args.seeds {
        for s in &streams::all(seed) {
            write_stream(out, s)?;
            let change = s.change_at.map_or(String::new(), |c| c.to_string());
            let family = s.name.trim_end_matches(&format!("_s{seed}")).to_string();
            writeln!(meta, "{},{family},{seed},{},{},{change}", s.name, s.dims, s.len())?;
            for variant in Variant::ALL {
                let r = protocol::run(s, args.params.clone().variant(variant).check()?, true)?;
                for (protocol, points) in [("every10", &r.every10), ("every100", &r.every100)] {
                    for p in points {
                        writeln!(
                            curves,
                            "{},{variant},{protocol},{},{},{}",
                            s.name, p.obs, p.error, p.store
                        )?;
                    }
                }
                writeln!(
                    preq,
                    "{},{variant},{},{},{:.0},{},{}",
                    s.name, r.prequential_wrong, r.observations, r.obs_per_s, r.store_max, r.store_end
                )?;
                let mean = |c: &[protocol::Point]| c.iter().map(|p| p.error).sum::<f64>() / c.len() as f64;
                println!(
                    "{:<18} {variant:<9} prequential {:.4}  every-10 {:.4}  every-100 {:.4}  store {:>5}  {:>9.0} obs/s",
                    s.name,
                    r.prequential(),
                    mean(&r.every10),
                    mean(&r.every100),
                    r.store_end,
                    r.obs_per_s
                );
            }
        }
    }
    for f in [&mut meta, &mut curves, &mut preq] {
        f.flush()?;
    }
    let mut f = BufWriter::new(File::create(out.join("exploration.csv"))?);
    exploration::compare(&mut f, 10)?;
    println!("wrote {}", out.display());
    Ok(())
}

fn parse_args() -> Result<Args, Box<dyn Error>> {
    let mut parsed = Args {
        out: PathBuf::from("target/drift_streams"),
        replay: None,
        sensitivity: false,
        seeds: vec![0, 1],
        params: LearnerValidParams::default().to_params(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--out" => parsed.out = value()?.into(),
            "--replay" => parsed.replay = Some(value()?.into()),
            "--seed" | "--seeds" => {
                parsed.seeds = value()?.split(',').map(str::parse).collect::<Result<_, _>>()?;
            }
            "--tau" => parsed.params = parsed.params.tau(value()?.parse()?),
            "--beta" => parsed.params = parsed.params.beta(value()?.parse()?),
            "--sensitivity" => parsed.sensitivity = true,
            "--bench" => {}
            other => return Err(format!("unknown argument {other:?}").into()),
        }
    }
    if parsed.seeds.is_empty() {
        return Err("--seeds needs at least one seed".into());
    }
    parsed.params.clone().check()?;
    Ok(parsed)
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
