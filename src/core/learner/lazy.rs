//! The learner's tree, built from its snapshot when something first reads it.
//!
//! The paper's schedule (§4) fixes which store a tree is built from: the
//! one after every `rebuild_every`-th observation. When that tree is built
//! does not change it, so the schedule only takes the snapshot, and the tree
//! is built the first time it is read. A replay that reads the tree once
//! builds one tree instead of one per schedule point, and under the improved
//! variant, whose answers come from the live store, only plots and
//! inspection build one at all.

use std::sync::OnceLock;

use crate::core::darling::DarlingTree;
use crate::core::forgetting::StoreSnapshot;
use crate::core::params::LearnerValidParams;

/// The last tree due: built, or its snapshot waiting to be built.
#[derive(Debug, Clone, Default)]
pub(super) struct LazyTree {
    /// The snapshot and the parameters in force when it was taken (the
    /// labels are those of that moment, as if built then).
    pending: Option<Box<(StoreSnapshot, LearnerValidParams)>>,
    built: OnceLock<DarlingTree>,
}

impl LazyTree {
    /// The tree over the store of `snapshot` is due; it is built when first read.
    pub(super) fn defer(&mut self, snapshot: StoreSnapshot, params: LearnerValidParams) {
        self.built = OnceLock::new();
        self.pending = Some(Box::new((snapshot, params)));
    }

    /// A tree built elsewhere replaces whatever was due.
    pub(super) fn install(&mut self, tree: DarlingTree) {
        self.pending = None;
        self.built = OnceLock::from(tree);
    }

    /// The last tree due, built now if it was not yet; `None` before any.
    pub(super) fn get(&self) -> Option<&DarlingTree> {
        if let Some(tree) = self.built.get() {
            return Some(tree);
        }
        let (snapshot, params) = self.pending.as_deref()?;
        Some(
            self.built
                .get_or_init(|| DarlingTree::build(&snapshot.training_set(), params)),
        )
    }
}
