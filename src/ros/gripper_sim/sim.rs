//! The simulated gripper's schedule, without ROS: which trial comes next,
//! when the finger jams, and the error of a set of predictions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::gripper::{
    Approach, FingerState, GraspSimulator, ObjectDistribution, Orientation, ParallelJawGripper,
    SuperquadricObject,
};
use crate::ros::msgs::GraspOutcome;
use crate::ros::std_msgs::Time;

/// A bad `combinations` entry.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error(
    "parameter 'combinations': bad entry '{given}': expected \"orientation/approach\" such as \"z_up/z\" ({why})"
)]
pub struct BadCombination {
    /// The entry.
    pub given: String,
    /// What is wrong.
    pub why: String,
}

/// Parses `"z_up/z"` entries.
pub fn parse_combinations(entries: &[String]) -> Result<Vec<(Orientation, Approach)>, BadCombination> {
    if entries.is_empty() {
        return Err(BadCombination {
            given: String::new(),
            why: "the list is empty".into(),
        });
    }
    entries
        .iter()
        .map(|e| {
            let bad = |why: String| BadCombination {
                given: e.clone(),
                why,
            };
            let (o, a) = e.split_once('/').ok_or_else(|| bad("no '/'".into()))?;
            let o: Orientation = o
                .parse()
                .map_err(|x: crate::gripper::GripperError| bad(x.to_string()))?;
            let a = Approach::ALL
                .into_iter()
                .find(|x| x.name() == a)
                .ok_or_else(|| bad(format!("unknown approach '{a}', expected x, y or z")))?;
            Ok((o, a))
        })
        .collect()
}

/// The simulated gripper and its schedule.
pub struct GripperSim {
    sim: GraspSimulator,
    combos: Vec<(Orientation, Approach)>,
    pick: ChaCha8Rng,
    source: String,
    trials: u64,
    fingers: FingerState,
    auto_jam_done: bool,
    queries: Vec<SuperquadricObject>,
    id_base: u64,
}

impl GripperSim {
    /// A simulation of `gripper` trying `combos`, seeded with `seed`, measured
    /// on `eval_objects` fixed query objects.
    pub fn new(
        gripper: ParallelJawGripper,
        combos: Vec<(Orientation, Approach)>,
        p_flip: f64,
        seed: u64,
        source: String,
        eval_objects: usize,
    ) -> Result<Self, crate::gripper::GripperError> {
        let objects = ObjectDistribution::default();
        let mut query_rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(2));
        let queries = (0..eval_objects)
            .map(|_| objects.sample(&mut query_rng))
            .collect();
        Ok(Self {
            sim: GraspSimulator::new(gripper, objects, p_flip, seed)?,
            combos,
            pick: ChaCha8Rng::seed_from_u64(seed.wrapping_add(1)),
            source,
            trials: 0,
            fingers: FingerState::Healthy,
            auto_jam_done: false,
            queries,
            id_base: 0,
        })
    }

    /// Numbers trials from `base + 1` on, so that runs of the simulator do
    /// not reuse the trial ids of earlier runs (a learner with durable state
    /// would drop them as duplicates).
    pub fn number_trials_after(&mut self, base: u64) {
        self.id_base = base;
    }

    /// Changes the label noise for the following trials.
    pub fn set_p_flip(&mut self, p_flip: f64) -> Result<(), crate::gripper::GripperError> {
        let gripper = *self.sim.gripper();
        let objects = *self.sim.objects();
        // Keep the stream reproducible: reseed from the trial count.
        self.sim = GraspSimulator::new(gripper, objects, p_flip, self.trials ^ 0x5eed)?;
        Ok(())
    }

    /// Trials published so far.
    pub fn trials(&self) -> u64 {
        self.trials
    }

    /// The fingers' state now.
    pub fn fingers(&self) -> FingerState {
        self.fingers
    }

    /// Jams or repairs the finger now.
    pub fn set_jammed(&mut self, jammed: bool) {
        self.fingers = if jammed {
            FingerState::Jammed
        } else {
            FingerState::Healthy
        };
        self.auto_jam_done = true;
    }

    /// The next trial as an outcome message. Jams first when `jam_after`
    /// trials are done (once; 0 = never).
    pub fn next_outcome(&mut self, jam_after: u64) -> (GraspOutcome, bool) {
        let mut jammed_now = false;
        if jam_after > 0 && self.trials >= jam_after && !self.auto_jam_done {
            self.set_jammed(true);
            jammed_now = true;
        }
        let (orientation, approach) = self.combos[self.pick.random_range(0..self.combos.len())];
        let trial = self.sim.trial(orientation, approach, self.fingers);
        self.trials += 1;
        let outcome = GraspOutcome {
            stamp: Time::now(),
            source: self.source.clone(),
            trial_id: self.id_base + self.trials,
            orientation: orientation.name().to_owned(),
            approach: approach.name().to_owned(),
            object_extents: trial.object.description().to_vec(),
            success: trial.success,
        };
        (outcome, jammed_now)
    }

    /// The source name its outcomes carry.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The fixed query objects.
    pub fn queries(&self) -> &[SuperquadricObject] {
        &self.queries
    }

    /// The combinations tried.
    pub fn combos(&self) -> &[(Orientation, Approach)] {
        &self.combos
    }

    /// Ground truth for one query under the current finger state.
    pub fn truth(&self, object: &SuperquadricObject, orientation: Orientation, approach: Approach) -> bool {
        self.sim
            .gripper()
            .feasible(object, orientation, approach, self.fingers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_parse_and_errors_explain() {
        let ok = parse_combinations(&["z_up/z".into(), "x_up/y".into()]).unwrap();
        assert_eq!(
            ok,
            vec![(Orientation::ZUp, Approach::Z), (Orientation::XUp, Approach::Y)]
        );
        for bad in ["z_up", "w_up/z", "z_up/q"] {
            assert!(parse_combinations(&[bad.into()]).is_err(), "{bad}");
        }
        assert!(parse_combinations(&[]).is_err());
    }

    #[test]
    fn jams_once_on_schedule_and_numbers_trials() {
        let mut s = GripperSim::new(
            ParallelJawGripper::paper(),
            vec![(Orientation::ZUp, Approach::Z)],
            0.0,
            3,
            "t".into(),
            10,
        )
        .unwrap();
        for i in 1..=5u64 {
            let (o, jammed_now) = s.next_outcome(3);
            assert_eq!(o.trial_id, i);
            assert_eq!(jammed_now, i == 4);
            assert_eq!(o.object_extents.len(), 3);
        }
        assert_eq!(s.fingers(), FingerState::Jammed);
        s.set_jammed(false);
        s.next_outcome(3);
        assert_eq!(
            s.fingers(),
            FingerState::Healthy,
            "the scheduled jam happens once"
        );
    }
}
