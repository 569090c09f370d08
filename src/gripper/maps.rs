//! The selection maps: one per (orientation, approach), over the object extents
//! perpendicular to the approach axis.
//!
//! This is data, not code: the learner side builds one learner per entry and
//! feeds it [`SelectionMapDef::attributes_of`] of each object.

use crate::core::SelectionMapSpec;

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
