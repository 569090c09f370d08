//! The per-source half of a fleet map: every source's own learner, its
//! departure test and its held-back outcomes, beside a shared learner that
//! the caller owns.
//!
//! [`super::FleetMap`] owns its shared learner and rebuilds it in place; an
//! adapter that builds trees elsewhere (the ROS node) keeps its shared
//! learner where it is and feeds it the outcomes [`FleetSources::observe`]
//! routes to it. Either way the scoring reads only the shared store (never a
//! tree, whose age depends on when a build finished), so replaying the same
//! outcomes gives the same departures.

use std::collections::HashMap;

use super::departure::{Departure, DepartureTest, TestParts, Transition};
use super::{Evidence, FleetError, FleetValidParams};
use crate::core::exemplar::check_point;
use crate::core::forgetting::StoreParts;
use crate::core::learner::{Learner, live};
use crate::core::params::LearnerValidParams;

/// An outcome waiting for the shared map: where, and whether it succeeded.
pub type Held = (Vec<f64>, bool);

/// What one observation asks of the shared map.
#[derive(Debug, Clone, PartialEq)]
pub struct Routed {
    /// Whether the source departed or came back with it.
    pub transition: Transition,
    /// Outcomes the shared map learns now, in order (empty: none).
    pub to_shared: Vec<Held>,
}

#[derive(Debug, Clone)]
struct SourceMap {
    name: String,
    own: Learner,
    test: DepartureTest,
    /// Mispredicted outcomes held back from the shared map while suspicious.
    held: Vec<Held>,
}

/// Every source of one map; see the module docs.
#[derive(Debug, Clone)]
pub struct FleetSources {
    sources: Vec<SourceMap>,
    index: HashMap<String, usize>,
    fleet_rate: f64,
    params: FleetValidParams,
}

/// One source's saved state.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceParts {
    /// The source's name.
    pub name: String,
    /// Outcomes its own learner learned.
    pub observations: u64,
    /// Its own learner's store.
    pub store: StoreParts,
    /// Its departure test.
    pub test: TestParts,
    /// Its held-back outcomes, oldest first.
    pub held: Vec<Held>,
}

/// A map's per-source state, for snapshots.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FleetParts {
    /// The fleet-wide miss rate.
    pub fleet_rate: f64,
    /// Every source, in the order first seen.
    pub sources: Vec<SourceParts>,
}

impl FleetSources {
    /// No sources yet.
    pub fn new(params: FleetValidParams) -> Self {
        Self {
            sources: Vec::new(),
            index: HashMap::new(),
            fleet_rate: 0.0,
            params,
        }
    }

    /// Scores the outcome against `shared`'s store, lets the source's own
    /// learner learn it, and says which outcomes `shared` learns now.
    pub fn observe(
        &mut self,
        shared: &Learner,
        source: &str,
        id: u64,
        location: &[f64],
        success: bool,
    ) -> Result<Routed, FleetError> {
        check_point(location, shared.dims())?;
        let scored_miss = (!shared.is_empty()).then(|| live::answer(shared, location).feasible != success);
        let i = self.source_index(source, shared)?;
        let rate = self.rate_of_others(i);
        let params = self.params;
        let entry = &mut self.sources[i];
        entry.own.observe_and_rebuild(location, success)?;
        let transition = match scored_miss {
            Some(miss) => entry.test.record((location, success, id), miss, rate, &params),
            None => Transition::None,
        };
        let to_shared = match (entry.test.departure(), scored_miss) {
            (Some(_), _) => {
                entry.held.clear();
                Vec::new()
            }
            (None, Some(true))
                if entry.test.suspicious(rate, &params) && entry.held.len() < params.window() =>
            {
                entry.held.push((location.to_vec(), success));
                Vec::new()
            }
            _ => {
                let mut out = std::mem::take(&mut entry.held);
                out.push((location.to_vec(), success));
                out
            }
        };
        if let (Some(miss), None) = (scored_miss, self.sources[i].test.departure()) {
            self.fleet_rate += (f64::from(u8::from(miss)) - self.fleet_rate) / params.rate_memory() as f64;
        }
        Ok(Routed {
            transition,
            to_shared,
        })
    }

    /// The miss rate a source is judged against: the higher of the fleet's
    /// long-run rate and that of the other sources' windows that have not
    /// departed, so that a change every source sees raises the bar at once;
    /// `None` while those windows hold less than one window's worth (no
    /// fleet to depart from).
    fn rate_of_others(&self, me: usize) -> Option<f64> {
        let (misses, n) = self
            .sources
            .iter()
            .enumerate()
            .filter(|(j, s)| *j != me && s.test.departure().is_none())
            .map(|(_, s)| s.test.window_counts())
            .fold((0, 0), |(m, n), (dm, dn)| (m + dm, n + dn));
        (n >= self.params.window()).then(|| self.fleet_rate.max(misses as f64 / n as f64))
    }

    /// Which learner answers `source` (`None`: the fleet): its own while it
    /// has departed, `shared` otherwise.
    pub fn answerer<'a>(&'a self, shared: &'a Learner, source: Option<&str>) -> (&'a Learner, Evidence) {
        match source.and_then(|s| self.index.get(s)).map(|&i| &self.sources[i]) {
            Some(entry) if entry.test.departure().is_some() => (&entry.own, Evidence::Source),
            _ => (shared, Evidence::Fleet),
        }
    }

    /// The departure in force for `source`, if any.
    pub fn departure(&self, source: &str) -> Option<&Departure> {
        self.index
            .get(source)
            .and_then(|&i| self.sources[i].test.departure())
    }

    /// How many outcomes `source` has reported here (its own trial count).
    pub fn trials(&self, source: &str) -> Option<u64> {
        self.index.get(source).map(|&i| self.sources[i].test.trials())
    }

    /// Every departed source with its departure, in the order first seen.
    pub fn departures(&self) -> impl Iterator<Item = (&str, &Departure)> {
        self.sources
            .iter()
            .filter_map(|s| s.test.departure().map(|d| (s.name.as_str(), d)))
    }

    /// Whether `source` has reported an outcome here.
    pub fn knows(&self, source: &str) -> bool {
        self.index.contains_key(source)
    }

    /// A source's own learner, if the source is known.
    pub fn own(&self, source: &str) -> Option<&Learner> {
        self.index.get(source).map(|&i| &self.sources[i].own)
    }

    /// Sources known.
    pub fn source_count(&self) -> usize {
        self.sources.len()
    }

    /// The fleet-wide rate at which the shared store mispredicts new outcomes.
    pub fn fleet_rate(&self) -> f64 {
        self.fleet_rate
    }

    /// The parameters in force.
    pub fn params(&self) -> &FleetValidParams {
        &self.params
    }

    /// New departure-test parameters, from the next outcome on; windows
    /// longer than a new `window` lose their oldest outcomes.
    pub fn set_params(&mut self, params: FleetValidParams) {
        self.params = params;
        for s in &mut self.sources {
            s.test.trim(params.window());
            s.held.truncate(params.window());
        }
    }

    /// New learning parameters for every source's own learner.
    pub fn set_learner_params(&mut self, params: &LearnerValidParams) {
        for s in &mut self.sources {
            s.own.set_params(params.clone());
        }
    }

    /// Rebuilds every source's own tree now (after a restore).
    pub fn rebuild_all(&mut self) {
        for s in &mut self.sources {
            s.own.rebuild();
        }
    }

    /// The per-source state (see [`FleetParts`]).
    pub fn to_parts(&self) -> FleetParts {
        FleetParts {
            fleet_rate: self.fleet_rate,
            sources: self
                .sources
                .iter()
                .map(|s| SourceParts {
                    name: s.name.clone(),
                    observations: s.own.observations(),
                    store: s.own.store_parts(),
                    test: s.test.to_parts(),
                    held: s.held.clone(),
                })
                .collect(),
        }
    }

    /// The sources of saved parts, over `dims` attributes, after checking them.
    pub fn from_parts(
        parts: FleetParts,
        dims: usize,
        learner: &LearnerValidParams,
        params: FleetValidParams,
    ) -> Result<Self, String> {
        if !(0.0..=1.0).contains(&parts.fleet_rate) {
            return Err(format!("fleet miss rate {} is outside [0, 1]", parts.fleet_rate));
        }
        if parts.sources.len() > params.max_sources() {
            return Err(format!(
                "{} sources, more than max_sources = {}",
                parts.sources.len(),
                params.max_sources()
            ));
        }
        let mut out = Self::new(params);
        out.fleet_rate = parts.fleet_rate;
        for s in parts.sources {
            let name = super::echo(&s.name);
            if out.index.contains_key(&s.name) {
                return Err(format!("source {name:?} is listed twice"));
            }
            if s.store.dims != dims || s.held.len() > params.window() {
                return Err(format!(
                    "source {name:?}: wrong attributes or too many held outcomes"
                ));
            }
            for (x, _) in &s.held {
                check_point(x, dims).map_err(|e| format!("source {name:?}: held outcome: {e}"))?;
            }
            let own = Learner::from_parts(s.store, s.observations, learner.clone())
                .map_err(|e| format!("source {name:?}: {e}"))?;
            let test = DepartureTest::from_parts(s.test, dims, &params)
                .map_err(|e| format!("source {name:?}: {e}"))?;
            out.index.insert(s.name.clone(), out.sources.len());
            out.sources.push(SourceMap {
                name: s.name,
                own,
                test,
                held: s.held,
            });
        }
        Ok(out)
    }

    fn source_index(&mut self, source: &str, shared: &Learner) -> Result<usize, FleetError> {
        if let Some(&i) = self.index.get(source) {
            return Ok(i);
        }
        if self.sources.len() >= self.params.max_sources() {
            return Err(FleetError::TooManySources {
                name: super::echo(source),
                max: self.params.max_sources(),
            });
        }
        let own = Learner::new(shared.dims(), shared.params().clone())?;
        self.sources.push(SourceMap {
            name: source.to_owned(),
            own,
            test: DepartureTest::new(),
            held: Vec::new(),
        });
        self.index.insert(source.to_owned(), self.sources.len() - 1);
        Ok(self.sources.len() - 1)
    }
}
