//! The learning curve (fig. 12): error against trials, with the store size on
//! a second axis and the fault marked.

use std::path::Path;

use plotters::prelude::*;

use super::error::PlotError;
use super::font::{FAMILY, ensure_registered};

/// Store size line.
const STORE: RGBColor = RGBColor(0, 130, 70);
/// Fault marker.
const FAULT: RGBColor = RGBColor(200, 30, 30);

/// Everything the learning-curve figure shows.
#[derive(Debug, Clone, Copy)]
pub struct LearningCurvePlot<'a> {
    /// Title.
    pub title: &'a str,
    /// `(trial, error)` pairs, trials increasing, errors in [0, 1].
    pub error: &'a [(f64, f64)],
    /// `(trial, exemplars stored)` pairs for the right-hand axis; empty to omit.
    pub store_size: &'a [(f64, f64)],
    /// Trial after which the fault occurs, drawn as a vertical line.
    pub fault_at: Option<f64>,
    /// Label of the fault line, e.g. "finger jams".
    pub fault_label: &'a str,
}

/// Draws `plot` to a PNG at `path`.
pub fn draw_learning_curve(path: &Path, plot: &LearningCurvePlot<'_>) -> Result<(), PlotError> {
    ensure_registered()?;
    let invalid = |reason: String| PlotError::InvalidData {
        path: path.to_owned(),
        reason,
    };
    if plot.error.is_empty() {
        return Err(invalid("the learning curve has no points".into()));
    }
    if let Some(&(t, e)) = plot
        .error
        .iter()
        .chain(plot.store_size)
        .find(|(t, v)| !t.is_finite() || !v.is_finite())
    {
        return Err(invalid(format!("non-finite point ({t}, {e})")));
    }
    draw(path, plot).map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })
}

fn draw(path: &Path, plot: &LearningCurvePlot<'_>) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let t_end = plot.error.iter().map(|p| p.0).fold(1.0, f64::max);
    let e_max = plot.error.iter().map(|p| p.1).fold(0.0, f64::max);
    let e_top = ((e_max * 10.0).ceil() / 10.0).clamp(0.1, 1.0);
    let n_max = plot.store_size.iter().map(|p| p.1).fold(1.0, f64::max);
    let n_top = (n_max * 1.15 / 100.0).ceil() * 100.0;

    let root = BitMapBackend::new(path, (960, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(plot.title, (FAMILY, 24))
        .margin(18)
        .x_label_area_size(55)
        .y_label_area_size(70)
        .right_y_label_area_size(if plot.store_size.is_empty() { 0 } else { 80 })
        .build_cartesian_2d(0.0..t_end, 0.0..e_top)
        .map_err(err)?
        .set_secondary_coord(0.0..t_end, 0.0..n_top);

    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.12))
        .x_desc("trial")
        .y_desc("error (fraction of query objects misclassified)")
        .axis_desc_style((FAMILY, 18))
        .label_style((FAMILY, 16))
        .y_label_formatter(&|v| format!("{v:.2}"))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(err)?;
    if !plot.store_size.is_empty() {
        chart
            .configure_secondary_axes()
            .y_desc("exemplars stored")
            .axis_desc_style((FAMILY, 18))
            .label_style((FAMILY, 16))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(err)?;
    }

    if let Some(t) = plot.fault_at {
        chart
            .draw_series(DashedLineSeries::new(
                [(t, 0.0), (t, e_top)],
                8,
                6,
                FAULT.stroke_width(2),
            ))
            .map_err(err)?
            .label(plot.fault_label)
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FAULT.stroke_width(2)));
    }
    chart
        .draw_series(LineSeries::new(plot.error.iter().copied(), BLACK.stroke_width(2)))
        .map_err(err)?
        .label("error")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    if !plot.store_size.is_empty() {
        chart
            .draw_secondary_series(LineSeries::new(
                plot.store_size.iter().copied(),
                STORE.stroke_width(2),
            ))
            .map_err(err)?
            .label("exemplars stored (right axis)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], STORE.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.92))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot<'a>(error: &'a [(f64, f64)], store: &'a [(f64, f64)]) -> LearningCurvePlot<'a> {
        LearningCurvePlot {
            title: "test curve",
            error,
            store_size: store,
            fault_at: Some(2.0),
            fault_label: "fault",
        }
    }

    #[test]
    fn draws_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curve.png");
        let error = [(0.0, 0.8), (1.0, 0.1), (2.0, 0.6), (3.0, 0.05)];
        let store = [(0.0, 0.0), (1.0, 10.0), (2.0, 12.0), (3.0, 11.0)];
        draw_learning_curve(&path, &plot(&error, &store)).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[1..4], b"PNG");
        // Without a store-size axis too.
        draw_learning_curve(&path, &plot(&error, &[])).unwrap();
    }

    #[test]
    fn rejects_bad_data() {
        let path = Path::new("unused.png");
        assert!(matches!(
            draw_learning_curve(path, &plot(&[], &[])),
            Err(PlotError::InvalidData { .. })
        ));
        let err = draw_learning_curve(path, &plot(&[(0.0, f64::NAN)], &[])).unwrap_err();
        assert!(err.to_string().contains("NaN"), "{err}");
        assert!(!path.exists());
    }
}
