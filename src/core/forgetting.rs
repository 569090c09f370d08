//! Density-adaptive forgetting (§3, eq. 3 and 4) and the exemplar store it filters.
//!
//! Every new observation X decays the weights of its m nearest stored
//! exemplars, m = max(1, ⌊β·N + 0.5⌋), by the forgetting coefficient γ of
//! eq. 4, and deletes those whose weight falls below θ. Exemplars far from
//! every new observation keep their weight forever: evidence is forgotten
//! only where newer evidence arrives.
//!
//! The improved variant changes the coefficient ([`outcome_aware`]), counts
//! only the recently reached part of the store in m ([`recently_reached`]),
//! and deletes the obsolete part of a neighbourhood that has changed
//! ([`change_test`]) or of any new observation's while the store's recent
//! predictions have been failing ([`prequential_alarm`]).

pub mod change_test;
pub mod outcome_aware;
pub mod prequential_alarm;
pub mod recently_reached;

use recently_reached::RecentlyReached;

mod parts;
mod snapshot;

pub use parts::StoreParts;
pub(crate) use snapshot::StoreSnapshot;

use super::error::CoreError;
use super::exemplar::{Exemplar, check_point};
use super::neighbours::{Neighbour, NeighbourIndex, Points};
use super::params::{ImprovedRules, LearnerValidParams, Variant};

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
    neighbours: Vec<Neighbour>,
    /// Scratch for the change test's wider neighbourhood.
    wider: Vec<Neighbour>,
    recent: RecentlyReached,
    alarm: prequential_alarm::PrequentialAlarm,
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
            wider: Vec::new(),
            recent: RecentlyReached::default(),
            alarm: prequential_alarm::PrequentialAlarm::default(),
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

    /// Forgets around `location`, then stores it with weight 1 (one step of §3).
    pub fn observe(
        &mut self,
        location: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> Result<(u64, Forgotten), CoreError> {
        check_point(location, self.dims)?;
        self.recent
            .advance(recently_reached::window(params.rules(), params.beta()));
        let forgotten = self.forget(location, success, params);
        Ok((self.insert(location, success), forgotten))
    }

    /// Decays the m nearest exemplars of `x` (eq. 3, 4) and deletes those below θ;
    /// the improved variant also reads the new outcome `success`.
    fn forget(&mut self, x: &[f64], success: bool, params: &LearnerValidParams) -> Forgotten {
        let n = self.len();
        if n == 0 {
            return Forgotten {
                decayed: 0,
                deleted: 0,
            };
        }
        let m = match params.variant() {
            Variant::Paper => neighbourhood_size(n, params.beta()),
            Variant::Improved => neighbourhood_size(self.recent.count().clamp(1, n), params.beta()),
        };
        let mut neighbours = std::mem::take(&mut self.neighbours);
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        self.index.nearest(&points, x, m, &mut neighbours);
        let d2_m = neighbours.last().map_or(0.0, |nb| nb.d2);
        // Only the improved variant reads the neighbourhood's outcomes: how
        // many agree with the new one decides both the decay rate and
        // whether the store predicted it.
        let (kind, supported) = match params.variant() {
            Variant::Paper => (None, false),
            Variant::Improved => {
                let agreeing = neighbours
                    .iter()
                    .filter(|nb| self.successes[nb.slot as usize] == success)
                    .count();
                let kind = outcome_aware::Neighbourhood::of(agreeing, neighbours.len());
                (
                    Some(kind),
                    self.test_then_train(agreeing, neighbours.len(), d2_m, params),
                )
            }
        };
        let mut deleted = 0;
        for nb in &neighbours {
            self.recent.reach(nb.slot);
            let slot = nb.slot as usize;
            self.weights[slot] *= match kind {
                None => forgetting_coefficient(nb.d2, d2_m, params.tau()),
                Some(kind) => outcome_aware::coefficient(
                    nb.d2,
                    d2_m,
                    params.tau(),
                    params.tau_contradicted(),
                    self.successes[slot] == success,
                    kind,
                ),
            };
            if self.weights[slot] < params.theta() {
                self.delete(nb.slot);
                deleted += 1;
            }
        }
        let decayed = neighbours.len();
        if params.variant() == Variant::Improved {
            deleted += self.delete_obsolete(x, success, m, supported, &mut neighbours, params);
        }
        self.neighbours = neighbours;
        Forgotten { decayed, deleted }
    }

    /// Improved variant: deletes the older exemplars that contradict the new
    /// outcome `success` at `x` among its m nearest `neighbours` where the
    /// [`change_test`] finds the neighbourhood changed, or among its
    /// `alarm_reach`·m nearest while the alarm is raised and
    /// the observation is `supported`; returns how many.
    fn delete_obsolete(
        &mut self,
        x: &[f64],
        success: bool,
        m: usize,
        supported: bool,
        neighbours: &mut Vec<Neighbour>,
        params: &LearnerValidParams,
    ) -> usize {
        let recent_from = self.recent_from(params);
        let rules = params.rules();
        let alarmed = supported && self.alarm.raised(rules.alarm_z());
        // Under an alarm (prequential_alarm), everything stored before its
        // window is older, and the neighbourhood reaches farther.
        let older_than = if alarmed {
            self.next_id
                .saturating_sub(prequential_alarm::window(rules, params.beta()) as u64)
        } else {
            recent_from
        };
        if alarmed {
            let points = Slots {
                dims: self.dims,
                locations: &self.locations,
                ids: &self.ids,
            };
            self.index
                .nearest(&points, x, rules.alarm_reach() * m, neighbours);
        }
        neighbours.retain(|nb| {
            let slot = nb.slot as usize;
            self.alive[slot] && self.ids[slot] < older_than && self.successes[slot] != success
        });
        // Most observations contradict at most one older neighbour (a
        // boundary, a mislabelled trial), which outcome-aware decay
        // handles: no test needed.
        if neighbours.len() >= rules.change_min_obsolete()
            && (alarmed || self.changed_around(x, success, m, recent_from, rules))
        {
            for nb in neighbours.iter() {
                self.delete(nb.slot);
            }
            return neighbours.len();
        }
        0
    }

    /// Improved variant: whether the majority of the new observation's m
    /// nearest (`agreeing` of `m` have its outcome, rim at `d2_m`) predicted
    /// it, recorded in the [`prequential_alarm`] if the observation is
    /// inside the store's support, which it returns.
    fn test_then_train(&mut self, agreeing: usize, m: usize, d2_m: f64, params: &LearnerValidParams) -> bool {
        let rules = params.rules();
        if !self.alarm.supported(d2_m, params.beta(), rules.alarm_support()) {
            return false;
        }
        // A tied vote predicts nothing, so it misses nothing.
        let missed = 2 * agreeing < m;
        self.alarm.record(
            missed,
            prequential_alarm::window(rules, params.beta()),
            prequential_alarm::baseline_rate(rules, params.beta()),
        );
        self.alarm.track_episode(self.next_id, rules, params.beta());
        true
    }

    /// Ids from this one on count as recent for the [`change_test`].
    fn recent_from(&self, params: &LearnerValidParams) -> u64 {
        self.next_id
            .saturating_sub(change_test::horizon(params.rules(), params.beta()))
    }

    /// Improved variant: whether the [`change_test`] finds that the
    /// neighbourhood of `x` (its `change_size`·m nearest) has changed to `success`.
    /// The caller then deletes the older exemplars of eq. 4's m-neighbourhood
    /// that contradict it, and no farther: a region this observation does not
    /// forget in keeps what it learned (a newly sampled region's edge would
    /// otherwise eat into an old one).
    fn changed_around(
        &mut self,
        x: &[f64],
        success: bool,
        m: usize,
        recent_from: u64,
        rules: &ImprovedRules,
    ) -> bool {
        let mut wider = std::mem::take(&mut self.wider);
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        self.index
            .nearest(&points, x, change_test::test_size(rules, m), &mut wider);
        let mut recent = change_test::Tally::default();
        recent.add(true);
        let mut older = change_test::Tally::default();
        for nb in &wider {
            let slot = nb.slot as usize;
            let tally = if self.ids[slot] >= recent_from {
                &mut recent
            } else {
                &mut older
            };
            tally.add(self.successes[slot] == success);
        }
        self.wider = wider;
        change_test::changed(recent, older, rules)
    }

    fn delete(&mut self, slot: u32) {
        self.alive[slot as usize] = false;
        self.recent.remove(slot);
        self.index.remove(slot);
        self.free.push(slot);
    }

    /// Stores `location` with weight 1 and returns its id.
    fn insert(&mut self, location: &[f64], success: bool) -> u64 {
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
        self.recent.reach(slot);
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
        id
    }

    /// The m nearest stored exemplars of `query` (nearest first, ties older first).
    pub fn nearest(&mut self, query: &[f64], m: usize) -> Result<Vec<Exemplar<'_>>, CoreError> {
        check_point(query, self.dims)?;
        let mut out = Vec::new();
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        self.index.nearest(&points, query, m, &mut out);
        Ok(out.iter().map(|nb| self.exemplar(nb.slot as usize)).collect())
    }

    /// The evidence at `query` from the live store: successes and count
    /// among its `k` nearest stored exemplars (fewer when the store holds
    /// fewer; ties older first), searched without changing anything, so an
    /// answer reflects every observation learned before it.
    ///
    /// During a change episode of the alarm ([`prequential_alarm::Episode`])
    /// only the exemplars stored since the change count, where at least
    /// `min_new` of the `k` are such: next to new evidence, the old evidence
    /// that forgetting has not cleared yet no longer speaks.
    /// `query` must be checked.
    pub(crate) fn nearest_outcomes(&self, query: &[f64], k: usize, min_new: usize) -> (u32, u32) {
        let points = Slots {
            dims: self.dims,
            locations: &self.locations,
            ids: &self.ids,
        };
        let mut out = Vec::with_capacity(k);
        let mut stack = [0.0f64; 16];
        let mut heap;
        let offsets: &mut [f64] = if self.dims <= stack.len() {
            &mut stack[..self.dims]
        } else {
            heap = vec![0.0; self.dims];
            &mut heap
        };
        self.index.nearest_shared(&points, query, k, &mut out, offsets);
        let start = self.alarm.episode().map(|episode| episode.start);
        let is_new = |nb: &Neighbour| start.is_some_and(|start| self.ids[nb.slot as usize] >= start);
        let new = out.iter().filter(|nb| is_new(nb)).count();
        let counted = |nb: &&Neighbour| new < min_new || is_new(nb);
        let n = out.iter().filter(counted).count();
        let successes = out
            .iter()
            .filter(counted)
            .filter(|nb| self.successes[nb.slot as usize])
            .count();
        (successes as u32, n as u32)
    }

    fn exemplar(&self, slot: usize) -> Exemplar<'_> {
        Exemplar {
            id: self.ids[slot],
            location: &self.locations[slot * self.dims..(slot + 1) * self.dims],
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
    use crate::core::params::LearnerParams;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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

    /// A store of the given variant after 2000 successes uniform over the
    /// unit square, with its parameters and the generator to go on with.
    fn unit_square_of_successes(
        variant: Variant,
        seed: u64,
    ) -> (ExemplarStore, LearnerValidParams, ChaCha8Rng) {
        let params = LearnerParams::default().variant(variant).check().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut store = ExemplarStore::new(2);
        for _ in 0..2000 {
            store
                .observe(&[rng.random(), rng.random()], true, &params)
                .unwrap();
        }
        (store, params, rng)
    }

    #[test]
    fn a_changed_patch_loses_its_old_evidence_and_nothing_else() {
        // 2000 successes over the unit square, then the world changes in the
        // patch [0.4, 0.6]^2 only: 20 failures there.
        let survivors = |variant| {
            let (mut store, params, mut rng) = unit_square_of_successes(variant, 5);
            let in_patch = |p: &[f64]| p.iter().all(|v| (0.4..0.6).contains(v));
            let far = |p: &[f64]| p.iter().any(|v| !(0.3..0.7).contains(v));
            let far_before: Vec<u64> = store.iter().filter(|e| far(e.location)).map(|e| e.id).collect();
            for _ in 0..20 {
                let x = [rng.random_range(0.4..0.6), rng.random_range(0.4..0.6)];
                store.observe(&x, false, &params).unwrap();
            }
            let old_in_patch = store.iter().filter(|e| e.success && in_patch(e.location)).count();
            let far_after = store.iter().filter(|e| far_before.contains(&e.id)).count();
            (old_in_patch, far_before.len(), far_after)
        };
        let (paper, far, far_paper) = survivors(Variant::Paper);
        let (improved, far_i, far_improved) = survivors(Variant::Improved);
        assert!(
            improved * 3 <= paper,
            "old successes left in the patch: improved {improved}, paper {paper}"
        );
        // Away from the patch nothing is forgotten, in either variant.
        assert_eq!((far_paper, far_improved), (far, far_i));
    }

    #[test]
    fn a_world_that_changes_everywhere_loses_its_old_evidence_within_a_window() {
        // 2000 successes over the unit square, then every trial fails: the
        // gripper jams. The change alarm clears the old successes at the
        // pace of the new trials, far sooner than the local test alone
        // (seed 11: 159 of 774 left; 441 without the alarm; paper 680).
        let old_left = |variant| {
            let (mut store, params, mut rng) = unit_square_of_successes(variant, 11);
            let before = store.len();
            for _ in 0..100 {
                store
                    .observe(&[rng.random(), rng.random()], false, &params)
                    .unwrap();
            }
            (store.iter().filter(|e| e.success).count(), before)
        };
        let (paper, before) = old_left(Variant::Paper);
        let (improved, _) = old_left(Variant::Improved);
        assert!(improved * 2 <= before, "improved kept {improved} of {before}");
        assert!(improved * 3 <= paper * 2, "improved {improved}, paper {paper}");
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
