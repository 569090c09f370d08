//! Fig. 12 of the paper: the learning curve of the jammed-finger experiment
//! (§3.1). Error is low while the gripper is healthy, jumps when a finger jams
//! after trial 2000, and falls back as density-adaptive forgetting replaces
//! the obsolete exemplars.
//!
//! Thresholds come from running the experiment with the paper's parameters
//! (α = .5, p_min = .6, p_max = .4, τ = .8, β = .01, θ = .5, rebuild every 100)
//! on seeds 0..30, error measured on 1000 query objects every 20 trials:
//!
//! | measure                          | observed over 30 seeds | asserted |
//! |----------------------------------|------------------------|----------|
//! | mean error, trials 1600..=2000    | 0.007 .. 0.026         | < 0.06   |
//! | peak error, trials 2001..=2400    | 0.591 .. 0.642         | > 0.50   |
//! | error at trial 2500               | 0.148 .. 0.227         | < peak   |
//! | mean error, trials 3800..=4000    | 0.020 .. 0.062         | < 0.10   |
//!
//! Why these values:
//! - Before the jam the concept is a_x <= 38 mm; with ~780 stored exemplars
//!   the tree only misplaces the boundary by a bin or so, a few percent of
//!   the query objects at most.
//! - Right after the jam the old map still calls every a_x < 25 mm feasible,
//!   which is now wrong. With extents uniform in 5..80 mm and sorted, a
//!   fraction P(a_x < 25 mm) = 1 − (1 − 20/75)^3 = 0.606 of objects lie there,
//!   so the jump is ≈ 0.6 (the query sample of 1000 adds ±0.015 noise).
//! - Recovery takes about one store lifetime: each observation decays its
//!   m = βN nearest exemplars by γ ∈ [τ, 1] (with uniform local density in 2-D,
//!   d²ₖ/d²ₘ is uniform on (0, 1] and the mean of ln γ is ≈ −0.107), so an
//!   exemplar survives ≈ ln 2 / 0.107 ≈ 6.5 hits; it is hit at a rate of
//!   m/N = β per trial, so it lives ≈ 6.5/β ≈ 650 trials (the store levels off
//!   at a similar size, ≈ 770 measured);
//!   by trial 3000 most pre-jam exemplars are gone, and by 3800 the error is
//!   back to a few percent (slightly above the healthy level, as the feasible
//!   strip is now bounded on two sides).
//!
//! The margins cover seeds other than the ones measured and stay far from
//! the values a broken forgetting (no recovery: error stays ≈ 0.3 or more) or
//! a broken learner (error ≈ 0.8 before the jam) would give.

use std::sync::LazyLock;

use darling_grasp::core::LearnerValidParams;
use darling_grasp::gripper::{CurvePoint, JamExperiment, JamExperimentConfig};

/// Seeds run; a few suffice since every seed must pass on its own.
const SEEDS: [u64; 4] = [0, 1, 2, 3];

/// The learning curve of every seed, computed once (two at a time, one per
/// core) and shared by the tests, which keeps the file at a few seconds in a
/// debug build.
static CURVES: LazyLock<Vec<Vec<CurvePoint>>> = LazyLock::new(|| {
    let mut out = Vec::new();
    for pair in SEEDS.chunks(2) {
        std::thread::scope(|s| {
            let handles: Vec<_> = pair.iter().map(|&seed| s.spawn(move || run(seed))).collect();
            out.extend(handles.into_iter().map(|h| h.join().expect("experiment thread")));
        });
    }
    out
});

fn curve(seed: u64) -> &'static [CurvePoint] {
    let i = SEEDS.iter().position(|&s| s == seed).expect("a seed of SEEDS");
    &CURVES[i]
}

fn run(seed: u64) -> Vec<CurvePoint> {
    let config = JamExperimentConfig {
        seed,
        ..JamExperimentConfig::default()
    };
    JamExperiment::new(config, LearnerValidParams::default())
        .expect("the paper's experiment is valid")
        .run_to_end()
        .expect("the model's objects are valid learner inputs")
}

fn mean_error(curve: &[CurvePoint], from: usize, to: usize) -> f64 {
    let window: Vec<f64> = curve
        .iter()
        .filter(|p| (from..=to).contains(&p.trial))
        .map(|p| p.error)
        .collect();
    assert!(!window.is_empty(), "no curve points in {from}..={to}");
    window.iter().sum::<f64>() / window.len() as f64
}

fn max_error(curve: &[CurvePoint], from: usize, to: usize) -> f64 {
    curve
        .iter()
        .filter(|p| (from..=to).contains(&p.trial))
        .map(|p| p.error)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn error_at(curve: &[CurvePoint], trial: usize) -> f64 {
    curve
        .iter()
        .find(|p| p.trial == trial)
        .unwrap_or_else(|| panic!("no curve point at trial {trial}"))
        .error
}

#[test]
fn error_low_before_jam_jumps_after_and_recovers() {
    for seed in SEEDS {
        let c = curve(seed);
        let before = mean_error(c, 1600, 2000);
        let peak = max_error(c, 2001, 2400);
        let mid = error_at(c, 2500);
        let end = mean_error(c, 3800, 4000);
        let summary =
            format!("seed {seed}: before {before:.3}, peak {peak:.3}, at 2500 {mid:.3}, end {end:.3}");
        assert!(before < 0.06, "error before the jam too high; {summary}");
        assert!(peak > 0.50, "error did not jump after the jam; {summary}");
        assert!(
            peak > 10.0 * before,
            "jump not clear of the healthy error; {summary}"
        );
        assert!(mid < peak, "error not falling by trial 2500; {summary}");
        assert!(end < 0.10, "error did not fall back by trial 4000; {summary}");
        assert!(end < peak / 5.0, "recovery too small; {summary}");
    }
}

#[test]
fn jump_matches_the_fraction_of_objects_the_jam_makes_infeasible() {
    // P(a_x < 25 mm) for three extents uniform in 5..80 mm, sorted.
    let expected = 1.0 - (1.0 - 20.0_f64 / 75.0).powi(3);
    let c = curve(SEEDS[0]);
    // The first measurement after the jam uses the tree built before it.
    let first_after = error_at(c, 2020);
    let before = error_at(c, 2000);
    assert!(
        (first_after - expected).abs() < 0.05 + before,
        "first error after the jam {first_after:.3}, expected ≈ {expected:.3} (error before {before:.3})"
    );
}

#[test]
fn store_size_levels_off_and_survives_the_jam() {
    // Fig. 8: with β = .01, τ = .8 the store levels off; the jam changes the
    // outcomes, not the density of objects, so it should not change the size.
    let c = curve(SEEDS[1]);
    let size = |t: usize| c.iter().find(|p| p.trial == t).expect("curve point").store_size as f64;
    assert!(
        size(2000) > 500.0 && size(2000) < 1100.0,
        "store at 2000: {}",
        size(2000)
    );
    assert!(
        (size(4000) - size(2000)).abs() < 0.15 * size(2000),
        "{} vs {}",
        size(4000),
        size(2000)
    );
}
