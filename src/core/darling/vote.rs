//! The improved variant's answer where its class-aware splits
//! (`discriminant`) leave it open: a vote of the exemplars nearest
//! the query.
//!
//! A DARLING region is labelled from its own exemplars only. Near a boundary
//! the 2^k splits end in regions of one or two exemplars, each determinate
//! on its own (one success already gives p− > 0.6 at α = 0.5), so the answer
//! there is a noisy, box-shaped 1-nearest-neighbour rule, and an oblique
//! boundary in 4-D comes out as a coarse staircase. The improved variant
//! keeps the tree's regions and intervals (the evidence a caller and the
//! exploration rule see) and decides `feasible` by the majority of the
//! [`NEIGHBOURS`] stored exemplars nearest the query: the forgetting-filtered
//! store already holds only evidence that still holds, so pooling a few of
//! its nearest exemplars smooths label noise without blurring a boundary
//! that the store resolves.
//!
//! The exemplars are kept in a static k-D tree (the store index's median
//! split on the widest spread, buckets of at most `BUCKET`, 64); the search is exact, with ties in
//! distance broken by position in the training set, so every answer is a
//! function of the store alone.

use crate::core::exemplar::TrainingSet;
use crate::core::neighbours::{Points, median_split, squared_distance};

/// Exemplars that vote on each answer; odd, so a full vote never ties.
pub const NEIGHBOURS: usize = 9;
/// Larger buckets cost the search a little and save the build more; the
/// tree is rebuilt with every DARLING tree, and the class-aware splits
/// answer most queries (64 against 32: 2.4 % and 3 % fewer instructions
/// over the rotation and sampling-shift drift streams, callgrind).
const BUCKET: usize = 64;
/// Dimensions searched with offsets on the stack; more use the heap.
const MAX_DIMS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq)]
enum VNode {
    Split {
        dim: u32,
        at: f64,
        left: u32,
        right: u32,
    },
    Bucket {
        start: u32,
        end: u32,
    },
}

/// The training set's exemplars, arranged for nearest-neighbour votes.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Vote {
    dims: usize,
    /// Locations in tree order.
    points: Vec<f64>,
    /// Per point in tree order: (position in the training set, success).
    meta: Vec<(u32, bool)>,
    nodes: Vec<VNode>,
}

impl Vote {
    pub(super) fn build(set: &TrainingSet) -> Self {
        let n = u32::try_from(set.len()).expect("a training set holds fewer than 2^32 exemplars");
        let mut order: Vec<u32> = (0..n).collect();
        let mut vote = Self {
            dims: set.dims(),
            points: Vec::with_capacity(set.len() * set.dims()),
            meta: Vec::with_capacity(set.len()),
            nodes: Vec::new(),
        };
        if n > 0 {
            vote.split(set, &mut order, 0);
        }
        for &i in &order {
            vote.points.extend_from_slice(set.location(i as usize));
            vote.meta.push((i, set.success(i as usize)));
        }
        vote
    }

    /// Builds the node for `order[..]`, which starts at `offset` in tree order.
    fn split(&mut self, set: &TrainingSet, order: &mut [u32], offset: usize) -> u32 {
        let id = self.nodes.len() as u32;
        self.nodes.push(VNode::Bucket {
            start: offset as u32,
            end: (offset + order.len()) as u32,
        });
        let split = if order.len() > BUCKET {
            median_split(&Positions(set), order)
        } else {
            None
        };
        let Some((dim, at, n_left)) = split else {
            return id;
        };
        let (l, r) = order.split_at_mut(n_left);
        let left = self.split(set, l, offset);
        let right = self.split(set, r, offset + n_left);
        self.nodes[id as usize] = VNode::Split {
            dim: dim as u32,
            at,
            left,
            right,
        };
        id
    }

    /// The majority outcome of the [`NEIGHBOURS`] exemplars nearest `query`,
    /// or `None` when the vote ties (fewer exemplars than that, evenly split)
    /// or there are none.
    pub(super) fn majority(&self, query: &[f64]) -> Option<bool> {
        self.nearest(query).majority()
    }

    /// The [`NEIGHBOURS`] exemplars nearest `query`, sorted; one search
    /// serves both a distance and the vote.
    pub(super) fn nearest(&self, query: &[f64]) -> Best {
        let mut best = Best::default();
        if !self.nodes.is_empty() {
            // Per-dimension distance from the query to the current cell,
            // so a far cell is pruned on its whole box, not on one plane.
            let mut offsets = [0.0; MAX_DIMS];
            match offsets.get_mut(..self.dims) {
                // The robot's maps have 2 to 4 attributes: a distance of
                // fixed length unrolls (benches/predict.rs: 15-25 % faster).
                Some(offsets) => match self.dims {
                    2 => self.search::<2>(0, query, offsets, 0.0, &mut best),
                    3 => self.search::<3>(0, query, offsets, 0.0, &mut best),
                    4 => self.search::<4>(0, query, offsets, 0.0, &mut best),
                    _ => self.search::<0>(0, query, offsets, 0.0, &mut best),
                },
                None => self.search::<0>(0, query, &mut vec![0.0; self.dims], 0.0, &mut best),
            }
        }
        best
    }

    /// Depth-first search of node `id`, whose cell lies at squared distance
    /// `cell` from `q` (`offsets` holds its per-dimension parts). `D` is the
    /// number of dimensions, or 0 for "any, read from `self.dims`".
    fn search<const D: usize>(&self, id: u32, q: &[f64], offsets: &mut [f64], cell: f64, best: &mut Best) {
        match self.nodes[id as usize] {
            VNode::Bucket { start, end } => {
                let (start, end) = (start as usize, end as usize);
                let dims = if D == 0 { self.dims } else { D };
                let points = self.points[start * dims..end * dims].chunks_exact(dims);
                for (x, &(order, success)) in points.zip(&self.meta[start..end]) {
                    let d2 = squared_distance(x, &q[..dims]);
                    if d2 <= best.bound() {
                        best.offer(Candidate { d2, order, success });
                    }
                }
            }
            VNode::Split { dim, at, left, right } => {
                let d = dim as usize;
                let diff = q[d] - at;
                let (near, far) = if diff < 0.0 { (left, right) } else { (right, left) };
                self.search::<D>(near, q, offsets, cell, best);
                let old = offsets[d];
                let far_cell = cell - old * old + diff * diff;
                if far_cell <= best.bound() {
                    offsets[d] = diff;
                    self.search::<D>(far, q, offsets, far_cell, best);
                    offsets[d] = old;
                }
            }
        }
    }
}

/// A training set seen as points indexed by position, for [`median_split`].
struct Positions<'a>(&'a TrainingSet);

impl Points for Positions<'_> {
    fn dims(&self) -> usize {
        self.0.dims()
    }
    fn point(&self, slot: u32) -> &[f64] {
        self.0.location(slot as usize)
    }
    fn id(&self, slot: u32) -> u64 {
        u64::from(slot)
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Candidate {
    d2: f64,
    order: u32,
    success: bool,
}

impl Candidate {
    fn before(&self, other: &Candidate) -> bool {
        (self.d2, self.order) < (other.d2, other.order)
    }
}

/// The nearest candidates so far, sorted.
#[derive(Default)]
pub(super) struct Best {
    found: [Candidate; NEIGHBOURS],
    len: usize,
}

impl Best {
    /// Squared distance to the `k`-th nearest (`1 <= k <= NEIGHBOURS`), or
    /// `None` with fewer exemplars.
    pub(super) fn kth_d2(&self, k: usize) -> Option<f64> {
        (k >= 1 && k <= self.len).then(|| self.found[k - 1].d2)
    }

    /// Their majority outcome, `None` on a tie or with none.
    pub(super) fn majority(&self) -> Option<bool> {
        let successes = self.found[..self.len].iter().filter(|c| c.success).count();
        let failures = self.len - successes;
        (successes != failures).then_some(successes > failures)
    }

    fn bound(&self) -> f64 {
        if self.len < NEIGHBOURS {
            f64::INFINITY
        } else {
            self.found[NEIGHBOURS - 1].d2
        }
    }

    fn offer(&mut self, c: Candidate) {
        if self.len == NEIGHBOURS && !c.before(&self.found[NEIGHBOURS - 1]) {
            return;
        }
        let mut at = self.len.min(NEIGHBOURS - 1);
        while at > 0 && c.before(&self.found[at - 1]) {
            self.found[at] = self.found[at - 1];
            at -= 1;
        }
        self.found[at] = c;
        self.len = (self.len + 1).min(NEIGHBOURS);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute_force(set: &TrainingSet, q: &[f64]) -> Option<bool> {
        let mut all: Vec<(f64, usize)> = (0..set.len())
            .map(|i| (squared_distance(set.location(i), q), i))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let voters = &all[..all.len().min(NEIGHBOURS)];
        let s = voters.iter().filter(|(_, i)| set.success(*i)).count();
        (2 * s != voters.len()).then_some(2 * s > voters.len())
    }

    #[test]
    fn the_vote_is_the_brute_force_majority() {
        let mut r = ChaCha8Rng::seed_from_u64(3);
        for (n, dims) in [(0, 2), (4, 2), (9, 1), (200, 2), (1000, 4), (300, 3), (400, 20)] {
            let mut set = TrainingSet::new(dims);
            for _ in 0..n {
                // A coarse grid makes many exact distance ties.
                let x: Vec<f64> = (0..dims)
                    .map(|_| f64::from(r.random_range(0..6u8)) / 5.0)
                    .collect();
                set.push(&x, r.random_bool(0.4)).unwrap();
            }
            let vote = Vote::build(&set);
            for _ in 0..300 {
                let q: Vec<f64> = (0..dims).map(|_| r.random_range(-0.2..1.2)).collect();
                assert_eq!(
                    vote.majority(&q),
                    brute_force(&set, &q),
                    "n {n} dims {dims} q {q:?}"
                );
            }
        }
    }

    #[test]
    fn coincident_exemplars_make_one_bucket() {
        let mut set = TrainingSet::new(2);
        for i in 0..20 {
            set.push(&[0.5, 0.5], i % 3 != 0).unwrap();
        }
        let vote = Vote::build(&set);
        assert_eq!(vote.nodes.len(), 1);
        // The first nine by position: six successes, three failures.
        assert_eq!(vote.majority(&[0.0, 0.0]), Some(true));
    }
}
