//! Construction of the DARLING tree: density split (k-D), then labelling (2^k).
//!
//! The builder copies the training set into column-major working arrays and
//! physically reorders them as it partitions, so every pass over a node reads
//! contiguous memory instead of gathering through an index array; the tree
//! only keeps counts and boxes, so the original order is never needed.

use super::{DarlingTree, Label, Node, midpoint};
use crate::core::exemplar::TrainingSet;
use crate::core::interval::wilson_interval;
use crate::core::params::LearnerValidParams;

/// Working state of one build; consumed by [`Builder::finish`].
pub(super) struct Builder<'a> {
    params: &'a LearnerValidParams,
    tree: DarlingTree,
    /// Number of exemplars; column d of the coordinates is `cols[d*n..(d+1)*n]`.
    n: usize,
    cols: Vec<f64>,
    successes: Vec<bool>,
    /// Reused buffers, so a build allocates per tree rather than per node.
    order: Vec<u32>,
    spare_cols: Vec<f64>,
    spare_successes: Vec<bool>,
    keys: Vec<u64>,
    /// Bucket starts of the 2^k splits being labelled, used as a stack.
    starts: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// At most this many dimensions are halved by one 2^k split (checked in params).
const SPLIT_DIMS: usize = crate::core::params::MAX_SPLIT_DIMS_LIMIT;

impl<'a> Builder<'a> {
    pub(super) fn new(set: &'a TrainingSet, params: &'a LearnerValidParams) -> Self {
        let dims = set.dims();
        let n = set.len();
        assert!(
            u32::try_from(n).is_ok(),
            "a training set holds fewer than 2^32 exemplars"
        );
        let mut cols = vec![0.0; n * dims];
        for i in 0..n {
            for (d, &v) in set.location(i).iter().enumerate() {
                cols[d * n + i] = v;
            }
        }
        let leaves_hint = n / params.bin_size().get() + 1;
        Self {
            params,
            tree: DarlingTree {
                dims,
                nodes: Vec::with_capacity(4 * leaves_hint),
                bounds: Vec::with_capacity(8 * leaves_hint * dims),
                split_dims: Vec::new(),
                kd_leaves: Vec::with_capacity(leaves_hint),
                exemplars: n,
            },
            n,
            cols,
            successes: (0..n).map(|i| set.success(i)).collect(),
            order: Vec::with_capacity(n),
            spare_cols: vec![0.0; n * dims],
            spare_successes: vec![false; n],
            keys: Vec::with_capacity(n),
            starts: Vec::new(),
            lower: vec![0.0; dims],
            upper: vec![0.0; dims],
        }
    }

    pub(super) fn finish(mut self) -> DarlingTree {
        self.extent(0, self.n);
        if self.n == 0 {
            self.lower.fill(0.0);
            self.upper.fill(0.0);
        }
        self.tree.bounds.extend_from_slice(&self.lower);
        self.tree.bounds.extend_from_slice(&self.upper);
        self.tree.nodes.push(Node::Leaf(EMPTY));
        self.kd(0, 0, self.n);
        self.tree
    }

    fn column(&self, d: usize, lo: usize, hi: usize) -> &[f64] {
        &self.cols[d * self.n + lo..d * self.n + hi]
    }

    /// Per-dimension [min, max] of exemplars `lo..hi`, into `self.lower/upper`.
    fn extent(&mut self, lo: usize, hi: usize) {
        for d in 0..self.tree.dims {
            let col = &self.cols[d * self.n + lo..d * self.n + hi];
            // Plain comparisons (the values are finite) let the loop vectorise.
            let (min, max) = col.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (if v < a { v } else { a }, if v > b { v } else { b })
            });
            self.lower[d] = min;
            self.upper[d] = max;
        }
    }

    /// Reorders exemplars `lo..hi` (every column and the outcomes) so that
    /// position `lo + j` receives the exemplar at `lo + order[j]`.
    fn apply_order(&mut self, lo: usize, hi: usize) {
        let n = self.n;
        for d in 0..self.tree.dims {
            let (src, dst) = (
                &self.cols[d * n..(d + 1) * n],
                &mut self.spare_cols[d * n..(d + 1) * n],
            );
            for (j, &o) in self.order.iter().enumerate() {
                dst[lo + j] = src[lo + o as usize];
            }
            self.cols[d * n + lo..d * n + hi].copy_from_slice(&self.spare_cols[d * n + lo..d * n + hi]);
        }
        for (j, &o) in self.order.iter().enumerate() {
            self.spare_successes[lo + j] = self.successes[lo + o as usize];
        }
        self.successes[lo..hi].copy_from_slice(&self.spare_successes[lo..hi]);
    }

    /// Appends a node whose box is a copy of `parent`'s; returns its id.
    fn push_child(&mut self, parent: usize) -> usize {
        let width = 2 * self.tree.dims;
        self.tree
            .bounds
            .extend_from_within(parent * width..(parent + 1) * width);
        self.tree.nodes.push(Node::Leaf(EMPTY));
        self.tree.nodes.len() - 1
    }

    fn set_lower(&mut self, id: usize, dim: usize, value: f64) {
        self.tree.bounds[id * 2 * self.tree.dims + dim] = value;
    }

    fn set_upper(&mut self, id: usize, dim: usize, value: f64) {
        self.tree.bounds[id * 2 * self.tree.dims + self.tree.dims + dim] = value;
    }

    /// Density adaptation: split at the median of the widest spread while the
    /// node holds at least 2·b exemplars, ignoring outcomes.
    fn kd(&mut self, id: usize, lo: usize, hi: usize) {
        let split = if hi - lo >= 2 * self.params.bin_size().get() {
            self.choose_kd_split(lo, hi)
        } else {
            None
        };
        let Some((dim, threshold)) = split else {
            self.tree.kd_leaves.push((id as u32, (hi - lo) as u32));
            return self.label(id, lo, hi, 0);
        };
        self.order.clear();
        let col = &self.cols[dim * self.n + lo..dim * self.n + hi];
        self.order
            .extend((0..col.len() as u32).filter(|&j| col[j as usize] < threshold));
        let n_left = self.order.len();
        self.order
            .extend((0..col.len() as u32).filter(|&j| col[j as usize] >= threshold));
        self.apply_order(lo, hi);
        let left = self.push_child(id);
        self.set_upper(left, dim, threshold);
        let right = self.push_child(id);
        self.set_lower(right, dim, threshold);
        self.tree.nodes[id] = Node::Kd {
            dim: dim as u32,
            threshold,
            left: left as u32,
            right: right as u32,
        };
        self.kd(left, lo, lo + n_left);
        self.kd(right, lo + n_left, hi);
    }

    /// The dimension of greatest spread (ties: lowest index) and the median
    /// threshold, or `None` when all exemplars coincide.
    fn choose_kd_split(&mut self, lo: usize, hi: usize) -> Option<(usize, f64)> {
        self.extent(lo, hi);
        let spread = |d: usize| self.upper[d] - self.lower[d];
        let mut dim = 0;
        for d in 1..self.lower.len() {
            if spread(d) > spread(dim) {
                dim = d;
            }
        }
        if spread(dim) <= 0.0 {
            return None;
        }
        let half = (hi - lo) / 2;
        // Selecting on integer keys with the order of `total_cmp` is several
        // times cheaper than a float comparator.
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        keys.extend(self.column(dim, lo, hi).iter().map(|&v| ordered_bits(v)));
        keys.select_nth_unstable(half);
        let above = from_ordered_bits(keys[half]);
        let below = from_ordered_bits(keys[..half].iter().copied().max().expect("half >= 1"));
        self.keys = keys;
        if below < above {
            return Some((dim, split_between(below, above)));
        }
        let values = self.column(dim, lo, hi).iter().copied();
        Some((dim, tied_median_threshold(values, above, half)))
    }

    /// Labels region `id` from exemplars `lo..hi`, growing a 2^k tree while the
    /// interval is indeterminate (fig. 4).
    fn label(&mut self, id: usize, lo: usize, hi: usize, depth: u32) {
        let n = (hi - lo) as u32;
        let x = self.successes[lo..hi].iter().filter(|&&s| s).count() as u32;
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
        let (dims, count) = self.quad_dims(id);
        if n < 2 || depth >= self.params.max_depth() || count == 0 {
            return self.tree.nodes[id] = leaf(2 * x > n);
        }
        self.quad(id, lo, hi, &dims[..count], depth);
    }

    /// The dimensions a 2^k split of region `id` halves: all those of positive
    /// width, or the `max_split_dims` widest of them (ties: lowest index).
    ///
    /// Halving every dimension of a k > 4 region makes 2^k children, most of
    /// them empty; halving only the widest keeps the children few while still
    /// shrinking the region's longest sides first, as a k-D split would.
    fn quad_dims(&self, id: usize) -> ([u8; SPLIT_DIMS], usize) {
        let r = self.tree.region(id);
        let width = |d: usize| r.upper[d] - r.lower[d];
        let limit = self.params.max_split_dims().get();
        let mut chosen = [0u8; SPLIT_DIMS];
        let mut count = 0;
        // Selection by repeated maximum: `limit` is at most 8.
        while count < limit {
            let best = (0..self.tree.dims)
                .filter(|&d| width(d) > 0.0 && !chosen[..count].contains(&(d as u8)))
                .max_by(|&a, &b| width(a).total_cmp(&width(b)).then(b.cmp(&a)));
            let Some(d) = best else { break };
            chosen[count] = d as u8;
            count += 1;
        }
        chosen[..count].sort_unstable();
        (chosen, count)
    }

    fn quad(&mut self, id: usize, lo: usize, hi: usize, dims: &[u8], depth: u32) {
        let region = self.tree.region(id);
        let mut mids = [0.0f64; SPLIT_DIMS];
        for (mid, &d) in mids.iter_mut().zip(dims) {
            *mid = midpoint(region.lower[d as usize], region.upper[d as usize]);
        }
        let mids = &mids[..dims.len()];
        let children = 1usize << dims.len();
        let first_child = self.tree.nodes.len();
        for code in 0..children {
            let child = self.push_child(id);
            for (bit, (&d, &mid)) in dims.iter().zip(mids).enumerate() {
                if code >> bit & 1 == 1 {
                    self.set_lower(child, d as usize, mid);
                } else {
                    self.set_upper(child, d as usize, mid);
                }
            }
        }
        self.tree.nodes[id] = Node::Quad {
            dims_start: self.tree.split_dims.len() as u32,
            dims_len: dims.len() as u8,
            first_child: first_child as u32,
        };
        self.tree.split_dims.extend_from_slice(dims);
        let base = self.starts.len();
        self.sort_by_child(lo, hi, dims, mids, base, children);
        for code in 0..children {
            let (a, b) = (self.starts[base + code], self.starts[base + code + 1]);
            self.label(first_child + code, lo + a, lo + b, depth + 1);
        }
        self.starts.truncate(base);
    }

    /// Stable counting sort of exemplars `lo..hi` by child code (bit j set iff
    /// upper half of `dims[j]`); pushes the children's starts (relative to
    /// `lo`, plus the end) onto `self.starts` at `base`.
    fn sort_by_child(
        &mut self,
        lo: usize,
        hi: usize,
        dims: &[u8],
        mids: &[f64],
        base: usize,
        children: usize,
    ) {
        let n = self.n;
        let code_of = |cols: &[f64], j: usize| {
            dims.iter()
                .zip(mids)
                .enumerate()
                .fold(0usize, |c, (bit, (&d, &mid))| {
                    c | (usize::from(cols[d as usize * n + lo + j] >= mid) << bit)
                })
        };
        // The children's starts, then a copy used as insertion cursors.
        self.starts.resize(base + 2 * (children + 1), 0);
        for j in 0..hi - lo {
            self.starts[base + code_of(&self.cols, j) + 1] += 1;
        }
        for c in 1..=children {
            self.starts[base + c] += self.starts[base + c - 1];
        }
        let cursors = base + children + 1;
        self.starts.copy_within(base..cursors, cursors);
        self.order.clear();
        self.order.resize(hi - lo, 0);
        for j in 0..hi - lo {
            let c = cursors + code_of(&self.cols, j);
            self.order[self.starts[c]] = j as u32;
            self.starts[c] += 1;
        }
        self.starts.truncate(cursors);
        self.apply_order(lo, hi);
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

/// Maps a float to an integer with the same order as `f64::total_cmp`.
fn ordered_bits(v: f64) -> u64 {
    let bits = v.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | (1 << 63) }
}

/// Inverse of [`ordered_bits`].
fn from_ordered_bits(bits: u64) -> f64 {
    f64::from_bits(if bits >> 63 == 1 { bits & !(1 << 63) } else { !bits })
}
