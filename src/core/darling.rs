//! The DARLING tree: a k-D tree over where exemplars lie, with shallow 2^k
//! trees grown inside its leaves whose outcome is still indeterminate (figs. 1, 3, 4).
//!
//! Nodes live in one arena `Vec` linked by `u32` ids, and each node's box in a
//! flat side array, so a query is a pointer-free walk with no allocation.

mod build;

use super::error::CoreError;
use super::exemplar::{TrainingSet, check_point};
use super::interval::Interval;
use super::params::LearnerValidParams;
use super::region::Region;

/// An immutable, labelled partition of attribute space.
#[derive(Debug, Clone, PartialEq)]
pub struct DarlingTree {
    dims: usize,
    nodes: Vec<Node>,
    /// Per node: `dims` lower bounds followed by `dims` upper bounds.
    bounds: Vec<f64>,
    /// Arena of the dimensions each 2^k split halves.
    split_dims: Vec<u8>,
    /// The k-D leaves (roots of the 2^k trees) and the exemplars each holds.
    kd_leaves: Vec<(u32, u32)>,
    exemplars: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    /// Density split: a query goes left iff `q[dim] < threshold`.
    Kd {
        dim: u32,
        threshold: f64,
        left: u32,
        right: u32,
    },
    /// 2^s split at the box midpoint along `s` dimensions; child index bit j
    /// is set iff the query is in the upper half of the j-th dimension.
    Quad {
        dims_start: u32,
        dims_len: u8,
        first_child: u32,
    },
    /// A labelled region.
    Leaf(Label),
}

/// The label of one region and the evidence behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Label {
    /// Predicted feasible.
    pub feasible: bool,
    /// Successes among the exemplars in the region.
    pub successes: u32,
    /// Exemplars in the region.
    pub support: u32,
    /// Interval of eq. 2, `None` for an empty region.
    pub interval: Option<Interval>,
}

/// What a learner says about one query point: every field is read from one
/// body of evidence, `support` exemplars of which `successes` succeeded.
///
/// From a tree (the paper variant) that evidence is the query's region and
/// `feasible` is its label; from the improved variant's live store it is the
/// exemplars nearest the query ([`crate::core::learner::live`]). Either way
/// p− > p_min implies `feasible` and p+ < p_max implies not, and no evidence
/// means support 0 and no interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction<'t> {
    /// Whether a grasp is predicted to succeed.
    pub feasible: bool,
    /// p− and p+ of the region; `None` where there is no evidence.
    pub interval: Option<Interval>,
    /// Exemplars in the region; 0 means "no evidence", unlike a confident failure.
    pub support: u32,
    /// Successes among them.
    pub successes: u32,
    /// The region the query fell in; `None` before any tree was built and
    /// for an answer not read from a tree.
    pub region: Option<Region<'t>>,
}

impl Prediction<'_> {
    /// The answer before any tree exists: nothing is feasible, no evidence.
    pub const NO_TREE: Prediction<'static> = Prediction {
        feasible: false,
        interval: None,
        support: 0,
        successes: 0,
        region: None,
    };
}

/// A leaf of the tree as seen from outside (plots, tests, export).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeafView<'t> {
    /// Its box.
    pub region: Region<'t>,
    /// Its label.
    pub label: Label,
}

impl DarlingTree {
    /// Builds and labels the tree over `set` (fig. 3).
    pub fn build(set: &TrainingSet, params: &LearnerValidParams) -> Self {
        build::Builder::new(set, params).finish()
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Number of exemplars the tree was built from.
    pub fn exemplars(&self) -> usize {
        self.exemplars
    }

    /// Predicts feasibility at `query` after checking its length and finiteness.
    pub fn predict(&self, query: &[f64]) -> Result<Prediction<'_>, CoreError> {
        check_point(query, self.dims)?;
        Ok(self.predict_checked(query))
    }

    /// Predicts for a query already checked by the caller.
    pub(crate) fn predict_checked(&self, query: &[f64]) -> Prediction<'_> {
        let id = self.leaf_of(query);
        let Node::Leaf(label) = self.nodes[id] else {
            unreachable!("leaf_of returns leaves")
        };
        Prediction {
            feasible: label.feasible,
            interval: label.interval,
            support: label.support,
            successes: label.successes,
            region: Some(self.region(id)),
        }
    }

    fn leaf_of(&self, query: &[f64]) -> usize {
        let mut id = 0usize;
        loop {
            match self.nodes[id] {
                Node::Kd {
                    dim,
                    threshold,
                    left,
                    right,
                } => {
                    id = if query[dim as usize] < threshold {
                        left
                    } else {
                        right
                    } as usize;
                }
                Node::Quad {
                    dims_start,
                    dims_len,
                    first_child,
                } => {
                    let start = dims_start as usize;
                    let dims = &self.split_dims[start..start + dims_len as usize];
                    id = first_child as usize + self.child_code(id, dims, query);
                }
                Node::Leaf(_) => return id,
            }
        }
    }

    fn child_code(&self, id: usize, dims: &[u8], query: &[f64]) -> usize {
        let region = self.region(id);
        dims.iter().enumerate().fold(0, |code, (bit, &d)| {
            let d = d as usize;
            let upper = query[d] >= midpoint(region.lower[d], region.upper[d]);
            code | (usize::from(upper) << bit)
        })
    }

    /// The box of node `id`.
    fn region(&self, id: usize) -> Region<'_> {
        let base = id * 2 * self.dims;
        Region {
            lower: &self.bounds[base..base + self.dims],
            upper: &self.bounds[base + self.dims..base + 2 * self.dims],
        }
    }

    /// The root box: per-dimension [min, max] of the exemplars.
    pub fn root_region(&self) -> Region<'_> {
        self.region(0)
    }

    /// Every labelled region, in arena order.
    pub fn leaves(&self) -> impl Iterator<Item = LeafView<'_>> {
        self.nodes.iter().enumerate().filter_map(|(id, node)| match node {
            Node::Leaf(label) => Some(LeafView {
                region: self.region(id),
                label: *label,
            }),
            _ => None,
        })
    }

    /// The k-D leaves (before any 2^k split) with the number of exemplars each holds.
    pub fn kd_leaves(&self) -> impl Iterator<Item = (Region<'_>, usize)> {
        self.kd_leaves
            .iter()
            .map(|&(id, n)| (self.region(id as usize), n as usize))
    }

    /// Number of nodes of all kinds.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

/// The split point used by both building and querying, so they agree bit for bit.
///
/// Halves are added rather than the difference halved so that no finite pair overflows.
fn midpoint(lo: f64, hi: f64) -> f64 {
    lo / 2.0 + hi / 2.0
}
