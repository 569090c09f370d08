//! Replays streams written by another program (`bench/river/heldout.py`
//! writes River's generators and data sets) so both sides score exactly the
//! same observations.
//!
//! `DIR/manifest.csv` lists the streams (`name,stream,seed,dims,observations,change_at`);
//! each is `DIR/<name>_stream.csv` (`x0..,success,phase`). The results go to
//! `DIR/prequential_rust.csv`
//! (`name,learner,wrong,observations,obs_per_s,store_max,store_end`).

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use darling_grasp::core::{LearnerParams, Variant};

use crate::protocol;
use crate::streams::Stream;

/// Replays every stream of `dir`'s manifest with both variants.
pub fn all(dir: &Path, base: &LearnerParams) -> Result<(), Box<dyn Error>> {
    let mut manifest = csv::Reader::from_path(dir.join("manifest.csv"))?;
    let mut out = BufWriter::new(File::create(dir.join("prequential_rust.csv"))?);
    writeln!(
        out,
        "name,learner,wrong,observations,obs_per_s,store_max,store_end"
    )?;
    for row in manifest.records() {
        let row = row?;
        let name = row.get(0).ok_or("manifest row without a name")?;
        let dims: usize = row.get(3).ok_or("manifest row without dims")?.parse()?;
        let s = read(dir, name, dims)?;
        for variant in Variant::ALL {
            let scores = protocol::run(&s, base.clone().variant(variant).check()?, false)?;
            writeln!(
                out,
                "{name},{variant},{},{},{:.0},{},{}",
                scores.prequential_wrong,
                scores.observations,
                scores.obs_per_s,
                scores.store_max,
                scores.store_end
            )?;
            println!(
                "{name:<24} {variant:<9} prequential error {:.4}  {:>9.0} obs/s",
                scores.prequential(),
                scores.obs_per_s
            );
        }
    }
    out.flush()?;
    Ok(())
}

/// Reads `<name>_stream.csv`: `dims` coordinates, then success (0/1) and phase.
fn read(dir: &Path, name: &str, dims: usize) -> Result<Stream, Box<dyn Error>> {
    let path = dir.join(format!("{name}_stream.csv"));
    let mut s = Stream::empty(name.to_string(), dims, None);
    let mut reader = csv::Reader::from_path(&path)?;
    let mut x = vec![0.0f64; dims];
    for (line, row) in reader.records().enumerate() {
        let row = row?;
        if row.len() != dims + 2 {
            return Err(format!(
                "{}: row {} has {} fields, expected {}",
                path.display(),
                line + 2,
                row.len(),
                dims + 2
            )
            .into());
        }
        for (d, v) in x.iter_mut().enumerate() {
            *v = row[d].parse()?;
            if !v.is_finite() {
                return Err(format!("{}: row {}: non-finite coordinate", path.display(), line + 2).into());
            }
        }
        let success = match &row[dims] {
            "1" => true,
            "0" => false,
            other => return Err(format!("{}: row {}: success {other:?}", path.display(), line + 2).into()),
        };
        s.push(&x, success, row[dims + 1].parse()?);
    }
    if s.len() == 0 {
        return Err(format!("{}: no observations", path.display()).into());
    }
    Ok(s)
}
