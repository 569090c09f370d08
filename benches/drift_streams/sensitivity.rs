//! The sensitivity grid of the improved variant's rule constants: each
//! constant alone halved and doubled (counts rounded, values outside the
//! rule's range left out), every other one at its default, on the tuning
//! streams only (the held-out suite is never used to choose or judge a
//! constant).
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
    let defaults = score(&tuning, base, ImprovedRules::default(), "default", &mut csv)?;
    println!(
        "{:<20} {:>8}  prequential {:.4}          every-10 {:.4}",
        "defaults", "", defaults.0, defaults.1
    );
    for spec in ImprovedRules::SPECS {
        for value in settings(spec) {
            let mut rules = ImprovedRules::default();
            rules.set(spec.name, value)?;
            let (preq, e10) = score(&tuning, base, rules, spec.name, &mut csv)?;
            println!(
                "{:<20} {value:>8}  prequential {preq:.4} ({:+6.1} %)  every-10 {e10:.4} ({:+6.1} %)",
                spec.name,
                100.0 * (preq / defaults.0 - 1.0),
                100.0 * (e10 / defaults.1 - 1.0)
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

/// Mean prequential and every-10 errors of the improved variant with
/// `rules` over `tuning`, each stream's row written to `csv`.
fn score(
    tuning: &[Stream],
    base: &LearnerParams,
    rules: ImprovedRules,
    rule: &str,
    csv: &mut impl Write,
) -> Result<(f64, f64), Box<dyn Error>> {
    let params = base.clone().variant(Variant::Improved).rules(rules).check()?;
    // "default" names no rule: its row has no value.
    let value = rules.get(rule).map_or(String::new(), |v| v.to_string());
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
