//! QoS profiles, chosen once here so every endpoint states its contract.

use ros2_client::{
    QosProfile,
    qos::{Durability, History, WhenFull},
};

/// Depth of the outcome reader: how many received, not yet learned outcomes
/// may queue before the oldest is dropped.
///
/// RustDDS keeps the last `depth` samples of a topic whether the node has
/// taken them or not, about 530 bytes each, so the depth is also memory the
/// node holds for good once that many outcomes arrived: about 50 MiB at the former
/// 100,000, which took 20 s to fill at 5,000 outcomes/s and made the soak
/// test's memory grow that long (`scripts/soak.sh`); in the same test the
/// service p99 was 19.5 ms under load with 100,000 and 4.0 ms with 10,000,
/// and 22 ms against 3 ms once the load had stopped (one run each). The node
/// takes outcomes off the reader as they come (checking and queueing one for
/// its commit costs microseconds, and the loop's longest handling seen in
/// the soak was 1.9 ms), so 10,000 is seconds of backlog at the rates
/// measured: 50,000 outcomes from one rclpy publisher at 9,900/s were all
/// learned, and so were 2 × 2,500/s for 60 s.
pub const OUTCOME_DEPTH: usize = 10_000;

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
