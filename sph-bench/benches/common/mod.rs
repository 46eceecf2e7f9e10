//! What every bench file of sph-bench shares: its criterion groups' short timings.

use criterion::{BenchmarkGroup, Criterion, measurement::WallTime};
use std::time::Duration;

/// A group of 10 samples after 1 s of warm-up, measuring for `measurement`: enough for the
/// medians bench-report reads, and short enough that the 512k blocks fit the bench budget.
pub fn group<'a>(
    c: &'a mut Criterion,
    name: &str,
    measurement: Duration,
) -> BenchmarkGroup<'a, WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(measurement);
    group
}
