//! One DARLING learner: a forgetting-filtered store plus its last built tree.
//!
//! The store forgets by the paper's rules ([`ExemplarStore`]); the improved
//! variant's rules and their state are [`ImprovedForgetting`], which the
//! learner holds beside the store. [`Learner::observe`] is the one place
//! that chooses between them, per observation, by the variant in force.
//!
//! The schedule is the paper's (§4): every observation is forgotten around
//! and inserted at once; the tree is rebuilt every `rebuild_every`
//! observations, and the paper variant's predictions use the last tree
//! built. Which store a tree is built from is fixed by that schedule, but it
//! is built only when first read (module `lazy`). The improved variant answers from the live store instead
//! ([`live`]); its tree only shows the regions (plots, inspection). An adapter that
//! must not block (the ROS node) takes [`Learner::take_training_set`],
//! builds the tree elsewhere, and hands it back with [`Learner::install_tree`]
//! while the old tree keeps answering.

mod boundary;
mod lazy;
pub mod live;
mod parts;

use lazy::LazyTree;

use super::darling::{DarlingTree, Prediction};
use super::error::CoreError;
use super::exemplar::{Exemplar, TrainingSet, check_point};
use super::forgetting::improved::ImprovedForgetting;
use super::forgetting::{ExemplarStore, Forgotten, StoreParts};
use super::params::{LearnerValidParams, Variant};

/// What one observation did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Observed {
    /// Id given to the new exemplar.
    pub id: u64,
    /// Decays and deletions it caused.
    pub forgotten: Forgotten,
    /// Whether `rebuild_every` observations have arrived since the last snapshot.
    pub rebuild_due: bool,
}

/// A DARLING learner over a fixed number of attributes.
#[derive(Debug, Clone)]
pub struct Learner {
    params: LearnerValidParams,
    store: ExemplarStore,
    /// The improved variant's state, followed under either variant (see
    /// [`ImprovedForgetting`]: a switch of variant continues exactly).
    improved: ImprovedForgetting,
    tree: LazyTree,
    since_snapshot: usize,
    observations: u64,
}

impl Learner {
    /// A learner over `dims` attributes (at least one).
    pub fn new(dims: usize, params: LearnerValidParams) -> Result<Self, CoreError> {
        if dims == 0 {
            return Err(CoreError::NoAttributes);
        }
        Ok(Self {
            params,
            store: ExemplarStore::new(dims),
            improved: ImprovedForgetting::default(),
            tree: LazyTree::default(),
            since_snapshot: 0,
            observations: 0,
        })
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.store.dims()
    }

    /// The parameters in force.
    pub fn params(&self) -> &LearnerValidParams {
        &self.params
    }

    /// Replaces the parameters. Forgetting uses them from the next
    /// observation; the labels change at the next rebuild.
    pub fn set_params(&mut self, params: LearnerValidParams) {
        self.params = params;
    }

    /// Forgets around the observation and stores it; never rebuilds.
    pub fn observe(&mut self, location: &[f64], success: bool) -> Result<Observed, CoreError> {
        let (store, params) = (&mut self.store, &self.params);
        let (id, forgotten) = match params.variant() {
            Variant::Paper => self.improved.observe_paper(store, location, success, params)?,
            Variant::Improved => self.improved.observe(store, location, success, params)?,
        };
        self.observations += 1;
        self.since_snapshot += 1;
        Ok(Observed {
            id,
            forgotten,
            rebuild_due: self.since_snapshot >= self.params.rebuild_every().get(),
        })
    }

    /// [`observe`](Self::observe), then, when a rebuild is due, takes the
    /// snapshot the next tree is built from; the tree is built when first
    /// read ([`Learner::tree`], the paper variant's predictions).
    pub fn observe_and_rebuild(&mut self, location: &[f64], success: bool) -> Result<Observed, CoreError> {
        let observed = self.observe(location, success)?;
        if observed.rebuild_due {
            self.since_snapshot = 0;
            let snapshot = self.store.snapshot(self.improved.episode_start());
            self.tree.defer(snapshot, self.params.clone());
        }
        Ok(observed)
    }

    /// Builds a tree over the current store now and uses it from now on.
    pub fn rebuild(&mut self) {
        let set = self.take_training_set();
        self.install_tree(DarlingTree::build(&set, &self.params));
    }

    /// A snapshot of the store for building a tree elsewhere; restarts the
    /// count towards the next rebuild.
    pub fn take_training_set(&mut self) -> TrainingSet {
        self.since_snapshot = 0;
        self.training_set()
    }

    /// The set the next tree would be built from: the stored exemplars and,
    /// during a change episode, those stored since it began
    /// ([`TrainingSet::since_change`]).
    pub fn training_set(&self) -> TrainingSet {
        self.store.training_set_since(self.improved.episode_start())
    }

    /// Installs a tree built from an earlier snapshot.
    pub fn install_tree(&mut self, tree: DarlingTree) {
        self.tree.install(tree);
    }

    /// The paper variant predicts with the last built tree (nothing is
    /// feasible before the first); the improved variant answers from the
    /// live store ([`live`]), so its answer reflects every observation
    /// learned before it, rebuilt or not.
    pub fn predict(&self, query: &[f64]) -> Result<Prediction<'_>, CoreError> {
        check_point(query, self.dims())?;
        if self.params.variant() == Variant::Improved {
            return Ok(live::answer(self, query));
        }
        Ok(match self.tree.get() {
            Some(tree) => tree.predict_checked(query),
            None => Prediction::NO_TREE,
        })
    }

    /// The last tree due, if any (built now if it was not yet).
    pub fn tree(&self) -> Option<&DarlingTree> {
        self.tree.get()
    }

    /// Number of stored exemplars.
    pub fn len(&self) -> usize {
        self.store.len()
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.store.is_empty()
    }

    /// Observations accepted so far.
    pub fn observations(&self) -> u64 {
        self.observations
    }

    /// The stored exemplars, with weights.
    pub fn exemplars(&self) -> impl Iterator<Item = Exemplar<'_>> {
        self.store.iter()
    }

    /// The store itself (neighbour queries, inspection).
    pub fn store(&self) -> &ExemplarStore {
        &self.store
    }

    /// The store and the improved state beside it, as saved (see [`StoreParts`]).
    pub fn store_parts(&self) -> StoreParts {
        StoreParts::of(&self.store, &self.improved)
    }
}
