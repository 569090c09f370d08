//! A publisher's history of recent outcomes, re-sent whenever the set of
//! matched subscribers changes, so a learner that restarts (after a crash,
//! with the outcomes it had received but not committed lost) gets them
//! again. The learner drops what it already has (same source and trial id),
//! so re-sending is always safe.

use std::collections::VecDeque;
use std::time::Duration;

use ros2_client::Publisher;
use ros2_client::WriteError;
use serde::Serialize;

/// Tries to publish for about a second while the writer's queue is full
/// (a reliable reader that stopped acknowledging, e.g. a learner killed a
/// moment ago), instead of dropping the message at the first refusal.
pub async fn publish_patiently<M: Serialize + std::fmt::Debug>(publisher: &Publisher<M>, message: M) -> Result<(), String> {
    let mut message = message;
    for _ in 0..100 {
        match publisher.async_publish(message).await {
            Ok(()) => return Ok(()),
            Err(WriteError::WouldBlock { data }) => {
                message = data;
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
            Err(e) => return Err(format!("{e:?}")),
        }
    }
    Err("the writer stayed blocked for 1 s".into())
}

/// The last `depth` messages and the subscriber count last seen.
#[derive(Debug)]
pub struct ResendHistory<M> {
    kept: VecDeque<M>,
    depth: usize,
    subscribers: usize,
}

impl<M: Clone> ResendHistory<M> {
    /// Keeps up to `depth` messages (0 keeps none).
    pub fn new(depth: usize) -> Self {
        Self {
            kept: VecDeque::with_capacity(depth.min(1 << 16)),
            depth,
            subscribers: 0,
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
        self.kept.push_back(m.clone());
    }

    /// Messages to publish again, oldest first, when the matched-subscriber
    /// count changed since the last call (a new learner appeared, or an old
    /// one was found gone while a new one may have taken its place).
    pub fn on_subscribers(&mut self, count: usize) -> Option<Vec<M>> {
        let changed = count != self.subscribers;
        self.subscribers = count;
        (changed && count > 0 && !self.kept.is_empty()).then(|| self.all())
    }

    /// Every kept message, oldest first.
    pub fn all(&self) -> Vec<M> {
        self.kept.iter().cloned().collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_and_resends_on_a_change() {
        let mut h = ResendHistory::new(3);
        assert_eq!(h.on_subscribers(1), None);
        for i in 0..5 {
            h.record(&i);
        }
        assert_eq!(h.on_subscribers(1), None);
        assert_eq!(h.on_subscribers(2), Some(vec![2, 3, 4]));
        assert_eq!(h.on_subscribers(2), None);
        assert_eq!(h.on_subscribers(1), Some(vec![2, 3, 4]));
        assert_eq!(h.on_subscribers(0), None);
    }
}
