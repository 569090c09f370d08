//! Selection maps rendered as images (sensor_msgs/Image, rgb8) for RViz and
//! Foxglove, like the paper's fig. 10 and 11.

use crate::core::{DarlingTree, SelectionMap};
use crate::ros::std_msgs::{Header, Image, Time};

/// Colour of a region predicted feasible.
pub const FEASIBLE: [u8; 3] = [255, 255, 255];
/// Colour of a region predicted infeasible on evidence.
pub const INFEASIBLE: [u8; 3] = [128, 128, 128];
/// Colour of a region without evidence (or before the first tree).
pub const NO_EVIDENCE: [u8; 3] = [40, 40, 60];

/// Renders `map` over `[0, size_m]` on both of its attributes: the first
/// attribute grows to the right, the second upwards (row 0 is `size_m`).
/// The frame id names the axes, e.g. `z_up/z: a_x (right) x a_y (up), 0..0.08 m`.
pub fn render(map: &SelectionMap, size_m: f64, pixels: u32, stamp: Time) -> Image {
    render_tree(
        map.orientation(),
        map.approach(),
        map.learner().tree(),
        size_m,
        pixels,
        stamp,
    )
}

/// [`render`] from a map's tree alone (`None` before the first tree), so
/// the node can render a copy of the tree off its own thread: 160 × 160
/// predictions take milliseconds, which a service call would otherwise
/// wait for.
pub fn render_tree(
    orientation: &str,
    approach: &str,
    tree: Option<&DarlingTree>,
    size_m: f64,
    pixels: u32,
    stamp: Time,
) -> Image {
    let n = pixels.max(1) as usize;
    let mut data = Vec::with_capacity(n * n * 3);
    let step = size_m / n as f64;
    let mut point = [0.0; 2];
    for row in 0..n {
        point[1] = size_m - (row as f64 + 0.5) * step;
        for col in 0..n {
            point[0] = (col as f64 + 0.5) * step;
            let colour = match tree.map(|t| t.predict(&point)) {
                Some(Ok(p)) if p.feasible => FEASIBLE,
                Some(Ok(p)) if p.interval.is_some() => INFEASIBLE,
                _ => NO_EVIDENCE,
            };
            data.extend_from_slice(&colour);
        }
    }
    Image {
        header: Header {
            stamp,
            frame_id: format!("selection_map_{orientation}_{approach}"),
        },
        height: n as u32,
        width: n as u32,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: 3 * n as u32,
        data,
    }
}
