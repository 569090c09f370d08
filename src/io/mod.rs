//! Adapters between files and the core: logged trial streams and query sets.

mod plain;
pub mod trial_csv;

pub use trial_csv::{CsvError, Queries, TrialStream, read_queries, read_stream};
