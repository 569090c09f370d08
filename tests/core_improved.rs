//! The improved variant's key properties, each against the paper variant on
//! the same seeded stream: knowledge survives where no new evidence arrives,
//! an abrupt change is followed faster, and the store stays bounded.

use darling_grasp::core::{Learner, LearnerParams, LearnerValidParams, Variant};
use darling_grasp::gripper::{JamExperiment, JamExperimentConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn params(variant: Variant) -> LearnerValidParams {
    LearnerParams::default().variant(variant).check().unwrap()
}

/// Fraction of `queries` whose prediction differs from `concept`.
fn error(learner: &Learner, queries: &[[f64; 2]], concept: impl Fn(&[f64; 2]) -> bool) -> f64 {
    let wrong = queries
        .iter()
        .filter(|q| learner.predict(&q[..]).unwrap().feasible != concept(q))
        .count();
    wrong as f64 / queries.len() as f64
}

fn wavy(x: &[f64; 2]) -> bool {
    x[1] > 0.5 + 0.25 * (2.0 * std::f64::consts::PI * x[0]).sin()
}

fn point_in(rng: &mut ChaCha8Rng, x0: std::ops::Range<f64>) -> [f64; 2] {
    [rng.random_range(x0), rng.random::<f64>()]
}

#[test]
fn region_a_survives_20000_observations_in_region_b() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let queries_a: Vec<[f64; 2]> = (0..400).map(|_| point_in(&mut rng, 0.05..0.35)).collect();
    let queries_b: Vec<[f64; 2]> = (0..400).map(|_| point_in(&mut rng, 0.65..0.95)).collect();
    let mut learner = Learner::new(2, params(Variant::Improved)).unwrap();
    for _ in 0..3000 {
        let x = point_in(&mut rng, 0.0..0.4);
        learner.observe_and_rebuild(&x, wavy(&x)).unwrap();
    }
    let a_before = error(&learner, &queries_a, wavy);
    let a_ids: Vec<u64> = learner
        .exemplars()
        .filter(|e| e.location[0] < 0.3)
        .map(|e| e.id)
        .collect();
    for _ in 0..20_000 {
        let x = point_in(&mut rng, 0.6..1.0);
        learner.observe_and_rebuild(&x, wavy(&x)).unwrap();
    }
    let a_after = error(&learner, &queries_a, wavy);
    let b_after = error(&learner, &queries_b, wavy);
    let kept = learner.exemplars().filter(|e| a_ids.contains(&e.id)).count();
    assert!(a_before < 0.1, "region A learned: error {a_before}");
    assert!(
        a_after <= a_before + 0.02,
        "region A kept: {a_before} -> {a_after}"
    );
    assert!(b_after < 0.1, "region B learned: error {b_after}");
    assert_eq!(kept, a_ids.len(), "A's exemplars far from B all survive");
}

/// Observations after the change until the error is back within 0.05 of its
/// value just before it, on a 2-D half-plane that turns by 90° after 3000
/// observations (summed over three seeds).
fn recovery_on_rotation(variant: Variant) -> usize {
    let before = |x: &[f64; 2]| x[0] + x[1] > 1.0;
    let after = |x: &[f64; 2]| x[0] > x[1];
    (0..3)
        .map(|seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let queries: Vec<[f64; 2]> = (0..400).map(|_| point_in(&mut rng, 0.0..1.0)).collect();
            let mut learner = Learner::new(2, params(variant)).unwrap();
            for _ in 0..3000 {
                let x = point_in(&mut rng, 0.0..1.0);
                learner.observe_and_rebuild(&x, before(&x)).unwrap();
            }
            let settled = error(&learner, &queries, before);
            for t in 1..=5000 {
                let x = point_in(&mut rng, 0.0..1.0);
                learner.observe_and_rebuild(&x, after(&x)).unwrap();
                if t % 100 == 0 && error(&learner, &queries, after) <= settled + 0.05 {
                    return t;
                }
            }
            5000
        })
        .sum()
}

#[test]
fn follows_an_abrupt_rotation_faster_than_the_paper() {
    let paper = recovery_on_rotation(Variant::Paper);
    let improved = recovery_on_rotation(Variant::Improved);
    assert!(
        improved < paper,
        "observations to recover: improved {improved}, paper {paper}"
    );
}

#[test]
fn follows_the_gripper_jam_faster_than_the_paper() {
    let recovery = |variant| {
        let config = JamExperimentConfig {
            eval_every: 100,
            queries: 500,
            ..JamExperimentConfig::default()
        };
        let jam_at = config.jam_at.unwrap();
        let curve = JamExperiment::new(config, params(variant))
            .unwrap()
            .run_to_end()
            .unwrap();
        let settled = curve.iter().rfind(|p| p.trial <= jam_at).unwrap().error;
        curve
            .iter()
            .find(|p| p.trial > jam_at && p.error <= settled + 0.05)
            .map_or(usize::MAX, |p| p.trial - jam_at)
    };
    let (paper, improved) = (recovery(Variant::Paper), recovery(Variant::Improved));
    assert!(
        improved < paper,
        "trials to recover: improved {improved}, paper {paper}"
    );
}

#[test]
fn store_stays_bounded_under_label_noise() {
    let inside = |x: &[f64; 2]| x[0] * x[0] + x[1] * x[1] < 1.0;
    let sizes = |variant| {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut learner = Learner::new(2, params(variant)).unwrap();
        let mut sizes = Vec::new();
        for _ in 0..20_000 {
            let x = [rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5)];
            learner.observe(&x, inside(&x) ^ rng.random_bool(0.2)).unwrap();
            sizes.push(learner.len());
        }
        sizes
    };
    let paper = sizes(Variant::Paper);
    let improved = sizes(Variant::Improved);
    let max = |s: &[usize]| *s.iter().max().unwrap();
    let paper_max = max(&paper);
    // m counts only the recently reached exemplars (about 95 % of the store
    // here), and confirmed neighbours in a mixed neighbourhood (most of them,
    // under 20 % noise) decay at √τ, so the store may exceed the paper's
    // asymptote (fig. 8) a little, but contradicted neighbours decay faster;
    // it levels off below 1.2 times the paper's largest store, in the last
    // quarter as in the first half.
    let bound = paper_max * 6 / 5;
    assert!(
        max(&improved[..10_000]) <= bound,
        "{} > {bound}",
        max(&improved[..10_000])
    );
    assert!(
        max(&improved[15_000..]) <= bound,
        "{} > {bound}",
        max(&improved[15_000..])
    );
}

/// The disc of fig. 5 under label noise, in several dimensions (a ball) and
/// seeds: mean error of the last built tree over a stationary stream.
fn noisy_ball_error(variant: Variant, dims: usize, seed: u64) -> f64 {
    let inside = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>() < 1.0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let point = |rng: &mut ChaCha8Rng| {
        (0..dims)
            .map(|_| rng.random_range(-1.5..1.5))
            .collect::<Vec<f64>>()
    };
    let queries: Vec<Vec<f64>> = (0..400).map(|_| point(&mut rng)).collect();
    let mut learner = Learner::new(dims, params(variant)).unwrap();
    let (mut total, mut evals) = (0.0, 0);
    for i in 1..=4000 {
        let x = point(&mut rng);
        let flip = rng.random_bool(0.2);
        learner.observe_and_rebuild(&x, inside(&x) ^ flip).unwrap();
        if i % 200 == 0 {
            let wrong = queries
                .iter()
                .filter(|q| learner.predict(q).unwrap().feasible != inside(q))
                .count();
            total += wrong as f64 / queries.len() as f64;
            evals += 1;
        }
    }
    total / f64::from(evals)
}

#[test]
fn the_nearest_exemplars_vote_beats_the_regions_labels_under_label_noise() {
    // One exemplar is enough for a determinate region at the default α, so
    // the paper's labels keep every mislabelled exemplar's box; the vote of
    // the nine nearest outvotes it.
    for (dims, seed) in [(2, 11), (2, 12), (3, 13), (4, 14)] {
        let paper = noisy_ball_error(Variant::Paper, dims, seed);
        let improved = noisy_ball_error(Variant::Improved, dims, seed);
        println!("{dims}-D, seed {seed}: improved {improved:.3}, paper {paper:.3}");
        assert!(
            improved < 0.75 * paper,
            "{dims}-D, seed {seed}: improved {improved:.3}, paper {paper:.3}"
        );
    }
}

#[test]
fn after_a_change_new_evidence_answers_where_it_lies_and_old_knowledge_elsewhere() {
    // Before: success iff x0 < 0.6, sampled over the whole square. Then the
    // world changes (success iff 0.2 <= x0 < 0.6) and only the lower half
    // is sampled; the upper half keeps the old concept as far as anyone knows.
    let before = |x: &[f64; 2]| x[0] < 0.6;
    let after = |x: &[f64; 2]| (0.2..0.6).contains(&x[0]);
    let run = |variant| {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut learner = Learner::new(2, params(variant)).unwrap();
        for _ in 0..2000 {
            let x = [rng.random::<f64>(), rng.random::<f64>()];
            learner.observe_and_rebuild(&x, before(&x)).unwrap();
        }
        for _ in 0..150 {
            let x = [rng.random::<f64>(), rng.random_range(0.0..0.5)];
            learner.observe_and_rebuild(&x, after(&x)).unwrap();
        }
        let lower: Vec<[f64; 2]> = (0..400)
            .map(|_| [rng.random_range(0.0..0.2), rng.random_range(0.05..0.45)])
            .collect();
        let upper: Vec<[f64; 2]> = (0..400)
            .map(|_| [rng.random_range(0.0..0.2), rng.random_range(0.8..1.0)])
            .collect();
        (error(&learner, &lower, after), error(&learner, &upper, before))
    };
    let (paper_lower, paper_upper) = run(Variant::Paper);
    let (lower, upper) = run(Variant::Improved);
    // Where grasps now fail, 150 trials after the change (paper: most still
    // answered as successes); the improved variant answers from the live
    // store, its nearest new exemplars outvoting the old ones.
    assert!(
        lower < 0.25 * paper_lower,
        "changed region: improved {lower}, paper {paper_lower}"
    );
    assert!(paper_lower > 0.3, "the paper variant is slower: {paper_lower}");
    // Where nothing was tried since, the old answers stand, as in the paper.
    assert!(
        upper < 0.05,
        "unsampled region: improved {upper}, paper {paper_upper}"
    );
}
