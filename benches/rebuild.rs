//! Building and labelling a DARLING tree from scratch, optimised
//! [`DarlingTree::build`] against the sort-everything [`NaiveTree::build`].
//!
//! The training sets are the first N trials of the paper's gripper stream
//! (a_x, a_y; no label noise), the exemplars a store holds before any
//! forgetting. The naive build stops at 10⁵: at 10⁶ one build takes seconds.

/*
## 2026-12-13, core at ce9fcd9, 2-core Intel(R) Xeon(R) Processor (KVM guest, shared: 20 % steal), rustc 1.95.0

```
rebuild/1000      ours 240.7 µs   naive 771.8 µs   naive/ours 3.2x
rebuild/10000     ours 3.75 ms    naive 10.9 ms    naive/ours 2.9x
rebuild/100000    ours 44.9 ms    naive 308.3 ms   naive/ours 6.9x
rebuild/1000000   ours 1.14 s     naive not run
```
*/

use std::hint::black_box;

mod common;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use darling_grasp::core::{DarlingTree, LearnerValidParams};
use darling_grasp::test_utils::{NaiveTree, gripper_stream};

const SIZES: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];
const NAIVE_MAX: usize = 100_000;

fn rebuild(c: &mut Criterion) {
    let params = LearnerValidParams::default();
    let stream = gripper_stream(SIZES[SIZES.len() - 1], None, 12);
    for n in SIZES {
        let set = stream.training_set(n);
        let tree = DarlingTree::build(&set, &params);
        eprintln!(
            "rebuild/{n}: {} nodes, {} k-D leaves",
            tree.node_count(),
            tree.kd_leaves().count()
        );
        let mut group = c.benchmark_group(format!("rebuild/{n}"));
        group.throughput(Throughput::Elements(n as u64));
        if n >= 100_000 {
            group.sampling_mode(SamplingMode::Flat).sample_size(10);
        }
        group.bench_function("ours", |b| {
            b.iter(|| DarlingTree::build(black_box(&set), &params))
        });
        if n <= NAIVE_MAX {
            if n >= 10_000 {
                group.sampling_mode(SamplingMode::Flat).sample_size(10);
            }
            group.bench_function("naive", |b| b.iter(|| NaiveTree::build(black_box(&set), &params)));
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    // Fewer samples: one build of 10^6 takes about a second.
    config = common::config().sample_size(20);
    targets = rebuild
}
criterion_main!(benches);
