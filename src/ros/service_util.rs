//! Service helpers shared by the nodes.

use std::{
    cell::RefCell,
    collections::HashSet,
    rc::Rc,
    time::{Duration, Instant},
};

use ros2_client::{Context, Gid, RmwRequestId};

/// Holds a response back until the client's reply reader is discovered.
///
/// With the Enhanced service mapping, a Fast DDS (rclpy/rclcpp) client puts
/// the GUID of its reply reader into each request. A fresh client may call
/// as soon as it has discovered our request reader, before we have
/// discovered its reply reader; a response written then goes to no one and
/// the client waits forever. So before the first response to a client we
/// wait, up to [`ReplyGate::MAX_WAIT`], until its reader is known. Clients
/// seen once are remembered, so later calls pay nothing.
#[derive(Clone)]
pub struct ReplyGate {
    context: Context,
    ready: Rc<RefCell<HashSet<Gid>>>,
}

impl ReplyGate {
    /// Longest wait for a client's reply reader before answering anyway.
    pub const MAX_WAIT: Duration = Duration::from_secs(2);
    /// Extra time after discovery, for the writer to add the new reader.
    const SETTLE: Duration = Duration::from_millis(3);

    /// A gate over the participant of `context`.
    pub fn new(context: &Context) -> Self {
        Self {
            context: context.clone(),
            ready: Rc::new(RefCell::new(HashSet::new())),
        }
    }

    fn discovered(&self, reader: Gid) -> bool {
        self.context
            .domain_participant()
            .discovered_readers()
            .iter()
            .any(|r| Gid::from(r.reader_proxy.remote_reader_guid) == reader)
    }

    /// Whether a GUID names a reader: RTPS entity kinds 0x04 and 0x07 (user
    /// readers with and without key) in the last byte of the 16-byte GUID.
    fn is_reader(gid: Gid) -> bool {
        matches!(gid.to_bytes16()[15], 0x04 | 0x07)
    }

    /// Whether a response to `id` can go out at once (no wait needed).
    pub fn is_ready(&self, id: RmwRequestId) -> bool {
        !Self::is_reader(id.writer_gid) || self.ready.borrow().contains(&id.writer_gid)
    }

    /// Waits until the reply reader of the request `id` is discovered.
    /// Returns how long it waited.
    ///
    /// Only clients that name their reply reader (Fast DDS, i.e. rclpy and
    /// rclcpp) can be waited for; others (ros2-client names its request
    /// writer) are answered at once.
    pub async fn wait(&self, id: RmwRequestId) -> Duration {
        let reader = id.writer_gid;
        if !Self::is_reader(reader) || self.ready.borrow().contains(&reader) {
            return Duration::ZERO;
        }
        let start = Instant::now();
        let mut waited = false;
        while !self.discovered(reader) {
            if start.elapsed() >= Self::MAX_WAIT {
                log::warn!(
                    "reply reader {reader:?} not discovered after {:?}; answering anyway",
                    Self::MAX_WAIT
                );
                return start.elapsed();
            }
            waited = true;
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        if waited {
            tokio::time::sleep(Self::SETTLE).await;
        }
        self.ready.borrow_mut().insert(reader);
        start.elapsed()
    }
}

/// Whether the `count`th event of a kind is logged: the first ten, then
/// every thousandth, so a flood of bad input costs a few log lines a second
/// while its counters (in /diagnostics) stay exact.
pub fn should_log(count: u64) -> bool {
    count <= 10 || count.is_multiple_of(1000)
}

/// Counts refused requests by kind and says which to log ([`should_log`]).
#[derive(Debug, Default)]
pub struct RefusalLog {
    counts: RefCell<std::collections::HashMap<&'static str, u64>>,
}

impl RefusalLog {
    /// Counts one refusal of `kind`; its number when this one is to be logged.
    pub fn note(&self, kind: &'static str) -> Option<u64> {
        let mut counts = self.counts.borrow_mut();
        let n = counts.entry(kind).or_default();
        *n += 1;
        should_log(*n).then_some(*n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_logged_ten_times_then_every_thousandth_per_kind() {
        let log = RefusalLog::default();
        let logged: Vec<u64> = (0..5000).filter_map(|_| log.note("bad_extents")).collect();
        let mut expected: Vec<u64> = (1..=10).collect();
        expected.extend([1000, 2000, 3000, 4000, 5000]);
        assert_eq!(logged, expected);
        // Another kind has its own count.
        assert_eq!(log.note("unknown_orientation"), Some(1));
    }
}
