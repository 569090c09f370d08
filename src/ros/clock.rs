//! ROS time for message stamps: the wall clock, or, with the standard
//! `use_sim_time` parameter, the last `rosgraph_msgs/msg/Clock` received on
//! `/clock` (zero until the first one arrives, as in rclcpp).
//!
//! One clock per process, because each node binary is one ROS node and its
//! stamps are made in several places (the loop, image rendering on the
//! blocking pool); log lines keep the wall clock, as rcutils' do.

use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};

use anyhow::anyhow;
use futures::StreamExt;
use ros2_client::{Message, MessageTypeName, Name, Node};
use serde::{Deserialize, Serialize};

use super::{qos, std_msgs::Time};

static SIMULATED: AtomicBool = AtomicBool::new(false);
static SIM_NS: AtomicI64 = AtomicI64::new(0);

/// `rosgraph_msgs/msg/Clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The simulation time.
    pub clock: Time,
}
impl Message for Clock {}

impl Clock {
    /// The ROS type name.
    pub fn type_name() -> MessageTypeName {
        MessageTypeName::new("rosgraph_msgs", "Clock")
    }
}

/// The current ROS time.
pub fn now() -> Time {
    if SIMULATED.load(Ordering::Relaxed) {
        from_ns(SIM_NS.load(Ordering::Relaxed))
    } else {
        Time::wall()
    }
}

fn from_ns(ns: i64) -> Time {
    Time {
        sec: i32::try_from(ns.div_euclid(1_000_000_000)).unwrap_or(i32::MAX),
        nanosec: u32::try_from(ns.rem_euclid(1_000_000_000)).unwrap_or(0),
    }
}

fn to_ns(t: Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec.min(999_999_999))
}

/// Switches this process to simulated time and follows `/clock` from now on
/// (rclcpp's `ClockQoS`: best effort, so reliable and best-effort clock
/// publishers both match). Call inside a `LocalSet`, once, at start-up.
pub fn follow_sim_time(node: &mut Node) -> anyhow::Result<()> {
    let name = Name::new("/", "clock").map_err(|e| anyhow!("bad clock topic: {e:?}"))?;
    let topic = node
        .create_topic(&name, Clock::type_name(), &qos::clock())
        .map_err(|e| anyhow!("cannot create /clock: {e:?}"))?;
    let subscription = node
        .create_subscription::<Clock>(&topic, Some(qos::clock()))
        .map_err(|e| anyhow!("cannot subscribe to /clock: {e:?}"))?;
    SIM_NS.store(0, Ordering::Relaxed);
    SIMULATED.store(true, Ordering::Relaxed);
    tokio::task::spawn_local(async move {
        let mut stream = Box::pin(subscription.async_stream());
        while let Some(m) = stream.next().await {
            match m {
                Ok((c, _)) => SIM_NS.store(to_ns(c.clock), Ordering::Relaxed),
                Err(e) => log::warn!("bad /clock message: {e:?}"),
            }
        }
    });
    log::info!("use_sim_time: stamps follow /clock");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nanoseconds_round_trip() {
        for t in [
            Time { sec: 0, nanosec: 0 },
            Time {
                sec: 1234,
                nanosec: 500_000_000,
            },
            Time {
                sec: -1,
                nanosec: 999_999_999,
            },
        ] {
            assert_eq!(from_ns(to_ns(t)), t);
        }
    }
}
