//! A learner rebuilt with `Learner::from_parts(learner.store_parts(), ..)`
//! (the store and the improved forgetting's state beside it) must
//! continue exactly like the original: same parts after every following
//! observation, same ids and forgetting counts, same neighbours, same trees.
//! This is what a restore of the feasibility node (newest snapshot + journal
//! suffix) relies on to equal a full replay of the journal.
//!
//! The streams are clustered (forgetting deletes, slots are re-used, often in
//! the same observation), partly on a coarse grid (coincident points, ties,
//! several reaches of one observation), and the sampled region shifts over
//! time (the improved variant's recently-reached count grows and shrinks, and
//! reach events expire). `DARLING_PARTS_HEAVY=1` runs many more cases (use
//! `--release`: about a minute).

use darling_grasp::core::{DarlingTree, Learner, LearnerParams, LearnerValidParams, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One stream: observations, and the parameters in force for each
/// (a parameter change mid-stream, as the node allows, changes the window).
struct Stream {
    dims: usize,
    points: Vec<(Vec<f64>, bool)>,
    params: Vec<usize>,
}

fn params_sets() -> Vec<(&'static str, LearnerParams)> {
    let d = LearnerParams::default;
    vec![
        ("default", d()),
        ("beta0.05", d().beta(0.05)),
        ("beta0.2_tau0.6", d().beta(0.2).tau(0.6)),
        ("tau0.9_theta0.7", d().tau(0.9).theta(0.7)),
        ("beta0.02_tau0.5_theta0.3", d().beta(0.02).tau(0.5).theta(0.3)),
        ("beta1_tau0.95_theta0.9", d().beta(1.0).tau(0.95).theta(0.9)),
    ]
}

fn valid(p: &LearnerParams, variant: Variant) -> LearnerValidParams {
    p.clone().variant(variant).check().expect("valid parameters")
}

/// Extents in metres like the gripper's trials (0.005 m to 0.1 m), around a
/// few cluster centres that take turns being sampled.
fn stream(rng: &mut ChaCha8Rng, dims: usize, n: usize, switch_params: bool) -> Stream {
    let clusters: Vec<Vec<f64>> = (0..rng.random_range(1..=5))
        .map(|_| (0..dims).map(|_| rng.random_range(0.005..0.1)).collect())
        .collect();
    let spread: f64 = [0.0005, 0.002, 0.01][rng.random_range(0..3)];
    let grid: Option<f64> = [None, Some(0.001), Some(0.005)][rng.random_range(0..3)];
    let threshold = rng.random_range(0.02..0.08);
    let mut active = 0;
    let mut points: Vec<(Vec<f64>, bool)> = Vec::with_capacity(n);
    let mut params = Vec::with_capacity(n);
    let mut param_set = 0;
    for i in 0..n {
        // Phases: one cluster mostly, sometimes a mix of all.
        if rng.random_bool(0.002) {
            active = rng.random_range(0..clusters.len());
        }
        if switch_params && rng.random_bool(0.001) {
            param_set = 1 - param_set;
        }
        let c = if rng.random_bool(0.8) {
            &clusters[active]
        } else {
            &clusters[rng.random_range(0..clusters.len())]
        };
        let p: Vec<f64> = c
            .iter()
            .map(|&x| {
                let v: f64 = x + spread * (rng.random::<f64>() - 0.5) * 2.0;
                let v = match grid {
                    Some(g) => (v / g).round() * g,
                    None => v,
                };
                v.clamp(0.001, 0.1)
            })
            .collect();
        // Some exact repeats of recent points (coincident observations).
        let p = if i > 0 && rng.random_bool(0.05) {
            points[rng.random_range(i.saturating_sub(20)..i)].0.clone()
        } else {
            p
        };
        let success = (p[0] < threshold) ^ rng.random_bool(0.1);
        points.push((p, success));
        params.push(param_set);
    }
    Stream { dims, points, params }
}

/// How much of what matters a run exercised.
#[derive(Debug, Default)]
struct Coverage {
    cases: usize,
    clones: usize,
    /// Observation steps at which a copy and the original were compared.
    compared: usize,
    /// Observations that deleted (and then re-used a just-freed slot).
    deleting: usize,
    /// Observations that reached several exemplars at one time.
    multi_reach: usize,
    /// Live exemplars whose recently-reached mark expired.
    expired: usize,
    /// Observations under the second parameter set.
    switched: usize,
}

fn counted(reached: &[Option<u64>]) -> usize {
    reached.iter().filter(|r| r.is_some()).count()
}

#[allow(clippy::too_many_arguments)]
fn run_case(
    seed: u64,
    dims: usize,
    variant: Variant,
    name: &str,
    base: &LearnerParams,
    n: usize,
    clones: usize,
    cov: &mut Coverage,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let switch = rng.random_bool(0.3);
    let s = stream(&mut rng, dims, n, switch);
    let other = if variant == Variant::Paper {
        Variant::Improved
    } else {
        Variant::Paper
    };
    // The second parameter set: the other variant and a larger beta, so both
    // the window and the rule for m change mid-stream.
    let beta = base.clone().check().expect("valid").beta();
    let sets = [
        valid(base, variant),
        valid(&base.clone().beta((beta * 3.0).min(1.0)), other),
    ];
    let window = |set: &LearnerValidParams| {
        darling_grasp::core::forgetting::improved::recently_reached::window(set.rules(), set.beta())
    };
    // Long enough for every reach a copy started with to expire, twice.
    let horizon = 2 * window(&sets[0]).max(window(&sets[1])) as usize + 20;
    let mut original = Learner::new(s.dims, sets[0].clone()).unwrap();
    // Clone points: early ones (small stores, first expiries) and random ones.
    let mut at: Vec<usize> = (0..clones).map(|_| rng.random_range(0..n)).collect();
    at.extend([0, 1, 3, 40]);
    at.sort_unstable();
    at.dedup();
    let last_at = at[at.len() - 1];
    let mut copies: Vec<(usize, Learner)> = Vec::new();
    let ctx = |k: usize, i: usize| {
        format!(
            "seed {seed}, dims {dims}, {variant:?}, {name}: clone before observation {k}, observation {i}"
        )
    };
    let restore = |parts: &darling_grasp::core::forgetting::StoreParts, params: &LearnerValidParams| {
        Learner::from_parts(parts.clone(), 0, params.clone())
    };
    let mut before = original.store_parts();
    for (i, ((p, success), &set)) in s.points.iter().zip(&s.params).enumerate() {
        if at.binary_search(&i).is_ok() {
            let copy = restore(&before, &sets[0]).unwrap_or_else(|e| panic!("{}: {e}", ctx(i, i)));
            assert_eq!(
                copy.store_parts(),
                before,
                "{}: parts do not round-trip",
                ctx(i, i)
            );
            copies.push((i, copy));
            cov.clones += 1;
        }
        let params = &sets[set];
        original.set_params(params.clone());
        let want = original.observe(p, *success).unwrap();
        let parts = original.store_parts();
        for (k, copy) in &mut copies {
            copy.set_params(params.clone());
            let got = copy.observe(p, *success).unwrap();
            assert_eq!(
                got.forgotten,
                want.forgotten,
                "{}: observe returned differently",
                ctx(*k, i)
            );
            assert_eq!(got.id, want.id, "{}: observe returned differently", ctx(*k, i));
            assert_eq!(copy.store_parts(), parts, "{}: parts differ", ctx(*k, i));
            assert_eq!(copy.len(), original.len(), "{}", ctx(*k, i));
            cov.compared += 1;
        }
        // Coverage of the original's step.
        let forgotten = want.forgotten;
        cov.deleting += usize::from(forgotten.deleted > 0);
        cov.multi_reach += usize::from(forgotten.decayed > 1);
        cov.switched += set;
        cov.expired += (0..before.alive.len())
            .filter(|&s| parts.alive[s] && before.reached[s].is_some() && parts.reached[s].is_none())
            .count();
        debug_assert!(counted(&parts.reached) <= original.len());
        if i % 500 == 499 {
            for (k, copy) in &mut copies {
                let ids = |l: &Learner| -> Vec<u64> {
                    let mut store = l.store().clone();
                    store.nearest(p, 7).unwrap().iter().map(|e| e.id).collect()
                };
                let (a, b) = (ids(&original), ids(copy));
                assert_eq!(a, b, "{}: neighbours differ", ctx(*k, i));
            }
        }
        // A copy that ran past the horizon has shown what it can; the last
        // one runs to the end of the stream.
        copies.retain(|(k, _)| i - k < horizon || *k == last_at);
        before = parts;
    }
    for (k, copy) in &copies {
        for set in &sets {
            let a = DarlingTree::build(&original.training_set(), set);
            let b = DarlingTree::build(&copy.training_set(), set);
            assert!(a == b, "{}: trees differ", ctx(*k, n));
        }
    }
    cov.cases += 1;
}

fn run(seeds: u64, n: usize, clones: usize) {
    let started = std::time::Instant::now();
    let mut cov = Coverage::default();
    let sets = params_sets();
    for seed in 0..seeds {
        for dims in 1..=4 {
            for variant in Variant::ALL {
                // The defaults for every dimension and variant, the other
                // settings in turn.
                let (name, p) = if seed == 0 {
                    &sets[0]
                } else {
                    &sets[1 + (seed as usize + dims) % (sets.len() - 1)]
                };
                run_case(
                    seed * 131 + dims as u64,
                    dims,
                    variant,
                    name,
                    p,
                    n,
                    clones,
                    &mut cov,
                );
            }
        }
    }
    eprintln!("{cov:?} in {:.1} s", started.elapsed().as_secs_f64());
    // The streams must exercise what a restore depends on.
    assert!(cov.deleting > cov.cases * 10, "{cov:?}");
    assert!(cov.multi_reach > cov.cases * 10, "{cov:?}");
    assert!(cov.expired > cov.cases * 10, "{cov:?}");
    assert!(cov.switched > 0, "{cov:?}");
}

#[test]
fn a_store_rebuilt_from_its_parts_continues_exactly_like_the_original() {
    run(2, 1500, 1);
}

/// `DARLING_PARTS_HEAVY=1 cargo test --release --test core_parts_roundtrip`
#[test]
fn a_store_rebuilt_from_its_parts_continues_exactly_like_the_original_heavy() {
    if std::env::var_os("DARLING_PARTS_HEAVY").is_none() {
        return;
    }
    run(60, 8000, 6);
}
