//! QoS profiles, chosen once here so every endpoint states its contract.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, WhenFull},
};

/// Grasp outcomes: reliable, volatile, keep-all.
///
/// Every outcome is evidence the learner cannot get back, so the reader is
/// reliable (lost datagrams are repaired) and keeps all: RustDDS (patch
/// 0030) then acknowledges an outcome only once the node took it off the
/// reader, and never evicts one the node has not taken. A reliable writer
/// keeps every unacknowledged sample, so when the node falls behind, the
/// outcomes wait at the publishers, whose send windows fill until a write
/// waits: the publisher is slowed, nothing is dropped. What the reader holds
/// is bounded by the publishers' windows and by the participant's 8 MiB of
/// payload per topic ([`crate::ros::runtime::MAX_RETAINED_BYTES_PER_TOPIC`]):
/// beyond that the reader refuses new samples, which stay unacknowledged at
/// their writer and are repaired later. The node takes outcomes before any
/// long work, into its own bounded queue (`max_unlearned`), and stops taking
/// while that is full.
///
/// The history kind is not part of QoS matching: any reliable publisher
/// matches. Whether it is pushed back or drops its own unacknowledged samples
/// is its choice: a keep-last writer may overwrite the oldest samples of its
/// history that the node has not acknowledged yet (Fast DDS, rclpy and
/// rclcpp do once `depth` are outstanding; RustDDS does not), a keep-all
/// writer waits (docs/ROS.md). The holes such a writer leaves are counted as
/// `outcomes_missed` ([`crate::ros::feasibility::ingest`]). Volatile
/// durability matches the default rclpy/rclcpp publisher (reliable, volatile,
/// depth 10), which a transient-local reader would refuse to match.
/// Best-effort publishers do not match a reliable reader; they are not
/// supported.
pub fn outcomes() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepAll)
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
