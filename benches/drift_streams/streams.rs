//! The four seeded drift streams, each with fixed query points and their truth.

use darling_grasp::core::LearnerValidParams;
use darling_grasp::gripper::{
    FingerState, GraspSimulator, JamExperiment, JamExperimentConfig, SuperquadricObject,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Query points every learner is scored on.
pub const QUERIES: usize = 500;

/// One stream: observations, the concept phase each was made in, and the
/// truth of every query point in every phase.
pub struct Stream {
    pub name: String,
    pub dims: usize,
    /// Row-major observations, `dims` per row.
    pub xs: Vec<f64>,
    pub successes: Vec<bool>,
    /// Concept (or sampling) phase of each observation, 0 or 1.
    pub phases: Vec<u8>,
    /// Observations made before the change (`None`: stationary).
    pub change_at: Option<usize>,
    pub queries: Vec<f64>,
    /// `truth[phase][query]`.
    pub truth: [Vec<bool>; 2],
}

impl Stream {
    pub fn len(&self) -> usize {
        self.successes.len()
    }
    pub fn x(&self, i: usize) -> &[f64] {
        &self.xs[i * self.dims..(i + 1) * self.dims]
    }
    pub fn query(&self, i: usize) -> &[f64] {
        &self.queries[i * self.dims..(i + 1) * self.dims]
    }
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// The paper's §3.1 experiment: z-up / z-approach, 4000 trials, the finger
/// jams after trial 2000; queries drawn from the object distribution.
pub fn gripper_jam(seed: u64) -> Stream {
    let (trials, jam_at) = (4000, 2000);
    let config = JamExperimentConfig {
        trials,
        jam_at: Some(jam_at),
        seed,
        queries: QUERIES,
        ..JamExperimentConfig::default()
    };
    let experiment = JamExperiment::new(config.clone(), LearnerValidParams::default())
        .expect("the default experiment is valid");
    let map = config.map;
    let truth_in = |fingers: FingerState, q: &SuperquadricObject| {
        config.gripper.feasible(q, map.orientation, map.approach, fingers)
    };
    let queries: &[SuperquadricObject] = experiment.queries();
    let mut sim = GraspSimulator::new(config.gripper, config.objects, 0.0, seed).expect("valid");
    let mut s = Stream::empty(named("gripper_jam", seed), 2, Some(jam_at));
    for t in 1..=trials {
        let fingers = config.fingers_at(t);
        let trial = sim.trial(map.orientation, map.approach, fingers);
        s.push(
            &map.attributes_of(&trial.object),
            trial.success,
            u8::from(t > jam_at),
        );
    }
    for q in queries {
        s.queries.extend_from_slice(&map.attributes_of(q));
        s.truth[0].push(truth_in(FingerState::Healthy, q));
        s.truth[1].push(truth_in(FingerState::Jammed, q));
    }
    s
}

/// A half-space through the centre of [0, 1]^4 whose normal turns by 90° in
/// the (x0, x1) plane after 4000 of 8000 observations.
pub fn rotation_4d(seed: u64) -> Stream {
    let (n, change) = (8000, 4000);
    let normals = [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, 1.0]];
    let concept = |phase: usize, x: &[f64]| -> bool {
        x.iter()
            .zip(normals[phase])
            .map(|(v, w)| (v - 0.5) * w)
            .sum::<f64>()
            > 0.0
    };
    let mut r = rng(seed, 0);
    let mut s = Stream::empty(named("rotation_4d", seed), 4, Some(change));
    for i in 0..n {
        let x: Vec<f64> = (0..4).map(|_| r.random::<f64>()).collect();
        let phase = usize::from(i >= change);
        s.push(&x, concept(phase, &x), phase as u8);
    }
    let mut q = rng(seed, 1);
    for _ in 0..QUERIES {
        let x: Vec<f64> = (0..4).map(|_| q.random::<f64>()).collect();
        s.add_query(&x, concept(0, &x), concept(1, &x));
    }
    s
}

/// The paper's fig. 5 concept, the unit disc in [-1.5, 1.5]², stationary,
/// each label flipped with probability 0.2; truth is noise-free.
pub fn label_noise(seed: u64) -> Stream {
    let n = 5000;
    let inside = |x: &[f64]| x[0] * x[0] + x[1] * x[1] < 1.0;
    let mut r = rng(seed, 0);
    let mut s = Stream::empty(named("label_noise", seed), 2, None);
    for _ in 0..n {
        let x = [r.random_range(-1.5..1.5), r.random_range(-1.5..1.5)];
        let flip = r.random_bool(0.2);
        s.push(&x, inside(&x) ^ flip, 0);
    }
    let mut q = rng(seed, 1);
    for _ in 0..QUERIES {
        let x = [q.random_range(-1.5..1.5), q.random_range(-1.5..1.5)];
        s.add_query(&x, inside(&x), inside(&x));
    }
    s
}

/// A fixed wavy concept on [0, 1]²; the first 3000 observations fall in
/// region A (x0 < 0.5) only, the next 9000 in region B (x0 >= 0.5) only.
/// The queries cover both regions, so a learner must keep A while learning B.
pub fn sampling_shift(seed: u64) -> Stream {
    let (n_a, n_b) = (3000, 9000);
    let concept = |x: &[f64]| x[1] > 0.5 + 0.25 * (2.0 * std::f64::consts::PI * x[0]).sin();
    let mut r = rng(seed, 0);
    let mut s = Stream::empty(named("sampling_shift", seed), 2, Some(n_a));
    for i in 0..n_a + n_b {
        let phase = u8::from(i >= n_a);
        let x0 = 0.5 * r.random::<f64>() + 0.5 * f64::from(phase);
        let x = [x0, r.random::<f64>()];
        s.push(&x, concept(&x), phase);
    }
    let mut q = rng(seed, 1);
    for _ in 0..QUERIES {
        let x = [q.random::<f64>(), q.random::<f64>()];
        s.add_query(&x, concept(&x), concept(&x));
    }
    s
}

/// The file name of a tuning stream: its name and seed.
fn named(name: &str, seed: u64) -> String {
    format!("{name}_s{seed}")
}

/// Every stream of the benchmark, seeded.
pub fn all(seed: u64) -> Vec<Stream> {
    vec![
        gripper_jam(seed),
        rotation_4d(seed),
        label_noise(seed),
        sampling_shift(seed),
    ]
}

impl Stream {
    /// A stream without observations or query points.
    pub fn empty(name: String, dims: usize, change_at: Option<usize>) -> Stream {
        Stream {
            name,
            dims,
            xs: Vec::new(),
            successes: Vec::new(),
            phases: Vec::new(),
            change_at,
            queries: Vec::new(),
            truth: [Vec::new(), Vec::new()],
        }
    }

    /// Appends one observation.
    pub fn push(&mut self, x: &[f64], success: bool, phase: u8) {
        self.xs.extend_from_slice(x);
        self.successes.push(success);
        self.phases.push(phase);
    }
    fn add_query(&mut self, x: &[f64], before: bool, after: bool) {
        self.queries.extend_from_slice(x);
        self.truth[0].push(before);
        self.truth[1].push(after);
    }
}
