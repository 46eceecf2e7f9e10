//! The hydrostatic column: the reference solution, the settled profile of the best
//! configuration against it with a control that must fail the same assertion, MeanPressure's
//! doubled gradient, the muller column that continuity density holds together and summation
//! density throws apart, failures recorded as results, and the report's files.

use sph_core::glam::DVec2;
use sph_core::{DensityFormulation, Kind, PressureForm, Solver, Vector};
use sph_kernels::{CubicSpline, Kernel, KernelName, KernelSetName};
use sph_verify::checks::hydrostatic::{
    self, Column, ColumnCase, ColumnMetrics, ColumnRun, H_OVER_DX, HydrostaticCheck, Outcome,
    SETTLED_TOLERANCE, convergence_order, write_hydrostatic_report,
};
use sph_verify::checks::kernels::lattice_figures;
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::quadrature::{gauss_legendre, integrate};
use sph_verify::report::{Report, SummaryRow, Verdict};
use std::process::Command;

use super::table::{Table, assert_same};

/// The test resolution: H/dx = 40 in 2D (400 fluid particles, about 1200 steps).
const RESOLUTION: usize = 40;

/// The tolerance of the settled interior profile, relative L2, built from:
///
/// - the lattice error: with the lattice mass, the pressure force on a lattice is
///   `(mu / S) grad p / rho` (S the density kernel's lattice sum, mu the pressure kernel's
///   gradient moment; sph-core's linear-field test), so a column settled on the lattice holds
///   `grad p = rho g S / mu`: [`lattice_bound`] `= |S/mu - 1|`, from Check 1's lattice sums
///   of the cubic spline at h = 2 dx (1.2 %);
/// - the compression: the column is compressed by up to `g H / c^2` = 1 %, which changes the
///   spacing, hence S and mu, and the reference's EOS density, by that order;
/// - the time average: a settled column's two half-window profiles differ by less than
///   [`SETTLED_TOLERANCE`] (1 % of rho0 g H);
/// - [`DISORDER_ALLOWANCE`] for the particles' departure from the lattice after settling,
///   which the lattice sums do not cover: an allowance, not derived.
///
/// About 6 %, well below the 10 % error of the controls, whose gravity or rest density is
/// 10 % off (the profile is proportional to rho0 g).
fn tolerance() -> f64 {
    let column = Column::water();
    let compression = column.gravity * column.height / column.sound_speed.powi(2);
    lattice_bound() + compression + SETTLED_TOLERANCE + DISORDER_ALLOWANCE
}

/// See [`tolerance`].
const DISORDER_ALLOWANCE: f64 = 0.02;

/// `|S/mu - 1|` of the cubic spline in 2D at h = 2 dx.
fn lattice_bound() -> f64 {
    let dx = 1.0;
    let k = CubicSpline::<DVec2>::new(H_OVER_DX * dx);
    let lattice = lattice_figures(&k, dx, KernelName::CubicSpline);
    (lattice.lattice_sum / lattice.gradient_moment - 1.0).abs()
}

fn case(form: PressureForm) -> ColumnCase {
    ColumnCase {
        dim: 2,
        density: DensityFormulation::Summation,
        form,
        kernel_set: KernelSetName::Cubic,
        resolution: RESOLUTION,
        walls: sph_core::WallTreatment::Adami,
    }
}

fn run(case: &ColumnCase, simulated: &Column) -> ColumnRun {
    hydrostatic::run_case(case, simulated, &Column::water(), &Progress::hidden())
}

fn interior_error(run: &ColumnRun) -> f64 {
    run.metrics.map_or(f64::INFINITY, |m| m.l2_interior)
}

/// The reference holds the initial column's mass, rho0 H per unit width, and its bottom
/// pressure is the weight above it, rho0 g H. Control: the same profile with its surface at
/// H instead of H_s holds 0.5 % too much mass, far above the quadrature's round-off.
#[test]
fn the_reference_column_holds_the_initial_mass_and_weight() {
    let column = Column::water();
    let c2 = column.sound_speed.powi(2);
    let rule = gauss_legendre(8);
    let mass_to = |top: f64, p: &dyn Fn(f64) -> f64| {
        integrate(|y| column.rho0 + p(y) / c2, 0.0, top, 16, &rule)
    };
    let expected = column.rho0 * column.height;
    let mass = mass_to(column.surface(), &|y| column.pressure(y));
    // exp is smooth on [0, H]: 128 Gauss points are exact to round-off.
    assert!((mass / expected - 1.0).abs() < 1e-12, "mass {mass}");
    assert!((column.pressure(0.0) / column.pressure_scale() - 1.0).abs() < 1e-12);
    assert!(column.pressure(column.surface()).abs() < 1e-9);
    let shifted = |y: f64| column.pressure(y - (column.height - column.surface()));
    let wrong = mass_to(column.height, &shifted);
    assert!(
        (wrong / expected - 1.0).abs() > 1e-3,
        "control mass {wrong}"
    );
    // Particle-averaged density: integral rho^2 / integral rho, against the closed form.
    let rho = |y: f64| column.rho0 + column.pressure(y) / c2;
    let mean =
        integrate(|y| rho(y) * rho(y), 0.0, column.surface(), 16, &rule) / (column.rho0 * mass);
    assert!((mean - column.mean_density_ratio()).abs() < 1e-12, "{mean}");
    // Centre of mass: integral y rho / integral rho, against the closed form.
    let centre = integrate(|y| y * rho(y), 0.0, column.surface(), 16, &rule) / mass;
    assert!(
        (centre / column.centre_of_mass() - 1.0).abs() < 1e-12,
        "{centre}"
    );
}

/// The order fit recovers the exponent of a power law exactly (and a different one for a
/// different law), and refuses fewer than two usable points.
#[test]
fn convergence_order_is_the_power_law_exponent() {
    let law = |p: i32| -> Vec<(f64, f64)> {
        [0.05, 0.025, 0.0125]
            .iter()
            .map(|&dx: &f64| (dx, 3.0 * dx.powi(p)))
            .collect()
    };
    assert!((convergence_order(&law(2)) - 2.0).abs() < 1e-12);
    assert!((convergence_order(&law(1)) - 1.0).abs() < 1e-12);
    assert!(convergence_order(&[(0.1, 1.0), (0.05, f64::NAN)]).is_nan());
}

/// The best configuration (cubic spline, density-weighted) settles, and its time-averaged
/// interior pressure is within the derived tolerance of the exact column; near the bottom
/// wall too (the wall pressure is extrapolated with the hydrostatic term). The controls,
/// with gravity 10 % too low and with the rest density 10 % too high in the simulation but
/// not in the reference (errors of both signs), fail the same assertion.
#[test]
fn the_settled_column_matches_the_exact_profile_and_wrong_physics_does_not() {
    let tolerance = tolerance();
    // Clearly below the controls' 10 %, or the test could not tell them apart.
    assert!(
        tolerance < 0.075,
        "tolerance {tolerance}, lattice bound {}",
        lattice_bound()
    );
    let good = run(&case(PressureForm::DensityWeighted), &Column::water());
    assert_eq!(good.outcome, Outcome::Settled, "{good:?}");
    let m = good.metrics.expect("a settled run has metrics");
    assert!(m.l2_interior < tolerance, "interior {m:?}");
    assert!(m.l2_wall < tolerance, "wall {m:?}");
    let light = Column {
        gravity: 0.9 * Column::water().gravity,
        ..Column::water()
    };
    let dense = Column {
        rho0: 1.1 * Column::water().rho0,
        ..Column::water()
    };
    for (what, control) in [("gravity", light), ("rest density", dense)] {
        let wrong = run(&case(PressureForm::DensityWeighted), &control);
        let e = interior_error(&wrong);
        assert!(
            e > tolerance,
            "{what} 10 % off gives interior error {e:.4}, within {tolerance:.4}"
        );
    }
}

/// MeanPressure's 1/2 halves the pressure force, so the settled column holds twice the
/// pressure gradient of the density-weighted form. Each interior gradient is taken to be
/// within the profile tolerance t of its own value (a slope fitted to a profile that is
/// within t of a line), so the ratio is 2 within `2 (1 - t) / (1 + t)` to
/// `2 (1 + t) / (1 - t)`. Control: pressure-sum, which has the full force, gives a ratio
/// near 1, outside the band.
#[test]
fn mean_pressure_holds_twice_the_pressure_gradient() {
    let t = tolerance();
    let gradient = |form| {
        run(&case(form), &Column::water())
            .metrics
            .expect("the cubic column reaches its window")
            .gradient_ratio
    };
    let form_a = gradient(PressureForm::DensityWeighted);
    let band = (2.0 * (1.0 - t) / (1.0 + t))..(2.0 * (1.0 + t) / (1.0 - t));
    let ratio = gradient(PressureForm::MeanPressure) / form_a;
    assert!(
        band.contains(&ratio),
        "mean-pressure: {ratio:.3} not in {band:.3?}"
    );
    let control = gradient(PressureForm::PressureSum) / form_a;
    assert!(
        !band.contains(&control),
        "pressure-sum: {control:.3} in {band:.3?}"
    );
}

/// What became of an undamped column: its largest fluid speed and how many fluid particles
/// left the tank, up to the end or to the first step that broke the bound.
#[derive(Debug)]
struct Excursion {
    /// The largest fluid speed at any step (m/s).
    max_speed: f64,
    /// The most fluid particles outside the tank at any step.
    escaped: usize,
    /// Why the run stopped with an error, if it did.
    error: Option<String>,
    /// Steps taken.
    steps: u64,
    /// The time reached (s).
    time: f64,
}

impl Excursion {
    /// Inside the tank, without error, no fluid particle faster than `bound` (m/s).
    fn held(&self, bound: f64) -> bool {
        self.error.is_none() && self.escaped == 0 && self.max_speed <= bound
    }
}

/// Runs the check's muller column at H/dx = [`RESOLUTION`] with `form` and `density` from rest
/// for `duration` (s), with no damping (a harder test than the check's, which damps first), and
/// records its largest speed and the fluid particles outside the tank (below the floor,
/// beyond a side wall, or above the walls' top, H + h); it stops at the first step at which
/// the column no longer [`Excursion::held`] the speed `bound`.
fn undamped_muller_column(
    form: PressureForm,
    density: DensityFormulation,
    duration: f64,
    bound: f64,
) -> Excursion {
    let column = Column::water();
    let case = ColumnCase {
        density,
        kernel_set: KernelSetName::Muller,
        ..case(form)
    };
    let scene = case.scene(&column);
    let mut particles = scene.build::<DVec2>().expect("the check's scene builds");
    let params = scene.params;
    let (width, top) = (case.width(column.height), column.height + params.h);
    let mut solver = Solver::<DVec2>::new(&params).expect("valid parameters");
    let mut excursion = Excursion {
        max_speed: 0.0,
        escaped: 0,
        error: None,
        steps: 0,
        time: 0.0,
    };
    while solver.time() < duration && excursion.held(bound) {
        if let Err(e) = solver.step(&mut particles, &params) {
            excursion.error = Some(e.to_string());
            break;
        }
        excursion.steps += 1;
        let mut escaped = 0;
        for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
            excursion.max_speed = excursion.max_speed.max(particles.velocity[i].length());
            let x = particles.position[i];
            if !(0.0..=width).contains(&x.component(0)) || !(0.0..=top).contains(&x.component(1)) {
                escaped += 1;
            }
        }
        excursion.escaped = excursion.escaped.max(escaped);
        excursion.time = solver.time();
    }
    excursion
}

/// The speed bound of a column that holds its surface: free fall through one support radius,
/// `sqrt(2 g h)` (a fraction `sqrt(h/H)` = 0.22 of the free fall from the full height at
/// H/dx = 40). The column starts at rest and near its equilibrium, so its acoustic motion
/// carries at most `dp / (rho0 c)` for a pressure error dp, which is `g H / c = 0.1 sqrt(g H)`
/// even for an error as large as the whole bottom pressure, below the bound
/// (`sqrt(2 g h) = 0.32 sqrt(g H)`). A particle faster than it has fallen or been thrown,
/// unsupported, across more than a support radius: the surface came apart.
fn intact_speed_bound() -> f64 {
    let column = Column::water();
    let h = H_OVER_DX * column.height / RESOLUTION as f64;
    (2.0 * column.gravity * h).sqrt()
}

/// The stated time: the free-fall time from the full height, `sqrt(2 H / g)` (0.45 s, 14
/// acoustic crossings H/c, seven periods of the slowest acoustic mode).
fn excursion_time() -> f64 {
    let column = Column::water();
    (2.0 * column.height / column.gravity).sqrt()
}

/// Issue 10's free-surface claim: with the unclamped linear EOS the muller column (poly6
/// density, spiky pressure gradient), which summation density throws apart, stays inside its
/// tank with continuity density (Fourtakas diffusion, hydrostatic start), no fluid particle
/// faster than [`intact_speed_bound`] over [`excursion_time`], undamped, for forms A and
/// pressure-sum (each with its paired continuity equation). Control: the same scene with
/// summation density fails the same assertion (the check's finding: its top layer starts at
/// 0.79 rho0, under tension).
#[test]
fn continuity_density_holds_the_muller_column_that_summation_density_throws_apart() {
    let (bound, duration) = (intact_speed_bound(), excursion_time());
    for form in [PressureForm::DensityWeighted, PressureForm::PressureSum] {
        let run = undamped_muller_column(form, DensityFormulation::Continuity, duration, bound);
        assert!(
            run.held(bound) && run.time >= duration,
            "{form}, continuity density over {duration:.3} s: largest speed {:.4} m/s \
             against the bound sqrt(2 g h) = {bound:.4} m/s, {} fluid particles out of the \
             tank, {run:?}",
            run.max_speed,
            run.escaped
        );
    }
    let control = undamped_muller_column(
        PressureForm::DensityWeighted,
        DensityFormulation::Summation,
        duration,
        bound,
    );
    assert!(
        !control.held(bound),
        "summation density (control) held the muller column over {duration:.3} s: largest \
         speed {:.4} m/s within the bound {bound:.4} m/s, {control:?}",
        control.max_speed
    );
}

/// The non-conservative control does not settle to the profile, and that is a result with
/// its metrics, not a crash.
#[test]
fn the_non_conservative_control_fails_the_profile_assertion() {
    let control = run(&case(PressureForm::NonConservative), &Column::water());
    assert_ne!(control.outcome, Outcome::Settled, "{control:?}");
    assert!(interior_error(&control) > tolerance(), "{control:?}");
}

/// A configuration that cannot run is recorded with the reason, not a panic.
#[test]
fn a_configuration_that_cannot_run_is_recorded_with_its_reason() {
    let weightless = Column {
        rho0: 0.0,
        ..Column::water()
    };
    let failed = run(&case(PressureForm::DensityWeighted), &weightless);
    match &failed.outcome {
        Outcome::Failed { reason } => assert!(reason.contains("rho0"), "{reason}"),
        other => panic!("expected a failure, got {other:?}"),
    }
    assert!(failed.metrics.is_none());
}

/// The report writes the table with every column the issue names, the profile and order
/// tables, the plots of each density formulation, and summary rows of both.
#[test]
fn the_hydrostatic_report_writes_tables_plots_and_summary_rows() {
    let column = Column::water();
    let runs = [
        (DensityFormulation::Summation, PressureForm::DensityWeighted),
        (DensityFormulation::Summation, PressureForm::MeanPressure),
        (
            DensityFormulation::Continuity,
            PressureForm::DensityWeighted,
        ),
    ]
    .into_iter()
    .map(|(density, form)| {
        let case = ColumnCase {
            resolution: 20,
            density,
            ..case(form)
        };
        hydrostatic::run_case(&case, &column, &column, &Progress::hidden())
    })
    .collect();
    let check = HydrostaticCheck {
        column,
        runs,
        wall_runs: Vec::new(),
    };
    let dir = tempfile::tempdir().expect("temporary folder");
    let report = Report::new(dir.path(), sections()).expect("report folder");
    let files = write_hydrostatic_report(&report, &check).expect("report written");
    for name in [
        "results/hydrostatic.csv",
        "results/hydrostatic_profile.csv",
        "results/hydrostatic_order.csv",
        "plots/hydrostatic_pressure_2d_h20.png",
        "plots/hydrostatic_pressure_2d_h20.svg",
        "plots/hydrostatic_convergence.png",
        "plots/hydrostatic_density.svg",
        "plots/hydrostatic_pressure_2d_h20_continuity.png",
        "plots/hydrostatic_convergence_continuity.svg",
        "plots/hydrostatic_density_continuity.png",
        "results/summary.md",
    ] {
        assert!(files.contains(&dir.path().join(name)), "{name} not written");
    }
    let mut table =
        csv::Reader::from_path(dir.path().join("results/hydrostatic.csv")).expect("table readable");
    let header = table.headers().expect("header").clone();
    for column in [
        "dim",
        "density",
        "form",
        "kernel_set",
        "h_over_dx",
        "resolution",
        "settled",
        "l2_interior",
        "l2_wall",
        "l2_surface",
        "mean_density_ratio",
        "max_speed_ratio",
        "surface_drift",
        "compression_ratio",
        "peak_rise",
    ] {
        assert!(header.iter().any(|h| h == column), "no column {column}");
    }
    let rows: Vec<csv::StringRecord> = table.records().map(|r| r.expect("row")).collect();
    assert_eq!(rows.len(), 3);
    let density = header.iter().position(|h| h == "density").expect("column");
    let densities: Vec<&str> = rows.iter().map(|r| &r[density]).collect();
    assert_eq!(densities, ["summation", "summation", "continuity"]);
    let h_over_dx = header
        .iter()
        .position(|h| h == "h_over_dx")
        .expect("column");
    assert_eq!(
        rows[0][h_over_dx].parse::<f64>().expect("number"),
        H_OVER_DX
    );
    // The table holds the runs' numbers, row by row, to the bit.
    let numbers = Table::read(&dir.path().join("results/hydrostatic.csv"));
    let metric = |f: fn(&ColumnMetrics) -> f64| -> Vec<f64> {
        check
            .runs
            .iter()
            .map(|r| r.metrics.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    for (name, expected) in [
        ("l2_interior", metric(|m| m.l2_interior)),
        ("l2_wall", metric(|m| m.l2_wall)),
        ("l2_surface", metric(|m| m.l2_surface)),
        ("mean_density_ratio", metric(|m| m.mean_density_ratio)),
        ("gradient_ratio", metric(|m| m.gradient_ratio)),
        ("compression_ratio", metric(|m| m.compression_ratio)),
        ("max_speed_ratio", metric(|m| m.max_speed_ratio)),
        ("peak_rise", metric(|m| m.peak_rise)),
    ] {
        assert_same(name, &numbers.numbers(name), &expected);
    }
    let steps: Vec<f64> = check.runs.iter().map(|r| r.steps as f64).collect();
    assert_same("steps", &numbers.numbers("steps"), &steps);
    assert!(
        metric(|m| m.l2_interior)
            .iter()
            .all(|e| e.is_finite() && *e > 0.0),
        "every run reached its window"
    );
    // The summary rows, typed: every one a finding, each figure recomputed here from the runs.
    let rows: Vec<SummaryRow> = report
        .summary_rows()
        .expect("summary readable")
        .into_iter()
        .filter(|r| r.check == "hydrostatic")
        .collect();
    assert!(
        rows.iter().all(|r| r.verdict == Verdict::Finding),
        "{rows:?}"
    );
    assert!(
        rows.iter().all(|r| r.text.chars().count() <= 160),
        "{rows:?}"
    );
    let value = |item: &str| -> f64 {
        let found: Vec<&SummaryRow> = rows.iter().filter(|r| r.item.starts_with(item)).collect();
        assert_eq!(found.len(), 1, "one row {item}: {rows:?}");
        found[0].value
    };
    let [a, b, c] = [0, 1, 2].map(|i| &check.runs[i]);
    let settled = [a, b]
        .iter()
        .filter(|r| r.outcome == Outcome::Settled)
        .count();
    assert_eq!(value("configurations settled"), settled as f64);
    // One kernel set: the medians over kernel sets are the cubic runs' own figures.
    let (ma, mb) = (a.metrics.expect("window"), b.metrics.expect("window"));
    assert_same(
        "mean-pressure gradient",
        &[value(
            "mean-pressure (with the 1/2): interior pressure gradient",
        )],
        &[mb.gradient_ratio],
    );
    assert_same(
        "mean-pressure compression",
        &[value("mean-pressure / density-weighted compression")],
        &[(mb.mean_density_ratio - 1.0) / (ma.mean_density_ratio - 1.0)],
    );
    // Rule (b): the continuity run's surface error over the summation run's, if both settled.
    let surface = |r: &ColumnRun| {
        r.metrics
            .filter(|_| r.outcome == Outcome::Settled)
            .map_or(f64::NAN, |m| m.l2_surface)
    };
    let rule_b = value("continuity density: free-surface rule (b)");
    assert_same("rule (b)", &[rule_b], &[surface(c) / surface(a)]);
    let met = value("continuity density: does continuity density remove the free-surface");
    assert!([0.0, 1.0, 2.0].contains(&met), "{met}");
    for (file, column) in [
        ("hydrostatic_profile.csv", "density_formulation"),
        ("hydrostatic_order.csv", "density"),
    ] {
        let mut table =
            csv::Reader::from_path(dir.path().join("results").join(file)).expect("table readable");
        let header = table.headers().expect("header");
        assert!(
            header.iter().any(|h| h == column),
            "{file}: no column {column}"
        );
    }
}

/// `sph-verify hydrostatic --quick` runs the quick variant end to end.
#[test]
fn the_quick_hydrostatic_command_writes_its_report() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let output = Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .args(["hydrostatic", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .expect("sph-verify runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let table =
        std::fs::read_to_string(dir.path().join("results/hydrostatic.csv")).expect("table written");
    // Quick: 2D at one resolution and 3D at one, 16 configurations each, with both density
    // formulations, plus the header.
    assert_eq!(table.lines().count(), 1 + 2 * 2 * 16);
}
