//! Parallel maps: over indices, compiled once per output type, and over runs, the costliest
//! first.
//!
//! Written directly, `(0..n).into_par_iter().map(f).collect()` compiles rayon's splitting and
//! joining machinery again for every closure, and the checks' field operators are generic over
//! the dimension, the kernel and the operator: that made about a third of this crate's
//! generated code. [`map`] hands its closure to rayon as a trait object instead (one indirect
//! call per element, against a neighbour sum per element). The result is the direct form's:
//! element i is `f(i)`.
//!
//! ```
//! let squares = sph_verify::parallel::map(4, |i| i * i);
//! assert_eq!(squares, [0, 1, 4, 9]);
//! ```

use rayon::prelude::*;

/// `[f(0), f(1), ..., f(n - 1)]`, computed in parallel.
pub fn map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    map_erased(n, &f)
}

fn map_erased<T: Send>(n: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    (0..n).into_par_iter().map(f).collect()
}

/// `run` over `items` in parallel, the most costly by `cost` started first (so that no large
/// run is left alone at the end), returned in the items' order. Each run is deterministic, so
/// the results do not depend on the threads.
pub fn by_cost<T: Sync, R: Send>(
    items: &[T],
    cost: impl Fn(&T) -> u64,
    run: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_cached_key(|&i| std::cmp::Reverse(cost(&items[i])));
    let mut results = map(order.len(), |k| (order[k], run(&items[order[k]])));
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}
