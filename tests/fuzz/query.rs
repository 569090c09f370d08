//! Target `query`: feasibility requests, as messages and as raw CDR bytes,
//! into [`FeasibilityState::query`] on a trained state, under each variant.
//!
//! The status must be the one the documented rules give; an error names the
//! field in a short message and carries no candidates; an answer has one
//! candidate per matching map with a sound interval, best first; and no
//! query changes what was learned.

use std::cell::RefCell;

use darling_grasp::core::{LearnerParams, Variant};
use darling_grasp::ros::feasibility::state::{FeasibilityState, MAX_EXTENT_M, MAX_SOURCE_BYTES};
use darling_grasp::ros::msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};
use proptest::prelude::*;
use ros2_client::dds::rustdds::no_key::SerializerAdapter;
use ros2_client::dds::rustdds::serialization::{
    CDRSerializerAdapter, RepresentationIdentifier, deserialize_from_cdr_with_rep_id,
};

use crate::generators::{apply_byte_edits, byte_edits, hostile_f64, hostile_name, random_bytes};
use crate::outcome::{APPROACHES, ORIENTATIONS};
use crate::snapshot::Snapshot;
use crate::{check, check_reason, cut, fuzz};

type R = GraspFeasibilityResponse;

#[derive(Debug, Clone)]
enum Input {
    Request(GraspFeasibilityRequest),
    Bytes(Vec<u8>),
}

/// Names for the filters: mostly valid, often empty (= all), else hostile.
fn filter(known: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop_oneof![2 => Just(String::new()), 3 => hostile_name(known)]
}

fn extents() -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        4 => prop::collection::vec(0.005f64..0.08, 3).prop_map(|mut v| {
            v.sort_by(f64::total_cmp);
            v
        }),
        4 => prop::collection::vec(hostile_f64(), 3),
        2 => prop::collection::vec(hostile_f64(), 0..8),
        1 => prop_oneof![99 => Just(Vec::new()), 1 => (1usize << 10..1 << 17).prop_map(|n| vec![0.01; n])],
    ]
}

fn request() -> impl Strategy<Value = GraspFeasibilityRequest> {
    (
        extents(),
        filter(ORIENTATIONS),
        filter(APPROACHES),
        filter(&["trainer"]),
    )
        .prop_map(
            |(object_extents, orientation, approach, source)| GraspFeasibilityRequest {
                object_extents,
                orientation,
                approach,
                mode: GraspFeasibilityRequest::MODE_EXPLOIT,
                source,
            },
        )
}

fn encode(r: &GraspFeasibilityRequest) -> Vec<u8> {
    CDRSerializerAdapter::<GraspFeasibilityRequest>::to_bytes(r)
        .expect("a request encodes")
        .to_vec()
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        6 => request().prop_map(Input::Request),
        2 => (request(), byte_edits()).prop_map(|(r, e)| Input::Bytes(apply_byte_edits(encode(&r), &e))),
        1 => random_bytes().prop_map(Input::Bytes),
    ]
}

/// A state that has learned 900 outcomes over all nine maps, trees installed.
fn trained(variant: Variant) -> FeasibilityState {
    let params = LearnerParams::default()
        .rebuild_every(25)
        .variant(variant)
        .check()
        .expect("valid");
    let mut state = FeasibilityState::new(params).expect("the nine maps");
    let mut jobs = Vec::new();
    for id in 0..900u64 {
        let f = |k: u64| 0.005 + 0.075 * ((id * k % 997) as f64 / 997.0);
        let mut e = [f(37), f(101), f(313)];
        e.sort_by(f64::total_cmp);
        let o = GraspOutcome {
            source: "trainer".into(),
            trial_id: id,
            orientation: ORIENTATIONS[(id % 3) as usize].into(),
            approach: APPROACHES[(id / 3 % 3) as usize].into(),
            object_extents: e.to_vec(),
            success: e[0] < 0.038,
            ..GraspOutcome::default()
        };
        jobs.extend(state.ingest(&o).expect("valid training outcome"));
        while let Some(job) = jobs.pop() {
            let (m, t) = job.build();
            jobs.extend(state.install(m, t, 0.0));
        }
    }
    state
}

/// The status the documented rules give, checked in the order the .srv
/// lists them: extents, orientation, approach, source, mode.
fn expected(req: &GraspFeasibilityRequest) -> u8 {
    let e = &req.object_extents;
    let extents_ok = e.len() == 3
        && e.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= MAX_EXTENT_M)
        && e[0] <= e[1]
        && e[1] <= e[2];
    if !extents_ok {
        R::STATUS_BAD_EXTENTS
    } else if !req.orientation.is_empty() && !ORIENTATIONS.contains(&req.orientation.as_str()) {
        R::STATUS_UNKNOWN_ORIENTATION
    } else if !req.approach.is_empty() && !APPROACHES.contains(&req.approach.as_str()) {
        R::STATUS_UNKNOWN_APPROACH
    } else if req.source.len() > MAX_SOURCE_BYTES {
        R::STATUS_BAD_SOURCE
    } else if !req.source.is_empty() && req.source != "trainer" {
        // Only "trainer" has reported outcomes to the trained state.
        R::STATUS_UNKNOWN_SOURCE
    } else if req.mode > GraspFeasibilityRequest::MODE_LEARN {
        R::STATUS_UNKNOWN_MODE
    } else {
        R::STATUS_OK
    }
}

fn judge(
    state: &RefCell<FeasibilityState>,
    before: &Snapshot,
    req: &GraspFeasibilityRequest,
) -> Result<(), TestCaseError> {
    let counters = state.borrow().counters.clone();
    let r = state.borrow_mut().query(req);
    let want = expected(req);
    check(r.status == want, || {
        format!("status {} ({}), expected {want}", r.status, cut(&r.message))
    })?;
    let c = &state.borrow().counters;
    check(
        c.queries_ok + c.queries_bad == counters.queries_ok + counters.queries_bad + 1,
        || "query not counted once".into(),
    )?;
    if r.status != R::STATUS_OK {
        let field: &[&str] = match r.status {
            R::STATUS_BAD_EXTENTS => &["object_extents"],
            R::STATUS_UNKNOWN_ORIENTATION => &["orientation"],
            R::STATUS_UNKNOWN_MODE => &["mode"],
            R::STATUS_BAD_SOURCE | R::STATUS_UNKNOWN_SOURCE => &["source"],
            _ => &["approach"],
        };
        check_reason(&r.message, field)?;
        check(r.message.len() <= 512, || {
            format!("message of {} bytes", r.message.len())
        })?;
        check(r.candidates.is_empty() && r.try_index == -1, || {
            "an error carries candidates or a try_index".into()
        })?;
    } else {
        let maps = |known: &[&str], given: &str| if given.is_empty() { known.len() } else { 1 };
        let n = maps(ORIENTATIONS, &req.orientation) * maps(APPROACHES, &req.approach);
        check(r.candidates.len() == n, || {
            format!("{} candidates, expected {n}", r.candidates.len())
        })?;
        // Under the improved variant a region without exemplars may still be
        // answered feasible (its nearest exemplars' vote); under the paper's
        // rules it never is.
        let improved = state.borrow().params().variant() == Variant::Improved;
        for c in &r.candidates {
            let no_evidence =
                c.support == 0 && c.p_lower.is_nan() && c.p_upper.is_nan() && (improved || !c.feasible);
            let interval = 0.0 <= c.p_lower && c.p_lower <= c.p_upper && c.p_upper <= 1.0;
            check(no_evidence || interval, || format!("unsound candidate {c:?}"))?;
            // One source has no fleet to depart from: the fleet's evidence.
            check(
                c.evidence == darling_grasp::ros::msgs::GraspCandidate::EVIDENCE_FLEET,
                || format!("a lone source answered from its own evidence: {c:?}"),
            )?;
        }
        let to_try = usize::try_from(r.try_index).ok().filter(|i| *i < n);
        check(to_try.is_some(), || {
            format!("try_index {} of {n} candidates", r.try_index)
        })?;
        let first_infeasible = r.candidates.iter().position(|c| !c.feasible).unwrap_or(n);
        check(
            r.candidates[first_infeasible..].iter().all(|c| !c.feasible),
            || "feasible candidates are not ranked first".into(),
        )?;
    }
    check(Snapshot::of(&state.borrow()) == *before, || {
        "a query changed the learned state".into()
    })
}

#[test]
fn query() {
    let states = [Variant::Paper, Variant::Improved].map(|v| {
        let state = RefCell::new(trained(v));
        let before = Snapshot::of(&state.borrow());
        (state, before)
    });
    fuzz("query", input(), |input| {
        for (state, before) in &states {
            match &input {
                Input::Request(req) => judge(state, before, req)?,
                Input::Bytes(bytes) => {
                    for rep in [RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE] {
                        if let Ok((req, _)) =
                            deserialize_from_cdr_with_rep_id::<GraspFeasibilityRequest>(bytes, rep)
                        {
                            judge(state, before, &req)?;
                        }
                    }
                }
            }
        }
        Ok(())
    });
}
