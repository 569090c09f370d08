//! The exploration answer: which combination to try so as to learn most.
//!
//! Interval estimation (Kaelbling, the source of eq. 2's interval): when some
//! candidate is predicted feasible, exploit the best of them; when none is,
//! try the one whose success probability could be highest, the largest upper
//! bound p+. A region without evidence has no interval, and its p+ is taken
//! as 1 — nothing rules success out — so untried combinations are tried
//! before ones known to fail, and a robot stops trying a combination as soon
//! as its evidence pushes p+ down.

use super::selection_map::Candidate;

/// Index in `candidates` of the one to try: the feasible one with the largest
/// p− (then p+, then support), else the one with the largest p+ (no evidence:
/// p+ = 1; ties: the one listed first). `None` when `candidates` is empty.
pub fn choose_to_learn(candidates: &[Candidate<'_>]) -> Option<usize> {
    let upper = |c: &Candidate<'_>| c.prediction.interval.map_or(1.0, |i| i.upper);
    let lower = |c: &Candidate<'_>| c.prediction.interval.map_or(0.0, |i| i.lower);
    let best_by = |key: &dyn Fn(&Candidate<'_>) -> (f64, f64, u32), feasible_only: bool| {
        let mut best: Option<(usize, (f64, f64, u32))> = None;
        for (i, c) in candidates.iter().enumerate() {
            if feasible_only && !c.prediction.feasible {
                continue;
            }
            let k = key(c);
            if best.is_none_or(|(_, b)| k.partial_cmp(&b) == Some(std::cmp::Ordering::Greater)) {
                best = Some((i, k));
            }
        }
        best.map(|(i, _)| i)
    };
    best_by(&|c| (lower(c), upper(c), c.prediction.support), true)
        .or_else(|| best_by(&|c| (upper(c), 0.0, 0), false))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::darling::Prediction;
    use crate::core::interval::Interval;

    fn candidate(feasible: bool, interval: Option<(f64, f64)>, support: u32) -> Candidate<'static> {
        Candidate {
            orientation: "o",
            approach: "a",
            prediction: Prediction {
                feasible,
                interval: interval.map(|(lower, upper)| Interval { lower, upper }),
                support,
                successes: 0,
                region: None,
            },
        }
    }

    #[test]
    fn exploits_a_feasible_candidate() {
        let c = [
            candidate(false, None, 0),
            candidate(true, Some((0.65, 0.9)), 5),
            candidate(true, Some((0.7, 0.95)), 8),
        ];
        assert_eq!(choose_to_learn(&c), Some(2));
    }

    #[test]
    fn without_a_feasible_one_tries_the_highest_upper_bound_untried_first() {
        let c = [
            candidate(false, Some((0.0, 0.3)), 9),
            candidate(false, Some((0.2, 0.55)), 3),
        ];
        assert_eq!(choose_to_learn(&c), Some(1));
        let c = [c[0], c[1], candidate(false, None, 0)];
        assert_eq!(choose_to_learn(&c), Some(2));
        assert_eq!(choose_to_learn(&[]), None);
    }
}
