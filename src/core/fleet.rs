//! One selection map learned from a fleet of grippers, which tells which
//! gripper changed.
//!
//! The paper learns one map from every trial alike. When one gripper of
//! several jams a finger, that map forgets the healthy grippers' evidence
//! where the jammed one now fails, and mispredicts for all of them. A
//! [`FleetMap`] keeps the map the fleet shares and, for every source, a map of
//! that source's own trials and a [`DepartureTest`] of its outcomes against
//! the shared map. A source that departs stops feeding the shared map, so the
//! healthy ones keep what they learned, and its own questions are answered
//! from its own evidence, as a learner that only ever saw it would answer
//! them; it feeds the shared map again once it agrees with it.
//!
//! A source is judged against the other sources' recent miss rate, so a
//! change that every gripper sees (a new batch of objects) is no departure
//! and the shared map learns it. While a source's misses are already
//! unusually many but not yet a departure, its mispredicted outcomes are
//! held back from the shared map: released in order when it agrees again,
//! dropped from the shared map (kept in its own) when it departs. Without
//! this, the dozen outcomes before a detection reached the shared map, and
//! the improved variant's change alarm deleted healthy evidence for them.

pub mod departure;
pub mod sources;

use thiserror::Error;

use super::darling::Prediction;
use super::error::CoreError;
use super::learner::Learner;
use super::params::LearnerValidParams;

pub use departure::{Departure, DepartureTest, Direction, Transition};
pub use sources::{FleetParts, FleetSources, Routed, SourceParts};

/// Why a fleet observation or question was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FleetError {
    /// A new source beyond `max_sources`.
    #[error("source {name:?} refused: the fleet already has max_sources = {max} sources")]
    TooManySources {
        /// The refused source (cut to 64 characters).
        name: String,
        /// The limit in force.
        max: usize,
    },
    /// The learner refused the input.
    #[error(transparent)]
    Core(#[from] CoreError),
}

/// Sensitivity of the departure test, unchecked; [`FleetParams::check`]
/// turns it into [`FleetValidParams`].
///
/// Defaults were chosen on simulated fleets of 4 grippers (seeds 0-4, the
/// tuning set of `cargo bench --bench fleet`): no false alarm over 10^5
/// healthy trials with 5 % label noise, and a jam detected within a few dozen
/// of the jammed gripper's trials on its map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetParams {
    /// Outcomes of one source the test looks back over.
    pub window: usize,
    /// Raise when the window's misses exceed the fleet's rate by more than
    /// this many standard deviations.
    pub z_raise: f64,
    /// Clear when they fall below this many.
    pub z_clear: f64,
    /// Fewest misses in the window that can raise.
    pub min_misses: usize,
    /// The fleet's miss rate is taken as at least this (and at most 1 minus it).
    pub min_rate: f64,
    /// Outcomes over which the fleet-wide miss rate is averaged (an
    /// exponential moving average of this time constant).
    pub rate_memory: usize,
    /// Most sources kept.
    pub max_sources: usize,
}

impl Default for FleetParams {
    fn default() -> Self {
        Self {
            window: 40,
            z_raise: 6.0,
            z_clear: 2.0,
            min_misses: 10,
            min_rate: 0.02,
            rate_memory: 1000,
            max_sources: 256,
        }
    }
}

/// Why fleet parameters were refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("fleet parameter {name} = {value} is out of range: {expected}")]
pub struct FleetParamError {
    /// The parameter.
    pub name: &'static str,
    /// Its value.
    pub value: String,
    /// What is allowed.
    pub expected: &'static str,
}

/// Fleet parameters known to be in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetValidParams(FleetParams);

impl FleetParams {
    /// Checks every parameter once.
    pub fn check(self) -> Result<FleetValidParams, FleetParamError> {
        let err = |name, value: String, expected| {
            Err(FleetParamError {
                name,
                value,
                expected,
            })
        };
        if !(2..=100_000).contains(&self.window) {
            return err("window", self.window.to_string(), "[2, 100000]");
        }
        if !(self.z_raise.is_finite() && self.z_raise > 0.0) {
            return err("z_raise", self.z_raise.to_string(), "finite and > 0");
        }
        if !(self.z_clear.is_finite() && self.z_clear < self.z_raise) {
            return err("z_clear", self.z_clear.to_string(), "finite and < z_raise");
        }
        if self.min_misses > self.window {
            return err("min_misses", self.min_misses.to_string(), "at most window");
        }
        if !(self.min_rate > 0.0 && self.min_rate < 0.5) {
            return err("min_rate", self.min_rate.to_string(), "(0, 0.5)");
        }
        if self.rate_memory == 0 {
            return err("rate_memory", "0".into(), "at least 1");
        }
        if self.max_sources == 0 {
            return err("max_sources", "0".into(), "at least 1");
        }
        Ok(FleetValidParams(self))
    }
}

impl FleetValidParams {
    /// See [`FleetParams::window`].
    pub fn window(&self) -> usize {
        self.0.window
    }
    /// See [`FleetParams::z_raise`].
    pub fn z_raise(&self) -> f64 {
        self.0.z_raise
    }
    /// See [`FleetParams::z_clear`].
    pub fn z_clear(&self) -> f64 {
        self.0.z_clear
    }
    /// See [`FleetParams::min_misses`].
    pub fn min_misses(&self) -> usize {
        self.0.min_misses
    }
    /// See [`FleetParams::min_rate`].
    pub fn min_rate(&self) -> f64 {
        self.0.min_rate
    }
    /// See [`FleetParams::rate_memory`].
    pub fn rate_memory(&self) -> usize {
        self.0.rate_memory
    }
    /// See [`FleetParams::max_sources`].
    pub fn max_sources(&self) -> usize {
        self.0.max_sources
    }
}

/// Whose evidence an answer came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Evidence {
    /// The map the fleet shares.
    Fleet,
    /// The asking source's own trials (it has departed from the fleet).
    Source,
}

/// A fleet answer: the prediction and whose evidence it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetPrediction<'a> {
    /// The prediction.
    pub prediction: Prediction<'a>,
    /// Where it came from.
    pub evidence: Evidence,
}

/// What one fleet observation did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FleetObserved {
    /// Whether the source departed or came back with it.
    pub transition: Transition,
    /// Whether the shared map learned it.
    pub shared: bool,
}

/// One selection map learned from many sources; see the module docs.
#[derive(Debug, Clone)]
pub struct FleetMap {
    shared: Learner,
    sources: FleetSources,
}

impl FleetMap {
    /// An empty fleet map over `dims` attributes.
    pub fn new(
        dims: usize,
        learner: LearnerValidParams,
        params: FleetValidParams,
    ) -> Result<Self, CoreError> {
        Ok(Self {
            shared: Learner::new(dims, learner)?,
            sources: FleetSources::new(params),
        })
    }

    /// Scores the outcome against the shared map, then lets the source's own
    /// map learn it, and the shared map unless the source has departed or
    /// the outcome is held back (see the module docs). The source's trial
    /// count on this map stands for the outcome's id.
    pub fn observe(
        &mut self,
        source: &str,
        location: &[f64],
        success: bool,
    ) -> Result<FleetObserved, FleetError> {
        let id = self.sources.own(source).map_or(1, |l| l.observations() + 1);
        let routed = self
            .sources
            .observe(&self.shared, source, id, location, success)?;
        for (x, outcome) in &routed.to_shared {
            self.shared.observe_and_rebuild(x, *outcome)?;
        }
        Ok(FleetObserved {
            transition: routed.transition,
            shared: !routed.to_shared.is_empty(),
        })
    }

    /// Predicts for `source` (`None`: the fleet): from the source's own map
    /// while it has departed, from the shared map otherwise.
    pub fn predict(&self, source: Option<&str>, query: &[f64]) -> Result<FleetPrediction<'_>, CoreError> {
        let (learner, evidence) = self.sources.answerer(&self.shared, source);
        Ok(FleetPrediction {
            prediction: learner.predict(query)?,
            evidence,
        })
    }

    /// The departure in force for `source`, if any.
    pub fn departure(&self, source: &str) -> Option<&Departure> {
        self.sources.departure(source)
    }

    /// Every departed source with its departure.
    pub fn departures(&self) -> impl Iterator<Item = (&str, &Departure)> {
        self.sources.departures()
    }

    /// The shared map's learner.
    pub fn shared(&self) -> &Learner {
        &self.shared
    }

    /// A source's own learner, if the source is known.
    pub fn own(&self, source: &str) -> Option<&Learner> {
        self.sources.own(source)
    }

    /// Sources known.
    pub fn source_count(&self) -> usize {
        self.sources.source_count()
    }

    /// The fleet-wide rate at which the shared map mispredicts new outcomes.
    pub fn fleet_rate(&self) -> f64 {
        self.sources.fleet_rate()
    }
}

/// A name as quoted in errors: cut to 64 characters.
fn echo(name: &str) -> String {
    name.chars().take(64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::LearnerParams;

    fn fleet() -> FleetMap {
        let learner = LearnerParams::default().check().unwrap();
        FleetMap::new(1, learner, FleetParams::default().check().unwrap()).unwrap()
    }

    /// Success iff x < 0.5, for every source but `changed`, which after its
    /// change fails everywhere below 0.25 too ("*": every source changed).
    fn feed(map: &mut FleetMap, rounds: usize, changed: Option<&str>) -> Vec<(String, FleetObserved)> {
        let mut out = Vec::new();
        for r in 0..rounds {
            for s in ["a", "b", "c", "d"] {
                let x = ((r * 7919 + s.len() * 31 + s.as_bytes()[0] as usize * 13) % 1000) as f64 / 1000.0;
                let mut success = x < 0.5;
                if (changed == Some(s) || changed == Some("*")) && x < 0.25 {
                    success = false;
                }
                out.push((s.to_owned(), map.observe(s, &[x], success).unwrap()));
            }
        }
        out
    }

    #[test]
    fn a_healthy_fleet_raises_nothing_and_answers_from_the_shared_map() {
        let mut map = fleet();
        let log = feed(&mut map, 1000, None);
        assert!(
            log.iter()
                .all(|(_, o)| o.transition == Transition::None && o.shared)
        );
        assert_eq!(map.predict(Some("a"), &[0.1]).unwrap().evidence, Evidence::Fleet);
        assert!(map.predict(None, &[0.1]).unwrap().prediction.feasible);
    }

    #[test]
    fn a_changed_source_departs_and_the_fleet_keeps_its_map() {
        let mut map = fleet();
        feed(&mut map, 1000, None);
        let log = feed(&mut map, 1500, Some("c"));
        assert!(
            log.iter()
                .any(|(s, o)| s == "c" && o.transition == Transition::Raised)
        );
        assert!(
            log.iter()
                .all(|(s, o)| s == "c" || o.transition == Transition::None)
        );
        let d = map.departure("c").expect("c departed");
        assert_eq!(d.direction, Direction::SuccessFell);
        assert!(d.region[0].1 < 0.25 + 1e-9, "{:?}", d.region);
        // The fleet still predicts success below 0.25; c's own map does not.
        assert!(map.predict(Some("a"), &[0.1]).unwrap().prediction.feasible);
        let own = map.predict(Some("c"), &[0.1]).unwrap();
        assert_eq!(own.evidence, Evidence::Source);
        assert!(!own.prediction.feasible);
    }

    #[test]
    fn a_change_every_source_sees_is_learned_by_the_shared_map() {
        let mut map = fleet();
        feed(&mut map, 1000, None);
        let log = feed(&mut map, 1500, Some("*"));
        assert!(
            log.iter().all(|(_, o)| o.transition == Transition::None),
            "no source departs"
        );
        assert_eq!(map.departures().count(), 0);
        assert!(!map.predict(None, &[0.1]).unwrap().prediction.feasible);
    }

    #[test]
    fn a_repaired_source_comes_back() {
        let mut map = fleet();
        feed(&mut map, 1000, None);
        feed(&mut map, 400, Some("c"));
        let log = feed(&mut map, 400, None);
        assert!(
            log.iter()
                .any(|(s, o)| s == "c" && o.transition == Transition::Cleared)
        );
        assert!(map.departure("c").is_none());
    }

    #[test]
    fn sources_beyond_the_limit_are_refused() {
        let learner = LearnerParams::default().check().unwrap();
        let params = FleetParams {
            max_sources: 2,
            ..FleetParams::default()
        };
        let mut map = FleetMap::new(1, learner, params.check().unwrap()).unwrap();
        map.observe("a", &[0.1], true).unwrap();
        map.observe("b", &[0.1], true).unwrap();
        let err = map.observe("c", &[0.1], true).unwrap_err();
        assert!(matches!(err, FleetError::TooManySources { max: 2, .. }));
        assert_eq!(map.source_count(), 2);
    }

    #[test]
    fn absurd_parameters_are_refused_by_name() {
        for (p, name) in [
            (
                FleetParams {
                    window: 1,
                    ..Default::default()
                },
                "window",
            ),
            (
                FleetParams {
                    z_raise: f64::NAN,
                    ..Default::default()
                },
                "z_raise",
            ),
            (
                FleetParams {
                    z_clear: 7.0,
                    ..Default::default()
                },
                "z_clear",
            ),
            (
                FleetParams {
                    min_misses: 41,
                    ..Default::default()
                },
                "min_misses",
            ),
            (
                FleetParams {
                    min_rate: 0.0,
                    ..Default::default()
                },
                "min_rate",
            ),
            (
                FleetParams {
                    max_sources: 0,
                    ..Default::default()
                },
                "max_sources",
            ),
        ] {
            assert_eq!(p.check().unwrap_err().name, name);
        }
    }
}
