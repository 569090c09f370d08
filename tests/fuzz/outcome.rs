//! Target `outcome`: grasp outcomes, as messages and as raw CDR bytes,
//! into [`FeasibilityState::ingest`].
//!
//! Each case is a short stream mixing valid outcomes (with repeated trial
//! ids), mutated ones and wholly random ones, with tree builds installed in
//! between. Every message is judged independently by [`expected`] (the
//! documented rules, written again here) and the state must agree: accepted
//! exactly when valid, rejected with the right reason naming the field,
//! and a rejection leaves every map bit for bit as it was.

use std::collections::HashSet;

use darling_grasp::core::LearnerParams;
use darling_grasp::ros::feasibility::state::{FeasibilityState, MAX_EXTENT_M, MAX_SOURCE_BYTES, RebuildJob};
use darling_grasp::ros::msgs::GraspOutcome;
use darling_grasp::ros::std_msgs::Time;
use proptest::prelude::*;
use ros2_client::dds::rustdds::serialization::{
    CDRSerializerAdapter, RepresentationIdentifier, deserialize_from_cdr_with_rep_id,
};

use crate::generators::{apply_byte_edits, byte_edits, hostile_f64, hostile_name, random_bytes};
use crate::snapshot::{Snapshot, sound};
use crate::{check, check_reason, cut, fuzz};

pub const ORIENTATIONS: &[&str] = &["x_up", "y_up", "z_up"];
pub const APPROACHES: &[&str] = &["x", "y", "z"];
const SOURCES: &[&str] = &["robot_1", "robot_2", "sim"];

/// One step of a case.
#[derive(Debug, Clone)]
enum Step {
    /// A decoded message.
    Message(GraspOutcome),
    /// Bytes off the wire, decoded as the subscription does.
    Bytes(Vec<u8>),
    /// Build and install every pending tree.
    Install,
}

fn sorted_extents() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.005f64..0.08, 3).prop_map(|mut v| {
        v.sort_by(f64::total_cmp);
        v
    })
}

fn valid() -> impl Strategy<Value = GraspOutcome> {
    (
        prop::sample::select(SOURCES),
        0u64..48,
        prop::sample::select(ORIENTATIONS),
        prop::sample::select(APPROACHES),
        sorted_extents(),
        any::<bool>(),
    )
        .prop_map(|(source, trial_id, o, a, object_extents, success)| GraspOutcome {
            stamp: Time { sec: 0, nanosec: 0 },
            source: source.into(),
            trial_id,
            orientation: o.into(),
            approach: a.into(),
            object_extents,
            success,
        })
}

fn hostile_extents() -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        6 => prop::collection::vec(hostile_f64(), 3),
        2 => prop::collection::vec(hostile_f64(), 0..8),
        1 => prop_oneof![99 => Just(Vec::new()), 1 => (1usize << 10..1 << 17).prop_map(|n| vec![0.01; n])],
    ]
}

/// One field of an outcome replaced by a hostile value.
#[derive(Debug, Clone)]
enum Edit {
    Source(String),
    Orientation(String),
    Approach(String),
    Extents(Vec<f64>),
    Extent(prop::sample::Index, f64),
    TrialId(u64),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        1 => hostile_name(SOURCES).prop_map(Edit::Source),
        1 => hostile_name(ORIENTATIONS).prop_map(Edit::Orientation),
        1 => hostile_name(APPROACHES).prop_map(Edit::Approach),
        1 => hostile_extents().prop_map(Edit::Extents),
        2 => (any::<prop::sample::Index>(), hostile_f64()).prop_map(|(i, x)| Edit::Extent(i, x)),
        1 => any::<u64>().prop_map(Edit::TrialId),
    ]
}

/// A valid outcome with one or two fields replaced by hostile values.
fn mutated() -> impl Strategy<Value = GraspOutcome> {
    (valid(), prop::collection::vec(edit(), 1..3)).prop_map(|(mut o, edits)| {
        for e in edits {
            match e {
                Edit::Source(s) => o.source = s,
                Edit::Orientation(s) => o.orientation = s,
                Edit::Approach(s) => o.approach = s,
                Edit::Extents(v) => o.object_extents = v,
                Edit::Extent(i, x) if !o.object_extents.is_empty() => {
                    let k = i.index(o.object_extents.len());
                    o.object_extents[k] = x;
                }
                Edit::Extent(_, x) => o.object_extents.push(x),
                Edit::TrialId(id) => o.trial_id = id,
            }
        }
        o
    })
}

fn random() -> impl Strategy<Value = GraspOutcome> {
    (
        hostile_name(SOURCES),
        any::<u64>(),
        hostile_name(ORIENTATIONS),
        hostile_name(APPROACHES),
        hostile_extents(),
        any::<bool>(),
        any::<i32>(),
        any::<u32>(),
    )
        .prop_map(
            |(source, trial_id, orientation, approach, object_extents, success, sec, nanosec)| GraspOutcome {
                stamp: Time { sec, nanosec },
                source,
                trial_id,
                orientation,
                approach,
                object_extents,
                success,
            },
        )
}

/// CDR bytes: a valid encoding with edits, or random bytes.
fn wire_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        3 => (valid(), byte_edits()).prop_map(|(o, edits)| apply_byte_edits(encode(&o), &edits)),
        1 => valid().prop_map(|o| encode(&o)),
        1 => random_bytes(),
    ]
}

fn encode(o: &GraspOutcome) -> Vec<u8> {
    use ros2_client::dds::rustdds::no_key::SerializerAdapter;
    CDRSerializerAdapter::<GraspOutcome>::to_bytes(o)
        .expect("a valid outcome encodes")
        .to_vec()
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        5 => valid().prop_map(Step::Message),
        4 => mutated().prop_map(Step::Message),
        2 => random().prop_map(Step::Message),
        2 => wire_bytes().prop_map(Step::Bytes),
        1 => Just(Step::Install),
    ]
}

/// The reason kind the documented rules give, or `None` for a valid outcome.
fn expected(o: &GraspOutcome, accepted: &HashSet<(String, u64)>) -> Option<&'static str> {
    if o.source.is_empty() {
        return Some("empty_source");
    }
    if o.source.len() > MAX_SOURCE_BYTES {
        return Some("source_too_long");
    }
    if o.object_extents.len() != 3 {
        return Some("wrong_length");
    }
    for &v in &o.object_extents {
        if !v.is_finite() {
            return Some("not_finite");
        }
        if v <= 0.0 {
            return Some("not_positive");
        }
        if v > MAX_EXTENT_M {
            return Some("too_large");
        }
    }
    let e = &o.object_extents;
    if !(e[0] <= e[1] && e[1] <= e[2]) {
        return Some("not_sorted");
    }
    if !ORIENTATIONS.contains(&o.orientation.as_str()) {
        return Some("unknown_orientation");
    }
    if !APPROACHES.contains(&o.approach.as_str()) {
        return Some("unknown_approach");
    }
    if accepted.contains(&(o.source.clone(), o.trial_id)) {
        return Some("duplicate");
    }
    None
}

/// The words a reason of each kind must contain.
fn field_of(kind: &str) -> &'static [&'static str] {
    match kind {
        "empty_source" | "source_too_long" => &["source"],
        "unknown_orientation" => &["orientation"],
        "unknown_approach" => &["approach"],
        "duplicate" => &["trial id"],
        _ => &["object_extents"],
    }
}

struct Case {
    state: FeasibilityState,
    jobs: Vec<RebuildJob>,
    accepted: HashSet<(String, u64)>,
}

impl Case {
    fn ingest(&mut self, o: &GraspOutcome) -> Result<(), TestCaseError> {
        let before = Snapshot::of(&self.state);
        let counters = self.state.counters.clone();
        let want = expected(o, &self.accepted);
        match self.state.ingest(o) {
            Err(reason) => {
                let text = reason.to_string();
                check(want == Some(reason.kind()), || {
                    format!(
                        "rejected as {} ({}), expected {want:?}",
                        reason.kind(),
                        cut(&text)
                    )
                })?;
                check_reason(&text, field_of(reason.kind()))?;
                check(text.len() <= 512, || format!("reason of {} bytes", text.len()))?;
                check(Snapshot::of(&self.state) == before, || {
                    format!("a rejected outcome ({}) changed the learned state", reason.kind())
                })?;
                let c = &self.state.counters;
                check(c.accepted == counters.accepted, || {
                    "accepted counter moved".into()
                })?;
                check(c.rejected_total() == counters.rejected_total() + 1, || {
                    "rejection not counted once".into()
                })?;
            }
            Ok(job) => {
                check(want.is_none(), || {
                    format!("accepted, expected rejection {want:?}")
                })?;
                self.accepted.insert((o.source.clone(), o.trial_id));
                check(self.state.counters.accepted == counters.accepted + 1, || {
                    "acceptance not counted once".into()
                })?;
                let learned: u64 = self
                    .state
                    .maps()
                    .maps()
                    .iter()
                    .map(|m| m.learner().observations())
                    .sum();
                check(learned == before.total_observations() + 1, || {
                    "an accepted outcome was not learned exactly once".into()
                })?;
                self.jobs.extend(job);
                sound(&self.state, MAX_EXTENT_M).map_err(TestCaseError::fail)?;
            }
        }
        Ok(())
    }

    fn install(&mut self) -> Result<(), TestCaseError> {
        while let Some(job) = self.jobs.pop() {
            let (map, tree) = job.build();
            self.jobs.extend(self.state.install(map, tree, 0.0));
        }
        sound(&self.state, MAX_EXTENT_M).map_err(TestCaseError::fail)
    }
}

#[test]
fn outcome() {
    let strategy = (1usize..6, prop::collection::vec(step(), 1..16));
    fuzz("outcome", strategy, |(rebuild_every, steps)| {
        let params = LearnerParams::default()
            .rebuild_every(rebuild_every)
            .bin_size(2)
            .check()
            .expect("valid parameters");
        let mut case = Case {
            state: FeasibilityState::new(params).expect("the nine maps"),
            jobs: Vec::new(),
            accepted: HashSet::new(),
        };
        for step in &steps {
            match step {
                Step::Message(o) => case.ingest(o)?,
                Step::Bytes(bytes) => {
                    for rep in [RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE] {
                        match deserialize_from_cdr_with_rep_id::<GraspOutcome>(bytes, rep) {
                            Ok((o, _)) => case.ingest(&o)?,
                            Err(e) => check(!e.to_string().is_empty(), || "empty decode error".into())?,
                        }
                    }
                }
                Step::Install => case.install()?,
            }
        }
        case.install()
    });
}
