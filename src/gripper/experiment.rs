//! The paper's §3.1 experiment: learn the z-up / z-approach selection map, jam a
//! finger part way through, and measure how the learned map tracks the change.
//!
//! Pure computation, stepped one trial at a time so a caller can show progress,
//! take snapshots for plots, or log the stream.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use crate::core::{CoreError, Learner, LearnerValidParams};

use super::error::GripperError;
use super::jaw::{FingerState, ParallelJawGripper};
use super::maps::SelectionMapDef;
use super::object::{ObjectDistribution, SuperquadricObject};
use super::pose::{Approach, Orientation};
use super::trial::{GraspSimulator, Trial};

/// Why an experiment could not be set up or run.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A count that must be at least 1 was 0.
    #[error("{name} must be at least 1, got 0")]
    ZeroCount {
        /// Which count.
        name: &'static str,
    },
    /// A gripper-model parameter out of range.
    #[error(transparent)]
    Gripper(#[from] GripperError),
    /// The learner refused an input.
    #[error(transparent)]
    Core(#[from] CoreError),
}

/// How the query objects the error is measured on are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QuerySampling {
    /// From the object distribution itself, so the error estimates the chance
    /// that the next object's prediction is wrong (the symmetric difference of
    /// fig. 12 under the distribution the robot meets). The default.
    #[default]
    Objects,
    /// The map's two attributes uniform over every possible pair (first <=
    /// second, both in the object extent range), so every part of the map
    /// counts alike, as with the paper's fig. 5 ("uniformly distributed over
    /// the input domain").
    UniformAttributes,
}

/// Settings of the jammed-finger experiment. Defaults are the paper's: 4000
/// trials, the finger jams after trial 2000, error measured every 20 trials on
/// 1000 query objects, no label noise.
#[derive(Debug, Clone, PartialEq)]
pub struct JamExperimentConfig {
    /// Trials to run.
    pub trials: usize,
    /// Trials done with healthy fingers; the finger is jammed from trial
    /// `jam_at + 1` on. `None` (or a value >= `trials`) never jams.
    pub jam_at: Option<usize>,
    /// Seed of the trial stream; the query objects use an independent stream of
    /// the same seed.
    pub seed: u64,
    /// Measure the error after every this many trials (and before the first).
    pub eval_every: usize,
    /// Number of query objects the error is measured on, drawn once from the
    /// object distribution.
    pub queries: usize,
    /// How the query objects are drawn.
    pub query_sampling: QuerySampling,
    /// Probability that a reported outcome is flipped.
    pub p_flip: f64,
    /// The gripper.
    pub gripper: ParallelJawGripper,
    /// Where objects come from.
    pub objects: ObjectDistribution,
    /// The selection map learned (z-up / z-approach in the paper).
    pub map: SelectionMapDef,
}

impl Default for JamExperimentConfig {
    fn default() -> Self {
        JamExperimentConfig {
            trials: 4000,
            jam_at: Some(2000),
            seed: 0,
            eval_every: 20,
            queries: 1000,
            query_sampling: QuerySampling::Objects,
            p_flip: 0.0,
            gripper: ParallelJawGripper::paper(),
            objects: ObjectDistribution::default(),
            map: SelectionMapDef::new(Orientation::ZUp, Approach::Z),
        }
    }
}

impl JamExperimentConfig {
    /// The finger state in which trial number `trial` (1-based) is made.
    pub fn fingers_at(&self, trial: usize) -> FingerState {
        match self.jam_at {
            Some(jam_at) if trial > jam_at => FingerState::Jammed,
            _ => FingerState::Healthy,
        }
    }
}

/// One point of the learning curve (fig. 12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Trials done so far.
    pub trial: usize,
    /// Fraction of query objects whose predicted feasibility differs from the
    /// truth of the current finger state (the symmetric difference of fig. 12).
    pub error: f64,
    /// Exemplars in the learner's store.
    pub store_size: usize,
}

/// A running experiment.
#[derive(Debug, Clone)]
pub struct JamExperiment {
    config: JamExperimentConfig,
    simulator: GraspSimulator,
    learner: Learner,
    queries: Vec<SuperquadricObject>,
    done: usize,
}

impl JamExperiment {
    /// Sets up the experiment with learning parameters `params`.
    pub fn new(config: JamExperimentConfig, params: LearnerValidParams) -> Result<Self, ExperimentError> {
        for (name, v) in [
            ("trials", config.trials),
            ("eval_every", config.eval_every),
            ("queries", config.queries),
        ] {
            if v == 0 {
                return Err(ExperimentError::ZeroCount { name });
            }
        }
        let simulator = GraspSimulator::new(config.gripper, config.objects, config.p_flip, config.seed)?;
        let mut query_rng = ChaCha8Rng::seed_from_u64(config.seed);
        query_rng.set_stream(1);
        let queries = (0..config.queries)
            .map(|_| draw_query(&config, &mut query_rng))
            .collect::<Result<_, _>>()?;
        let learner = Learner::new(config.map.attributes.len(), params)?;
        Ok(JamExperiment {
            config,
            simulator,
            learner,
            queries,
            done: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &JamExperimentConfig {
        &self.config
    }

    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }

    /// The query objects the error is measured on.
    pub fn queries(&self) -> &[SuperquadricObject] {
        &self.queries
    }

    /// Trials done so far.
    pub fn trials_done(&self) -> usize {
        self.done
    }

    /// Whether all trials are done.
    pub fn finished(&self) -> bool {
        self.done >= self.config.trials
    }

    /// The finger state the truth is judged in now: that of the last trial
    /// made (healthy before any).
    pub fn current_fingers(&self) -> FingerState {
        self.config.fingers_at(self.done.max(1))
    }

    /// Ground truth of the current finger state for `object`.
    pub fn truth(&self, object: &SuperquadricObject) -> bool {
        let map = &self.config.map;
        self.config
            .gripper
            .feasible(object, map.orientation, map.approach, self.current_fingers())
    }

    /// Runs one trial: draws an object, grasps it in the finger state of this
    /// trial, and lets the learner observe the reported outcome (forget,
    /// insert, rebuild when due). Returns `None` once all trials are done.
    pub fn step(&mut self) -> Result<Option<Trial>, ExperimentError> {
        if self.finished() {
            return Ok(None);
        }
        let fingers = self.config.fingers_at(self.done + 1);
        let map = self.config.map;
        let trial = self.simulator.trial(map.orientation, map.approach, fingers);
        self.learner
            .observe_and_rebuild(&map.attributes_of(&trial.object), trial.success)?;
        self.done += 1;
        Ok(Some(trial))
    }

    /// The error now, on the query objects.
    pub fn error(&self) -> Result<f64, ExperimentError> {
        let map = &self.config.map;
        let mut wrong = 0usize;
        for q in &self.queries {
            let predicted = self.learner.predict(&map.attributes_of(q))?.feasible;
            if predicted != self.truth(q) {
                wrong += 1;
            }
        }
        Ok(wrong as f64 / self.queries.len() as f64)
    }

    /// The learning-curve point for now.
    pub fn curve_point(&self) -> Result<CurvePoint, ExperimentError> {
        Ok(CurvePoint {
            trial: self.done,
            error: self.error()?,
            store_size: self.learner.len(),
        })
    }

    /// Whether the error is due for measuring now (before the first trial,
    /// every `eval_every` trials, and after the last).
    pub fn curve_due(&self) -> bool {
        self.done.is_multiple_of(self.config.eval_every) || self.done == self.config.trials
    }

    /// Runs every remaining trial and returns the learning curve (including
    /// the point for the trials done before the call).
    pub fn run_to_end(&mut self) -> Result<Vec<CurvePoint>, ExperimentError> {
        let mut curve = vec![self.curve_point()?];
        while self.step()?.is_some() {
            if self.curve_due() {
                curve.push(self.curve_point()?);
            }
        }
        Ok(curve)
    }
}

/// One query object drawn as `config.query_sampling` says.
fn draw_query(
    config: &JamExperimentConfig,
    rng: &mut ChaCha8Rng,
) -> Result<SuperquadricObject, GripperError> {
    match config.query_sampling {
        QuerySampling::Objects => Ok(config.objects.sample(rng)),
        QuerySampling::UniformAttributes => {
            let range = config.objects.min_extent_m()..=config.objects.max_extent_m();
            let (a, b) = (rng.random_range(range.clone()), rng.random_range(range));
            config.map.object_at([a.min(b), a.max(b)])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short(seed: u64) -> JamExperimentConfig {
        JamExperimentConfig {
            trials: 600,
            jam_at: Some(300),
            seed,
            eval_every: 100,
            queries: 200,
            ..JamExperimentConfig::default()
        }
    }

    #[test]
    fn rejects_zero_counts() {
        for f in [
            |c: &mut JamExperimentConfig| c.trials = 0,
            |c: &mut JamExperimentConfig| c.eval_every = 0,
            |c: &mut JamExperimentConfig| c.queries = 0,
        ] {
            let mut c = short(0);
            f(&mut c);
            let err = JamExperiment::new(c, LearnerValidParams::default()).unwrap_err();
            assert!(err.to_string().contains("at least 1"), "{err}");
        }
        let c = JamExperimentConfig {
            p_flip: 2.0,
            ..short(0)
        };
        assert!(JamExperiment::new(c, LearnerValidParams::default()).is_err());
    }

    #[test]
    fn uniform_queries_cover_the_triangle_evenly() {
        let c = JamExperimentConfig {
            queries: 20_000,
            query_sampling: QuerySampling::UniformAttributes,
            ..short(3)
        };
        let e = JamExperiment::new(c, LearnerValidParams::default()).unwrap();
        // Uniform over the ordered triangle: P(a_x < 25 mm) = 1 - (55/75)^2.
        let below = e.queries().iter().filter(|q| q.a_x() < 0.025).count() as f64 / 20_000.0;
        let expected = 1.0 - (55.0f64 / 75.0).powi(2);
        assert!((below - expected).abs() < 0.015, "{below} vs {expected}");
        // The object distribution crowds small a_x: 1 - (55/75)^3.
        let objects = JamExperiment::new(
            JamExperimentConfig {
                queries: 20_000,
                ..short(3)
            },
            LearnerValidParams::default(),
        )
        .unwrap();
        let below = objects.queries().iter().filter(|q| q.a_x() < 0.025).count() as f64 / 20_000.0;
        assert!(
            (below - (1.0 - (55.0f64 / 75.0).powi(3))).abs() < 0.015,
            "{below}"
        );
    }

    #[test]
    fn fault_schedule() {
        let c = short(0);
        assert_eq!(c.fingers_at(300), FingerState::Healthy);
        assert_eq!(c.fingers_at(301), FingerState::Jammed);
        let never = JamExperimentConfig { jam_at: None, ..c };
        assert_eq!(never.fingers_at(10_000), FingerState::Healthy);
    }

    #[test]
    fn reproducible_and_shaped() {
        let run = |seed| {
            JamExperiment::new(short(seed), LearnerValidParams::default())
                .unwrap()
                .run_to_end()
                .unwrap()
        };
        let a = run(4);
        assert_eq!(a, run(4));
        let trials: Vec<usize> = a.iter().map(|p| p.trial).collect();
        assert_eq!(trials, [0, 100, 200, 300, 400, 500, 600]);
        // Before any tree nothing is feasible: the error is the feasible fraction.
        assert!(a[0].error > 0.7, "{:?}", a[0]);
        assert!(a[3].error < a[0].error);
        assert!(a.iter().all(|p| p.store_size <= p.trial));
    }
}
