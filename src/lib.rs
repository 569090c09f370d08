//! Density-adaptive learning and forgetting (DARLING, Salganicoff 1993) for
//! grasp feasibility: a learner that maps an object's attributes to "will this
//! grasp succeed", with a confidence interval, and keeps adapting as the
//! gripper changes (a jammed finger, wear) by forgetting old exemplars where
//! new ones crowd them out.
//!
//! # Layout
//!
//! - [`core`] — the pure learner: exemplars, density-adaptive forgetting
//!   ([`ExemplarStore`](crate::core::ExemplarStore)), the DARLING tree, predictions with p− / p+,
//!   and validated parameters ([`LearnerParams`](crate::core::LearnerParams) checks into
//!   [`LearnerValidParams`](crate::core::LearnerValidParams) once). No I/O, no threads, no clocks.
//! - [`gripper`] — the simulated parallel-jaw gripper of the paper's
//!   experiment, and the selection maps over its attributes.
//! - [`io`] — CSV logs of trials and queries, validated whole before learning.
//! - `persist` (feature `persist`) — the learner's durable state in SQLite.
//! - `plot` (feature `plot`) — error curves and selection maps as PNG.
//! - `ros` (feature `ros`) — the ROS 2 nodes (ros2-client over RustDDS).
//!
//! # Features
//!
//! The default features are `ros`, `persist`, `plot` and `cli` (the `darling`
//! command line). `--no-default-features` builds the pure core above alone,
//! without tokio, RustDDS, SQLite or plotters:
//!
//! ```toml
//! darling_grasp = { version = "0.1", default-features = false }
//! ```
//!
//! `test-utils` adds naive reference implementations (`test_utils`) that
//! the oracle test and the benches compare the optimised code against.
//!
//! # Learning and asking
//!
//! Observations are attribute vectors with an outcome; the learner forgets
//! and stores each one, and every `rebuild_every` observations
//! (100 by default) rebuilds the tree that answers queries.
//!
//! ```
//! use darling_grasp::core::{Learner, LearnerParams};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Two attributes, e.g. an object's width and depth in metres; the
//! // gripper opens to 38 mm, so narrower objects can be grasped.
//! let params = LearnerParams::default().check()?;
//! let mut learner = Learner::new(2, params)?;
//! for i in 0..2000u32 {
//!     let width = 0.005 + 0.06 * f64::from(i * 37 % 1000) / 1000.0;
//!     let depth = 0.02 + 0.05 * f64::from(i * 91 % 1000) / 1000.0;
//!     learner.observe_and_rebuild(&[width, depth], width < 0.038)?;
//! }
//!
//! let narrow = learner.predict(&[0.010, 0.04])?;
//! assert!(narrow.feasible);
//! let interval = narrow.interval.expect("the region holds evidence");
//! assert!(interval.lower > 0.5, "p- = {}", interval.lower);
//!
//! let wide = learner.predict(&[0.060, 0.04])?;
//! assert!(!wide.feasible && wide.support > 0);
//!
//! // Bad input is an error, never a panic.
//! assert!(learner.predict(&[f64::NAN, 0.04]).is_err());
//! assert!(learner.predict(&[0.01]).is_err());
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

pub mod core;
pub mod gripper;
pub mod io;
#[cfg(feature = "persist")]
pub mod persist;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "ros")]
pub mod ros;
#[cfg(feature = "test-utils")]
pub mod test_utils;
