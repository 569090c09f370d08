//! The store's complete slot layout and the improved forgetting's state
//! beside it, so a saved learner continues exactly as the original would:
//! same ids, same weights, same slot reuse, same order of
//! [`ExemplarStore::iter`] and hence the same training sets and trees.

use super::ExemplarStore;
use super::improved::ImprovedForgetting;
use super::improved::prequential_alarm::AlarmParts;
use crate::core::exemplar::check_point;
use crate::core::neighbours::NeighbourIndex;

/// Everything that decides the future of an [`ExemplarStore`] and of the
/// [`ImprovedForgetting`] beside it, slot by slot: the form a learner's
/// store is saved in (`persist::snapshot`), one record for both because the
/// recently-reached marks are per slot and are checked against the slots.
///
/// Dead slots are kept (their location is irrelevant but the slot numbers
/// are reused in `free` order), because which slot a new exemplar lands in
/// decides its place in later training sets.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreParts {
    /// Number of attributes.
    pub dims: usize,
    /// `dims` values per slot, slot-major.
    pub locations: Vec<f64>,
    /// Weight per slot.
    pub weights: Vec<f64>,
    /// Outcome per slot.
    pub successes: Vec<bool>,
    /// Exemplar id per slot.
    pub ids: Vec<u64>,
    /// Whether the slot holds a stored exemplar.
    pub alive: Vec<bool>,
    /// Free slots, reused last first.
    pub free: Vec<u32>,
    /// Id the next exemplar gets.
    pub next_id: u64,
    /// Observations the store has seen: the clock of `reached`.
    pub clock: u64,
    /// Per slot, the observation (on `clock`) that last reached it — decayed
    /// it or stored it — while it still counts as recently reached; `None`
    /// otherwise. The improved variant's neighbourhood size counts these
    /// slots; [`ImprovedForgetting`] keeps them under the paper's rules too,
    /// so a switch of variant continues exactly.
    pub reached: Vec<Option<u64>>,
    /// The improved variant's change alarm (empty under the paper's rules).
    pub alarm: AlarmParts,
}

impl StoreParts {
    /// The slot layout of `store` and the state of `improved` beside it.
    pub(crate) fn of(store: &ExemplarStore, improved: &ImprovedForgetting) -> Self {
        let (clock, reached, alarm) = improved.to_parts(store.alive.len());
        StoreParts {
            dims: store.dims,
            locations: store.locations.clone(),
            weights: store.weights.clone(),
            successes: store.successes.clone(),
            ids: store.ids.clone(),
            alive: store.alive.clone(),
            free: store.free.clone(),
            next_id: store.next_id,
            clock,
            reached,
            alarm,
        }
    }

    /// Rebuilds the store and the improved state from these parts, after
    /// checking that they are ones a store can have; the neighbour index is
    /// rebuilt from the live slots (its shape never changes a search
    /// result, see `neighbours`).
    pub(crate) fn restore(self) -> Result<(ExemplarStore, ImprovedForgetting), String> {
        check_parts(&self)?;
        let StoreParts {
            dims,
            locations,
            weights,
            successes,
            ids,
            alive,
            free,
            next_id,
            clock,
            reached,
            alarm,
        } = self;
        let improved = ImprovedForgetting::from_parts(clock, &reached, alarm);
        let mut store = ExemplarStore::new(dims);
        store.locations = locations;
        store.weights = weights;
        store.successes = successes;
        store.ids = ids;
        store.alive = alive;
        store.free = free;
        store.next_id = next_id;
        let live: Vec<u32> = (0..store.alive.len() as u32)
            .filter(|&s| store.alive[s as usize])
            .collect();
        let mut index = NeighbourIndex::default();
        let points = super::Slots {
            dims: store.dims,
            locations: &store.locations,
            ids: &store.ids,
        };
        index.rebuild(&points, live);
        store.index = index;
        Ok((store, improved))
    }
}

fn check_parts(p: &StoreParts) -> Result<(), String> {
    p.alarm.check()?;
    let n = p.alive.len();
    if p.dims == 0 {
        return Err("a store needs at least one attribute".into());
    }
    if u32::try_from(n).is_err() {
        return Err(format!("{n} slots is more than a store can hold"));
    }
    if p.locations.len() != n * p.dims || p.weights.len() != n || p.successes.len() != n || p.ids.len() != n {
        return Err(format!(
            "slot arrays disagree: {n} slots, {} location values for {} attributes, {} weights, {} outcomes, {} ids",
            p.locations.len(),
            p.dims,
            p.weights.len(),
            p.successes.len(),
            p.ids.len()
        ));
    }
    let mut is_free = vec![false; n];
    for &slot in &p.free {
        let s = slot as usize;
        if s >= n || p.alive[s] || std::mem::replace(&mut is_free[s], true) {
            return Err(format!("free slot {slot} is out of range, alive or listed twice"));
        }
    }
    let mut seen = std::collections::HashSet::with_capacity(n);
    for s in (0..n).filter(|&s| p.alive[s]) {
        check_point(&p.locations[s * p.dims..(s + 1) * p.dims], p.dims)
            .map_err(|e| format!("slot {s}: {e}"))?;
        let w = p.weights[s];
        if !(w > 0.0 && w <= 1.0) {
            return Err(format!("slot {s}: weight {w} is outside (0, 1]"));
        }
        if p.ids[s] >= p.next_id || !seen.insert(p.ids[s]) {
            return Err(format!(
                "slot {s}: id {} is repeated or not below the next id {}",
                p.ids[s], p.next_id
            ));
        }
    }
    if is_free.iter().zip(&p.alive).any(|(f, a)| !f && !a) {
        return Err("a dead slot is missing from the free list".into());
    }
    if p.reached.len() != n {
        return Err(format!(
            "{} recently-reached entries for {n} slots",
            p.reached.len()
        ));
    }
    // Only stored exemplars are reached (a deletion clears the mark), and
    // never after the clock; `u64::MAX` would read as "never reached".
    for (s, t) in p.reached.iter().enumerate() {
        if let Some(t) = *t
            && (!p.alive[s] || t > p.clock || t == u64::MAX)
        {
            return Err(format!(
                "slot {s}: reached at observation {t}, but it is dead or that is after the clock {}",
                p.clock
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::params::{LearnerParams, Variant};

    #[test]
    fn parts_round_trip_and_a_bad_recently_reached_entry_is_refused() {
        // A wide neighbourhood: one observation deletes several exemplars,
        // so dead slots remain.
        let params = LearnerParams::default()
            .beta(0.3)
            .variant(Variant::Improved)
            .check()
            .unwrap();
        let mut store = ExemplarStore::new(1);
        let mut improved = ImprovedForgetting::default();
        let mut observed: u32 = 0;
        // Until some slot is dead at the end of an observation (a deletion
        // whose slot the new exemplar did not take).
        while observed < 1000 && store.alive.iter().all(|&a| a) || observed < 40 {
            let x = f64::from(observed % 7) + f64::from(observed % 5) * 0.1;
            improved
                .observe(&mut store, &[x], observed.is_multiple_of(3), &params)
                .unwrap();
            observed += 1;
        }
        let parts = StoreParts::of(&store, &improved);
        let round_trip = |p: StoreParts| p.restore().map(|(s, i)| StoreParts::of(&s, &i));
        assert_eq!(parts.clock, u64::from(observed));
        assert!(parts.reached.iter().any(Option::is_some));
        assert_eq!(round_trip(parts.clone()), Ok(parts.clone()));
        let dead = parts.alive.iter().position(|a| !a).expect("a deleted slot");
        for (what, bad) in [
            ("dead slot", {
                let mut p = parts.clone();
                p.reached[dead] = Some(1);
                p
            }),
            ("after the clock", {
                let mut p = parts.clone();
                let live = p.alive.iter().position(|&a| a).unwrap();
                p.reached[live] = Some(41);
                p
            }),
            ("wrong length", {
                let mut p = parts.clone();
                p.reached.push(None);
                p
            }),
        ] {
            assert!(bad.restore().is_err(), "{what}");
        }
    }
}
