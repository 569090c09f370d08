//! Labels of empty 2^k children, the improved variant's labelling rule.
//!
//! Halving an indeterminate region leaves some children without exemplars;
//! the paper labels them failure, so inside a feasible area every such hole
//! is a mispredicted patch, and the holes grow as forgetting thins a region.
//! The improved variant gives an empty child the outcome of its parent's
//! exemplar nearest to the child's centre, which is the 1-nearest-neighbour
//! answer the parent's own evidence gives there. The child keeps support 0
//! and no interval, so a caller still sees that nothing was observed in it.

use crate::core::exemplar::TrainingSet;
use crate::core::region::Region;

/// The outcome of the exemplar among `idx` nearest to the centre of `region`
/// (ties: lowest index in `idx`); `false` when `idx` is empty.
pub(super) fn nearest_outcome(set: &TrainingSet, idx: &[u32], region: Region<'_>) -> bool {
    let centre = |d: usize| super::midpoint(region.lower[d], region.upper[d]);
    let d2 = |i: u32| -> f64 {
        let p = set.location(i as usize);
        (0..p.len()).map(|d| (p[d] - centre(d)).powi(2)).sum()
    };
    idx.iter()
        .map(|&i| (d2(i), i))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .is_some_and(|(_, i)| set.success(i as usize))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn takes_the_outcome_nearest_the_centre() {
        let mut set = TrainingSet::new(2);
        set.push(&[0.1, 0.1], false).unwrap();
        set.push(&[0.9, 0.9], true).unwrap();
        let region = Region {
            lower: &[0.5, 0.5],
            upper: &[1.0, 1.0],
        };
        assert!(nearest_outcome(&set, &[0, 1], region));
        assert!(!nearest_outcome(&set, &[0], region));
        assert!(!nearest_outcome(&set, &[], region));
    }
}
