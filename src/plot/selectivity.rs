//! Selectivity maps (figs. 10, 11): where a selection map predicts success,
//! with the true boundary and the stored exemplars on top.

use std::path::Path;

use plotters::prelude::*;

use super::error::PlotError;
use super::font::{FAMILY, ensure_registered};
use super::grid::Grid;

/// Meters to the millimeters the axes are drawn in.
const MM_PER_M: f64 = 1000.0;

/// Predicted infeasible, as in the paper's maps.
const INFEASIBLE: RGBColor = RGBColor(178, 178, 178);
/// True concept boundary.
const TRUTH: RGBColor = RGBColor(0, 90, 200);
/// Tint over the part of the map where no object can lie.
const NO_OBJECTS: RGBAColor = RGBAColor(255, 255, 255, 0.7);
/// A stored failure.
const FAILURE: RGBColor = RGBColor(205, 70, 0);

/// One stored exemplar, in meters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPoint {
    /// First attribute (horizontal axis), meters.
    pub x_m: f64,
    /// Second attribute (vertical axis), meters.
    pub y_m: f64,
    /// Its outcome.
    pub success: bool,
}

/// Everything one selectivity map shows. Grids and points are in meters over
/// object extents; the axes are drawn in millimeters.
#[derive(Debug, Clone, Copy)]
pub struct SelectivityMapPlot<'a> {
    /// Title, e.g. naming the selection map and the trial number.
    pub title: &'a str,
    /// Horizontal axis name, e.g. `"a_x"` (" (mm)" is appended).
    pub x_name: &'a str,
    /// Vertical axis name, e.g. `"a_y"`.
    pub y_name: &'a str,
    /// Predicted feasibility (white where true, grey where false).
    pub predicted: &'a Grid,
    /// Legend entries of the white and the grey fill, e.g. `["predicted
    /// feasible", "predicted infeasible"]`.
    pub fill_labels: [&'a str; 2],
    /// Ground truth; its true/false boundary is drawn as a line. Must cover
    /// the same box as `predicted`.
    pub truth: &'a Grid,
    /// Stored exemplars, drawn as dots (filled: success, open: failure).
    pub exemplars: &'a [MapPoint],
    /// The map's attributes are ordered (x <= y, as a_x <= a_y): draw the line
    /// x = y, pale out the triangle below it where no object can lie, and draw
    /// the true boundary only above it.
    pub ordered: bool,
}

/// Draws `plot` to a PNG at `path`.
pub fn draw_selectivity_map(path: &Path, plot: &SelectivityMapPlot<'_>) -> Result<(), PlotError> {
    ensure_registered()?;
    let (p, t) = (plot.predicted, plot.truth);
    if p.x_range() != t.x_range() || p.y_range() != t.y_range() {
        return Err(PlotError::InvalidData {
            path: path.to_owned(),
            reason: format!(
                "predicted grid covers {:?} x {:?} but truth covers {:?} x {:?}",
                p.x_range(),
                p.y_range(),
                t.x_range(),
                t.y_range()
            ),
        });
    }
    draw(path, plot).map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })
}

fn draw(path: &Path, plot: &SelectivityMapPlot<'_>) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let grid = plot.predicted;
    let xr = grid.x_range();
    let yr = grid.y_range();
    let x_mm = xr.start * MM_PER_M..xr.end * MM_PER_M;
    let y_mm = yr.start * MM_PER_M..yr.end * MM_PER_M;

    let root = BitMapBackend::new(path, (760, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(plot.title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(65)
        .build_cartesian_2d(x_mm.clone(), y_mm.clone())
        .map_err(err)?;

    // Predicted map: merge each row into runs of equal cells, so a 200 x 200
    // grid costs a few hundred rectangles instead of 40,000.
    let (dx, dy) = grid.cell_size();
    let mut cells = Vec::new();
    for j in 0..grid.ny() {
        let mut i = 0;
        while i < grid.nx() {
            let value = grid.get(i, j);
            let start = i;
            while i < grid.nx() && grid.get(i, j) == value {
                i += 1;
            }
            let (x0, y0) = grid.corner(start, j);
            let x1 = x0 + (i - start) as f64 * dx;
            let colour = if value { WHITE } else { INFEASIBLE };
            cells.push(Rectangle::new(
                [
                    (x0 * MM_PER_M, y0 * MM_PER_M),
                    (x1 * MM_PER_M, (y0 + dy) * MM_PER_M),
                ],
                colour.filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(err)?;
    // Legend-only entries for the two fills.
    chart
        .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
        .map_err(err)?
        .label(plot.fill_labels[0])
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], BLACK.stroke_width(1)));
    chart
        .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
        .map_err(err)?
        .label(plot.fill_labels[1])
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], INFEASIBLE.filled()));

    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} (mm)", plot.x_name))
        .y_desc(format!("{} (mm)", plot.y_name))
        .axis_desc_style((FAMILY, 20))
        .label_style((FAMILY, 16))
        .x_labels(9)
        .y_labels(9)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(err)?;

    if plot.ordered {
        let lo = x_mm.start.max(y_mm.start);
        let hi = x_mm.end.min(y_mm.end);
        chart
            .draw_series(std::iter::once(Polygon::new(
                vec![
                    (lo, lo),
                    (hi, hi),
                    (x_mm.end, y_mm.start),
                    (x_mm.start.max(y_mm.start), y_mm.start),
                ],
                NO_OBJECTS.filled(),
            )))
            .map_err(err)?
            .label(format!("no objects ({} > {})", plot.x_name, plot.y_name))
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], RGBColor(232, 232, 232).filled()));
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, lo), (hi, hi)],
                6,
                5,
                BLACK.stroke_width(1),
            ))
            .map_err(err)?
            .label(format!("{} = {}", plot.x_name, plot.y_name))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(1)));
    }

    let mut first = true;
    let segments = plot.truth.boundary_segments().into_iter();
    let segments: Vec<_> = if plot.ordered {
        segments.filter_map(clip_above_diagonal).collect()
    } else {
        segments.collect()
    };
    for ((x0, y0), (x1, y1)) in segments {
        let series = chart
            .draw_series(LineSeries::new(
                [(x0 * MM_PER_M, y0 * MM_PER_M), (x1 * MM_PER_M, y1 * MM_PER_M)],
                TRUTH.stroke_width(3),
            ))
            .map_err(err)?;
        if first {
            series
                .label("true boundary")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], TRUTH.stroke_width(3)));
            first = false;
        }
    }

    let to_mm = |p: &MapPoint| (p.x_m * MM_PER_M, p.y_m * MM_PER_M);
    let inside = |p: &&MapPoint| {
        let (x, y) = to_mm(p);
        x_mm.contains(&x) && y_mm.contains(&y)
    };
    // Legend entries for exemplars only when there are any (true maps have none).
    if !plot.exemplars.is_empty() {
        chart
            .draw_series(
                plot.exemplars
                    .iter()
                    .filter(inside)
                    .filter(|p| !p.success)
                    .map(|p| Circle::new(to_mm(p), 3, FAILURE.stroke_width(1))),
            )
            .map_err(err)?
            .label("stored failure")
            .legend(|(x, y)| Circle::new((x + 8, y), 3, FAILURE.stroke_width(1)));
        chart
            .draw_series(
                plot.exemplars
                    .iter()
                    .filter(inside)
                    .filter(|p| p.success)
                    .map(|p| Circle::new(to_mm(p), 2, BLACK.filled())),
            )
            .map_err(err)?
            .label("stored success")
            .legend(|(x, y)| Circle::new((x + 8, y), 2, BLACK.filled()));
    }

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.92))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The part of an axis-parallel segment on or above the line x = y, if any.
type Segment = ((f64, f64), (f64, f64));
fn clip_above_diagonal(((x0, y0), (x1, y1)): Segment) -> Option<Segment> {
    if x0 == x1 {
        // Vertical: keep y >= x.
        let (lo, hi) = (y0.min(y1).max(x0), y0.max(y1));
        (lo < hi).then_some(((x0, lo), (x0, hi)))
    } else {
        // Horizontal: keep x <= y.
        let (lo, hi) = (x0.min(x1), x0.max(x1).min(y0));
        (lo < hi).then_some(((lo, y0), (hi, y0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_upper_left() {
        assert_eq!(
            clip_above_diagonal(((0.3, 0.0), (0.3, 1.0))),
            Some(((0.3, 0.3), (0.3, 1.0)))
        );
        assert_eq!(
            clip_above_diagonal(((0.0, 0.5), (1.0, 0.5))),
            Some(((0.0, 0.5), (0.5, 0.5)))
        );
        assert_eq!(clip_above_diagonal(((0.6, 0.0), (0.6, 0.5))), None);
        assert_eq!(clip_above_diagonal(((0.6, 0.5), (1.0, 0.5))), None);
    }

    #[test]
    fn draws_a_png_and_reports_bad_paths() {
        let dir = tempfile::tempdir().unwrap();
        let pred = Grid::sample(20, 20, 0.0..0.08, 0.0..0.08, |x, _| x < 0.038).unwrap();
        let truth = Grid::sample(40, 40, 0.0..0.08, 0.0..0.08, |x, _| x <= 0.038).unwrap();
        let points = [
            MapPoint {
                x_m: 0.01,
                y_m: 0.02,
                success: true,
            },
            MapPoint {
                x_m: 0.05,
                y_m: 0.06,
                success: false,
            },
        ];
        let plot = SelectivityMapPlot {
            title: "test map",
            x_name: "a_x",
            y_name: "a_y",
            predicted: &pred,
            fill_labels: ["predicted feasible", "predicted infeasible"],
            truth: &truth,
            exemplars: &points,
            ordered: true,
        };
        let path = dir.path().join("map.png");
        draw_selectivity_map(&path, &plot).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let bad = dir.path().join("missing").join("map.png");
        let err = draw_selectivity_map(&bad, &plot).unwrap_err();
        assert!(err.to_string().contains("missing"), "{err}");
        let other = Grid::sample(4, 4, 0.0..1.0, 0.0..1.0, |_, _| true).unwrap();
        let mismatched = SelectivityMapPlot {
            truth: &other,
            ..plot
        };
        assert!(matches!(
            draw_selectivity_map(&path, &mismatched),
            Err(PlotError::InvalidData { .. })
        ));
    }
}
