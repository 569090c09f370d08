//! The answers of fixed streams, pinned as digests: under the improved
//! variant from the start, under the paper variant, and with the variant
//! switched mid-stream both ways. The forgetting rules are deterministic
//! (they read exemplar ids and observation counts, never clocks), so any
//! change to how the code applies them that moves one weight, one deletion
//! or one answer changes a digest. A deliberate change of a rule must
//! update the digests, and say so. The improved digests were last updated
//! for the answer's boundary cut (`answer_split`) and its reach for the
//! evidence since a change (`answer_reach`); the paper digest never moved.

use darling_grasp::core::{Learner, LearnerParams, LearnerValidParams, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn params(variant: Variant) -> LearnerValidParams {
    LearnerParams::default().variant(variant).check().unwrap()
}

/// FNV-1a over the text of everything the learner says.
struct Digest(u64);

impl Digest {
    fn add(&mut self, what: impl std::fmt::Debug) {
        for b in format!("{what:?}").bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// A stream whose sampled region shifts and whose concept flips (the
/// improved rules' change test, alarm and episode all act), learned with
/// the variant of each phase; returns the digest of every observation's
/// result, the answers at fixed queries every 97 observations, and the
/// final exemplars with their weights.
fn digest(phases: &[Variant]) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let queries: Vec<[f64; 2]> = (0..30).map(|_| [rng.random(), rng.random()]).collect();
    let mut learner = Learner::new(2, params(phases[0])).unwrap();
    let mut d = Digest(0xcbf2_9ce4_8422_2325);
    let per_phase = 6000 / phases.len();
    for step in 0..6000 {
        let phase = step / per_phase;
        if step % per_phase == 0 {
            learner.set_params(params(phases[phase.min(phases.len() - 1)]));
        }
        // Left half first, then the whole square; the concept flips at 3500.
        let width = if step < 2000 { 0.5 } else { 1.0 };
        let x = [rng.random::<f64>() * width, rng.random::<f64>()];
        let x = if step % 7 == 0 {
            [(x[0] * 8.0).round() / 8.0, (x[1] * 8.0).round() / 8.0]
        } else {
            x
        };
        let success = (x[0] + x[1] < 1.0) ^ (step >= 3500) ^ rng.random_bool(0.05);
        d.add(learner.observe_and_rebuild(&x, success).unwrap());
        if step % 97 == 0 {
            for q in &queries {
                let p = learner.predict(q).unwrap();
                d.add((p.feasible, p.successes, p.support, p.interval));
            }
        }
    }
    for e in learner.exemplars() {
        d.add((e.id, e.location, e.success, e.weight));
    }
    d.0
}

#[test]
fn improved_from_the_start_answers_as_pinned() {
    assert_eq!(digest(&[Variant::Improved]), 1_463_179_183_680_367_640);
}

#[test]
fn paper_answers_as_pinned() {
    assert_eq!(digest(&[Variant::Paper]), 11_934_830_666_826_210_252);
}

#[test]
fn a_switch_of_variant_continues_as_pinned() {
    assert_eq!(
        digest(&[
            Variant::Paper,
            Variant::Improved,
            Variant::Paper,
            Variant::Improved
        ]),
        17_224_238_405_499_577_964
    );
}
