//! Construction of the DARLING tree: density split (k-D), then labelling (2^k).

use super::{DarlingTree, Label, Node, midpoint};
use crate::core::exemplar::TrainingSet;
use crate::core::interval::wilson_interval;
use crate::core::params::LearnerValidParams;

/// Working state of one build; consumed by [`Builder::finish`].
pub(super) struct Builder<'a> {
    set: &'a TrainingSet,
    params: &'a LearnerValidParams,
    tree: DarlingTree,
    scratch: Vec<u32>,
}

impl<'a> Builder<'a> {
    pub(super) fn new(set: &'a TrainingSet, params: &'a LearnerValidParams) -> Self {
        let dims = set.dims();
        let leaves_hint = set.len() / params.bin_size().get() + 1;
        Self {
            set,
            params,
            tree: DarlingTree {
                dims,
                nodes: Vec::with_capacity(4 * leaves_hint),
                bounds: Vec::with_capacity(8 * leaves_hint * dims),
                split_dims: Vec::new(),
                kd_leaves: Vec::with_capacity(leaves_hint),
                exemplars: set.len(),
            },
            scratch: Vec::new(),
        }
    }

    pub(super) fn finish(mut self) -> DarlingTree {
        let n = u32::try_from(self.set.len()).expect("a training set holds fewer than 2^32 exemplars");
        let mut idx: Vec<u32> = (0..n).collect();
        let (lower, upper) = self.extent(&idx);
        let root = self.push_node(&lower, &upper);
        self.kd(root, &mut idx);
        self.tree
    }

    /// Per-dimension [min, max] of the exemplars in `idx` (zeros when empty).
    fn extent(&self, idx: &[u32]) -> (Vec<f64>, Vec<f64>) {
        let dims = self.set.dims();
        if idx.is_empty() {
            return (vec![0.0; dims], vec![0.0; dims]);
        }
        let mut lower = vec![f64::INFINITY; dims];
        let mut upper = vec![f64::NEG_INFINITY; dims];
        for &i in idx {
            for (d, &v) in self.set.location(i as usize).iter().enumerate() {
                lower[d] = lower[d].min(v);
                upper[d] = upper[d].max(v);
            }
        }
        (lower, upper)
    }

    /// Appends a node (a placeholder leaf) with the given box; returns its id.
    fn push_node(&mut self, lower: &[f64], upper: &[f64]) -> usize {
        self.tree.bounds.extend_from_slice(lower);
        self.tree.bounds.extend_from_slice(upper);
        self.tree.nodes.push(Node::Leaf(EMPTY));
        self.tree.nodes.len() - 1
    }

    fn node_box(&self, id: usize) -> (Vec<f64>, Vec<f64>) {
        let r = self.tree.region(id);
        (r.lower.to_vec(), r.upper.to_vec())
    }

    /// Density adaptation: split at the median of the widest spread while the
    /// node holds at least 2·b exemplars, ignoring outcomes.
    fn kd(&mut self, id: usize, idx: &mut [u32]) {
        let split = if idx.len() >= 2 * self.params.bin_size().get() {
            self.choose_kd_split(idx)
        } else {
            None
        };
        let Some((dim, threshold)) = split else {
            self.tree.kd_leaves.push((id as u32, idx.len() as u32));
            return self.label(id, idx, 0);
        };
        let n_left = partition(idx, |i| self.set.coordinate(i as usize, dim) < threshold);
        let (lower, upper) = self.node_box(id);
        let mut left_upper = upper.clone();
        left_upper[dim] = threshold;
        let mut right_lower = lower.clone();
        right_lower[dim] = threshold;
        let left = self.push_node(&lower, &left_upper);
        let right = self.push_node(&right_lower, &upper);
        self.tree.nodes[id] = Node::Kd {
            dim: dim as u32,
            threshold,
            left: left as u32,
            right: right as u32,
        };
        let (l, r) = idx.split_at_mut(n_left);
        self.kd(left, l);
        self.kd(right, r);
    }

    /// The dimension of greatest spread (ties: lowest index) and the median
    /// threshold, or `None` when all exemplars coincide.
    fn choose_kd_split(&self, idx: &mut [u32]) -> Option<(usize, f64)> {
        let (lower, upper) = self.extent(idx);
        let mut dim = 0;
        for d in 1..lower.len() {
            if upper[d] - lower[d] > upper[dim] - lower[dim] {
                dim = d;
            }
        }
        if upper[dim] - lower[dim] <= 0.0 {
            return None;
        }
        let coord = |i: u32| self.set.coordinate(i as usize, dim);
        let half = idx.len() / 2;
        idx.select_nth_unstable_by(half, |&a, &b| coord(a).total_cmp(&coord(b)));
        let above = coord(idx[half]);
        let below = idx[..half]
            .iter()
            .map(|&i| coord(i))
            .fold(f64::NEG_INFINITY, f64::max);
        if below < above {
            return Some((dim, split_between(below, above)));
        }
        Some((
            dim,
            tied_median_threshold(idx.iter().map(|&i| coord(i)), above, half),
        ))
    }

    /// Labels region `id` from its exemplars, growing a 2^k tree while the
    /// interval is indeterminate (fig. 4).
    fn label(&mut self, id: usize, idx: &mut [u32], depth: u32) {
        let n = idx.len() as u32;
        let x = idx.iter().filter(|&&i| self.set.success(i as usize)).count() as u32;
        let Some(interval) = wilson_interval(u64::from(x), u64::from(n), self.params.coefficient()) else {
            return self.tree.nodes[id] = Node::Leaf(EMPTY);
        };
        let leaf = |feasible| {
            Node::Leaf(Label {
                feasible,
                successes: x,
                support: n,
                interval: Some(interval),
            })
        };
        if interval.lower > self.params.p_min() {
            return self.tree.nodes[id] = leaf(true);
        }
        if interval.upper < self.params.p_max() {
            return self.tree.nodes[id] = leaf(false);
        }
        let dims = self.quad_dims(id);
        if n < 2 || depth >= self.params.max_depth() || dims.is_empty() {
            return self.tree.nodes[id] = leaf(2 * x > n);
        }
        self.quad(id, idx, &dims, depth);
    }

    /// The dimensions a 2^k split of region `id` halves: all those of positive
    /// width, or the `max_split_dims` widest of them (ties: lowest index).
    ///
    /// Halving every dimension of a k > 4 region makes 2^k children, most of
    /// them empty; halving only the widest keeps the children few while still
    /// shrinking the region's longest sides first, as a k-D split would.
    fn quad_dims(&self, id: usize) -> Vec<u8> {
        let r = self.tree.region(id);
        let mut dims: Vec<u8> = (0..self.set.dims())
            .filter(|&d| r.upper[d] > r.lower[d])
            .map(|d| d as u8)
            .collect();
        let limit = self.params.max_split_dims().get();
        if dims.len() > limit {
            let width = |d: u8| r.upper[d as usize] - r.lower[d as usize];
            dims.sort_by(|&a, &b| width(b).total_cmp(&width(a)).then(a.cmp(&b)));
            dims.truncate(limit);
            dims.sort_unstable();
        }
        dims
    }

    fn quad(&mut self, id: usize, idx: &mut [u32], dims: &[u8], depth: u32) {
        let (lower, upper) = self.node_box(id);
        let mids: Vec<f64> = dims
            .iter()
            .map(|&d| midpoint(lower[d as usize], upper[d as usize]))
            .collect();
        let children = 1usize << dims.len();
        let first_child = self.tree.nodes.len();
        for code in 0..children {
            let (mut lo, mut hi) = (lower.clone(), upper.clone());
            for (bit, (&d, &mid)) in dims.iter().zip(&mids).enumerate() {
                if code >> bit & 1 == 1 {
                    lo[d as usize] = mid;
                } else {
                    hi[d as usize] = mid;
                }
            }
            self.push_node(&lo, &hi);
        }
        self.tree.nodes[id] = Node::Quad {
            dims_start: self.tree.split_dims.len() as u32,
            dims_len: dims.len() as u8,
            first_child: first_child as u32,
        };
        self.tree.split_dims.extend_from_slice(dims);
        let set = self.set;
        let code_of = |i: u32| {
            let p = set.location(i as usize);
            dims.iter()
                .zip(&mids)
                .enumerate()
                .fold(0usize, |c, (bit, (&d, &mid))| {
                    c | (usize::from(p[d as usize] >= mid) << bit)
                })
        };
        let starts = counting_sort(idx, children, code_of, &mut self.scratch);
        for code in 0..children {
            let range = starts[code]..starts[code + 1];
            self.label(first_child + code, &mut idx[range], depth + 1);
        }
    }
}

const EMPTY: Label = Label {
    feasible: false,
    successes: 0,
    support: 0,
    interval: None,
};

/// A threshold strictly above `below` and at most `above` (below < above).
fn split_between(below: f64, above: f64) -> f64 {
    let t = midpoint(below, above);
    if t > below && t <= above { t } else { above }
}

/// With the median value `m` shared by both halves, splits next to the run of
/// `m`s, on whichever side leaves the halves closer to `half`; the spread is
/// positive, so at least one side has other values.
fn tied_median_threshold(values: impl Iterator<Item = f64> + Clone, m: f64, half: usize) -> f64 {
    let below = values
        .clone()
        .filter(|&v| v < m)
        .fold(f64::NEG_INFINITY, f64::max);
    let above = values.clone().filter(|&v| v > m).fold(f64::INFINITY, f64::min);
    let n_below = values.clone().filter(|&v| v < m).count();
    let n_up_to = values.filter(|&v| v <= m).count();
    let below_ok = below.is_finite();
    let above_ok = above.is_finite();
    let take_below = below_ok && (!above_ok || half.abs_diff(n_below) <= n_up_to.abs_diff(half));
    if take_below {
        split_between(below, m)
    } else {
        split_between(m, above)
    }
}

/// Moves the items satisfying `left` to the front; returns how many there are.
fn partition(idx: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut n = 0;
    for i in 0..idx.len() {
        if left(idx[i]) {
            idx.swap(n, i);
            n += 1;
        }
    }
    n
}

/// Stable counting sort of `idx` by `code`; returns the start of each bucket
/// (plus the end).
fn counting_sort(
    idx: &mut [u32],
    buckets: usize,
    code: impl Fn(u32) -> usize,
    scratch: &mut Vec<u32>,
) -> Vec<usize> {
    let mut starts = vec![0usize; buckets + 1];
    for &i in idx.iter() {
        starts[code(i) + 1] += 1;
    }
    for b in 0..buckets {
        starts[b + 1] += starts[b];
    }
    let mut next = starts.clone();
    scratch.clear();
    scratch.resize(idx.len(), 0);
    for &i in idx.iter() {
        let c = code(i);
        scratch[next[c]] = i;
        next[c] += 1;
    }
    idx.copy_from_slice(scratch);
    starts
}
