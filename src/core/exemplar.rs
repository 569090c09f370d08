//! Exemplars (stored trials) and the training set a DARLING tree is built from.

use super::error::CoreError;

/// One stored trial: where it lies in attribute space, its outcome and weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exemplar<'a> {
    /// Insertion sequence number, unique within a store and never reused.
    pub id: u64,
    /// Attribute values (meters for object extents).
    pub location: &'a [f64],
    /// Whether the trial succeeded.
    pub success: bool,
    /// Forgetting weight w of eq. 3, in [θ, 1].
    pub weight: f64,
}

/// Locations and outcomes of a set of exemplars, detached from the store.
///
/// A tree is built from a `TrainingSet` rather than from the store itself so
/// that an adapter can snapshot the store, build on another thread, and keep
/// observing meanwhile (the paper's interleaved schedule, §4).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainingSet {
    dims: usize,
    locations: Vec<f64>,
    successes: Vec<bool>,
    /// The part stored since the store's change alarm was raised, if any.
    since_change: Option<Box<TrainingSet>>,
}

impl TrainingSet {
    /// An empty set over `dims` attributes.
    pub fn new(dims: usize) -> Self {
        Self {
            dims,
            locations: Vec::new(),
            successes: Vec::new(),
            since_change: None,
        }
    }

    /// An empty set with room for `n` exemplars.
    pub fn with_capacity(dims: usize, n: usize) -> Self {
        Self {
            dims,
            locations: Vec::with_capacity(n * dims),
            successes: Vec::with_capacity(n),
            since_change: None,
        }
    }

    /// Adds an exemplar after checking its length and finiteness.
    pub fn push(&mut self, location: &[f64], success: bool) -> Result<(), CoreError> {
        check_point(location, self.dims)?;
        self.push_unchecked(location, success);
        Ok(())
    }

    /// Adds an exemplar already checked by its source (the store).
    pub(crate) fn push_unchecked(&mut self, location: &[f64], success: bool) {
        self.locations.extend_from_slice(location);
        self.successes.push(success);
    }

    /// The exemplars of this set stored since the store's change alarm
    /// (the improved variant's) was raised, while older ones remain: the
    /// improved tree lets them answer where they cover a query.
    pub fn since_change(&self) -> Option<&TrainingSet> {
        self.since_change.as_deref()
    }

    /// Marks `since` (a subset of this set over the same attributes) as the
    /// evidence since a change.
    pub fn set_since_change(&mut self, since: TrainingSet) {
        debug_assert_eq!(since.dims, self.dims);
        self.since_change = Some(Box::new(since));
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Number of exemplars.
    pub fn len(&self) -> usize {
        self.successes.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.successes.is_empty()
    }

    /// Location of exemplar `i`.
    pub fn location(&self, i: usize) -> &[f64] {
        &self.locations[i * self.dims..(i + 1) * self.dims]
    }

    /// Outcome of exemplar `i`.
    pub fn success(&self, i: usize) -> bool {
        self.successes[i]
    }

    /// Coordinate `d` of exemplar `i`.
    pub(crate) fn coordinate(&self, i: usize, d: usize) -> f64 {
        self.locations[i * self.dims + d]
    }
}

/// Largest attribute magnitude a point may have.
///
/// Forgetting compares squared distances; two coordinates up to this far
/// apart square to at most 4e300, so a sum over any practical number of
/// attributes stays finite. Beyond it the distances overflow to infinity
/// and eq. 4's ratio d²ₖ/d²ₘ becomes ∞/∞ = NaN, a weight that is never
/// deleted.
pub const MAX_ABS_ATTRIBUTE: f64 = 1e150;

/// Checks that a point has `dims` finite attributes of magnitude at most
/// [`MAX_ABS_ATTRIBUTE`].
pub fn check_point(point: &[f64], dims: usize) -> Result<(), CoreError> {
    if point.len() != dims {
        return Err(CoreError::WrongLength {
            expected: dims,
            got: point.len(),
        });
    }
    for (index, &value) in point.iter().enumerate() {
        if !value.is_finite() {
            return Err(CoreError::NotFinite { index, value });
        }
        if value.abs() > MAX_ABS_ATTRIBUTE {
            return Err(CoreError::TooLarge { index, value });
        }
    }
    Ok(())
}
