//! PNG figures in the style of the paper: selectivity maps (figs. 10, 11) and
//! the learning curve (fig. 12).
//!
//! The plots take plain data (grids of booleans, points, curves) so they know
//! nothing of the learner or the gripper; the `darling simulate` command fills
//! them in. Text uses an embedded DejaVu Sans, so the figures look the same on
//! every machine and need no system fonts.

mod curve;
mod error;
mod font;
mod grid;
mod selectivity;

pub use curve::{LearningCurvePlot, draw_learning_curve};
pub use error::PlotError;
pub use grid::{Grid, GridError};
pub use selectivity::{MapPoint, SelectivityMapPlot, draw_selectivity_map};
