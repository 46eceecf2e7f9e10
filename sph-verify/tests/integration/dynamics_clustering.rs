//! The clustering study: its metrics on known point sets, each with a set that must fail
//! them; its blocks at a small size (12 x 12 fluid particles, 100 h/c, form A, poly6-only and
//! muller), where poly6's gradient, which vanishes at r = 0, lets a compressed block pair up
//! and the spiky gradient does not, while under tension both sets cluster; a run that blows
//! up recorded as a result; the same numbers for any thread count; the report's files and rows.

use sph_core::glam::DVec2;
use sph_core::{Eos, Kind, Particles, PressureForm};
use sph_kernels::KernelSetName;
use sph_verify::checks::Size;
use sph_verify::checks::dynamics::clustering::metrics::{
    CLOSE_PAIR, NeighbourStatistics, close_pairs, nearest_neighbour_distances, pair_correlation,
};
use sph_verify::checks::dynamics::clustering::{
    self, CLUSTERED_FRACTION, Case, ClusteringConfig, ClusteringStudy, STRAIN, SceneKind,
    write_clustering_report,
};
use sph_verify::checks::dynamics::configuration::Configuration;
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::{Report, Verdict};
use std::sync::OnceLock;

use super::table::{Table, assert_same};

const DX: f64 = 0.01;

/// Distances computed from lattice coordinates `(i + 1/2) dx` of up to ~20 dx carry a
/// rounding error of a few ulp of the coordinates, ~20 x 1.1e-16 relative to dx; 1e-12 is
/// far above that and far below any displacement a test makes (0.2 dx).
const ROUND_OFF: f64 = 1e-12;

/// A `side x side` fluid lattice of spacing `spacing` with `layers` layers of wall particles
/// continuing it on every side.
fn lattice(side: usize, spacing: f64, layers: usize) -> Particles<DVec2> {
    let mut p = Particles::new();
    let outer = side + 2 * layers;
    for j in 0..outer {
        for i in 0..outer {
            let inside =
                (layers..layers + side).contains(&i) && (layers..layers + side).contains(&j);
            let kind = if inside { Kind::Fluid } else { Kind::Wall };
            let x = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * spacing;
            p.push(kind, x, DVec2::ZERO, 1.0, 1000.0);
        }
    }
    p
}

/// The same lattice with one interior fluid particle moved to 0.2 dx from its right-hand
/// neighbour.
fn lattice_with_a_close_pair(side: usize, layers: usize) -> (Particles<DVec2>, usize) {
    let mut p = lattice(side, DX, layers);
    let outer = side + 2 * layers;
    let k = (layers + side / 2) * outer + layers + side / 2;
    p.position[k].x += 0.8 * DX;
    (p, k)
}

/// What an ideal lattice of spacing dx shows: every nearest neighbour at dx, no pair closer
/// than 0.3 dx, nobody clustered.
fn is_ideal_lattice(s: &NeighbourStatistics) -> bool {
    (s.min - 1.0).abs() < ROUND_OFF
        && (s.p5 - 1.0).abs() < ROUND_OFF
        && s.close_pairs == 0
        && s.close_fraction == 0.0
}

#[test]
fn a_lattice_has_its_nearest_neighbours_at_dx_and_no_close_pairs() {
    let ideal = NeighbourStatistics::measure(&lattice(10, DX, 0), DX);
    assert!(is_ideal_lattice(&ideal), "{ideal:?}");
    let walled = NeighbourStatistics::measure(&lattice(10, DX, 2), DX);
    assert!(is_ideal_lattice(&walled), "{walled:?}");
    let nn = nearest_neighbour_distances(&lattice(10, DX, 2), DX);
    assert_eq!(
        nn.len(),
        100,
        "one distance per fluid particle, walls left out"
    );
    assert!(nn.iter().all(|d| (d - 1.0).abs() < ROUND_OFF));
}

#[test]
fn a_pair_moved_close_is_counted_and_fails_the_lattice_test() {
    let (moved, _) = lattice_with_a_close_pair(10, 2);
    let s = NeighbourStatistics::measure(&moved, DX);
    assert!(!is_ideal_lattice(&s), "the moved pair must fail: {s:?}");
    assert!((s.min - 0.2).abs() < ROUND_OFF, "min {}", s.min);
    assert_eq!(s.close_pairs, 1, "the one pair at 0.2 dx < {CLOSE_PAIR} dx");
    assert!(
        (s.close_fraction - 2.0 / 100.0).abs() < ROUND_OFF,
        "both particles of the pair are clustered: {}",
        s.close_fraction
    );
    // "Closer than" is strict: the pair at 0.2 dx is not closer than 0.2 dx, and is the only
    // one closer than 0.21 dx.
    assert_eq!(close_pairs(&moved, DX, 0.2 - 1e-9), 0);
    assert_eq!(close_pairs(&moved, DX, 0.21), 1);
}

#[test]
fn a_fluid_particle_moved_close_to_a_wall_is_counted_once() {
    let mut p = lattice(4, DX, 2);
    // The fluid particle at the lower left corner, moved to 0.25 dx from the wall below it.
    let k = (0..p.len())
        .find(|&i| p.kind[i] == Kind::Fluid)
        .expect("a fluid particle");
    p.position[k].y -= 0.75 * DX;
    assert_eq!(close_pairs(&p, DX, CLOSE_PAIR), 1);
    assert_eq!(close_pairs(&lattice(4, DX, 2), DX, CLOSE_PAIR), 0);
}

/// g(r) of a walled lattice (every fluid particle has a full neighbourhood to 2.5 dx): zero
/// below dx, and its integral over a shell, `sum_k g_k n0 pi (r_{k+1}^2 - r_k^2)`, is the
/// number of neighbours in it: 4 at dx, 4 at sqrt(2) dx.
#[test]
fn pair_correlation_of_a_lattice_counts_its_neighbour_shells() {
    let (width, bins) = (0.05, 50);
    let n0 = DX.powi(-2);
    let neighbours = |p: &Particles<DVec2>, from: usize, to: usize| -> f64 {
        let g = pair_correlation(p, DX, n0, width, bins);
        (from..to)
            .map(|k| {
                let (a, b) = (k as f64 * width * DX, (k + 1) as f64 * width * DX);
                g[k] * n0 * std::f64::consts::PI * (b * b - a * a)
            })
            .sum()
    };
    let p = lattice(6, DX, 3);
    // Bins 18..22 span [0.9, 1.1) dx, 27..29 span [1.35, 1.45) dx.
    assert!((neighbours(&p, 18, 22) - 4.0).abs() < ROUND_OFF);
    assert!((neighbours(&p, 27, 29) - 4.0).abs() < ROUND_OFF);
    assert_eq!(
        neighbours(&p, 0, 18),
        0.0,
        "nothing below 0.9 dx on a lattice"
    );
    // The control: the moved pair puts two ordered pairs (one per end) at 0.2 dx, i.e. 2/36
    // per fluid particle.
    let (moved, _) = lattice_with_a_close_pair(6, 3);
    let close = neighbours(&moved, 0, 10);
    assert!(
        (close - 2.0 / 36.0).abs() < ROUND_OFF,
        "the moved pair must show below 0.5 dx: {close}"
    );
}

/// The small study, shared by the tests.
fn study() -> &'static ClusteringStudy {
    static STUDY: OnceLock<ClusteringStudy> = OnceLock::new();
    STUDY.get_or_init(|| clustering::run(&small_config(), &Progress::hidden()))
}

fn small_config() -> ClusteringConfig {
    ClusteringConfig {
        block_side: 12,
        block_duration: 100.0,
        scenes: vec![SceneKind::Tension, SceneKind::Compression],
        kernel_sets: vec![KernelSetName::Poly6Only, KernelSetName::Muller],
        forms: vec![PressureForm::DensityWeighted],
        ..ClusteringConfig::new(Size::Quick)
    }
}

fn fraction(scene: SceneKind, eos: Eos, set: KernelSetName) -> f64 {
    study().worst_close_fraction(scene, eos, set)
}

/// How far apart two clustering fractions must be to count as measurably different. A
/// fraction of N particles that cluster independently with probability f has the standard
/// deviation `sqrt(f (1 - f) / N) <= 0.5 / sqrt(N)`; the difference of two independent
/// ones at most `sqrt(2)` times that; three of those: `2.12 / sqrt(N)`, 0.177 at N = 144.
fn measurable_difference(particles: usize) -> f64 {
    3.0 * std::f64::consts::SQRT_2 * 0.5 / (particles as f64).sqrt()
}

fn particles() -> usize {
    study().runs[0].fluid_particles
}

#[test]
fn the_blocks_start_on_their_strained_lattice() {
    for run in &study().runs {
        let start = &run.samples[0].statistics;
        let expected = run.case.scene.spacing_ratio();
        assert!(
            (start.min - expected).abs() < ROUND_OFF && (start.p5 - expected).abs() < ROUND_OFF,
            "{:?}: start nn min {} p5 {}, expected {expected}",
            run.case,
            start.min,
            start.p5
        );
        assert_eq!(start.close_pairs, 0);
        assert_eq!(run.fluid_particles, 144);
    }
    assert_eq!(SceneKind::Tension.spacing_ratio(), 1.0 + STRAIN);
}

/// The claim's mechanism where it holds: under positive pressure poly6's gradient, which
/// vanishes at r = 0, lets particles pair up, and spiky's repulsion, largest at r = 0, keeps
/// them apart. The control: with no pressure at all (the clamped tension block) the same
/// comparison must fail.
#[test]
fn poly6_clusters_measurably_more_than_muller_under_compression_and_not_without_pressure() {
    let threshold = measurable_difference(particles());
    for eos in [Eos::Linear, Eos::LinearClamped, Eos::Tait { gamma: 7.0 }] {
        let poly6 = fraction(SceneKind::Compression, eos, KernelSetName::Poly6Only);
        let muller = fraction(SceneKind::Compression, eos, KernelSetName::Muller);
        assert!(
            poly6 - muller > threshold
                && poly6 > CLUSTERED_FRACTION
                && muller <= CLUSTERED_FRACTION,
            "compression, {eos:?}: poly6-only {poly6:.3}, muller {muller:.3}; must differ by more \
             than {threshold:.3} (3 sigma of two fractions of {} particles)",
            particles()
        );
    }
    let poly6 = fraction(
        SceneKind::Tension,
        Eos::LinearClamped,
        KernelSetName::Poly6Only,
    );
    let muller = fraction(
        SceneKind::Tension,
        Eos::LinearClamped,
        KernelSetName::Muller,
    );
    assert!(
        poly6 - muller <= threshold && poly6 <= CLUSTERED_FRACTION,
        "without pressure neither set has a reason to cluster: poly6-only {poly6:.3}, muller \
         {muller:.3}"
    );
}

/// Where the claim fails: under tension the pressure force is attractive, and the spiky
/// gradient, largest at r = 0, pulls particles together at least as hard as poly6's. Both
/// sets cluster (measured 0.611 and 0.611 at this size and seed; over seeds 1 to 3 at 12 x 12
/// and 16 x 16 for 100 and 150 h/c, poly6-only minus muller ranged from -0.11 to +0.10, within
/// `measurable_difference` and of both signs, so no order is asserted), while the control
/// does not (above).
#[test]
fn under_tension_both_poly6_and_muller_cluster() {
    for set in [KernelSetName::Poly6Only, KernelSetName::Muller] {
        let f = fraction(SceneKind::Tension, Eos::Linear, set);
        assert!(
            f > CLUSTERED_FRACTION,
            "tension, linear, {set}: clustering fraction {f:.3}, expected above {CLUSTERED_FRACTION}"
        );
    }
}

/// The example dam break at a/dx = 10 with muller, form A and Tait blows up (the engine's
/// free-surface finding); the run keeps its samples up to the failure and names the step.
/// The control, the same with the clamped law, completes.
#[test]
fn a_run_that_blows_up_is_a_result() {
    let config = ClusteringConfig {
        dam_break_end_time: 0.3,
        ..small_config()
    };
    let case = |eos| Case {
        scene: SceneKind::DamBreak,
        configuration: Configuration {
            kernel_set: KernelSetName::Muller,
            form: PressureForm::DensityWeighted,
            eos,
            walls: sph_core::WallTreatment::Adami,
        },
    };
    let failed = clustering::run_case(&case(Eos::Tait { gamma: 7.0 }), &config);
    let failure = failed.failure.as_ref().expect("muller with Tait blows up");
    assert!(failure.message.contains("blow-up"), "{}", failure.message);
    let last = failed.last();
    assert!(last.step < failure.step && last.time <= failure.time && last.time < 0.3);
    assert_eq!(failed.end_positions.len(), failed.fluid_particles);
    let completed = clustering::run_case(&case(Eos::LinearClamped), &config);
    assert!(completed.failure.is_none(), "{:?}", completed.failure);
    assert!(
        (completed.last().time - 0.3).abs() < 1e-3,
        "{}",
        completed.last().time
    );
}

#[test]
fn a_run_gives_the_same_numbers_on_one_and_two_threads() {
    let config = ClusteringConfig {
        block_duration: 40.0,
        ..small_config()
    };
    let case = Case {
        scene: SceneKind::Tension,
        configuration: Configuration {
            kernel_set: KernelSetName::Muller,
            form: PressureForm::DensityWeighted,
            eos: Eos::Linear,
            walls: sph_core::WallTreatment::Adami,
        },
    };
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
            .install(|| clustering::run_case(&case, &config))
    };
    let one = on(1);
    assert_eq!(one, on(2));
    // Controls: the comparison sees one ulp of one end position, and the seed's perturbation
    // (other random velocities of the same size) changes the run.
    let mut nudged = one.clone();
    let last = nudged.end_positions.len() - 1;
    nudged.end_positions[last].x = f64::from_bits(nudged.end_positions[last].x.to_bits() + 1);
    assert_ne!(one, nudged, "control: a one-ulp change must be seen");
    let reseeded = ClusteringConfig {
        seed: config.seed + 1,
        ..config.clone()
    };
    let other = clustering::run_case(&case, &reseeded);
    assert_ne!(
        one.end_positions, other.end_positions,
        "control: another seed's velocities must change the run"
    );
}

#[test]
fn the_report_writes_its_files_and_states_the_verdict_by_its_rule() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let files = write_clustering_report(&report, study()).unwrap();
    for name in [
        "results/clustering.csv",
        "results/clustering_runs.csv",
        "results/clustering_pair_correlation.csv",
        "results/clustering_nn_histogram.csv",
        "plots/clustering_nn_histograms.png",
        "plots/clustering_snapshots_tension.png",
        "plots/clustering_snapshots_compression.png",
    ] {
        assert!(dir.path().join(name).exists(), "{name} missing: {files:?}");
    }
    // The snapshots are colour maps of dots: PNG only.
    assert!(
        !dir.path()
            .join("plots/clustering_snapshots_tension.svg")
            .exists()
    );
    assert!(
        !dir.path()
            .join("plots/clustering_snapshots_dam_break.png")
            .exists()
    );
    // The runs table holds the runs' numbers, row by row, to the bit; and the last sample's
    // statistics are those of the end state's nearest-neighbour distances, recomputed here
    // (the minimum, and the fraction below 0.5 dx), the minimum no larger than the closest
    // fluid pair found by brute force (the statistics also count walls as neighbours).
    let runs = Table::read(&dir.path().join("results/clustering_runs.csv"));
    let ran = study();
    assert_eq!(runs.len(), ran.runs.len());
    let of =
        |f: fn(&clustering::ClusteringRun) -> f64| -> Vec<f64> { ran.runs.iter().map(f).collect() };
    for (name, expected) in [
        ("max_close_fraction", of(|r| r.max_close_fraction())),
        ("reached_time", of(|r| r.last().time)),
        ("final_nn_min_over_dx", of(|r| r.last().statistics.min)),
        ("final_nn_p5_over_dx", of(|r| r.last().statistics.p5)),
        (
            "final_close_fraction",
            of(|r| r.last().statistics.close_fraction),
        ),
        ("fluid_particles", of(|r| r.fluid_particles as f64)),
    ] {
        assert_same(name, &runs.numbers(name), &expected);
    }
    for run in &ran.runs {
        let stats = run.last().statistics;
        let nearest = &run.end_nearest;
        let min = nearest.iter().copied().fold(f64::INFINITY, f64::min);
        let close = nearest.iter().filter(|&&d| d < 0.5).count() as f64 / nearest.len() as f64;
        let mut pair = f64::INFINITY;
        for (i, a) in run.end_positions.iter().enumerate() {
            for b in &run.end_positions[..i] {
                pair = pair.min(a.distance(*b) / run.dx);
            }
        }
        assert!(
            stats.min == min && stats.close_fraction == close && stats.min <= pair,
            "{:?}: statistics {stats:?} against the recomputed minimum {min}, fraction \
             {close}, closest fluid pair {pair}",
            run.case
        );
    }
    let summary = std::fs::read_to_string(dir.path().join("results/summary.csv")).unwrap();
    let rows: Vec<sph_verify::report::SummaryRow> = csv::Reader::from_reader(summary.as_bytes())
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    // One row per case and set, its value the set's worst-form fraction, to the bit.
    let cases = ran.scene_eoses();
    assert_eq!(
        rows.len(),
        cases.len() * ran.config.kernel_sets.len() + 2 + 2,
        "a row per case and set, two control rows, two claim rows"
    );
    for (row, (scene, eos, set)) in rows.iter().zip(cases.iter().flat_map(|&(scene, eos)| {
        ran.config
            .kernel_sets
            .iter()
            .map(move |&set| (scene, eos, set))
    })) {
        assert_eq!(row.verdict, Verdict::Finding, "{}", row.item);
        assert_same(
            &row.item,
            &[row.value],
            &[ran.worst_close_fraction(scene, eos, set)],
        );
    }
    // The control: the clamped tension block clusters at most at the threshold, and no run
    // blew up.
    let control: Vec<_> = rows
        .iter()
        .filter(|r| r.item.starts_with("control"))
        .collect();
    assert_eq!(control.len(), 2);
    for row in &control {
        assert_eq!(row.verdict, Verdict::Pass, "{}: {}", row.item, row.value);
    }
    assert!(control[0].value <= CLUSTERED_FRACTION);
    assert_eq!(control[0].bound, Some(CLUSTERED_FRACTION));
    assert_eq!((control[1].value, control[1].bound), (0.0, Some(0.0)));
    // Poly6-only clusters in tension (linear) and in the three compressions; muller avoids
    // it in the compressions only: by the rule, mixed (3 of 4, neither all nor none).
    let claim: Vec<_> = rows
        .iter()
        .filter(|r| r.item.starts_with("notes' claim"))
        .collect();
    assert_eq!(claim.len(), 2);
    assert!(
        claim[0]
            .item
            .ends_with("of the 4 where poly6-only clusters"),
        "{}",
        claim[0].item
    );
    assert_eq!(claim[0].value, 3.0, "{}", claim[0].text);
    assert_eq!(claim[0].verdict, Verdict::Finding);
    assert!(claim[0].criterion().is_none());
}
