//! The state's side of durability: admit an outcome (check it and reserve
//! its trial id) before its commit, learn it after; replay journal entries;
//! take and restore snapshots. No I/O here: the node and the restore code
//! move the bytes.

use super::fleet::NodeFleet;
use super::{FeasibilityState, MapStatus, RebuildJob, Rejection, TrialIds};
use crate::core::forgetting::StoreParts;
use crate::core::{Learner, LearnerValidParams};
use crate::persist::snapshot::FleetSnapshot;
use crate::persist::{Entry, MapSnapshot, OutcomeRecord, Snapshot, SourceIds};
use crate::ros::msgs::GraspOutcome;

/// An outcome that passed every check and awaits its commit.
pub type Admitted = OutcomeRecord;

impl FeasibilityState {
    /// Checks an outcome and reserves its (source, trial_id) without learning
    /// it; a rejection is counted. Learn it with [`Self::apply_committed`]
    /// once it is durable.
    pub fn admit(&mut self, outcome: &GraspOutcome) -> Result<Admitted, Rejection> {
        let result = self.check_and_reserve(outcome);
        if let Err(r) = &result {
            self.refuse(r);
        }
        result
    }

    /// Counts an outcome refused before it was checked ([`Rejection::Overloaded`]).
    pub fn refuse(&mut self, reason: &Rejection) {
        *self.counters.rejected.entry(reason.kind()).or_default() += 1;
    }

    /// Learns a committed entry and counts it; returns the rebuild jobs it starts.
    pub fn apply_committed(&mut self, entry: &Entry) -> Vec<RebuildJob> {
        match entry {
            Entry::Outcome(record) => {
                self.counters.accepted += 1;
                self.commit_trial_id(record);
                self.learn(record).into_iter().collect()
            }
            Entry::Params(p) => self.set_params(p.clone()),
            Entry::Fleet(f) => {
                self.fleet.set_params(*f);
                Vec::new()
            }
        }
    }

    /// Applies one journal entry during a restore: like
    /// [`Self::apply_committed`], but starts no rebuild (trees are built
    /// once at the end, [`Self::rebuild_all_now`]), and an entry the node
    /// could never have committed is an error.
    pub fn replay(&mut self, entry: &Entry) -> Result<(), String> {
        match entry {
            Entry::Outcome(o) => {
                super::check_extents(&o.extents).map_err(|e| e.to_string())?;
                self.map_index(&o.orientation, &o.approach)
                    .map_err(|e| e.to_string())?;
                if !self.commit_trial_id(o) {
                    return Err(format!(
                        "trial {} of source '{}' is journaled twice",
                        o.trial_id, o.source
                    ));
                }
                self.observe(o);
                self.counters.accepted += 1;
                // What a replay raises or clears was logged when it happened.
                self.fleet.take_events();
            }
            Entry::Params(p) => self.set_params_quietly(p.clone()),
            Entry::Fleet(f) => self.fleet.set_params(*f),
        }
        Ok(())
    }

    fn set_params_quietly(&mut self, params: LearnerValidParams) {
        self.params = params.clone();
        self.fleet.set_learner_params(&params);
        for m in self.maps.maps_mut() {
            m.learner_mut().set_params(params.clone());
        }
    }

    /// Builds every map's tree from its store, here and now (at start-up,
    /// before any query): the restored trees are those built over the
    /// restored stores.
    pub fn rebuild_all_now(&mut self) {
        for m in self.maps.maps_mut() {
            m.learner_mut().rebuild();
        }
        self.fleet.rebuild_all();
        for s in &mut self.status {
            *s = MapStatus {
                rebuilds: 1,
                last_rebuild: Some(std::time::Instant::now()),
                ..MapStatus::default()
            };
        }
    }

    /// Names of the maps and their attributes, stored with the state so a
    /// state made for other maps is refused.
    pub fn maps_fingerprint(&self) -> String {
        let names = self.maps.description();
        self.maps
            .maps()
            .iter()
            .map(|m| {
                let attrs: Vec<&str> = m.attributes().iter().map(|&i| names[i].as_str()).collect();
                format!("{}/{}({})", m.orientation(), m.approach(), attrs.join(","))
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The learned state after journal entry `seq`.
    pub fn snapshot(&self, seq: u64) -> Snapshot {
        let mut sources: Vec<SourceIds> = self
            .trial_ids
            .iter()
            // Sources with only reserved ids have nothing committed yet.
            .filter(|(_, ids)| ids.has_committed())
            .map(|(source, ids)| SourceIds {
                source: source.clone(),
                floor: ids.floor(),
                seen: ids.runs().collect(),
            })
            .collect();
        sources.sort_by(|a, b| a.source.cmp(&b.source));
        Snapshot {
            seq,
            params: self.params.clone(),
            accepted: self.counters.accepted,
            maps: self
                .maps
                .maps()
                .iter()
                .map(|m| MapSnapshot {
                    orientation: m.orientation().to_owned(),
                    approach: m.approach().to_owned(),
                    observations: m.learner().observations(),
                    store: m.learner().store_parts(),
                })
                .collect(),
            sources,
            fleet: Some(FleetSnapshot {
                params: *self.fleet.params(),
                maps: self.fleet.to_parts(),
            }),
        }
    }

    /// The state a snapshot describes (no trees yet: see [`Self::rebuild_all_now`]).
    pub fn from_snapshot(snapshot: &Snapshot) -> Result<Self, String> {
        let mut state = Self::new(snapshot.params.clone()).map_err(|e| e.to_string())?;
        if snapshot.maps.len() != state.maps.maps().len() {
            return Err(format!(
                "holds {} maps, this node has {}",
                snapshot.maps.len(),
                state.maps.maps().len()
            ));
        }
        for (m, saved) in state.maps.maps_mut().iter_mut().zip(&snapshot.maps) {
            if m.orientation() != saved.orientation || m.approach() != saved.approach {
                return Err(format!(
                    "map {}/{} where {}/{} was expected",
                    saved.orientation,
                    saved.approach,
                    m.orientation(),
                    m.approach()
                ));
            }
            if saved.store.dims != m.attributes().len() {
                return Err(format!(
                    "map {}/{}: wrong number of attributes",
                    saved.orientation, saved.approach
                ));
            }
            let parts: StoreParts = saved.store.clone();
            *m.learner_mut() = Learner::from_parts(parts, saved.observations, snapshot.params.clone())
                .map_err(|e| format!("map {}/{}: {e}", saved.orientation, saved.approach))?;
        }
        for s in &snapshot.sources {
            let ids =
                TrialIds::restore(s.floor, &s.seen).map_err(|e| format!("source '{}': {e}", s.source))?;
            state.trial_ids.insert(s.source.clone(), ids);
        }
        if let Some(f) = &snapshot.fleet {
            state.fleet = NodeFleet::from_parts(f.maps.clone(), &state.maps, &snapshot.params, f.params)?;
        }
        state.counters.accepted = snapshot.accepted;
        Ok(state)
    }
}
