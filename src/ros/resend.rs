//! A publisher's history of recent outcomes, re-sent when a reader may have
//! missed some: a learner that restarts (after a crash, with the outcomes it
//! had received but not committed lost) gets them again. The learner drops
//! what it already has (same source and trial id), so re-sending is safe;
//! [`MissedTrials`] keeps it to the trials a restarted reader may have missed,
//! so a reader that just joins (`ros2 topic echo`) or graph activity on other
//! topics re-sends nothing.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use std::cell::Cell;
use std::rc::Rc;

use ros2_client::WriteError;
use ros2_client::{EntityKind, GraphEvent, Node, NodeEvent, Publisher};
use serde::Serialize;

/// Why [`publish_patiently`] gave up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PublishError {
    /// The writer's queue stayed full for the whole wait: a reliable reader
    /// has not acknowledged (it pushes back, or it died and its lease has
    /// not yet run out). Trying again later is right.
    StillBlocked,
    /// The writer failed in another way (its DDS participant is gone, the
    /// message did not serialize): trying again will not help.
    Failed(String),
}

impl std::fmt::Display for PublishError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StillBlocked => write!(f, "the writer stayed blocked for about a second"),
            Self::Failed(e) => write!(f, "{e}"),
        }
    }
}

/// Tries to publish for about a second while the writer's queue is full
/// (a reliable reader that stopped acknowledging, e.g. a learner killed a
/// moment ago), instead of dropping the message at the first refusal.
pub async fn publish_patiently<M: Serialize + std::fmt::Debug>(
    publisher: &Publisher<M>,
    message: M,
) -> Result<(), PublishError> {
    let mut message = message;
    for _ in 0..100 {
        match publisher.async_publish(message).await {
            Ok(()) => return Ok(()),
            Err(WriteError::WouldBlock { data }) => {
                message = data;
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
            Err(e) => return Err(PublishError::Failed(format!("{e:?}"))),
        }
    }
    Err(PublishError::StillBlocked)
}

/// The last `depth` messages, each with when it was recorded.
#[derive(Debug)]
pub struct ResendHistory<M> {
    kept: VecDeque<(Instant, M)>,
    depth: usize,
}

impl<M: Clone> ResendHistory<M> {
    /// Keeps up to `depth` messages (0 keeps none).
    pub fn new(depth: usize) -> Self {
        Self {
            kept: VecDeque::with_capacity(depth.min(1 << 16)),
            depth,
        }
    }

    /// Remembers a published message, forgetting the oldest beyond `depth`.
    pub fn record(&mut self, m: &M) {
        if self.depth == 0 {
            return;
        }
        if self.kept.len() == self.depth {
            self.kept.pop_front();
        }
        self.kept.push_back((Instant::now(), m.clone()));
    }

    /// Every kept message, oldest first.
    pub fn all(&self) -> Vec<M> {
        self.kept.iter().map(|(_, m)| m.clone()).collect()
    }

    /// The kept messages recorded at or after `t`, oldest first.
    pub fn since(&self, t: Instant) -> Vec<M> {
        let first = self.kept.partition_point(|(at, _)| *at < t);
        self.kept.iter().skip(first).map(|(_, m)| m.clone()).collect()
    }

    /// Number of kept messages.
    pub fn len(&self) -> usize {
        self.kept.len()
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }
}

/// How long a reader that died without leaving (`kill -9`) may stay matched
/// before its participant's lease ends and the writer notices: the trials
/// published in that time may have reached a dead process. RustDDS and Fast
/// DDS participants announce leases of 10 to 20 s.
pub const LEASE_BOUND: Duration = Duration::from_secs(20);

/// Follows the set of readers matched to one writer and says when, and from
/// which moment on, its history must be re-sent.
///
/// A reader can only have missed trials when some matched reader was lost:
/// it may have died up to [`LEASE_BOUND`] before the loss was noticed, with
/// trials received but not committed, and its replacement matches before or
/// after that. So when a reader is lost, the trials published since
/// `loss − LEASE_BOUND` are owed: re-sent at once if a reader arrived within
/// that window (the replacement came first), else to the next reader that
/// matches. A reader that arrives while nothing is owed (a new listener) gets
/// nothing re-sent: it hears the trials from then on.
#[derive(Debug)]
pub struct MissedTrials<R> {
    /// Matched readers and when each arrived.
    known: BTreeMap<R, Instant>,
    owed_since: Option<Instant>,
}

impl<R: Ord + Clone> Default for MissedTrials<R> {
    fn default() -> Self {
        Self {
            known: BTreeMap::new(),
            owed_since: None,
        }
    }
}

impl<R: Ord + Clone> MissedTrials<R> {
    /// Takes the readers matched at `now`; returns `Some(t)` when the trials
    /// published since `t` must be re-sent now.
    pub fn update(&mut self, matched: &[R], now: Instant) -> Option<Instant> {
        let window_start = now.checked_sub(LEASE_BOUND).unwrap_or(now);
        let lost: Vec<Instant> = self
            .known
            .iter()
            .filter(|(r, _)| !matched.contains(r))
            .map(|(_, t)| *t)
            .collect();
        self.known.retain(|r, _| matched.contains(r));
        let mut arrived = false;
        for r in matched {
            if !self.known.contains_key(r) {
                self.known.insert(r.clone(), now);
                arrived = true;
            }
        }
        if !lost.is_empty() {
            self.owed_since = Some(self.owed_since.map_or(window_start, |t| t.min(window_start)));
        }
        // A replacement: a reader still matched that arrived after a lost one
        // did, within the lease window (it came before the loss was noticed).
        let replaced = lost.iter().any(|gone| {
            self.known
                .values()
                .any(|came| came > gone && *came >= window_start)
        });
        if (arrived || replaced) && self.owed_since.is_some() {
            self.owed_since.take()
        } else {
            None
        }
    }
}

/// Raises the returned flag whenever a remote reader matches one of
/// `node`'s writers — a learner (re)started — so the caller re-sends its
/// history. Matching events carry the reader's GUID, so a restart is seen
/// even when a dead reader's lease ends at the same moment (a count of
/// matched readers would not change). Needs the node's spinner running;
/// call inside a `LocalSet`.
pub fn watch_new_readers(node: &Node) -> Option<Rc<Cell<bool>>> {
    let events = node.status_receiver()?;
    let flag = Rc::new(Cell::new(false));
    let raised = Rc::clone(&flag);
    tokio::task::spawn_local(async move {
        while let Ok(event) = events.recv().await {
            if let NodeEvent::Graph(GraphEvent::EntityDeclared(e)) = event
                && e.kind == EntityKind::Subscription
            {
                raised.set(true);
            }
        }
    });
    Some(flag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_lost_reader_makes_trials_owed() {
        let t0 = Instant::now() + Duration::from_secs(100);
        let at = |s: u64| t0 + Duration::from_secs(s);
        let mut m = MissedTrials::default();
        assert_eq!(m.update(&[1], at(0)), None, "the first learner");
        assert_eq!(m.update(&[1, 2], at(1)), None, "a listener joins");
        assert_eq!(
            m.update(&[1], at(2)),
            None,
            "a listener leaves, nobody to re-send to"
        );
        assert_eq!(
            m.update(&[1, 3], at(3)),
            Some(at(2) - LEASE_BOUND),
            "the next reader gets what the lost one may have missed"
        );
        assert_eq!(m.update(&[1, 3], at(4)), None, "owed once");
        assert_eq!(m.update(&[1, 3, 4], at(30)), None, "replacement of a dead reader");
        assert_eq!(
            m.update(&[3, 4], at(40)),
            Some(at(40) - LEASE_BOUND),
            "the dead reader's lease ends after its replacement matched"
        );
        assert_eq!(m.update(&[3, 4], at(41)), None);
    }

    #[test]
    fn since_returns_the_tail() {
        let mut h = ResendHistory::new(10);
        h.record(&1);
        let mid = Instant::now();
        std::thread::sleep(Duration::from_millis(2));
        h.record(&2);
        assert_eq!(h.since(mid), vec![2]);
        assert_eq!(h.since(mid - Duration::from_secs(1)), vec![1, 2]);
    }

    #[test]
    fn keeps_the_newest() {
        let mut h = ResendHistory::new(3);
        assert!(h.is_empty());
        for i in 0..5 {
            h.record(&i);
        }
        assert_eq!(h.all(), vec![2, 3, 4]);
        let mut none = ResendHistory::new(0);
        none.record(&1);
        assert!(none.is_empty());
    }
}
