//! Errors of the gripper model.

use thiserror::Error;

/// A gripper-model parameter or input out of its valid range.
///
/// Every message names the quantity, the value given and what was expected, so a
/// caller (CLI, ROS node reading URDF limits) can report it once and stop.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GripperError {
    /// A length that must be finite and strictly positive was not.
    #[error("{name} must be a finite length > 0 m, got {value} m")]
    NonPositiveLength {
        /// Which quantity.
        name: &'static str,
        /// The value given, in meters.
        value: f64,
    },
    /// A length that must be finite and non-negative was not.
    #[error("{name} must be a finite length >= 0 m, got {value} m")]
    NegativeLength {
        /// Which quantity.
        name: &'static str,
        /// The value given, in meters.
        value: f64,
    },
    /// Object extents must satisfy the canonical order a_x <= a_y <= a_z.
    #[error("object extents must satisfy a_x <= a_y <= a_z, got a_x = {a_x} m, a_y = {a_y} m, a_z = {a_z} m")]
    UnsortedExtents {
        /// Extent along the object's x axis, in meters.
        a_x: f64,
        /// Extent along the object's y axis, in meters.
        a_y: f64,
        /// Extent along the object's z axis, in meters.
        a_z: f64,
    },
    /// A sampling range with its lower bound above its upper bound.
    #[error("{name}: lower bound {min} m must not exceed upper bound {max} m")]
    EmptyRange {
        /// Which range.
        name: &'static str,
        /// Lower bound, in meters.
        min: f64,
        /// Upper bound, in meters.
        max: f64,
    },
    /// A probability outside [0, 1] (or NaN).
    #[error("{name} must be a probability in [0, 1], got {value}")]
    InvalidProbability {
        /// Which probability.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A finger that would travel past the other finger's open position.
    #[error(
        "finger_travel_m = {travel} m must not exceed jaw_opening_m = {opening} m \
         (a finger cannot pass the other's open position)"
    )]
    TravelExceedsOpening {
        /// Finger travel given, in meters.
        travel: f64,
        /// Jaw opening given, in meters.
        opening: f64,
    },
    /// A name that is not one of the known orientations or approaches.
    #[error("unknown {kind} {given:?}; expected one of {expected}")]
    UnknownName {
        /// "orientation" or "approach".
        kind: &'static str,
        /// The name given.
        given: String,
        /// The accepted names.
        expected: &'static str,
    },
}

/// Checks that `value` is a finite, strictly positive length.
pub(crate) fn positive_length(name: &'static str, value: f64) -> Result<f64, GripperError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GripperError::NonPositiveLength { name, value })
    }
}

/// Checks that `value` is a finite, non-negative length.
pub(crate) fn non_negative_length(name: &'static str, value: f64) -> Result<f64, GripperError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(GripperError::NegativeLength { name, value })
    }
}

/// Checks that `value` is a probability in [0, 1].
pub(crate) fn probability(name: &'static str, value: f64) -> Result<f64, GripperError> {
    if (0.0..=1.0).contains(&value) {
        Ok(value)
    } else {
        Err(GripperError::InvalidProbability { name, value })
    }
}
