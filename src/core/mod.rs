//! The pure core: DARLING learning and density-adaptive forgetting.
//!
//! Nothing here knows about ROS, files, threads or clocks; adapters (the
//! `darling` command line, the ROS 2 nodes) feed it observations and ask it
//! for predictions. Every public entry point validates its input once and
//! returns [`error::CoreError`] instead of panicking.

pub mod darling;
pub mod error;
pub mod exemplar;
pub mod exploration;
pub mod fleet;
pub mod forgetting;
pub mod interval;
pub mod learner;
pub mod neighbours;
pub mod params;
pub mod region;
pub mod selection_map;

pub use darling::{DarlingTree, Prediction};
pub use error::{CoreError, ParamError};
pub use exemplar::{Exemplar, TrainingSet};
pub use exploration::choose_to_learn;
pub use forgetting::ExemplarStore;
pub use interval::{Interval, inverse_normal_cdf, wilson_interval};
pub use learner::{Learner, Observed};
pub use params::{Confidence, ImprovedRules, LearnerParams, LearnerValidParams, RuleSpec, Variant};
pub use region::Region;
pub use selection_map::{Candidate, SelectionMap, SelectionMapSpec, SelectionMaps};
