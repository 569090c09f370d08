//! Density-adaptive learning and forgetting (DARLING) for grasp feasibility.
#![warn(missing_docs)]

pub mod core;
pub mod gripper;
pub mod io;
pub mod persist;
pub mod plot;
pub mod ros;
#[cfg(feature = "test-utils")]
pub mod test_utils;
