//! Axis-aligned regions of attribute space.

/// The box of a tree node, borrowed from the tree.
///
/// Regions are half-open, `lower ≤ x < upper`, matching the rule that a query
/// goes left (or to the lower half) iff its coordinate is below the split;
/// the root's upper faces are closed so that the largest stored point has a
/// region too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region<'a> {
    /// Lower corner.
    pub lower: &'a [f64],
    /// Upper corner.
    pub upper: &'a [f64],
}

impl Region<'_> {
    /// Whether `point` lies in the closed box (used for coverage checks).
    pub fn contains_closed(&self, point: &[f64]) -> bool {
        point
            .iter()
            .zip(self.lower.iter().zip(self.upper))
            .all(|(x, (lo, hi))| lo <= x && x <= hi)
    }

    /// Volume of the box (0 for a degenerate box).
    pub fn volume(&self) -> f64 {
        self.lower
            .iter()
            .zip(self.upper)
            .map(|(lo, hi)| hi - lo)
            .product()
    }
}
