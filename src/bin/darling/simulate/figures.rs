//! The figures of `darling simulate`: learned and true selectivity maps and
//! the learning curve.

use std::path::Path;

use darling_grasp::gripper::{CurvePoint, FingerState, JamExperiment, JamExperimentConfig, SelectionMapDef};
use darling_grasp::plot::{
    Grid, LearningCurvePlot, MapPoint, SelectivityMapPlot, draw_learning_curve, draw_selectivity_map,
};

/// Extent range of the selectivity maps, meters (the paper's maps span 0..80 mm).
const MAP_RANGE_M: std::ops::Range<f64> = 0.0..0.080;
/// Cells per side of the predicted map (0.4 mm each).
const MAP_CELLS: usize = 200;
/// Cells per side of the grid the true boundary is traced on (0.2 mm each).
const TRUTH_CELLS: usize = 400;

/// Draws the learned map now, with the boundary of the current truth.
/// The true map of each finger state, traced once and shared by every figure.
pub(super) struct TruthGrids {
    healthy: Grid,
    jammed: Grid,
}

impl TruthGrids {
    /// Traces both truths of `config`'s map.
    pub(super) fn new(config: &JamExperimentConfig) -> anyhow::Result<Self> {
        Ok(TruthGrids {
            healthy: truth_grid(config, FingerState::Healthy)?,
            jammed: truth_grid(config, FingerState::Jammed)?,
        })
    }

    fn get(&self, fingers: FingerState) -> &Grid {
        match fingers {
            FingerState::Healthy => &self.healthy,
            FingerState::Jammed => &self.jammed,
        }
    }
}

pub(super) fn draw_map(path: &Path, experiment: &JamExperiment, truths: &TruthGrids) -> anyhow::Result<()> {
    let learner = experiment.learner();
    let predicted = Grid::try_sample(MAP_CELLS, MAP_CELLS, MAP_RANGE_M, MAP_RANGE_M, |x, y| {
        anyhow::Ok(learner.predict(&[x, y])?.feasible)
    })?;
    let map = experiment.config().map;
    let fingers = experiment.current_fingers();
    let truth = truths.get(fingers);
    let exemplars: Vec<MapPoint> = learner
        .exemplars()
        .map(|e| MapPoint {
            x_m: e.location[0],
            y_m: e.location[1],
            success: e.success,
        })
        .collect();
    let state = state_name(fingers);
    let [x_name, y_name] = map.attribute_names();
    let title = format!(
        "{} / {} approach, after trial {} ({state}, {} stored)",
        map.orientation,
        map.approach,
        experiment.trials_done(),
        learner.len()
    );
    draw_selectivity_map(
        path,
        &SelectivityMapPlot {
            title: &title,
            x_name,
            y_name,
            predicted: &predicted,
            fill_labels: ["predicted feasible", "predicted infeasible"],
            truth,
            exemplars: &exemplars,
            ordered: true,
        },
    )?;
    Ok(())
}

/// The ground truth of the experiment's map in `fingers`, on the map's grid.
fn truth_grid(config: &JamExperimentConfig, fingers: FingerState) -> anyhow::Result<Grid> {
    let map = config.map;
    let gripper = config.gripper;
    // The map's attributes are ordered (first <= second). Below the diagonal
    // (no objects there; the plot pales it out) the point is moved up onto it,
    // so no spurious boundary is traced there.
    Ok(Grid::sample(
        TRUTH_CELLS,
        TRUTH_CELLS,
        MAP_RANGE_M,
        MAP_RANGE_M,
        |x, y| {
            map.object_at([x, x.max(y)])
                .is_ok_and(|o| gripper.feasible(&o, map.orientation, map.approach, fingers))
        },
    )?)
}

fn state_name(fingers: FingerState) -> &'static str {
    match fingers {
        FingerState::Healthy => "healthy fingers",
        FingerState::Jammed => "finger jammed",
    }
}

/// Draws the true map of one finger state (fig. 10).
pub(super) fn draw_true_map(
    path: &Path,
    config: &JamExperimentConfig,
    truths: &TruthGrids,
    fingers: FingerState,
) -> anyhow::Result<()> {
    let truth = truths.get(fingers);
    let map = config.map;
    let [x_name, y_name] = map.attribute_names();
    let title = format!(
        "True {} / {} approach selectivity map ({})",
        map.orientation,
        map.approach,
        state_name(fingers)
    );
    draw_selectivity_map(
        path,
        &SelectivityMapPlot {
            title: &title,
            x_name,
            y_name,
            predicted: truth,
            fill_labels: ["feasible", "infeasible"],
            truth,
            exemplars: &[],
            ordered: true,
        },
    )?;
    Ok(())
}

/// The learning curve (fig. 12); `queries` names the query set in the title.
pub(super) fn draw_curve(
    path: &Path,
    curve: &[CurvePoint],
    jam_at: Option<usize>,
    map: &SelectionMapDef,
    seed: u64,
    queries: &str,
) -> anyhow::Result<()> {
    let error: Vec<(f64, f64)> = curve.iter().map(|p| (p.trial as f64, p.error)).collect();
    let store: Vec<(f64, f64)> = curve
        .iter()
        .map(|p| (p.trial as f64, p.store_size as f64))
        .collect();
    let title = format!(
        "Learning curve, {} / {} approach (seed {seed}, {queries})",
        map.orientation, map.approach,
    );
    let fault_label = jam_at.map(|j| format!("finger jams after trial {j}"));
    draw_learning_curve(
        path,
        &LearningCurvePlot {
            title: &title,
            error: &error,
            store_size: &store,
            fault_at: jam_at.map(|j| j as f64),
            fault_label: fault_label.as_deref().unwrap_or(""),
        },
    )?;
    Ok(())
}
