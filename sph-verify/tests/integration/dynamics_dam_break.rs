//! The dam break: the front advances monotonically, the centre of mass starts with the
//! potential-flow acceleration, the front ignores spray, and the far-wall probes stay dry
//! until the front arrives; each with a control that must fail.

use sph_core::glam::DVec2;
use sph_core::neighbours::NeighbourGrid;
use sph_core::probes::Probe;
use sph_core::{Kind, Particles, Scene};
use sph_verify::checks::Size;
use sph_verify::checks::dynamics::configuration::Configuration;
use sph_verify::checks::dynamics::dam_break::probes::ProbeTrace;
use sph_verify::checks::dynamics::dam_break::surface::{measure, min_neighbours};
use sph_verify::checks::dynamics::dam_break::{
    Case, DamBreakCheck, DamBreakConfig, Run, Scales, Study, experiment, release, run_case,
    run_scene, write_dam_break_report,
};
use sph_verify::checks::sections;
use sph_verify::report::{Report, SummaryRow, Verdict};

/// The example configuration in 2D at `a_over_dx`, to T = 3.2.
fn example(a_over_dx: usize) -> Case {
    Case {
        study: Study::Resolution,
        configuration: Configuration::example(),
        dim: 2,
        a_over_dx,
        long: false,
    }
}

/// The front's curve `(T, Z)` until it first reaches the far wall (within a spacing of it),
/// where it stops advancing.
fn front_before_wall(run: &Run) -> Vec<(f64, f64)> {
    let wall = (run.scales.tank - run.scales.width / run.case.a_over_dx as f64) / run.scales.width;
    let curve = run.front_curve();
    let reach = curve
        .iter()
        .position(|&(_, z)| z >= wall)
        .unwrap_or(curve.len());
    curve[..reach].to_vec()
}

/// Whether `curve` advances monotonically: it never steps back by more than `slack`, and it
/// ends at least `advance` beyond its start. Returns the largest backward step and the total
/// advance for the message.
fn advances(curve: &[(f64, f64)], slack: f64, advance: f64) -> (bool, f64, f64) {
    let back = curve
        .windows(2)
        .map(|w| w[0].1 - w[1].1)
        .fold(0.0, f64::max);
    let total = curve.last().map_or(0.0, |l| l.1) - curve.first().map_or(0.0, |f| f.1);
    (back <= slack && total >= advance, back, total)
}

/// The front of the example at a/dx = 10 advances monotonically until it reaches the far
/// wall. The front is the largest x of a particle with enough neighbours; when the tip
/// particle loses a neighbour it stops counting and the front falls back to the next bulk
/// particle, which in compact water lies about one spacing behind: so a backward step of at
/// most one spacing (dx/a = 0.1 in Z) is the definition's own noise, not a retreat. The
/// advance asked for is a third of the tank (Z from 1 to at least 2.33): the front reaches
/// the far wall (Z = 4) in the run. Controls: the residual column height at the back wall,
/// which falls, and the same dam break without gravity, where nothing moves, must both fail.
#[test]
fn the_dam_break_front_advances_monotonically_and_the_controls_do_not() {
    let case = example(10);
    let run = run_case(&case, 0);
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let slack = 1.0 / case.a_over_dx as f64;
    let advance = 4.0 / 3.0;
    let curve = front_before_wall(&run);
    assert!(
        curve.len() > 50,
        "the front must take many samples to reach the wall: {}",
        curve.len()
    );
    let (ok, back, total) = advances(&curve, slack, advance);
    assert!(
        ok,
        "front: largest backward step {back:.4} (allowed {slack}, one spacing), advance \
         {total:.3} (at least {advance:.3})"
    );

    let height = run.height_curve();
    let (ok, back, _) = advances(&height, slack, advance);
    assert!(
        !ok,
        "control: the falling column height must not pass as advancing (backward step {back:.3})"
    );

    let mut still = case.scene();
    still.params.gravity = 0.0;
    let still = run_scene::<DVec2>(&case, &still, 0);
    let (ok, _, total) = advances(&front_before_wall(&still), slack, advance);
    assert!(
        !ok,
        "control: without gravity the front must not advance (advance {total:.3})"
    );
}

/// The centre of mass's horizontal acceleration at release equals the wall's force over the
/// fluid's mass, with the potential-flow pressure of `release` (0.2277 g for the n^2 = 2
/// column). Measured as the mean over `0 < tau <= 0.3` (`release::measured_over_g`) at
/// a/dx = 20, with the sound speed raised to 4 x 40 = 160 m/s (0.06 s of flow, 1,200 steps).
/// The tolerance is the sum of three bounds on what separates the measurement from the
/// t = 0+ value of incompressible flow:
/// - the acoustic start: the weakly compressible column starts with no pressure at all,
///   which builds in about the time sound takes to cross the column's height H, so the
///   wall's impulse lacks at most `F0 H / c`, `H / (c t_w)` = 0.8 / (160 x 0.0606) = 0.083
///   of the mean (t_w = 0.3 sqrt(a/g));
/// - the slump: the column's shape changes by displacements `~ g t^2 / 2 = a tau^2 / 2`,
///   a relative change of the force by at most `tau_w^2` = 0.09 by the window's end (half
///   of it in the mean; the whole is allowed);
/// - the surface layer: summation density is deficient within about h of a free surface,
///   where the clamped law gives no pressure, which moves the loaded water's edges inward
///   by about h/2 of the width: `h / (2 a)` = 0.05.
///
/// Controls: the hydrostatic wall force (`H/(2a) g = g`), the expectation one gets by
/// forgetting that the free face unloads the wall, differs from the measurement by far more;
/// and the same run without gravity, whose centre of mass does not move, fails too.
#[test]
fn the_centre_of_mass_starts_with_the_potential_flow_acceleration() {
    let case = Case {
        long: true,
        ..example(20)
    };
    let scene = fast_start(&case);
    let run = run_scene::<DVec2>(&case, &scene, 0);
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let s = run.scales;
    let expected = release::initial_acceleration_over_g(s.width, s.height);
    let measured = release::measured_over_g(&run);
    let dx = s.width / case.a_over_dx as f64;
    let t_w = release::WINDOW_END / s.tau_rate();
    let acoustic = s.height / (scene.params.sound_speed * t_w);
    let slump = release::WINDOW_END.powi(2);
    let surface = scene.params.h / (2.0 * s.width);
    let tolerance = acoustic + slump + surface;
    let error = (measured / expected - 1.0).abs();
    assert!(
        error <= tolerance,
        "a_x/g = {measured:.4}, potential flow {expected:.4}: relative error {error:.3} > \
         {tolerance:.3} = acoustic {acoustic:.3} + slump {slump:.3} + surface layer {surface:.3} \
         (dx = {dx})"
    );

    let hydrostatic = s.height / (2.0 * s.width);
    let control = (measured / hydrostatic - 1.0).abs();
    assert!(
        control > tolerance,
        "control: the hydrostatic expectation {hydrostatic:.3} g must not match ({control:.3})"
    );
    let mut still = fast_start(&case);
    still.params.gravity = 0.0;
    let still = run_scene::<DVec2>(&case, &still, 0);
    let resting = still.samples.last().map_or(f64::NAN, |x| x.mean_velocity_x);
    let resting_over_g = resting / (9.81 * t_w);
    assert!(
        (resting_over_g / expected - 1.0).abs() > tolerance,
        "control: without gravity the centre of mass must not accelerate like the dam break \
         ({resting_over_g:.4} g)"
    );
}

/// `case`'s scene with the sound speed four times the example's, run just past the window.
fn fast_start(case: &Case) -> Scene {
    let mut scene = case.scene();
    scene.params.sound_speed *= 4.0;
    scene.end_time = 1.05 * release::WINDOW_END / Scales::of(&scene).tau_rate();
    scene
}

/// A block of water at rest and one drop far ahead of it: the front is the block's edge,
/// the plain largest x is the drop's. A pair of drops counts as spray too.
#[test]
fn the_front_ignores_a_lone_spray_particle_and_the_plain_maximum_does_not() {
    let (dx, h) = (0.01, 0.02);
    let (nx, ny) = (10, 20);
    let mut particles = Particles::<DVec2>::new();
    for j in 0..ny {
        for i in 0..nx {
            let x = DVec2::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
            particles.push(Kind::Fluid, x, DVec2::ZERO, 0.1, 1000.0);
        }
    }
    let edge = nx as f64 * dx;
    let top = ny as f64 * dx;
    for drop in [
        DVec2::new(0.5, 0.02),
        DVec2::new(0.3, 0.05),
        DVec2::new(0.3 + dx, 0.05),
    ] {
        particles.push(Kind::Fluid, drop, DVec2::ZERO, 0.1, 1000.0);
    }
    let mut grid = NeighbourGrid::new(h);
    let surface = measure(&particles, dx, h, min_neighbours::<DVec2>(h, dx), &mut grid);
    assert!(
        (surface.front - edge).abs() < 1e-12,
        "front {} m, the block's edge is {edge} m",
        surface.front
    );
    assert!(
        (surface.height - top).abs() < 1e-12,
        "height {} m, the block's top is {top} m",
        surface.height
    );
    let drop_edge = 0.5 + 0.5 * dx;
    assert!(
        (surface.front_any - drop_edge).abs() < 1e-12,
        "control: the plain maximum {} m must be the drop's {drop_edge} m",
        surface.front_any
    );
}

/// Whether `trace` is dry at every surface sample of `run` at which all the fluid is more
/// than a support radius `h` from the far wall's face (`front_any < tank - h`): there no
/// particle reaches a probe on the face, so its kernel sum is exactly 0. Returns the verdict
/// with how many such samples there were and how many had a probe reading at the same time
/// (both record at the first step at or past their due times, so every 5 ms sample should
/// have a 1 ms reading).
fn dry_while_fluid_is_far(run: &Run, trace: &ProbeTrace, h: f64) -> (bool, usize, usize) {
    let far: Vec<_> = run
        .samples
        .iter()
        .filter(|x| x.surface.front_any < run.scales.tank - h)
        .collect();
    let readings: Vec<_> = far
        .iter()
        .filter_map(|x| trace.readings.iter().find(|r| r.time == x.time))
        .collect();
    (readings.iter().all(|r| !r.wet), far.len(), readings.len())
}

/// The example at a/dx = 10 to tau = 5.3, with its four far-wall probes and, as the control,
/// a probe inside the initial column (x = a/2, y = a).
fn probed_run() -> (Run, Scene) {
    let case = Case {
        long: true,
        ..example(10)
    };
    let mut scene = case.scene();
    scene.probes.push(Probe::new("in-column", [0.2, 0.4]));
    (run_scene::<DVec2>(&case, &scene, 0), scene)
}

/// The far-wall probes are dry while all the fluid is more than h from the wall (an exact
/// zero: no particle's support reaches them), get wet only after that, and all get wet
/// once the surge arrives, the lowest first (the run-up climbs the wall from the floor).
/// Control: the probe inside the initial column is wet at t = 0, so the same dry-before
/// test fails for it.
#[test]
fn the_far_wall_probes_are_dry_until_the_front_arrives_and_wet_after() {
    let (run, scene) = probed_run();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let h = scene.params.h;
    let (wall, control) = run.probes.split_at(4);
    let far_until = run
        .samples
        .iter()
        .take_while(|x| x.surface.front_any < run.scales.tank - h)
        .last()
        .map_or(0.0, |x| x.time);
    assert!(
        far_until * run.scales.t_rate() > 2.0,
        "the fluid must stay far from the wall for a while: until T = {}",
        far_until * run.scales.t_rate()
    );
    let mut previous = 0.0;
    for trace in wall {
        let (dry, far, checked) = dry_while_fluid_is_far(&run, trace, h);
        assert!(
            checked == far && far >= 50,
            "{}: {checked} of {far} far samples have a reading at their time",
            trace.name
        );
        assert!(
            dry,
            "{}: wet while all fluid was more than h away",
            trace.name
        );
        let first = trace.first_wet().map(|r| r.time);
        assert!(
            first.is_some_and(|t| t > far_until && t >= previous),
            "{}: first wet at {first:?} s, the fluid came within h after {far_until} s, the \
             probe below first wet at {previous} s",
            trace.name
        );
        previous = first.unwrap_or(f64::NAN);
    }
    let [column] = control else { unreachable!() };
    assert!(
        column.readings[0].wet && column.readings[0].time == 0.0,
        "control: the in-column probe must be wet at t = 0: {:?}",
        column.readings[0]
    );
    assert!(
        !dry_while_fluid_is_far(&run, column, h).0,
        "control: the in-column probe must fail the dry-before test"
    );
}

/// The report writes `dam_break_probes.csv` with the asked columns, one row per probe and
/// sample (the pressure ratio is the pressure over `rho0 g 2a`), and a summary row per
/// probe; the sweep's runs are not probed. Control: a sweep run of the same case has no
/// probe series, so no row of the file is its.
#[test]
fn the_probe_table_has_a_row_per_probe_and_sample() {
    let (run, _) = probed_run();
    let sweep = run_case(
        &Case {
            study: Study::Configurations,
            ..example(10)
        },
        0,
    );
    assert!(sweep.probes.is_empty(), "control: the sweep is not probed");
    let config = DamBreakConfig {
        resolutions: vec![10],
        configurations: vec![Configuration::example()],
        sweep_resolution: 10,
        resolution_3d: None,
        probe_resolution: 10,
        ..DamBreakConfig::new(Size::Quick)
    };
    let check = DamBreakCheck {
        config,
        runs: vec![run.clone(), sweep],
        experiment: experiment::Experiment::martin_moyce(),
    };
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    write_dam_break_report(&report, &check).unwrap();

    let mut reader = csv::Reader::from_path(report.results().join("dam_break_probes.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let expected = "case,a_over_dx,dim,probe,y,t,T,pressure,pressure_over_rho_g_2a,kernel_sum,wet";
    assert_eq!(header.join(","), expected);
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let scale = run.scales.pressure();
    for trace in &run.probes {
        let own: Vec<_> = rows.iter().filter(|r| r[3] == trace.name).collect();
        assert_eq!(own.len(), trace.readings.len(), "{}", trace.name);
        assert!(own.iter().all(|r| &r[0] == "resolution"), "{}", trace.name);
        for (row, reading) in own.iter().zip(&trace.readings) {
            let ratio: f64 = row[8].parse().unwrap();
            // Written in shortest round-trip form: read back exactly.
            assert_eq!(ratio, reading.pressure / scale, "{}", trace.name);
            assert_eq!(&row[10], reading.wet.to_string(), "{}", trace.name);
        }
    }
    let total: usize = run.probes.iter().map(|t| t.readings.len()).sum();
    assert_eq!(rows.len(), total, "no rows but the probed run's");
    // One summary row per probe, its value the peak over `rho0 g 2a` (NaN if never wet),
    // to the bit, in that unit, a finding.
    let summary: Vec<SummaryRow> = report
        .summary_rows()
        .unwrap()
        .into_iter()
        .filter(|r| r.item.starts_with("dam break probe "))
        .collect();
    assert_eq!(summary.len(), run.probes.len(), "one summary row per probe");
    for (row, trace) in summary.iter().zip(&run.probes) {
        let peak = trace
            .first_wet()
            .and(trace.peak())
            .map_or(f64::NAN, |p| p.pressure / scale);
        assert!(row.item.contains(&trace.name), "{}", row.item);
        assert_eq!(row.value.to_bits(), peak.to_bits(), "{}", row.item);
        assert_eq!(row.unit, "rho0 g 2a");
        assert_eq!(row.verdict, Verdict::Finding);
    }
}
