//! A regular grid of booleans over a 2-D box: a predicate sampled at cell
//! centres, from which maps are shaded and boundaries traced.

use std::ops::Range;

use thiserror::Error;

/// Grid dimensions or ranges that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GridError {
    /// Fewer than one cell along an axis.
    #[error("a grid needs at least 1 x 1 cells, got {nx} x {ny}")]
    NoCells {
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// An axis range that is empty or not finite.
    #[error("grid {axis} range must be finite with start < end, got {start}..{end}")]
    BadRange {
        /// "x" or "y".
        axis: &'static str,
        /// Start of the range.
        start: f64,
        /// End of the range.
        end: f64,
    },
}

/// `nx * ny` boolean cells covering `x_range` x `y_range`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    nx: usize,
    ny: usize,
    x_range: Range<f64>,
    y_range: Range<f64>,
    cells: Vec<bool>,
}

impl Grid {
    /// Samples `f(x, y)` at every cell centre. `f` may fail; its first error is
    /// returned.
    pub fn try_sample<E, F>(
        nx: usize,
        ny: usize,
        x_range: Range<f64>,
        y_range: Range<f64>,
        mut f: F,
    ) -> Result<Self, E>
    where
        F: FnMut(f64, f64) -> Result<bool, E>,
        E: From<GridError>,
    {
        if nx == 0 || ny == 0 {
            return Err(GridError::NoCells { nx, ny }.into());
        }
        for (axis, r) in [("x", &x_range), ("y", &y_range)] {
            if !(r.start.is_finite() && r.end.is_finite() && r.start < r.end) {
                return Err(GridError::BadRange {
                    axis,
                    start: r.start,
                    end: r.end,
                }
                .into());
            }
        }
        let mut grid = Grid {
            nx,
            ny,
            x_range,
            y_range,
            cells: Vec::with_capacity(nx * ny),
        };
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = grid.centre(i, j);
                grid.cells.push(f(x, y)?);
            }
        }
        Ok(grid)
    }

    /// Samples an infallible predicate.
    pub fn sample(
        nx: usize,
        ny: usize,
        x_range: Range<f64>,
        y_range: Range<f64>,
        mut f: impl FnMut(f64, f64) -> bool,
    ) -> Result<Self, GridError> {
        Grid::try_sample(nx, ny, x_range, y_range, |x, y| Ok(f(x, y)))
    }

    /// Cells along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Cells along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// The x range covered.
    pub fn x_range(&self) -> Range<f64> {
        self.x_range.clone()
    }

    /// The y range covered.
    pub fn y_range(&self) -> Range<f64> {
        self.y_range.clone()
    }

    /// Width and height of one cell.
    pub fn cell_size(&self) -> (f64, f64) {
        (
            (self.x_range.end - self.x_range.start) / self.nx as f64,
            (self.y_range.end - self.y_range.start) / self.ny as f64,
        )
    }

    /// Corner of cell `(i, j)` with the smallest coordinates.
    pub fn corner(&self, i: usize, j: usize) -> (f64, f64) {
        let (dx, dy) = self.cell_size();
        (
            self.x_range.start + i as f64 * dx,
            self.y_range.start + j as f64 * dy,
        )
    }

    /// Centre of cell `(i, j)`.
    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        let (x, y) = self.corner(i, j);
        let (dx, dy) = self.cell_size();
        (x + 0.5 * dx, y + 0.5 * dy)
    }

    /// The value of cell `(i, j)`; `false` outside the grid.
    pub fn get(&self, i: usize, j: usize) -> bool {
        i < self.nx && j < self.ny && self.cells[j * self.nx + i]
    }

    /// Fraction of cells that are true.
    pub fn true_fraction(&self) -> f64 {
        self.cells.iter().filter(|&&c| c).count() as f64 / self.cells.len() as f64
    }

    /// The boundary between true and false cells as axis-parallel segments
    /// `((x0, y0), (x1, y1))`, with collinear neighbouring pieces merged.
    /// Only interior cell edges count: the grid's border is not a boundary.
    pub fn boundary_segments(&self) -> Vec<((f64, f64), (f64, f64))> {
        let mut out = Vec::new();
        // Vertical edges: between columns i and i + 1, run along j.
        for i in 0..self.nx.saturating_sub(1) {
            let x = self.corner(i + 1, 0).0;
            let differs = |j: usize| self.get(i, j) != self.get(i + 1, j);
            for (j0, j1) in runs(self.ny, differs) {
                out.push(((x, self.corner(0, j0).1), (x, self.corner(0, j1).1)));
            }
        }
        // Horizontal edges: between rows j and j + 1, run along i.
        for j in 0..self.ny.saturating_sub(1) {
            let y = self.corner(0, j + 1).1;
            let differs = |i: usize| self.get(i, j) != self.get(i, j + 1);
            for (i0, i1) in runs(self.nx, differs) {
                out.push(((self.corner(i0, 0).0, y), (self.corner(i1, 0).0, y)));
            }
        }
        out
    }
}

/// Maximal runs `[start, end)` of indices in `0..n` where `pred` holds.
fn runs(n: usize, pred: impl Fn(usize) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..=n {
        let on = k < n && pred(k);
        match (start, on) {
            (None, true) => start = Some(k),
            (Some(s), false) => {
                out.push((s, k));
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_grids() {
        assert!(Grid::sample(0, 3, 0.0..1.0, 0.0..1.0, |_, _| true).is_err());
        assert!(Grid::sample(3, 3, 1.0..1.0, 0.0..1.0, |_, _| true).is_err());
        let err = Grid::sample(3, 3, 0.0..1.0, 0.0..f64::NAN, |_, _| true).unwrap_err();
        assert!(err.to_string().contains("y range"), "{err}");
    }

    #[test]
    fn strip_boundary_is_one_vertical_line() {
        // True for x < 0.38 on a 100 x 50 grid over [0, 1]^2: one vertical run at
        // the first cell edge past 0.38.
        let g = Grid::sample(100, 50, 0.0..1.0, 0.0..1.0, |x, _| x < 0.38).unwrap();
        let segs = g.boundary_segments();
        assert_eq!(segs.len(), 1, "{segs:?}");
        let ((x0, y0), (x1, y1)) = segs[0];
        assert!((x0 - 0.38).abs() < 1e-9 && x0 == x1, "{segs:?}");
        assert!(y0.abs() < 1e-12 && (y1 - 1.0).abs() < 1e-12);
        assert!((g.true_fraction() - 0.38).abs() < 1e-12);
    }

    #[test]
    fn square_boundary_has_four_sides() {
        let g = Grid::sample(10, 10, 0.0..10.0, 0.0..10.0, |x, y| {
            (2.0..5.0).contains(&x) && (3.0..7.0).contains(&y)
        })
        .unwrap();
        assert_eq!(g.boundary_segments().len(), 4);
        assert!(!g.get(10, 0));
    }
}
