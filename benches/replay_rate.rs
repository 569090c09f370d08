//! End-to-end rate of `darling replay` on the paper's gripper stream, for
//! both variants, with a baseline measured in the same run.
//!
//! Writes 1,000,000 trials (z-up / z-approach, attributes a_x, a_y, the
//! finger jammed halfway, as in §3.1 but much longer) and 1000 query objects
//! as S.csv and Q.csv in a temporary directory, then:
//!
//! 1. runs the `darling` binary itself, `darling replay --variant V --every
//!    1000000` (one checkpoint of 1000 predictions at the end), output to a
//!    file, for V = paper and improved. The whole process — CSV parsing and
//!    validation, learning, printing — is timed. The binary is the one Cargo
//!    builds for this bench with the same profile (`CARGO_BIN_EXE_darling`),
//!    so the rate never comes from a stale or debug build of the command.
//!    `DARLING_REPLAY_BASELINE=PATH` names another `darling` (say, the
//!    previous commit's); then each run of ours alternates with one of it,
//!    the outputs must be identical, and the ratios are printed;
//! 2. times `read_stream` alone in-process, the parsing and validation part
//!    of that path;
//! 3. runs the optimised learner (`Learner::observe_and_rebuild`) and the
//!    baseline — [`NaiveStore`] forgetting plus a [`NaiveTree`] rebuilt every
//!    100 observations — on the same first 50,000 trials (the naive store
//!    sorts every distance on every observation; the whole stream would take
//!    minutes).
//!
//! Every rate is given per wall-clock second and per CPU second (user +
//! system time of the process or thread, from `/proc`, in 10 ms ticks). On
//! a shared virtual machine the two differ by the time the CPU was taken
//! away; CPU seconds are the steadier measure of the code itself.
//!
//! `DARLING_REPLAY_TRIALS` overrides the stream length, `DARLING_REPLAY_RUNS`
//! the runs per binary and variant (default 2; the fastest CPU time is
//! reported); `DARLING_REPLAY_KEEP=DIR` writes S.csv and Q.csv to DIR and
//! keeps them. Run with `cargo bench --bench replay_rate`.

/*
## 2026-12-19, 2-core Intel(R) Xeon(R) Processor (KVM guest, load average 7-10), rustc 1.95.0
## DARLING_REPLAY_RUNS=3 DARLING_REPLAY_BASELINE=<darling of 65c4f64>

```
darling replay --variant paper      176992 obs/s wall (5.650 s),    444444 obs/s CPU (2.25 s)
  baseline                          142184 obs/s wall (7.033 s),    359712 obs/s CPU (2.78 s)
  ours / baseline: 1.24x per CPU second, 1.24x per wall second (same answers)
darling replay --variant improved     30780 obs/s wall (32.489 s),     77760 obs/s CPU (12.86 s)
  baseline                           30169 obs/s wall (33.146 s),     74963 obs/s CPU (13.34 s)
  ours / baseline: 1.04x per CPU second, 1.02x per wall second (same answers)
  read_stream alone                1290373 obs/s wall (0.775 s),   4761905 obs/s CPU (0.21 s)
first 50000 trials, learning only (751 and 751 exemplars stored at the end):
  ours (Learner)                    209064 obs/s wall (0.239 s),    555556 obs/s CPU (0.09 s)
  naive store + naive tree           10195 obs/s wall (4.904 s),     28902 obs/s CPU (1.73 s)
  ours / naive: 20.5x per wall second, 19.2x per CPU second
```
*/

/*
## 2026-12-22, same machine (load average 3.5-8), baseline 60e892d

```
darling replay --variant paper      791242 obs/s wall (1.264 s),    909091 obs/s CPU (1.10 s)
  baseline                          394455 obs/s wall (2.535 s),    483092 obs/s CPU (2.07 s)
  ours / baseline: 1.88x per CPU second, 2.01x per wall second (same answers)
darling replay --variant improved    520198 obs/s wall (1.922 s),    671141 obs/s CPU (1.49 s)
  baseline                          121688 obs/s wall (8.218 s),    160772 obs/s CPU (6.22 s)
  ours / baseline: 4.17x per CPU second, 4.27x per wall second (same answers)
  read_stream alone                2083255 obs/s wall (0.480 s),   2857143 obs/s CPU (0.35 s)
first 50000 trials, learning only (751 and 751 exemplars stored at the end):
  ours (Learner)                   1024783 obs/s wall (0.049 s),   1000000 obs/s CPU (0.05 s)
  naive store + naive tree           20279 obs/s wall (2.466 s),     26738 obs/s CPU (1.87 s)
  ours / naive: 50.5x per wall second, 37.4x per CPU second
```
*/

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

const TRIALS: usize = 1_000_000;
const QUERIES: usize = 1000;
const RUNS: usize = 2;
const BASELINE_TRIALS: usize = 50_000;
/// Clock ticks per second of the `/proc` CPU times (`getconf CLK_TCK`).
const TICKS_PER_SECOND: f64 = 100.0;

fn env_or(name: &str, default: usize) -> Result<usize, Box<dyn Error>> {
    match std::env::var(name) {
        Ok(v) => Ok(v.parse().map_err(|e| format!("{name}={v}: {e}"))?),
        Err(_) => Ok(default),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let trials = env_or("DARLING_REPLAY_TRIALS", TRIALS)?.max(1);
    let runs = env_or("DARLING_REPLAY_RUNS", RUNS)?.max(1);
    let stream = gripper_stream(trials, Some(trials / 2), 1);
    let queries = gripper_queries(QUERIES, 1);
    let dir = tempfile::tempdir()?;
    // DARLING_REPLAY_KEEP=DIR keeps the inputs there (for a profiler).
    let inputs = std::env::var_os("DARLING_REPLAY_KEEP").map_or_else(|| dir.path().to_owned(), Into::into);
    std::fs::create_dir_all(&inputs)?;
    let s_csv = inputs.join("S.csv");
    let q_csv = inputs.join("Q.csv");
    write_csv(&s_csv, |w| stream.write_stream_csv(w, &GRIPPER_ATTRIBUTES))?;
    write_csv(&q_csv, |w| queries.write_queries_csv(w, &GRIPPER_ATTRIBUTES))?;
    let files = Files {
        stream: &s_csv,
        queries: &q_csv,
        every: trials,
    };

    let ours = Path::new(env!("CARGO_BIN_EXE_darling"));
    let baseline = std::env::var_os("DARLING_REPLAY_BASELINE").map(std::path::PathBuf::from);
    println!(
        "replay_rate: {trials} trials, {QUERIES} queries, --every {trials}, {runs} runs each; ours {}{}",
        ours.display(),
        baseline
            .as_ref()
            .map_or(String::new(), |b| format!(", baseline {}", b.display()))
    );
    for variant in ["paper", "improved"] {
        let mut best_ours: Option<Times> = None;
        let mut best_base: Option<Times> = None;
        for run in 0..runs {
            let out = dir.path().join(format!("ours_{variant}.csv"));
            let t = run_replay(ours, variant, &files, &out)?;
            best_ours = Some(faster(best_ours, t));
            check_rows(&out)?;
            if let Some(base) = &baseline {
                let base_out = dir.path().join(format!("base_{variant}.csv"));
                best_base = Some(faster(best_base, run_replay(base, variant, &files, &base_out)?));
                if run == 0 && std::fs::read(&out)? != std::fs::read(&base_out)? {
                    return Err(format!("--variant {variant}: the baseline answers differently").into());
                }
            }
        }
        let ours_t = best_ours.expect("runs >= 1");
        report(&format!("darling replay --variant {variant}"), trials, ours_t);
        if let Some(base_t) = best_base {
            report("  baseline", trials, base_t);
            println!(
                "  ours / baseline: {:.2}x per CPU second, {:.2}x per wall second (same answers)",
                base_t.cpu / ours_t.cpu,
                base_t.wall / ours_t.wall
            );
        }
    }

    let parse = Timed::start();
    let parsed = read_stream(BufReader::new(File::open(&s_csv)?), "S.csv")?;
    report("  read_stream alone", trials, parse.stop());
    assert_eq!(parsed.len(), trials);

    let params = LearnerValidParams::default();
    let n = BASELINE_TRIALS.min(trials);
    let (ours, ours_stored) = learn_ours(&stream, n, &params);
    let (naive, naive_stored) = learn_naive(&stream, n, &params);
    println!(
        "first {n} trials, learning only ({ours_stored} and {naive_stored} exemplars stored at the end):"
    );
    report("  ours (Learner)", n, ours);
    report("  naive store + naive tree", n, naive);
    println!(
        "  ours / naive: {:.1}x per wall second, {:.1}x per CPU second",
        naive.wall / ours.wall,
        naive.cpu / ours.cpu
    );
    Ok(())
}

/// The replay's input files and checkpoint interval.
struct Files<'a> {
    stream: &'a Path,
    queries: &'a Path,
    every: usize,
}

/// The run with less CPU time.
fn faster(best: Option<Times>, t: Times) -> Times {
    match best {
        Some(b) if b.cpu <= t.cpu => b,
        _ => t,
    }
}

/// The replay printed its header and one checkpoint of every query.
fn check_rows(out: &Path) -> Result<(), Box<dyn Error>> {
    let rows = BufReader::new(File::open(out)?).lines().count();
    if rows != 1 + QUERIES {
        return Err(format!("{}: {rows} rows, expected {}", out.display(), 1 + QUERIES).into());
    }
    Ok(())
}

/// Wall and CPU seconds of one measured step.
#[derive(Debug, Clone, Copy)]
struct Times {
    wall: f64,
    cpu: f64,
}

struct Timed {
    wall: Instant,
    cpu: f64,
}

impl Timed {
    fn start() -> Self {
        Timed {
            wall: Instant::now(),
            cpu: cpu_seconds(CpuOf::ThisThread),
        }
    }

    fn stop(self) -> Times {
        Times {
            wall: self.wall.elapsed().as_secs_f64(),
            cpu: cpu_seconds(CpuOf::ThisThread) - self.cpu,
        }
    }
}

fn report(what: &str, n: usize, t: Times) {
    println!(
        "{what:<32} {:>9.0} obs/s wall ({:.3} s), {:>9.0} obs/s CPU ({:.2} s)",
        n as f64 / t.wall,
        t.wall,
        n as f64 / t.cpu,
        t.cpu
    );
}

#[derive(Clone, Copy)]
enum CpuOf {
    ThisThread,
    WaitedChildren,
}

/// User + system CPU seconds from `/proc` (NaN where it cannot be read, so
/// the wall-clock figures still print on other systems).
fn cpu_seconds(of: CpuOf) -> f64 {
    let (path, fields) = match of {
        CpuOf::ThisThread => ("/proc/thread-self/stat", [14, 15]),
        CpuOf::WaitedChildren => ("/proc/self/stat", [16, 17]),
    };
    let Ok(stat) = std::fs::read_to_string(path) else {
        return f64::NAN;
    };
    // Fields are 1-based; the second field (the command name) may hold
    // spaces, so count from the field after its closing parenthesis (field 3).
    let Some((_, rest)) = stat.rsplit_once(')') else {
        return f64::NAN;
    };
    let values: Vec<&str> = rest.split_whitespace().collect();
    fields
        .iter()
        .map(|&f| {
            values
                .get(f - 3)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        })
        .sum::<f64>()
        / TICKS_PER_SECOND
}

fn write_csv(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    write(&mut w)?;
    w.flush()
}

/// Wall time and CPU time of one `darling replay` process, output to `out`.
fn run_replay(exe: &Path, variant: &str, files: &Files<'_>, out: &Path) -> Result<Times, Box<dyn Error>> {
    let cpu_before = cpu_seconds(CpuOf::WaitedChildren);
    let started = Instant::now();
    let status = Command::new(exe)
        .arg("replay")
        .arg("--variant")
        .arg(variant)
        .arg("--stream")
        .arg(files.stream)
        .arg("--queries")
        .arg(files.queries)
        .arg("--every")
        .arg(files.every.to_string())
        .stdout(Stdio::from(File::create(out)?))
        .status()?;
    let wall = started.elapsed().as_secs_f64();
    if !status.success() {
        return Err(format!("{} replay --variant {variant} failed: {status}", exe.display()).into());
    }
    Ok(Times {
        wall,
        cpu: cpu_seconds(CpuOf::WaitedChildren) - cpu_before,
    })
}

/// Times learning the first `n` trials with the optimised learner; returns
/// the final store size too.
fn learn_ours(stream: &Sample, n: usize, params: &LearnerValidParams) -> (Times, usize) {
    let mut learner = Learner::new(2, params.clone()).expect("two attributes");
    let timed = Timed::start();
    for i in 0..n {
        learner
            .observe_and_rebuild(stream.location(i), stream.successes[i])
            .expect("valid point");
    }
    (timed.stop(), learner.len())
}

/// Times learning the first `n` trials with the naive store, rebuilding a
/// naive tree on the learner's schedule; returns the final store size too.
fn learn_naive(stream: &Sample, n: usize, params: &LearnerValidParams) -> (Times, usize) {
    let mut store = NaiveStore::new(2);
    let mut tree = None;
    let timed = Timed::start();
    for i in 0..n {
        store.observe(stream.location(i), stream.successes[i], params);
        if (i + 1) % params.rebuild_every().get() == 0 {
            tree = Some(NaiveTree::build(&store.training_set(), params));
        }
    }
    let t = timed.stop();
    assert!(tree.is_some() || n < params.rebuild_every().get());
    (t, store.len())
}
