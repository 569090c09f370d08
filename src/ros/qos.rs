//! QoS profiles, chosen once here so every endpoint states its contract.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, WhenFull},
};

/// Depth of the outcome reader: how many received, not yet taken outcomes
/// may queue before the oldest is overwritten (counted then as
/// `outcomes_missed`, [`crate::ros::feasibility::ingest`]).
///
/// RustDDS keeps the last `depth` samples of a topic whether the node has
/// taken them or not, about 530 bytes each with small payloads, so the depth
/// is also memory held for good once that many outcomes arrived: up to
/// 26 MiB at 50,000; the node's participant caps it at 8 MiB of payload per
/// topic as well ([`crate::ros::runtime::MAX_RETAINED_BYTES_PER_TOPIC`]), so
/// oversized samples cannot multiply it. The node takes outcomes off the
/// reader before any long work (it only checks and queues them), so this
/// absorbs what arrives while the loop is descheduled or a publisher
/// re-sends its history at once: a gripper re-sending 43,000 outcomes to a
/// restarted node overflowed the former 10,000 by 8,059
/// (`tests/ros_durability.rs`, the pause test).
pub const OUTCOME_DEPTH: usize = 50_000;

/// Grasp outcomes: reliable, volatile, keep-last [`OUTCOME_DEPTH`].
///
/// Every outcome is evidence the learner cannot get back, so the reader is
/// reliable (lost datagrams are repaired) and its history is deep enough to
/// absorb a burst faster than learning (a depth of 1000 lost 7 % of 20,000
/// outcomes sent by one rclpy publisher in 1 s, docs/ROS.md; see
/// [`OUTCOME_DEPTH`] for why not deeper). Volatile durability matches the
/// default rclpy/rclcpp publisher (reliable, volatile, depth 10), which a
/// transient-local reader would refuse to match. Best-effort publishers do not
/// match a reliable reader; they are not supported.
pub fn outcomes() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: OUTCOME_DEPTH })
}

/// Depth of an outcome *publisher's* history: 100,000 (50 s at 2,000
/// outcomes/s).
///
/// A reliable RustDDS writer sends only within a window of this many
/// samples past its slowest reader's acknowledgement. A learner killed with
/// `kill -9` stays matched until its participant's lease ends (10 s), and
/// its restarted successor joins as a new reader, so the window has to hold
/// everything sent meanwhile or the publisher blocks: with the reader's
/// 10,000 the fault test's publisher at 2,000/s stalled after the first kill
/// (`tests/ros_durability.rs`; 8,840 outcomes sent over 20 kills instead of
/// about 260,000).
pub const OUTCOME_PUBLISHER_DEPTH: usize = 100_000;

/// Grasp outcomes as a publisher sends them: [`outcomes`] with a history of
/// [`OUTCOME_PUBLISHER_DEPTH`]. Matches the learner's reader (history depth
/// is not part of QoS matching).
pub fn outcome_publisher() -> QosProfile {
    outcomes().history(History::KeepLast {
        depth: OUTCOME_PUBLISHER_DEPTH,
    })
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

/// `/clock`: rclcpp's `ClockQoS` (best effort, volatile, keep last 1): only
/// the newest time matters, and a best-effort reader matches reliable and
/// best-effort simulator clocks alike.
pub fn clock() -> QosProfile {
    QosProfile::subscription_default()
}
