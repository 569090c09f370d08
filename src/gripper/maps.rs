//! The selection maps: one per (orientation, approach), over the object extents
//! perpendicular to the approach axis.
//!
//! This is data, not code: the learner side builds one learner per entry and
//! feeds it [`SelectionMapDef::attributes_of`] of each object.

use crate::core::SelectionMapSpec;

use super::error::GripperError;
use super::object::SuperquadricObject;
use super::pose::{Approach, Axis, Orientation};

/// Names of the object description entries, in the order of
/// [`SuperquadricObject::description`]: what [`crate::core::SelectionMaps`] is
/// built over.
pub const OBJECT_DESCRIPTION: [&str; 3] = ["a_x", "a_y", "a_z"];

/// One selection map: which grasp it predicts and which object extents decide it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SelectionMapDef {
    /// Resting orientation.
    pub orientation: Orientation,
    /// Approach axis.
    pub approach: Approach,
    /// The extents perpendicular to the approach axis, in increasing axis order
    /// (z approach: [a_x, a_y]; x: [a_y, a_z]; y: [a_x, a_z]).
    pub attributes: [Axis; 2],
}

impl SelectionMapDef {
    /// The map for `orientation` and `approach`.
    pub fn new(orientation: Orientation, approach: Approach) -> Self {
        SelectionMapDef {
            orientation,
            approach,
            attributes: approach.axis().others(),
        }
    }

    /// Attribute names, e.g. `["a_x", "a_y"]`.
    pub fn attribute_names(&self) -> [&'static str; 2] {
        self.attributes.map(Axis::extent_name)
    }

    /// The map in the core's terms.
    pub fn to_spec(&self) -> SelectionMapSpec {
        SelectionMapSpec {
            orientation: self.orientation.name().to_owned(),
            approach: self.approach.name().to_owned(),
            attributes: self.attribute_names().map(str::to_owned).to_vec(),
        }
    }

    /// A representative object with the given attribute values (meters, in
    /// attribute order, so `values_m[0] <= values_m[1]`), for plotting the true
    /// map. The extent along the approach axis never changes the outcome, so it
    /// is set equal to its neighbouring extent, which keeps a_x <= a_y <= a_z.
    pub fn object_at(&self, values_m: [f64; 2]) -> Result<SuperquadricObject, GripperError> {
        let mut e = [0.0; 3];
        e[self.attributes[0].index()] = values_m[0];
        e[self.attributes[1].index()] = values_m[1];
        e[self.approach.axis().index()] = match self.approach.axis() {
            Axis::X | Axis::Y => values_m[0],
            Axis::Z => values_m[1],
        };
        SuperquadricObject::new(e[0], e[1], e[2])
    }

    /// The object's attribute values for this map, in meters.
    pub fn attributes_of(&self, object: &SuperquadricObject) -> [f64; 2] {
        self.attributes.map(|a| object.extent(a))
    }
}

/// All nine selection maps, orientation-major (x_up, y_up, z_up), then approach
/// (x, y, z).
pub fn selection_maps() -> Vec<SelectionMapDef> {
    Orientation::ALL
        .into_iter()
        .flat_map(|o| Approach::ALL.map(|a| SelectionMapDef::new(o, a)))
        .collect()
}

/// All nine selection maps as core specifications, over
/// [`OBJECT_DESCRIPTION`].
pub fn selection_map_specs() -> Vec<SelectionMapSpec> {
    selection_maps().iter().map(SelectionMapDef::to_spec).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_nine_maps_with_perpendicular_attributes() {
        let maps = selection_maps();
        assert_eq!(maps.len(), 9);
        for m in &maps {
            assert!(!m.attributes.contains(&m.approach.axis()));
        }
        let zz = SelectionMapDef::new(Orientation::ZUp, Approach::Z);
        assert_eq!(zz.attribute_names(), ["a_x", "a_y"]);
        assert_eq!(
            SelectionMapDef::new(Orientation::XUp, Approach::X).attribute_names(),
            ["a_y", "a_z"]
        );
        assert_eq!(
            SelectionMapDef::new(Orientation::YUp, Approach::Y).attribute_names(),
            ["a_x", "a_z"]
        );
        let o = SuperquadricObject::new(0.01, 0.02, 0.03).unwrap();
        assert_eq!(zz.attributes_of(&o), [0.01, 0.02]);
    }

    #[test]
    fn object_at_round_trips_and_keeps_the_truth() {
        use super::super::{FingerState, ParallelJawGripper};
        let g = ParallelJawGripper::paper();
        for def in selection_maps() {
            let o = def.object_at([0.02, 0.03]).unwrap();
            assert_eq!(def.attributes_of(&o), [0.02, 0.03], "{def:?}");
            // Any other valid object with the same attributes has the same truth.
            let other = SuperquadricObject::from_unsorted(match def.approach {
                Approach::X => [0.001, 0.02, 0.03],
                Approach::Y => [0.02, 0.025, 0.03],
                Approach::Z => [0.02, 0.03, 0.08],
            })
            .unwrap();
            assert_eq!(def.attributes_of(&other), [0.02, 0.03]);
            for f in [FingerState::Healthy, FingerState::Jammed] {
                assert_eq!(
                    g.feasible(&o, def.orientation, def.approach, f),
                    g.feasible(&other, def.orientation, def.approach, f),
                    "{def:?}"
                );
            }
            assert!(def.object_at([0.03, 0.02]).is_err());
        }
    }

    #[test]
    fn specs_build_core_maps_that_project_like_the_table() {
        use crate::core::{LearnerValidParams, SelectionMaps};
        let specs = selection_map_specs();
        let maps = SelectionMaps::new(&OBJECT_DESCRIPTION, &specs, &LearnerValidParams::default()).unwrap();
        let o = SuperquadricObject::new(0.01, 0.02, 0.03).unwrap();
        let mut out = Vec::new();
        for def in selection_maps() {
            let map = maps.get(def.orientation.name(), def.approach.name()).unwrap();
            map.project(&o.description(), &mut out);
            assert_eq!(out, def.attributes_of(&o).to_vec(), "{def:?}");
        }
    }
}
