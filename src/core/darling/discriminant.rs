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
//! A leaf of at least [`MIN_SUPPORT`] exemplars answers; a smaller one is a
//! pocket of one or two trials, which under label noise is as likely a flipped
//! label as a real feature, so it leaves the answer to the vote.
//!
//! Cost: the exemplars are sorted once per axis and each split keeps every
//! axis order (a stable partition), so an axis candidate costs one scan of
//! the cell; only the discriminant's projections are sorted per cell, and
//! only when no axis cut is pure. Cells stop being split once pure or
//! smaller than [`MIN_SUPPORT`], so a build touches each exemplar a few
//! times (1.5 to 8 on the drift streams).

use nalgebra::{DMatrix, DVector};

use super::build::{ordered_bits, split_between};
use crate::core::exemplar::TrainingSet;

/// The smallest leaf whose label answers a query; smaller ones defer to the
/// vote of the nearest exemplars.
pub const MIN_SUPPORT: u32 = 8;
/// Cells this deep are not split further, a guard for the stack on
/// adversarial stores (a split halves a cell only on average).
const MAX_DEPTH: u32 = 64;
/// Bins the discriminant's projections are counted in; the cut is then
/// sought exactly among the projections either side of the best bin edge,
/// so only those are sorted.
const BINS: usize = 64;
/// Relative ridge added to the pooled scatter, so that a degenerate cell
/// (all exemplars on a line) still has a discriminant.
const RIDGE: f64 = 1e-9;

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

/// The least impure threshold over `keys` ([`ordered_bits`] of the
/// projections, ascending), between two neighbouring distinct projections:
/// (impurity, threshold).
///
/// Impurity is the Gini sum `s·f/n` over both sides, `s` and `f` their
/// successes and failures. Only boundary points are scored: cuts next to
/// which the outcome changes or a run of equal projections is mixed, since
/// a concave impurity is never least strictly inside a run of one outcome
/// (Fayyad and Irani, 1992). On a clean boundary that skips nearly every
/// division.
fn least_impure(keys: impl Iterator<Item = (u64, bool)>, n: usize, total: f64) -> Option<(f64, f64)> {
    least_impure_after(keys, (0.0, 0.0), n, total)
}

/// [`least_impure`] over a run of `keys` that `before` = (exemplars,
/// successes) of the cell precede; the cuts scored lie inside the run.
fn least_impure_after(
    keys: impl Iterator<Item = (u64, bool)>,
    before: (f64, f64),
    n: usize,
    total: f64,
) -> Option<(f64, f64)> {
    let n = n as f64;
    let score = |seen: f64, left: f64| {
        let (nr, sr) = (n - seen, total - left);
        left * (seen - left) / seen + sr * (nr - sr) / nr
    };
    let mut best: Option<(f64, u64, u64)> = None;
    let mut offer = |impurity: f64, below: u64, above: u64| {
        if best.is_none_or(|(b, _, _)| impurity < b) {
            best = Some((impurity, below, above));
        }
    };
    let (mut seen, mut left_successes) = before;
    let mut previous: Option<(u64, bool)> = None;
    // The run of equal projections being read has mixed outcomes.
    let mut run_mixed = false;
    // A cut between two pure runs of one outcome, scored only if the run
    // after it turns out mixed.
    let mut pending: Option<(f64, f64, u64, u64)> = None;
    for (key, success) in keys {
        if let Some((below, last)) = previous {
            if key > below {
                pending = None;
                if run_mixed || success != last {
                    offer(score(seen, left_successes), below, key);
                } else {
                    pending = Some((seen, left_successes, below, key));
                }
                run_mixed = false;
            } else if success != last {
                run_mixed = true;
                if let Some((at_seen, at_left, b, a)) = pending.take() {
                    offer(score(at_seen, at_left), b, a);
                }
            }
        }
        previous = Some((key, success));
        seen += 1.0;
        left_successes += f64::from(u8::from(success));
    }
    let (impurity, below, above) = best?;
    let at = split_between(from_ordered_bits(below), from_ordered_bits(above));
    Some((impurity, at))
}

/// [`least_impure`] over unsorted `keys` (projections as [`ordered_bits`],
/// the outcome in the lowest bit): counted in [`BINS`] equal bins, then
/// sorted and scanned only in the two non-empty bins either side of the
/// purest bin edge. Where the bins cannot split (one value, or a spread that
/// overflows), every key is sorted.
fn binned_least_impure(keys: &mut [u64], total: f64) -> Option<(f64, f64)> {
    let n = keys.len();
    let value = |k: u64| from_ordered_bits(k & !1);
    let (low, high) = keys
        .iter()
        .fold((u64::MAX, 0), |(a, b), &k| (a.min(k & !1), b.max(k & !1)));
    let (min, width) = (value(low), value(high) - value(low));
    let scale = BINS as f64 / width;
    let bin = |k: u64| (((value(k) - min) * scale) as usize).min(BINS - 1);
    let edge = (width > 0.0 && width.is_finite())
        .then(|| best_bin_edge(keys.iter().map(|&k| (bin(k), k & 1 == 1)), n, total))
        .flatten();
    let Some((a, b, before)) = edge else {
        keys.sort_unstable();
        return least_impure(keys.iter().map(|&k| (k & !1, k & 1 == 1)), n, total);
    };
    let near = partition_keys(keys, |k| {
        let at = bin(k);
        at == a || at == b
    });
    let run = &mut keys[..near];
    run.sort_unstable();
    least_impure_after(run.iter().map(|&k| (k & !1, k & 1 == 1)), before, n, total)
}

/// The purest edge between two neighbouring non-empty bins `a < b` over
/// `(bin, success)`, with the (exemplars, successes) in the bins below `a`.
fn best_bin_edge(
    binned: impl Iterator<Item = (usize, bool)>,
    n: usize,
    total: f64,
) -> Option<(usize, usize, (f64, f64))> {
    let mut counts = [(0.0f64, 0.0f64); BINS];
    for (b, success) in binned {
        counts[b].0 += 1.0;
        counts[b].1 += f64::from(u8::from(success));
    }
    let n = n as f64;
    // (exemplars, successes) below the last non-empty bin, and through it.
    let (mut below, mut through) = ((0.0, 0.0), (0.0, 0.0));
    let mut last: Option<usize> = None;
    let mut best: Option<(f64, usize, usize, (f64, f64))> = None;
    for (b, &(count, successes)) in counts.iter().enumerate().filter(|(_, c)| c.0 > 0.0) {
        if let Some(a) = last {
            let (seen, left) = through;
            let (nr, sr) = (n - seen, total - left);
            let impurity = left * (seen - left) / seen + sr * (nr - sr) / nr;
            if best.is_none_or(|(i, ..)| impurity < i) {
                best = Some((impurity, a, b, below));
            }
        }
        below = through;
        through = (through.0 + count, through.1 + successes);
        last = Some(b);
    }
    best.map(|(_, a, b, below)| (a, b, below))
}

/// Moves the keys for which `near` holds to the front; returns their count.
fn partition_keys(keys: &mut [u64], near: impl Fn(u64) -> bool) -> usize {
    let mut n = 0;
    for i in 0..keys.len() {
        if near(keys[i]) {
            keys.swap(n, i);
            n += 1;
        }
    }
    n
}

/// The inverse of [`ordered_bits`].
fn from_ordered_bits(bits: u64) -> f64 {
    if bits >> 63 == 1 {
        f64::from_bits(bits & !(1 << 63))
    } else {
        f64::from_bits(!bits)
    }
}

/// Fisher's discriminant of the cell, `S_w^-1 (mean_success - mean_failure)`,
/// normalised; `None` if it is not finite.
///
/// One pass gathers each outcome's count, sum and sum of outer products,
/// taken about the first member so that coordinates far from the origin
/// lose no precision to the subtraction of the means.
fn fisher_direction(set: &TrainingSet, members: &[Entry], moments: &mut Vec<f64>) -> Option<Vec<f64>> {
    let d = set.dims();
    let origin = set.location(members.first()?.index as usize);
    // Per outcome: count, d sums, d·d products (upper triangle used).
    let stride = 1 + d + d * d;
    moments.clear();
    moments.resize(2 * stride, 0.0);
    // The robot's maps have 2 to 4 attributes: fixed-size accumulators
    // unroll (the pass is most of a build's cost over a curved boundary).
    match d {
        2 => accumulate::<2>(set, members, origin, moments),
        3 => accumulate::<3>(set, members, origin, moments),
        4 => accumulate::<4>(set, members, origin, moments),
        _ => accumulate_any(set, members, origin, moments),
    }
    let (failure, success) = moments.split_at(stride);
    let mean = |m: &[f64], r: usize| m[1 + r] / m[0];
    // Pooled within-outcome scatter: sum over outcomes of S - n·mean·meanᵀ.
    let pooled = |r: usize, k: usize| {
        let (r, k) = (r.min(k), r.max(k));
        [failure, success]
            .iter()
            .map(|m| m[1 + d + r * d + k] - m[0] * mean(m, r) * mean(m, k))
            .sum::<f64>()
    };
    let trace: f64 = (0..d).map(|k| pooled(k, k)).sum();
    let ridge = RIDGE * trace / d as f64 + f64::MIN_POSITIVE;
    let scatter = DMatrix::from_fn(d, d, |r, k| pooled(r, k) + if r == k { ridge } else { 0.0 });
    let gap = DVector::from_fn(d, |r, _| mean(success, r) - mean(failure, r));
    let w = scatter.cholesky()?.solve(&gap);
    let norm = w.norm();
    (norm.is_finite() && norm > 0.0).then(|| w.iter().map(|v| v / norm).collect())
}

/// Adds each member's count, coordinates and products (about `origin`)
/// to `moments`, laid out per outcome as count, D sums, D·D products.
fn accumulate<const D: usize>(set: &TrainingSet, members: &[Entry], origin: &[f64], moments: &mut [f64]) {
    let mut count = [0.0; 2];
    let mut sums = [[0.0; D]; 2];
    let mut products = [[[0.0; D]; D]; 2];
    let origin: [f64; D] = origin.try_into().expect("D attributes");
    for e in members {
        let c = usize::from(e.success);
        let x: [f64; D] = set.location(e.index as usize).try_into().expect("D attributes");
        let x: [f64; D] = std::array::from_fn(|r| x[r] - origin[r]);
        count[c] += 1.0;
        for r in 0..D {
            sums[c][r] += x[r];
            for k in r..D {
                products[c][r][k] += x[r] * x[k];
            }
        }
    }
    for (c, m) in moments.chunks_exact_mut(1 + D + D * D).enumerate() {
        m[0] = count[c];
        m[1..=D].copy_from_slice(&sums[c]);
        for r in 0..D {
            m[1 + D + r * D..1 + D + (r + 1) * D].copy_from_slice(&products[c][r]);
        }
    }
}

/// [`accumulate`] for any number of attributes.
fn accumulate_any(set: &TrainingSet, members: &[Entry], origin: &[f64], moments: &mut [f64]) {
    let d = set.dims();
    let stride = 1 + d + d * d;
    for e in members {
        let m = &mut moments[usize::from(e.success) * stride..][..stride];
        m[0] += 1.0;
        let x = set.location(e.index as usize);
        for r in 0..d {
            let xr = x[r] - origin[r];
            m[1 + r] += xr;
            for k in r..d {
                m[1 + d + r * d + k] += xr * (x[k] - origin[k]);
            }
        }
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

    #[test]
    fn unrolled_moments_equal_the_general_ones() {
        for dims in 2..=4 {
            let set = uniform_set(300, dims, 7, |x| x[0] > 0.5);
            let members: Vec<Entry> = (0..300u32)
                .map(|index| Entry {
                    key: 0,
                    index,
                    success: set.success(index as usize),
                })
                .collect();
            let origin = set.location(0).to_vec();
            let stride = 1 + dims + dims * dims;
            let (mut unrolled, mut general) = (vec![0.0; 2 * stride], vec![0.0; 2 * stride]);
            match dims {
                2 => accumulate::<2>(&set, &members, &origin, &mut unrolled),
                3 => accumulate::<3>(&set, &members, &origin, &mut unrolled),
                _ => accumulate::<4>(&set, &members, &origin, &mut unrolled),
            }
            accumulate_any(&set, &members, &origin, &mut general);
            for (u, g) in unrolled.iter().zip(&general) {
                assert!((u - g).abs() <= 1e-12 * g.abs().max(1.0), "{dims}-D: {u} vs {g}");
            }
        }
    }

    #[test]
    fn scoring_boundary_points_only_finds_the_least_impurity_of_all_cuts() {
        let mut r = ChaCha8Rng::seed_from_u64(6);
        for case in 0..500 {
            let n = r.random_range(2..40);
            // Few distinct values, so that runs of equal projections are common.
            let mut keys: Vec<(f64, bool)> = (0..n)
                .map(|_| (f64::from(r.random_range(0..8u8)), r.random_bool(0.5)))
                .collect();
            keys.sort_by(|a, b| a.0.total_cmp(&b.0));
            let total = keys.iter().filter(|k| k.1).count() as f64;
            if total == 0.0 || total == n as f64 {
                // A pure cell is never split.
                continue;
            }
            let brute = (1..n)
                .filter(|&i| keys[i].0 > keys[i - 1].0)
                .map(|i| {
                    let (l, rt) = keys.split_at(i);
                    let s = |side: &[(f64, bool)]| {
                        let s = side.iter().filter(|k| k.1).count() as f64;
                        s * (side.len() as f64 - s) / side.len() as f64
                    };
                    s(l) + s(rt)
                })
                .fold(None, |b: Option<f64>, v| Some(b.map_or(v, |b| b.min(v))));
            let bits = keys.iter().map(|&(v, s)| (ordered_bits(v), s));
            let found = least_impure(bits, n, total).map(|(impurity, _)| impurity);
            match (brute, found) {
                (Some(b), Some(f)) => assert!((b - f).abs() < 1e-12, "case {case}: {b} vs {f} over {keys:?}"),
                (b, f) => assert_eq!(b, f, "case {case}"),
            }
        }
    }
}
