//! The query's side of a boundary that runs through its evidence.
//!
//! A vote of the k nearest exemplars blurs a boundary over the width of a
//! neighbourhood: a query just beyond it is outvoted by the exemplars on the
//! other side. Where one axis-aligned cut separates the evidence's
//! successes from its failures exactly, the boundary runs through that gap,
//! and the exemplars on the query's side of it are the evidence that speaks
//! for the query. A cut found by chance would mislead, so it counts only
//! where a random labelling of the same exemplars, with the same numbers of
//! successes and failures, would have such a cut along some attribute with
//! probability at most `significance` (a bound over the attributes and both
//! orders: 2·D / C(n, minority)). One or two outliers among nine, label
//! noise inside a uniform region, are never cut off this way.
//!
//! The cut is scale-free: it reads each attribute's order alone, as a tree
//! split does, so attributes in unlike units are not compared.

use crate::core::neighbours::Neighbour;

/// Keeps in `evidence` only the exemplars on `query`'s side of the
/// significant exact cut with the widest gap (relative to the evidence's
/// spread along its attribute), if there is one; `location` and `success`
/// read an exemplar by slot.
pub(crate) fn narrow_to_side<'s>(
    query: &[f64],
    evidence: &mut Vec<Neighbour>,
    location: impl Fn(u32) -> &'s [f64],
    success: impl Fn(u32) -> bool,
    significance: f64,
) {
    let n = evidence.len();
    let successes = evidence.iter().filter(|nb| success(nb.slot)).count();
    let minority = successes.min(n - successes);
    if minority == 0 || chance_of_cut(n, minority, query.len()) > significance {
        return;
    }
    let mut order: Vec<(f64, bool)> = Vec::with_capacity(n);
    let mut best: Option<(f64, usize, f64)> = None;
    for d in 0..query.len() {
        order.clear();
        order.extend(evidence.iter().map(|nb| (location(nb.slot)[d], success(nb.slot))));
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let Some(cut) = exact_cut(&order, successes) else {
            continue;
        };
        let spread = order[n - 1].0 - order[0].0;
        let gap = (order[cut].0 - order[cut - 1].0) / spread;
        if best.is_none_or(|(g, _, _)| gap > g) {
            best = Some((gap, d, 0.5 * (order[cut - 1].0 + order[cut].0)));
        }
    }
    if let Some((_, d, at)) = best {
        let below = query[d] < at;
        evidence.retain(|nb| (location(nb.slot)[d] < at) == below);
    }
}

/// The probability bound that a random labelling of `n` exemplars with
/// `minority` of one outcome has an exact cut along one of `dims`
/// attributes: 2·dims orders, each 1 / C(n, minority).
fn chance_of_cut(n: usize, minority: usize, dims: usize) -> f64 {
    let mut ways = 1.0;
    for i in 0..minority {
        ways = ways * (n - i) as f64 / (i + 1) as f64;
    }
    2.0 * dims as f64 / ways
}

/// In `order` (sorted by coordinate, `successes` of them successes), the
/// position `c` where every exemplar before it has one outcome and every one
/// from it the other, with a strict gap in coordinate between `c - 1` and
/// `c`; `None` when no such cut exists.
fn exact_cut(order: &[(f64, bool)], successes: usize) -> Option<usize> {
    let n = order.len();
    let first = order[0].1;
    let cut = if first { successes } else { n - successes };
    let separated = order[..cut].iter().all(|o| o.1 == first) && order[cut..].iter().all(|o| o.1 != first);
    (separated && order[cut - 1].0 < order[cut].0).then_some(cut)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(points: &[([f64; 2], bool)], query: [f64; 2], significance: f64) -> Vec<u32> {
        let mut evidence: Vec<Neighbour> = (0..points.len() as u32)
            .map(|slot| Neighbour {
                d2: 0.0,
                id: u64::from(slot),
                slot,
            })
            .collect();
        narrow_to_side(
            &query,
            &mut evidence,
            |s| &points[s as usize].0[..],
            |s| points[s as usize].1,
            significance,
        );
        evidence.iter().map(|nb| nb.slot).collect()
    }

    /// Five successes at x < 0.5, four failures at x > 0.5, y random-looking.
    fn strip() -> Vec<([f64; 2], bool)> {
        let xs = [0.1, 0.2, 0.3, 0.35, 0.45, 0.55, 0.6, 0.8, 0.9];
        let ys = [0.3, 0.9, 0.1, 0.5, 0.7, 0.2, 0.8, 0.4, 0.6];
        xs.iter().zip(ys).map(|(&x, y)| ([x, y], x < 0.5)).collect()
    }

    #[test]
    fn keeps_the_querys_side_of_a_significant_cut() {
        // 2·2 / C(9, 4) = 4/126 ≈ 0.032.
        assert_eq!(run(&strip(), [0.52, 0.5], 0.05), vec![5, 6, 7, 8]);
        assert_eq!(run(&strip(), [0.48, 0.5], 0.05), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn leaves_evidence_alone_without_a_significant_exact_cut() {
        assert_eq!(run(&strip(), [0.52, 0.5], 0.01).len(), 9);
        let mut noisy = strip();
        noisy[1].1 = false; // a failure among the successes: no exact cut
        assert_eq!(run(&noisy, [0.52, 0.5], 0.05).len(), 9);
        let mut one = strip();
        for p in one.iter_mut().skip(5) {
            p.1 = true;
        }
        one[8].1 = false; // one outlier: 2·2 / C(9, 1) ≈ 0.44
        assert_eq!(run(&one, [0.95, 0.5], 0.05).len(), 9);
    }

    #[test]
    fn needs_a_gap_between_the_sides() {
        let mut tied = strip();
        tied[5].0[0] = 0.45; // a failure at the same x as the last success
        tied[4].0[1] = 0.05; // and no cut along y either
        assert_eq!(run(&tied, [0.52, 0.5], 0.05).len(), 9);
    }

    #[test]
    fn chance_of_cut_is_the_bonferroni_bound() {
        assert!((chance_of_cut(9, 4, 2) - 4.0 / 126.0).abs() < 1e-15);
        assert!((chance_of_cut(9, 1, 2) - 4.0 / 9.0).abs() < 1e-15);
    }
}
