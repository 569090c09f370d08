//! One observation (forget, then insert) on a store at its steady size,
//! optimised [`ExemplarStore`] against the brute-force [`NaiveStore`].
//!
//! Each size N gets β = 7/N: at τ = 0.8 and θ = 0.5 the store settles where
//! the neighbourhood m = ⌊β·N + 0.5⌋ is about 7, so β = 7/N makes the steady
//! size close to N (the actual sizes are printed). The store is pre-filled
//! with 4·N observations of the paper's gripper stream, which is enough to
//! reach that plateau; the naive store starts from a copy of the optimised
//! one's exemplars, so both are measured on the same state. Observing keeps
//! the store at its plateau, so the state is reused across iterations rather
//! than rebuilt per batch (a copy of a 10⁵ store would cost more than the
//! observation being measured).

/*
## 2026-12-13, core at ce9fcd9, 2-core Intel(R) Xeon(R) Processor (KVM guest, shared: 20 % steal), rustc 1.95.0

Medians; the store size is the one reached after the 4·N pre-fill.

```
observe/1000    (1,073 stored)    ours 2.40 µs   naive 100.3 µs   naive/ours 42x
observe/10000   (11,270 stored)   ours 2.73 µs   naive 2.42 ms    naive/ours 884x
observe/100000  (113,700 stored)  ours 4.34 µs   naive 26.6 ms    naive/ours 6126x
```
*/

use std::hint::black_box;

mod common;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use darling_grasp::core::{ExemplarStore, LearnerParams, LearnerValidParams};
use darling_grasp::test_utils::{NaiveStore, Sample, gripper_stream};

const SIZES: [usize; 3] = [1_000, 10_000, 100_000];
/// Points observed while measuring, cycled; beyond the pre-fill points.
const MEASURE_POINTS: usize = 1 << 20;

fn params_for(n: usize) -> LearnerValidParams {
    LearnerParams::default()
        .beta(7.0 / n as f64)
        .check()
        .expect("β = 7/N is in (0, 1]")
}

fn observe(c: &mut Criterion) {
    for n in SIZES {
        let params = params_for(n);
        let prefill = 4 * n;
        let stream = gripper_stream(prefill + MEASURE_POINTS, None, 11);
        let mut ours = ExemplarStore::new(2);
        for i in 0..prefill {
            if i == 3 * n {
                eprintln!(
                    "observe/{n}: store size after {} observations: {}",
                    3 * n,
                    ours.len()
                );
            }
            ours.observe(stream.location(i), stream.successes[i], &params)
                .expect("valid point");
        }
        eprintln!(
            "observe/{n}: store size after {prefill} observations: {} (β = {:.3e}, m = {})",
            ours.len(),
            params.beta(),
            darling_grasp::core::forgetting::neighbourhood_size(ours.len(), params.beta())
        );
        let mut naive = NaiveStore::from_exemplars(2, ours.next_id(), ours.iter());

        let mut group = c.benchmark_group(format!("observe/{n}"));
        group.throughput(Throughput::Elements(1));
        let mut i = 0;
        group.bench_function("ours", |b| {
            b.iter(|| {
                let (p, s) = point(&stream, prefill, &mut i);
                ours.observe(black_box(p), s, &params).expect("valid point")
            })
        });
        eprintln!("observe/{n}: ours after measuring: {} exemplars", ours.len());
        if n >= 10_000 {
            // Each naive step sorts all N distances: a few ms at 10⁵.
            group.sampling_mode(SamplingMode::Flat).sample_size(10);
        }
        let mut i = 0;
        group.bench_function("naive", |b| {
            b.iter(|| {
                let (p, s) = point(&stream, prefill, &mut i);
                naive.observe(black_box(p), s, &params)
            })
        });
        eprintln!("observe/{n}: naive after measuring: {} exemplars", naive.len());
        group.finish();
    }
}

/// The next measuring point, cycling through those after the pre-fill.
fn point<'s>(stream: &'s Sample, prefill: usize, i: &mut usize) -> (&'s [f64], bool) {
    let j = prefill + *i % MEASURE_POINTS;
    *i += 1;
    (stream.location(j), stream.successes[j])
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = observe
}
criterion_main!(benches);
