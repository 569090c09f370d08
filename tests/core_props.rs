//! Invariants of the core, checked with proptest on random inputs.

use std::collections::{HashMap, HashSet};

use darling_grasp::core::{
    DarlingTree, ExemplarStore, Learner, LearnerParams, Prediction, Region, TrainingSet, Variant,
    wilson_interval,
};
use proptest::prelude::*;

/// Points on a coarse grid (many ties and duplicates) or continuous.
fn points(k: usize, max_n: usize) -> impl Strategy<Value = Vec<(Vec<f64>, bool)>> {
    let grid =
        prop::collection::vec((prop::collection::vec(0u8..6, k), any::<bool>()), 0..max_n).prop_map(|v| {
            v.into_iter()
                .map(|(p, s)| (p.into_iter().map(f64::from).collect(), s))
                .collect()
        });
    let continuous = prop::collection::vec(
        (prop::collection::vec(-10.0f64..10.0, k), any::<bool>()),
        0..max_n,
    );
    prop_oneof![grid, continuous]
}

fn set_of(points: &[(Vec<f64>, bool)], k: usize) -> TrainingSet {
    let mut set = TrainingSet::new(k);
    for (p, s) in points {
        set.push(p, *s).unwrap();
    }
    set
}

/// Half-open membership, closed in dimensions where the whole tree is flat.
fn holds(region: &Region<'_>, root: &Region<'_>, q: &[f64]) -> bool {
    (0..q.len()).all(|d| {
        if root.lower[d] == root.upper[d] {
            q[d] == region.lower[d]
        } else {
            region.lower[d] <= q[d] && q[d] < region.upper[d]
        }
    })
}

/// One coherent answer: p− > p_min implies feasible, p+ < p_max implies
/// infeasible, the interval is eq. 2's over `successes` of `support`, and no
/// evidence is support 0 with no interval (NaN bounds on the wire) and not feasible.
fn assert_coherent(
    p: &Prediction<'_>,
    params: &darling_grasp::core::LearnerValidParams,
) -> Result<(), TestCaseError> {
    prop_assert!(p.successes <= p.support);
    match p.interval {
        None => {
            prop_assert_eq!(p.support, 0);
            prop_assert!(!p.feasible);
        }
        Some(i) => {
            prop_assert!(p.support > 0);
            let expected =
                wilson_interval(u64::from(p.successes), u64::from(p.support), params.coefficient());
            prop_assert_eq!(Some(i), expected);
            if i.lower > params.p_min() {
                prop_assert!(
                    p.feasible,
                    "p_lower {} > p_min {} but infeasible",
                    i.lower,
                    params.p_min()
                );
            }
            if i.upper < params.p_max() {
                prop_assert!(
                    !p.feasible,
                    "p_upper {} < p_max {} but feasible",
                    i.upper,
                    params.p_max()
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_answer_of_both_variants_is_coherent(
        (k, data) in (1usize..5).prop_flat_map(|k| (Just(k), points(k, 250))),
        queries in prop::collection::vec(prop::collection::vec(-12.0f64..12.0, 4), 1..8),
        rebuild_every in 1usize..60,
        thresholds in (0.0f64..=1.0, 0.0f64..=1.0),
        alpha in 0.01f64..0.99,
        improved in any::<bool>(),
        neighbours in 1usize..20,
    ) {
        let (p_min, p_max) = if thresholds.0 >= thresholds.1 { thresholds } else { (thresholds.1, thresholds.0) };
        let variant = if improved { Variant::Improved } else { Variant::Paper };
        let params = LearnerParams::default()
            .variant(variant)
            .rebuild_every(rebuild_every)
            .p_min(p_min)
            .p_max(p_max)
            .alpha(alpha)
            .answer_neighbours(neighbours)
            .answer_min_new(neighbours.min(3))
            .check()
            .unwrap();
        let mut learner = Learner::new(k, params.clone()).unwrap();
        // Every answer, before the first tree, between rebuilds and after them.
        for (p, s) in &data {
            for q in &queries {
                assert_coherent(&learner.predict(&q[..k]).unwrap(), &params)?;
            }
            learner.observe_and_rebuild(p, *s).unwrap();
        }
        for q in &queries {
            assert_coherent(&learner.predict(&q[..k]).unwrap(), &params)?;
        }
    }

    #[test]
    fn every_point_lies_in_exactly_one_region(
        (k, data) in (1usize..6).prop_flat_map(|k| (Just(k), points(k, 300))),
        bin in 1usize..8,
        split_dims in 1usize..5,
        fractions in prop::collection::vec(prop::collection::vec(0.0f64..1.0, 5), 20),
    ) {
        let params = LearnerParams::default().bin_size(bin).max_split_dims(split_dims).check().unwrap();
        let tree = DarlingTree::build(&set_of(&data, k), &params);
        let root = tree.root_region();
        // Random points strictly inside the root box, plus every region's lower corner.
        let mut queries: Vec<Vec<f64>> = fractions.iter().map(|f| {
            (0..k).map(|d| root.lower[d] + f[d] * (root.upper[d] - root.lower[d])).collect()
        }).collect();
        queries.extend(tree.leaves().map(|l| l.region.lower.to_vec()));
        for q in queries {
            if (0..k).any(|d| root.lower[d] < root.upper[d] && q[d] >= root.upper[d]) {
                continue;
            }
            let holders: Vec<_> = tree.leaves().filter(|l| holds(&l.region, &root, &q)).collect();
            prop_assert_eq!(holders.len(), 1, "query {:?}", q);
            let predicted = tree.predict(&q).unwrap();
            prop_assert_eq!(predicted.region.unwrap(), holders[0].region);
        }
        let support: usize = tree.leaves().map(|l| l.label.support as usize).sum();
        prop_assert_eq!(support, data.len());
    }

    #[test]
    fn interval_brackets_the_observed_rate(n in 1u64..5000, x_frac in 0.0f64..=1.0, alpha in 0.001f64..0.999) {
        let x = ((n as f64) * x_frac).round() as u64;
        let g = darling_grasp::core::Confidence::new(alpha).unwrap().coefficient();
        let i = wilson_interval(x, n, g).unwrap();
        let rate = x as f64 / n as f64;
        prop_assert!(0.0 <= i.lower && i.lower <= rate && rate <= i.upper && i.upper <= 1.0, "{:?} around {}", i, rate);
    }

    #[test]
    fn weights_never_increase_and_deleted_exemplars_never_return(
        data in points(2, 400),
        tau in 0.05f64..=1.0,
        beta in 0.005f64..=1.0,
        theta in 0.05f64..=1.0,
    ) {
        let params = LearnerParams::default().tau(tau).beta(beta).theta(theta).check().unwrap();
        let mut store = ExemplarStore::new(2);
        let mut weights: HashMap<u64, f64> = HashMap::new();
        let mut deleted: HashSet<u64> = HashSet::new();
        for (p, s) in &data {
            let (id, _) = store.observe(p, *s, &params).unwrap();
            let now: HashMap<u64, f64> = store.iter().map(|e| (e.id, e.weight)).collect();
            for (old, w) in &weights {
                match now.get(old) {
                    Some(w_now) => prop_assert!(w_now <= w, "exemplar {} rose from {} to {}", old, w, w_now),
                    None => { deleted.insert(*old); }
                }
            }
            for (e, w) in &now {
                prop_assert!(!deleted.contains(e), "exemplar {} came back", e);
                prop_assert!(*w >= theta || *e == id);
            }
            prop_assert_eq!(now.get(&id), Some(&1.0));
            prop_assert_eq!(now.len(), store.len());
            weights = now;
        }
    }
}
