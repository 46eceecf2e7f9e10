//! One step of each of our pressure solvers, WCSPH, IISPH and DFSPH
//! ([`sph_bench::solver_block`]: the benchmark block, the implicit solvers at a mean
//! compression of 0.1 %, `dt = 0.2 h / v_max` up to 5 ms), 2D and 3D, 8k, 64k and 512k fluid
//! particles, on 2 threads and 1. `cargo bench -p sph-bench --bench solver_step` (`-- 2d` for
//! the 2D blocks only).
//!
//! Group `solver_step`, variants `wcsph`, `iisph` and `dfsph`, throughput and parameter =
//! fluid particles. An implicit step costs what its iterations cost, and those depend on the
//! state, so every benchmark replays one window of steps ([`sph_bench::step_window`]): the
//! block is stepped [`SETTLE_STEPS`] from rest (past the first steps, in which an implicit
//! solver builds its pressure field from zero), then criterion times the next
//! [`WINDOW_STEPS`] steps over and over, going back to their start after each pass. The
//! window's mean dt and iterations per step are printed and written beside criterion's
//! files (`window.json`), where `bench-report` reads them, so that the cost per simulated
//! second is the step's cost over the window's mean dt.
//!
//! A block whose settling or window fails (a blow-up: the implicit solvers at 5 ms steps on
//! tall blocks) is left out with its reason, printed and recorded as a failed window, not
//! measured. Each size is settled once (on 2 threads) and replayed on both thread counts:
//! the steps are the same on any number of threads.
//!
//! Flat sampling (every sample the same number of steps, so each covers about the same
//! share of the window) with 10 samples; a step costs about 3 ms (WCSPH) to 50 ms (implicit)
//! at 8k in 2D, and the whole 2D part takes about 2 minutes (measured 2026-12-18, when IISPH
//! blew up on the 64k and 512k blocks and DFSPH on the 512k block, so those were not timed).

mod common;

use criterion::{BenchmarkGroup, BenchmarkId, Criterion, SamplingMode, Throughput};
use criterion::{criterion_group, criterion_main, measurement::WallTime};
use sph_bench::bench_filter::BenchFilter;
use sph_bench::solver_block::solver_block_scene;
use sph_bench::step_window::{StepWindow, WindowRecord, write_record};
use sph_bench::thread_pool;
use sph_bench::{BLOCK_SIDES_2D, BLOCK_SIDES_3D, THREADS, criterion_folder, function_id};
use sph_core::PressureSolver;
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use std::time::Duration;

/// The group's name.
const GROUP: &str = "solver_step";
/// Steps from rest before the window: the implicit solvers' first steps, at up to 100
/// iterations while the pressure builds, are over by then on the 8k blocks (measured: IISPH
/// in 2D needs 2 to 6 iterations from about step 25 on).
const SETTLE_STEPS: usize = 40;
/// Steps in the window.
const WINDOW_STEPS: usize = 20;

fn bench_size<V: Space>(group: &mut BenchmarkGroup<'_, WallTime>, n: usize, filter: &BenchFilter) {
    for solver in PressureSolver::ALL {
        // The block's n^D fluid particles (its documentation), known before it is built.
        let parameter = n.pow(V::DIM as u32).to_string();
        let ids = THREADS.map(|threads| function_id(solver.as_str(), V::DIM, threads));
        if !ids.iter().any(|id| filter.may_run(GROUP, id, &parameter)) {
            continue;
        }
        let scene = solver_block_scene(V::DIM, n, solver);
        let fluid = scene.build::<V>().expect("the benchmark block builds");
        let params = scene.run_params();
        let settled =
            thread_pool(2).install(|| StepWindow::new(&params, fluid, SETTLE_STEPS, WINDOW_STEPS));
        let mut window = match settled {
            Ok(window) => window,
            Err(error) => {
                let reason = error.to_string();
                eprintln!(
                    "{GROUP} {solver} {}d {parameter}: not measured: {reason}",
                    V::DIM
                );
                let record = WindowRecord::Failed {
                    settle_steps: SETTLE_STEPS,
                    window_steps: WINDOW_STEPS,
                    reason,
                };
                ids.iter().for_each(|id| write(id, &parameter, &record));
                continue;
            }
        };
        let stats = *window.stats();
        eprintln!(
            "{GROUP} {solver} {}d {parameter}: steps {}..{} (t = {:.4}..{:.4} s), mean dt {:.3e} s, {}",
            V::DIM,
            SETTLE_STEPS + 1,
            SETTLE_STEPS + WINDOW_STEPS,
            stats.start_time,
            stats.end_time,
            stats.mean_dt(),
            stats.solve.map_or("no solve".into(), |s| format!(
                "{:.2} density iterations per step (most {}), {:.2} divergence, {} capped",
                s.iterations_per_step,
                s.max_iterations,
                s.divergence_iterations_per_step,
                s.non_converged_steps
            ))
        );
        group.throughput(Throughput::Elements(window.fluid_count() as u64));
        for (threads, id) in THREADS.into_iter().zip(&ids) {
            let pool = thread_pool(threads);
            let benchmark = BenchmarkId::new(id, &parameter);
            group.bench_function(benchmark, |b| {
                b.iter_custom(|steps| pool.install(|| window.time_steps(steps)))
            });
            if filter.may_run(GROUP, id, &parameter) {
                write(id, &parameter, &WindowRecord::Measured(stats));
            }
        }
    }
}

/// Records a window beside criterion's results (a failure to write is reported, not fatal:
/// the timing stands without it).
fn write(function: &str, parameter: &str, record: &WindowRecord) {
    if let Err(error) = write_record(&criterion_folder(), GROUP, function, parameter, record) {
        eprintln!("{GROUP}/{function}/{parameter}: the window record was not written: {error}");
    }
}

fn solver_steps(c: &mut Criterion) {
    let filter = BenchFilter::from_env();
    let mut group = common::group(c, GROUP, Duration::from_secs(3));
    group.sampling_mode(SamplingMode::Flat);
    for n in BLOCK_SIDES_2D {
        bench_size::<DVec2>(&mut group, n, &filter);
    }
    for n in BLOCK_SIDES_3D {
        bench_size::<DVec3>(&mut group, n, &filter);
    }
    group.finish();
}

criterion_group!(benches, solver_steps);
criterion_main!(benches);
