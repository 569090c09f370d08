//! One prediction on a built tree: [`Learner::predict`] (what `darling
//! replay` and the ROS service call, input check included),
//! [`DarlingTree::predict`], the improved variant's live answer (the nine
//! exemplars nearest the query in a store that learned the same N trials,
//! `improved`), and the boxed [`NaiveTree`] descent. The notes below before
//! 2026-12-19 measured an earlier improved answer read from the tree.
//!
//! Trees are built over the first N trials of the paper's gripper stream;
//! queries are (a_x, a_y) of fresh objects from the same distribution,
//! cycled so that consecutive calls land in different regions.

/*
## 2026-12-13, core at ce9fcd9, 2-core Intel(R) Xeon(R) Processor (KVM guest, shared: 20 % steal), rustc 1.95.0

```
predict/1000      learner 112 ns   tree 141 ns   naive 57.8 ns
predict/10000     learner 201 ns   tree 208 ns   naive 246 ns
predict/100000    learner 260 ns   tree 260 ns   naive 347 ns
```

## 2026-12-15, quiet machine, with the improved variant's vote

```
predict/1000      learner 26.6 ns   tree 24.6 ns   improved 485 ns   naive 16.1 ns
predict/10000     learner 62.9 ns   tree 64.6 ns   improved 579 ns   naive 49.8 ns
predict/100000    learner 72.6 ns   tree 68.5 ns   improved 800 ns   naive 59.0 ns
```

## 2026-12-18, with the class-aware splits (most queries no longer reach the vote)

```
predict/1000      learner 41.2 ns   tree 37.1 ns   improved 51.1 ns   naive 24.9 ns
predict/10000     learner 80.9 ns   tree 78.9 ns   improved 91.4 ns   naive 67.7 ns
predict/100000    learner 114 ns    tree 110 ns    improved 136 ns    naive 98.1 ns
```
*/

use std::hint::black_box;

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use darling_grasp::core::{DarlingTree, Learner, LearnerValidParams, Variant};
use darling_grasp::test_utils::{NaiveTree, gripper_queries, gripper_stream};

const SIZES: [usize; 3] = [1_000, 10_000, 100_000];
const QUERIES: usize = 4096;

fn predict(c: &mut Criterion) {
    let params = LearnerValidParams::default();
    let stream = gripper_stream(SIZES[SIZES.len() - 1], None, 13);
    let queries = gripper_queries(QUERIES, 13);
    for n in SIZES {
        let set = stream.training_set(n);
        let tree = DarlingTree::build(&set, &params);
        let naive = NaiveTree::build(&set, &params);
        let improved_params = params
            .to_params()
            .variant(Variant::Improved)
            .check()
            .expect("valid");
        let mut improved = Learner::new(2, improved_params).expect("two attributes");
        for i in 0..n {
            improved
                .observe(set.location(i), set.success(i))
                .expect("valid trial");
        }
        let mut learner = Learner::new(2, params.clone()).expect("two attributes");
        learner.install_tree(tree.clone());

        let mut group = c.benchmark_group(format!("predict/{n}"));
        group.throughput(Throughput::Elements(1));
        let mut i = 0;
        group.bench_function("learner", |b| {
            b.iter(|| {
                i = (i + 1) % QUERIES;
                learner
                    .predict(black_box(queries.location(i)))
                    .expect("valid query")
                    .feasible
            })
        });
        group.bench_function("tree", |b| {
            b.iter(|| {
                i = (i + 1) % QUERIES;
                tree.predict(black_box(queries.location(i)))
                    .expect("valid query")
                    .feasible
            })
        });
        // The improved variant's answer, read from the live store.
        group.bench_function("improved", |b| {
            b.iter(|| {
                i = (i + 1) % QUERIES;
                improved
                    .predict(black_box(queries.location(i)))
                    .expect("valid query")
                    .feasible
            })
        });
        group.bench_function("naive", |b| {
            b.iter(|| {
                i = (i + 1) % QUERIES;
                naive.predict(black_box(queries.location(i))).label.feasible
            })
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = predict
}
criterion_main!(benches);
