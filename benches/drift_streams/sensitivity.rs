//! The sensitivity grid of the improved variant's constants (its rule
//! constants and its three learner parameters `tau_contradicted`,
//! `answer_neighbours`, `answer_min_new`): each alone halved and doubled
//! (counts rounded, values outside the range left out), every other one at
//! its default, on the tuning streams only (the held-out suite is never
//! used to choose or judge a constant).
//!
//! Writes `sensitivity.csv` (rule, value, name, prequential, every10) to the
//! output directory and prints, per setting, the mean prequential and
//! every-10 errors over the tuning streams and their change against the
//! defaults. `docs/LEARNING.md` reports a run.

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use darling_grasp::core::{ImprovedRules, LearnerParams, RuleSpec, Variant};

use crate::protocol;
use crate::streams::{self, Stream};

/// The factors every constant is scaled by.
const FACTORS: [f64; 2] = [0.5, 2.0];

/// Runs the grid on the tuning streams of `seeds`.
pub fn grid(out: &Path, seeds: &[u64], base: &LearnerParams) -> Result<(), Box<dyn Error>> {
    std::fs::create_dir_all(out)?;
    let tuning: Vec<Stream> = seeds.iter().flat_map(|&s| streams::all(s)).collect();
    let mut csv = BufWriter::new(File::create(out.join("sensitivity.csv"))?);
    writeln!(csv, "rule,value,name,prequential,every10")?;
    let improved = base
        .clone()
        .variant(Variant::Improved)
        .rules(ImprovedRules::default());
    let defaults = score(&tuning, &improved, "default", "", &mut csv)?;
    println!(
        "{:<20} {:>8}  prequential {:.4}          every-10 {:.4}",
        "defaults", "", defaults.0, defaults.1
    );
    let report = |name: &str, value: f64, (preq, e10): (f64, f64)| {
        println!(
            "{name:<20} {value:>8}  prequential {preq:.4} ({:+6.1} %)  every-10 {e10:.4} ({:+6.1} %)",
            100.0 * (preq / defaults.0 - 1.0),
            100.0 * (e10 / defaults.1 - 1.0)
        );
    };
    for spec in ImprovedRules::SPECS {
        for value in settings(spec) {
            let mut rules = ImprovedRules::default();
            rules.set(spec.name, value)?;
            let params = improved.clone().rules(rules);
            report(
                spec.name,
                value,
                score(&tuning, &params, spec.name, &value.to_string(), &mut csv)?,
            );
        }
    }
    for spec in LEARNER_SPECS {
        for value in settings(&spec.range) {
            let params = (spec.set)(improved.clone(), value);
            report(
                spec.range.name,
                value,
                score(&tuning, &params, spec.range.name, &value.to_string(), &mut csv)?,
            );
        }
    }
    csv.flush()?;
    println!("wrote {}", out.join("sensitivity.csv").display());
    Ok(())
}

/// The values `spec` is tried at: its default halved and doubled, rounded
/// for counts, inside its range and unlike the default.
fn settings(spec: &RuleSpec) -> Vec<f64> {
    let mut values = Vec::new();
    for f in FACTORS {
        let mut v = spec.default * f;
        if spec.count {
            v = v.round();
        }
        let inside = if spec.count {
            v >= spec.low && v <= spec.high
        } else {
            v > spec.low && v <= spec.high
        };
        if inside && v != spec.default && !values.contains(&v) {
            values.push(v);
        }
    }
    values
}

/// One of the improved variant's learner parameters in the grid: its name,
/// default and range (as a rule's), and how to set it.
struct LearnerSpec {
    range: RuleSpec,
    set: fn(LearnerParams, f64) -> LearnerParams,
}

/// The improved variant's learner parameters (defaults and ranges as
/// `LearnerParams` documents them; `answer_min_new` is at most
/// `answer_neighbours`, 9 by default).
const LEARNER_SPECS: [LearnerSpec; 3] = [
    LearnerSpec {
        range: RuleSpec {
            name: "tau_contradicted",
            default: 0.5,
            low: 0.0,
            high: 1.0,
            count: false,
            description: "forgetting rate of a contradicted neighbour",
            range: "(0, 1]",
        },
        set: |p, v| p.tau_contradicted(v),
    },
    LearnerSpec {
        range: RuleSpec {
            name: "answer_neighbours",
            default: 9.0,
            low: 1.0,
            high: 64.0,
            count: true,
            description: "exemplars behind an answer",
            range: "[1, 64]",
        },
        set: |p, v| p.answer_neighbours(v as usize),
    },
    LearnerSpec {
        range: RuleSpec {
            name: "answer_min_new",
            default: 3.0,
            low: 1.0,
            high: 9.0,
            count: true,
            description: "new exemplars for an answer from the evidence since a change",
            range: "[1, answer_neighbours]",
        },
        set: |p, v| p.answer_min_new(v as usize),
    },
];

/// Mean prequential and every-10 errors of the improved variant with
/// `params` over `tuning`, each stream's row written to `csv` under
/// `rule` and `value` ("default" names no rule: its row has no value).
fn score(
    tuning: &[Stream],
    params: &LearnerParams,
    rule: &str,
    value: &str,
    csv: &mut impl Write,
) -> Result<(f64, f64), Box<dyn Error>> {
    let params = params.clone().check()?;
    let (mut preq, mut e10) = (0.0, 0.0);
    for s in tuning {
        let r = protocol::run(s, params.clone(), true)?;
        let mean10 = r.every10.iter().map(|p| p.error).sum::<f64>() / r.every10.len() as f64;
        writeln!(
            csv,
            "{rule},{value},{},{:.6},{mean10:.6}",
            s.name,
            r.prequential()
        )?;
        preq += r.prequential();
        e10 += mean10;
    }
    let n = tuning.len() as f64;
    Ok((preq / n, e10 / n))
}
