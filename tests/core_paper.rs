//! Tests that tie the core to the paper's figures (Salganicoff 1993).

use darling_grasp::core::{
    DarlingTree, ExemplarStore, Learner, LearnerParams, LearnerValidParams, TrainingSet,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller; enough for test data.
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// Fig. 2: a mixture of a tight Gaussian and a uniform background.
fn mixture(rng: &mut ChaCha8Rng, n: usize) -> TrainingSet {
    let mut set = TrainingSet::new(2);
    for i in 0..n {
        let p = if i % 2 == 0 {
            [0.3 + 0.03 * gaussian(rng), 0.7 + 0.03 * gaussian(rng)]
        } else {
            [rng.random(), rng.random()]
        };
        set.push(&p, rng.random_bool(0.5)).unwrap();
    }
    set
}

#[test]
fn fig2_kd_leaves_hold_b_to_2b_minus_1_exemplars() {
    for b in [1usize, 3, 10, 25] {
        let params = LearnerParams::default().bin_size(b).check().unwrap();
        let set = mixture(&mut rng(b as u64), 5000);
        let tree = DarlingTree::build(&set, &params);
        let mut total = 0;
        for (_, n) in tree.kd_leaves() {
            assert!((b..2 * b).contains(&n), "b = {b}: a k-D leaf holds {n}");
            total += n;
        }
        assert_eq!(total, 5000);
    }
}

#[test]
fn fig2_leaves_shrink_where_density_is_high() {
    let params = LearnerValidParams::default();
    let set = mixture(&mut rng(7), 20_000);
    let tree = DarlingTree::build(&set, &params);
    let (mut dense, mut sparse) = (Vec::new(), Vec::new());
    for (region, _) in tree.kd_leaves() {
        let centre = [
            (region.lower[0] + region.upper[0]) / 2.0,
            (region.lower[1] + region.upper[1]) / 2.0,
        ];
        let r = ((centre[0] - 0.3).powi(2) + (centre[1] - 0.7).powi(2)).sqrt();
        if r < 0.03 {
            dense.push(region.volume());
        } else if r > 0.3 {
            sparse.push(region.volume());
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(dense.len() > 50 && sparse.len() > 50);
    // The cluster is ~ 100x denser than the background, so its bins are far smaller.
    assert!(
        mean(&dense) * 20.0 < mean(&sparse),
        "dense {} vs sparse {}",
        mean(&dense),
        mean(&sparse)
    );
}

/// Fig. 5: unit-circle concept in [-1.5, 1.5]², labels flipped with probability `p_flip`.
fn circle_data(rng: &mut ChaCha8Rng, n: usize, p_flip: f64) -> Vec<([f64; 2], bool)> {
    (0..n)
        .map(|_| {
            let p = [rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5)];
            let truth = p[0] * p[0] + p[1] * p[1] < 1.0;
            (p, truth ^ rng.random_bool(p_flip))
        })
        .collect()
}

fn knn_predict(train: &[([f64; 2], bool)], q: [f64; 2], k: usize) -> bool {
    let mut d: Vec<(f64, bool)> = train
        .iter()
        .map(|(p, s)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2), *s))
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    2 * d[..k].iter().filter(|x| x.1).count() > k
}

#[test]
fn fig5_darling_error_lies_between_1nn_and_10nn_under_label_noise() {
    let params = LearnerValidParams::default();
    let (mut e_darling, mut e_1nn, mut e_10nn) = (0.0, 0.0, 0.0);
    let seeds = 5;
    for seed in 0..seeds {
        let mut r = rng(100 + seed);
        let train = circle_data(&mut r, 2000, 0.2);
        let test = circle_data(&mut r, 1000, 0.0);
        let mut set = TrainingSet::new(2);
        for (p, s) in &train {
            set.push(p, *s).unwrap();
        }
        let tree = DarlingTree::build(&set, &params);
        for (q, truth) in &test {
            e_darling += f64::from(tree.predict(q).unwrap().feasible != *truth);
            e_1nn += f64::from(knn_predict(&train, *q, 1) != *truth);
            e_10nn += f64::from(knn_predict(&train, *q, 10) != *truth);
        }
    }
    let n = (seeds * 1000) as f64;
    let (d, one, ten) = (e_darling / n, e_1nn / n, e_10nn / n);
    assert!(
        ten < d && d < one,
        "10-NN {ten:.3} < DARLING {d:.3} < 1-NN {one:.3} expected"
    );
}

/// Store size after `n` uniform observations in the unit square.
fn store_size_after(n: usize, tau: f64, beta: f64, seed: u64) -> Vec<usize> {
    let params = LearnerParams::default().tau(tau).beta(beta).check().unwrap();
    let mut store = ExemplarStore::new(2);
    let mut r = rng(seed);
    let mut sizes = Vec::new();
    for i in 1..=n {
        store.observe(&[r.random(), r.random()], true, &params).unwrap();
        if i % 10_000 == 0 {
            sizes.push(store.len());
        }
    }
    sizes
}

#[test]
fn fig8_store_size_reaches_an_asymptote() {
    let sizes = store_size_after(20_000, 0.8, 0.01, 1);
    let (at_10k, at_20k) = (sizes[0] as f64, sizes[1] as f64);
    assert!(
        (at_20k - at_10k).abs() <= 0.05 * at_10k,
        "N(10k) = {at_10k}, N(20k) = {at_20k}"
    );
}

#[test]
fn fig8_asymptote_grows_as_tau_rises_and_beta_falls() {
    let asymptote = |tau, beta| store_size_after(20_000, tau, beta, 2)[1];
    let by_tau: Vec<usize> = [0.6, 0.8, 0.9].iter().map(|&t| asymptote(t, 0.01)).collect();
    assert!(
        by_tau.windows(2).all(|w| w[0] < w[1]),
        "τ = .6, .8, .9 → {by_tau:?}"
    );
    let by_beta: Vec<usize> = [0.04, 0.02, 0.01].iter().map(|&b| asymptote(0.8, b)).collect();
    assert!(
        by_beta.windows(2).all(|w| w[0] < w[1]),
        "β = .04, .02, .01 → {by_beta:?}"
    );
}

#[test]
fn old_evidence_where_nothing_new_arrives_keeps_its_weight_forever() {
    let params = LearnerValidParams::default();
    let mut store = ExemplarStore::new(2);
    let mut r = rng(3);
    // Region A is sampled first, below the store's asymptote (about 650 for
    // the paper's τ, β, θ): were A larger, m = β·N would count A's exemplars
    // too and B's neighbourhoods would keep reaching into A (a known
    // weakness of m = β·N, not a locality failure).
    for _ in 0..300 {
        store.observe(&[r.random(), r.random()], true, &params).unwrap();
    }
    let in_a = |p: &[f64]| p[0] <= 1.0;
    let b = |r: &mut ChaCha8Rng| [10.0 + r.random::<f64>(), 10.0 + r.random::<f64>()];
    // The first observations in B find their neighbours in A; after that B feeds itself.
    for _ in 0..200 {
        store.observe(&b(&mut r), false, &params).unwrap();
    }
    let snapshot = |s: &ExemplarStore| -> Vec<(u64, u64)> {
        s.iter()
            .filter(|e| in_a(e.location))
            .map(|e| (e.id, e.weight.to_bits()))
            .collect()
    };
    let before = snapshot(&store);
    assert!(before.len() > 250, "region A still holds {}", before.len());
    for _ in 0..20_000 {
        store.observe(&b(&mut r), false, &params).unwrap();
    }
    assert_eq!(
        snapshot(&store),
        before,
        "A's exemplars and weights must be untouched"
    );
}

#[test]
fn nothing_is_feasible_before_the_first_tree() {
    let params = LearnerParams::default().rebuild_every(50).check().unwrap();
    let mut learner = Learner::new(1, params).unwrap();
    for i in 0..49 {
        let o = learner.observe_and_rebuild(&[i as f64 / 49.0], true).unwrap();
        assert!(!o.rebuild_due);
        let p = learner.predict(&[0.5]).unwrap();
        assert!(!p.feasible && p.interval.is_none() && p.support == 0 && p.region.is_none());
    }
    assert!(learner.observe_and_rebuild(&[0.5], true).unwrap().rebuild_due);
    let p = learner.predict(&[0.5]).unwrap();
    assert!(p.feasible && p.support > 0 && p.interval.unwrap().lower > 0.6);
}

#[test]
fn confident_failure_differs_from_no_evidence() {
    let params = LearnerValidParams::default();
    let mut set = TrainingSet::new(2);
    // Successes near one corner, failures near the other: one k-D leaf whose
    // 2^k split leaves the two off-diagonal quarters empty.
    for i in 0..5 {
        let e = i as f64 * 0.01;
        set.push(&[e, e], true).unwrap();
        set.push(&[1.0 - e, 1.0 - e], false).unwrap();
    }
    let tree = DarlingTree::build(&set, &params);
    let fail = tree.predict(&[0.99, 0.99]).unwrap();
    assert!(!fail.feasible && fail.support == 5 && fail.interval.unwrap().upper < 0.4);
    let ok = tree.predict(&[0.01, 0.01]).unwrap();
    assert!(ok.feasible && ok.support == 5 && ok.interval.unwrap().lower > 0.6);
    let empty = tree.predict(&[0.9, 0.1]).unwrap();
    assert!(!empty.feasible && empty.support == 0 && empty.interval.is_none());
}

#[test]
fn nearest_neighbours_match_brute_force() {
    let params = LearnerParams::default().beta(0.02).check().unwrap();
    let mut store = ExemplarStore::new(2);
    let mut r = rng(9);
    for step in 0..5000 {
        let p = if step % 3 == 0 {
            [r.random_range(0..4) as f64, r.random_range(0..4) as f64]
        } else {
            [r.random(), r.random()]
        };
        store.observe(&p, true, &params).unwrap();
        let q = [r.random::<f64>() * 4.0, r.random::<f64>() * 4.0];
        let m = 1 + step % 17;
        let mut brute: Vec<(f64, u64)> = store
            .iter()
            .map(|e| {
                (
                    (q[0] - e.location[0]) * (q[0] - e.location[0])
                        + (q[1] - e.location[1]) * (q[1] - e.location[1]),
                    e.id,
                )
            })
            .collect();
        brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        brute.truncate(m);
        let got: Vec<u64> = store.nearest(&q, m).unwrap().iter().map(|e| e.id).collect();
        let want: Vec<u64> = brute.iter().map(|b| b.1).collect();
        assert_eq!(got, want, "step {step}, m = {m}");
    }
}

/// Above `max_split_dims` dimensions a 2^k split halves only the widest sides
/// of the region (ties: lowest index), so a 6-D region gets 4 children, not 64.
#[test]
fn high_dimensional_splits_halve_only_the_widest_sides() {
    let params = LearnerParams::default().max_split_dims(2).check().unwrap();
    let widths = [1.0, 0.1, 0.1, 1.0, 0.1, 1.0];
    let mut set = TrainingSet::new(6);
    // Corners of the box: successes where x0 is low, failures where it is
    // high; fewer than 2·b points, so a single k-D leaf holds them all.
    for i in 0..8u32 {
        let p: Vec<f64> = (0..6)
            .map(|d| if (i >> (d % 3)) & 1 == 1 { widths[d] } else { 0.0 })
            .collect();
        set.push(&p, p[0] == 0.0).unwrap();
    }
    let tree = DarlingTree::build(&set, &params);
    let leaves: Vec<_> = tree.leaves().collect();
    assert_eq!(leaves.len(), 4, "one split of two dimensions");
    for leaf in &leaves {
        let w: Vec<f64> = (0..6)
            .map(|d| leaf.region.upper[d] - leaf.region.lower[d])
            .collect();
        assert_eq!(
            w,
            vec![0.5, 0.1, 0.1, 0.5, 0.1, 1.0],
            "halved along dims 0 and 3 only"
        );
    }
    let full = DarlingTree::build(&set, &LearnerParams::default().max_split_dims(6).check().unwrap());
    assert_eq!(full.leaves().count(), 64, "a full 2^6 split when allowed");
}
