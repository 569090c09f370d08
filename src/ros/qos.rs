//! QoS profiles, chosen once here so every endpoint states its contract.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, WhenFull},
};

/// Grasp outcomes: reliable, keep-last 1000, volatile.
///
/// Every outcome is evidence the learner cannot get back, so the reader is
/// reliable (lost samples are repaired) and its history is deep enough that a
/// burst from a fleet (1000 outcomes queued before the node takes them) does
/// not overwrite unread samples. Volatile durability matches the default
/// rclpy/rclcpp publisher (reliable, volatile, depth 10), which a
/// transient-local reader would refuse to match. Best-effort publishers do not
/// match a reliable reader; they are not supported.
pub fn outcomes() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1000 })
}

/// Services (requests and responses): reliable, keep-last 100, volatile, as
/// rmw's default service profile but deeper so bursts of clients queue
/// rather than drop.
pub fn services() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 100 })
}

/// Latched state (selection-map images): reliable, transient local, keep-last 1,
/// so RViz or Foxglove started later still gets the current map.
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Periodic status (`/diagnostics`, error curve): reliable, volatile, keep-last 10,
/// the rclpy default, so `ros2 topic echo` with default QoS matches.
pub fn status() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}
