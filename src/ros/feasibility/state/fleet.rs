//! The node's fleet: per selection map, every source's own learner and
//! departure test ([`FleetSources`]) beside the map's shared learner, which
//! stays where it was ([`crate::core::SelectionMaps`]) and keeps its
//! background rebuilds.
//!
//! A source that departs from the fleet on a map stops feeding that map's
//! shared learner and is answered from its own (docs/FLEET.md). A lone
//! source has no fleet to depart from, so a node fed by one source learns
//! exactly what it learned before. Departures are reported on /diagnostics
//! ([`NodeFleet::status`]); each raise and clear is queued once as a
//! [`FleetEvent`] for the node's log.

use crate::core::fleet::{
    Departure, Direction, Evidence, FleetParams, FleetParts, FleetSources, FleetValidParams, Routed,
    Transition,
};
use crate::core::{Learner, LearnerValidParams, SelectionMap, SelectionMaps};
use crate::ros::msgs::GraspCandidate;
use crate::ros::std_msgs::{DiagnosticStatus, KeyValue};

/// The node's fleet parameters: the core's defaults (chosen on simulated
/// fleets, `cargo bench --bench fleet`) with the `departure_z` parameter as
/// `z_raise`. Sources are bounded by the node's `max_sources` when their
/// first outcome is admitted, so the fleet's own bound is that parameter's
/// largest value: a journal written under a higher limit still replays.
pub fn node_fleet_params(departure_z: f64) -> Result<FleetValidParams, String> {
    FleetParams {
        z_raise: departure_z,
        max_sources: 1_000_000,
        ..FleetParams::default()
    }
    .check()
    .map_err(|e| e.to_string())
}

/// A departure raised or cleared, for the log.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetEvent {
    /// Raised or cleared.
    pub transition: Transition,
    /// What happened, naming the source, the map and the region.
    pub text: String,
}

/// Every map's sources.
#[derive(Debug, Clone)]
pub struct NodeFleet {
    maps: Vec<FleetSources>,
    params: FleetValidParams,
    events: Vec<FleetEvent>,
}

impl NodeFleet {
    /// No sources yet, on `maps` maps.
    pub fn new(maps: usize, params: FleetValidParams) -> Self {
        Self {
            maps: (0..maps).map(|_| FleetSources::new(params)).collect(),
            params,
            events: Vec::new(),
        }
    }

    /// The parameters in force.
    pub fn params(&self) -> &FleetValidParams {
        &self.params
    }

    /// New departure-test parameters, from the next outcome on.
    pub fn set_params(&mut self, params: FleetValidParams) {
        self.params = params;
        for m in &mut self.maps {
            m.set_params(params);
        }
    }

    /// New learning parameters for every source's own learner.
    pub fn set_learner_params(&mut self, params: &LearnerValidParams) {
        for m in &mut self.maps {
            m.set_learner_params(params);
        }
    }

    /// Routes one checked outcome of map `index` (projected to `location`)
    /// and queues the transition it caused; the outcomes the shared learner
    /// learns now come back.
    pub fn observe(
        &mut self,
        index: usize,
        map: &SelectionMap,
        names: &[String],
        outcome: (&str, u64, &[f64], bool),
    ) -> Option<Routed> {
        let (source, id, location, success) = outcome;
        let sources = self.maps.get_mut(index)?;
        // Checked when admitted: a refusal here cannot happen.
        let routed = sources
            .observe(map.learner(), source, id, location, success)
            .ok()?;
        let text = match (routed.transition, sources.departure(source)) {
            // The raise says how many of the source's trials it took to see.
            (Transition::Raised, Some(d)) => Some(format!(
                "{}; raised at its trial {}",
                describe(source, map, names, d),
                sources.trials(source).unwrap_or(d.since_trial)
            )),
            (Transition::Cleared, None) => Some(format!(
                "{}, {}/{}: agrees with the fleet again (trial_id {id})",
                super::echo(source),
                map.orientation(),
                map.approach()
            )),
            _ => None,
        };
        if let Some(text) = text {
            self.events.push(FleetEvent {
                transition: routed.transition,
                text,
            });
        }
        Some(routed)
    }

    /// The queued raises and clears, oldest first.
    pub fn take_events(&mut self) -> Vec<FleetEvent> {
        std::mem::take(&mut self.events)
    }

    /// Whether `source` has reported an outcome on any map.
    pub fn knows(&self, source: &str) -> bool {
        self.maps.iter().any(|m| m.knows(source))
    }

    /// The learner that answers `source` on map `index`, and whose evidence it is.
    pub fn answerer<'a>(
        &'a self,
        index: usize,
        shared: &'a Learner,
        source: Option<&str>,
    ) -> (&'a Learner, Evidence) {
        match self.maps.get(index) {
            Some(m) => m.answerer(shared, source),
            None => (shared, Evidence::Fleet),
        }
    }

    /// Rebuilds every source's own tree now (after a restore).
    pub fn rebuild_all(&mut self) {
        for m in &mut self.maps {
            m.rebuild_all();
        }
    }

    /// Every map's per-source state, for snapshots.
    pub fn to_parts(&self) -> Vec<FleetParts> {
        self.maps.iter().map(FleetSources::to_parts).collect()
    }

    /// The fleet of saved parts, one per map of `maps`.
    pub fn from_parts(
        parts: Vec<FleetParts>,
        maps: &SelectionMaps,
        learner: &LearnerValidParams,
        params: FleetValidParams,
    ) -> Result<Self, String> {
        if parts.len() != maps.maps().len() {
            return Err(format!(
                "per-source state for {} maps, this node has {}",
                parts.len(),
                maps.maps().len()
            ));
        }
        let restored = parts
            .into_iter()
            .zip(maps.maps())
            .map(|(p, m)| {
                FleetSources::from_parts(p, m.attributes().len(), learner, params)
                    .map_err(|e| format!("map {}/{}: {e}", m.orientation(), m.approach()))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            maps: restored,
            params,
            events: Vec::new(),
        })
    }

    /// Every departure in force, described as in the log.
    pub fn departures(&self, maps: &SelectionMaps) -> Vec<String> {
        let names = maps.description();
        self.maps
            .iter()
            .zip(maps.maps())
            .flat_map(|(f, m)| f.departures().map(move |(s, d)| describe(s, m, names, d)))
            .collect()
    }

    /// The fleet's line on /diagnostics: WARN naming every departed source,
    /// its map and region; OK once every source agrees with the fleet.
    pub fn status(&self, maps: &SelectionMaps, fqn: &str) -> DiagnosticStatus {
        let departures = self.departures(maps);
        let sources = (0..self.maps.len()).fold(std::collections::BTreeSet::new(), |mut all, i| {
            all.extend(self.maps[i].departures().map(|(s, _)| s.to_owned()));
            all
        });
        let known = self
            .maps
            .iter()
            .map(FleetSources::source_count)
            .max()
            .unwrap_or(0);
        let mut values = vec![
            kv("departure_z", self.params.z_raise()),
            kv("departures", departures.len()),
        ];
        values.extend(
            departures
                .iter()
                .enumerate()
                .map(|(i, d)| kv(&format!("departure_{i}"), d)),
        );
        DiagnosticStatus {
            level: if departures.is_empty() {
                DiagnosticStatus::OK
            } else {
                DiagnosticStatus::WARN
            },
            name: format!("{}: fleet", fqn.trim_start_matches('/')),
            message: if departures.is_empty() {
                format!("every source agrees with the fleet (up to {known} sources on a map)")
            } else {
                format!(
                    "{} departed from the fleet: {}",
                    sources.into_iter().collect::<Vec<_>>().join(", "),
                    departures.join("; ")
                )
            },
            hardware_id: fqn.to_owned(),
            values,
        }
    }
}

/// The evidence code of a candidate (see GraspCandidate.msg).
pub fn evidence_code(evidence: Evidence) -> u8 {
    match evidence {
        Evidence::Fleet => GraspCandidate::EVIDENCE_FLEET,
        Evidence::Source => GraspCandidate::EVIDENCE_SOURCE,
    }
}

/// "gripper_2, z_up/z: success fell for a_x 5–25 mm, a_y 31–76 mm since its
/// trial 2003 on the map (trial_id 5170) (10 of its last 40 outcomes
/// mispredicted)": the count is the source's own trials on that map, the id
/// the one its outcome carried.
fn describe(source: &str, map: &SelectionMap, names: &[String], d: &Departure) -> String {
    let direction = match d.direction {
        Direction::SuccessFell => "success fell",
        Direction::SuccessRose => "success rose",
    };
    let region: Vec<String> = map
        .attributes()
        .iter()
        .zip(&d.region)
        .map(|(&a, (lo, hi))| {
            let name = names.get(a).map_or("?", String::as_str);
            format!("{name} {:.0}–{:.0} mm", lo * 1e3, hi * 1e3)
        })
        .collect();
    format!(
        "{}, {}/{}: {direction} for {} since its trial {} on the map (trial_id {}) ({} of its last {} \
         outcomes mispredicted)",
        super::echo(source),
        map.orientation(),
        map.approach(),
        region.join(", "),
        d.since_trial,
        d.since_id,
        d.misses,
        d.window
    )
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::FeasibilityState;
    use crate::core::{LearnerParams, SelectionMaps, Variant};
    use crate::gripper::{OBJECT_DESCRIPTION, selection_map_specs};
    use crate::ros::msgs::{GraspCandidate, GraspFeasibilityRequest, GraspFeasibilityResponse};

    use crate::test_utils::fleet_outcome as outcome;

    fn state(variant: Variant) -> FeasibilityState {
        FeasibilityState::new(LearnerParams::default().variant(variant).check().unwrap()).unwrap()
    }

    fn ask(s: &mut FeasibilityState, source: &str, a_x: f64) -> GraspFeasibilityResponse {
        s.query(&GraspFeasibilityRequest {
            object_extents: vec![a_x, 0.05, 0.078],
            orientation: "z_up".into(),
            approach: "z".into(),
            source: source.into(),
            ..Default::default()
        })
    }

    /// One source, even one whose gripper changes, is learned exactly as
    /// the plain selection maps learn it: it has no fleet to depart from.
    #[test]
    fn a_lone_source_is_learned_as_the_plain_maps_learn_it() {
        for variant in [Variant::Paper, Variant::Improved] {
            let mut s = state(variant);
            let params = s.params().clone();
            let mut plain = SelectionMaps::new(&OBJECT_DESCRIPTION, &selection_map_specs(), &params).unwrap();
            for id in 0..3000 {
                let o = outcome("solo", id, id >= 1500);
                s.ingest(&o).unwrap();
                plain
                    .observe(&o.orientation, &o.approach, &o.object_extents, o.success)
                    .unwrap();
            }
            assert!(s.take_fleet_events().is_empty());
            for (a, b) in s.maps().maps().iter().zip(plain.maps()) {
                assert_eq!(a.learner().store_parts(), b.learner().store_parts());
            }
        }
    }

    #[test]
    fn a_jammed_source_is_named_once_answered_from_its_own_trials_and_cleared() {
        let mut s = state(Variant::Improved);
        let fleet = ["gripper_0", "gripper_1", "gripper_2", "gripper_3"];
        for id in 0..3000 {
            for g in fleet {
                s.ingest(&outcome(g, id, g == "gripper_2" && id >= 1500)).unwrap();
            }
        }
        let events = s.take_fleet_events();
        assert_eq!(events.len(), 1, "{events:?}");
        let text = &events[0].text;
        assert!(
            text.starts_with("gripper_2, z_up/z: success fell for a_x "),
            "{text}"
        );
        let status = s.fleet().status(s.maps(), "/feasibility_node");
        assert_eq!(status.level, crate::ros::std_msgs::DiagnosticStatus::WARN);
        assert!(status.message.contains("gripper_2") && !status.message.contains("gripper_1"));
        // The jammed gripper's own trials answer it; the healthy ones, the fleet's.
        let own = ask(&mut s, "gripper_2", 0.015);
        assert_eq!(own.candidates[0].evidence, GraspCandidate::EVIDENCE_SOURCE);
        assert!(!own.candidates[0].feasible);
        let healthy = ask(&mut s, "gripper_1", 0.015);
        assert_eq!(healthy.candidates[0].evidence, GraspCandidate::EVIDENCE_FLEET);
        assert!(healthy.candidates[0].feasible);
        assert_eq!(ask(&mut s, "", 0.015).candidates, healthy.candidates);
        // Repaired, it agrees again: one clear, and the status is OK.
        for id in 3000..4500 {
            for g in fleet {
                s.ingest(&outcome(g, id, false)).unwrap();
            }
        }
        let events = s.take_fleet_events();
        assert_eq!(events.len(), 1, "{events:?}");
        assert!(
            events[0]
                .text
                .contains("gripper_2, z_up/z: agrees with the fleet again")
        );
        let status = s.fleet().status(s.maps(), "/feasibility_node");
        assert_eq!(status.level, crate::ros::std_msgs::DiagnosticStatus::OK);
    }

    #[test]
    fn unknown_and_overlong_sources_get_their_own_status() {
        let mut s = state(Variant::Improved);
        s.ingest(&outcome("gripper_0", 1, false)).unwrap();
        assert_eq!(
            ask(&mut s, "gripper_0", 0.01).status,
            GraspFeasibilityResponse::STATUS_OK
        );
        let unknown = ask(&mut s, "gripper_9", 0.01);
        assert_eq!(unknown.status, GraspFeasibilityResponse::STATUS_UNKNOWN_SOURCE);
        assert!(unknown.message.contains("'gripper_9'") && unknown.candidates.is_empty());
        let long = ask(&mut s, &"g".repeat(1 << 16), 0.01);
        assert_eq!(long.status, GraspFeasibilityResponse::STATUS_BAD_SOURCE);
        assert!(long.message.len() < 100, "{}", long.message);
    }
}
