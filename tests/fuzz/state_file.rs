//! Target `state_file`: snapshot bytes as the state database stores them,
//! damaged, through [`Snapshot::decode`](PersistedSnapshot::decode) and
//! [`FeasibilityState::from_snapshot`], the path every restart takes.
//!
//! The bytes start from a real snapshot of a node that learned a few dozen
//! outcomes from two sources (so stores, free slots, recently-reached marks
//! and trial-id windows are all present), then get byte edits: overwritten
//! bytes and lengths, truncation, insertion, removal. A damaged snapshot
//! must be refused with a reason, never panic, and one that is accepted must
//! give a sound state that answers queries and keeps learning.

use std::sync::OnceLock;

use darling_grasp::core::LearnerParams;
use darling_grasp::persist::{Entry, Snapshot as PersistedSnapshot};
use darling_grasp::ros::feasibility::state::FeasibilityState;
use darling_grasp::ros::msgs::{GraspFeasibilityRequest, GraspOutcome};
use proptest::prelude::*;

use crate::generators::{apply_byte_edits, byte_edits, random_bytes};
use crate::{check, fuzz};

fn outcome(source: &str, id: u64) -> GraspOutcome {
    let x = (id % 9) as f64;
    GraspOutcome {
        source: source.into(),
        trial_id: id,
        orientation: ["x_up", "y_up", "z_up"][(id % 3) as usize].into(),
        approach: ["x", "y", "z"][(id / 3 % 3) as usize].into(),
        object_extents: vec![0.01 + 0.002 * x, 0.03 + 0.001 * x, 0.06],
        success: !id.is_multiple_of(4),
        ..Default::default()
    }
}

/// The encoded snapshot of a small node state, made once.
fn valid_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let params = LearnerParams::default()
            .beta(0.3)
            .bin_size(2)
            .check()
            .expect("valid");
        let mut state = FeasibilityState::new(params).expect("the nine maps");
        let mut seq = 0;
        for id in 1..=60 {
            for source in ["robot_1", "sim"] {
                let admitted = state.admit(&outcome(source, id)).expect("a valid outcome");
                state.apply_committed(&Entry::Outcome(admitted));
                seq += 1;
            }
        }
        state.snapshot(seq).encode()
    })
}

fn damaged() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        8 => byte_edits().prop_map(|edits| apply_byte_edits(valid_bytes().to_vec(), &edits)),
        1 => random_bytes(),
    ]
}

#[test]
fn state_file() {
    fuzz("state_file", damaged(), |bytes| {
        let snapshot = match PersistedSnapshot::decode(&bytes) {
            Ok(s) => s,
            Err(reason) => return check(!reason.trim().is_empty(), || "empty rejection reason".into()),
        };
        let mut state = match FeasibilityState::from_snapshot(&snapshot) {
            Ok(s) => s,
            Err(reason) => return check(!reason.trim().is_empty(), || "empty rejection reason".into()),
        };
        // Accepted: a state a node could run on.
        restorable(&state)?;
        state.rebuild_all_now();
        let answer = state.query(&GraspFeasibilityRequest {
            object_extents: vec![0.02, 0.04, 0.06],
            ..Default::default()
        });
        check(answer.status == 0, || {
            format!("a restored state refused a valid query: {answer:?}")
        })?;
        for id in 1000..1010 {
            let _ = state
                .admit(&outcome("robot_1", id))
                .map(|a| state.apply_committed(&Entry::Outcome(a)));
        }
        restorable(&state)
    });
}

/// What a restore guarantees of every stored exemplar: a weight in (0, 1]
/// and a finite location. Not [θ, 1]: θ may have been raised since the
/// exemplar was stored, and forgetting removes it only when next reached.
fn restorable(state: &FeasibilityState) -> Result<(), TestCaseError> {
    for m in state.maps().maps() {
        for e in m.learner().exemplars() {
            check(e.weight > 0.0 && e.weight <= 1.0, || {
                format!(
                    "map {}/{}: exemplar {} has weight {}",
                    m.orientation(),
                    m.approach(),
                    e.id,
                    e.weight
                )
            })?;
            check(e.location.iter().all(|v| v.is_finite()), || {
                format!(
                    "map {}/{}: exemplar {} at {:?}",
                    m.orientation(),
                    m.approach(),
                    e.id,
                    e.location
                )
            })?;
        }
    }
    Ok(())
}
