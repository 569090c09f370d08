//! What every criterion bench here shares: short warm-up and measurement
//! windows (the sizes go up to 10^6, and the whole suite should finish in
//! minutes on a 2-core machine) and no plots (the tables are what we report).

use std::time::Duration;

use criterion::Criterion;

/// The criterion configuration of every bench.
pub fn config() -> Criterion {
    Criterion::default()
        .without_plots()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(30)
}
