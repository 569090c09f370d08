//! Selection maps: one learner per (orientation, approach) combination.
//!
//! Each combination is decided by its own attributes — for z-up / z-approach
//! the object's extents perpendicular to the approach axis, a_x and a_y (§3.1).
//! Which combinations exist and which attributes each uses is data
//! ([`SelectionMapSpec`]), so a gripper with other actions needs no new code.

use super::darling::Prediction;
use super::error::CoreError;
use super::exemplar::check_point;
use super::learner::{Learner, Observed};
use super::params::LearnerValidParams;

/// Which combination a map predicts and which description entries it reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SelectionMapSpec {
    /// Orientation name, e.g. `z_up`.
    pub orientation: String,
    /// Approach name, e.g. `z`.
    pub approach: String,
    /// Names of the object-description entries the map learns over, e.g. `["a_x", "a_y"]`.
    pub attributes: Vec<String>,
}

/// One combination's learner.
#[derive(Debug, Clone)]
pub struct SelectionMap {
    orientation: String,
    approach: String,
    attributes: Vec<usize>,
    learner: Learner,
}

impl SelectionMap {
    /// Orientation name.
    pub fn orientation(&self) -> &str {
        &self.orientation
    }
    /// Approach name.
    pub fn approach(&self) -> &str {
        &self.approach
    }
    /// Indices into the object description of the attributes it reads.
    pub fn attributes(&self) -> &[usize] {
        &self.attributes
    }
    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }
    /// The learner, mutably (rebuild scheduling by adapters).
    pub fn learner_mut(&mut self) -> &mut Learner {
        &mut self.learner
    }
    /// Projects a full object description onto this map's attributes.
    pub fn project(&self, description: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.attributes.iter().map(|&i| description[i]));
    }
    fn is(&self, orientation: &str, approach: &str) -> bool {
        self.orientation == orientation && self.approach == approach
    }
}

/// A ranked answer for one combination.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<'a> {
    /// Orientation name.
    pub orientation: &'a str,
    /// Approach name.
    pub approach: &'a str,
    /// The map's prediction.
    pub prediction: Prediction<'a>,
}

/// All selection maps of one gripper, over one object description.
#[derive(Debug, Clone)]
pub struct SelectionMaps {
    description: Vec<String>,
    maps: Vec<SelectionMap>,
}

impl SelectionMaps {
    /// Maps for `specs` over an object description whose entries are named
    /// `description` (e.g. `["a_x", "a_y", "a_z"]`).
    pub fn new(
        description: &[&str],
        specs: &[SelectionMapSpec],
        params: &LearnerValidParams,
    ) -> Result<Self, CoreError> {
        let mut maps: Vec<SelectionMap> = Vec::with_capacity(specs.len());
        for spec in specs {
            let invalid = |reason: String| CoreError::InvalidSpec {
                orientation: spec.orientation.clone(),
                approach: spec.approach.clone(),
                reason,
            };
            if maps.iter().any(|m| m.is(&spec.orientation, &spec.approach)) {
                return Err(invalid("the combination is listed twice".into()));
            }
            let mut attributes = Vec::with_capacity(spec.attributes.len());
            for name in &spec.attributes {
                let Some(i) = description.iter().position(|d| d == name) else {
                    return Err(invalid(format!(
                        "unknown attribute {name:?}, expected one of {description:?}"
                    )));
                };
                if attributes.contains(&i) {
                    return Err(invalid(format!("attribute {name:?} is listed twice")));
                }
                attributes.push(i);
            }
            let learner =
                Learner::new(attributes.len(), params.clone()).map_err(|e| invalid(e.to_string()))?;
            maps.push(SelectionMap {
                orientation: spec.orientation.clone(),
                approach: spec.approach.clone(),
                attributes,
                learner,
            });
        }
        Ok(Self {
            description: description.iter().map(|s| s.to_string()).collect(),
            maps,
        })
    }

    /// Names of the object-description entries.
    pub fn description(&self) -> &[String] {
        &self.description
    }

    /// Every map.
    pub fn maps(&self) -> &[SelectionMap] {
        &self.maps
    }

    /// Every map, mutably.
    pub fn maps_mut(&mut self) -> &mut [SelectionMap] {
        &mut self.maps
    }

    /// The map of one combination.
    pub fn get(&self, orientation: &str, approach: &str) -> Result<&SelectionMap, CoreError> {
        self.maps
            .iter()
            .find(|m| m.is(orientation, approach))
            .ok_or_else(|| unknown(orientation, approach))
    }

    /// The map of one combination, mutably.
    pub fn get_mut(&mut self, orientation: &str, approach: &str) -> Result<&mut SelectionMap, CoreError> {
        self.maps
            .iter_mut()
            .find(|m| m.is(orientation, approach))
            .ok_or_else(|| unknown(orientation, approach))
    }

    /// Learns one trial of a combination on an object description.
    pub fn observe(
        &mut self,
        orientation: &str,
        approach: &str,
        description: &[f64],
        success: bool,
    ) -> Result<Observed, CoreError> {
        check_point(description, self.description.len())?;
        let map = self.get_mut(orientation, approach)?;
        let mut location = Vec::with_capacity(map.attributes.len());
        map.project(description, &mut location);
        map.learner.observe(&location, success)
    }

    /// Predicts one combination on an object description.
    pub fn predict(
        &self,
        orientation: &str,
        approach: &str,
        description: &[f64],
    ) -> Result<Prediction<'_>, CoreError> {
        check_point(description, self.description.len())?;
        let map = self.get(orientation, approach)?;
        let mut location = Vec::with_capacity(map.attributes.len());
        map.project(description, &mut location);
        map.learner.predict(&location)
    }

    /// Predictions of every combination matching the filters (`None` = all),
    /// best first: feasible before infeasible, then by p− (the pessimistic
    /// bound the paper accepts on), then p+, then support.
    pub fn rank(
        &self,
        description: &[f64],
        orientation: Option<&str>,
        approach: Option<&str>,
    ) -> Result<Vec<Candidate<'_>>, CoreError> {
        let ranked = self.rank_with(description, orientation, approach, |_, m| m.learner())?;
        Ok(ranked.into_iter().map(|(_, c)| c).collect())
    }

    /// [`rank`](Self::rank), with each map's answer read from the learner
    /// `learner_of(index, map)` picks (a fleet's per-source learner, say);
    /// each candidate comes with its map's index.
    pub fn rank_with<'a>(
        &'a self,
        description: &[f64],
        orientation: Option<&str>,
        approach: Option<&str>,
        learner_of: impl Fn(usize, &'a SelectionMap) -> &'a Learner,
    ) -> Result<Vec<(usize, Candidate<'a>)>, CoreError> {
        check_point(description, self.description.len())?;
        let wanted = |m: &SelectionMap| {
            orientation.is_none_or(|o| o == m.orientation) && approach.is_none_or(|a| a == m.approach)
        };
        let mut location = Vec::new();
        let mut out: Vec<(usize, Candidate<'a>)> = Vec::new();
        for (i, map) in self.maps.iter().enumerate().filter(|(_, m)| wanted(m)) {
            map.project(description, &mut location);
            let prediction = learner_of(i, map).predict(&location)?;
            out.push((
                i,
                Candidate {
                    orientation: &map.orientation,
                    approach: &map.approach,
                    prediction,
                },
            ));
        }
        if out.is_empty() {
            return Err(unknown(orientation.unwrap_or("*"), approach.unwrap_or("*")));
        }
        out.sort_by(|(_, a), (_, b)| {
            rank_key(&b.prediction)
                .partial_cmp(&rank_key(&a.prediction))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        Ok(out)
    }
}

fn rank_key(p: &Prediction<'_>) -> (bool, f64, f64, u32) {
    let (lower, upper) = p.interval.map_or((-1.0, -1.0), |i| (i.lower, i.upper));
    (p.feasible, lower, upper, p.support)
}

fn unknown(orientation: &str, approach: &str) -> CoreError {
    CoreError::UnknownCombination {
        orientation: orientation.to_string(),
        approach: approach.to_string(),
    }
}
