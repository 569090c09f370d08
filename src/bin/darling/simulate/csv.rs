//! The CSV outputs of `darling simulate`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use darling_grasp::gripper::{CurvePoint, JamExperiment, SelectionMapDef, Trial};

/// A CSV file being written, with its path for error messages.
pub(super) struct CsvOut {
    path: PathBuf,
    out: BufWriter<File>,
}

impl CsvOut {
    pub(super) fn create(path: &Path, header: &str) -> anyhow::Result<Self> {
        let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut csv = CsvOut {
            path: path.to_owned(),
            out: BufWriter::new(file),
        };
        csv.line(format_args!("{header}"))?;
        Ok(csv)
    }

    /// Writes one line.
    pub(super) fn line(&mut self, row: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
        writeln!(self.out, "{row}").with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// One stream row; `{}` prints the shortest exact decimal, so a replay
    /// reads back exactly the values learned here.
    pub(super) fn trial(&mut self, map: &SelectionMapDef, t: &Trial) -> anyhow::Result<()> {
        let [x, y] = map.attributes_of(&t.object);
        self.line(format_args!("{x},{y},{}", u8::from(t.success)))
    }

    pub(super) fn finish(mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// `queries.csv`: the map's two attributes of every query object.
pub(super) fn write_queries(path: &Path, experiment: &JamExperiment) -> anyhow::Result<()> {
    let map = experiment.config().map;
    let [x_name, y_name] = map.attribute_names();
    let mut csv = CsvOut::create(path, &format!("{x_name},{y_name}"))?;
    for q in experiment.queries() {
        let [x, y] = map.attributes_of(q);
        csv.line(format_args!("{x},{y}"))?;
    }
    csv.finish()
}

/// `learning_curve.csv`: `trial,error,store_size`.
pub(super) fn write_curve(path: &Path, curve: &[CurvePoint]) -> anyhow::Result<()> {
    let mut csv = CsvOut::create(path, "trial,error,store_size")?;
    for p in curve {
        csv.line(format_args!("{},{},{}", p.trial, p.error, p.store_size))?;
    }
    csv.finish()
}
