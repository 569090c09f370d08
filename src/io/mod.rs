//! Adapters between files and the core: logged trial streams and query sets.

pub mod trial_csv;

pub use trial_csv::{CsvError, Queries, TrialStream, read_queries, read_stream};
