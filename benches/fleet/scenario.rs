//! A simulated fleet of grippers on the paper's z-up / z-approach map.

use darling_grasp::core::fleet::{FleetMap, FleetValidParams, Transition};
use darling_grasp::core::{Learner, LearnerValidParams};
use darling_grasp::gripper::{
    Approach, FingerState, GraspSimulator, ObjectDistribution, Orientation, ParallelJawGripper,
    SelectionMapDef, SuperquadricObject,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One fleet run's settings.
pub struct Scenario {
    pub grippers: usize,
    /// Trials per gripper.
    pub trials: usize,
    /// The last gripper jams after this many of its own trials.
    pub jam_after: Option<usize>,
    pub p_flip: f64,
    pub seed: u64,
    /// Measure every this many rounds (one trial of every gripper).
    pub eval_every: usize,
}

/// What one run measured.
pub struct Outcome {
    /// Per checkpoint: (round, healthy error of the fleet's answer, jammed
    /// gripper's error of its answer, error of a learner that only saw the
    /// jammed gripper, healthy error of one plain map fed every trial).
    pub curve: Vec<[f64; 5]>,
    /// Jammed gripper's trials after the jam until its departure was raised.
    pub detected_after: Option<usize>,
    /// Raises on a healthy gripper, or on the jammed one before the jam.
    pub false_alarms: usize,
    /// Largest store of all the fleet's maps at the end.
    pub largest_store: usize,
}

fn map_def() -> SelectionMapDef {
    SelectionMapDef::new(Orientation::ZUp, Approach::Z)
}

pub fn run(s: &Scenario, learner: &LearnerValidParams, fleet: FleetValidParams) -> Outcome {
    let map_def = map_def();
    let gripper = ParallelJawGripper::paper();
    let objects = ObjectDistribution::default();
    let mut sims: Vec<GraspSimulator> = (0..s.grippers)
        .map(|g| {
            GraspSimulator::new(gripper, objects, s.p_flip, s.seed * 1000 + g as u64).expect("valid p_flip")
        })
        .collect();
    let queries = query_objects(&objects, s.seed);
    let mut map = FleetMap::new(2, learner.clone(), fleet).expect("two attributes");
    let mut solo = Learner::new(2, learner.clone()).expect("two attributes");
    let mut plain = Learner::new(2, learner.clone()).expect("two attributes");
    let jammed = s.grippers - 1;
    let names: Vec<String> = (0..s.grippers).map(|g| format!("gripper_{g}")).collect();
    let mut out = Outcome {
        curve: Vec::new(),
        detected_after: None,
        false_alarms: 0,
        largest_store: 0,
    };
    for round in 1..=s.trials {
        let after_jam = s.jam_after.is_some_and(|j| round > j);
        for (g, sim) in sims.iter_mut().enumerate() {
            let fingers = if g == jammed && after_jam {
                FingerState::Jammed
            } else {
                FingerState::Healthy
            };
            let trial = sim.trial(map_def.orientation, map_def.approach, fingers);
            let x = map_def.attributes_of(&trial.object);
            let observed = map.observe(&names[g], &x, trial.success).expect("valid trial");
            if observed.transition == Transition::Raised {
                if g == jammed && after_jam && out.detected_after.is_none() {
                    out.detected_after = Some(round - s.jam_after.unwrap_or(0));
                } else if g != jammed || !after_jam {
                    out.false_alarms += 1;
                }
            }
            if g == jammed {
                solo.observe_and_rebuild(&x, trial.success).expect("valid trial");
            }
            plain.observe_and_rebuild(&x, trial.success).expect("valid trial");
        }
        if round % s.eval_every == 0 {
            let jam_state = if after_jam {
                FingerState::Jammed
            } else {
                FingerState::Healthy
            };
            out.curve.push([
                round as f64,
                error(&queries, FingerState::Healthy, |x| {
                    fleet_answer(&map, &names[0], x)
                }),
                error(&queries, jam_state, |x| fleet_answer(&map, &names[jammed], x)),
                error(&queries, jam_state, |x| {
                    solo.predict(x).expect("valid query").feasible
                }),
                error(&queries, FingerState::Healthy, |x| {
                    plain.predict(x).expect("valid query").feasible
                }),
            ]);
        }
    }
    out.largest_store = (0..s.grippers)
        .filter_map(|g| map.own(&names[g]).map(Learner::len))
        .chain([map.shared().len()])
        .max()
        .unwrap_or(0);
    out
}

fn fleet_answer(map: &FleetMap, source: &str, x: &[f64]) -> bool {
    map.predict(Some(source), x)
        .expect("valid query")
        .prediction
        .feasible
}

fn query_objects(objects: &ObjectDistribution, seed: u64) -> Vec<SuperquadricObject> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(7);
    (0..500).map(|_| objects.sample(&mut rng)).collect()
}

fn error(queries: &[SuperquadricObject], fingers: FingerState, predict: impl Fn(&[f64]) -> bool) -> f64 {
    let gripper = ParallelJawGripper::paper();
    let m = map_def();
    let wrong = queries
        .iter()
        .filter(|q| predict(&m.attributes_of(q)) != gripper.feasible(q, m.orientation, m.approach, fingers))
        .count();
    wrong as f64 / queries.len() as f64
}
