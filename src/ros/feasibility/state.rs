//! The feasibility node's state, without any ROS I/O: outcome validation and
//! counters, the selection maps, background-rebuild bookkeeping and query
//! answers. The node feeds it messages; tests drive it directly.

use std::collections::{BTreeMap, HashMap};
use std::num::NonZeroUsize;
use std::time::Instant;

use crate::core::{
    Candidate, DarlingTree, LearnerValidParams, Prediction, SelectionMaps, TrainingSet, choose_to_learn,
};
mod durable;
pub mod fleet;
mod rejection;
mod trial_ids;

pub use durable::Admitted;
use fleet::{NodeFleet, evidence_code};
use rejection::echo;
/// A name as echoed in messages and logs: cut to 64 characters.
pub use rejection::echo as echo_name;
pub use rejection::{MAX_EXTENT_M, MAX_SOURCE_BYTES, MAX_UNLEARNED, Rejection, check_extents};
use trial_ids::TrialIds;

use crate::gripper::{OBJECT_DESCRIPTION, selection_map_specs};
use crate::persist::OutcomeRecord;
use crate::ros::msgs::{GraspCandidate, GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};

/// Sources tracked for duplicate detection unless `max_sources` says otherwise.
///
/// A fleet feeding one learner has a handful to a few dozen robots and
/// simulators; 256 leaves room for renamed and replaced ones over years.
/// It bounds the windows to 256 × 100,000 ids (the window per source) even against a
/// publisher that puts a new source name in every message.
pub const DEFAULT_MAX_SOURCES: NonZeroUsize = NonZeroUsize::new(256).expect("not zero");

/// A tree to build off the node's thread.
#[derive(Debug)]
pub struct RebuildJob {
    /// Index of the map in [`SelectionMaps::maps`].
    pub map: usize,
    /// Snapshot of the map's store.
    pub set: TrainingSet,
    /// Parameters to build with.
    pub params: LearnerValidParams,
}

impl RebuildJob {
    /// Builds the tree (pure; run it on a blocking pool).
    pub fn build(self) -> (usize, DarlingTree) {
        (self.map, DarlingTree::build(&self.set, &self.params))
    }
}

/// Per-map bookkeeping next to the core's learner.
#[derive(Debug, Default, Clone)]
struct MapStatus {
    building: bool,
    again: bool,
    rebuilds: u64,
    last_rebuild: Option<Instant>,
    last_build_s: f64,
}

/// Counters published on /diagnostics.
#[derive(Debug, Default, Clone)]
pub struct Counters {
    /// Outcomes learned.
    pub accepted: u64,
    /// Outcomes rejected, by reason.
    pub rejected: BTreeMap<&'static str, u64>,
    /// Queries answered with STATUS_OK.
    pub queries_ok: u64,
    /// Queries answered with an error status.
    pub queries_bad: u64,
}

impl Counters {
    /// All rejected outcomes.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.values().sum()
    }
}

/// The learner side of the node.
pub struct FeasibilityState {
    maps: SelectionMaps,
    status: Vec<MapStatus>,
    trial_ids: HashMap<String, TrialIds>,
    /// New sources are refused once this many are tracked; see
    /// [`Self::set_max_sources`].
    max_sources: NonZeroUsize,
    params: LearnerValidParams,
    /// Every map's sources: their own learners and departure tests.
    fleet: NodeFleet,
    /// Counters for /diagnostics.
    pub counters: Counters,
}

impl FeasibilityState {
    /// Nine maps (three orientations × three approaches) over the object
    /// extents, as the gripper model defines them.
    pub fn new(params: LearnerValidParams) -> Result<Self, crate::core::CoreError> {
        let maps = SelectionMaps::new(&OBJECT_DESCRIPTION, &selection_map_specs(), &params)?;
        let status = vec![MapStatus::default(); maps.maps().len()];
        let fleet = NodeFleet::new(maps.maps().len(), default_fleet_params());
        Ok(Self {
            maps,
            status,
            trial_ids: HashMap::new(),
            max_sources: DEFAULT_MAX_SOURCES,
            params,
            fleet,
            counters: Counters::default(),
        })
    }

    /// The fleet: every map's sources.
    pub fn fleet(&self) -> &NodeFleet {
        &self.fleet
    }

    /// The departure raises and clears since the last call, oldest first.
    pub fn take_fleet_events(&mut self) -> Vec<fleet::FleetEvent> {
        self.fleet.take_events()
    }

    /// Sets the fleet's departure test from the next outcome on.
    pub fn set_fleet_params(&mut self, params: crate::core::fleet::FleetValidParams) {
        self.fleet.set_params(params);
    }

    /// Limits the sources whose trial ids are tracked. A source not seen
    /// before is refused ([`Rejection::TooManySources`]) once `limit` are
    /// tracked; sources already tracked are never dropped, so their
    /// duplicates stay duplicates (a re-sent history is never learned
    /// twice). Refused outcomes are not journaled, so the limit never
    /// changes what a restore must rebuild, and a journal holding more
    /// sources (the limit was lowered) still replays.
    pub fn set_max_sources(&mut self, limit: NonZeroUsize) {
        self.max_sources = limit;
    }

    /// The limit of [`Self::set_max_sources`].
    pub fn max_sources(&self) -> NonZeroUsize {
        self.max_sources
    }

    /// Sources whose trial ids are tracked (committed or reserved).
    pub fn sources_tracked(&self) -> usize {
        self.trial_ids.len()
    }

    /// The selection maps.
    pub fn maps(&self) -> &SelectionMaps {
        &self.maps
    }

    /// Parameters in force.
    pub fn params(&self) -> &LearnerValidParams {
        &self.params
    }

    fn known(&self, f: impl Fn(&crate::core::SelectionMap) -> &str) -> String {
        let mut names: Vec<&str> = self.maps.maps().iter().map(f).collect();
        names.dedup();
        names.sort_unstable();
        names.dedup();
        names.join(", ")
    }

    fn map_index(&self, orientation: &str, approach: &str) -> Result<usize, Rejection> {
        if let Some(i) = self
            .maps
            .maps()
            .iter()
            .position(|m| m.orientation() == orientation && m.approach() == approach)
        {
            return Ok(i);
        }
        if !self.maps.maps().iter().any(|m| m.orientation() == orientation) {
            return Err(Rejection::UnknownOrientation {
                given: echo(orientation),
                known: self.known(|m| m.orientation()),
            });
        }
        Err(Rejection::UnknownApproach {
            given: echo(approach),
            known: self.known(|m| m.approach()),
        })
    }

    /// Validates and learns one outcome. Returns a rebuild job when the
    /// outcome's map is due and not already building.
    pub fn ingest(&mut self, outcome: &GraspOutcome) -> Result<Option<RebuildJob>, Rejection> {
        let result = self.try_ingest(outcome);
        match &result {
            Ok(_) => self.counters.accepted += 1,
            Err(r) => *self.counters.rejected.entry(r.kind()).or_default() += 1,
        }
        result
    }

    fn try_ingest(&mut self, outcome: &GraspOutcome) -> Result<Option<RebuildJob>, Rejection> {
        let record = self.check_and_reserve(outcome)?;
        self.commit_trial_id(&record);
        Ok(self.learn(&record))
    }

    /// Moves a reserved (source, trial_id) into its window: the outcome is
    /// committed (or, without durable state, learned at once).
    fn commit_trial_id(&mut self, record: &OutcomeRecord) -> bool {
        self.trial_ids
            .entry(record.source.clone())
            .or_default()
            .commit(record.trial_id)
    }

    /// Validates an outcome and reserves its (source, trial_id), so a second
    /// delivery is a duplicate even before the first is learned.
    fn check_and_reserve(&mut self, outcome: &GraspOutcome) -> Result<OutcomeRecord, Rejection> {
        if outcome.source.is_empty() {
            return Err(Rejection::EmptySource);
        }
        if outcome.source.len() > MAX_SOURCE_BYTES {
            return Err(Rejection::SourceTooLong(outcome.source.len()));
        }
        let extents = check_extents(&outcome.object_extents)?;
        self.map_index(&outcome.orientation, &outcome.approach)?;
        if !self.trial_ids.contains_key(&outcome.source) && self.trial_ids.len() >= self.max_sources.get() {
            return Err(Rejection::TooManySources {
                source_name: echo(&outcome.source),
                limit: self.max_sources.get(),
            });
        }
        let ids = self.trial_ids.entry(outcome.source.clone()).or_default();
        if !ids.reserve(outcome.trial_id) {
            return Err(Rejection::Duplicate {
                source_name: echo(&outcome.source),
                trial_id: outcome.trial_id,
            });
        }
        Ok(OutcomeRecord {
            source: outcome.source.clone(),
            trial_id: outcome.trial_id,
            orientation: outcome.orientation.clone(),
            approach: outcome.approach.clone(),
            extents,
            success: outcome.success,
        })
    }

    /// Learns a checked outcome; returns a rebuild job when its map is due.
    fn learn(&mut self, record: &OutcomeRecord) -> Option<RebuildJob> {
        let map = self.observe(record)?;
        self.request_rebuild(map)
    }

    /// Routes the outcome through its source's departure test, then
    /// forgets and stores what the shared map learns now; the map's index
    /// when a rebuild is due.
    fn observe(&mut self, record: &OutcomeRecord) -> Option<usize> {
        let index = self.map_index(&record.orientation, &record.approach).ok()?;
        let map = self.maps.maps().get(index)?;
        let mut location = Vec::with_capacity(map.attributes().len());
        map.project(&record.extents, &mut location);
        let outcome = (
            record.source.as_str(),
            record.trial_id,
            location.as_slice(),
            record.success,
        );
        let routed = self.fleet.observe(index, map, self.maps.description(), outcome)?;
        let learner = self.maps.maps_mut().get_mut(index)?.learner_mut();
        let mut due = false;
        for (x, success) in &routed.to_shared {
            // Checked when admitted; the core's own checks would only repeat ours.
            due |= learner.observe(x, *success).ok()?.rebuild_due;
        }
        due.then_some(index)
    }

    /// Starts a rebuild of `map`, or marks it to run again when one is in flight.
    pub fn request_rebuild(&mut self, map: usize) -> Option<RebuildJob> {
        let status = self.status.get_mut(map)?;
        if status.building {
            status.again = true;
            return None;
        }
        status.building = true;
        let learner = self.maps.maps_mut().get_mut(map)?.learner_mut();
        Some(RebuildJob {
            map,
            set: learner.take_training_set(),
            params: self.params.clone(),
        })
    }

    /// Installs a finished tree; returns the next job when more outcomes (or a
    /// parameter change) arrived during the build.
    pub fn install(&mut self, map: usize, tree: DarlingTree, build_s: f64) -> Option<RebuildJob> {
        let status = self.status.get_mut(map)?;
        status.building = false;
        status.rebuilds += 1;
        status.last_rebuild = Some(Instant::now());
        status.last_build_s = build_s;
        let again = std::mem::take(&mut status.again);
        self.maps
            .maps_mut()
            .get_mut(map)?
            .learner_mut()
            .install_tree(tree);
        if again { self.request_rebuild(map) } else { None }
    }

    /// Applies new learning parameters and relabels every map in the background.
    pub fn set_params(&mut self, params: LearnerValidParams) -> Vec<RebuildJob> {
        self.params = params.clone();
        self.fleet.set_learner_params(&params);
        for m in self.maps.maps_mut() {
            m.learner_mut().set_params(params.clone());
        }
        (0..self.status.len())
            .filter_map(|i| self.request_rebuild(i))
            .collect()
    }

    /// Answers a feasibility request; never fails, errors become statuses.
    pub fn query(&mut self, req: &GraspFeasibilityRequest) -> GraspFeasibilityResponse {
        let response = self.try_query(req);
        if response.status == GraspFeasibilityResponse::STATUS_OK {
            self.counters.queries_ok += 1;
        } else {
            self.counters.queries_bad += 1;
        }
        response
    }

    fn try_query(&self, req: &GraspFeasibilityRequest) -> GraspFeasibilityResponse {
        type R = GraspFeasibilityResponse;
        let extents = match check_extents(&req.object_extents) {
            Ok(e) => e,
            Err(e) => return R::error(R::STATUS_BAD_EXTENTS, e.to_string()),
        };
        let orientation = (!req.orientation.is_empty()).then_some(req.orientation.as_str());
        let approach = (!req.approach.is_empty()).then_some(req.approach.as_str());
        if let Some(o) = orientation
            && !self.maps.maps().iter().any(|m| m.orientation() == o)
        {
            let known = self.known(|m| m.orientation());
            return R::error(
                R::STATUS_UNKNOWN_ORIENTATION,
                format!(
                    "unknown orientation '{}', expected one of {known} or empty for all",
                    echo(o)
                ),
            );
        }
        if let Some(a) = approach
            && !self.maps.maps().iter().any(|m| m.approach() == a)
        {
            let known = self.known(|m| m.approach());
            return R::error(
                R::STATUS_UNKNOWN_APPROACH,
                format!(
                    "unknown approach '{}', expected one of {known} or empty for all",
                    echo(a)
                ),
            );
        }
        let source = match self.check_source(&req.source) {
            Ok(s) => s,
            Err(response) => return response,
        };
        let Some(mode) = Mode::from_request(req.mode) else {
            return R::error(
                R::STATUS_UNKNOWN_MODE,
                format!(
                    "unknown mode {}, expected {} (exploit) or {} (learn)",
                    req.mode,
                    GraspFeasibilityRequest::MODE_EXPLOIT,
                    GraspFeasibilityRequest::MODE_LEARN
                ),
            );
        };
        let fleet = &self.fleet;
        let ranked = self.maps.rank_with(&extents, orientation, approach, |i, m| {
            fleet.answerer(i, m.learner(), source).0
        });
        match ranked {
            Ok(ranked) => {
                let plain: Vec<Candidate<'_>> = ranked.iter().map(|(_, c)| *c).collect();
                R {
                    status: R::STATUS_OK,
                    message: String::new(),
                    try_index: mode
                        .choose(&plain)
                        .and_then(|i| i32::try_from(i).ok())
                        .unwrap_or(-1),
                    candidates: ranked
                        .iter()
                        .map(|(i, c)| {
                            let evidence = self
                                .maps
                                .maps()
                                .get(*i)
                                .map_or(0, |m| evidence_code(fleet.answerer(*i, m.learner(), source).1));
                            GraspCandidate {
                                evidence,
                                ..candidate(c.orientation, c.approach, &c.prediction)
                            }
                        })
                        .collect(),
                }
            }
            Err(e) => R::error(R::STATUS_UNKNOWN_APPROACH, e.to_string()),
        }
    }

    /// The request's source: `None` for the fleet (empty), or a source that
    /// has reported outcomes; an error response otherwise.
    fn check_source<'a>(&self, source: &'a str) -> Result<Option<&'a str>, GraspFeasibilityResponse> {
        type R = GraspFeasibilityResponse;
        if source.is_empty() {
            return Ok(None);
        }
        if source.len() > MAX_SOURCE_BYTES {
            return Err(R::error(
                R::STATUS_BAD_SOURCE,
                format!(
                    "source is {} bytes long, at most {MAX_SOURCE_BYTES} allowed",
                    source.len()
                ),
            ));
        }
        if !self.fleet.knows(source) {
            return Err(R::error(
                R::STATUS_UNKNOWN_SOURCE,
                format!(
                    "source '{}' has reported no outcome yet; ask with an empty source for the fleet's map",
                    echo(source)
                ),
            ));
        }
        Ok(Some(source))
    }

    /// Per-map figures for /diagnostics: (orientation, approach, stored,
    /// observations, rebuilds, seconds since last rebuild, last build time s, building).
    pub fn map_report(&self) -> Vec<MapReport> {
        self.maps
            .maps()
            .iter()
            .zip(&self.status)
            .map(|(m, s)| MapReport {
                orientation: m.orientation().to_owned(),
                approach: m.approach().to_owned(),
                stored: m.learner().len(),
                observations: m.learner().observations(),
                rebuilds: s.rebuilds,
                since_rebuild_s: s.last_rebuild.map(|t| t.elapsed().as_secs_f64()),
                last_build_s: s.last_build_s,
                building: s.building,
            })
            .collect()
    }
}

/// One map's line in /diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct MapReport {
    /// Orientation name.
    pub orientation: String,
    /// Approach name.
    pub approach: String,
    /// Exemplars in the store.
    pub stored: usize,
    /// Outcomes learned.
    pub observations: u64,
    /// Trees built.
    pub rebuilds: u64,
    /// Seconds since the last tree was installed.
    pub since_rebuild_s: Option<f64>,
    /// How long the last build took, in seconds.
    pub last_build_s: f64,
    /// Whether a build is running.
    pub building: bool,
}

/// What a caller asks the service to pick for it (the request's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The best-ranked candidate.
    Exploit,
    /// Interval estimation ([`choose_to_learn`]).
    Learn,
}

impl Mode {
    fn from_request(mode: u8) -> Option<Self> {
        match mode {
            GraspFeasibilityRequest::MODE_EXPLOIT => Some(Self::Exploit),
            GraspFeasibilityRequest::MODE_LEARN => Some(Self::Learn),
            _ => None,
        }
    }

    /// Index in `ranked` (best first) of the candidate to try.
    fn choose(self, ranked: &[Candidate<'_>]) -> Option<usize> {
        match self {
            Self::Exploit => (!ranked.is_empty()).then_some(0),
            Self::Learn => choose_to_learn(ranked),
        }
    }
}

/// A core prediction as a service candidate.
pub fn candidate(orientation: &str, approach: &str, p: &Prediction<'_>) -> GraspCandidate {
    let (p_lower, p_upper) = p.interval.map_or((f64::NAN, f64::NAN), |i| (i.lower, i.upper));
    GraspCandidate {
        orientation: orientation.to_owned(),
        approach: approach.to_owned(),
        feasible: p.feasible,
        p_lower,
        p_upper,
        support: p.support,
        evidence: GraspCandidate::EVIDENCE_FLEET,
    }
}

/// The node's fleet parameters before any are set (`departure_z` at its default).
pub fn default_fleet_params() -> crate::core::fleet::FleetValidParams {
    fleet::node_fleet_params(crate::core::fleet::FleetParams::default().z_raise)
        .expect("the core's defaults are in range")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::LearnerParams;

    fn outcome(id: u64, extents: Vec<f64>, success: bool) -> GraspOutcome {
        GraspOutcome {
            source: "test".into(),
            trial_id: id,
            orientation: "z_up".into(),
            approach: "z".into(),
            object_extents: extents,
            success,
            ..GraspOutcome::default()
        }
    }

    fn state(rebuild_every: usize) -> FeasibilityState {
        FeasibilityState::new(
            LearnerParams::default()
                .rebuild_every(rebuild_every)
                .check()
                .unwrap(),
        )
        .unwrap()
    }

    /// A snapshot taken while admitted outcomes wait for their commit is the
    /// state after the committed ones, also once a source's window is full
    /// (reserving used to trim the window and raise its floor early).
    #[test]
    fn a_snapshot_with_outcomes_waiting_for_their_commit_is_the_committed_state() {
        use crate::persist::Entry;
        let mut live = state(1_000_000);
        let mut replayed = state(1_000_000);
        let committed = TrialIds::WINDOW as u64 + 10;
        let extents = |id: u64| vec![0.01 + (id % 7) as f64 * 0.005, 0.05, 0.07];
        for id in 1..=committed {
            let admitted = live.admit(&outcome(id, extents(id), id % 3 == 0)).unwrap();
            let entry = Entry::Outcome(admitted);
            live.apply_committed(&entry);
            replayed.replay(&entry).unwrap();
        }
        for id in committed + 1..=committed + 40 {
            live.admit(&outcome(id, extents(id), true)).unwrap();
        }
        assert!(
            live.snapshot(committed).encode() == replayed.snapshot(committed).encode(),
            "the snapshot holds ids that wait for their commit"
        );
        // The waiting ones are still duplicates, and so are the committed ones.
        for id in [committed + 1, committed + 40, committed, 1] {
            let err = live.admit(&outcome(id, extents(id), true)).unwrap_err();
            assert_eq!(err.kind(), "duplicate", "trial {id}");
        }
    }

    #[test]
    fn bad_outcomes_are_rejected_and_counted() {
        let mut s = state(100);
        let cases = [
            (outcome(1, vec![0.01, 0.02], true), "wrong_length"),
            (outcome(2, vec![0.01, f64::NAN, 0.03], true), "not_finite"),
            (outcome(3, vec![0.0, 0.02, 0.03], true), "not_positive"),
            (outcome(4, vec![0.03, 0.02, 0.01], true), "not_sorted"),
            (
                GraspOutcome {
                    orientation: "w_up".into(),
                    ..outcome(5, vec![0.01, 0.02, 0.03], true)
                },
                "unknown_orientation",
            ),
            (
                GraspOutcome {
                    approach: "q".into(),
                    ..outcome(6, vec![0.01, 0.02, 0.03], true)
                },
                "unknown_approach",
            ),
            (
                GraspOutcome {
                    source: String::new(),
                    ..outcome(7, vec![0.01, 0.02, 0.03], true)
                },
                "empty_source",
            ),
        ];
        for (o, kind) in &cases {
            let err = s.ingest(o).unwrap_err();
            assert_eq!(err.kind(), *kind, "{err}");
        }
        assert!(s.ingest(&outcome(8, vec![0.01, 0.02, 0.03], true)).is_ok());
        assert_eq!(
            s.ingest(&outcome(8, vec![0.01, 0.02, 0.03], true))
                .unwrap_err()
                .kind(),
            "duplicate"
        );
        assert_eq!(s.counters.accepted, 1);
        assert_eq!(s.counters.rejected_total(), 8);
    }

    #[test]
    fn new_sources_beyond_the_limit_are_refused_and_known_ones_keep_working() {
        let mut s = state(100);
        s.set_max_sources(NonZeroUsize::new(3).unwrap());
        let from = |source: &str, id: u64| GraspOutcome {
            source: source.into(),
            ..outcome(id, vec![0.01, 0.02, 0.03], true)
        };
        for name in ["a", "b", "c"] {
            s.ingest(&from(name, 1)).unwrap();
        }
        let err = s.ingest(&from("d", 1)).unwrap_err();
        assert_eq!(err.kind(), "too_many_sources");
        assert!(
            err.to_string().contains("'d'") && err.to_string().contains("max_sources"),
            "{err}"
        );
        // A malformed outcome from a new source gets its own reason first.
        assert_eq!(
            s.ingest(&GraspOutcome {
                object_extents: vec![0.01],
                ..from("e", 1)
            })
            .unwrap_err()
            .kind(),
            "wrong_length"
        );
        // Known sources learn and keep their duplicates.
        s.ingest(&from("a", 2)).unwrap();
        assert_eq!(s.ingest(&from("b", 1)).unwrap_err().kind(), "duplicate");
        assert_eq!(s.sources_tracked(), 3);
        assert_eq!(s.counters.accepted, 4);
        assert_eq!(s.counters.rejected.get("too_many_sources"), Some(&1));
        // A huge new name is echoed cut short.
        let err = s.ingest(&from(&"n".repeat(1 << 16), 1)).unwrap_err();
        assert!(err.to_string().len() < 300, "{err}");
    }

    #[test]
    fn absurd_extents_and_huge_names_are_refused_briefly() {
        // Regression: 1e200 m was accepted; its squared distances overflowed
        // and forgetting stored a NaN weight that was never deleted.
        let mut s = state(100);
        s.ingest(&outcome(1, vec![0.01, 0.02, 0.03], true)).unwrap();
        let err = s
            .ingest(&outcome(2, vec![1e200, 1e200, 1e200], true))
            .unwrap_err();
        assert_eq!(err.kind(), "too_large", "{err}");
        assert!(err.to_string().contains("object_extents[0]"), "{err}");
        assert!(
            s.ingest(&outcome(3, vec![0.01, 0.02, MAX_EXTENT_M], true))
                .is_ok()
        );
        assert_eq!(s.counters.accepted, 2);
        let weights_ok = s
            .maps()
            .maps()
            .iter()
            .flat_map(|m| m.learner().exemplars())
            .all(|e| e.weight.is_finite());
        assert!(weights_ok);
        // A megabyte-long name is echoed cut short.
        let huge = "w".repeat(1 << 20);
        let err = s
            .ingest(&GraspOutcome {
                orientation: huge.clone(),
                ..outcome(4, vec![0.01, 0.02, 0.03], true)
            })
            .unwrap_err();
        assert!(err.to_string().len() < 300, "{} bytes", err.to_string().len());
        let r = s.query(&GraspFeasibilityRequest {
            object_extents: vec![0.01, 0.02, 0.03],
            approach: huge,
            ..Default::default()
        });
        assert!(r.message.contains("approach") && r.message.len() < 300);
    }

    #[test]
    fn rebuild_runs_in_the_background_and_coalesces() {
        let mut s = state(5);
        let mut job = None;
        for id in 0..5 {
            job = s.ingest(&outcome(id, vec![0.01, 0.02, 0.03], true)).unwrap();
        }
        let job = job.expect("due after 5");
        // While building, more due outcomes only mark a follow-up.
        for id in 5..10 {
            assert!(
                s.ingest(&outcome(id, vec![0.01, 0.02, 0.03], true))
                    .unwrap()
                    .is_none()
            );
        }
        let (map, tree) = job.build();
        let next = s.install(map, tree, 0.0).expect("follow-up rebuild");
        assert_eq!(next.map, map);
        let (map, tree) = next.build();
        assert!(s.install(map, tree, 0.0).is_none());
    }

    #[test]
    fn queries_rank_and_reject() {
        let mut s = state(10);
        let r = s.query(&GraspFeasibilityRequest {
            object_extents: vec![0.01, 0.02, 0.03],
            ..Default::default()
        });
        assert_eq!(r.status, GraspFeasibilityResponse::STATUS_OK);
        assert_eq!(r.candidates.len(), 9);
        assert!(r.candidates.iter().all(|c| !c.feasible && c.p_lower.is_nan()));
        let r = s.query(&GraspFeasibilityRequest {
            object_extents: vec![0.01, 0.02, 0.03],
            orientation: "z_up".into(),
            approach: String::new(),
            mode: GraspFeasibilityRequest::MODE_EXPLOIT,
            source: String::new(),
        });
        assert_eq!(r.candidates.len(), 3);
        assert_eq!(r.try_index, 0, "exploit: the best-ranked");
        for (req, status) in [
            (
                GraspFeasibilityRequest {
                    object_extents: vec![1.0],
                    ..Default::default()
                },
                GraspFeasibilityResponse::STATUS_BAD_EXTENTS,
            ),
            (
                GraspFeasibilityRequest {
                    object_extents: vec![0.01, 0.02, 0.03],
                    orientation: "up".into(),
                    ..Default::default()
                },
                GraspFeasibilityResponse::STATUS_UNKNOWN_ORIENTATION,
            ),
            (
                GraspFeasibilityRequest {
                    object_extents: vec![0.01, 0.02, 0.03],
                    approach: "k".into(),
                    ..Default::default()
                },
                GraspFeasibilityResponse::STATUS_UNKNOWN_APPROACH,
            ),
            (
                GraspFeasibilityRequest {
                    object_extents: vec![0.01, 0.02, 0.03],
                    mode: 7,
                    ..Default::default()
                },
                GraspFeasibilityResponse::STATUS_UNKNOWN_MODE,
            ),
        ] {
            let r = s.query(&req);
            assert_eq!(r.status, status, "{}", r.message);
            assert!(!r.message.is_empty() && r.candidates.is_empty() && r.try_index == -1);
        }
        assert_eq!((s.counters.queries_ok, s.counters.queries_bad), (2, 4));
    }

    #[test]
    fn learns_a_feasible_region() {
        let mut s = state(50);
        let mut jobs = Vec::new();
        for id in 0..400u64 {
            let w = 0.005 + 0.07 * ((id * 37 % 400) as f64 / 400.0);
            let o = outcome(id, vec![w, 0.075, 0.078], w < 0.038);
            jobs.extend(s.ingest(&o).unwrap());
            while let Some(job) = jobs.pop() {
                let (m, t) = job.build();
                jobs.extend(s.install(m, t, 0.0));
            }
        }
        let ask = |s: &mut FeasibilityState, w: f64| {
            s.query(&GraspFeasibilityRequest {
                object_extents: vec![w, 0.075, 0.078],
                orientation: "z_up".into(),
                approach: "z".into(),
                mode: GraspFeasibilityRequest::MODE_EXPLOIT,
                source: String::new(),
            })
            .candidates[0]
                .feasible
        };
        assert!(ask(&mut s, 0.015));
        assert!(!ask(&mut s, 0.065));
        // A wide object: z_up/z is known to fail, the other eight are untried.
        let advice = |s: &mut FeasibilityState, mode| {
            let r = s.query(&GraspFeasibilityRequest {
                object_extents: vec![0.065, 0.075, 0.078],
                mode,
                ..Default::default()
            });
            let c = &r.candidates[usize::try_from(r.try_index).expect("an index")];
            (c.orientation.clone(), c.approach.clone(), c.p_upper.is_nan())
        };
        let exploit = advice(&mut s, GraspFeasibilityRequest::MODE_EXPLOIT);
        assert_eq!(
            exploit,
            ("z_up".into(), "z".into(), false),
            "the best-ranked has evidence"
        );
        let learn = advice(&mut s, GraspFeasibilityRequest::MODE_LEARN);
        assert!(learn.2, "learn tries a combination without evidence: {learn:?}");
    }
}
