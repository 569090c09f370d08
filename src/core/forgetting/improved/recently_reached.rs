//! The part of the store that new evidence currently reaches: the improved
//! variant's neighbourhood size.
//!
//! The paper sets m = β·N over the whole store N. When the robot stops
//! sampling one region and starts on another, the old region still counts
//! in N, so m is far too large for the new region: its exemplars decay each
//! other m at a time and it never holds more than a few dozen (a starved,
//! coarse map), however long it is sampled. The improved variant counts only
//! the exemplars some observation reached — decayed or inserted — within the
//! last ⌈3/β⌉ observations: under stationary sampling every exemplar is
//! reached at rate β per observation, so about e⁻³ ≈ 5 % of them are missed
//! and m is close to the paper's; after a sampling shift m follows the
//! newly sampled region alone, which then fills to the paper's asymptote
//! (fig. 8) on its own, while the old region is neither counted nor touched.

use std::collections::VecDeque;

use crate::core::ImprovedRules;

const NEVER: u64 = u64::MAX;

/// Observations an exemplar stays counted after it was last reached,
/// ⌈`reached_window`/β⌉ (default 3).
pub fn window(rules: &ImprovedRules, beta: f64) -> u64 {
    ImprovedRules::per_beta(rules.reached_window(), beta) as u64
}

/// Per-slot time of last reach and the count of slots reached within the window.
#[derive(Debug, Clone, Default)]
pub(crate) struct RecentlyReached {
    last: Vec<u64>,
    events: VecDeque<(u64, u32)>,
    count: usize,
    now: u64,
}

impl RecentlyReached {
    /// Exemplars reached within the window.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// Starts the next observation: forgets reaches older than `window`.
    pub(crate) fn advance(&mut self, window: u64) {
        self.now += 1;
        while let Some(&(time, slot)) = self.events.front() {
            if time + window > self.now {
                break;
            }
            self.events.pop_front();
            if self.last[slot as usize] == time {
                self.last[slot as usize] = NEVER;
                self.count -= 1;
            }
        }
    }

    /// Records that the current observation reached `slot` (decayed or stored it).
    pub(crate) fn reach(&mut self, slot: u32) {
        let s = slot as usize;
        if s >= self.last.len() {
            self.last.resize(s + 1, NEVER);
        }
        if self.last[s] == NEVER {
            self.count += 1;
        }
        if self.last[s] != self.now {
            self.last[s] = self.now;
            self.events.push_back((self.now, slot));
        }
    }

    /// The clock (observations started) and, per slot of a store with
    /// `slots` slots, the observation that last reached it, if that is
    /// still counted: everything that decides this state's future (see
    /// [`Self::from_parts`]).
    pub(crate) fn to_parts(&self, slots: usize) -> (u64, Vec<Option<u64>>) {
        let reached = (0..slots)
            .map(|s| self.last.get(s).copied().filter(|&t| t != NEVER))
            .collect();
        (self.now, reached)
    }

    /// The state [`Self::to_parts`] describes. The queue of reaches is
    /// rebuilt in time order from the counted slots only: an entry whose
    /// slot was reached again later, or deleted, never changes anything
    /// when it expires, and reaches of one time expire together, so their
    /// order does not matter. The caller checks `reached` (see
    /// `forgetting::parts`): every time at most `now`, and below `NEVER`.
    pub(crate) fn from_parts(now: u64, reached: &[Option<u64>]) -> Self {
        let last: Vec<u64> = reached.iter().map(|t| t.unwrap_or(NEVER)).collect();
        let mut events: Vec<(u64, u32)> = reached
            .iter()
            .enumerate()
            .filter_map(|(slot, t)| t.map(|t| (t, slot as u32)))
            .collect();
        events.sort_unstable();
        Self {
            count: events.len(),
            events: events.into(),
            last,
            now,
        }
    }

    /// Records that `slot` was deleted.
    pub(crate) fn remove(&mut self, slot: u32) {
        let s = slot as usize;
        if self.last[s] != NEVER {
            self.last[s] = NEVER;
            self.count -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_slot_once_until_its_window_ends() {
        let mut r = RecentlyReached::default();
        r.advance(2);
        r.reach(0);
        r.reach(1);
        r.reach(1);
        assert_eq!(r.count(), 2);
        r.advance(2);
        r.reach(1);
        assert_eq!(r.count(), 2);
        r.advance(2); // slot 0 last reached 2 observations ago: expired
        assert_eq!(r.count(), 1);
        r.remove(1);
        assert_eq!(r.count(), 0);
        r.advance(2);
        r.advance(2);
        assert_eq!(r.count(), 0);
    }

    #[test]
    fn a_state_rebuilt_from_its_parts_continues_alike() {
        let mut a = RecentlyReached::default();
        let script: [&[u32]; 6] = [&[0, 1], &[2], &[1, 3], &[0], &[4, 2], &[3]];
        for slots in script {
            a.advance(3);
            for &s in slots {
                a.reach(s);
            }
        }
        a.remove(4);
        let (now, reached) = a.to_parts(6);
        assert_eq!(now, 6);
        assert_eq!(reached, vec![Some(4), None, Some(5), Some(6), None, None]);
        let mut b = RecentlyReached::from_parts(now, &reached);
        assert_eq!(b.count(), a.count());
        for step in 0..5 {
            a.advance(3);
            b.advance(3);
            if step == 1 {
                a.reach(5);
                b.reach(5);
            }
            assert_eq!(
                (b.count(), b.to_parts(6)),
                (a.count(), a.to_parts(6)),
                "step {step}"
            );
        }
    }

    #[test]
    fn a_slot_deleted_and_reused_in_one_observation_counts_once() {
        let mut r = RecentlyReached::default();
        r.advance(1);
        r.reach(0);
        r.remove(0);
        r.reach(0);
        assert_eq!(r.count(), 1);
        r.advance(1);
        assert_eq!(r.count(), 0);
    }
}
