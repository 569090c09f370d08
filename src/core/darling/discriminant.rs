//! The improved variant's boundary: a tree of class-aware splits, axis-parallel
//! or along a linear discriminant (the paper's §4: "embed decision trees that
//! use non-axis parallel splits … or linear discriminants").
//!
//! The DARLING regions are cut where the exemplars lie, not where the outcome
//! changes, so near a boundary they end in boxes of one or two exemplars and a
//! vote of the nearest exemplars ([`super::vote`]) has to place the boundary.
//! A vote places it to within the spacing of the store; a split chosen from
//! the outcomes places it between the nearest exemplars of either side. This
//! tree splits, from the whole store down, wherever the outcomes are mixed:
//! at the axis-parallel threshold or at the threshold along Fisher's linear
//! discriminant, whichever leaves the fewer mixed pairs (Gini impurity), an
//! axis split winning ties because its threshold is exact for a boundary that
//! is. It stops where a cell is pure.
//!
//! A pure leaf of at least [`MIN_SUPPORT`] exemplars answers; a smaller one
//! is a pocket of one or two trials, which under label noise is as likely a
//! flipped label as a real feature, so it leaves the answer to the vote, as
//! does a mixed leaf (exemplars no cut separates).
//!
//! Cost: the exemplars are sorted once per axis and each split keeps every
//! axis order (a stable partition), so an axis candidate costs one scan of
//! the cell ([`impurity`]); the discriminant ([`fisher`]) is sought only
//! where no axis cut is pure, and its projections are binned so that only a
//! few are sorted. Cells stop being split once pure or smaller than
//! [`MIN_SUPPORT`], so a build touches each exemplar a few times (1.5 to 8
//! on the drift streams).

mod fisher;
mod impurity;

use super::build::ordered_bits;
use crate::core::exemplar::TrainingSet;
use fisher::fisher_direction;
use impurity::{binned_least_impure, least_impure};

/// The smallest leaf whose label answers a query; smaller ones defer to the
/// vote of the nearest exemplars.
pub const MIN_SUPPORT: u32 = 8;
/// Cells this deep are not split further, a guard for the stack on
/// adversarial stores (a split halves a cell only on average).
const MAX_DEPTH: u32 = 64;
#[derive(Debug, Clone, Copy, PartialEq)]
enum DNode {
    /// A query goes left iff `q[dim] < at`.
    Axis {
        dim: u32,
        at: f64,
        left: u32,
        right: u32,
    },
    /// A query goes left iff `w · q < at`, `w` at `normals[start..start + dims]`.
    Oblique {
        start: u32,
        at: f64,
        left: u32,
        right: u32,
    },
    /// A cell the splits stopped in.
    Leaf { successes: u32, support: u32 },
}

/// Class-aware splits over a training set.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Discriminant {
    dims: usize,
    nodes: Vec<DNode>,
    normals: Vec<f64>,
}

/// A split chosen for one cell: its direction, threshold and impurity.
#[derive(Debug, Clone, PartialEq)]
struct Cut {
    direction: Direction,
    at: f64,
    impurity: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Direction {
    Axis(usize),
    Oblique(Vec<f64>),
}

impl Direction {
    fn project(&self, x: &[f64]) -> f64 {
        match self {
            Direction::Axis(d) => x[*d],
            Direction::Oblique(w) => dot(w, x),
        }
    }
}

/// One exemplar in one axis order: the coordinate it is sorted by, carried
/// along so that a scan reads the order alone.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// The coordinate as [`ordered_bits`]: integer order is the order of the values.
    key: u64,
    index: u32,
    success: bool,
}

/// Working state of one build.
struct Builder<'a> {
    set: &'a TrainingSet,
    tree: Discriminant,
    /// Per axis, the exemplars in the order of that coordinate; a cell is
    /// the same range of every axis's order.
    orders: Vec<Vec<Entry>>,
    /// Per exemplar: whether the split being applied sends it left.
    left: Vec<bool>,
    /// Scratch: the right part of a stable partition, and projections.
    right: Vec<Entry>,
    /// Projections on the discriminant as [`ordered_bits`], the outcome in
    /// the lowest bit, so that one integer sort orders them.
    keys: Vec<u64>,
    /// Scratch for [`fisher_direction`].
    moments: Vec<f64>,
}

impl Discriminant {
    pub(super) fn build(set: &TrainingSet) -> Self {
        let n = u32::try_from(set.len()).expect("a training set holds fewer than 2^32 exemplars");
        let orders = (0..set.dims())
            .map(|d| {
                let mut o: Vec<Entry> = (0..n)
                    .map(|index| Entry {
                        key: ordered_bits(set.location(index as usize)[d]),
                        index,
                        success: set.success(index as usize),
                    })
                    .collect();
                o.sort_unstable_by_key(|e| e.key);
                o
            })
            .collect();
        let mut b = Builder {
            set,
            tree: Self {
                dims: set.dims(),
                nodes: Vec::new(),
                normals: Vec::new(),
            },
            orders,
            left: vec![false; set.len()],
            right: Vec::with_capacity(set.len()),
            keys: Vec::with_capacity(set.len()),
            moments: Vec::new(),
        };
        b.grow(0, set.len(), 0);
        b.tree
    }

    /// The label of the leaf `query` falls in, or `None` where that leaf
    /// holds fewer than [`MIN_SUPPORT`] exemplars or mixed outcomes.
    pub(super) fn decide(&self, query: &[f64]) -> Option<bool> {
        let mut id = 0usize;
        loop {
            match *self.nodes.get(id)? {
                DNode::Axis { dim, at, left, right } => {
                    id = if query[dim as usize] < at { left } else { right } as usize;
                }
                DNode::Oblique {
                    start,
                    at,
                    left,
                    right,
                } => {
                    let w = &self.normals[start as usize..start as usize + self.dims];
                    id = if dot(w, query) < at { left } else { right } as usize;
                }
                DNode::Leaf { successes, support } => {
                    let pure = successes == 0 || successes == support;
                    return (support >= MIN_SUPPORT && pure).then_some(successes > 0);
                }
            }
        }
    }
}

impl Builder<'_> {
    /// Builds the node for the cell `lo..hi` of the axis orders; returns its id.
    fn grow(&mut self, lo: usize, hi: usize, depth: u32) -> u32 {
        let id = self.tree.nodes.len() as u32;
        let successes = self.orders[0][lo..hi].iter().filter(|e| e.success).count() as u32;
        let support = (hi - lo) as u32;
        self.tree.nodes.push(DNode::Leaf { successes, support });
        let mixed = successes > 0 && successes < support;
        // Every leaf below a cell smaller than MIN_SUPPORT defers to the vote.
        if !mixed || support < MIN_SUPPORT || depth >= MAX_DEPTH {
            return id;
        }
        let Some(cut) = self.best_cut(lo, hi, successes) else {
            return id;
        };
        let mid = self.apply(lo, hi, &cut);
        if mid == lo || mid == hi {
            // A threshold from a rounded projection that separated nothing.
            return id;
        }
        let left = self.grow(lo, mid, depth + 1);
        let right = self.grow(mid, hi, depth + 1);
        let (at, node) = (cut.at, &mut self.tree);
        node.nodes[id as usize] = match cut.direction {
            Direction::Axis(dim) => DNode::Axis {
                dim: dim as u32,
                at,
                left,
                right,
            },
            Direction::Oblique(w) => {
                let start = node.normals.len() as u32;
                node.normals.extend_from_slice(&w);
                DNode::Oblique {
                    start,
                    at,
                    left,
                    right,
                }
            }
        };
        id
    }

    /// The purest axis cut, or the cut along the discriminant where that is
    /// strictly purer; `None` when no direction separates any exemplars.
    fn best_cut(&mut self, lo: usize, hi: usize, successes: u32) -> Option<Cut> {
        let set = self.set;
        let total = f64::from(successes);
        let mut best: Option<Cut> = None;
        for (dim, order) in self.orders.iter().enumerate() {
            let keys = order[lo..hi].iter().map(|e| (e.key, e.success));
            if let Some((impurity, at)) = least_impure(keys, hi - lo, total)
                && best.as_ref().is_none_or(|b| impurity < b.impurity)
            {
                best = Some(Cut {
                    direction: Direction::Axis(dim),
                    at,
                    impurity,
                });
            }
        }
        let failures = (hi - lo) as u32 - successes;
        let axis_is_pure = best.as_ref().is_some_and(|b| b.impurity == 0.0);
        if set.dims() < 2 || successes < 2 || failures < 2 || axis_is_pure {
            return best;
        }
        let Some(w) = fisher_direction(set, &self.orders[0][lo..hi], &mut self.moments) else {
            return best;
        };
        self.keys.clear();
        let members = &self.orders[0][lo..hi];
        self.keys.extend(members.iter().map(|e| {
            let key = ordered_bits(dot(&w, set.location(e.index as usize))) & !1;
            key | u64::from(e.success)
        }));
        let (impurity, at) = binned_least_impure(&mut self.keys, total)?;
        // Strictly purer only: an axis cut is exact where the boundary is axis-parallel.
        if best.as_ref().is_none_or(|b| impurity < b.impurity * (1.0 - 1e-9)) {
            best = Some(Cut {
                direction: Direction::Oblique(w),
                at,
                impurity,
            });
        }
        best
    }

    /// Splits the cell `lo..hi` of every axis order by `cut`, stably; returns
    /// where the right part starts.
    fn apply(&mut self, lo: usize, hi: usize, cut: &Cut) -> usize {
        let set = self.set;
        for e in &self.orders[0][lo..hi] {
            self.left[e.index as usize] = cut.direction.project(set.location(e.index as usize)) < cut.at;
        }
        let mut mid = lo;
        for order in &mut self.orders {
            self.right.clear();
            mid = lo;
            for k in lo..hi {
                let e = order[k];
                if self.left[e.index as usize] {
                    order[mid] = e;
                    mid += 1;
                } else {
                    self.right.push(e);
                }
            }
            order[mid..hi].copy_from_slice(&self.right);
        }
        mid
    }
}

fn dot(w: &[f64], x: &[f64]) -> f64 {
    w.iter().zip(x).map(|(a, b)| a * b).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn uniform_set(n: usize, dims: usize, seed: u64, concept: impl Fn(&[f64]) -> bool) -> TrainingSet {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        let mut set = TrainingSet::new(dims);
        for _ in 0..n {
            let x: Vec<f64> = (0..dims).map(|_| r.random::<f64>()).collect();
            set.push(&x, concept(&x)).unwrap();
        }
        set
    }

    /// The cut between the nearest exemplars either side of `boundary`
    /// along `dim`.
    fn gap(set: &TrainingSet, dim: usize, boundary: f64) -> (f64, f64) {
        let xs = (0..set.len()).map(|i| set.location(i)[dim]);
        let below = xs.clone().filter(|&v| v < boundary).fold(f64::MIN, f64::max);
        let above = xs.filter(|&v| v >= boundary).fold(f64::MAX, f64::min);
        (below, above)
    }

    #[test]
    fn an_axis_parallel_boundary_is_cut_between_the_nearest_exemplars_either_side() {
        let set = uniform_set(1000, 2, 1, |x| x[0] < 0.37);
        let tree = Discriminant::build(&set);
        let (below, above) = gap(&set, 0, 0.37);
        assert!(above - below < 0.01, "gap {below}..{above}");
        // One cut, exactly in the gap: both queries beside it are right.
        assert_eq!(tree.nodes.len(), 3);
        for y in [0.05, 0.5, 0.95] {
            assert_eq!(tree.decide(&[below, y]), Some(true));
            assert_eq!(tree.decide(&[above, y]), Some(false));
        }
    }

    #[test]
    fn an_oblique_boundary_is_cut_along_the_discriminant() {
        let concept = |x: &[f64]| x.iter().sum::<f64>() > 2.0;
        let set = uniform_set(2000, 4, 2, concept);
        let tree = Discriminant::build(&set);
        assert!(tree.nodes.iter().any(|n| matches!(n, DNode::Oblique { .. })));
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let (mut wrong, mut decided) = (0, 0);
        for _ in 0..2000 {
            let q: Vec<f64> = (0..4).map(|_| r.random::<f64>()).collect();
            if let Some(answer) = tree.decide(&q) {
                decided += 1;
                wrong += usize::from(answer != concept(&q));
            }
        }
        // An axis-parallel staircase at this density errs on about 10 %
        // of the points it decides (measured: 0.127 for the rotation stream).
        assert!(decided > 1800, "decided {decided}");
        assert!(wrong * 100 < decided, "wrong {wrong} of {decided}");
    }

    #[test]
    fn small_or_mixed_leaves_leave_the_answer_to_the_vote() {
        // Seven exemplars: smaller than a deciding leaf.
        let set = uniform_set(7, 2, 4, |x| x[0] < 0.5);
        assert_eq!(Discriminant::build(&set).decide(&[0.1, 0.1]), None);
        // Twenty coincident exemplars with both outcomes: no cut separates them.
        let mut set = TrainingSet::new(2);
        for i in 0..20 {
            set.push(&[0.5, 0.5], i % 3 == 0).unwrap();
        }
        let tree = Discriminant::build(&set);
        assert_eq!(tree.nodes.len(), 1);
        assert_eq!(tree.decide(&[0.5, 0.5]), None);
        // An empty set answers nothing.
        assert_eq!(Discriminant::build(&TrainingSet::new(3)).decide(&[0.0; 3]), None);
    }

    #[test]
    fn every_exemplar_of_a_deciding_leaf_is_decided_as_its_outcome() {
        let set = uniform_set(1500, 2, 5, |x| (x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2) < 0.1);
        let tree = Discriminant::build(&set);
        for i in 0..set.len() {
            if let Some(answer) = tree.decide(set.location(i)) {
                assert_eq!(answer, set.success(i), "exemplar {i}");
            }
        }
    }
}
