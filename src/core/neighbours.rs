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
//! Each bucket keeps its own copy of its points' coordinates and ids, side
//! by side in one arena, so a search reads a bucket as one short contiguous
//! run instead of reaching into the store slot by slot; the coordinates a
//! dimension at a time, so its distances are computed together.
//!
//! Ties are broken by exemplar id (older first), so the neighbour set — and
//! hence the whole forgetting process — is deterministic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Largest bucket before it is split in two.
const BUCKET_MAX: usize = 12;
/// Up to this many neighbours the best set is a sorted array; beyond, a heap.
const SORTED_MAX: usize = 64;
/// Up to this many (eq. 4's usual m, the answers' k) the sorted array is
/// on the stack, free of a `Vec`'s length and capacity checks.
const FIXED_MAX: usize = 16;
/// Changes tolerated before a balanced rebuild, at least.
const MIN_REBUILD_CHANGES: usize = 256;
/// Changes tolerated before a balanced rebuild, per indexed point.
const REBUILD_FACTOR: usize = 4;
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

/// One node of the index: a split plane, or a bucket. 16 bytes, so four
/// share a cache line; a split's children are adjacent, so one link
/// names both.
#[derive(Debug, Clone, Copy)]
struct INode {
    /// The split plane; unused in a bucket.
    threshold: f64,
    /// The split dimension, or [`BUCKET`].
    dim: u32,
    /// A split's left child (its right child is `link + 1`), or a bucket's
    /// index into [`NeighbourIndex::buckets`].
    link: u32,
}

/// [`INode::dim`] of a bucket.
const BUCKET: u32 = u32::MAX;

impl INode {
    fn bucket(b: u32) -> Self {
        Self {
            threshold: 0.0,
            dim: BUCKET,
            link: b,
        }
    }
}

/// Where a bucket's entries lie in the arena. Its coordinates are stored
/// dimension by dimension (`cap` first coordinates, then `cap` second
/// ones, …), so the distances to a whole bucket are computed a dimension at
/// a time over contiguous values, which the compiler vectorises.
#[derive(Debug, Clone, Copy)]
struct Bucket {
    start: u32,
    len: u32,
    cap: u32,
}

/// The index itself: split planes, and buckets holding slots with copies of
/// their ids and coordinates.
#[derive(Debug, Clone, Default)]
pub(crate) struct NeighbourIndex {
    nodes: Vec<INode>,
    buckets: Vec<Bucket>,
    /// Per arena entry: the store slot, its exemplar id, and (`dims` each)
    /// its coordinates. Entries of a split or grown bucket are left unused
    /// until the next balanced rebuild clears the arena.
    slots: Vec<u32>,
    ids: Vec<u64>,
    coords: Vec<f64>,
    dims: usize,
    /// Per store slot: its bucket, or [`NOT_INDEXED`].
    bucket_of: Vec<u32>,
    len: usize,
    changes: usize,
    heap: BinaryHeap<Neighbour>,
    offsets: Vec<f64>,
}

/// The best candidates so far: the m nearest seen, and the squared distance
/// a candidate must not exceed to be kept.
trait Best {
    fn bound(&self) -> f64;
    fn offer(&mut self, candidate: Neighbour);
}

/// The m nearest so far in a sorted array: for the usual small m.
struct Sorted<'a> {
    kept: &'a mut Vec<Neighbour>,
    m: usize,
    bound: f64,
}

impl Best for Sorted<'_> {
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.bound
    }

    #[inline(always)]
    fn offer(&mut self, candidate: Neighbour) {
        let v = &mut *self.kept;
        if v.len() >= self.m {
            if !nearer(&candidate, v.last().expect("m > 0")) {
                return;
            }
            v.pop();
        }
        // Insertion from the back: m is small, and most candidates land
        // near the end.
        v.push(candidate);
        let mut at = v.len() - 1;
        while at > 0 && nearer(&candidate, &v[at - 1]) {
            v[at] = v[at - 1];
            at -= 1;
        }
        v[at] = candidate;
        if v.len() >= self.m {
            self.bound = v[v.len() - 1].d2;
        }
    }
}

/// `a < b` in the order of [`Neighbour`]'s `Ord`, with plain float
/// comparisons: squared distances are sums of squares of finite values, so
/// never NaN nor −0, and for those `total_cmp` is the ordinary order.
#[inline(always)]
fn nearer(a: &Neighbour, b: &Neighbour) -> bool {
    a.d2 < b.d2 || (a.d2 == b.d2 && a.id < b.id)
}

/// The m nearest so far in a sorted array of fixed size, m ≤ [`FIXED_MAX`].
struct Fixed {
    kept: [Neighbour; FIXED_MAX],
    len: usize,
    m: usize,
    bound: f64,
}

impl Fixed {
    fn new(m: usize) -> Self {
        debug_assert!((1..=FIXED_MAX).contains(&m));
        let far = Neighbour {
            d2: f64::INFINITY,
            id: u64::MAX,
            slot: NOT_INDEXED,
        };
        Self {
            kept: [far; FIXED_MAX],
            len: 0,
            m,
            bound: f64::INFINITY,
        }
    }

    fn kept(&self) -> &[Neighbour] {
        &self.kept[..self.len]
    }
}

impl Best for Fixed {
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.bound
    }

    #[inline(always)]
    fn offer(&mut self, candidate: Neighbour) {
        let mut at = if self.len < self.m {
            self.len += 1;
            self.len - 1
        } else if nearer(&candidate, &self.kept[self.m - 1]) {
            self.m - 1
        } else {
            return;
        };
        while at > 0 && nearer(&candidate, &self.kept[at - 1]) {
            self.kept[at] = self.kept[at - 1];
            at -= 1;
        }
        self.kept[at] = candidate;
        if self.len == self.m {
            self.bound = self.kept[self.m - 1].d2;
        }
    }
}

/// The m nearest so far in a max-heap: for large m.
struct Heap<'a> {
    kept: &'a mut BinaryHeap<Neighbour>,
    m: usize,
    bound: f64,
}

impl Best for Heap<'_> {
    fn bound(&self) -> f64 {
        self.bound
    }

    fn offer(&mut self, candidate: Neighbour) {
        let h = &mut *self.kept;
        if h.len() < self.m {
            h.push(candidate);
        } else if candidate < *h.peek().expect("m > 0") {
            h.pop();
            h.push(candidate);
        }
        if h.len() >= self.m {
            self.bound = h.peek().map_or(f64::INFINITY, |n| n.d2);
        }
    }
}

impl NeighbourIndex {
    /// Rebuilds a balanced index over `slots`.
    pub(crate) fn rebuild(&mut self, points: &impl Points, mut slots: Vec<u32>) {
        self.nodes.clear();
        self.buckets.clear();
        self.slots.clear();
        self.ids.clear();
        self.coords.clear();
        self.dims = points.dims();
        self.bucket_of.iter_mut().for_each(|b| *b = NOT_INDEXED);
        self.len = slots.len();
        self.changes = 0;
        self.nodes.push(INode::bucket(0));
        self.build(points, 0, &mut slots);
    }

    /// Makes node `id` the root of a subtree over `slots`.
    fn build(&mut self, points: &impl Points, id: usize, slots: &mut [u32]) {
        let split = if slots.len() > BUCKET_MAX {
            median_split(points, slots)
        } else {
            None
        };
        let Some((dim, threshold, n_left)) = split else {
            self.nodes[id] = INode::bucket(self.new_bucket(points, slots));
            return;
        };
        let left = self.nodes.len();
        self.nodes.push(INode::bucket(0));
        self.nodes.push(INode::bucket(0));
        self.nodes[id] = INode {
            threshold,
            dim: dim as u32,
            link: left as u32,
        };
        let (l, r) = slots.split_at_mut(n_left);
        self.build(points, left, l);
        self.build(points, left + 1, r);
    }

    /// A bucket at the end of the arena holding `slots`, with room for
    /// [`BUCKET_MAX`]; more only for coincident points, which no plane
    /// splits: then twice as many as it holds, so growing it costs amortised
    /// constant time per insert.
    fn new_bucket(&mut self, points: &impl Points, slots: &[u32]) -> u32 {
        let cap = if slots.len() <= BUCKET_MAX {
            BUCKET_MAX
        } else {
            2 * slots.len()
        };
        let start = self.slots.len();
        let bucket = self.buckets.len() as u32;
        for &s in slots {
            self.set_bucket(s, bucket);
            self.slots.push(s);
            self.ids.push(points.id(s));
        }
        self.slots.resize(start + cap, NOT_INDEXED);
        self.ids.resize(start + cap, 0);
        for d in 0..self.dims {
            let from = self.coords.len();
            self.coords.extend(slots.iter().map(|&s| points.point(s)[d]));
            self.coords.resize(from + cap, 0.0);
        }
        self.buckets.push(Bucket {
            start: start as u32,
            len: slots.len() as u32,
            cap: cap as u32,
        });
        bucket
    }

    fn set_bucket(&mut self, slot: u32, bucket: u32) {
        let s = slot as usize;
        if self.bucket_of.len() <= s {
            self.bucket_of.resize(s + 1, NOT_INDEXED);
        }
        self.bucket_of[s] = bucket;
    }

    /// Number of indexed points.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Whether enough changes accumulated that a balanced rebuild pays off.
    pub(crate) fn wants_rebuild(&self) -> bool {
        self.changes > REBUILD_FACTOR * self.len.max(MIN_REBUILD_CHANGES)
    }

    /// Adds `slot`, whose point is already in `points`.
    pub(crate) fn insert(&mut self, points: &impl Points, slot: u32) {
        if self.nodes.is_empty() {
            self.rebuild(points, Vec::new());
        }
        let p = points.point(slot);
        let mut id = 0;
        while self.nodes[id].dim != BUCKET {
            let INode { threshold, dim, link } = self.nodes[id];
            id = (link + u32::from(p[dim as usize] >= threshold)) as usize;
        }
        let b = self.nodes[id].link;
        self.len += 1;
        self.changes += 1;
        let bucket = self.buckets[b as usize];
        if bucket.len < bucket.cap {
            let e = (bucket.start + bucket.len) as usize;
            self.slots[e] = slot;
            self.ids[e] = points.id(slot);
            let (base, cap) = (bucket.start as usize * self.dims, bucket.cap as usize);
            for (d, &v) in p.iter().enumerate() {
                self.coords[base + d * cap + bucket.len as usize] = v;
            }
            self.buckets[b as usize].len += 1;
            self.set_bucket(slot, b);
            return;
        }
        // Full: split it (or, for coincident points, move it to a bigger one).
        let (start, len) = (bucket.start as usize, bucket.len as usize);
        let mut items = Vec::with_capacity(len + 1);
        items.extend_from_slice(&self.slots[start..start + len]);
        items.push(slot);
        self.build(points, id, &mut items);
    }

    /// Removes `slot`; a slot that is not indexed is ignored.
    pub(crate) fn remove(&mut self, slot: u32) {
        let Some(&b) = self.bucket_of.get(slot as usize) else {
            return;
        };
        if b == NOT_INDEXED {
            return;
        }
        let bucket = self.buckets[b as usize];
        let (start, len) = (bucket.start as usize, bucket.len as usize);
        let Some(pos) = self.slots[start..start + len].iter().position(|&s| s == slot) else {
            return;
        };
        let (e, last) = (start + pos, start + len - 1);
        self.slots[e] = self.slots[last];
        self.ids[e] = self.ids[last];
        let (base, cap) = (start * self.dims, bucket.cap as usize);
        for d in 0..self.dims {
            let column = base + d * cap;
            self.coords[column + pos] = self.coords[column + len - 1];
        }
        self.buckets[b as usize].len -= 1;
        self.bucket_of[slot as usize] = NOT_INDEXED;
        self.len -= 1;
        self.changes += 1;
    }

    /// The `m` nearest points to `query`, nearest first, into `out`.
    /// `points` is unused by the search itself (buckets hold copies); it is
    /// taken so callers keep the index beside the store it mirrors.
    pub(crate) fn nearest(
        &mut self,
        _points: &impl Points,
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
        if m <= FIXED_MAX {
            let mut best = Fixed::new(m);
            self.search_dims(query, &mut offsets, &mut best);
            out.extend_from_slice(best.kept());
        } else if m <= SORTED_MAX {
            let mut best = Sorted {
                kept: out,
                m,
                bound: f64::INFINITY,
            };
            self.search_dims(query, &mut offsets, &mut best);
        } else {
            let mut heap = std::mem::take(&mut self.heap);
            heap.clear();
            let mut best = Heap {
                kept: &mut heap,
                m,
                bound: f64::INFINITY,
            };
            self.search_dims(query, &mut offsets, &mut best);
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
        _points: &impl Points,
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
        if m <= FIXED_MAX {
            let mut best = Fixed::new(m);
            self.search_dims(query, offsets, &mut best);
            out.extend_from_slice(best.kept());
            return;
        }
        let mut best = Sorted {
            kept: out,
            m,
            bound: f64::INFINITY,
        };
        self.search_dims(query, offsets, &mut best);
    }

    /// [`Self::search`] from the root, with the distance unrolled for the
    /// robot's 2 to 4 attributes (a fixed length unrolls: 5 % fewer
    /// instructions over the rotation drift stream).
    fn search_dims(&self, q: &[f64], offsets: &mut [f64], best: &mut impl Best) {
        match q.len() {
            2 => self.search::<2>(0, q, offsets, best),
            3 => self.search::<3>(0, q, offsets, best),
            4 => self.search::<4>(0, q, offsets, best),
            _ => self.search::<0>(0, q, offsets, best),
        }
    }

    /// Depth-first search; the squared distance from the query to a
    /// cell, as bounded by the split planes crossed so far (`offsets`
    /// holds the per-dimension part), so a far cell is skipped as soon as it
    /// cannot hold anything at least as near as the current m-th neighbour.
    /// `D` is the number of dimensions, or 0 for "any, read from `q`".
    fn search<const D: usize>(&self, id: usize, q: &[f64], offsets: &mut [f64], best: &mut impl Best) {
        let INode { threshold, dim, link } = self.nodes[id];
        if dim == BUCKET {
            return self.scan::<D>(link as usize, q, best);
        }
        let d = dim as usize;
        let diff = q[d] - threshold;
        // Left below the plane, right at or above it.
        let near = link + u32::from(diff >= 0.0);
        let far = link + u32::from(diff < 0.0);
        self.search::<D>(near as usize, q, offsets, best);
        // Summed afresh in dimension order, like `squared_distance`:
        // each term is at most the matching term of any point in the
        // far cell, so rounding can never prune a true neighbour. `diff`
        // is substituted rather than stored first: reading the offsets
        // back right after a store to one of them stalls the load.
        let far_rd: f64 = offsets[..if D == 0 { offsets.len() } else { D }]
            .iter()
            .enumerate()
            .map(|(i, &o)| if i == d { diff * diff } else { o * o })
            .sum();
        if far_rd <= best.bound() {
            let old = offsets[d];
            offsets[d] = diff;
            self.search::<D>(far as usize, q, offsets, best);
            offsets[d] = old;
        }
    }

    /// Offers bucket `b`'s entries to `best`. A bucket of the usual
    /// capacity has its distances computed together, every column over the
    /// whole capacity (the unused tail holds finite leftovers, never
    /// offered), in fixed-length loops the compiler unrolls and vectorises;
    /// each distance is summed in dimension order, as `squared_distance`
    /// sums it, so the values are the same bits.
    fn scan<const D: usize>(&self, b: usize, q: &[f64], best: &mut impl Best) {
        let bucket = self.buckets[b];
        let (start, len, cap) = (bucket.start as usize, bucket.len as usize, bucket.cap as usize);
        let dims = if D == 0 { q.len() } else { D };
        let base = start * dims;
        let ids = &self.ids[start..start + len];
        let slots = &self.slots[start..start + len];
        if D == 0 || cap != BUCKET_MAX {
            // Any number of dimensions, or a bucket grown for coincident points.
            for (j, (&id, &slot)) in ids.iter().zip(slots).enumerate() {
                let mut d2 = 0.0;
                for (d, &qd) in q[..dims].iter().enumerate() {
                    let t = qd - self.coords[base + d * cap + j];
                    d2 += t * t;
                }
                if d2 <= best.bound() {
                    best.offer(Neighbour { d2, id, slot });
                }
            }
            return;
        }
        let columns = &self.coords[base..base + D * BUCKET_MAX];
        let mut d2s = [0.0f64; BUCKET_MAX];
        for (column, &qd) in columns.chunks_exact(BUCKET_MAX).zip(&q[..D]) {
            for (d2, &c) in d2s.iter_mut().zip(column) {
                let t = qd - c;
                *d2 += t * t;
            }
        }
        for ((&d2, &id), &slot) in d2s.iter().zip(ids).zip(slots) {
            if d2 <= best.bound() {
                best.offer(Neighbour { d2, id, slot });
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
    let (dim, lower) = match points.dims() {
        1 => widest::<1>(points, slots),
        2 => widest::<2>(points, slots),
        3 => widest::<3>(points, slots),
        4 => widest::<4>(points, slots),
        _ => widest::<0>(points, slots),
    }?;
    let coord = |s: u32| points.point(s)[dim];
    let mut threshold = split_value(slots, coord);
    if threshold <= lower {
        // The median equals the minimum: split just above it instead.
        threshold = slots
            .iter()
            .map(|&s| coord(s))
            .filter(|&v| v > lower)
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

/// The dimension over which `slots` spread widest (the lowest such
/// dimension on a tie) and their least coordinate there, or `None` when they
/// all coincide. `D` is the number of dimensions (unrolled, on the stack),
/// or 0 for "any".
fn widest<const D: usize>(points: &impl Points, slots: &[u32]) -> Option<(usize, f64)> {
    let dims = if D == 0 { points.dims() } else { D };
    let mut on_stack = ([f64::INFINITY; D], [f64::NEG_INFINITY; D]);
    let mut on_heap: (Vec<f64>, Vec<f64>);
    let (lower, upper): (&mut [f64], &mut [f64]) = if D == 0 {
        on_heap = (vec![f64::INFINITY; dims], vec![f64::NEG_INFINITY; dims]);
        (&mut on_heap.0, &mut on_heap.1)
    } else {
        (&mut on_stack.0, &mut on_stack.1)
    };
    for &s in slots {
        let p = &points.point(s)[..dims];
        for d in 0..dims {
            // Attributes are finite, so plain comparisons are min and max.
            if p[d] < lower[d] {
                lower[d] = p[d];
            }
            if p[d] > upper[d] {
                upper[d] = p[d];
            }
        }
    }
    let dim = (0..dims).max_by(|&a, &b| {
        (upper[a] - lower[a])
            .total_cmp(&(upper[b] - lower[b]))
            .then(b.cmp(&a))
    })?;
    (upper[dim] - lower[dim] > 0.0).then_some((dim, lower[dim]))
}
