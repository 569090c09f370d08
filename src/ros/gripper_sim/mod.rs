//! The simulated gripper node: publishes grasp trials of the gripper model,
//! jams a finger on schedule or on demand, and measures the learner's error
//! through the feasibility service (the paper's fig. 12, live).

pub mod node;
pub mod params;
pub mod sim;
pub mod urdf;
