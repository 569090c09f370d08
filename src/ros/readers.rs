//! Which of a node's writers have a matched remote reader, so that a node
//! can skip publishing what nobody receives.
//!
//! Why this matters: RustDDS 0.15 trims a reliable writer's history to its
//! KeepLast depth only below the point every matched reader acknowledged;
//! with no reader matched that point is 0, so every sample is kept up to its
//! backstop of 8192 samples per writer, whatever the depth. The feasibility
//! node's nine latched map images (76.8 kB each at 160 × 160), one per tree
//! rebuild, grew its RSS by about 4 MiB/s in the soak test that way
//! (`scripts/soak.sh`; heaptrack after 15 s: 74 of the 77 MB peak heap held
//! by `Image` serialisation). A volatile sample that
//! no reader matches reaches no one anyway, and a latched one is published
//! as soon as a reader appears, so not publishing then loses nothing.

use std::cell::Cell;
use std::rc::Rc;

use futures::FutureExt;
use ros2_client::{EntityKind, GraphEvent, Node, NodeEvent, Publisher};

/// Graph changes seen since the last [`ReaderWatch::refresh`].
#[derive(Default)]
struct Changes {
    declared: Cell<bool>,
    undeclared: Cell<bool>,
}

/// Tracks, for a set of publishers, whether each has a matched reader.
///
/// The match state is re-read only after a remote subscription appeared or
/// went away (one long-lived graph-event receiver), never polled: each of
/// ros2-client's match queries either registers an event channel that lives
/// until the next graph event or logs an error for a writer that never
/// matched.
pub struct ReaderWatch {
    changes: Rc<Changes>,
}

impl ReaderWatch {
    /// Starts following `node`'s graph events (its spinner must run; call
    /// inside a `LocalSet`). The first [`Self::changes`] checks every writer.
    pub fn new(node: &Node) -> Self {
        let changes = Rc::new(Changes::default());
        changes.declared.set(true);
        if let Some(events) = node.status_receiver() {
            let seen = Rc::clone(&changes);
            tokio::task::spawn_local(async move {
                while let Ok(event) = events.recv().await {
                    match event {
                        NodeEvent::Graph(GraphEvent::EntityDeclared(e))
                            if e.kind == EntityKind::Subscription =>
                        {
                            seen.declared.set(true);
                        }
                        NodeEvent::Graph(GraphEvent::EntityUndeclared(e))
                            if e.kind == EntityKind::Subscription =>
                        {
                            seen.undeclared.set(true);
                        }
                        _ => {}
                    }
                }
            });
        }
        Self { changes }
    }

    /// The graph changes since the last call; apply them to every tracked
    /// publisher with [`GraphChanges::update`].
    pub fn changes(&self) -> GraphChanges {
        GraphChanges {
            declared: self.changes.declared.replace(false),
            undeclared: self.changes.undeclared.replace(false),
        }
    }
}

/// Graph changes taken from a [`ReaderWatch`].
#[derive(Debug, Clone, Copy)]
pub struct GraphChanges {
    declared: bool,
    undeclared: bool,
}

impl GraphChanges {
    /// Updates whether `publisher` (created by `node`) has a matched reader.
    pub fn update<M: serde::Serialize>(self, node: &Node, publisher: &Publisher<M>, has_reader: &mut bool) {
        if !*has_reader && self.declared {
            // Resolves at once when a reader is already matched.
            *has_reader = publisher.wait_for_subscription(node).now_or_never().is_some();
        } else if *has_reader && self.undeclared {
            // This writer matched before, so ros2-client knows it.
            *has_reader = publisher.get_subscription_count(node) > 0;
        }
    }
}
