//! Durable state: a journal of every accepted outcome and parameter change,
//! plus periodic snapshots, in one SQLite database per state directory.
//!
//! The journal is the truth: forgetting is deterministic, so replaying the
//! committed entries in order rebuilds every store exactly. Snapshots only
//! shorten that replay; a damaged snapshot is skipped (an older one, or the
//! journal from the start, takes its place), while a damaged journal entry
//! stops the restore with an error naming it. Nothing here knows about ROS.

pub mod codec;
pub mod db;
pub mod entry;
pub mod snapshot;

pub use db::{PersistError, StateDb};
pub use entry::{Entry, OutcomeRecord};
pub use snapshot::{MapSnapshot, Snapshot, SourceIds};
