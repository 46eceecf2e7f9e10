//! A scene-file fuzz test: mutated example scenes (values replaced by hostile ones, scaled,
//! lines deleted, duplicated, swapped, garbage inserted, files truncated), each of which must
//! give a scene or a typed error, never a panic, within a time and memory budget; a scene
//! that loads and is small enough is built and stepped, and each step must succeed or give a
//! typed error. Its own test binary, so that its allocator can measure the peak memory.
//!
//! The inputs are drawn first, from one seeded generator, then tried on two threads. Each
//! input runs in a rayon pool of its own thread alone, so that everything it allocates is
//! allocated on that thread, and the allocator counts bytes per thread: an input's peak is
//! its own, whatever the other thread does. (The engine's results do not depend on the
//! thread count, so the outcomes are those of a run on one thread.)
//!
//! The input count and the outcome counts are printed (`cargo test --test fuzz_scenes --
//! --nocapture`).
#![allow(unsafe_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{Scene, SceneError, Solver, StepError};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::{Duration, Instant};

/// Tracks, per thread, the bytes allocated now and the peak since the last reset.
struct PeakTracking;

thread_local! {
    /// Bytes allocated minus bytes freed on this thread (negative when it frees memory that
    /// another thread allocated).
    static CURRENT: Cell<isize> = const { Cell::new(0) };
    /// The largest `CURRENT` since [`reset_peak`].
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn grew(size: usize) {
    let now = CURRENT.get() + size as isize;
    CURRENT.set(now);
    PEAK.set(PEAK.get().max(now));
}

fn shrank(size: usize) {
    CURRENT.set(CURRENT.get() - size as isize);
}

/// Starts a new peak on this thread and returns the bytes allocated now.
fn reset_peak() -> isize {
    let now = CURRENT.get();
    PEAK.set(now);
    now
}

/// This thread's peak since [`reset_peak`] returned `before`, in bytes above it.
fn peak_since(before: isize) -> usize {
    (PEAK.get() - before).max(0) as usize
}

// SAFETY: forwards to the system allocator unchanged; only counts bytes.
unsafe impl GlobalAlloc for PeakTracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grew(layout.size());
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        shrank(layout.size());
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            grew(new_size - layout.size());
        } else {
            shrank(layout.size() - new_size);
        }
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: PeakTracking = PeakTracking;

/// Inputs per run: about 10 s in the optimised test profile on two cores.
const INPUTS: usize = 20_000;
/// Per input (parse, validate, build and the steps): far above the slowest healthy input
/// (under 0.5 s), far below a hang.
const TIME_BUDGET: Duration = Duration::from_secs(10);
/// Peak memory of one input above what was allocated before it: a scene at the fuzz run's
/// particle cap takes about 20 MB; an allocation sized by an unchecked count would be
/// gigabytes to petabytes.
const MEMORY_BUDGET: usize = 512 << 20;
/// Accepted scenes up to this many particles are built and stepped (bigger ones are valid
/// under their limits but too slow for a test).
const RUN_PARTICLES: f64 = 30_000.0;
/// Steps per accepted scene.
const RUN_STEPS: u64 = 3;

/// A base scene with probes, a relaxation and an implicit solve, for the mutations of those
/// tables.
const TABLES_SEED: &str = "dim = 2\nspacing = 0.04\nend_time = 0.004\nframes = 2\n\
    probe_interval = 0.001\n[geometry]\nkind = \"dam-break\"\nfluid = [0.4, 0.8]\n\
    tank = [1.6, 1.0]\n[params]\nh = 0.08\nrho0 = 1000.0\nsound_speed = 40.0\n\
    kernel_set = \"muller\"\nsolver = \"dfsph\"\n\
    pressure_solve = { max_iterations = 50, max_divergence_iterations = 20 }\n\
    time_step = { kind = \"adaptive\", max_dt = 1e-3 }\n[relax]\ntime = 0.003\n\
    [[probes]]\nname = \"wall-0.1\"\nposition = [1.6, 0.1]\n\
    [[probes]]\nname = \"wall-0.3\"\nposition = [1.6, 0.3]\n";

/// The example scenes, the reliability report's base scene and [`TABLES_SEED`].
fn seeds() -> Vec<String> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes");
    let mut texts: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    texts.sort();
    texts.push(
        "dim = 2\nspacing = 0.04\nend_time = 0.004\n[geometry]\nkind = \"dam-break\"\n\
         fluid = [0.4, 0.8]\ntank = [1.6, 1.0]\n[params]\nh = 0.08\nrho0 = 1000.0\n\
         sound_speed = 40.0\nkernel_set = \"muller\"\n\
         time_step = { kind = \"adaptive\", max_dt = 1e-3 }\n"
            .to_owned(),
    );
    texts.push(TABLES_SEED.to_owned());
    texts
}

/// Values that have broken parsers and validators before, of every TOML type.
const HOSTILE: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "1",
    "2",
    "3",
    "7",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "1.7976931348623157e308",
    "9223372036854775807",
    "-9223372036854775808",
    "1e6",
    "1e9",
    "1e-9",
    "1.0000001",
    "\"x\"",
    "\"\"",
    "\"lattice\"",
    "\"tait\"",
    "\"cubic\"",
    "\"leapfrog\"",
    "true",
    "[]",
    "[1.0]",
    "[0.1, 0.1]",
    "[0.1, 0.1, 0.1]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[1.0, \"junk\"]",
    "[[1.0]]",
    "{}",
    "{ a = 1 }",
    "{ kind = \"tait\" }",
    "{ kind = \"tait\", gamma = 7.0 }",
    "{ kind = \"tait\", gamma = 0.0 }",
    "{ kind = \"linear\", gamma = 7.0 }",
    "{ kind = \"fixed\", dt = 1e-9 }",
    "{ kind = \"fixed\", dt = 1.0, allow_unstable = true }",
    "{ kind = \"adaptive\", max_dt = 1e-300 }",
    "{ kind = \"adaptive\", max_dt = 1e-3, min_dt = 1.0 }",
    "{ kind = \"muller\", mu = 1e9 }",
    "{ kind = \"artificial\", alpha = 1e9, beta = 0.0 }",
    "{ kind = \"none\" }",
    "1979-05-27T07:32:00Z",
    "4294967295",
    "10001",
    "{ density_tolerance = 1e-300, max_iterations = 4294967295, on_non_convergence = \"warn\" }",
    "{ min_iterations = 200, max_iterations = 10 }",
    "{ max_iterations = 10000, max_divergence_iterations = 10000 }",
];

/// Lines that may be inserted: garbage, tables, opt-ins to huge limits, odd options.
const INSERTS: &[&str] = &[
    "= =",
    "[[x]]",
    "[params]",
    "[geometry]",
    "\u{0}\u{1}\u{fffd}",
    "key = ",
    "\"unterminated",
    "[limits]\nmax_particles = 1e12\nmax_steps = 1e300\nmax_neighbours = 1e9",
    "[limits]\nmax_steps = 1e12",
    "wall_layers = 3",
    "mass = 0.1",
    "mass = 1e-9",
    "max_speed = 1e-3",
    "max_density_error = 1e-6",
    "reorder_interval = 0",
    "reflecting_box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1], restitution = 0.5 }",
    "gravity = 1e160",
    "cfl = 100.0",
    "frames = 0",
    "frames = 1000000",
    // [relax], pressure_solve and probes: the inputs that hung a run or its validation.
    "[relax]\ntime = 1e9",
    "[relax]\ntime = 1000.0",
    "[relax]\ntime = 0.002\ndamping = 1e3",
    "[relax]\ndamping = -1.0",
    "solver = \"iisph\"",
    "solver = \"dfsph\"",
    "pressure_solve = { density_tolerance = 1e-300, max_iterations = 4294967295, on_non_convergence = \"warn\" }",
    "pressure_solve = { min_iterations = 200, max_iterations = 10 }",
    "pressure_solve = { max_iterations = 10000, on_non_convergence = \"warn\" }",
    "[[probes]]\nname = \"p\"\nposition = [0.1, 0.1]",
    "[[probes]]\nname = \"p\"\nposition = [0.1, 0.1]\n[[probes]]\nname = \"p\"\nposition = [0.2, 0.1]",
    "[[probes]]\nname = \"\"\nposition = [0.1, 0.1]",
    "[[probes]]\nname = \"p\"\nposition = [1e300, 0.1]",
    "probe_interval = 1e-300",
    "[domain]\nmax_excluded_fraction = 0.0",
    "[domain]\nmin = [-1.0, -1.0]\nmax = [0.1, 0.1]",
    "[limits]\nmax_frames = 1e300\nmax_output_bytes = 1e300\nmax_solve_iterations = 1e300",
];

/// Numeric scale factors.
const SCALES: &[f64] = &[1e-6, 1e-3, 0.1, 0.5, 0.999, 2.0, 10.0, 1e3, 1e6, -1.0];

/// One mutation of `text`.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    if lines.is_empty() {
        return INSERTS[rng.random_range(0..INSERTS.len())].to_owned();
    }
    let at = rng.random_range(0..lines.len());
    match rng.random_range(0..10) {
        0 | 1 => {
            if let Some((key, _)) = lines[at].split_once('=') {
                let value = HOSTILE[rng.random_range(0..HOSTILE.len())];
                lines[at] = format!("{key}= {value}");
            }
        }
        2..=4 => {
            let factor = SCALES[rng.random_range(0..SCALES.len())];
            if let Some(scaled) = scale_a_number(&lines[at], factor, rng) {
                lines[at] = scaled;
            }
        }
        5 => {
            lines.remove(at);
        }
        6 => {
            let line = lines[at].clone();
            lines.insert(at, line);
        }
        7 => {
            let other = rng.random_range(0..lines.len());
            lines.swap(at, other);
        }
        8 => lines.insert(at, INSERTS[rng.random_range(0..INSERTS.len())].to_owned()),
        _ => {
            let joined = lines.join("\n");
            let mut cut = rng.random_range(0..=joined.len());
            while !joined.is_char_boundary(cut) {
                cut -= 1;
            }
            return joined[..cut].to_owned();
        }
    }
    lines.join("\n")
}

/// `line` with one of its numbers (a value, or an entry of an array or inline table)
/// multiplied by `factor`; `None` if it holds no number after its `=`.
fn scale_a_number(line: &str, factor: f64, rng: &mut ChaCha8Rng) -> Option<String> {
    let (key, value) = line.split_once('=')?;
    let value = value.split('#').next().unwrap_or("");
    let is_number_char = |c: char| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+');
    // Maximal runs of number characters that parse as numbers.
    let mut numbers = Vec::new();
    let mut start = None;
    for (i, c) in value.char_indices().chain([(value.len(), ' ')]) {
        match (start, is_number_char(c)) {
            (None, true) => start = Some(i),
            (Some(s), false) => {
                if value[s..i].parse::<f64>().is_ok() {
                    numbers.push(s..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    if numbers.is_empty() {
        return None;
    }
    let range = numbers.swap_remove(rng.random_range(0..numbers.len()));
    let scaled = value[range.clone()].parse::<f64>().ok()? * factor;
    Some(format!(
        "{key}={}{scaled:?}{}",
        &value[..range.start],
        &value[range.end..]
    ))
}

/// What an input did.
fn outcome(text: &str) -> String {
    let scene = match Scene::from_toml_str(text) {
        Ok(scene) => scene,
        Err(error) => return format!("rejected: {}", variant(&error)),
    };
    let estimate = scene.estimate();
    // An implicit step may sweep its particles up to its iteration caps (at most 2 x 10^4):
    // the work of a step, not the particle count alone, sizes what runs in the budget.
    let sweeps = 1.0 + estimate.solve_iterations / (estimate.steps + estimate.relax_steps).max(1.0);
    if estimate.particles() * sweeps > RUN_PARTICLES {
        return "accepted, too large to run here".to_owned();
    }
    let result = match scene.dim {
        2 => run::<DVec2>(&scene),
        _ => run::<DVec3>(&scene),
    };
    match result {
        Ok(()) => "accepted, ran".to_owned(),
        Err(error) => format!("accepted, step error: {}", step_variant(&error)),
    }
}

/// Builds the scene and takes [`RUN_STEPS`] steps of its relaxation (if it has one, with the
/// phase's parameters) and [`RUN_STEPS`] of the run, in its domain.
fn run<V: Space>(scene: &Scene) -> Result<(), StepError> {
    let params = scene.run_params();
    let mut particles = scene
        .build::<V>()
        .unwrap_or_else(|e| panic!("a validated scene must build: {e}"));
    // A validated scene's run parameters are valid (a limit derived from an extreme scene
    // overflowed to infinity before; the fuzz test found it).
    let mut solver = Solver::<V>::new(&params)
        .unwrap_or_else(|e| panic!("a validated scene's run parameters must be valid: {e}"));
    if let Some(domain) = scene.domain() {
        solver = solver.with_domain(domain);
    }
    if let Some(phase) = scene.relaxation() {
        let gated = phase.params(&params);
        for _ in 0..RUN_STEPS {
            solver.step(&mut particles, &gated)?;
        }
    }
    for _ in 0..RUN_STEPS {
        solver.step(&mut particles, &params)?;
    }
    Ok(())
}

fn variant(error: &SceneError) -> &'static str {
    match error {
        SceneError::Read { .. } => "read",
        SceneError::Parse { .. } => "parse",
        SceneError::Param(_) => "param",
        SceneError::Mass(_) => "mass",
        SceneError::Field { .. } => "field",
        SceneError::Probe(_) => "probe",
        SceneError::EmptyFluid { .. } => "empty fluid",
        SceneError::WallsTooThin { .. } => "walls too thin",
        SceneError::TooManyParticles { .. } => "too many particles",
        SceneError::TooManyNeighbours { .. } => "too many neighbours",
        SceneError::TooManySteps { .. } => "too many steps",
        SceneError::TooLarge { .. } => "too large",
        SceneError::Domain(_) => "domain",
    }
}

fn step_variant(error: &StepError) -> &'static str {
    match error {
        StepError::Params(_) => "params",
        StepError::TimeStepTooLarge { .. } => "time step too large",
        StepError::BlowUp { .. } => "blow-up",
        StepError::StepCollapsed { .. } => "step collapsed",
        StepError::NoFluid => "no fluid",
        StepError::PressureSolve { .. } => "pressure solve",
        StepError::TooManyExcluded { .. } => "too many excluded",
    }
}

/// What one input did, or why it failed the test (a panic, or the time or memory budget).
struct Tried {
    outcome: Result<String, String>,
    took: Duration,
    peak: usize,
}

/// Runs `text` in `pool` (the calling thread's, of that thread alone), timing it and
/// measuring its peak.
fn try_input(pool: &rayon::ThreadPool, text: &str) -> Tried {
    let before = reset_peak();
    let start = Instant::now();
    let result = pool.install(|| catch_unwind(AssertUnwindSafe(|| outcome(text))));
    let took = start.elapsed();
    let peak = peak_since(before);
    let shown: String = text.chars().take(2000).collect();
    let outcome = match result {
        Err(_) => Err(format!("a panic on the input:\n{shown}")),
        Ok(_) if took >= TIME_BUDGET => Err(format!(
            "{took:?} (budget {TIME_BUDGET:?}) on the input:\n{shown}"
        )),
        Ok(_) if peak >= MEMORY_BUDGET => Err(format!(
            "{peak} bytes (budget {MEMORY_BUDGET}) on the input:\n{shown}"
        )),
        Ok(outcome) => Ok(outcome),
    };
    Tried {
        outcome,
        took,
        peak,
    }
}

#[test]
fn mutated_scene_files_give_a_scene_or_a_typed_error_within_budget() {
    let seeds = seeds();
    let mut rng = ChaCha8Rng::seed_from_u64(20261215);
    let inputs: Vec<String> = (0..INPUTS)
        .map(|_| {
            let mut text = seeds[rng.random_range(0..seeds.len())].clone();
            for _ in 0..rng.random_range(1..=3) {
                text = mutate(&text, &mut rng);
            }
            text
        })
        .collect();
    let halves: Vec<Vec<Tried>> = std::thread::scope(|scope| {
        let workers: Vec<_> = inputs
            .chunks(INPUTS.div_ceil(2))
            .map(|half| {
                scope.spawn(move || {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(1)
                        .use_current_thread()
                        .build()
                        .expect("a pool of this thread alone");
                    half.iter().map(|text| try_input(&pool, text)).collect()
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut slowest = (Duration::ZERO, String::new());
    let mut largest = 0usize;
    for tried in halves.into_iter().flatten() {
        let outcome = tried.outcome.unwrap_or_else(|failure| panic!("{failure}"));
        if tried.took > slowest.0 {
            slowest = (tried.took, outcome.clone());
        }
        largest = largest.max(tried.peak);
        *counts.entry(outcome).or_default() += 1;
    }
    eprintln!("scene fuzz: {INPUTS} inputs");
    for (outcome, count) in &counts {
        eprintln!("  {count:5}  {outcome}");
    }
    eprintln!(
        "  slowest {:?} ({}), largest peak {:.1} MB",
        slowest.0,
        slowest.1,
        largest as f64 / 1e6
    );
    assert_eq!(counts.values().sum::<usize>(), INPUTS);
    // The mutations must reach both sides: some inputs load and run, many are refused.
    let ran = counts.get("accepted, ran").copied().unwrap_or(0);
    let parse = counts.get("rejected: parse").copied().unwrap_or(0);
    assert!(ran >= INPUTS / 20, "only {ran} inputs ran: {counts:?}");
    assert!(
        parse >= INPUTS / 20,
        "only {parse} parse errors: {counts:?}"
    );
    // The tables' mutations reach the validation of each (the probe, domain and size errors).
    for outcome in [
        "rejected: probe",
        "rejected: domain",
        "rejected: too many steps",
    ] {
        assert!(counts.contains_key(outcome), "no {outcome:?}: {counts:?}");
    }
}
