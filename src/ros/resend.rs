//! A publisher's history of recent outcomes, re-sent whenever a new
//! subscriber matches, so a learner that restarts (after a crash,
//! with the outcomes it had received but not committed lost) gets them
//! again. The learner drops what it already has (same source and trial id),
//! so re-sending is always safe.

use std::collections::VecDeque;
use std::time::Duration;

use std::cell::Cell;
use std::rc::Rc;

use ros2_client::WriteError;
use ros2_client::{EntityKind, GraphEvent, Node, NodeEvent, Publisher};
use serde::Serialize;

/// Tries to publish for about a second while the writer's queue is full
/// (a reliable reader that stopped acknowledging, e.g. a learner killed a
/// moment ago), instead of dropping the message at the first refusal.
pub async fn publish_patiently<M: Serialize + std::fmt::Debug>(
    publisher: &Publisher<M>,
    message: M,
) -> Result<(), String> {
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

/// The last `depth` messages.
#[derive(Debug)]
pub struct ResendHistory<M> {
    kept: VecDeque<M>,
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
        self.kept.push_back(m.clone());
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
