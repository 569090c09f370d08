//! The standard ROS 2 message types the nodes use, mirrored field by field
//! from their upstream definitions (builtin_interfaces, std_msgs, std_srvs,
//! diagnostic_msgs, sensor_msgs).

use ros2_client::{Message, MessageTypeName, ServiceTypeName, TypeHash};
use serde::{Deserialize, Serialize};

// The REP 2011 hashes their endpoints announce, from the `type_hashes` of
// the packages' `share/<package>/{msg,srv}/<Type>.json` (Jazzy and Kilted
// agree); `tests/python/test_type_hashes.py` compares every endpoint's hash
// with rclpy's for the same type.
const FLOAT64_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a");
const SET_BOOL_REQUEST_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_c62fbb99d94e1b25e8ef9e109f9581956bb1b3361a45a4e5810c36a90d29932e");
const SET_BOOL_RESPONSE_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_d0814e7f7b4880ab77e9c57426c7aa1562ab69f11eef8e2e968812f9cbd0b059");
const DIAGNOSTIC_ARRAY_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e");
const IMAGE_HASH: TypeHash =
    TypeHash::rihs01("RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47");

/// `builtin_interfaces/msg/Time`, kept as the two wire fields so that the
/// interface drift test can see them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds since the Unix epoch.
    pub sec: i32,
    /// Nanoseconds within the second, in [0, 10^9).
    pub nanosec: u32,
}
impl Message for Time {}

impl Time {
    /// ROS time now: the wall clock, or `/clock` under `use_sim_time`
    /// (see [`crate::ros::clock`]).
    pub fn now() -> Self {
        super::clock::now()
    }

    /// The wall-clock time now.
    pub fn wall() -> Self {
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: i32::try_from(since_epoch.as_secs()).unwrap_or(i32::MAX),
            nanosec: since_epoch.subsec_nanos(),
        }
    }

    /// Seconds since the epoch as a float.
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Coordinate frame the data refers to.
    pub frame_id: String,
}
impl Message for Header {}

/// `std_msgs/msg/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}
impl Message for Float64 {}

impl Float64 {
    /// The ROS type name.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "Float64").with_type_hash(FLOAT64_HASH)
    }
}

/// `std_srvs/srv/SetBool` request.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBoolRequest {
    /// The requested state.
    pub data: bool,
}
impl Message for SetBoolRequest {}

/// `std_srvs/srv/SetBool` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBoolResponse {
    /// Whether the request was applied.
    pub success: bool,
    /// What happened.
    pub message: String,
}
impl Message for SetBoolResponse {}

impl SetBoolResponse {
    /// The ROS service type name.
    pub fn service_type_name() -> ServiceTypeName {
        ServiceTypeName::new("std_srvs", "SetBool")
            .with_type_hashes(SET_BOOL_REQUEST_HASH, SET_BOOL_RESPONSE_HASH)
    }
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// What is measured.
    pub key: String,
    /// Its value, as text.
    pub value: String,
}
impl Message for KeyValue {}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of the level constants.
    pub level: u8,
    /// What is being reported on, e.g. `feasibility_node: z_up/z`.
    pub name: String,
    /// Summary of the status.
    pub message: String,
    /// Hardware id; the node's fully qualified name.
    pub hardware_id: String,
    /// The measured values.
    pub values: Vec<KeyValue>,
}
impl Message for DiagnosticStatus {}

impl DiagnosticStatus {
    /// Everything is fine.
    pub const OK: u8 = 0;
    /// Something needs attention.
    pub const WARN: u8 = 1;
    /// Something is broken.
    pub const ERROR: u8 = 2;
    /// Out of date.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Time of the report.
    pub header: Header,
    /// One status per reported component.
    pub status: Vec<DiagnosticStatus>,
}
impl Message for DiagnosticArray {}

impl DiagnosticArray {
    /// The ROS type name.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("diagnostic_msgs", "DiagnosticArray").with_type_hash(DIAGNOSTIC_ARRAY_HASH)
    }
}

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Time and frame of the image.
    pub header: Header,
    /// Rows, in pixels.
    pub height: u32,
    /// Columns, in pixels.
    pub width: u32,
    /// Pixel encoding, e.g. `rgb8`.
    pub encoding: String,
    /// 1 when the data is big-endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// Pixel data, row-major, `step * height` bytes.
    pub data: Vec<u8>,
}
impl Message for Image {}

impl Image {
    /// The ROS type name.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("sensor_msgs", "Image").with_type_hash(IMAGE_HASH)
    }
}
