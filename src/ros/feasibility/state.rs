//! The feasibility node's state, without any ROS I/O: outcome validation and
//! counters, the selection maps, background-rebuild bookkeeping and query
//! answers. The node feeds it messages; tests drive it directly.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::num::NonZeroUsize;
use std::time::Instant;

use crate::core::{DarlingTree, LearnerValidParams, Prediction, SelectionMaps, TrainingSet};
mod durable;

pub use durable::Admitted;

use crate::gripper::{OBJECT_DESCRIPTION, selection_map_specs};
use crate::persist::{OutcomeRecord, snapshot};
use crate::ros::msgs::{GraspCandidate, GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};

/// Why an outcome was rejected. Each reason has its own counter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Rejection {
    /// `source` is empty.
    #[error("empty source")]
    EmptySource,
    /// `object_extents` does not hold exactly three values.
    #[error("object_extents must hold 3 values (a_x, a_y, a_z), got {0}")]
    WrongLength(usize),
    /// A NaN or infinite extent.
    #[error("object_extents[{index}] is not finite: {value}")]
    NotFinite {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A zero or negative extent.
    #[error("object_extents[{index}] must be > 0 m, got {value}")]
    NotPositive {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An extent beyond [`MAX_EXTENT_M`].
    #[error("object_extents[{index}] must be at most {MAX_EXTENT_M} m, got {value:e}")]
    TooLarge {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Extents not in canonical order.
    #[error("object_extents must be sorted a_x <= a_y <= a_z, got {0:?}")]
    NotSorted(Vec<f64>),
    /// No selection map has this orientation.
    #[error("unknown orientation '{given}', expected one of {known}")]
    UnknownOrientation {
        /// The orientation given (cut to 64 characters).
        given: String,
        /// The known ones.
        known: String,
    },
    /// No selection map has this approach (for this orientation).
    #[error("unknown approach '{given}', expected one of {known}")]
    UnknownApproach {
        /// The approach given (cut to 64 characters).
        given: String,
        /// The known ones.
        known: String,
    },
    /// The (source, trial_id) pair was seen before.
    #[error("duplicate trial id {trial_id} from source '{source_name}'")]
    Duplicate {
        /// The source (cut to 64 characters).
        source_name: String,
        /// The repeated trial id.
        trial_id: u64,
    },
    /// A source not seen before, while [`FeasibilityState::max_sources`]
    /// sources are tracked already.
    #[error(
        "new source '{source_name}' refused: {limit} sources are tracked already (parameter \
         max_sources), each with a window of trial ids for duplicate detection"
    )]
    TooManySources {
        /// The new source (cut to 64 characters).
        source_name: String,
        /// The limit in force.
        limit: usize,
    },
}

impl Rejection {
    /// Short name of the reason, used as a counter key in /diagnostics.
    pub fn kind(&self) -> &'static str {
        match self {
            Rejection::EmptySource => "empty_source",
            Rejection::WrongLength(_) => "wrong_length",
            Rejection::NotFinite { .. } => "not_finite",
            Rejection::NotPositive { .. } => "not_positive",
            Rejection::TooLarge { .. } => "too_large",
            Rejection::NotSorted(_) => "not_sorted",
            Rejection::UnknownOrientation { .. } => "unknown_orientation",
            Rejection::UnknownApproach { .. } => "unknown_approach",
            Rejection::Duplicate { .. } => "duplicate",
            Rejection::TooManySources { .. } => "too_many_sources",
        }
    }
}

/// Largest object extent accepted, in meters.
///
/// No gripper closes on an object this long; a larger value is an encoding
/// or unit error. It also keeps learned points far inside the core's
/// numeric limit ([`crate::core::exemplar::MAX_ABS_ATTRIBUTE`]).
pub const MAX_EXTENT_M: f64 = 100.0;

/// Longest name echoed back in a rejection; a hostile multi-megabyte name
/// would otherwise be copied into every log line and response.
const ECHO_MAX_CHARS: usize = 64;

/// `s` as echoed in a message: cut to [`ECHO_MAX_CHARS`] characters.
fn echo(s: &str) -> String {
    match s.char_indices().nth(ECHO_MAX_CHARS) {
        Some((end, _)) => format!("{}... ({} bytes)", &s[..end], s.len()),
        None => s.to_owned(),
    }
}

/// Checks extents: exactly 3 finite values in (0, [`MAX_EXTENT_M`]] in
/// ascending order.
pub fn check_extents(extents: &[f64]) -> Result<[f64; 3], Rejection> {
    let [a, b, c] = extents else {
        return Err(Rejection::WrongLength(extents.len()));
    };
    for (index, &value) in extents.iter().enumerate() {
        if !value.is_finite() {
            return Err(Rejection::NotFinite { index, value });
        }
        if value <= 0.0 {
            return Err(Rejection::NotPositive { index, value });
        }
        if value > MAX_EXTENT_M {
            return Err(Rejection::TooLarge { index, value });
        }
    }
    if !(a <= b && b <= c) {
        return Err(Rejection::NotSorted(extents.to_vec()));
    }
    Ok([*a, *b, *c])
}

/// Remembers the trial ids seen per source, in bounded memory.
///
/// Ids are kept exactly up to [`TrialIds::WINDOW`] per source; beyond that
/// the smallest are dropped and any id at or below the largest dropped one
/// counts as a duplicate (robots number trials upwards, so such an id is a
/// replay of an old trial).
///
/// Ids admitted but not yet committed are held apart (`reserved`): only a
/// commit moves an id into the window and trims it, so `seen` and `floor`
/// are always those a replay of the committed journal builds, and a
/// snapshot taken while outcomes wait for their commit is exact.
#[derive(Debug, Default)]
struct TrialIds {
    seen: IdRuns,
    floor: Option<u64>,
    reserved: BTreeSet<u64>,
}

impl TrialIds {
    const WINDOW: usize = 100_000;

    /// Reserves `id` for an outcome awaiting its commit; false for a duplicate.
    fn reserve(&mut self, id: u64) -> bool {
        if self.floor.is_some_and(|f| id <= f) || self.seen.contains(&id) {
            return false;
        }
        self.reserved.insert(id)
    }

    /// Records a committed `id`: into the window, which is trimmed. An id the
    /// window passed while it waited (other, larger ids committed first)
    /// stays below the floor, where it counts as seen already. False if the
    /// window holds it already (a journal holding it twice).
    fn commit(&mut self, id: u64) -> bool {
        self.reserved.remove(&id);
        if self.floor.is_some_and(|f| id <= f) {
            return true;
        }
        if !self.seen.insert(id) {
            return false;
        }
        while self.seen.len() > Self::WINDOW {
            self.floor = self.seen.pop_first();
        }
        true
    }

    /// The ids of a snapshot: `floor` and the runs above it, well formed
    /// ([`snapshot::check_runs`]), at most a window's worth.
    fn restore(floor: Option<u64>, runs: &[(u64, u64)]) -> Result<Self, String> {
        snapshot::check_runs(runs)?;
        if let (Some(f), Some(&(first, _))) = (floor, runs.first())
            && first <= f
        {
            return Err(format!("trial id {first} is at or below the floor {f}"));
        }
        let mut ids = Self {
            floor,
            ..Self::default()
        };
        for &(first, last) in runs {
            let count = usize::try_from(last - first)
                .ok()
                .and_then(|c| c.checked_add(1))
                .filter(|&c| c <= Self::WINDOW - ids.seen.len())
                .ok_or_else(|| {
                    format!(
                        "the run {first}..={last} overfills the window of {}",
                        Self::WINDOW
                    )
                })?;
            ids.seen.push_run(first, last, count);
        }
        Ok(ids)
    }

    /// Ids committed (in the window or below its floor).
    fn has_committed(&self) -> bool {
        self.floor.is_some() || !self.seen.is_empty()
    }
}

/// A set of ids held as runs of consecutive ids, because that is what robots
/// send: a source numbering 1, 2, 3, ... costs one entry instead of one per
/// id. A set of single ids costs roughly 15 bytes per id, so the node grew by
/// some 3 MB while two robots filled their windows in `scripts/soak.sh` (an
/// estimate from the set's layout, not measured alone). Scattered ids cost
/// one entry each, as before.
#[derive(Debug, Default, Clone, PartialEq)]
struct IdRuns {
    /// Disjoint, non-adjacent runs: first id → last id.
    runs: BTreeMap<u64, u64>,
    /// Ids in `runs`.
    len: usize,
}

impl IdRuns {
    fn contains(&self, id: &u64) -> bool {
        self.runs
            .range(..=*id)
            .next_back()
            .is_some_and(|(_, &last)| *id <= last)
    }

    /// Adds `id`; false if it was there.
    fn insert(&mut self, id: u64) -> bool {
        if self.contains(&id) {
            return false;
        }
        let before = self
            .runs
            .range(..id)
            .next_back()
            .filter(|&(_, &last)| last + 1 == id)
            .map(|(&first, _)| first);
        let after = id
            .checked_add(1)
            .and_then(|next| self.runs.get(&next).map(|&last| (next, last)));
        match (before, after) {
            (Some(first), Some((next, last))) => {
                self.runs.remove(&next);
                self.runs.insert(first, last);
            }
            (Some(first), None) => {
                self.runs.insert(first, id);
            }
            (None, Some((next, last))) => {
                self.runs.remove(&next);
                self.runs.insert(id, last);
            }
            (None, None) => {
                self.runs.insert(id, id);
            }
        }
        self.len += 1;
        true
    }

    /// Removes and returns the smallest id.
    fn pop_first(&mut self) -> Option<u64> {
        let (first, last) = self.runs.pop_first()?;
        if first < last {
            self.runs.insert(first + 1, last);
        }
        self.len -= 1;
        Some(first)
    }

    fn len(&self) -> usize {
        self.len
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Every id, ascending.
    #[cfg(test)]
    fn iter(&self) -> impl Iterator<Item = u64> + '_ {
        self.runs.iter().flat_map(|(&first, &last)| first..=last)
    }

    /// The runs `(first, last)`, ascending.
    fn runs(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.runs.iter().map(|(&first, &last)| (first, last))
    }

    /// Appends the run `first..=last` of `count` ids, which lies above every
    /// run held and is not adjacent to the last (the caller checked).
    fn push_run(&mut self, first: u64, last: u64, count: usize) {
        self.runs.insert(first, last);
        self.len += count;
    }
}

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
    /// Counters for /diagnostics.
    pub counters: Counters,
}

impl FeasibilityState {
    /// Nine maps (three orientations × three approaches) over the object
    /// extents, as the gripper model defines them.
    pub fn new(params: LearnerValidParams) -> Result<Self, crate::core::CoreError> {
        let maps = SelectionMaps::new(&OBJECT_DESCRIPTION, &selection_map_specs(), &params)?;
        let status = vec![MapStatus::default(); maps.maps().len()];
        Ok(Self {
            maps,
            status,
            trial_ids: HashMap::new(),
            max_sources: DEFAULT_MAX_SOURCES,
            params,
            counters: Counters::default(),
        })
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

    /// Forgets and stores; the map's index when a rebuild is due.
    fn observe(&mut self, record: &OutcomeRecord) -> Option<usize> {
        let map = self.map_index(&record.orientation, &record.approach).ok()?;
        // Checked when admitted; the core's own checks would only repeat ours.
        let observed = self
            .maps
            .observe(
                &record.orientation,
                &record.approach,
                &record.extents,
                record.success,
            )
            .ok()?;
        observed.rebuild_due.then_some(map)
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
        match self.maps.rank(&extents, orientation, approach) {
            Ok(ranked) => R {
                status: R::STATUS_OK,
                message: String::new(),
                candidates: ranked
                    .iter()
                    .map(|c| candidate(c.orientation, c.approach, &c.prediction))
                    .collect(),
            },
            Err(e) => R::error(R::STATUS_UNKNOWN_APPROACH, e.to_string()),
        }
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
    }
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
    fn id_runs_behave_as_a_set() {
        // Against the plain set they replace: runs, scattered ids, repeats,
        // and the smallest ids dropped as a window does.
        let mut runs = IdRuns::default();
        let mut set = BTreeSet::new();
        let mut x: u64 = 12345;
        let mut next = 0u64;
        for i in 0..150_000u64 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let id = match x >> 61 {
                0 => next.saturating_sub(x >> 50 & 1023),
                1 => (x >> 20) % (next + 1000),
                _ => {
                    next += 1 + u64::from(i % 97 == 0);
                    next
                }
            };
            assert_eq!(runs.contains(&id), set.contains(&id), "id {id} at step {i}");
            assert_eq!(runs.insert(id), set.insert(id), "id {id} at step {i}");
            while set.len() > 20_000 {
                assert_eq!(runs.pop_first(), set.pop_first());
            }
            assert_eq!((runs.len(), runs.is_empty()), (set.len(), set.is_empty()));
        }
        assert!(runs.iter().eq(set.iter().copied()));
        assert!(runs.runs.len() < set.len() / 2, "{} runs", runs.runs.len());
        let mut back = IdRuns::default();
        for id in runs.iter() {
            back.insert(id);
        }
        assert_eq!(back, runs);
    }

    #[test]
    fn trial_ids_restore_from_their_runs_and_refuse_impossible_ones() {
        let mut ids = TrialIds::default();
        for id in (1..=150_000u64).filter(|id| id % 1000 != 0) {
            ids.reserve(id);
            ids.commit(id);
        }
        let runs: Vec<(u64, u64)> = ids.seen.runs().collect();
        let back = TrialIds::restore(ids.floor, &runs).expect("a window's runs");
        assert_eq!((back.floor, &back.seen), (ids.floor, &ids.seen));
        assert_eq!(back.seen.len(), TrialIds::WINDOW);
        let floor = ids.floor;
        for (floor, runs) in [
            (floor, vec![(1, 5)]),
            (None, vec![(5, 9), (10, 12)]),
            (None, vec![(5, 9), (2, 3)]),
            (None, vec![(9, 5)]),
            (None, vec![(0, TrialIds::WINDOW as u64)]),
            (None, vec![(0, u64::MAX)]),
            (Some(u64::MAX), vec![(0, 0)]),
        ] {
            assert!(TrialIds::restore(floor, &runs).is_err(), "{floor:?} {runs:?}");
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
        });
        assert_eq!(r.candidates.len(), 3);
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
        ] {
            let r = s.query(&req);
            assert_eq!(r.status, status, "{}", r.message);
            assert!(!r.message.is_empty() && r.candidates.is_empty());
        }
        assert_eq!((s.counters.queries_ok, s.counters.queries_bad), (2, 3));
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
            })
            .candidates[0]
                .feasible
        };
        assert!(ask(&mut s, 0.015));
        assert!(!ask(&mut s, 0.065));
    }
}
