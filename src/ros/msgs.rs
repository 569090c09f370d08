//! Rust mirrors of the `darling_grasp_msgs` interfaces in `msg/`.
//!
//! Field order and types must match the `.msg`/`.srv` files exactly, because
//! CDR serialization is positional: a reordered field does not fail to
//! decode, it silently decodes garbage. `tests/ros_msgs_drift.rs` parses the
//! interface files and compares them with these types field by field.

use ros2_client::{Message, MessageTypeName, ServiceTypeName, TypeHash};
use serde::{Deserialize, Serialize};

use super::std_msgs::Time;

/// Name of the interface package in `msg/`.
pub const PACKAGE: &str = "darling_grasp_msgs";

// The REP 2011 hashes every endpoint announces, from the `type_hashes` of
// the built package's `share/darling_grasp_msgs/{msg,srv}/*.json`; a changed
// interface file changes them, and `tests/python/test_type_hashes.py` fails
// until they are updated.
const GRASP_OUTCOME_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_92b0bc89da15031008c28301031e8a15c39b1958935a3bf21bfc891a457238ca");
const GRASP_FEASIBILITY_REQUEST_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_1611965f55bde8c9e1e49e835333095e4e6f4223d42e5bc03cbc95736a18fc50");
const GRASP_FEASIBILITY_RESPONSE_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_62e4355f882200b36e17398ed1c7009c732a63dce162faecbb468ad2ad37a868");

/// `darling_grasp_msgs/msg/GraspOutcome`: the outcome of one grasp trial.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspOutcome {
    /// When the trial ended.
    pub stamp: Time,
    /// Which robot or gripper made the trial; non-empty, at most 256 bytes
    /// (`MAX_SOURCE_BYTES` in [`crate::ros::feasibility::state`]).
    pub source: String,
    /// Trial number, unique per source.
    pub trial_id: u64,
    /// Object orientation name, e.g. `z_up`.
    pub orientation: String,
    /// Approach name, e.g. `z`.
    pub approach: String,
    /// Object extents a_x ≤ a_y ≤ a_z in meters; exactly 3 on a valid outcome.
    pub object_extents: Vec<f64>,
    /// Whether the grasp held the object.
    pub success: bool,
}
impl Message for GraspOutcome {}

impl GraspOutcome {
    /// The ROS type name.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new(PACKAGE, "GraspOutcome").with_type_hash(GRASP_OUTCOME_HASH)
    }
}

/// `darling_grasp_msgs/msg/GraspCandidate`: one ranked answer of the feasibility service.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspCandidate {
    /// Object orientation name.
    pub orientation: String,
    /// Approach name.
    pub approach: String,
    /// Whether the selection map predicts success.
    pub feasible: bool,
    /// Lower bound of the region's success probability; NaN without evidence.
    pub p_lower: f64,
    /// Upper bound of the region's success probability; NaN without evidence.
    pub p_upper: f64,
    /// Stored exemplars in the region.
    pub support: u32,
    /// One of the `EVIDENCE_*` constants: whose trials answered.
    pub evidence: u8,
}
impl Message for GraspCandidate {}

impl GraspCandidate {
    /// Answered from the fleet's shared map.
    pub const EVIDENCE_FLEET: u8 = 0;
    /// Answered from the asking source's own trials (it departed from the fleet).
    pub const EVIDENCE_SOURCE: u8 = 1;
}

/// `darling_grasp_msgs/srv/GraspFeasibility` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspFeasibilityRequest {
    /// Object extents a_x ≤ a_y ≤ a_z in meters.
    pub object_extents: Vec<f64>,
    /// Orientation to evaluate; empty means all.
    pub orientation: String,
    /// Approach to evaluate; empty means all.
    pub approach: String,
    /// One of the `MODE_*` constants: what `try_index` answers.
    pub mode: u8,
    /// Who asks (a GraspOutcome source); empty for the fleet's map.
    pub source: String,
}
impl Message for GraspFeasibilityRequest {}

impl GraspFeasibilityRequest {
    /// Try the best-ranked candidate.
    pub const MODE_EXPLOIT: u8 = 0;
    /// Try the candidate interval estimation chooses.
    pub const MODE_LEARN: u8 = 1;
}

/// `darling_grasp_msgs/srv/GraspFeasibility` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GraspFeasibilityResponse {
    /// One of the `STATUS_*` constants.
    pub status: u8,
    /// Human-readable explanation; empty on success.
    pub message: String,
    /// Evaluated combinations, best first.
    pub candidates: Vec<GraspCandidate>,
    /// Index in `candidates` of the one to try under the requested mode; -1
    /// exactly when `candidates` is empty.
    pub try_index: i32,
}
impl Message for GraspFeasibilityResponse {}

impl GraspFeasibilityResponse {
    /// The request was answered.
    pub const STATUS_OK: u8 = 0;
    /// `object_extents` is malformed.
    pub const STATUS_BAD_EXTENTS: u8 = 1;
    /// `orientation` is not known.
    pub const STATUS_UNKNOWN_ORIENTATION: u8 = 2;
    /// `approach` is not known.
    pub const STATUS_UNKNOWN_APPROACH: u8 = 3;
    /// The node cannot answer right now.
    pub const STATUS_UNAVAILABLE: u8 = 4;
    /// `mode` is not known.
    pub const STATUS_UNKNOWN_MODE: u8 = 5;
    /// `source` is longer than `MAX_SOURCE_BYTES`.
    pub const STATUS_BAD_SOURCE: u8 = 6;
    /// `source` has reported no outcome yet.
    pub const STATUS_UNKNOWN_SOURCE: u8 = 7;

    /// An error response with no candidates.
    pub fn error(status: u8, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
            candidates: Vec::new(),
            try_index: -1,
        }
    }

    /// The ROS service type name.
    pub fn service_type_name() -> ServiceTypeName {
        ServiceTypeName::new(PACKAGE, "GraspFeasibility")
            .with_type_hashes(GRASP_FEASIBILITY_REQUEST_HASH, GRASP_FEASIBILITY_RESPONSE_HASH)
    }
}
