//! Reference implementations and seeded data for the oracle tests and the
//! benchmarks (feature `test-utils`).
//!
//! [`NaiveStore`] and [`NaiveTree`] are written straight from the algorithm's
//! specification, sharing nothing with the optimised core but its small pure
//! formulas (eq. 2's [`wilson_interval`], eq. 4's
//! [`forgetting_coefficient`], [`neighbourhood_size`]), which have their own
//! tests against independently computed values. Everything else — neighbour
//! search, tree construction, descent — is done the obvious way: sort
//! everything, allocate freely, recurse. They exist to be obviously right,
//! so that the optimised [`ExemplarStore`](crate::core::ExemplarStore) and
//! [`DarlingTree`](crate::core::DarlingTree) can be checked against them bit
//! for bit and benchmarked against them in the same run.
//!
//! The generators are seeded [`ChaCha8Rng`] streams, so a failing oracle case
//! or a benchmark input is reproducible from its seed alone.

use std::io::{self, Write};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::core::forgetting::{Forgotten, forgetting_coefficient, neighbourhood_size};
use crate::core::{Exemplar, Interval, LearnerValidParams, TrainingSet, wilson_interval};
use crate::gripper::{
    Approach, FingerState, GraspSimulator, ObjectDistribution, Orientation, ParallelJawGripper,
    SelectionMapDef,
};

/// One exemplar of a [`NaiveStore`], owning its location.
#[derive(Debug, Clone, PartialEq)]
pub struct NaiveExemplar {
    /// Insertion sequence number.
    pub id: u64,
    /// Attribute values.
    pub location: Vec<f64>,
    /// Outcome.
    pub success: bool,
    /// Forgetting weight.
    pub weight: f64,
}

/// The forgetting store of eq. 3 and 4 as a plain `Vec`, with brute-force
/// neighbour search: every observation computes the squared distance to
/// every stored exemplar and sorts them all.
#[derive(Debug, Clone)]
pub struct NaiveStore {
    dims: usize,
    exemplars: Vec<NaiveExemplar>,
    next_id: u64,
}

impl NaiveStore {
    /// An empty store over `dims` attributes.
    pub fn new(dims: usize) -> Self {
        Self {
            dims,
            exemplars: Vec::new(),
            next_id: 0,
        }
    }

    /// A store holding copies of `exemplars`, whose next id is `next_id`.
    ///
    /// Lets a benchmark start the naive store from the steady state the
    /// optimised one reached, instead of spending minutes getting there by
    /// brute force.
    pub fn from_exemplars<'a>(
        dims: usize,
        next_id: u64,
        exemplars: impl IntoIterator<Item = Exemplar<'a>>,
    ) -> Self {
        let mut exemplars: Vec<NaiveExemplar> = exemplars
            .into_iter()
            .map(|e| NaiveExemplar {
                id: e.id,
                location: e.location.to_vec(),
                success: e.success,
                weight: e.weight,
            })
            .collect();
        exemplars.sort_by_key(|e| e.id);
        Self {
            dims,
            exemplars,
            next_id,
        }
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Number of stored exemplars N.
    pub fn len(&self) -> usize {
        self.exemplars.len()
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.exemplars.is_empty()
    }

    /// The stored exemplars, oldest first.
    pub fn exemplars(&self) -> &[NaiveExemplar] {
        &self.exemplars
    }

    /// The `m` nearest exemplars of `query` as (squared distance, index into
    /// [`exemplars`](Self::exemplars)), nearest first, ties older first.
    pub fn nearest(&self, query: &[f64], m: usize) -> Vec<(f64, usize)> {
        let mut all: Vec<(f64, u64, usize)> = self
            .exemplars
            .iter()
            .enumerate()
            .map(|(i, e)| (naive_squared_distance(query, &e.location), e.id, i))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.truncate(m);
        all.into_iter().map(|(d2, _, i)| (d2, i)).collect()
    }

    /// One step of §3: decay the m nearest exemplars of `location` by eq. 4,
    /// delete those whose weight fell below θ, then store `location` with
    /// weight 1. Returns the new exemplar's id and what was forgotten.
    ///
    /// The input is trusted (the oracle tests feed both stores the same
    /// finite points of the right length).
    pub fn observe(
        &mut self,
        location: &[f64],
        success: bool,
        params: &LearnerValidParams,
    ) -> (u64, Forgotten) {
        let mut forgotten = Forgotten {
            decayed: 0,
            deleted: 0,
        };
        let n = self.exemplars.len();
        if n > 0 {
            let m = neighbourhood_size(n, params.beta());
            let neighbours = self.nearest(location, m);
            let d2_m = neighbours.last().map_or(0.0, |&(d2, _)| d2);
            for &(d2, i) in &neighbours {
                self.exemplars[i].weight *= forgetting_coefficient(d2, d2_m, params.tau());
            }
            forgotten.decayed = neighbours.len();
            let before = self.exemplars.len();
            self.exemplars.retain(|e| e.weight >= params.theta());
            forgotten.deleted = before - self.exemplars.len();
        }
        let id = self.next_id;
        self.next_id += 1;
        self.exemplars.push(NaiveExemplar {
            id,
            location: location.to_vec(),
            success,
            weight: 1.0,
        });
        (id, forgotten)
    }

    /// Locations and outcomes, oldest first, for building a tree.
    pub fn training_set(&self) -> TrainingSet {
        let mut set = TrainingSet::with_capacity(self.dims, self.len());
        for e in &self.exemplars {
            set.push(&e.location, e.success)
                .expect("stored locations are finite and of the store's length");
        }
        set
    }
}

/// Squared Euclidean distance summed in dimension order: the spec's metric,
/// in the summation order that makes results reproducible to the bit.
fn naive_squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (x, y) in a.iter().zip(b) {
        sum += (x - y) * (x - y);
    }
    sum
}

/// The label of one region of a [`NaiveTree`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaiveLabel {
    /// Predicted feasible.
    pub feasible: bool,
    /// Successes in the region.
    pub successes: u32,
    /// Exemplars in the region.
    pub support: u32,
    /// Interval of eq. 2; `None` for an empty region.
    pub interval: Option<Interval>,
}

/// What a [`NaiveTree`] says about a query, with the box of its region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaivePrediction<'t> {
    /// The region's label.
    pub label: NaiveLabel,
    /// Lower corner of the region.
    pub lower: &'t [f64],
    /// Upper corner of the region.
    pub upper: &'t [f64],
}

#[derive(Debug, Clone)]
enum NaiveKind {
    Kd {
        dim: usize,
        threshold: f64,
        left: Box<NaiveNode>,
        right: Box<NaiveNode>,
    },
    Quad {
        dims: Vec<usize>,
        mids: Vec<f64>,
        children: Vec<NaiveNode>,
    },
    Leaf(NaiveLabel),
}

#[derive(Debug, Clone)]
struct NaiveNode {
    lower: Vec<f64>,
    upper: Vec<f64>,
    kind: NaiveKind,
}

type Point = (Vec<f64>, bool);

/// The DARLING tree built by direct recursion from the specification: a k-D
/// tree whose nodes fully sort their exemplars to find the median, with 2^k
/// trees grown in its leaves while the interval is indeterminate (figs. 3, 4).
///
/// Each node owns its box and its children (`Box`/`Vec`), and each exemplar
/// is copied into every node on its path, so nothing is shared or reused.
#[derive(Debug, Clone)]
pub struct NaiveTree {
    dims: usize,
    root: NaiveNode,
}

impl NaiveTree {
    /// Builds and labels the tree over the exemplars of `set`.
    pub fn build(set: &TrainingSet, params: &LearnerValidParams) -> Self {
        let dims = set.dims();
        let points: Vec<Point> = (0..set.len())
            .map(|i| (set.location(i).to_vec(), set.success(i)))
            .collect();
        // Root box: per-dimension [min, max] of the stored points (zeros when
        // there are none, so that an empty tree still has a box).
        let (lower, upper) = if points.is_empty() {
            (vec![0.0; dims], vec![0.0; dims])
        } else {
            extent(&points, dims)
        };
        Self {
            dims,
            root: kd(points, lower, upper, params),
        }
    }

    /// Number of attributes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Descends to the region of `query`: left iff the coordinate is below a
    /// k-D threshold, upper half iff it is at or above a 2^k midpoint.
    pub fn predict(&self, query: &[f64]) -> NaivePrediction<'_> {
        let mut node = &self.root;
        loop {
            match &node.kind {
                NaiveKind::Kd {
                    dim,
                    threshold,
                    left,
                    right,
                } => node = if query[*dim] < *threshold { left } else { right },
                NaiveKind::Quad { dims, mids, children } => {
                    let mut code = 0;
                    for (bit, (&d, &mid)) in dims.iter().zip(mids).enumerate() {
                        if query[d] >= mid {
                            code |= 1 << bit;
                        }
                    }
                    node = &children[code];
                }
                NaiveKind::Leaf(label) => {
                    return NaivePrediction {
                        label: *label,
                        lower: &node.lower,
                        upper: &node.upper,
                    };
                }
            }
        }
    }

    /// Every labelled region with its box, depth first.
    pub fn leaves(&self) -> Vec<NaivePrediction<'_>> {
        fn walk<'t>(node: &'t NaiveNode, out: &mut Vec<NaivePrediction<'t>>) {
            match &node.kind {
                NaiveKind::Kd { left, right, .. } => {
                    walk(left, out);
                    walk(right, out);
                }
                NaiveKind::Quad { children, .. } => children.iter().for_each(|c| walk(c, out)),
                NaiveKind::Leaf(label) => out.push(NaivePrediction {
                    label: *label,
                    lower: &node.lower,
                    upper: &node.upper,
                }),
            }
        }
        let mut out = Vec::new();
        walk(&self.root, &mut out);
        out
    }
}

fn extent(points: &[Point], dims: usize) -> (Vec<f64>, Vec<f64>) {
    let mut lower = vec![f64::INFINITY; dims];
    let mut upper = vec![f64::NEG_INFINITY; dims];
    for (p, _) in points {
        for d in 0..dims {
            lower[d] = lower[d].min(p[d]);
            upper[d] = upper[d].max(p[d]);
        }
    }
    (lower, upper)
}

/// The split point of a box side, as the tree defines it: halves added, so
/// no finite pair overflows.
fn midpoint(lo: f64, hi: f64) -> f64 {
    lo / 2.0 + hi / 2.0
}

/// The threshold between two distinct sorted values `below < above`: their
/// midpoint, or `above` when rounding puts the midpoint on `below`.
fn between(below: f64, above: f64) -> f64 {
    let t = midpoint(below, above);
    if t > below && t <= above { t } else { above }
}

/// A k-D node: splits while it holds at least 2·b exemplars whose spread is
/// positive, on the dimension of greatest spread (ties: lowest index), at the
/// median; otherwise it is a k-D leaf and is labelled.
fn kd(mut points: Vec<Point>, lower: Vec<f64>, upper: Vec<f64>, params: &LearnerValidParams) -> NaiveNode {
    let dims = lower.len();
    let n = points.len();
    if n >= 2 * params.bin_size().get() {
        let (lo, hi) = extent(&points, dims);
        let mut dim = 0;
        for d in 1..dims {
            if hi[d] - lo[d] > hi[dim] - lo[dim] {
                dim = d;
            }
        }
        if hi[dim] - lo[dim] > 0.0 {
            points.sort_by(|a, b| a.0[dim].total_cmp(&b.0[dim]));
            let half = n / 2;
            let below = points[half - 1].0[dim];
            let above = points[half].0[dim];
            let threshold = if below < above {
                between(below, above)
            } else {
                tied_threshold(&points, dim, above, half)
            };
            let (left, right): (Vec<Point>, Vec<Point>) =
                points.into_iter().partition(|p| p.0[dim] < threshold);
            let mut left_upper = upper.clone();
            left_upper[dim] = threshold;
            let mut right_lower = lower.clone();
            right_lower[dim] = threshold;
            return NaiveNode {
                kind: NaiveKind::Kd {
                    dim,
                    threshold,
                    left: Box::new(kd(left, lower.clone(), left_upper, params)),
                    right: Box::new(kd(right, right_lower, upper.clone(), params)),
                },
                lower,
                upper,
            };
        }
    }
    label(points, lower, upper, 0, params)
}

/// When both middle values equal `m`, the split goes next to the run of
/// `m`s: below it (left gets the values < m) or above it (left gets the
/// values <= m), whichever leaves the left side closer to `half`, below on a
/// tie. `points` is sorted on `dim`; the spread is positive, so at least one
/// side exists.
fn tied_threshold(points: &[Point], dim: usize, m: f64, half: usize) -> f64 {
    let n_below = points.iter().filter(|p| p.0[dim] < m).count();
    let n_up_to = points.iter().filter(|p| p.0[dim] <= m).count();
    let below = (n_below > 0).then(|| points[n_below - 1].0[dim]);
    let above = (n_up_to < points.len()).then(|| points[n_up_to].0[dim]);
    match (below, above) {
        (Some(b), Some(_)) if half.abs_diff(n_below) <= n_up_to.abs_diff(half) => between(b, m),
        (Some(_), Some(a)) => between(m, a),
        (Some(b), None) => between(b, m),
        (None, Some(a)) => between(m, a),
        (None, None) => unreachable!("positive spread"),
    }
}

/// Labels a region (fig. 4): success if p− > p_min, failure if p+ < p_max,
/// otherwise — unless it holds fewer than 2 exemplars, is at `max_depth`, or
/// has no side of positive width — a 2^s split at the box midpoint whose
/// children are labelled with the exemplars inside them. At those limits the
/// majority decides. An empty region is a failure with no interval.
fn label(
    points: Vec<Point>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    depth: u32,
    params: &LearnerValidParams,
) -> NaiveNode {
    let n = points.len() as u32;
    let x = points.iter().filter(|p| p.1).count() as u32;
    let leaf = |feasible, interval| {
        NaiveKind::Leaf(NaiveLabel {
            feasible,
            successes: x,
            support: n,
            interval,
        })
    };
    let Some(interval) = wilson_interval(u64::from(x), u64::from(n), params.coefficient()) else {
        return NaiveNode {
            kind: leaf(false, None),
            lower,
            upper,
        };
    };
    let kind = if interval.lower > params.p_min() {
        leaf(true, Some(interval))
    } else if interval.upper < params.p_max() {
        leaf(false, Some(interval))
    } else {
        let dims = quad_dims(&lower, &upper, params.max_split_dims().get());
        if n < 2 || depth >= params.max_depth() || dims.is_empty() {
            leaf(2 * x > n, Some(interval))
        } else {
            return quad(points, lower, upper, dims, depth, params);
        }
    };
    NaiveNode { kind, lower, upper }
}

/// The sides a 2^s split halves: those of positive width, or, when there are
/// more than `limit`, the `limit` widest (ties: lowest index), in index order.
fn quad_dims(lower: &[f64], upper: &[f64], limit: usize) -> Vec<usize> {
    let mut dims: Vec<usize> = (0..lower.len()).filter(|&d| upper[d] > lower[d]).collect();
    if dims.len() > limit {
        dims.sort_by(|&a, &b| {
            (upper[b] - lower[b])
                .total_cmp(&(upper[a] - lower[a]))
                .then(a.cmp(&b))
        });
        dims.truncate(limit);
        dims.sort();
    }
    dims
}

fn quad(
    points: Vec<Point>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    dims: Vec<usize>,
    depth: u32,
    params: &LearnerValidParams,
) -> NaiveNode {
    let mids: Vec<f64> = dims.iter().map(|&d| midpoint(lower[d], upper[d])).collect();
    let code_of = |p: &[f64]| {
        dims.iter()
            .zip(&mids)
            .enumerate()
            .filter(|(_, (d, mid))| p[**d] >= **mid)
            .fold(0usize, |c, (bit, _)| c | 1 << bit)
    };
    let children = (0..1usize << dims.len())
        .map(|code| {
            let (mut lo, mut hi) = (lower.clone(), upper.clone());
            for (bit, (&d, &mid)) in dims.iter().zip(&mids).enumerate() {
                if code >> bit & 1 == 1 {
                    lo[d] = mid;
                } else {
                    hi[d] = mid;
                }
            }
            let inside: Vec<Point> = points.iter().filter(|p| code_of(&p.0) == code).cloned().collect();
            label(inside, lo, hi, depth + 1, params)
        })
        .collect();
    NaiveNode {
        kind: NaiveKind::Quad { dims, mids, children },
        lower,
        upper,
    }
}

/// Seeded points with outcomes, row-major, ready to feed a learner, build a
/// [`TrainingSet`] or write as a `darling replay` stream.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Number of attributes.
    pub dims: usize,
    /// Row-major attribute values.
    pub locations: Vec<f64>,
    /// Outcomes.
    pub successes: Vec<bool>,
}

impl Sample {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.successes.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.successes.is_empty()
    }

    /// Location of point `i`.
    pub fn location(&self, i: usize) -> &[f64] {
        &self.locations[i * self.dims..(i + 1) * self.dims]
    }

    /// The first `n` points (all of them if fewer) as a training set.
    pub fn training_set(&self, n: usize) -> TrainingSet {
        let n = n.min(self.len());
        let mut set = TrainingSet::with_capacity(self.dims, n);
        for i in 0..n {
            set.push(self.location(i), self.successes[i])
                .expect("generated points are finite");
        }
        set
    }

    /// Writes the points as a stream file (`names`, then `success`), the
    /// format `darling replay --stream` reads. `{}` prints the shortest
    /// decimal that parses back to the same `f64`, so a replay sees exactly
    /// these values.
    pub fn write_stream_csv(&self, out: &mut impl Write, names: &[&str]) -> io::Result<()> {
        writeln!(out, "{},success", names.join(","))?;
        for i in 0..self.len() {
            self.write_row(out, i)?;
            writeln!(out, ",{}", u8::from(self.successes[i]))?;
        }
        Ok(())
    }

    /// Writes the locations as a query file (`names` only), the format
    /// `darling replay --queries` reads.
    pub fn write_queries_csv(&self, out: &mut impl Write, names: &[&str]) -> io::Result<()> {
        writeln!(out, "{}", names.join(","))?;
        for i in 0..self.len() {
            self.write_row(out, i)?;
            writeln!(out)?;
        }
        Ok(())
    }

    fn write_row(&self, out: &mut impl Write, i: usize) -> io::Result<()> {
        for (d, v) in self.location(i).iter().enumerate() {
            if d > 0 {
                write!(out, ",")?;
            }
            write!(out, "{v}")?;
        }
        Ok(())
    }
}

/// Attribute names of the paper's map (z-up, z-approach).
pub const GRIPPER_ATTRIBUTES: [&str; 2] = ["a_x", "a_y"];

/// The paper's trial stream (§3.1): objects from the default distribution,
/// grasped z-up from z by the paper's gripper, attributes (a_x, a_y), no
/// label noise, the finger jammed after trial `jam_at` (never if `None`).
pub fn gripper_stream(n: usize, jam_at: Option<usize>, seed: u64) -> Sample {
    let map = SelectionMapDef::new(Orientation::ZUp, Approach::Z);
    let mut sim = GraspSimulator::new(
        ParallelJawGripper::paper(),
        ObjectDistribution::default(),
        0.0,
        seed,
    )
    .expect("p_flip 0 is valid");
    let mut sample = Sample {
        dims: 2,
        locations: Vec::with_capacity(2 * n),
        successes: Vec::with_capacity(n),
    };
    for trial in 1..=n {
        let fingers = match jam_at {
            Some(j) if trial > j => FingerState::Jammed,
            _ => FingerState::Healthy,
        };
        let t = sim.trial(map.orientation, map.approach, fingers);
        sample.locations.extend_from_slice(&map.attributes_of(&t.object));
        sample.successes.push(t.success);
    }
    sample
}

/// Query points for the paper's map: (a_x, a_y) of objects drawn from the
/// default distribution (with outcomes of a healthy gripper, unused by
/// predictions).
pub fn gripper_queries(n: usize, seed: u64) -> Sample {
    gripper_stream(n, None, seed ^ 0x5eed_0f9e_e1e5)
}

/// `n` points uniform in [0, 1)^`dims`. Outcome: inside the ball of radius
/// 0.4 around the cube's centre, flipped with probability `p_flip` — a
/// concept with a curved boundary, so labelling has indeterminate regions
/// to split.
pub fn uniform_points(n: usize, dims: usize, p_flip: f64, seed: u64) -> Sample {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sample = empty_sample(dims, n);
    for _ in 0..n {
        let p: Vec<f64> = (0..dims).map(|_| rng.random::<f64>()).collect();
        push_ball_labelled(&mut sample, &p, p_flip, &mut rng);
    }
    sample
}

/// `n` points from a mixture of `clusters` isotropic Gaussians with standard
/// deviation `sd`, centres uniform in [0, 1)^`dims`; outcomes as in
/// [`uniform_points`]. Dense clusters exercise the density-adaptive parts.
pub fn gaussian_mixture(n: usize, dims: usize, clusters: usize, sd: f64, p_flip: f64, seed: u64) -> Sample {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<Vec<f64>> = (0..clusters.max(1))
        .map(|_| (0..dims).map(|_| rng.random::<f64>()).collect())
        .collect();
    let mut sample = empty_sample(dims, n);
    for _ in 0..n {
        let c = &centres[rng.random_range(0..centres.len())];
        let p: Vec<f64> = c.iter().map(|&m| m + sd * standard_normal(&mut rng)).collect();
        push_ball_labelled(&mut sample, &p, p_flip, &mut rng);
    }
    sample
}

/// `n` points on a grid of `levels` values per dimension (k/levels for k in
/// 0..levels), so that many points coincide and many share the coordinate a
/// split lands on; outcomes random with success probability `p_success`.
pub fn grid_points(n: usize, dims: usize, levels: u32, p_success: f64, seed: u64) -> Sample {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sample = empty_sample(dims, n);
    for _ in 0..n {
        for _ in 0..dims {
            let k = rng.random_range(0..levels.max(1));
            sample.locations.push(f64::from(k) / f64::from(levels.max(1)));
        }
        sample.successes.push(rng.random::<f64>() < p_success);
    }
    sample
}

fn empty_sample(dims: usize, n: usize) -> Sample {
    Sample {
        dims,
        locations: Vec::with_capacity(n * dims),
        successes: Vec::with_capacity(n),
    }
}

fn push_ball_labelled(sample: &mut Sample, p: &[f64], p_flip: f64, rng: &mut ChaCha8Rng) {
    let r2: f64 = p.iter().map(|&v| (v - 0.5) * (v - 0.5)).sum();
    let truth = r2 < 0.16;
    let flip = rng.random::<f64>() < p_flip;
    sample.locations.extend_from_slice(p);
    sample.successes.push(truth != flip);
}

/// A standard normal deviate by the Box–Muller transform (no extra crate).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1], so ln is finite
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One trial of a fleet source on the z_up/z map, a deterministic function of
/// `source` and `id`: success iff a_x < 38 mm, but a jammed gripper fails
/// below 25 mm too. The fleet tests of the node and of its state share it.
#[cfg(feature = "ros")]
pub fn fleet_outcome(source: &str, id: u64, jammed: bool) -> crate::ros::msgs::GraspOutcome {
    let a_x = 0.005 + 0.07 * ((id * 7919 + source.len() as u64 * 31) % 1000) as f64 / 1000.0;
    let a_y = a_x + (0.078 - a_x) * ((id * 104_729) % 1000) as f64 / 1000.0;
    crate::ros::msgs::GraspOutcome {
        source: source.into(),
        trial_id: id,
        orientation: "z_up".into(),
        approach: "z".into(),
        object_extents: vec![a_x, a_y, 0.078],
        success: a_x < 0.038 && !(jammed && a_x < 0.025),
        ..Default::default()
    }
}
