//! The optimised store and tree against the naive reference implementations
//! of `darling_grasp::test_utils`, on seeded data.
//!
//! After every observation the optimised [`ExemplarStore`] must hold exactly
//! the exemplars of [`NaiveStore`] — same ids, outcomes, locations and weights
//! to the bit — and report the same decays and deletions. Every few
//! observations both stores must give the same m nearest neighbours, in the
//! same order, at random queries for random m; and both trees, built over the
//! two stores, must have the same regions with the same labels and give the
//! same prediction at random queries and at every stored point (where ties
//! with split thresholds and midpoints happen). The data cover k = 1..6 and
//! the cases where a fast path most easily parts from the specification:
//! uniform points, dense clusters, points on a coarse grid (many coincide,
//! many share the coordinate a split lands on), and a set where every point
//! is identical.

use darling_grasp::core::{DarlingTree, ExemplarStore, LearnerParams, LearnerValidParams, TrainingSet};
use darling_grasp::test_utils::{
    NaiveStore, NaiveTree, Sample, gaussian_mixture, grid_points, gripper_queries, gripper_stream,
    uniform_points,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One oracle case: a stream, the parameters, and how often to compare trees.
struct Case {
    name: String,
    stream: Sample,
    params: LearnerValidParams,
    tree_every: usize,
}

/// Random but valid parameters, leaning towards the values that stress the
/// code: large β (big neighbourhoods), θ near 1 (deletions every step),
/// tiny bins (deep k-D trees), few split dimensions for k > 2.
fn random_params(rng: &mut ChaCha8Rng, dims: usize) -> LearnerValidParams {
    let pick = |rng: &mut ChaCha8Rng, options: &[f64]| options[rng.random_range(0..options.len())];
    let p_min = pick(rng, &[0.5, 0.6, 0.8]);
    LearnerParams::default()
        .alpha(pick(rng, &[0.05, 0.5, 0.9]))
        .p_min(p_min)
        .p_max(pick(rng, &[0.2, 0.4, 0.5]).min(p_min))
        .tau(pick(rng, &[0.5, 0.8, 0.95, 1.0]))
        .beta(pick(rng, &[0.01, 0.05, 0.2, 1.0]))
        .theta(pick(rng, &[0.3, 0.5, 0.9, 1.0]))
        .bin_size([1, 2, 3, 5, 10][rng.random_range(0..5)])
        .max_depth([0, 1, 3, 6][rng.random_range(0..4)])
        .max_split_dims(rng.random_range(1..=dims.clamp(1, 4)))
        .check()
        .expect("valid by construction")
}

/// The cases over `dims` attributes: each data kind under the paper's
/// defaults and under one random parameter set.
fn cases(dims: usize) -> Vec<Case> {
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_213 + dims as u64);
    let n = 400;
    let streams = [
        ("uniform", uniform_points(n, dims, 0.1, rng.random())),
        ("clustered", gaussian_mixture(n, dims, 3, 0.02, 0.1, rng.random())),
        ("grid", grid_points(n, dims, 4, 0.5, rng.random())),
        ("identical", grid_points(n / 2, dims, 1, 0.7, rng.random())),
    ];
    let mut cases = Vec::new();
    for (kind, stream) in streams {
        for variant in 0..2 {
            let params = if variant == 0 {
                LearnerValidParams::default()
            } else {
                random_params(&mut rng, dims)
            };
            cases.push(Case {
                name: format!("{kind} k={dims} variant {variant} {params:?}"),
                stream: stream.clone(),
                params,
                tree_every: 50,
            });
        }
    }
    cases
}

macro_rules! oracle_tests {
    ($($name:ident: $dims:expr,)*) => {$(
        #[test]
        fn $name() {
            for case in cases($dims) {
                run_case(&case);
            }
        }
    )*};
}

oracle_tests! {
    store_and_tree_equal_naive_k1: 1,
    store_and_tree_equal_naive_k2: 2,
    store_and_tree_equal_naive_k3: 3,
    store_and_tree_equal_naive_k4: 4,
    store_and_tree_equal_naive_k5: 5,
    store_and_tree_equal_naive_k6: 6,
}

#[test]
fn store_and_tree_equal_naive_on_the_gripper_stream() {
    run_case(&Case {
        name: "gripper stream with jam".into(),
        stream: gripper_stream(1500, Some(750), 7),
        params: LearnerValidParams::default(),
        tree_every: 100,
    });
}

fn run_case(case: &Case) {
    let dims = case.stream.dims;
    let mut ours = ExemplarStore::new(dims);
    let mut naive = NaiveStore::new(dims);
    let mut rng = ChaCha8Rng::seed_from_u64(case.stream.len() as u64);
    for i in 0..case.stream.len() {
        let (p, s) = (case.stream.location(i), case.stream.successes[i]);
        let got = ours.observe(p, s, &case.params).expect("valid point");
        let want = naive.observe(p, s, &case.params);
        assert_eq!(got, want, "{}: observation {i}", case.name);
        assert_same_store(&ours, &naive, &case.name, i);
        if (i + 1) % case.tree_every == 0 || i + 1 == case.stream.len() {
            let queries = random_queries(&mut rng, &case.stream, 100);
            assert_same_neighbours(&mut ours, &naive, &queries[..100], &mut rng, &case.name);
            assert_same_tree(
                &ours.training_set(),
                &naive.training_set(),
                &case.params,
                &queries,
                &format!("{} after {} observations", case.name, i + 1),
            );
        }
    }
}

fn assert_same_store(ours: &ExemplarStore, naive: &NaiveStore, name: &str, step: usize) {
    assert_eq!(ours.len(), naive.len(), "{name}: size after observation {step}");
    let mut got: Vec<_> = ours.iter().collect();
    got.sort_by_key(|e| e.id);
    for (g, w) in got.iter().zip(naive.exemplars()) {
        assert!(
            g.id == w.id
                && g.success == w.success
                && g.weight.to_bits() == w.weight.to_bits()
                && g.location == w.location.as_slice(),
            "{name}: after observation {step}: {g:?} != {w:?}"
        );
    }
}

/// The m nearest at arbitrary queries, for m from 1 to beyond the store's
/// size, in the same order (nearest first, ties older first).
fn assert_same_neighbours(
    ours: &mut ExemplarStore,
    naive: &NaiveStore,
    queries: &[Vec<f64>],
    rng: &mut ChaCha8Rng,
    name: &str,
) {
    for q in queries {
        let m = rng.random_range(1..=naive.len() + 2);
        let got: Vec<u64> = ours
            .nearest(q, m)
            .expect("valid query")
            .iter()
            .map(|e| e.id)
            .collect();
        let want: Vec<u64> = naive
            .nearest(q, m)
            .iter()
            .map(|&(_, i)| naive.exemplars()[i].id)
            .collect();
        assert_eq!(got, want, "{name}: {m} nearest of {q:?}");
    }
}

/// Queries uniform in the stream's bounding box widened by a quarter on each
/// side (so some fall outside the root box), plus every point of the stream
/// itself (which land exactly on thresholds and midpoints).
fn random_queries(rng: &mut ChaCha8Rng, stream: &Sample, n: usize) -> Vec<Vec<f64>> {
    let dims = stream.dims;
    let mut lo = vec![f64::INFINITY; dims];
    let mut hi = vec![f64::NEG_INFINITY; dims];
    for i in 0..stream.len() {
        for (d, &v) in stream.location(i).iter().enumerate() {
            lo[d] = lo[d].min(v);
            hi[d] = hi[d].max(v);
        }
    }
    let mut queries: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..dims)
                .map(|d| {
                    let pad = (hi[d] - lo[d]).max(1e-3) / 4.0;
                    rng.random_range(lo[d] - pad..hi[d] + pad)
                })
                .collect()
        })
        .collect();
    queries.extend((0..stream.len()).map(|i| stream.location(i).to_vec()));
    queries
}

fn assert_same_tree(
    ours: &TrainingSet,
    naive: &TrainingSet,
    params: &LearnerValidParams,
    queries: &[Vec<f64>],
    name: &str,
) {
    let tree = DarlingTree::build(ours, params);
    let reference = NaiveTree::build(naive, params);
    type Leaf = (Vec<u64>, Vec<u64>, bool, u32, u32, Option<(u64, u64)>);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut got: Vec<Leaf> = tree
        .leaves()
        .map(|l| {
            let i = l.label.interval.map(|i| (i.lower.to_bits(), i.upper.to_bits()));
            (
                bits(l.region.lower),
                bits(l.region.upper),
                l.label.feasible,
                l.label.successes,
                l.label.support,
                i,
            )
        })
        .collect();
    let mut want: Vec<Leaf> = reference
        .leaves()
        .iter()
        .map(|l| {
            let i = l.label.interval.map(|i| (i.lower.to_bits(), i.upper.to_bits()));
            (
                bits(l.lower),
                bits(l.upper),
                l.label.feasible,
                l.label.successes,
                l.label.support,
                i,
            )
        })
        .collect();
    got.sort();
    want.sort();
    assert_eq!(got, want, "{name}: regions and labels");
    for q in queries {
        let p = tree.predict(q).expect("valid query");
        let r = reference.predict(q);
        let region = p.region.expect("a built tree always has a region");
        assert_eq!(
            (
                p.feasible,
                p.interval,
                p.support,
                p.successes,
                region.lower,
                region.upper
            ),
            (
                r.label.feasible,
                r.label.interval,
                r.label.support,
                r.label.successes,
                r.lower,
                r.upper
            ),
            "{name}: prediction at {q:?}"
        );
    }
}

#[test]
fn empty_and_single_point_trees_agree() {
    let params = LearnerValidParams::default();
    for dims in 1..=6 {
        let mut set = TrainingSet::new(dims);
        let queries = vec![vec![0.0; dims], vec![-1.0; dims], vec![1.0; dims]];
        assert_same_tree(&set, &set, &params, &queries, &format!("empty k={dims}"));
        set.push(&vec![0.5; dims], true).unwrap();
        assert_same_tree(&set, &set, &params, &queries, &format!("single k={dims}"));
    }
}

#[test]
fn gripper_queries_agree_on_a_large_gripper_tree() {
    let params = LearnerValidParams::default();
    let set = gripper_stream(20_000, None, 3).training_set(usize::MAX);
    let queries: Vec<Vec<f64>> = {
        let q = gripper_queries(2000, 3);
        (0..q.len()).map(|i| q.location(i).to_vec()).collect()
    };
    assert_same_tree(&set, &set, &params, &queries, "gripper 20,000");
}

/// The reference itself, on cases small enough to work out by hand.
mod reference {
    use super::*;

    fn one_dim(values: &[f64], bin_size: usize) -> Vec<(f64, f64)> {
        let params = LearnerParams::default()
            .bin_size(bin_size)
            .max_depth(0)
            .check()
            .unwrap();
        let mut set = TrainingSet::new(1);
        for &v in values {
            set.push(&[v], true).unwrap();
        }
        let tree = NaiveTree::build(&set, &params);
        let mut boxes: Vec<(f64, f64)> = tree.leaves().iter().map(|l| (l.lower[0], l.upper[0])).collect();
        boxes.sort_by(|a, b| a.0.total_cmp(&b.0));
        boxes
    }

    #[test]
    fn median_threshold_is_midway_between_the_middle_values() {
        assert_eq!(one_dim(&[3.0, 0.0, 2.0, 1.0], 2), vec![(0.0, 1.5), (1.5, 3.0)]);
        // Odd count: the left half gets ⌊n/2⌋.
        assert_eq!(
            one_dim(&[0.0, 1.0, 2.0, 3.0, 4.0], 2),
            vec![(0.0, 1.5), (1.5, 4.0)]
        );
    }

    #[test]
    fn tied_median_splits_next_to_the_run_on_the_balanced_side() {
        // Sorted 0 1 1 1 1 2, half = 3: below the run leaves 1 left, above it
        // 5; |3 − 1| = |5 − 3|, so the tie goes below.
        assert_eq!(
            one_dim(&[1.0, 0.0, 1.0, 2.0, 1.0, 1.0], 3),
            vec![(0.0, 0.5), (0.5, 2.0)]
        );
        // Sorted 0 1 1 1 1 1 1 2 2 2, half = 5: below leaves 1, above 7.
        assert_eq!(
            one_dim(&[0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0], 5),
            vec![(0.0, 1.5), (1.5, 2.0)]
        );
    }

    #[test]
    fn coincident_points_make_one_leaf() {
        assert_eq!(one_dim(&[2.0; 50], 1), vec![(2.0, 2.0)]);
    }

    #[test]
    fn brute_force_neighbours_break_ties_older_first() {
        let params = LearnerParams::default().beta(1.0).check().unwrap();
        let mut store = NaiveStore::new(1);
        for v in [1.0, -1.0, 1.0, 0.0] {
            store.observe(&[v], true, &params);
        }
        let ids: Vec<u64> = store
            .nearest(&[0.0], 4)
            .iter()
            .map(|&(_, i)| store.exemplars()[i].id)
            .collect();
        assert_eq!(ids, vec![3, 0, 1, 2]);
    }
}

/// The improved variant's live answer (a search in the store's changing
/// index, the change-episode rule, the interval and label over the same
/// evidence) against a brute-force reading of the exemplars, at random
/// queries and at stored points, through a concept change that raises the
/// alarm, between rebuilds and after them.
#[test]
fn improved_live_answers_equal_a_brute_force_reading_of_the_store() {
    use darling_grasp::core::{Learner, Variant};
    let (mut episodes, mut cuts) = (0, 0);
    for (dims, seed, k, min_new) in [
        (2, 1, 9, 3),
        (3, 2, 5, 1),
        (1, 3, 15, 15),
        (4, 4, 1, 1),
        (6, 5, 64, 7),
    ] {
        let params = LearnerParams::default()
            .variant(Variant::Improved)
            .answer_neighbours(k)
            .answer_min_new(min_new)
            .check()
            .unwrap();
        let mut learner = Learner::new(dims, params.clone()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for step in 0..2500 {
            let x: Vec<f64> = (0..dims).map(|_| rng.random::<f64>()).collect();
            // The concept flips halfway (and at a coarse grid, points coincide).
            let x: Vec<f64> = if step % 5 == 0 {
                x.iter().map(|v| (v * 4.0).round() / 4.0).collect()
            } else {
                x
            };
            let success = (x[0] < 0.5) ^ (step >= 1250);
            learner.observe_and_rebuild(&x, success).unwrap();
            if step % 13 != 0 {
                continue;
            }
            let since = learner.training_set().since_change().map_or(0, |s| s.len());
            episodes += usize::from(since > 0);
            let mut queries: Vec<Vec<f64>> = (0..8)
                .map(|_| (0..dims).map(|_| rng.random_range(-0.2..1.2)).collect())
                .collect();
            queries.extend(learner.exemplars().take(4).map(|e| e.location.to_vec()));
            for q in &queries {
                let ours = learner.predict(q).unwrap();
                let naive = naive_live(&learner, &params, since, q, &mut cuts);
                assert_eq!(
                    (ours.feasible, ours.successes, ours.support, ours.interval),
                    naive,
                    "dims {dims} seed {seed} step {step} query {q:?}"
                );
            }
        }
        assert!(
            episodes > 0,
            "dims {dims} seed {seed}: the change never raised the alarm"
        );
    }
    assert!(cuts > 0, "no answer was narrowed by a boundary cut");
}

/// (feasible, successes, support, interval) from every exemplar: sorted by
/// (squared distance, id), the first k; during an episode (`since` newest
/// exemplars) the first k new ones among the first `answer_reach`·k (at
/// most 64) when at least `min_new` of those are new; then, where one
/// attribute's order separates the successes from the failures with a gap
/// and a random labelling would do so with probability at most
/// `answer_split` (2·dims / C(n, minority)), the query's side of the
/// widest such gap.
fn naive_live(
    learner: &darling_grasp::core::Learner,
    params: &LearnerValidParams,
    since: usize,
    q: &[f64],
    cuts: &mut usize,
) -> (bool, u32, u32, Option<darling_grasp::core::Interval>) {
    let mut all: Vec<(f64, u64, bool, Vec<f64>)> = learner
        .exemplars()
        .map(|e| {
            (
                e.location
                    .iter()
                    .zip(q)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>(),
                e.id,
                e.success,
                e.location.to_vec(),
            )
        })
        .collect();
    let mut ids: Vec<u64> = all.iter().map(|e| e.1).collect();
    ids.sort_unstable();
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let k = params.answer_neighbours();
    if since > 0 {
        let start = ids[ids.len() - since];
        all.truncate((params.rules().answer_reach() * k).min(64));
        let new = all.iter().filter(|e| e.1 >= start).count();
        if new >= params.answer_min_new() {
            all.retain(|e| e.1 >= start);
        }
    }
    all.truncate(k);
    *cuts += usize::from(naive_cut(&mut all, q, params.rules().answer_split()));
    let n = all.len() as u32;
    let x = all.iter().filter(|e| e.2).count() as u32;
    let interval = darling_grasp::core::wilson_interval(u64::from(x), u64::from(n), params.coefficient());
    let feasible = interval.is_some_and(|i| {
        if i.lower > params.p_min() {
            true
        } else if i.upper < params.p_max() {
            false
        } else {
            2 * x > n
        }
    });
    (feasible, x, n, interval)
}

/// The boundary cut of the live answer, by brute force over every attribute
/// and every position.
fn naive_cut(all: &mut Vec<(f64, u64, bool, Vec<f64>)>, q: &[f64], significance: f64) -> bool {
    let n = all.len();
    let successes = all.iter().filter(|e| e.2).count();
    let minority = successes.min(n - successes);
    if minority == 0 {
        return false;
    }
    let ways: f64 = (0..minority).map(|i| (n - i) as f64 / (i + 1) as f64).product();
    if 2.0 * q.len() as f64 / ways > significance {
        return false;
    }
    let mut best: Option<(f64, usize, f64)> = None;
    for d in 0..q.len() {
        let mut v: Vec<(f64, bool)> = all.iter().map(|e| (e.3[d], e.2)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        for c in 1..n {
            let below: Vec<bool> = v[..c].iter().map(|e| e.1).collect();
            let above: Vec<bool> = v[c..].iter().map(|e| e.1).collect();
            let pure = below.iter().all(|&b| b == below[0])
                && above.iter().all(|&b| b != below[0])
                && v[c - 1].0 < v[c].0;
            if pure {
                let gap = (v[c].0 - v[c - 1].0) / (v[n - 1].0 - v[0].0);
                if best.is_none_or(|(g, _, _)| gap > g) {
                    best = Some((gap, d, 0.5 * (v[c - 1].0 + v[c].0)));
                }
            }
        }
    }
    let Some((_, d, at)) = best else {
        return false;
    };
    let side = q[d] < at;
    all.retain(|e| (e.3[d] < at) == side);
    true
}
