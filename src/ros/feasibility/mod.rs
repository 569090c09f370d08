//! The feasibility node: learns selection maps from grasp outcomes and
//! answers grasp-feasibility queries (see `src/bin/feasibility_node.rs`).

mod endpoints;
pub mod image;
pub mod ingest;
pub mod node;
pub mod params;
pub mod persistence;
pub mod restore;
pub mod state;
pub mod writer;
