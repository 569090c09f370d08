//! QoS profiles, chosen once here so every endpoint states its contract.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, WhenFull},
};

/// Depth of the outcome reader: how many received, not yet learned outcomes
/// may queue before the oldest is dropped.
pub const OUTCOME_DEPTH: usize = 100_000;

/// Grasp outcomes: reliable, volatile, keep-last [`OUTCOME_DEPTH`].
///
/// Every outcome is evidence the learner cannot get back, so the reader is
/// reliable (lost datagrams are repaired) and its history is deep enough to
/// absorb a burst much faster than learning (measured: 20 000 outcomes from
/// one rclpy publisher in 1 s; a depth of 1000 lost 7 % of them while the
/// learner caught up). Queued outcomes cost a few hundred bytes each, and
/// only while a backlog lasts. Volatile durability matches the default
/// rclpy/rclcpp publisher (reliable, volatile, depth 10), which a
/// transient-local reader would refuse to match. Best-effort publishers do not
/// match a reliable reader; they are not supported.
pub fn outcomes() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: OUTCOME_DEPTH })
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
