//! The two-finger parallel-jaw gripper and its jammed-finger fault.

use super::error::{GripperError, non_negative_length, positive_length};

/// The state of the gripper's fingers.
///
/// The grasp planner does not know this state: it plans the same grasp either way,
/// which is why the learner has to discover a fault from outcomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FingerState {
    /// Both fingers move.
    #[default]
    Healthy,
    /// One finger is stuck at its fully open position (the paper's §3.1 fault).
    /// The other finger can still push the object against it, but only a short
    /// way before the object twists out (see
    /// [`GripperGeometry::jam_max_push_m`]).
    Jammed,
}

/// Unchecked gripper dimensions, in meters; turn them into a
/// [`ParallelJawGripper`] with [`ParallelJawGripper::new`].
///
/// Nothing in the model assumes the paper's numbers: a caller building the
/// gripper from a robot description (for example URDF prismatic finger-joint
/// limits, via [`GripperGeometry::from_symmetric_finger_travel`]) gets a model of
/// that gripper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperGeometry {
    /// Distance between the finger pads when fully open: the widest object the
    /// jaws can close on.
    pub jaw_opening_m: f64,
    /// How far each finger can move from its open position towards the other.
    /// Symmetric fingers that meet in the middle have half the jaw opening; less
    /// than that leaves a smallest graspable width of
    /// `jaw_opening_m - 2 * finger_travel_m`.
    pub finger_travel_m: f64,
    /// How far the working finger may slide an object across the table towards a
    /// jammed finger before the object twists out of the jaws. The gripper is
    /// centred on the object, so an object of width w starts
    /// `(jaw_opening_m - w) / 2` from the jammed finger; a jammed gripper can hold
    /// only objects with `w >= jaw_opening_m - 2 * jam_max_push_m`.
    pub jam_max_push_m: f64,
    /// The least object height a side grasp can hold: a finger coming in
    /// horizontally rides this high above the table (fingertip clearance plus a
    /// minimal pad contact). Top grasps reach down to the table and have no such
    /// limit.
    pub side_grasp_min_height_m: f64,
}

impl GripperGeometry {
    /// The paper's gripper: jaws open to 38 mm, fingers meet in the middle, and a
    /// jam leaves objects 25..38 mm wide graspable (push tolerance 6.5 mm), plus a
    /// 15 mm side-grasp height (not in the paper; a plausible finger-pad size).
    pub const PAPER: GripperGeometry = GripperGeometry {
        jaw_opening_m: 0.038,
        finger_travel_m: 0.019,
        jam_max_push_m: 0.0065,
        side_grasp_min_height_m: 0.015,
    };

    /// Geometry of a gripper whose two fingers each travel `finger_travel_m`
    /// from fully open to the centre line (so the jaw opening is twice that),
    /// with the paper's jam push tolerance and side-grasp height.
    pub fn from_symmetric_finger_travel(finger_travel_m: f64) -> Self {
        GripperGeometry {
            jaw_opening_m: 2.0 * finger_travel_m,
            finger_travel_m,
            ..GripperGeometry::PAPER
        }
    }
}

impl Default for GripperGeometry {
    fn default() -> Self {
        GripperGeometry::PAPER
    }
}

/// A checked two-finger parallel-jaw gripper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallelJawGripper {
    geometry: GripperGeometry,
}

impl ParallelJawGripper {
    /// Checks `geometry`: opening and travel finite and > 0, travel no more than
    /// the opening (a finger cannot pass the other's open position), push
    /// tolerance and side-grasp height finite and >= 0.
    pub fn new(geometry: GripperGeometry) -> Result<Self, GripperError> {
        let opening = positive_length("jaw_opening_m", geometry.jaw_opening_m)?;
        let travel = positive_length("finger_travel_m", geometry.finger_travel_m)?;
        if travel > opening {
            return Err(GripperError::TravelExceedsOpening { travel, opening });
        }
        non_negative_length("jam_max_push_m", geometry.jam_max_push_m)?;
        non_negative_length("side_grasp_min_height_m", geometry.side_grasp_min_height_m)?;
        Ok(ParallelJawGripper { geometry })
    }

    /// The paper's gripper ([`GripperGeometry::PAPER`]).
    pub fn paper() -> Self {
        ParallelJawGripper {
            geometry: GripperGeometry::PAPER,
        }
    }

    /// The checked geometry.
    pub fn geometry(&self) -> &GripperGeometry {
        &self.geometry
    }

    /// Jaw opening, in meters.
    pub fn jaw_opening_m(&self) -> f64 {
        self.geometry.jaw_opening_m
    }

    /// The range `[min, max]` of widths (meters) the jaws can hold in `state`.
    ///
    /// Healthy: from `opening - 2 * travel` (0 when the fingers meet) to the
    /// opening. Jammed: the working finger must cross the whole gap
    /// (`opening - w <= travel`) and push the object `(opening - w) / 2 <=
    /// jam_max_push_m`, so the least width is the larger of the two limits.
    pub fn width_range_m(&self, state: FingerState) -> (f64, f64) {
        let g = &self.geometry;
        let min = match state {
            FingerState::Healthy => g.jaw_opening_m - 2.0 * g.finger_travel_m,
            FingerState::Jammed => {
                (g.jaw_opening_m - g.finger_travel_m).max(g.jaw_opening_m - 2.0 * g.jam_max_push_m)
            }
        };
        (min.max(0.0), g.jaw_opening_m)
    }

    /// Whether the jaws, closing across a width of `width_m`, hold it in `state`.
    /// Both limits are inclusive; a non-finite or non-positive width never fits.
    pub fn holds_width(&self, width_m: f64, state: FingerState) -> bool {
        let (min, max) = self.width_range_m(state);
        width_m.is_finite() && width_m > 0.0 && min <= width_m && width_m <= max
    }
}

impl Default for ParallelJawGripper {
    fn default() -> Self {
        ParallelJawGripper::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_ranges() {
        let g = ParallelJawGripper::paper();
        assert_eq!(g.width_range_m(FingerState::Healthy), (0.0, 0.038));
        let (lo, hi) = g.width_range_m(FingerState::Jammed);
        assert!((lo - 0.025).abs() < 1e-12 && hi == 0.038, "{lo} {hi}");
    }

    #[test]
    fn width_boundaries() {
        let g = ParallelJawGripper::paper();
        let h = FingerState::Healthy;
        let j = FingerState::Jammed;
        assert!(g.holds_width(0.001, h));
        assert!(g.holds_width(0.038, h));
        assert!(!g.holds_width(0.038 + 1e-9, h));
        assert!(!g.holds_width(0.0249, j));
        assert!(g.holds_width(0.0251, j));
        assert!(g.holds_width(0.038, j));
        assert!(!g.holds_width(0.0381, j));
        assert!(!g.holds_width(f64::NAN, h));
        assert!(!g.holds_width(0.0, h));
    }

    #[test]
    fn geometry_from_travel_and_checks() {
        let g = ParallelJawGripper::new(GripperGeometry::from_symmetric_finger_travel(0.05)).unwrap();
        assert_eq!(g.jaw_opening_m(), 0.1);
        assert!(g.holds_width(0.09, FingerState::Healthy));
        // Jammed: the working finger crosses at most 50 mm of the gap; the push
        // tolerance (6.5 mm) is the tighter limit: 100 - 13 = 87 mm.
        let (lo, _) = g.width_range_m(FingerState::Jammed);
        assert!((lo - 0.087).abs() < 1e-12, "{lo}");

        let bad = |f: fn(&mut GripperGeometry)| {
            let mut geo = GripperGeometry::PAPER;
            f(&mut geo);
            ParallelJawGripper::new(geo).unwrap_err().to_string()
        };
        assert!(bad(|g| g.jaw_opening_m = -0.038).contains("-0.038"));
        assert!(bad(|g| g.finger_travel_m = f64::NAN).contains("finger_travel_m"));
        assert!(bad(|g| g.finger_travel_m = 0.05).contains("0.05"));
        assert!(bad(|g| g.jam_max_push_m = -1.0).contains("jam_max_push_m"));
        assert!(bad(|g| g.side_grasp_min_height_m = f64::INFINITY).contains("side_grasp"));
    }

    #[test]
    fn short_travel_limits_small_objects() {
        let g = ParallelJawGripper::new(GripperGeometry {
            finger_travel_m: 0.010,
            ..GripperGeometry::PAPER
        })
        .unwrap();
        assert!(!g.holds_width(0.017, FingerState::Healthy));
        assert!(g.holds_width(0.018, FingerState::Healthy));
        // Jammed: the working finger crosses only 10 mm: 38 - 10 = 28 mm.
        let (lo, _) = g.width_range_m(FingerState::Jammed);
        assert!((lo - 0.028).abs() < 1e-12, "{lo}");
    }
}
