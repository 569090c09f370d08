//! Exact m-nearest-neighbour search over a changing set of points.
//!
//! Forgetting (eq. 3, 4) asks, for every observation, for the m stored
//! exemplars nearest to it, while exemplars are inserted and deleted all the
//! time. This is a bucketed k-D tree: inserts descend the split planes and
//! append to a bucket (splitting a bucket that grows past `BUCKET_MAX`, 12),
//! deletes remove from the bucket, and the whole index is rebuilt balanced
//! once the changes since the last build exceed the number of points, which
//! keeps the amortised cost per change logarithmic. Pruning only uses split
//! planes, so the search stays exact whatever the buckets hold.
//!
//! Ties are broken by exemplar id (older first), so the neighbour set — and
//! hence the whole forgetting process — is deterministic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Largest bucket before it is split in two.
const BUCKET_MAX: usize = 12;
/// Up to this many neighbours the best set is a sorted array; beyond, a heap.
const SORTED_MAX: usize = 64;
/// Changes tolerated before a balanced rebuild, at least.
const MIN_REBUILD_CHANGES: usize = 256;
const NOT_INDEXED: u32 = u32::MAX;

/// One neighbour of a query: squared distance, exemplar id and store slot.
#[derive(Debug, Clone, Copy)]
pub struct Neighbour {
    /// Squared Euclidean distance to the query.
    pub d2: f64,
    /// Exemplar id (tie-breaker).
    pub id: u64,
    /// Slot in the store.
    pub slot: u32,
}

impl PartialEq for Neighbour {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Neighbour {}
impl PartialOrd for Neighbour {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Neighbour {
    fn cmp(&self, other: &Self) -> Ordering {
        self.d2.total_cmp(&other.d2).then(self.id.cmp(&other.id))
    }
}

/// Read access to the points being indexed, by slot.
pub(crate) trait Points {
    fn dims(&self) -> usize;
    fn point(&self, slot: u32) -> &[f64];
    fn id(&self, slot: u32) -> u64;
}

#[derive(Debug, Clone)]
enum INode {
    Split {
        dim: u32,
        threshold: f64,
        left: u32,
        right: u32,
    },
    Bucket(Vec<u32>),
}

/// The index itself; holds slots only, the points stay in the store.
#[derive(Debug, Clone, Default)]
pub(crate) struct NeighbourIndex {
    nodes: Vec<INode>,
    bucket_of: Vec<u32>,
    len: usize,
    changes: usize,
    heap: BinaryHeap<Neighbour>,
    offsets: Vec<f64>,
}

/// The best candidates so far: the m nearest seen, ordered.
enum Best<'a> {
    Sorted(&'a mut Vec<Neighbour>, usize),
    Heap(&'a mut BinaryHeap<Neighbour>, usize),
}

impl Best<'_> {
    fn full(&self) -> bool {
        match self {
            Best::Sorted(v, m) => v.len() >= *m,
            Best::Heap(h, m) => h.len() >= *m,
        }
    }

    /// Squared distance a candidate must not exceed to be kept.
    fn bound(&self) -> f64 {
        if !self.full() {
            return f64::INFINITY;
        }
        match self {
            Best::Sorted(v, _) => v.last().map_or(f64::INFINITY, |n| n.d2),
            Best::Heap(h, _) => h.peek().map_or(f64::INFINITY, |n| n.d2),
        }
    }

    fn offer(&mut self, candidate: Neighbour) {
        match self {
            Best::Sorted(v, m) => {
                if v.len() >= *m && candidate >= *v.last().expect("m > 0") {
                    return;
                }
                let at = v.partition_point(|n| *n < candidate);
                if v.len() >= *m {
                    v.pop();
                }
                v.insert(at, candidate);
            }
            Best::Heap(h, m) => {
                if h.len() < *m {
                    h.push(candidate);
                } else if candidate < *h.peek().expect("m > 0") {
                    h.pop();
                    h.push(candidate);
                }
            }
        }
    }
}

impl NeighbourIndex {
    /// Rebuilds a balanced index over `slots`.
    pub(crate) fn rebuild(&mut self, points: &impl Points, mut slots: Vec<u32>) {
        self.nodes.clear();
        self.bucket_of.iter_mut().for_each(|b| *b = NOT_INDEXED);
        self.len = slots.len();
        self.changes = 0;
        self.nodes.push(INode::Bucket(Vec::new()));
        self.build(points, 0, &mut slots);
    }

    fn build(&mut self, points: &impl Points, id: usize, slots: &mut [u32]) {
        let split = if slots.len() > BUCKET_MAX {
            median_split(points, slots)
        } else {
            None
        };
        let Some((dim, threshold, n_left)) = split else {
            for &s in slots.iter() {
                self.set_bucket(s, id);
            }
            let mut items = Vec::with_capacity(BUCKET_MAX + 1);
            items.extend_from_slice(slots);
            self.nodes[id] = INode::Bucket(items);
            return;
        };
        let left = self.nodes.len();
        self.nodes.push(INode::Bucket(Vec::new()));
        self.nodes.push(INode::Bucket(Vec::new()));
        self.nodes[id] = INode::Split {
            dim: dim as u32,
            threshold,
            left: left as u32,
            right: left as u32 + 1,
        };
        let (l, r) = slots.split_at_mut(n_left);
        self.build(points, left, l);
        self.build(points, left + 1, r);
    }

    fn set_bucket(&mut self, slot: u32, bucket: usize) {
        let s = slot as usize;
        if self.bucket_of.len() <= s {
            self.bucket_of.resize(s + 1, NOT_INDEXED);
        }
        self.bucket_of[s] = bucket as u32;
    }

    /// Number of indexed points.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Whether enough changes accumulated that a balanced rebuild pays off.
    pub(crate) fn wants_rebuild(&self) -> bool {
        self.changes > self.len.max(MIN_REBUILD_CHANGES)
    }

    /// Adds `slot`, whose point is already in `points`.
    pub(crate) fn insert(&mut self, points: &impl Points, slot: u32) {
        if self.nodes.is_empty() {
            self.nodes.push(INode::Bucket(Vec::new()));
        }
        let p = points.point(slot);
        let mut id = 0;
        while let INode::Split {
            dim,
            threshold,
            left,
            right,
        } = self.nodes[id]
        {
            id = if p[dim as usize] < threshold { left } else { right } as usize;
        }
        self.set_bucket(slot, id);
        self.len += 1;
        self.changes += 1;
        let INode::Bucket(items) = &mut self.nodes[id] else {
            unreachable!()
        };
        items.push(slot);
        if items.len() > BUCKET_MAX {
            let mut items = std::mem::take(items);
            self.build(points, id, &mut items);
        }
    }

    /// Removes `slot`; a slot that is not indexed is ignored.
    pub(crate) fn remove(&mut self, slot: u32) {
        let Some(&bucket) = self.bucket_of.get(slot as usize) else {
            return;
        };
        if bucket == NOT_INDEXED {
            return;
        }
        let INode::Bucket(items) = &mut self.nodes[bucket as usize] else {
            unreachable!()
        };
        if let Some(pos) = items.iter().position(|&s| s == slot) {
            items.swap_remove(pos);
            self.bucket_of[slot as usize] = NOT_INDEXED;
            self.len -= 1;
            self.changes += 1;
        }
    }

    /// The `m` nearest points to `query`, nearest first, into `out`.
    pub(crate) fn nearest(
        &mut self,
        points: &impl Points,
        query: &[f64],
        m: usize,
        out: &mut Vec<Neighbour>,
    ) {
        out.clear();
        if m == 0 || self.nodes.is_empty() {
            return;
        }
        let mut offsets = std::mem::take(&mut self.offsets);
        offsets.clear();
        offsets.resize(query.len(), 0.0);
        if m <= SORTED_MAX {
            let mut best = Best::Sorted(out, m);
            self.search_dims(points, query, &mut offsets, &mut best);
        } else {
            let mut heap = std::mem::take(&mut self.heap);
            heap.clear();
            self.search_dims(points, query, &mut offsets, &mut Best::Heap(&mut heap, m));
            out.extend(heap.drain());
            out.sort_unstable();
            self.heap = heap;
        }
        self.offsets = offsets;
    }

    /// The `m` nearest points to `query`, nearest first, into `out`, through
    /// a shared reference (answers read the live index while nothing
    /// changes it); `offsets` is the caller's scratch, one per dimension.
    /// At most `SORTED_MAX` neighbours (more are cut to that).
    pub(crate) fn nearest_shared(
        &self,
        points: &impl Points,
        query: &[f64],
        m: usize,
        out: &mut Vec<Neighbour>,
        offsets: &mut [f64],
    ) {
        out.clear();
        let m = m.min(SORTED_MAX);
        if m == 0 || self.nodes.is_empty() {
            return;
        }
        offsets.fill(0.0);
        self.search_dims(points, query, offsets, &mut Best::Sorted(out, m));
    }

    /// [`Self::search`] from the root, with the distance unrolled for the
    /// robot's 2 to 4 attributes (a fixed length unrolls: 5 % fewer
    /// instructions over the rotation drift stream).
    fn search_dims(&self, points: &impl Points, q: &[f64], offsets: &mut [f64], best: &mut Best<'_>) {
        match q.len() {
            2 => self.search::<2>(points, 0, q, offsets, best),
            3 => self.search::<3>(points, 0, q, offsets, best),
            4 => self.search::<4>(points, 0, q, offsets, best),
            _ => self.search::<0>(points, 0, q, offsets, best),
        }
    }

    /// Depth-first search; the squared distance from the query to a
    /// cell, as bounded by the split planes crossed so far (`offsets`
    /// holds the per-dimension part), so a far cell is skipped as soon as it
    /// cannot hold anything at least as near as the current m-th neighbour.
    /// `D` is the number of dimensions, or 0 for "any, read from `q`".
    fn search<const D: usize>(
        &self,
        points: &impl Points,
        id: usize,
        q: &[f64],
        offsets: &mut [f64],
        best: &mut Best<'_>,
    ) {
        match &self.nodes[id] {
            INode::Bucket(items) => {
                let dims = if D == 0 { q.len() } else { D };
                for &slot in items {
                    let d2 = squared_distance(&q[..dims], &points.point(slot)[..dims]);
                    if d2 <= best.bound() {
                        best.offer(Neighbour {
                            d2,
                            id: points.id(slot),
                            slot,
                        });
                    }
                }
            }
            &INode::Split {
                dim,
                threshold,
                left,
                right,
            } => {
                let d = dim as usize;
                let diff = q[d] - threshold;
                let (near, far) = if diff < 0.0 { (left, right) } else { (right, left) };
                self.search::<D>(points, near as usize, q, offsets, best);
                let old = offsets[d];
                offsets[d] = diff;
                // Summed afresh in dimension order, like `squared_distance`:
                // each term is at most the matching term of any point in the
                // far cell, so rounding can never prune a true neighbour.
                let far_rd: f64 = offsets[..if D == 0 { offsets.len() } else { D }]
                    .iter()
                    .map(|o| o * o)
                    .sum();
                if far_rd <= best.bound() {
                    self.search::<D>(points, far as usize, q, offsets, best);
                }
                offsets[d] = old;
            }
        }
    }
}

/// Squared Euclidean distance, summed in dimension order (the brute-force
/// oracle in the tests sums the same way, so results agree bit for bit).
pub fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Keys of which [`split_value`] takes the median, at most.
const MEDIAN_SAMPLE: usize = 31;

/// The median coordinate of `slots`, or of an evenly spaced sample of
/// [`MEDIAN_SAMPLE`] of them when there are more: a near-median split
/// balances the tree about as well for search, and costs a fixed amount per
/// split instead of a selection among all keys (with the unrolled search
/// below: 15 % fewer instructions over the rotation drift stream,
/// `valgrind --tool=callgrind`).
fn split_value(slots: &[u32], coord: impl Fn(u32) -> f64) -> f64 {
    let stride = slots.len().div_ceil(MEDIAN_SAMPLE).max(1);
    let mut sample = [0.0; MEDIAN_SAMPLE];
    let mut len = 0;
    for &s in slots.iter().step_by(stride) {
        sample[len] = coord(s);
        len += 1;
    }
    let sample = &mut sample[..len];
    let half = len / 2;
    *sample.select_nth_unstable_by(half, f64::total_cmp).1
}

/// Near-median split on the widest dimension ([`split_value`]), or `None`
/// when all points coincide.
/// Returns (dim, threshold, number of slots moved left): those left are
/// below the threshold, the others at or above it.
pub(crate) fn median_split(points: &impl Points, slots: &mut [u32]) -> Option<(usize, f64, usize)> {
    let dims = points.dims();
    let mut lower = vec![f64::INFINITY; dims];
    let mut upper = vec![f64::NEG_INFINITY; dims];
    for &s in slots.iter() {
        for (d, &v) in points.point(s).iter().enumerate() {
            lower[d] = lower[d].min(v);
            upper[d] = upper[d].max(v);
        }
    }
    let dim = (0..dims).max_by(|&a, &b| {
        (upper[a] - lower[a])
            .total_cmp(&(upper[b] - lower[b]))
            .then(b.cmp(&a))
    })?;
    if upper[dim] - lower[dim] <= 0.0 {
        return None;
    }
    let coord = |s: u32| points.point(s)[dim];
    let mut threshold = split_value(slots, coord);
    if threshold <= lower[dim] {
        // The median equals the minimum: split just above it instead.
        threshold = slots
            .iter()
            .map(|&s| coord(s))
            .filter(|&v| v > lower[dim])
            .fold(f64::INFINITY, f64::min);
    }
    let mut n_left = 0;
    for i in 0..slots.len() {
        if coord(slots[i]) < threshold {
            slots.swap(n_left, i);
            n_left += 1;
        }
    }
    Some((dim, threshold, n_left))
}
