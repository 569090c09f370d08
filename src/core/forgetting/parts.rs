//! The store's complete slot layout, so a saved store continues exactly as
//! the original would: same ids, same weights, same slot reuse, same order
//! of [`ExemplarStore::iter`] and hence the same training sets and trees.

use super::ExemplarStore;
use crate::core::exemplar::check_point;
use crate::core::neighbours::NeighbourIndex;

/// Everything that decides an [`ExemplarStore`]'s future, slot by slot.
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
}

impl ExemplarStore {
    /// The store's slot layout (see [`StoreParts`]).
    pub fn to_parts(&self) -> StoreParts {
        StoreParts {
            dims: self.dims,
            locations: self.locations.clone(),
            weights: self.weights.clone(),
            successes: self.successes.clone(),
            ids: self.ids.clone(),
            alive: self.alive.clone(),
            free: self.free.clone(),
            next_id: self.next_id,
        }
    }

    /// Rebuilds a store from its slot layout, after checking that the layout
    /// is one a store can have; the neighbour index is rebuilt from the live
    /// slots (its shape never changes a search result, see `neighbours`).
    pub fn from_parts(parts: StoreParts) -> Result<Self, String> {
        check_parts(&parts)?;
        let StoreParts {
            dims,
            locations,
            weights,
            successes,
            ids,
            alive,
            free,
            next_id,
        } = parts;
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
        Ok(store)
    }
}

fn check_parts(p: &StoreParts) -> Result<(), String> {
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
    Ok(())
}
