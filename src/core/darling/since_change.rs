//! The improved variant's answer after a change: the evidence stored since
//! the store's change alarm was raised answers where it covers the query.
//!
//! After the gripper jams, forgetting clears the old evidence at the pace of
//! the new trials (`prequential_alarm`): 100 trials after the jam the store
//! still holds about 50 old successes where grasps now fail, and every
//! query near one of them is answered wrong (0.24 of the queries on the
//! seed 1 drift stream), although the 100 new trials alone, through the same
//! class-aware splits and vote, answer all but 0.002. So the new evidence
//! takes precedence, but only where it covers the query: its
//! [`COVER_RANK`]-th nearest new exemplar is no farther than [`COVER`] times
//! the typical such distance among the new exemplars themselves. Elsewhere
//! (a region the robot has not sampled since the change) the whole store
//! answers, so knowledge survives where no new evidence arrived.

use super::discriminant::Discriminant;
use super::vote::Vote;
use crate::core::exemplar::TrainingSet;

/// The rank of the new exemplar whose distance measures coverage.
pub const COVER_RANK: usize = 3;
/// How much farther than typical that exemplar may be for the new evidence
/// to cover a query (a prototype over the jam drift streams' stores, seeds 0
/// and 1: 1 → 0.0057 and 0.0075 mean error, 2 → 0.0024 and 0.0024, 3 →
/// 0.0020 and 0.0011; a wider reach answers farther from the new evidence).
pub const COVER: f64 = 2.0;
/// Exemplars sampled for the typical distance.
const SAMPLE: usize = 64;

/// Class-aware splits and a vote over the evidence since the change.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SinceChange {
    discriminant: Discriminant,
    vote: Vote,
    /// Squared coverage radius: COVER² times the median squared distance of
    /// a new exemplar to its COVER_RANK-th nearest other one.
    cover_d2: f64,
}

impl SinceChange {
    /// The answer over `set`, or `None` with fewer than `min_len` exemplars.
    pub(super) fn build(set: &TrainingSet, min_len: usize) -> Option<Self> {
        if set.len() < min_len.max(COVER_RANK + 1) {
            return None;
        }
        let vote = Vote::build(set);
        let step = (set.len() / SAMPLE).max(1);
        // Each sampled exemplar is its own nearest: rank + 1.
        let mut d2: Vec<f64> = (0..set.len())
            .step_by(step)
            .filter_map(|i| vote.nearest(set.location(i)).kth_d2(COVER_RANK + 1))
            .collect();
        let mid = d2.len() / 2;
        let (_, median, _) = d2.select_nth_unstable_by(mid, f64::total_cmp);
        Some(Self {
            discriminant: Discriminant::build(set),
            cover_d2: COVER * COVER * *median,
            vote,
        })
    }

    /// The answer of the new evidence at `query`, or `None` where it does
    /// not cover the query or cannot decide.
    pub(super) fn answer(&self, query: &[f64]) -> Option<bool> {
        // One search gives the coverage and, if the splits defer, the vote.
        let nearest = self.vote.nearest(query);
        if nearest.kth_d2(COVER_RANK)? > self.cover_d2 {
            return None;
        }
        self.discriminant.decide(query).or_else(|| nearest.majority())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn new_evidence_answers_where_it_lies_and_nowhere_else() {
        // Since the change: failures over the left half only.
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let mut since = TrainingSet::new(2);
        for _ in 0..200 {
            since
                .push(&[r.random_range(0.0..0.5), r.random()], false)
                .unwrap();
        }
        let s = SinceChange::build(&since, 50).expect("200 exemplars");
        assert_eq!(s.answer(&[0.25, 0.5]), Some(false));
        assert_eq!(s.answer(&[0.49, 0.1]), Some(false));
        // Far to the right of every new exemplar: not covered.
        assert_eq!(s.answer(&[0.8, 0.5]), None);
        assert_eq!(s.answer(&[3.0, 3.0]), None);
        // Too few to stand for a change.
        assert!(SinceChange::build(&since, 201).is_none());
    }
}
