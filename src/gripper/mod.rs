//! The grasping world of the paper's §3.1, as a pure model: objects, a
//! two-finger parallel-jaw gripper that can jam, ground-truth feasibility for
//! every orientation/approach combination, noisy seeded trials, and the table of
//! selection maps.
//!
//! [`JamExperiment`] runs the paper's experiment on top of the model and a
//! core [`Learner`](crate::core::Learner).
//!
//! No I/O, threads or clocks: the `darling simulate` command and the ROS
//! simulation node both drive this model, so both see the same world.
//!
//! Units are meters throughout. Frames: the world is z-up with the table top at
//! z = 0; the object frame has its axes along the object's extents
//! (a_x <= a_y <= a_z); [`Orientation::world_from_object`] relates the two.
//!
//! ```
//! use darling_grasp::gripper::{
//!     Approach, FingerState, Orientation, ParallelJawGripper, SuperquadricObject,
//! };
//! let gripper = ParallelJawGripper::paper(); // jaws open to 38 mm
//! let cup = SuperquadricObject::new(0.020, 0.030, 0.070)?;
//! assert!(gripper.feasible(&cup, Orientation::ZUp, Approach::Z, FingerState::Healthy));
//! // After the jam only 25..38 mm wide objects can be squeezed.
//! assert!(!gripper.feasible(&cup, Orientation::ZUp, Approach::Z, FingerState::Jammed));
//! # Ok::<(), darling_grasp::gripper::GripperError>(())
//! ```

mod error;
mod experiment;
mod grasp;
mod jaw;
mod maps;
mod object;
mod pose;
mod trial;

pub use error::GripperError;
pub use experiment::{CurvePoint, ExperimentError, JamExperiment, JamExperimentConfig, QuerySampling};
pub use grasp::{GraspKind, GraspPlan};
pub use jaw::{FingerState, GripperGeometry, ParallelJawGripper};
pub use maps::{OBJECT_DESCRIPTION, SelectionMapDef, selection_map_specs, selection_maps};
pub use object::{ObjectDistribution, SuperquadricObject};
pub use pose::{Approach, Axis, Orientation};
pub use trial::{GraspSimulator, Trial};
