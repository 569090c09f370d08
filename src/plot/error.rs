//! Errors of the plotting module.

use std::path::PathBuf;

use thiserror::Error;

/// A figure that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The embedded font was rejected by the text renderer.
    #[error("the embedded font (assets/fonts/DejaVuSans.ttf) could not be loaded")]
    Font,
    /// Drawing or writing the image failed (for example an unwritable path).
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The image being written.
        path: PathBuf,
        /// What the drawing backend reported.
        message: String,
    },
    /// The data cannot be plotted (empty curve, NaN, empty axis range, ...).
    #[error("cannot plot {}: {reason}", path.display())]
    InvalidData {
        /// The image being written.
        path: PathBuf,
        /// What is wrong with the data.
        reason: String,
    },
}
