//! Grasp planning and ground-truth feasibility for every orientation/approach.
//!
//! The model, for an object resting with axis `u` up and a gripper approaching
//! along object axis `a` (see [`Approach::world_direction`]):
//!
//! - **Top grasp** (`a == u`): the gripper comes straight down and turns its
//!   wrist to close across the *smaller* of the two horizontal extents (the
//!   stable, narrow grasp). The fingertips can reach the table, so the object's
//!   height does not matter.
//! - **Side grasp** (`a` horizontal): the jaws must close horizontally (a finger
//!   cannot go between the object and the table), so they close across the one
//!   object axis that is neither up nor the approach; and the object must stand
//!   at least [`side_grasp_min_height_m`] tall for the horizontal finger pads to
//!   find a hold above the table.
//!
//! Either way success needs the closing width to lie in the range the jaws can
//! hold ([`ParallelJawGripper::width_range_m`]), which the jammed-finger fault
//! narrows. Every decision uses only the two extents perpendicular to the
//! approach axis, which is why those are a selection map's attributes.
//!
//! For z-up / z-approach (the paper's fig. 9) this is: feasible iff a_x fits,
//! i.e. a_x <= 38 mm healthy and 25 mm <= a_x <= 38 mm jammed. All nine
//! combinations, with "fits" meaning within [`ParallelJawGripper::width_range_m`]
//! and h = [`side_grasp_min_height_m`] (15 mm for the paper's gripper):
//!
//! | orientation | approach | grasp | closes across | also needs |
//! |-------------|----------|-------|---------------|------------|
//! | z_up        | z        | top   | a_x           |            |
//! | z_up        | x        | side  | a_y           | a_z >= h   |
//! | z_up        | y        | side  | a_x           | a_z >= h   |
//! | y_up        | y        | top   | a_x           |            |
//! | y_up        | x        | side  | a_z           | a_y >= h   |
//! | y_up        | z        | side  | a_x           | a_y >= h   |
//! | x_up        | x        | top   | a_y           |            |
//! | x_up        | y        | side  | a_z           | a_x >= h   |
//! | x_up        | z        | side  | a_y           | a_x >= h   |
//!
//! [`side_grasp_min_height_m`]: super::GripperGeometry::side_grasp_min_height_m

use nalgebra::{Unit, Vector3};

use super::jaw::{FingerState, ParallelJawGripper};
use super::object::SuperquadricObject;
use super::pose::{Approach, Axis, Orientation, is_vertical};

/// Whether the gripper comes from above or from the side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GraspKind {
    /// Approach along the up axis, straight down.
    Top,
    /// Approach along a horizontal axis.
    Side,
}

/// The grasp the planner would execute: how the gripper moves, which object axis
/// the jaws close across, and the sizes that decide the outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPlan {
    /// Top or side grasp.
    pub kind: GraspKind,
    /// Direction of gripper travel in the world frame (never upwards).
    pub approach_in_world: Unit<Vector3<f64>>,
    /// Object axis the jaws close across.
    pub closing_axis: Axis,
    /// Object extent across the jaws, in meters.
    pub width_m: f64,
    /// Object height above the table, in meters.
    pub height_m: f64,
}

impl GraspPlan {
    /// Plans the grasp of `object` resting in `orientation`, approached along
    /// `approach`.
    pub fn new(object: &SuperquadricObject, orientation: Orientation, approach: Approach) -> Self {
        let world_from_object = orientation.world_from_object();
        let up = orientation.up_axis();
        let approach_in_world = approach.world_direction(orientation);
        let kind = if approach.axis() == up {
            GraspKind::Top
        } else {
            GraspKind::Side
        };
        // Candidate closing axes: perpendicular to the approach and horizontal in
        // the world (the table rules out closing vertically).
        let horizontal = approach
            .axis()
            .others()
            .into_iter()
            .filter(|axis| !is_vertical(&(world_from_object * axis.unit()).into_inner()));
        let closing_axis = horizontal
            .min_by(|p, q| object.extent(*p).total_cmp(&object.extent(*q)))
            // Two axes are perpendicular to the approach and at most one of them is
            // vertical, so a horizontal one always exists.
            .unwrap_or(approach.axis().others()[0]);
        GraspPlan {
            kind,
            approach_in_world,
            closing_axis,
            width_m: object.extent(closing_axis),
            height_m: object.extent(up),
        }
    }
}

impl ParallelJawGripper {
    /// Ground truth: whether the planned grasp of `object` succeeds, without
    /// label noise.
    pub fn feasible(
        &self,
        object: &SuperquadricObject,
        orientation: Orientation,
        approach: Approach,
        fingers: FingerState,
    ) -> bool {
        let plan = GraspPlan::new(object, orientation, approach);
        let tall_enough = match plan.kind {
            GraspKind::Top => true,
            GraspKind::Side => plan.height_m >= self.geometry().side_grasp_min_height_m,
        };
        tall_enough && self.holds_width(plan.width_m, fingers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: FingerState = FingerState::Healthy;
    const J: FingerState = FingerState::Jammed;

    fn obj(x_mm: f64, y_mm: f64, z_mm: f64) -> SuperquadricObject {
        SuperquadricObject::new(x_mm * 1e-3, y_mm * 1e-3, z_mm * 1e-3).unwrap()
    }

    fn feasible(o: &SuperquadricObject, or: &str, ap: &str, f: FingerState) -> bool {
        ParallelJawGripper::paper().feasible(o, or.parse().unwrap(), ap.parse().unwrap(), f)
    }

    #[test]
    fn z_up_z_approach_is_the_papers_strip() {
        // Healthy: a_x <= 38 mm whatever a_y, a_z.
        assert!(feasible(&obj(5.0, 79.0, 80.0), "z_up", "z", H));
        assert!(feasible(&obj(38.0, 38.0, 38.0), "z_up", "z", H));
        assert!(!feasible(&obj(38.1, 40.0, 80.0), "z_up", "z", H));
        // Jammed: 25 mm <= a_x <= 38 mm.
        assert!(!feasible(&obj(24.9, 30.0, 80.0), "z_up", "z", J));
        assert!(feasible(&obj(25.1, 30.0, 80.0), "z_up", "z", J));
        assert!(feasible(&obj(38.0, 60.0, 80.0), "z_up", "z", J));
        assert!(!feasible(&obj(38.1, 60.0, 80.0), "z_up", "z", J));
        // The planner is fault-unaware: it closes across a_x even when a_y would
        // fit the jammed range.
        assert!(!feasible(&obj(10.0, 30.0, 80.0), "z_up", "z", J));
    }

    #[test]
    fn plans_match_the_documented_table() {
        // (orientation, approach, kind, closing axis)
        let table = [
            ("z_up", "z", GraspKind::Top, Axis::X),
            ("z_up", "x", GraspKind::Side, Axis::Y),
            ("z_up", "y", GraspKind::Side, Axis::X),
            ("y_up", "y", GraspKind::Top, Axis::X),
            ("y_up", "x", GraspKind::Side, Axis::Z),
            ("y_up", "z", GraspKind::Side, Axis::X),
            ("x_up", "x", GraspKind::Top, Axis::Y),
            ("x_up", "y", GraspKind::Side, Axis::Z),
            ("x_up", "z", GraspKind::Side, Axis::Y),
        ];
        let o = obj(10.0, 20.0, 30.0);
        for (or, ap, kind, closing) in table {
            let plan = GraspPlan::new(&o, or.parse().unwrap(), ap.parse().unwrap());
            assert_eq!((plan.kind, plan.closing_axis), (kind, closing), "{or}/{ap}");
            assert_ne!(plan.closing_axis, ap.parse::<Approach>().unwrap().axis());
            assert_eq!(plan.width_m, o.extent(closing));
        }
    }

    #[test]
    fn side_grasps_need_height() {
        // x_up / z approach: closes across a_y, height a_x.
        assert!(!feasible(&obj(14.9, 20.0, 60.0), "x_up", "z", H));
        assert!(feasible(&obj(15.0, 20.0, 60.0), "x_up", "z", H));
        assert!(!feasible(&obj(15.0, 38.1, 60.0), "x_up", "z", H));
        // A top grasp of the same flat object needs no height.
        assert!(feasible(&obj(5.0, 20.0, 60.0), "x_up", "x", H));
        // z_up / x approach: closes across a_y, height a_z.
        assert!(feasible(&obj(5.0, 38.0, 60.0), "z_up", "x", H));
        assert!(!feasible(&obj(5.0, 39.0, 60.0), "z_up", "x", H));
        assert!(!feasible(&obj(5.0, 20.0, 60.0), "z_up", "x", J));
        assert!(feasible(&obj(5.0, 30.0, 60.0), "z_up", "x", J));
        assert!(feasible(&obj(5.0, 30.0, 60.0), "z_up", "y", H));
        // y_up / x approach: closes across the largest extent.
        assert!(feasible(&obj(10.0, 20.0, 38.0), "y_up", "x", H));
        assert!(!feasible(&obj(10.0, 20.0, 39.0), "y_up", "x", H));
        assert!(!feasible(&obj(10.0, 14.0, 30.0), "y_up", "x", H));
    }

    #[test]
    fn a_jam_only_takes_grasps_away() {
        use rand::SeedableRng;
        let g = ParallelJawGripper::paper();
        let d = super::super::ObjectDistribution::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let (mut lost, mut total) = (0, 0);
        for _ in 0..5_000 {
            let o = d.sample(&mut rng);
            for or in Orientation::ALL {
                for ap in Approach::ALL {
                    let healthy = g.feasible(&o, or, ap, H);
                    let jammed = g.feasible(&o, or, ap, J);
                    assert!(
                        healthy || !jammed,
                        "{or}/{ap}: jammed succeeds where healthy fails, {o:?}"
                    );
                    lost += usize::from(healthy && !jammed);
                    total += 1;
                }
            }
        }
        assert!(lost > total / 10, "the jam should matter: {lost} of {total}");
    }

    #[test]
    fn outcome_depends_only_on_perpendicular_extents() {
        let g = ParallelJawGripper::paper();
        let sizes = [6.0, 14.0, 15.0, 24.0, 26.0, 37.0, 39.0, 70.0];
        for or in Orientation::ALL {
            for ap in Approach::ALL {
                let [p, q] = ap.axis().others();
                for f in [H, J] {
                    for &a in &sizes {
                        for &b in &sizes {
                            for &c in &sizes {
                                let o = SuperquadricObject::from_unsorted([a * 1e-3, b * 1e-3, c * 1e-3])
                                    .unwrap();
                                // Change the extent along the approach within the sorted order.
                                let mut e = o.extents_m();
                                let i = ap.axis().index();
                                let lo = if i == 0 { 1e-4 } else { e[i - 1] };
                                let hi = if i == 2 { 1.0 } else { e[i + 1] };
                                e[i] = 0.5 * (lo + hi);
                                let o2 = SuperquadricObject::new(e.x, e.y, e.z).unwrap();
                                assert_eq!(o.extent(p), o2.extent(p));
                                assert_eq!(o.extent(q), o2.extent(q));
                                assert_eq!(
                                    g.feasible(&o, or, ap, f),
                                    g.feasible(&o2, or, ap, f),
                                    "{or}/{ap} {o:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
