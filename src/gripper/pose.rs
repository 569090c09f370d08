//! Object axes, resting orientations and approach directions, with their frames.
//!
//! The world frame is z-up with the table top at z = 0. The object frame has its
//! axes along the object's bounding-box extents (a_x <= a_y <= a_z). An
//! [`Orientation`] says which object axis points up; an [`Approach`] says along
//! which object axis the gripper travels towards the object.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::error::GripperError;

/// One of the three object axes (and so one of the three extents a_x, a_y, a_z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    /// The object's x axis: the smallest extent, a_x.
    X,
    /// The object's y axis: the middle extent, a_y.
    Y,
    /// The object's z axis: the largest extent, a_z.
    Z,
}

impl Axis {
    /// All three axes in order x, y, z.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// Index 0, 1, 2 for x, y, z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The unit vector of this axis in its own frame.
    pub fn unit(self) -> Unit<Vector3<f64>> {
        match self {
            Axis::X => Vector3::x_axis(),
            Axis::Y => Vector3::y_axis(),
            Axis::Z => Vector3::z_axis(),
        }
    }

    /// Lower-case letter, `"x"`, `"y"` or `"z"`.
    pub fn letter(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }

    /// The name of the extent along this axis, `"a_x"`, `"a_y"` or `"a_z"`, as
    /// used for selection-map attributes and CSV columns.
    pub fn extent_name(self) -> &'static str {
        match self {
            Axis::X => "a_x",
            Axis::Y => "a_y",
            Axis::Z => "a_z",
        }
    }

    /// The two other axes, in increasing order.
    pub fn others(self) -> [Axis; 2] {
        match self {
            Axis::X => [Axis::Y, Axis::Z],
            Axis::Y => [Axis::X, Axis::Z],
            Axis::Z => [Axis::X, Axis::Y],
        }
    }
}

/// Which object axis points up (world +z) while the object rests on the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Orientation {
    /// Object x axis up: the object lies flat on its largest face.
    XUp,
    /// Object y axis up.
    YUp,
    /// Object z axis up: the object stands on its smallest face (the paper's
    /// fig. 9 case).
    ZUp,
}

impl Orientation {
    /// All orientations.
    pub const ALL: [Orientation; 3] = [Orientation::XUp, Orientation::YUp, Orientation::ZUp];

    /// The object axis that points up.
    pub fn up_axis(self) -> Axis {
        match self {
            Orientation::XUp => Axis::X,
            Orientation::YUp => Axis::Y,
            Orientation::ZUp => Axis::Z,
        }
    }

    /// The rotation taking object-frame vectors to the world frame.
    ///
    /// Chosen as the single right-handed quarter turn that brings the up axis to
    /// world +z (identity for z-up), so the frames are fixed and reproducible; the
    /// object's yaw on the table does not matter to the model, whose grasps are
    /// planned in the object frame.
    pub fn world_from_object(self) -> Rotation3<f64> {
        // Written out exactly (entries 0 and +-1) rather than from angles, so
        // the frames carry no rounding and cost no trigonometry.
        let m = match self {
            // x -> +z: quarter turn about world y, negative sense.
            Orientation::XUp => Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0),
            // y -> +z: quarter turn about world x, positive sense.
            Orientation::YUp => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
            Orientation::ZUp => Matrix3::identity(),
        };
        Rotation3::from_matrix_unchecked(m)
    }

    /// Name as used in selection maps, e.g. `"z_up"`.
    pub fn name(self) -> &'static str {
        match self {
            Orientation::XUp => "x_up",
            Orientation::YUp => "y_up",
            Orientation::ZUp => "z_up",
        }
    }
}

impl fmt::Display for Orientation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Orientation {
    type Err = GripperError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Orientation::ALL
            .into_iter()
            .find(|o| o.name() == s)
            .ok_or_else(|| GripperError::UnknownName {
                kind: "orientation",
                given: s.to_owned(),
                expected: "x_up, y_up, z_up",
            })
    }
}

/// The object axis along which the gripper approaches the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Approach {
    /// Along the object's x axis.
    X,
    /// Along the object's y axis.
    Y,
    /// Along the object's z axis.
    Z,
}

impl Approach {
    /// All approaches.
    pub const ALL: [Approach; 3] = [Approach::X, Approach::Y, Approach::Z];

    /// The object axis the gripper travels along.
    pub fn axis(self) -> Axis {
        match self {
            Approach::X => Axis::X,
            Approach::Y => Axis::Y,
            Approach::Z => Axis::Z,
        }
    }

    /// Name as used in selection maps, e.g. `"z"`.
    pub fn name(self) -> &'static str {
        self.axis().letter()
    }

    /// The direction in which the gripper moves, in the world frame, when the
    /// object rests in `orientation`.
    ///
    /// The gripper always comes from the side of the object that faces away from
    /// the table: along the up axis that is straight down (a top grasp); along a
    /// horizontal axis it moves towards the object's centre along the negative
    /// sense of that axis. An approach from below would go through the table, so
    /// the model never produces one.
    pub fn world_direction(self, orientation: Orientation) -> Unit<Vector3<f64>> {
        let world_from_object = orientation.world_from_object();
        let along = world_from_object * self.axis().unit();
        if is_vertical(&along) {
            -Vector3::z_axis()
        } else {
            -along
        }
    }
}

impl fmt::Display for Approach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Approach {
    type Err = GripperError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Approach::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| GripperError::UnknownName {
                kind: "approach",
                given: s.to_owned(),
                expected: "x, y, z",
            })
    }
}

/// True when a world-frame unit vector is (anti)parallel to world z.
///
/// The frames here are exact quarter turns, so components are 0 or +-1 up to
/// rounding; 0.5 separates them robustly.
pub(crate) fn is_vertical(world_vector: &Vector3<f64>) -> bool {
    world_vector.z.abs() > 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_axis_maps_to_world_up() {
        for o in Orientation::ALL {
            let up = o.world_from_object() * o.up_axis().unit();
            assert!((up.into_inner() - Vector3::z()).norm() < 1e-12, "{o}");
        }
    }

    #[test]
    fn frames_are_the_stated_quarter_turns() {
        use std::f64::consts::FRAC_PI_2;
        let expected = [
            (
                Orientation::XUp,
                Rotation3::from_axis_angle(&Vector3::y_axis(), -FRAC_PI_2),
            ),
            (
                Orientation::YUp,
                Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
            ),
            (Orientation::ZUp, Rotation3::identity()),
        ];
        for (o, r) in expected {
            assert!(
                (o.world_from_object().matrix() - r.matrix()).norm() < 1e-12,
                "{o}"
            );
        }
    }

    #[test]
    fn frames_are_proper_rotations() {
        for o in Orientation::ALL {
            let r = o.world_from_object();
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12, "{o}");
            assert!(
                (r.matrix() * r.matrix().transpose() - Matrix3::identity()).norm() < 1e-12,
                "{o}"
            );
        }
    }

    #[test]
    fn approach_never_comes_from_below() {
        for o in Orientation::ALL {
            for a in Approach::ALL {
                let d = a.world_direction(o);
                assert!(d.z <= 1e-12, "{o}/{a} moves upwards: {d:?}");
                let top = a.axis() == o.up_axis();
                assert_eq!(top, (d.z + 1.0).abs() < 1e-12, "{o}/{a}");
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for o in Orientation::ALL {
            assert_eq!(o.name().parse::<Orientation>(), Ok(o));
        }
        for a in Approach::ALL {
            assert_eq!(a.name().parse::<Approach>(), Ok(a));
        }
        let err = "w_up".parse::<Orientation>().unwrap_err();
        assert!(err.to_string().contains("w_up"), "{err}");
        assert!("q".parse::<Approach>().is_err());
    }
}
