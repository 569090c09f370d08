//! Seeded grasp trials with label noise.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::{GripperError, probability};
use super::jaw::{FingerState, ParallelJawGripper};
use super::object::{ObjectDistribution, SuperquadricObject};
use super::pose::{Approach, Orientation};

/// One grasp attempt: the object, whether the grasp truly works, and the outcome
/// the learner observes (the truth, flipped with probability `p_flip`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    /// The object tried.
    pub object: SuperquadricObject,
    /// Ground truth, without noise.
    pub feasible: bool,
    /// The reported outcome.
    pub success: bool,
}

/// A reproducible source of grasp trials.
///
/// Uses [`ChaCha8Rng`], whose stream is specified independently of platform and
/// word size, so one seed gives the same objects and outcomes everywhere.
#[derive(Debug, Clone)]
pub struct GraspSimulator {
    gripper: ParallelJawGripper,
    objects: ObjectDistribution,
    p_flip: f64,
    rng: ChaCha8Rng,
}

impl GraspSimulator {
    /// A simulator drawing objects from `objects` and flipping each reported
    /// outcome with probability `p_flip` (in [0, 1]), seeded with `seed`.
    pub fn new(
        gripper: ParallelJawGripper,
        objects: ObjectDistribution,
        p_flip: f64,
        seed: u64,
    ) -> Result<Self, GripperError> {
        Ok(GraspSimulator {
            gripper,
            objects,
            p_flip: probability("p_flip", p_flip)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// The gripper being simulated.
    pub fn gripper(&self) -> &ParallelJawGripper {
        &self.gripper
    }

    /// The object distribution.
    pub fn objects(&self) -> &ObjectDistribution {
        &self.objects
    }

    /// The label-noise probability.
    pub fn p_flip(&self) -> f64 {
        self.p_flip
    }

    /// Changes the label-noise probability (in [0, 1]) without restarting the
    /// random stream, so a run that changes its noise level part way stays
    /// reproducible from its seed.
    pub fn set_p_flip(&mut self, p_flip: f64) -> Result<(), GripperError> {
        self.p_flip = probability("p_flip", p_flip)?;
        Ok(())
    }

    /// Draws a fresh object.
    pub fn sample_object(&mut self) -> SuperquadricObject {
        self.objects.sample(&mut self.rng)
    }

    /// Attempts a grasp of a given object; returns the ground truth and the
    /// (possibly flipped) reported outcome.
    pub fn attempt(
        &mut self,
        object: SuperquadricObject,
        orientation: Orientation,
        approach: Approach,
        fingers: FingerState,
    ) -> Trial {
        let feasible = self.gripper.feasible(&object, orientation, approach, fingers);
        // Always draw, even with p_flip = 0, so the object stream does not
        // depend on the noise level.
        let flip = self.rng.random::<f64>() < self.p_flip;
        Trial {
            object,
            feasible,
            success: feasible != flip,
        }
    }

    /// Draws an object and attempts the grasp.
    pub fn trial(&mut self, orientation: Orientation, approach: Approach, fingers: FingerState) -> Trial {
        let object = self.sample_object();
        self.attempt(object, orientation, approach, fingers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim(p_flip: f64, seed: u64) -> GraspSimulator {
        GraspSimulator::new(
            ParallelJawGripper::paper(),
            ObjectDistribution::default(),
            p_flip,
            seed,
        )
        .unwrap()
    }

    fn run(s: &mut GraspSimulator, n: usize) -> Vec<Trial> {
        (0..n)
            .map(|_| s.trial(Orientation::ZUp, Approach::Z, FingerState::Healthy))
            .collect()
    }

    #[test]
    fn same_seed_same_trials() {
        let a = run(&mut sim(0.1, 42), 500);
        let b = run(&mut sim(0.1, 42), 500);
        assert_eq!(a, b);
        let c = run(&mut sim(0.1, 43), 500);
        assert_ne!(a, c);
    }

    #[test]
    fn seed_pins_the_stream() {
        // The first object of seed 0, exactly. ChaCha8 and rand's float
        // sampling are specified bit for bit, so this holds on every platform;
        // a change of generator or of the sampling order (which would silently
        // change every recorded experiment) fails here.
        let t = sim(0.0, 0).trial(Orientation::ZUp, Approach::Z, FingerState::Healthy);
        assert_eq!(t.object.a_x(), 0.03994412917172076);
        assert_eq!(t.object.a_y(), 0.05743574320060488);
        assert!(!t.feasible && !t.success);
    }

    #[test]
    fn noise_level_does_not_change_objects() {
        let a = run(&mut sim(0.0, 5), 200);
        let b = run(&mut sim(0.3, 5), 200);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.object, x.feasible), (y.object, y.feasible));
        }
    }

    #[test]
    fn flip_rate_within_tolerance() {
        let n = 40_000;
        for p in [0.0, 0.05, 0.2, 0.5, 1.0] {
            let trials = run(&mut sim(p, 9), n);
            let flips = trials.iter().filter(|t| t.feasible != t.success).count();
            let rate = flips as f64 / n as f64;
            // 4 standard deviations of a binomial proportion, at least 1e-9.
            let tol = 4.0 * (p * (1.0 - p) / n as f64).sqrt() + 1e-9;
            assert!((rate - p).abs() <= tol, "p_flip {p}: rate {rate}");
        }
    }

    #[test]
    fn healthy_success_rate_matches_distribution() {
        // P(a_x <= 38 mm) = 1 - (1 - 33/75)^3 for the default distribution.
        let n = 40_000;
        let trials = run(&mut sim(0.0, 3), n);
        let rate = trials.iter().filter(|t| t.success).count() as f64 / n as f64;
        let expected = 1.0 - (1.0f64 - 33.0 / 75.0).powi(3);
        assert!((rate - expected).abs() < 0.01, "{rate} vs {expected}");
    }

    #[test]
    fn set_p_flip_keeps_the_stream() {
        let mut a = sim(0.0, 11);
        let mut b = sim(0.0, 11);
        run(&mut a, 50);
        run(&mut b, 50);
        b.set_p_flip(0.5).unwrap();
        assert_eq!(b.p_flip(), 0.5);
        let (ta, tb) = (run(&mut a, 100), run(&mut b, 100));
        for (x, y) in ta.iter().zip(&tb) {
            assert_eq!((x.object, x.feasible), (y.object, y.feasible));
        }
        assert!(ta.iter().zip(&tb).any(|(x, y)| x.success != y.success));
        assert!(b.set_p_flip(-1.0).is_err());
        assert_eq!(b.p_flip(), 0.5);
    }

    #[test]
    fn rejects_bad_p_flip() {
        for p in [-0.1, 1.1, f64::NAN] {
            let err = GraspSimulator::new(ParallelJawGripper::paper(), ObjectDistribution::default(), p, 0)
                .unwrap_err();
            assert!(err.to_string().contains("p_flip"), "{err}");
        }
    }
}
