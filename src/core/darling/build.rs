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
    /// Reused buffers, so a build allocates per tree rather than per node.
    scratch: Vec<u32>,
    /// Bucket starts of the 2^k splits being labelled, used as a stack.
    starts: Vec<usize>,
    /// (ordered coordinate bits, exemplar) pairs for median selection.
    keys: Vec<(u64, u32)>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// At most this many dimensions are halved by one 2^k split (checked in params).
const SPLIT_DIMS: usize = crate::core::params::MAX_SPLIT_DIMS_LIMIT;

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
            scratch: Vec::with_capacity(set.len()),
            starts: Vec::new(),
            keys: Vec::with_capacity(set.len()),
            lower: vec![0.0; dims],
            upper: vec![0.0; dims],
        }
    }

    pub(super) fn finish(mut self) -> DarlingTree {
        let n = u32::try_from(self.set.len()).expect("a training set holds fewer than 2^32 exemplars");
        let mut idx: Vec<u32> = (0..n).collect();
        self.extent(&idx);
        if idx.is_empty() {
            self.lower.fill(0.0);
            self.upper.fill(0.0);
        }
        self.tree.bounds.extend_from_slice(&self.lower);
        self.tree.bounds.extend_from_slice(&self.upper);
        self.tree.nodes.push(Node::Leaf(EMPTY));
        self.kd(0, &mut idx);
        self.tree
    }

    /// Per-dimension [min, max] of the exemplars in `idx`, into `self.lower/upper`.
    fn extent(&mut self, idx: &[u32]) {
        self.lower.fill(f64::INFINITY);
        self.upper.fill(f64::NEG_INFINITY);
        for &i in idx {
            let p = self.set.location(i as usize);
            for ((lo, hi), &v) in self.lower.iter_mut().zip(self.upper.iter_mut()).zip(p) {
                // Plain comparisons: the values are finite, and NaN-aware
                // min/max cost several instructions each.
                if v < *lo {
                    *lo = v;
                }
                if v > *hi {
                    *hi = v;
                }
            }
        }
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
    fn kd(&mut self, id: usize, idx: &mut [u32]) {
        let split = if idx.len() >= 2 * self.params.bin_size().get() {
            self.choose_kd_split(idx)
        } else {
            None
        };
        let Some((dim, threshold, n_left)) = split else {
            self.tree.kd_leaves.push((id as u32, idx.len() as u32));
            return self.label(id, idx, 0);
        };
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
        let (l, r) = idx.split_at_mut(n_left);
        self.kd(left, l);
        self.kd(right, r);
    }

    /// The dimension of greatest spread (ties: lowest index), the median
    /// threshold and how many exemplars lie below it, moved to the front of
    /// `idx`; or `None` when all exemplars coincide.
    fn choose_kd_split(&mut self, idx: &mut [u32]) -> Option<(usize, f64, usize)> {
        self.extent(idx);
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
        let set = self.set;
        let coord = |i: u32| set.coordinate(i as usize, dim);
        let half = idx.len() / 2;
        // Selecting on integer keys rather than through an indirect float
        // comparison makes the median search several times cheaper.
        self.keys.clear();
        self.keys.extend(idx.iter().map(|&i| (ordered_bits(coord(i)), i)));
        self.keys.select_nth_unstable(half);
        for (slot, &(_, i)) in idx.iter_mut().zip(&self.keys) {
            *slot = i;
        }
        // The keys hold the coordinates, in the order of `idx`: read them
        // there rather than through the index again.
        let above = from_ordered_bits(self.keys[half].0);
        let below = self.keys[..half]
            .iter()
            .map(|&(k, _)| from_ordered_bits(k))
            .fold(f64::NEG_INFINITY, f64::max);
        if below < above {
            // The selection already put those below `above` first, and the
            // threshold lies in (below, above]: `idx` is partitioned.
            return Some((dim, split_between(below, above), half));
        }
        let threshold =
            tied_median_threshold(self.keys.iter().map(|&(k, _)| from_ordered_bits(k)), above, half);
        let n_left = partition(idx, |i| coord(i) < threshold);
        Some((dim, threshold, n_left))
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
        let (dims, count) = self.quad_dims(id);
        if n < 2 || depth >= self.params.max_depth() || count == 0 {
            return self.tree.nodes[id] = leaf(2 * x > n);
        }
        self.quad(id, idx, &dims[..count], depth);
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

    fn quad(&mut self, id: usize, idx: &mut [u32], dims: &[u8], depth: u32) {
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
        let set = self.set;
        let code_of = |i: u32| {
            let p = set.location(i as usize);
            dims.iter()
                .zip(mids)
                .enumerate()
                .fold(0usize, |c, (bit, (&d, &mid))| {
                    c | (usize::from(p[d as usize] >= mid) << bit)
                })
        };
        let base = self.starts.len();
        self.starts.resize(base + 2 * (children + 1), 0);
        let (starts, next) = self.starts[base..].split_at_mut(children + 1);
        counting_sort(idx, starts, next, code_of, &mut self.scratch);
        for code in 0..children {
            let range = self.starts[base + code]..self.starts[base + code + 1];
            self.label(first_child + code, &mut idx[range], depth + 1);
        }
        self.starts.truncate(base);
    }
}

/// Maps a float to an integer with the same order as `f64::total_cmp`.
pub(super) fn ordered_bits(v: f64) -> u64 {
    let bits = v.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | (1 << 63) }
}

/// The float [`ordered_bits`] maps to `key`, bit for bit.
fn from_ordered_bits(key: u64) -> f64 {
    f64::from_bits(if key >> 63 == 1 { key & !(1 << 63) } else { !key })
}

const EMPTY: Label = Label {
    feasible: false,
    successes: 0,
    support: 0,
    interval: None,
};

/// A threshold strictly above `below` and at most `above` (below < above).
pub(super) fn split_between(below: f64, above: f64) -> f64 {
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
pub(super) fn partition<T: Copy>(idx: &mut [T], left: impl Fn(T) -> bool) -> usize {
    let mut n = 0;
    for i in 0..idx.len() {
        if left(idx[i]) {
            idx.swap(n, i);
            n += 1;
        }
    }
    n
}

/// Stable counting sort of `idx` by `code`; fills `starts` with the start of
/// each bucket plus the end (`starts.len()` = buckets + 1); `next` is
/// working space of the same length.
fn counting_sort(
    idx: &mut [u32],
    starts: &mut [usize],
    next: &mut [usize],
    code: impl Fn(u32) -> usize,
    scratch: &mut Vec<u32>,
) {
    starts.fill(0);
    for &i in idx.iter() {
        starts[code(i) + 1] += 1;
    }
    for b in 1..starts.len() {
        starts[b] += starts[b - 1];
    }
    scratch.clear();
    scratch.resize(idx.len(), 0);
    next.copy_from_slice(starts);
    for &i in idx.iter() {
        let c = code(i);
        scratch[next[c]] = i;
        next[c] += 1;
    }
    idx.copy_from_slice(scratch);
}

#[cfg(test)]
mod tests {
    use super::{from_ordered_bits, ordered_bits};

    /// The builder reads the median's coordinates back from its keys: the
    /// round trip must give every float back bit for bit, signed zeros and
    /// infinities included, and the keys must order as `total_cmp` does.
    #[test]
    fn ordered_bits_round_trip_and_order() {
        let values = [
            f64::NEG_INFINITY,
            -1e300,
            -2.5,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            1.0,
            3.75,
            f64::INFINITY,
        ];
        for &v in &values {
            assert_eq!(from_ordered_bits(ordered_bits(v)).to_bits(), v.to_bits());
        }
        for pair in values.windows(2) {
            assert!(ordered_bits(pair[0]) < ordered_bits(pair[1]), "{pair:?}");
        }
    }
}
