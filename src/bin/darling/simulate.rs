//! `darling simulate`: the paper's §3.1 experiment, written out as CSVs and
//! figures.
//!
//! The z-up / z-approach selection map (or the one named by `--orientation`
//! and `--approach`) is learned from a seeded stream of grasp trials; after
//! `--jam-at` trials one finger jams, and the learner must forget what it
//! knew. Outputs, all in `--out`:
//!
//! - `learning_curve.csv` (`trial,error,store_size`) and `learning_curve.png`
//!   (fig. 12);
//! - `selectivity_trial_<N>.png`, the learned map after each snapshot trial
//!   (fig. 11), and `true_map_healthy.png` / `true_map_jammed.png`, the
//!   concepts before and after the fault (fig. 10);
//! - `stream.csv` (`a_x,a_y,success`, meters; the map's two attributes) and
//!   `queries.csv` (`a_x,a_y`), so
//!   `darling replay --stream stream.csv --queries queries.csv` re-learns the
//!   very same trials.

mod csv;
mod figures;

use std::fs;
use std::io::{IsTerminal, Write};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use darling_grasp::gripper::{
    Approach, CurvePoint, FingerState, JamExperiment, JamExperimentConfig, Orientation, QuerySampling,
    SelectionMapDef,
};
use indicatif::{ProgressBar, ProgressStyle};

use crate::learning_args::LearningArgs;
use csv::{CsvOut, write_curve, write_queries};
use figures::{TruthGrids, draw_curve, draw_map, draw_true_map};

/// Trials after the jam at which the default "just after" map is drawn: two
/// rebuilds with the paper's schedule, so the map shows the change under way.
const JUST_AFTER: usize = 200;

/// Run the jammed-finger experiment of the paper (§3.1, figs. 10-12).
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Directory for the CSVs and PNGs (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Grasp trials to run.
    #[arg(long, value_name = "N", default_value_t = NonZeroUsize::new(4000).expect("4000 > 0"))]
    pub trials: NonZeroUsize,
    /// Trials made with healthy fingers; one finger is jammed from the next
    /// trial on. A value >= --trials never jams.
    #[arg(long, value_name = "N", default_value_t = 2000)]
    pub jam_at: usize,
    /// Seed of the trial stream and of the query objects.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Measure the error every N trials.
    #[arg(long, value_name = "N", default_value_t = NonZeroUsize::new(20).expect("20 > 0"))]
    pub eval_every: NonZeroUsize,
    /// Query objects the error is measured on, drawn once (see
    /// --query-sampling).
    #[arg(long, value_name = "N", default_value_t = NonZeroUsize::new(1000).expect("1000 > 0"))]
    pub queries: NonZeroUsize,
    /// How the query objects are drawn: `objects` (from the object
    /// distribution: the chance the next object is mispredicted) or `uniform`
    /// (the two attributes uniform over all possible pairs: every part of the
    /// map counts alike).
    #[arg(long, value_name = "HOW", value_enum, default_value_t = Queries::Objects)]
    pub query_sampling: Queries,
    /// Probability that a reported outcome is flipped, in [0, 1].
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    pub p_flip: f64,
    /// Which object axis points up: x_up, y_up or z_up (the paper's case).
    #[arg(long, value_name = "O", default_value = "z_up")]
    pub orientation: Orientation,
    /// The object axis the gripper approaches along: x, y or z (the paper's).
    #[arg(long, value_name = "A", default_value = "z")]
    pub approach: Approach,
    /// Trials after which to draw selectivity maps, comma-separated.
    /// [default: the jam trial, 200 trials after it, and the last trial]
    #[arg(long, value_name = "N,N,...", value_delimiter = ',')]
    pub snapshot_at: Vec<usize>,
    #[command(flatten)]
    pub learning: LearningArgs,
}

/// `--query-sampling` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Queries {
    /// From the object distribution.
    Objects,
    /// Attributes uniform over all possible pairs.
    Uniform,
}

impl From<Queries> for QuerySampling {
    fn from(q: Queries) -> Self {
        match q {
            Queries::Objects => QuerySampling::Objects,
            Queries::Uniform => QuerySampling::UniformAttributes,
        }
    }
}

/// Runs the experiment and writes every output file.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let params = args.learning.params()?;
    let trials = args.trials.get();
    let jam_at = (args.jam_at < trials).then_some(args.jam_at);
    let snapshots = snapshot_trials(args, jam_at)?;
    let config = JamExperimentConfig {
        trials,
        jam_at,
        seed: args.seed,
        eval_every: args.eval_every.get(),
        queries: args.queries.get(),
        query_sampling: args.query_sampling.into(),
        p_flip: args.p_flip,
        map: SelectionMapDef::new(args.orientation, args.approach),
        ..JamExperimentConfig::default()
    };
    let mut experiment = JamExperiment::new(config, params).context("invalid simulation setting")?;
    fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;

    let map = experiment.config().map;
    let [x_name, y_name] = map.attribute_names();
    write_queries(&args.out.join("queries.csv"), &experiment)?;
    let stream_path = args.out.join("stream.csv");
    let mut stream = CsvOut::create(&stream_path, &format!("{x_name},{y_name},success"))?;
    let truths = TruthGrids::new(experiment.config())?;
    let progress = progress_bar(trials);

    let mut curve = vec![experiment.curve_point()?];
    let mut maps = Vec::new();
    while let Some(trial) = experiment.step()? {
        stream.trial(&map, &trial)?;
        let done = experiment.trials_done();
        if experiment.curve_due() {
            curve.push(experiment.curve_point()?);
        }
        if snapshots.contains(&done) {
            let path = args.out.join(format!("selectivity_trial_{done}.png"));
            draw_map(&path, &experiment, &truths)?;
            maps.push(path);
        }
        progress.inc(1);
    }
    progress.finish_and_clear();
    stream.finish()?;

    let mut true_maps = vec![(FingerState::Healthy, "true_map_healthy.png")];
    if jam_at.is_some() {
        true_maps.push((FingerState::Jammed, "true_map_jammed.png"));
    }
    for (fingers, name) in true_maps {
        let path = args.out.join(name);
        draw_true_map(&path, experiment.config(), &truths, fingers)?;
        maps.push(path);
    }

    let curve_csv = args.out.join("learning_curve.csv");
    write_curve(&curve_csv, &curve)?;
    let curve_png = args.out.join("learning_curve.png");
    let queries = match args.query_sampling {
        Queries::Objects => format!("{} object queries", args.queries),
        Queries::Uniform => format!("{} uniform queries", args.queries),
    };
    draw_curve(&curve_png, &curve, jam_at, &map, args.seed, &queries)?;

    // A closed stdout (`| head`) is an io::Error the caller treats as success,
    // never a panic as `println!` would give.
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", summary(&curve, jam_at, experiment.learner().len()))?;
    writeln!(out, "wrote {} and {}", curve_csv.display(), curve_png.display())?;
    for m in &maps {
        writeln!(out, "wrote {}", m.display())?;
    }
    writeln!(
        out,
        "wrote {} and {} ({:.1} s)",
        stream_path.display(),
        args.out.join("queries.csv").display(),
        started.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// The snapshot trials asked for, or the defaults; each must be in 1..=trials.
fn snapshot_trials(args: &SimulateArgs, jam_at: Option<usize>) -> anyhow::Result<Vec<usize>> {
    let trials = args.trials.get();
    if args.snapshot_at.is_empty() {
        let mut s = match jam_at {
            Some(j) if j > 0 => vec![j, (j + JUST_AFTER).min(trials)],
            Some(_) => vec![JUST_AFTER.min(trials)],
            None => vec![],
        };
        s.push(trials);
        s.dedup();
        return Ok(s);
    }
    for &s in &args.snapshot_at {
        if s == 0 || s > trials {
            bail!("--snapshot-at {s} is outside 1..={trials} (the trials run)");
        }
    }
    Ok(args.snapshot_at.clone())
}

fn progress_bar(trials: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(trials as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} trials {elapsed_precise}") {
        bar.set_style(style);
    }
    bar
}

/// The numbers a reader checks against fig. 12, in one line.
fn summary(curve: &[CurvePoint], jam_at: Option<usize>, stored: usize) -> String {
    let Some(last) = curve.last() else {
        return format!("no learning curve; {stored} exemplars stored");
    };
    let mut parts = Vec::new();
    let before = jam_at
        .filter(|&j| j > 0)
        .and_then(|j| curve.iter().rev().find(|p| p.trial <= j));
    if let Some(b) = before {
        parts.push(format!(
            "error {:.3} at trial {} (last before the jam)",
            b.error, b.trial
        ));
    }
    if let Some(j) = jam_at {
        // The first of equal maxima: when the error jumped.
        let peak = curve
            .iter()
            .filter(|p| p.trial > j)
            .reduce(|a, b| if b.error > a.error { b } else { a });
        if let Some(p) = peak {
            parts.push(format!("peak {:.3} at trial {} after it", p.error, p.trial));
        }
    }
    parts.push(format!("{:.3} at trial {} (end)", last.error, last.trial));
    format!("{}; {stored} exemplars stored", parts.join(", "))
}
