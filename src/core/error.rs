//! Errors of the core. Each message states what was expected and what was given.

use thiserror::Error;

/// A learning parameter outside its valid range.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParamError {
    /// A real-valued parameter outside its range (NaN is always outside).
    #[error("{name} must be in {range}, got {value}")]
    OutOfRange {
        /// Parameter name as the user spells it (`tau`, `p_min`, ...).
        name: &'static str,
        /// The valid range, written as an interval.
        range: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// An integer parameter outside its range.
    #[error("{name} must be in {range}, got {value}")]
    CountOutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The valid range.
        range: &'static str,
        /// The rejected value.
        value: u64,
    },
    /// A variant name that is not `paper` or `improved`.
    #[error("variant must be one of paper, improved, got {value:?}")]
    UnknownVariant {
        /// The rejected name.
        value: String,
    },
    /// A name that is not one of [`crate::core::ImprovedRules::SPECS`].
    #[error("no improved-variant rule is called {name:?}")]
    UnknownRule {
        /// The rejected name.
        name: String,
    },
    /// `p_max` above `p_min` would make a region both accepted and rejected.
    #[error("p_max must not exceed p_min, got p_max = {p_max} > p_min = {p_min}")]
    ThresholdsCrossed {
        /// Acceptance threshold on the lower bound.
        p_min: f64,
        /// Rejection threshold on the upper bound.
        p_max: f64,
    },
}

/// Bad input to the learner or a selection map.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A point with the wrong number of attributes.
    #[error("expected {expected} attributes, got {got}")]
    WrongLength {
        /// Attributes the learner was built for.
        expected: usize,
        /// Attributes given.
        got: usize,
    },
    /// A NaN or infinite attribute.
    #[error("attribute {index} is not finite: {value}")]
    NotFinite {
        /// 0-based attribute index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An attribute so large that squared distances would overflow.
    #[error("attribute {index} must be at most 1e150 in magnitude, got {value:e}")]
    TooLarge {
        /// 0-based attribute index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A learner needs at least one attribute.
    #[error("a learner needs at least one attribute, got 0")]
    NoAttributes,
    /// No selection map for this orientation/approach combination.
    #[error("unknown combination: orientation {orientation:?}, approach {approach:?}")]
    UnknownCombination {
        /// Requested orientation.
        orientation: String,
        /// Requested approach.
        approach: String,
    },
    /// A selection-map specification that cannot work.
    #[error("invalid selection map {orientation:?}/{approach:?}: {reason}")]
    InvalidSpec {
        /// Orientation of the spec.
        orientation: String,
        /// Approach of the spec.
        approach: String,
        /// What is wrong with it.
        reason: String,
    },
}
