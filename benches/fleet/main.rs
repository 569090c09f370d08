//! A fleet of grippers sharing one learner: the healthy grippers' error, the
//! jammed gripper's recovery against a learner that only saw it, how soon the
//! jam is detected, and false alarms over a long healthy run.
//!
//! `cargo bench --bench fleet -- [--variant paper|improved] [--seeds A..B]
//! [--healthy-trials N]`. Seeds 0..5 are the tuning set the defaults of
//! `FleetParams` were chosen on; report others (the default, 5..15).
//!
//! Scenario: 4 grippers take turns on the z-up / z-approach map (the paper's
//! §3.1), 4,000 trials each; the last one jams a finger after its trial 2,000.
//! Every 20 rounds (80 trials, not aligned with the rebuilds every 100
//! observations) the error on 500 objects is measured for the fleet's answer
//! to a healthy gripper, the fleet's answer to the jammed one, a learner fed
//! only the jammed gripper's trials, and one plain map fed every trial.

mod scenario;

use std::ops::Range;

use darling_grasp::core::fleet::FleetParams;
use darling_grasp::core::{LearnerParams, Variant};
use scenario::{Outcome, Scenario, run};

struct Args {
    fleet: FleetParams,
    variant: Variant,
    seeds: Range<u64>,
    healthy_trials: usize,
}

fn parse_args() -> Args {
    let mut args = Args {
        fleet: FleetParams::default(),
        variant: Variant::Improved,
        seeds: 5..15,
        healthy_trials: 25_000,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--variant" => {
                args.variant = match it.next().as_deref() {
                    Some("paper") => Variant::Paper,
                    Some("improved") => Variant::Improved,
                    other => panic!("--variant paper|improved, got {other:?}"),
                }
            }
            "--seeds" => {
                let v = it.next().expect("--seeds A..B");
                let (a, b) = v.split_once("..").expect("--seeds A..B");
                args.seeds = a.parse().expect("seed")..b.parse().expect("seed");
            }
            "--window" => args.fleet.window = it.next().and_then(|v| v.parse().ok()).expect("a count"),
            "--z-raise" => args.fleet.z_raise = it.next().and_then(|v| v.parse().ok()).expect("a number"),
            "--min-misses" => {
                args.fleet.min_misses = it.next().and_then(|v| v.parse().ok()).expect("a count")
            }
            "--healthy-trials" => {
                args.healthy_trials = it.next().and_then(|v| v.parse().ok()).expect("a count")
            }
            _ => {} // cargo bench passes --bench
        }
    }
    args
}

fn mean(rows: &[[f64; 5]], col: usize, rounds: Range<f64>) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| rounds.contains(&r[0]))
        .map(|r| r[col])
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn max(rows: &[[f64; 5]], col: usize, rounds: Range<f64>) -> f64 {
    rows.iter()
        .filter(|r| rounds.contains(&r[0]))
        .map(|r| r[col])
        .fold(0.0, f64::max)
}

/// Rounds after the jam until the error is within 0.05 of its final level
/// (mean of the last 500 rounds) and stays there.
fn recovered_after(rows: &[[f64; 5]], col: usize, jam: f64) -> f64 {
    let last = mean(rows, col, 3500.0..4001.0);
    let post: Vec<&[f64; 5]> = rows.iter().filter(|r| r[0] > jam).collect();
    let mut at = jam;
    for r in &post {
        if r[col] > last + 0.05 {
            at = r[0];
        }
    }
    at - jam
}

fn jam_table(args: &Args, p_flip: f64) {
    let learner = LearnerParams::default()
        .variant(args.variant)
        .check()
        .expect("defaults");
    let fleet = args.fleet.check().expect("valid fleet parameters");
    println!(
        "\n### Jam of gripper_3 after its trial 2000, p_flip {p_flip}, seeds {:?}\n",
        args.seeds
    );
    println!(
        "| seed | healthy, before (mean / max) | healthy, after (mean / max) | plain map, healthy after | detected after (its trials) | jammed: fleet answer recovered after | solo learner recovered after | jammed mean error 2000-2500: fleet / solo | false alarms | largest store |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for seed in args.seeds.clone() {
        let s = Scenario {
            grippers: 4,
            trials: 4000,
            jam_after: Some(2000),
            p_flip,
            seed,
            eval_every: 20,
        };
        let o: Outcome = run(&s, &learner, fleet);
        let c = &o.curve;
        if std::env::var_os("FLEET_CURVES").is_some() {
            for r in c {
                eprintln!(
                    "curve,{seed},{p_flip},{},{},{},{},{}",
                    r[0], r[1], r[2], r[3], r[4]
                );
            }
        }
        println!(
            "| {seed} | {:.4} / {:.4} | {:.4} / {:.4} | {:.4} | {} | {} | {} | {:.4} / {:.4} | {} | {} |",
            mean(c, 1, 1000.0..2001.0),
            max(c, 1, 1000.0..2001.0),
            mean(c, 1, 2001.0..4001.0),
            max(c, 1, 2001.0..4001.0),
            mean(c, 4, 2001.0..4001.0),
            o.detected_after.map_or("never".into(), |d| d.to_string()),
            recovered_after(c, 2, 2000.0),
            recovered_after(c, 3, 2000.0),
            mean(c, 2, 2001.0..2501.0),
            mean(c, 3, 2001.0..2501.0),
            o.false_alarms,
            o.largest_store,
        );
    }
}

fn healthy_table(args: &Args) {
    let learner = LearnerParams::default()
        .variant(args.variant)
        .check()
        .expect("defaults");
    let fleet = args.fleet.check().expect("valid fleet parameters");
    let trials = args.healthy_trials;
    println!("\n### Healthy fleet, 4 grippers × {trials} trials, p_flip 0.05\n");
    println!("| seed | false alarms | healthy mean error |");
    println!("|---:|---:|---:|");
    let mut total = 0;
    for seed in args.seeds.clone() {
        let s = Scenario {
            grippers: 4,
            trials,
            jam_after: None,
            p_flip: 0.05,
            seed,
            eval_every: 100,
        };
        let o = run(&s, &learner, fleet);
        total += o.false_alarms;
        println!(
            "| {seed} | {} | {:.4} |",
            o.false_alarms,
            mean(&o.curve, 1, 1000.0..f64::INFINITY)
        );
    }
    println!(
        "\nfalse alarms in all: {total} over {} trials",
        4 * trials * args.seeds.clone().count()
    );
}

fn main() {
    let args = parse_args();
    println!("fleet bench: variant {:?}, {:?}", args.variant, args.fleet);
    jam_table(&args, 0.0);
    jam_table(&args, 0.05);
    healthy_table(&args);
}
