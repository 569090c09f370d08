//! What a feasibility node has learned, captured bit for bit, so a test can
//! show that a rejected input changed none of it.

use darling_grasp::core::DarlingTree;
use darling_grasp::ros::feasibility::state::FeasibilityState;

/// One exemplar: id, location bits, outcome, weight bits.
type ExemplarBits = (u64, Vec<u64>, bool, u64);

/// One selection map's learned state.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSnapshot {
    observations: u64,
    next_id: u64,
    exemplars: Vec<ExemplarBits>,
    tree: Option<DarlingTree>,
}

/// Every map's learned state and the parameters in force.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    maps: Vec<MapSnapshot>,
    params: String,
}

impl Snapshot {
    /// Captures `state`.
    pub fn of(state: &FeasibilityState) -> Self {
        let maps = state
            .maps()
            .maps()
            .iter()
            .map(|m| {
                let l = m.learner();
                MapSnapshot {
                    observations: l.observations(),
                    next_id: l.store().next_id(),
                    exemplars: l
                        .exemplars()
                        .map(|e| {
                            (
                                e.id,
                                e.location.iter().map(|v| v.to_bits()).collect(),
                                e.success,
                                e.weight.to_bits(),
                            )
                        })
                        .collect(),
                    tree: l.tree().cloned(),
                }
            })
            .collect();
        Self {
            maps,
            params: format!("{:?}", state.params()),
        }
    }

    /// Observations learned by all maps together.
    pub fn total_observations(&self) -> u64 {
        self.maps.iter().map(|m| m.observations).sum()
    }
}

/// Every stored exemplar is sound: weight in [θ, 1], location finite and
/// at most `max_coordinate` in magnitude.
pub fn sound(state: &FeasibilityState, max_coordinate: f64) -> Result<(), String> {
    let theta = state.params().theta();
    for m in state.maps().maps() {
        for e in m.learner().exemplars() {
            if !(e.weight >= theta && e.weight <= 1.0) {
                return Err(format!(
                    "map {}/{}: exemplar {} has weight {} outside [{theta}, 1]",
                    m.orientation(),
                    m.approach(),
                    e.id,
                    e.weight
                ));
            }
            if !e
                .location
                .iter()
                .all(|v| v.is_finite() && v.abs() <= max_coordinate)
            {
                return Err(format!(
                    "map {}/{}: exemplar {} at {:?}",
                    m.orientation(),
                    m.approach(),
                    e.id,
                    e.location
                ));
            }
        }
    }
    Ok(())
}
