//! A copy of the store's slots, taken cheaply and turned into a training set later.
//!
//! The learner's schedule takes a snapshot every `rebuild_every`
//! observations, and most are never built into a tree (the tree is built
//! when read, `learner::lazy`). Copying the slot arrays whole, dead slots
//! too, is a few block copies; the compaction into a [`TrainingSet`] is
//! left to the one snapshot that is built.

use super::ExemplarStore;
use crate::core::exemplar::TrainingSet;

/// The store's slots at one moment (see [`ExemplarStore::snapshot`]).
#[derive(Debug, Clone)]
pub(crate) struct StoreSnapshot {
    dims: usize,
    locations: Vec<f64>,
    successes: Vec<bool>,
    alive: Vec<bool>,
    /// Exemplar ids per slot, copied only during a change episode.
    ids: Vec<u64>,
    /// The id from which exemplars count as stored since the change.
    episode_start: Option<u64>,
}

impl ExemplarStore {
    /// The slots as they are now; [`StoreSnapshot::training_set`] gives
    /// exactly what [`ExemplarStore::training_set_since`] gives now with
    /// the same `episode_start`.
    pub(crate) fn snapshot(&self, episode_start: Option<u64>) -> StoreSnapshot {
        StoreSnapshot {
            dims: self.dims,
            locations: self.locations.clone(),
            successes: self.successes.clone(),
            alive: self.alive.clone(),
            ids: if episode_start.is_some() {
                self.ids.clone()
            } else {
                Vec::new()
            },
            episode_start,
        }
    }

    /// Locations and outcomes of the stored exemplars, for building a tree.
    pub fn training_set(&self) -> TrainingSet {
        self.training_set_since(None)
    }

    /// [`Self::training_set`]; with the `start` of a change episode of the
    /// improved variant's alarm ([`super::improved::prequential_alarm::Episode`])
    /// the set also carries the exemplars stored since it began
    /// ([`TrainingSet::since_change`]), when older ones remain beside them.
    pub(crate) fn training_set_since(&self, start: Option<u64>) -> TrainingSet {
        let slots = Slots {
            dims: self.dims,
            locations: &self.locations,
            successes: &self.successes,
            alive: &self.alive,
            ids: &self.ids,
        };
        slots.training_set(self.len(), start)
    }
}

impl StoreSnapshot {
    /// The training set of the store at the time of the snapshot.
    pub(crate) fn training_set(&self) -> TrainingSet {
        let slots = Slots {
            dims: self.dims,
            locations: &self.locations,
            successes: &self.successes,
            alive: &self.alive,
            ids: &self.ids,
        };
        let live = self.alive.iter().filter(|&&a| a).count();
        slots.training_set(live, self.episode_start)
    }
}

/// Slot arrays, the store's own or a snapshot's.
struct Slots<'a> {
    dims: usize,
    locations: &'a [f64],
    successes: &'a [bool],
    alive: &'a [bool],
    ids: &'a [u64],
}

impl Slots<'_> {
    /// The live slots in slot order, `live` of them; with `start`, those of
    /// id `start` on also as the evidence since the change.
    fn training_set(&self, live: usize, start: Option<u64>) -> TrainingSet {
        let mut set = TrainingSet::with_capacity(self.dims, live);
        let mut since = TrainingSet::new(self.dims);
        for slot in (0..self.alive.len()).filter(|&s| self.alive[s]) {
            let location = &self.locations[slot * self.dims..(slot + 1) * self.dims];
            set.push_unchecked(location, self.successes[slot]);
            if start.is_some_and(|start| self.ids[slot] >= start) {
                since.push_unchecked(location, self.successes[slot]);
            }
        }
        if start.is_some() && since.len() < set.len() {
            set.set_since_change(since);
        }
        set
    }
}
