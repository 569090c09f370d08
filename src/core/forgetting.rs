//! Density-adaptive forgetting (§3, eq. 3 and 4) and the exemplar store it filters.
//!
//! Every new observation X decays the weights of its m nearest stored
//! exemplars, m = max(1, ⌊β·N + 0.5⌋), by the forgetting coefficient γ of
//! eq. 4, and deletes those whose weight falls below θ. Exemplars far from
//! every new observation keep their weight forever: evidence is forgotten
//! only where newer evidence arrives.
//!
//! [`ExemplarStore`] is the store and these rules only. The improved
//! variant's forgetting is its own type, [`improved::ImprovedForgetting`],
//! built on the store's crate-visible primitives (the nearest m of a point,
//! decay of one slot, deletion, a slot's outcome, id and liveness); the
//! learner holds both and chooses between them per observation.

pub mod improved;

mod parts;
mod snapshot;

pub use parts::StoreParts;
pub(crate) use snapshot::StoreSnapshot;

use super::error::CoreError;
use super::exemplar::{Exemplar, check_point};
use super::neighbours::{Neighbour, NeighbourIndex, Points};
use super::params::LearnerValidParams;

/// The forgetting coefficient γ(X, X_k) of eq. 4 for a neighbour at squared
/// distance `d2_k` when the m-th neighbour is at `d2_m`.
///
/// γ rises from τ at the new observation to 1 at the rim of the
/// neighbourhood, so near exemplars decay fastest. When the whole
/// neighbourhood coincides with X (`d2_m == 0`) the ratio is taken as 0.
pub fn forgetting_coefficient(d2_k: f64, d2_m: f64, tau: f64) -> f64 {
    if d2_k > d2_m {
        return 1.0;
    }
    let ratio = if d2_m > 0.0 { d2_k / d2_m } else { 0.0 };
    tau + (1.0 - tau) * ratio
}

/// The size m of the neighbourhood a new observation decays, for a store of `n`.
pub fn neighbourhood_size(n: usize, beta: f64) -> usize {
    ((beta * n as f64 + 0.5).floor() as usize).clamp(1, n.max(1))
}

/// What one observation did to the store.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Forgotten {
    /// Neighbours whose weight was multiplied by γ.
    pub decayed: usize,
    /// Exemplars deleted because their weight fell below θ.
    pub deleted: usize,
}

/// Stored exemplars with their weights, in slots reused after deletion.
///
/// Weights live beside the points rather than in any tree, so decaying an
/// exemplar never restructures anything.
#[derive(Debug, Clone)]
pub struct ExemplarStore {
    dims: usize,
    locations: Vec<f64>,
    weights: Vec<f64>,
    successes: Vec<bool>,
    ids: Vec<u64>,
    alive: Vec<bool>,
    free: Vec<u32>,
    next_id: u64,
    index: NeighbourIndex,
    /// Scratch for [`ExemplarStore::observe`]'s neighbourhood.
    neighbours: Vec<Neighbour>,
}

struct Slots<'a> {
    dims: usize,
    locations: &'a [f64],
    ids: &'a [u64],
}

impl Points for Slots<'_> {
    fn dims(&self) -> usize {
        self.dims
    }
    fn point(&self, slot: u32) -> &[f64] {
        let s = slot as usize * self.dims;
        &self.locations[s..s + self.dims]
    }
    fn id(&self, slot: u32) -> u64 {
        self.ids[slot as usize]
    }
}

impl ExemplarStore {
    /// An empty store over `dims` attributes.
    pub fn new(dims: usize) -> Self {
        Self {
            dims,
            locations: Vec::new(),
            weights: Vec::new(),
            successes: Vec::new(),
            ids: Vec::new(),
            alive: Vec::new(),
            free: Vec::new(),
            next_id: 0,
            index: NeighbourIndex::default(),
            neighbours: Vec::new(),
        }
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Number of stored exemplars N.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Id the next inserted exemplar will get (= exemplars ever inserted).
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// Forgets around `location` by the paper's rules, then stores it with
    /// weight 1 (one step of §3).
    pub fn observe(
        &mut self,
        location: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> Result<(u64, Forgotten), CoreError> {
        self.check(location)?;
        let mut neighbours = std::mem::take(&mut self.neighbours);
        let forgotten = self.forget(location, params, &mut neighbours);
        self.neighbours = neighbours;
        Ok((self.insert(location, success).0, forgotten))
    }

    /// Refuses a point of the wrong length or with unusable coordinates.
    pub(crate) fn check(&self, location: &[f64]) -> Result<(), CoreError> {
        check_point(location, self.dims)
    }

    /// Decays the m nearest exemplars of `x` (eq. 3, 4) and deletes those
    /// below θ; leaves them, nearest first, in `neighbours` (the deleted
    /// ones dead, see [`Self::is_alive`]), for whoever follows which
    /// exemplars new evidence reaches.
    pub(crate) fn forget(
        &mut self,
        x: &[f64],
        params: &LearnerValidParams,
        neighbours: &mut Vec<Neighbour>,
    ) -> Forgotten {
        neighbours.clear();
        let n = self.len();
        if n == 0 {
            return Forgotten {
                decayed: 0,
                deleted: 0,
            };
        }
        self.nearest_into(x, neighbourhood_size(n, params.beta()), neighbours);
        let d2_m = neighbours.last().map_or(0.0, |nb| nb.d2);
        let mut deleted = 0;
        for nb in neighbours.iter() {
            let weight = self.decay(nb.slot, forgetting_coefficient(nb.d2, d2_m, params.tau()));
            if weight < params.theta() {
                self.delete(nb.slot);
                deleted += 1;
            }
        }
        Forgotten {
            decayed: neighbours.len(),
            deleted,
        }
    }

    /// The `m` nearest stored exemplars of the checked point `x` into `out`
    /// (nearest first, ties older first).
    pub(crate) fn nearest_into(&mut self, x: &[f64], m: usize, out: &mut Vec<Neighbour>) {
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        self.index.nearest(&points, x, m, out);
    }

    /// Multiplies the weight of the exemplar in `slot` by `factor` and
    /// returns the new weight.
    pub(crate) fn decay(&mut self, slot: u32, factor: f64) -> f64 {
        let weight = &mut self.weights[slot as usize];
        *weight *= factor;
        *weight
    }

    /// The outcome of the exemplar in `slot`.
    pub(crate) fn success(&self, slot: u32) -> bool {
        self.successes[slot as usize]
    }

    /// The id of the exemplar in `slot`.
    pub(crate) fn id(&self, slot: u32) -> u64 {
        self.ids[slot as usize]
    }

    /// Whether `slot` holds a stored exemplar.
    pub(crate) fn is_alive(&self, slot: u32) -> bool {
        self.alive[slot as usize]
    }

    /// Deletes the exemplar in `slot`; the slot is reused next.
    pub(crate) fn delete(&mut self, slot: u32) {
        self.alive[slot as usize] = false;
        self.index.remove(slot);
        self.free.push(slot);
    }

    /// Stores the checked `location` with weight 1 and returns its id and slot.
    pub(crate) fn insert(&mut self, location: &[f64], success: bool) -> (u64, u32) {
        let id = self.next_id;
        self.next_id += 1;
        let slot = match self.free.pop() {
            Some(slot) => {
                let s = slot as usize;
                self.locations[s * self.dims..(s + 1) * self.dims].copy_from_slice(location);
                self.weights[s] = 1.0;
                self.successes[s] = success;
                self.ids[s] = id;
                self.alive[s] = true;
                slot
            }
            None => {
                self.locations.extend_from_slice(location);
                self.weights.push(1.0);
                self.successes.push(success);
                self.ids.push(id);
                self.alive.push(true);
                u32::try_from(self.alive.len() - 1).expect("fewer than 2^32 stored exemplars")
            }
        };
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        if self.index.wants_rebuild() {
            let live = (0..self.alive.len() as u32)
                .filter(|&s| self.alive[s as usize])
                .collect();
            self.index.rebuild(&points, live);
        } else {
            self.index.insert(&points, slot);
        }
        (id, slot)
    }

    /// The m nearest stored exemplars of `query` (nearest first, ties older first).
    pub fn nearest(&mut self, query: &[f64], m: usize) -> Result<Vec<Exemplar<'_>>, CoreError> {
        self.check(query)?;
        let mut out = Vec::new();
        self.nearest_into(query, m, &mut out);
        Ok(out.iter().map(|nb| self.exemplar(nb.slot as usize)).collect())
    }

    /// The evidence at `query` from the live store: its `k` nearest stored
    /// exemplars (fewer when the store holds fewer; ties older first) into
    /// `out`, searched without changing anything, so an answer reflects
    /// every observation learned before it. `query` must be checked.
    pub(crate) fn nearest_evidence(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        let mut stack = [0.0f64; 16];
        let mut heap;
        let offsets: &mut [f64] = if self.dims <= stack.len() {
            &mut stack[..self.dims]
        } else {
            heap = vec![0.0; self.dims];
            &mut heap
        };
        self.index.nearest_shared(&points, query, k, out, offsets);
    }

    /// Keeps in `evidence` only the exemplars stored since the id `start`
    /// (the start of the improved variant's change episode,
    /// [`improved::prequential_alarm::Episode`]), where at least `min_new`
    /// of them are such: next to new evidence, the old evidence that
    /// forgetting has not cleared yet no longer speaks.
    pub(crate) fn keep_since_change(&self, evidence: &mut Vec<Neighbour>, min_new: usize, start: u64) {
        let new = evidence
            .iter()
            .filter(|nb| self.ids[nb.slot as usize] >= start)
            .count();
        if new >= min_new {
            evidence.retain(|nb| self.ids[nb.slot as usize] >= start);
        }
    }

    /// The location of the exemplar in `slot`.
    pub(crate) fn location(&self, slot: u32) -> &[f64] {
        let s = slot as usize * self.dims;
        &self.locations[s..s + self.dims]
    }

    fn exemplar(&self, slot: usize) -> Exemplar<'_> {
        Exemplar {
            id: self.ids[slot],
            location: self.location(slot as u32),
            success: self.successes[slot],
            weight: self.weights[slot],
        }
    }

    /// Every stored exemplar, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = Exemplar<'_>> {
        (0..self.alive.len())
            .filter(|&s| self.alive[s])
            .map(|s| self.exemplar(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficient_matches_eq4() {
        assert_eq!(forgetting_coefficient(0.0, 4.0, 0.8), 0.8);
        assert!((forgetting_coefficient(1.0, 4.0, 0.8) - 0.85).abs() < 1e-15);
        assert_eq!(forgetting_coefficient(4.0, 4.0, 0.8), 1.0);
        assert_eq!(forgetting_coefficient(5.0, 4.0, 0.8), 1.0);
        assert_eq!(forgetting_coefficient(0.0, 0.0, 0.8), 0.8);
    }

    #[test]
    fn neighbourhood_size_rounds_half_up() {
        assert_eq!(neighbourhood_size(0, 0.01), 1);
        assert_eq!(neighbourhood_size(149, 0.01), 1);
        assert_eq!(neighbourhood_size(150, 0.01), 2);
        assert_eq!(neighbourhood_size(1000, 0.01), 10);
        assert_eq!(neighbourhood_size(10, 1.0), 10);
    }

    #[test]
    fn coincident_observations_delete_after_enough_decay() {
        // τ = 0.8, θ = 0.5: 0.8^3 = 0.512 survives, 0.8^4 = 0.4096 does not.
        let params = LearnerValidParams::default();
        let mut store = ExemplarStore::new(1);
        for _ in 0..4 {
            store.observe(&[1.0], true, &params).unwrap();
        }
        let first: Vec<u64> = store.iter().map(|e| e.id).collect();
        assert_eq!(first, vec![0, 1, 2, 3]);
        let (_, f) = store.observe(&[1.0], true, &params).unwrap();
        assert_eq!(
            f,
            Forgotten {
                decayed: 1,
                deleted: 1
            }
        );
    }

    #[test]
    fn rejects_bad_points_without_changing_state() {
        let params = LearnerValidParams::default();
        let mut store = ExemplarStore::new(2);
        store.observe(&[0.0, 0.0], true, &params).unwrap();
        assert!(store.observe(&[f64::NAN, 0.0], true, &params).is_err());
        assert!(store.observe(&[0.0], true, &params).is_err());
        assert_eq!(store.len(), 1);
        assert_eq!(store.next_id(), 1);
    }

    #[test]
    fn refuses_coordinates_whose_squared_distances_overflow() {
        // Regression: 1e200 is finite, but its squared distance to anything
        // is infinite, eq. 4's ratio became inf/inf and the weight NaN.
        let params = LearnerValidParams::default();
        let mut store = ExemplarStore::new(2);
        store.observe(&[0.01, 0.02], true, &params).unwrap();
        let err = store.observe(&[1e200, 1e200], true, &params).unwrap_err();
        assert!(matches!(err, CoreError::TooLarge { index: 0, .. }), "{err}");
        store.observe(&[-1e150, 1e150], true, &params).unwrap();
        store.observe(&[1e150, -1e150], true, &params).unwrap();
        assert!(store.iter().all(|e| e.weight.is_finite()));
        assert_eq!(store.next_id(), 3);
    }
}
