//! The gripper's geometry from its URDF: the finger joints' limits give the
//! jaw opening, so a different gripper is a different file, not new code.
//!
//! As rerun's URDF loader does, the parsed robot is checked into an internal
//! type before use: exactly the two named prismatic finger joints, with
//! finite limits, equal travel, both hanging off the same palm link.

use std::path::{Path, PathBuf};

use urdf_rs::{JointType, Robot};

use crate::gripper::{GripperGeometry, ParallelJawGripper};

/// Names of the finger joints the model expects.
pub const FINGER_JOINTS: [&str; 2] = ["left_finger_joint", "right_finger_joint"];

/// A URDF that does not describe a usable parallel-jaw gripper.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read or parsed.
    #[error("cannot load URDF {path}: {why}")]
    Load {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        why: String,
    },
    /// A finger joint is missing.
    #[error("URDF {path}: no joint named '{joint}' (expected prismatic joints {FINGER_JOINTS:?})")]
    MissingJoint {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: &'static str,
    },
    /// A finger joint is not prismatic.
    #[error("URDF {path}: joint '{joint}' must be prismatic")]
    NotPrismatic {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: &'static str,
    },
    /// A finger joint has unusable limits.
    #[error("URDF {path}: joint '{joint}' limits [{lower}, {upper}] m must be finite with upper > lower")]
    BadLimits {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: &'static str,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The two fingers travel different distances, or hang off different links.
    #[error("URDF {path}: {why}")]
    Asymmetric {
        /// The file.
        path: PathBuf,
        /// What differs.
        why: String,
    },
    /// The geometry was rejected by the gripper model.
    #[error("URDF {path}: {why}")]
    Model {
        /// The file.
        path: PathBuf,
        /// The model's message.
        why: String,
    },
}

/// The gripper the URDF at `path` describes.
pub fn load_gripper(path: &Path) -> Result<ParallelJawGripper, UrdfError> {
    let robot = urdf_rs::read_file(path).map_err(|e| UrdfError::Load {
        path: path.to_owned(),
        why: e.to_string(),
    })?;
    gripper_from_robot(&robot, path)
}

/// The gripper a parsed URDF describes; `path` is used in messages only.
pub fn gripper_from_robot(robot: &Robot, path: &Path) -> Result<ParallelJawGripper, UrdfError> {
    let p = || path.to_owned();
    let mut travel = [0.0; 2];
    let mut parents = [""; 2];
    for (i, name) in FINGER_JOINTS.into_iter().enumerate() {
        let joint = robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or(UrdfError::MissingJoint {
                path: p(),
                joint: name,
            })?;
        if !matches!(joint.joint_type, JointType::Prismatic) {
            return Err(UrdfError::NotPrismatic {
                path: p(),
                joint: name,
            });
        }
        let (lower, upper) = (joint.limit.lower, joint.limit.upper);
        if !(lower.is_finite() && upper.is_finite() && upper > lower) {
            return Err(UrdfError::BadLimits {
                path: p(),
                joint: name,
                lower,
                upper,
            });
        }
        travel[i] = upper - lower;
        parents[i] = joint.parent.link.as_str();
    }
    if parents[0] != parents[1] {
        return Err(UrdfError::Asymmetric {
            path: p(),
            why: format!(
                "finger joints hang off different links ({} and {})",
                parents[0], parents[1]
            ),
        });
    }
    if (travel[0] - travel[1]).abs() > 1e-9 {
        return Err(UrdfError::Asymmetric {
            path: p(),
            why: format!("finger travels differ: {} m and {} m", travel[0], travel[1]),
        });
    }
    ParallelJawGripper::new(GripperGeometry::from_symmetric_finger_travel(travel[0])).map_err(|e| {
        UrdfError::Model {
            path: p(),
            why: e.to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/parallel_jaw_gripper.urdf")
    }

    #[test]
    fn shipped_urdf_gives_the_papers_38_mm_opening() {
        let g = load_gripper(&shipped()).unwrap();
        assert!((g.jaw_opening_m() - 0.038).abs() < 1e-12, "{}", g.jaw_opening_m());
    }

    #[test]
    fn limits_drive_the_opening_and_bad_files_are_explained() {
        let text = std::fs::read_to_string(shipped()).unwrap();
        let wide = text.replace("upper=\"0.019\"", "upper=\"0.025\"");
        let robot = urdf_rs::read_from_string(&wide).unwrap();
        let g = gripper_from_robot(&robot, Path::new("wide.urdf")).unwrap();
        assert!((g.jaw_opening_m() - 0.050).abs() < 1e-12);

        let lopsided = text.replacen("upper=\"0.019\"", "upper=\"0.02\"", 1);
        let robot = urdf_rs::read_from_string(&lopsided).unwrap();
        let err = gripper_from_robot(&robot, Path::new("l.urdf")).unwrap_err();
        assert!(err.to_string().contains("differ"), "{err}");

        let fixed = text.replacen("type=\"prismatic\"", "type=\"fixed\"", 1);
        let robot = urdf_rs::read_from_string(&fixed).unwrap();
        assert!(matches!(
            gripper_from_robot(&robot, Path::new("f.urdf")),
            Err(UrdfError::NotPrismatic { .. })
        ));

        let err = load_gripper(Path::new("/no/such.urdf")).unwrap_err();
        assert!(err.to_string().contains("/no/such.urdf"));
    }
}
