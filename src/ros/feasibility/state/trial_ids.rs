//! Trial ids seen per source: what makes a resent outcome count once.

use std::collections::{BTreeMap, BTreeSet};

use crate::persist::snapshot;

/// Remembers the trial ids seen per source, in bounded memory.
///
/// Ids are kept exactly up to [`TrialIds::WINDOW`] per source; beyond that
/// the smallest are dropped and any id at or below the largest dropped one
/// counts as a duplicate (robots number trials upwards, so such an id is a
/// replay of an old trial).
///
/// Ids admitted but not yet committed are held apart (`reserved`): only a
/// commit moves an id into the window and trims it, so `seen` and `floor`
/// are always those a replay of the committed journal builds, and a
/// snapshot taken while outcomes wait for their commit is exact.
#[derive(Debug, Default)]
pub(super) struct TrialIds {
    seen: IdRuns,
    floor: Option<u64>,
    reserved: BTreeSet<u64>,
}

impl TrialIds {
    pub(super) const WINDOW: usize = 100_000;

    /// Reserves `id` for an outcome awaiting its commit; false for a duplicate.
    pub(super) fn reserve(&mut self, id: u64) -> bool {
        if self.floor.is_some_and(|f| id <= f) || self.seen.contains(&id) {
            return false;
        }
        self.reserved.insert(id)
    }

    /// Records a committed `id`: into the window, which is trimmed. An id the
    /// window passed while it waited (other, larger ids committed first)
    /// stays below the floor, where it counts as seen already. False if the
    /// window holds it already (a journal holding it twice).
    pub(super) fn commit(&mut self, id: u64) -> bool {
        self.reserved.remove(&id);
        if self.floor.is_some_and(|f| id <= f) {
            return true;
        }
        if !self.seen.insert(id) {
            return false;
        }
        while self.seen.len() > Self::WINDOW {
            self.floor = self.seen.pop_first();
        }
        true
    }

    /// The ids of a snapshot: `floor` and the runs above it, well formed
    /// ([`snapshot::check_runs`]), at most a window's worth.
    pub(super) fn restore(floor: Option<u64>, runs: &[(u64, u64)]) -> Result<Self, String> {
        snapshot::check_runs(runs)?;
        if let (Some(f), Some(&(first, _))) = (floor, runs.first())
            && first <= f
        {
            return Err(format!("trial id {first} is at or below the floor {f}"));
        }
        let mut ids = Self {
            floor,
            ..Self::default()
        };
        for &(first, last) in runs {
            let count = usize::try_from(last - first)
                .ok()
                .and_then(|c| c.checked_add(1))
                .filter(|&c| c <= Self::WINDOW - ids.seen.len())
                .ok_or_else(|| {
                    format!(
                        "the run {first}..={last} overfills the window of {}",
                        Self::WINDOW
                    )
                })?;
            ids.seen.push_run(first, last, count);
        }
        Ok(ids)
    }

    /// The id at or below which every id counts as seen, once the window
    /// has dropped some.
    pub(super) fn floor(&self) -> Option<u64> {
        self.floor
    }

    /// The window's ids as runs `(first, last)`, ascending.
    pub(super) fn runs(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.seen.runs()
    }

    /// Ids committed (in the window or below its floor).
    pub(super) fn has_committed(&self) -> bool {
        self.floor.is_some() || !self.seen.is_empty()
    }
}

/// A set of ids held as runs of consecutive ids, because that is what robots
/// send: a source numbering 1, 2, 3, ... costs one entry instead of one per
/// id. A set of single ids costs roughly 15 bytes per id, so the node grew by
/// some 3 MB while two robots filled their windows in `scripts/soak.sh` (an
/// estimate from the set's layout, not measured alone). Scattered ids cost
/// one entry each, as before.
#[derive(Debug, Default, Clone, PartialEq)]
struct IdRuns {
    /// Disjoint, non-adjacent runs: first id → last id.
    runs: BTreeMap<u64, u64>,
    /// Ids in `runs`.
    len: usize,
}

impl IdRuns {
    fn contains(&self, id: &u64) -> bool {
        self.runs
            .range(..=*id)
            .next_back()
            .is_some_and(|(_, &last)| *id <= last)
    }

    /// Adds `id`; false if it was there.
    fn insert(&mut self, id: u64) -> bool {
        if self.contains(&id) {
            return false;
        }
        let before = self
            .runs
            .range(..id)
            .next_back()
            .filter(|&(_, &last)| last + 1 == id)
            .map(|(&first, _)| first);
        let after = id
            .checked_add(1)
            .and_then(|next| self.runs.get(&next).map(|&last| (next, last)));
        match (before, after) {
            (Some(first), Some((next, last))) => {
                self.runs.remove(&next);
                self.runs.insert(first, last);
            }
            (Some(first), None) => {
                self.runs.insert(first, id);
            }
            (None, Some((next, last))) => {
                self.runs.remove(&next);
                self.runs.insert(id, last);
            }
            (None, None) => {
                self.runs.insert(id, id);
            }
        }
        self.len += 1;
        true
    }

    /// Removes and returns the smallest id.
    fn pop_first(&mut self) -> Option<u64> {
        let (first, last) = self.runs.pop_first()?;
        if first < last {
            self.runs.insert(first + 1, last);
        }
        self.len -= 1;
        Some(first)
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Every id, ascending.
    #[cfg(test)]
    fn iter(&self) -> impl Iterator<Item = u64> + '_ {
        self.runs.iter().flat_map(|(&first, &last)| first..=last)
    }

    /// The runs `(first, last)`, ascending.
    fn runs(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.runs.iter().map(|(&first, &last)| (first, last))
    }

    /// Appends the run `first..=last` of `count` ids, which lies above every
    /// run held and is not adjacent to the last (the caller checked).
    fn push_run(&mut self, first: u64, last: u64, count: usize) {
        self.runs.insert(first, last);
        self.len += count;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_runs_behave_as_a_set() {
        // Against the plain set they replace: runs, scattered ids, repeats,
        // and the smallest ids dropped as a window does.
        let mut runs = IdRuns::default();
        let mut set = BTreeSet::new();
        let mut x: u64 = 12345;
        let mut next = 0u64;
        for i in 0..150_000u64 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let id = match x >> 61 {
                0 => next.saturating_sub(x >> 50 & 1023),
                1 => (x >> 20) % (next + 1000),
                _ => {
                    next += 1 + u64::from(i % 97 == 0);
                    next
                }
            };
            assert_eq!(runs.contains(&id), set.contains(&id), "id {id} at step {i}");
            assert_eq!(runs.insert(id), set.insert(id), "id {id} at step {i}");
            while set.len() > 20_000 {
                assert_eq!(runs.pop_first(), set.pop_first());
            }
            assert_eq!((runs.len(), runs.is_empty()), (set.len(), set.is_empty()));
        }
        assert!(runs.iter().eq(set.iter().copied()));
        assert!(runs.runs.len() < set.len() / 2, "{} runs", runs.runs.len());
        let mut back = IdRuns::default();
        for id in runs.iter() {
            back.insert(id);
        }
        assert_eq!(back, runs);
    }

    #[test]
    fn trial_ids_restore_from_their_runs_and_refuse_impossible_ones() {
        let mut ids = TrialIds::default();
        for id in (1..=150_000u64).filter(|id| id % 1000 != 0) {
            ids.reserve(id);
            ids.commit(id);
        }
        let runs: Vec<(u64, u64)> = ids.seen.runs().collect();
        let back = TrialIds::restore(ids.floor, &runs).expect("a window's runs");
        assert_eq!((back.floor, &back.seen), (ids.floor, &ids.seen));
        assert_eq!(back.seen.len(), TrialIds::WINDOW);
        let floor = ids.floor;
        for (floor, runs) in [
            (floor, vec![(1, 5)]),
            (None, vec![(5, 9), (10, 12)]),
            (None, vec![(5, 9), (2, 3)]),
            (None, vec![(9, 5)]),
            (None, vec![(0, TrialIds::WINDOW as u64)]),
            (None, vec![(0, u64::MAX)]),
            (Some(u64::MAX), vec![(0, 0)]),
        ] {
            assert!(TrialIds::restore(floor, &runs).is_err(), "{floor:?} {runs:?}");
        }
    }
}
