//! The improved variant's forgetting, on top of the paper's store.
//!
//! It changes the coefficient of eq. 4 ([`outcome_aware`]), counts only the
//! recently reached part of the store in m ([`recently_reached`]), and
//! deletes the obsolete part of a neighbourhood that has changed
//! ([`change_test`]) or of any new observation's while the store's recent
//! predictions have been failing ([`prequential_alarm`]). The store keeps
//! the exemplars and answers neighbour queries; everything these rules
//! remember between observations lives here, in [`ImprovedForgetting`].

pub mod change_test;
pub mod outcome_aware;
pub mod prequential_alarm;
pub mod recently_reached;

use prequential_alarm::{AlarmParts, PrequentialAlarm};
use recently_reached::RecentlyReached;

use super::{ExemplarStore, Forgotten, neighbourhood_size};
use crate::core::error::CoreError;
use crate::core::neighbours::Neighbour;
use crate::core::params::{ImprovedRules, LearnerValidParams};

/// The improved variant's state beside an [`ExemplarStore`]: which slots
/// new evidence reached lately, the change alarm, and scratch buffers.
///
/// The recently-reached record is kept under the paper's rules too
/// ([`Self::observe_paper`]): the improved m counts the slots reached
/// within its window, so a learner switched to the improved variant
/// continues exactly as one that had followed the stream under it, and a
/// saved learner's parts are the same whichever variant saved them.
#[derive(Debug, Clone, Default)]
pub struct ImprovedForgetting {
    recent: RecentlyReached,
    alarm: PrequentialAlarm,
    /// Scratch for the m-neighbourhood (and the alarm's wider one).
    neighbours: Vec<Neighbour>,
    /// Scratch for the change test's wider neighbourhood.
    wider: Vec<Neighbour>,
}

impl ImprovedForgetting {
    /// The start of the change episode being followed, if any: the id from
    /// which exemplars count as stored since the change.
    pub fn episode_start(&self) -> Option<u64> {
        self.alarm.episode().map(|episode| episode.start)
    }

    /// One step of the improved variant: forgets around `location`, then
    /// stores it in `store` with weight 1.
    pub fn observe(
        &mut self,
        store: &mut ExemplarStore,
        location: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> Result<(u64, Forgotten), CoreError> {
        self.begin_step(store, location, params)?;
        let forgotten = self.forget(store, location, success, params);
        Ok((self.insert(store, location, success), forgotten))
    }

    /// One step of the paper variant, as [`ExemplarStore::observe`], recording
    /// which slots it reached (see the type's doc).
    pub fn observe_paper(
        &mut self,
        store: &mut ExemplarStore,
        location: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> Result<(u64, Forgotten), CoreError> {
        self.begin_step(store, location, params)?;
        let forgotten = store.forget(location, params, &mut self.neighbours);
        for nb in &self.neighbours {
            self.recent.reach(nb.slot);
            if !store.is_alive(nb.slot) {
                self.recent.remove(nb.slot);
            }
        }
        Ok((self.insert(store, location, success), forgotten))
    }

    /// What every step does first, under either variant: refuse a bad
    /// point before anything changes, then move the recently-reached window
    /// on by one observation.
    fn begin_step(
        &mut self,
        store: &ExemplarStore,
        location: &[f64],
        params: &LearnerValidParams,
    ) -> Result<(), CoreError> {
        store.check(location)?;
        self.recent
            .advance(recently_reached::window(params.rules(), params.beta()));
        Ok(())
    }

    fn insert(&mut self, store: &mut ExemplarStore, location: &[f64], success: bool) -> u64 {
        let (id, slot) = store.insert(location, success);
        self.recent.reach(slot);
        id
    }

    fn delete(&mut self, store: &mut ExemplarStore, slot: u32) {
        store.delete(slot);
        self.recent.remove(slot);
    }

    /// Decays the m nearest exemplars of `x` (m over the recently reached
    /// part of the store) by the [`outcome_aware`] coefficient, deletes
    /// those below θ and then the obsolete ones ([`Self::delete_obsolete`]).
    fn forget(
        &mut self,
        store: &mut ExemplarStore,
        x: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> Forgotten {
        let n = store.len();
        if n == 0 {
            return Forgotten {
                decayed: 0,
                deleted: 0,
            };
        }
        let m = neighbourhood_size(self.recent.count().clamp(1, n), params.beta());
        let mut neighbours = std::mem::take(&mut self.neighbours);
        store.nearest_into(x, m, &mut neighbours);
        let d2_m = neighbours.last().map_or(0.0, |nb| nb.d2);
        // How many neighbours agree with the new outcome decides both the
        // decay rate and whether the store predicted it.
        let agreeing = neighbours
            .iter()
            .filter(|nb| store.success(nb.slot) == success)
            .count();
        let kind = outcome_aware::Neighbourhood::of(agreeing, neighbours.len());
        let supported = self.test_then_train(store.next_id(), agreeing, neighbours.len(), d2_m, params);
        let mut deleted = 0;
        for nb in &neighbours {
            self.recent.reach(nb.slot);
            let factor = outcome_aware::coefficient(
                nb.d2,
                d2_m,
                params.tau(),
                params.tau_contradicted(),
                store.success(nb.slot) == success,
                kind,
            );
            if store.decay(nb.slot, factor) < params.theta() {
                self.delete(store, nb.slot);
                deleted += 1;
            }
        }
        let decayed = neighbours.len();
        deleted += self.delete_obsolete(store, x, success, m, supported, &mut neighbours, params);
        self.neighbours = neighbours;
        Forgotten { decayed, deleted }
    }

    /// Deletes the older exemplars that contradict the new outcome
    /// `success` at `x` among its m nearest `neighbours` where the
    /// [`change_test`] finds the neighbourhood changed, or among its
    /// `alarm_reach`·m nearest while the alarm is raised and
    /// the observation is `supported`; returns how many.
    #[allow(clippy::too_many_arguments)]
    fn delete_obsolete(
        &mut self,
        store: &mut ExemplarStore,
        x: &[f64],
        success: bool,
        m: usize,
        supported: bool,
        neighbours: &mut Vec<Neighbour>,
        params: &LearnerValidParams,
    ) -> usize {
        let recent_from = recent_from(store, params);
        let rules = params.rules();
        let alarmed = supported && self.alarm.raised(rules.alarm_z());
        // Under an alarm (prequential_alarm), everything stored before its
        // window is older, and the neighbourhood reaches farther.
        let older_than = if alarmed {
            store
                .next_id()
                .saturating_sub(prequential_alarm::window(rules, params.beta()) as u64)
        } else {
            recent_from
        };
        if alarmed {
            store.nearest_into(x, rules.alarm_reach() * m, neighbours);
        }
        neighbours.retain(|nb| {
            store.is_alive(nb.slot) && store.id(nb.slot) < older_than && store.success(nb.slot) != success
        });
        // Most observations contradict at most one older neighbour (a
        // boundary, a mislabelled trial), which outcome-aware decay
        // handles: no test needed.
        if neighbours.len() >= rules.change_min_obsolete()
            && (alarmed || self.changed_around(store, x, success, m, recent_from, rules))
        {
            for nb in neighbours.iter() {
                self.delete(store, nb.slot);
            }
            return neighbours.len();
        }
        0
    }

    /// Whether the majority of the new observation's m nearest (`agreeing`
    /// of `m` have its outcome, rim at `d2_m`) predicted it, recorded in the
    /// [`prequential_alarm`] if the observation is inside the store's
    /// support, which it returns; `next_id` is the id the observation gets.
    fn test_then_train(
        &mut self,
        next_id: u64,
        agreeing: usize,
        m: usize,
        d2_m: f64,
        params: &LearnerValidParams,
    ) -> bool {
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
        self.alarm.track_episode(next_id, rules, params.beta());
        true
    }

    /// Whether the [`change_test`] finds that the neighbourhood of `x` (its
    /// `change_size`·m nearest) has changed to `success`. The caller then
    /// deletes the older exemplars of eq. 4's m-neighbourhood that
    /// contradict it, and no farther: a region this observation does not
    /// forget in keeps what it learned (a newly sampled region's edge would
    /// otherwise eat into an old one).
    fn changed_around(
        &mut self,
        store: &mut ExemplarStore,
        x: &[f64],
        success: bool,
        m: usize,
        recent_from: u64,
        rules: &ImprovedRules,
    ) -> bool {
        let mut wider = std::mem::take(&mut self.wider);
        store.nearest_into(x, change_test::test_size(rules, m), &mut wider);
        let mut recent = change_test::Tally::default();
        recent.add(true);
        let mut older = change_test::Tally::default();
        for nb in &wider {
            let tally = if store.id(nb.slot) >= recent_from {
                &mut recent
            } else {
                &mut older
            };
            tally.add(store.success(nb.slot) == success);
        }
        self.wider = wider;
        change_test::changed(recent, older, rules)
    }

    /// The clock (observations started) and, per slot of a store with
    /// `slots` slots, the observation that last reached it while that still
    /// counts, and the alarm: this state as plain data.
    pub(crate) fn to_parts(&self, slots: usize) -> (u64, Vec<Option<u64>>, AlarmParts) {
        let (clock, reached) = self.recent.to_parts(slots);
        (clock, reached, self.alarm.to_parts())
    }

    /// The state of checked parts (see `forgetting::parts`).
    pub(crate) fn from_parts(clock: u64, reached: &[Option<u64>], alarm: AlarmParts) -> Self {
        Self {
            recent: RecentlyReached::from_parts(clock, reached),
            alarm: PrequentialAlarm::from_parts(alarm),
            ..Self::default()
        }
    }
}

/// Ids from this one on count as recent for the [`change_test`].
fn recent_from(store: &ExemplarStore, params: &LearnerValidParams) -> u64 {
    store
        .next_id()
        .saturating_sub(change_test::horizon(params.rules(), params.beta()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::params::{LearnerParams, Variant};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A store and the improved state beside it, stepped by the variant's
    /// rules as `Learner::observe` steps them (the learner itself is not
    /// used here, so these tests read the forgetting alone).
    struct Stepper {
        store: ExemplarStore,
        improved: ImprovedForgetting,
        params: LearnerValidParams,
    }

    impl Stepper {
        fn observe(&mut self, x: &[f64], success: bool) {
            let (store, params) = (&mut self.store, &self.params);
            match params.variant() {
                Variant::Paper => self.improved.observe_paper(store, x, success, params),
                Variant::Improved => self.improved.observe(store, x, success, params),
            }
            .unwrap();
        }
    }

    /// A store of the given variant after 2000 successes uniform over the
    /// unit square, with its parameters and the generator to go on with.
    fn unit_square_of_successes(variant: Variant, seed: u64) -> (Stepper, ChaCha8Rng) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut stepper = Stepper {
            store: ExemplarStore::new(2),
            improved: ImprovedForgetting::default(),
            params: LearnerParams::default().variant(variant).check().unwrap(),
        };
        for _ in 0..2000 {
            stepper.observe(&[rng.random(), rng.random()], true);
        }
        (stepper, rng)
    }

    #[test]
    fn a_changed_patch_loses_its_old_evidence_and_nothing_else() {
        // 2000 successes over the unit square, then the world changes in the
        // patch [0.4, 0.6]^2 only: 20 failures there.
        let survivors = |variant| {
            let (mut stepper, mut rng) = unit_square_of_successes(variant, 5);
            let in_patch = |p: &[f64]| p.iter().all(|v| (0.4..0.6).contains(v));
            let far = |p: &[f64]| p.iter().any(|v| !(0.3..0.7).contains(v));
            let far_before: Vec<u64> = stepper
                .store
                .iter()
                .filter(|e| far(e.location))
                .map(|e| e.id)
                .collect();
            for _ in 0..20 {
                let x = [rng.random_range(0.4..0.6), rng.random_range(0.4..0.6)];
                stepper.observe(&x, false);
            }
            let store = &stepper.store;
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
            let (mut stepper, mut rng) = unit_square_of_successes(variant, 11);
            let before = stepper.store.len();
            for _ in 0..100 {
                stepper.observe(&[rng.random(), rng.random()], false);
            }
            (stepper.store.iter().filter(|e| e.success).count(), before)
        };
        let (paper, before) = old_left(Variant::Paper);
        let (improved, _) = old_left(Variant::Improved);
        assert!(improved * 2 <= before, "improved kept {improved} of {before}");
        assert!(improved * 3 <= paper * 2, "improved {improved}, paper {paper}");
    }
}
