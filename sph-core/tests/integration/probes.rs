//! Pressure probes: the hydrostatic pressure of a column at rest, read in the interior, on a
//! wall face and near the free surface, against `rho0 g (H - y)`; dry probes; independence of
//! the thread count; bad probe input.
//!
//! The column starts at rest with continuity density initialised hydrostatically, so every
//! fluid particle carries exactly the pressure `rho0 g (H - y_j)` of its height (the equation
//! of state inverted, round-off aside) and the only error a probe adds is its interpolation's.

use sph_core::Space;
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::KernelSetName;
use sph_core::probes::{
    DRY_KERNEL_SUM, Probe, ProbeError, ProbeReading, ProbeSample, ProbeSampler,
};
use sph_core::{Kind, Particles, Scene, SceneError, Solver, Vector};

const DX: f64 = 0.01;
const H_SUPPORT: f64 = 2.0 * DX;
/// The column's height H and width (and depth in 3D), m.
const HEIGHT: f64 = 0.2;
const WIDTH: f64 = 0.1;
const RHO0: f64 = 1000.0;
const G: f64 = 9.81;
const C: f64 = 20.0;

/// The column in `dim` dimensions with `kernel_set`, continuity density, hydrostatic start.
fn column(dim: usize, kernel_set: KernelSetName) -> Scene {
    let width = vec![WIDTH; dim - 1];
    Scene::from_toml_str(&format!(
        "dim = {dim}\nspacing = {DX}\nend_time = 0.01\ninitial_density = \"hydrostatic\"\n\
         [geometry]\nkind = \"column\"\nwidth = {width:?}\nheight = {HEIGHT}\n\
         [params]\nh = {H_SUPPORT}\nrho0 = {RHO0}\nsound_speed = {C}\n\
         kernel_set = \"{}\"\ngravity = {G}\ndensity = \"continuity\"\n\
         time_step = {{ kind = \"fixed\", dt = 1e-4 }}\n",
        kernel_set.as_str()
    ))
    .unwrap()
}

/// The column's particles with the pressures of the engine's equation-of-state pass.
fn column_at_rest<V: Space>(scene: &Scene) -> Particles<V> {
    let mut particles = scene.build::<V>().unwrap();
    Solver::<V>::new(&scene.params)
        .unwrap()
        .compute_forces(&mut particles, &scene.params);
    particles
}

fn hydrostatic(y: f64) -> f64 {
    RHO0 * G * (HEIGHT - y)
}

/// A probe at `(x, y[, centre of the depth])`.
fn probe<V: Vector>(name: &str, x: f64, y: f64) -> Probe {
    let position: Vec<f64> = [x, y, WIDTH / 2.0][..V::DIM].to_vec();
    Probe::new(name, position)
}

fn sample<V: Vector>(
    scene: &Scene,
    particles: &Particles<V>,
    probes: &[Probe],
) -> Vec<ProbeSample<V>> {
    ProbeSampler::new(probes, &scene.params)
        .unwrap()
        .sample(particles)
        .to_vec()
}

/// Interpolation error at points where the lattice is mirror-symmetric in y: at a particle
/// row's height, at least h from the floor and the surface. Then every particle j at
/// `y + d` has a partner at `y - d` at the same distance, and a linear p would be reproduced
/// exactly, but for the particle volumes: V_j = m / rho_j with rho_j hydrostatic, so V varies
/// across the support by the relative amount `(g / c^2) (y_j - y)`. The weighted mean of
/// `y_j - y` is then `delta = (g / c^2) <(y_j - y)^2>_W <= (g / c^2) h^2`, and the pressure
/// error `rho0 g delta <= rho0 g^2 h^2 / c^2` (0.096 Pa here, 4e-4 of the shallowest such
/// probe's 245 Pa). Round-off of sums of ~50 terms of ~2e3 Pa adds under 1e-9 Pa.
fn symmetric_tolerance() -> f64 {
    RHO0 * G * G * H_SUPPORT * H_SUPPORT / (C * C) + 1e-9
}

/// The heights of particle rows at least h from the floor and from the surface.
fn interior_rows() -> impl Iterator<Item = f64> {
    (0..)
        .map(|k| (k as f64 + 0.5) * DX)
        .skip_while(|&y| y < H_SUPPORT)
        .take_while(|&y| y <= HEIGHT - H_SUPPORT)
}

fn interior_and_wall_face<V: Space>() {
    for kernel_set in KernelSetName::ALL {
        let scene = column(V::DIM, kernel_set);
        let particles = column_at_rest::<V>(&scene);
        let mut probes = Vec::new();
        for y in interior_rows() {
            probes.push(probe::<V>(&format!("inside-{y}"), WIDTH / 2.0, y));
            probes.push(probe::<V>(&format!("wall-{y}"), 0.0, y));
        }
        let samples = sample(&scene, &particles, &probes);
        let tolerance = symmetric_tolerance();
        for (probe, s) in probes.iter().zip(&samples) {
            let want = hydrostatic(probe.position[1]);
            let error = (s.pressure - want).abs();
            assert!(
                error <= tolerance,
                "{kernel_set} {}D {}: probe {} Pa, rho0 g (H - y) = {want} Pa, error {error:.3e} \
                 > {tolerance:.3e} (rho0 g^2 h^2 / c^2, the volume asymmetry of a mirror-symmetric \
                 lattice)",
                V::DIM,
                probe.name,
                s.pressure
            );
            assert!(
                s.is_wet() && s.velocity.length() == 0.0,
                "{}: {s:?}",
                probe.name
            );
        }
        // The control: the plain interpolant sum_j V_j p_j W, without the division by the
        // kernel sum, on the wall face, where half the support is wall.
        for (probe, s) in probes
            .iter()
            .zip(&samples)
            .filter(|(p, _)| p.position[0] == 0.0)
        {
            let want = hydrostatic(probe.position[1]);
            let plain = s.pressure * s.kernel_sum;
            assert!(
                (0.3..0.7).contains(&s.kernel_sum) && (plain - want).abs() > 0.3 * want,
                "control, {kernel_set} {}D {}: the plain interpolant {plain} Pa should miss \
                 {want} Pa by about half (kernel sum {})",
                V::DIM,
                probe.name,
                s.kernel_sum
            );
        }
    }
}

#[test]
fn probes_read_the_hydrostatic_pressure_inside_and_on_the_wall_2d() {
    interior_and_wall_face::<DVec2>();
}

#[test]
fn probes_read_the_hydrostatic_pressure_inside_and_on_the_wall_3d() {
    interior_and_wall_face::<DVec3>();
}

/// Anywhere in the fluid, the Shepard value is a weighted mean (non-negative weights) of the
/// pressures of particles within h of the probe, so it lies within `rho0 g h` of
/// `rho0 g (H - y)`; near the free surface the particles are all below the probe, so it reads
/// high, by up to `rho0 g h`. Probes on a seeded grid of points over the whole column,
/// walls, floor and surface included.
#[test]
fn anywhere_in_the_fluid_a_probe_is_within_rho0_g_h_and_reads_high_at_the_surface() {
    let bound = RHO0 * G * H_SUPPORT;
    for kernel_set in KernelSetName::ALL {
        let scene = column(2, kernel_set);
        let particles = column_at_rest::<DVec2>(&scene);
        let mut probes = Vec::new();
        for i in 0..=10 {
            for k in 0..=40 {
                let (x, y) = (0.1 * WIDTH * i as f64, HEIGHT * k as f64 / 40.0);
                probes.push(probe::<DVec2>(&format!("{i}-{k}"), x, y));
            }
        }
        let samples = sample(&scene, &particles, &probes);
        for (probe, s) in probes.iter().zip(&samples) {
            let y = probe.position[1];
            let error = s.pressure - hydrostatic(y);
            assert!(
                error.abs() <= bound,
                "{kernel_set} {}: error {error} Pa beyond rho0 g h = {bound} Pa",
                probe.name
            );
            if y > HEIGHT - DX {
                assert!(
                    error > 0.05 * bound,
                    "{kernel_set} {}: at the surface the probe should read high, error {error} Pa",
                    probe.name
                );
            }
        }
    }
}

#[test]
fn a_probe_above_the_water_is_dry_and_reads_zero() {
    let scene = column(2, KernelSetName::Muller);
    let particles = column_at_rest::<DVec2>(&scene);
    let top_row = HEIGHT - DX / 2.0;
    let probes = [
        probe::<DVec2>("in-air", WIDTH / 2.0, top_row + 1.5 * H_SUPPORT),
        probe::<DVec2>("rim", WIDTH / 2.0, top_row + 0.95 * H_SUPPORT),
        probe::<DVec2>("surface", WIDTH / 2.0, HEIGHT),
    ];
    let [air, rim, surface] = sample(&scene, &particles, &probes)[..] else {
        unreachable!()
    };
    assert_eq!(
        (air.pressure, air.velocity, air.kernel_sum, air.is_wet()),
        (0.0, DVec2::ZERO, 0.0, false),
        "no particle within h"
    );
    assert!(
        rim.kernel_sum > 0.0 && rim.kernel_sum < DRY_KERNEL_SUM,
        "the rim of the top row's supports: {rim:?}"
    );
    assert_eq!((rim.pressure, rim.is_wet()), (0.0, false), "{rim:?}");
    // The control: on the surface the probe is wet and reads the water just below it.
    assert!(
        surface.is_wet() && surface.pressure > 0.0,
        "surface: {surface:?}"
    );
}

/// The sampler reads whatever order the particles are in (it builds its own grid), and the
/// thread count changes nothing: a column run past several re-sorts, sampled in a pool of one
/// thread and of two.
#[test]
fn samples_are_bit_identical_for_any_thread_count_after_re_sorts() {
    let mut scene = column(2, KernelSetName::Cubic);
    scene.params.reorder_interval = 3;
    let mut particles = scene.build::<DVec2>().unwrap();
    let mut solver = Solver::new(&scene.params).unwrap();
    for _ in 0..10 {
        solver.step(&mut particles, &scene.params).unwrap();
    }
    assert!(
        particles
            .id
            .iter()
            .enumerate()
            .any(|(i, &id)| id as usize != i),
        "control: the particles were re-sorted"
    );
    let probes: Vec<Probe> = (0..20)
        .map(|k| probe::<DVec2>(&k.to_string(), 0.005 * k as f64, 0.01 * k as f64))
        .collect();
    let in_pool = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| sample(&scene, &particles, &probes))
    };
    let (one, two) = (in_pool(1), in_pool(2));
    assert_eq!(one, two);
    // The weighted-mean bound, widened by how far the particles' own pressures have moved
    // from hydrostatic in 10 steps.
    let drift = (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| (particles.pressure[i] - hydrostatic(particles.position[i].y)).abs())
        .fold(0.0, f64::max);
    let bound = RHO0 * G * H_SUPPORT + drift;
    for (probe, s) in probes.iter().zip(&one) {
        let error = s.pressure - hydrostatic(probe.position[1]);
        assert!(
            s.is_wet() && error.abs() <= bound,
            "{}: {s:?}, error {error} Pa after 10 steps, bound {bound} Pa (rho0 g h + {drift})",
            probe.name
        );
    }
}

/// A dam-break scene with the top-level keys `top` and `probes` (TOML `[[probes]]` tables)
/// appended.
fn dam_break_with(top: &str, probes: &str) -> Result<Scene, SceneError> {
    Scene::from_toml_str(&format!(
        "dim = 2\nspacing = 0.02\nend_time = 0.5\n{top}\n\
         [geometry]\nkind = \"dam-break\"\nfluid = [0.4, 0.6]\ntank = [1.2, 0.8]\n\
         [params]\nh = 0.04\nrho0 = 1000.0\nsound_speed = 35.0\nkernel_set = \"muller\"\n\
         time_step = {{ kind = \"adaptive\", max_dt = 1e-3 }}\n{probes}"
    ))
}

fn probe_error(probes: &str) -> (ProbeError, String) {
    match dam_break_with("", probes) {
        Err(SceneError::Probe(error)) => {
            let message = SceneError::Probe(error.clone()).to_string();
            (error, message)
        }
        other => panic!("expected a probe error for\n{probes}\ngot {other:?}"),
    }
}

fn table(name: &str, position: &str) -> String {
    format!("[[probes]]\nname = \"{name}\"\nposition = {position}\n")
}

#[test]
fn bad_probes_are_typed_errors_that_name_the_probe_and_the_fix() {
    let good = table("far-wall", "[1.2, 0.05]");
    let cases: [(String, &[&str]); 6] = [
        (table("", "[0.5, 0.1]"), &["probes[0]", "empty name"]),
        (
            good.clone() + &table("far-wall", "[1.2, 0.1]"),
            &["probes[1]", "\"far-wall\"", "probes[0]", "its own name"],
        ),
        (
            table("deep", "[0.5, 0.1, 0.2]"),
            &["\"deep\"", "[0.5, 0.1, 0.2]", "give 2 coordinates"],
        ),
        (table("nan", "[nan, 0.1]"), &["\"nan\"", "finite"]),
        (
            table("outside", "[1.2000001, 0.1]"),
            &["\"outside\"", "x = 1.2000001", "0 to 1.2", "move it inside"],
        ),
        (
            table("below", "[0.5, -0.01]"),
            &["\"below\"", "y = -0.01", "0 to 0.8"],
        ),
    ];
    for (probes, parts) in cases {
        let (error, message) = probe_error(&probes);
        assert!(message.starts_with("invalid [[probes]]: "), "{message}");
        for part in parts {
            assert!(
                message.contains(part),
                "{part:?} in {message:?} ({error:?})"
            );
        }
    }
    for interval in ["0.0", "-1e-3", "inf"] {
        let error = dam_break_with(&format!("probe_interval = {interval}"), "")
            .map(|_| ())
            .map_err(|e| e.to_string());
        assert!(
            matches!(&error, Err(m) if m.contains("probe_interval") && m.contains("positive")),
            "probe_interval = {interval}: {error:?}"
        );
    }
    // The control: probes on the tank's faces and corners are inside; the interval is optional.
    let faces = good + &table("floor", "[0.6, 0.0]") + &table("corner", "[0.0, 0.8]");
    let scene = dam_break_with("", &faces).unwrap();
    assert_eq!(scene.probes.len(), 3);
    assert_eq!(
        scene.probe_sampling_interval(),
        0.5 / 1000.0,
        "end_time / 1000"
    );
    let back = Scene::from_toml_str(&scene.to_toml_string()).unwrap();
    assert_eq!(
        back,
        scene,
        "round trip through\n{}",
        scene.to_toml_string()
    );
}

#[test]
fn a_sampler_refuses_probes_of_another_dimension() {
    let scene = column(3, KernelSetName::Cubic);
    let flat = [Probe::new("flat", [0.05, 0.1])];
    let error = ProbeSampler::<DVec3>::new(&flat, &scene.params).unwrap_err();
    assert!(
        matches!(&error, ProbeError::Dimension { dim: 3, .. }),
        "{error:?}"
    );
    // The control: the same probe in 2D.
    ProbeSampler::<DVec2>::new(&flat, &scene.params).unwrap();
    let mut params = scene.params;
    params.h = f64::NAN;
    assert!(matches!(
        ProbeSampler::<DVec2>::new(&flat, &params),
        Err(ProbeError::Support(_))
    ));
}

/// Wall particles never count: the same column with its walls' pressure set absurdly high
/// reads the same at every probe.
#[test]
fn wall_particles_do_not_enter_a_probe() {
    let scene = column(2, KernelSetName::WendlandC2);
    let mut particles = column_at_rest::<DVec2>(&scene);
    let probes = [
        probe::<DVec2>("wall", 0.0, 0.1),
        probe::<DVec2>("floor", 0.05, 0.0),
    ];
    let before = sample(&scene, &particles, &probes);
    for i in 0..particles.len() {
        if particles.kind[i] == Kind::Wall {
            particles.pressure[i] = 1e9;
        }
    }
    assert_eq!(sample(&scene, &particles, &probes), before);
    // The control: the same change on the fluid moves the probes.
    particles.pressure.fill(1e9);
    assert_ne!(sample(&scene, &particles, &probes), before);
}

// ---- Wall sensors: the wall-force and corrected readings ----

/// The column's particles with every particle's volume exactly dx^D (density m / dx^D)
/// and the pressure `pressure(y)` on fluid and wall alike.
fn lattice_state<V: Vector>(scene: &Scene, pressure: impl Fn(f64) -> f64) -> Particles<V> {
    let mut particles = scene.build::<V>().unwrap();
    let volume = DX.powi(V::DIM as i32);
    for i in 0..particles.len() {
        particles.density[i] = particles.mass[i] / volume;
        particles.pressure[i] = pressure(particles.position[i].component(1));
    }
    particles
}

fn wall_samples<V: Vector>(
    scene: &Scene,
    particles: &Particles<V>,
    probes: &[Probe],
) -> Vec<ProbeSample<V>> {
    let mut scene = scene.clone();
    scene.probes = probes.to_vec();
    scene.validate().unwrap();
    scene
        .probe_sampler::<V>(&scene.params)
        .unwrap()
        .sample(particles)
        .to_vec()
}

/// The pressure kernel's lattice gradient moment `M = -sum_j V (x_j)_n dW/dx_n` at h = 2 dx,
/// the kernel check's lattice figure.
fn gradient_moment(kernel_set: KernelSetName, dim: usize) -> f64 {
    sph_core::survival::smoothing::smoothing_at(kernel_set, dim, H_SUPPORT / DX).gradient_moment
}

/// A uniform pressure p on both sides of the face, every particle of volume dx^D: each
/// wall cell's pairs sum, over the lattice offsets d with `d_n < 0`, `(|d_n| / dx)` pairs
/// of `m^2 (2 p / rho^2) dW/dx_n (d)`, which is `p M` per face area (M the lattice gradient
/// moment, see `sph_core::probes::wall_force`), whatever the sensor's diameter, on a side
/// wall and on the floor alike. Only round-off separates them: sums of ~50 terms, 1e-12 of
/// p. The mean-pressure form's pair term is half form A's, so it reads half; with the wall
/// particles' pressure set to 0 form A reads half too (its pair term is `p_f/rho_f^2 +
/// p_w/rho_w^2`): the reading is the run's own pair force, walls' share included.
fn uniform_pressure_reads_p_times_the_gradient_moment<V: Vector>() {
    const P: f64 = 1000.0;
    let mid = |name: &str, d: f64| probe::<V>(name, 0.0, HEIGHT / 2.0 + DX / 2.0).with_diameter(d);
    let floor = |name: &str, d: f64| {
        let mut p = probe::<V>(name, WIDTH / 2.0, 0.0).with_diameter(d);
        p.position[0] = WIDTH / 2.0;
        p
    };
    let probes = [
        mid("wall-half", DX / 2.0),
        mid("wall-one", DX),
        mid("wall-three", 3.0 * DX),
        floor("floor-one", DX),
        floor("floor-two-and-a-half", 2.5 * DX),
    ];
    for kernel_set in KernelSetName::ALL {
        let mut scene = column(V::DIM, kernel_set);
        let moment = gradient_moment(kernel_set, V::DIM);
        let mut particles = lattice_state::<V>(&scene, |_| P);
        let check = |samples: &[ProbeSample<V>], want: f64, what: &str| {
            for (probe, s) in probes.iter().zip(samples) {
                assert!(
                    (s.pressure - want).abs() <= 1e-12 * P,
                    "{what}, {kernel_set} {}D {}: {} Pa, want {want} Pa (p M, M = {moment})",
                    V::DIM,
                    probe.name,
                    s.pressure
                );
            }
        };
        check(
            &wall_samples(&scene, &particles, &probes),
            P * moment,
            "form A",
        );
        scene.params.pressure_form = sph_core::PressureForm::MeanPressure;
        check(
            &wall_samples(&scene, &particles, &probes),
            P * moment / 2.0,
            "mean-pressure",
        );
        // The control: the same reading without the walls' share of the pair term.
        scene.params.pressure_form = sph_core::PressureForm::DensityWeighted;
        for i in 0..particles.len() {
            if particles.kind[i] == Kind::Wall {
                particles.pressure[i] = 0.0;
            }
        }
        check(
            &wall_samples(&scene, &particles, &probes),
            P * moment / 2.0,
            "dry walls",
        );
    }
}

#[test]
fn a_uniform_pressure_reads_p_times_the_lattice_gradient_moment_2d() {
    uniform_pressure_reads_p_times_the_gradient_moment::<DVec2>();
}

#[test]
fn a_uniform_pressure_reads_p_times_the_lattice_gradient_moment_3d() {
    uniform_pressure_reads_p_times_the_gradient_moment::<DVec3>();
}

/// The exact hydrostatic field `p = rho0 g (H - y)`, continued into the walls (what Adami's
/// extrapolation gives it), every volume dx^D:
/// - **wall force**, floor: a pair across the face at offset d and its wall particle at
///   depth (k + 1/2) dx, k < |d_n|/dx, has `p_f + p_w = 2 p(0) + rho0 g ((k + 1/2) dx - (|d_n| -
///   (k + 1/2) dx))`, and the linear part sums to zero over k: the floor reads `M rho0 g H`.
///   On a side wall, away from floor and surface by h, the offsets come in pairs `+-d_y` and
///   the linear part cancels again: `M rho0 g (H - y)`. Round-off: 1e-12 of rho0 g H.
///   So the wall force is within `|1 - M| rho0 g (H - y)` of the truth: the kernel's lattice
///   error, and nothing of the lopsided support.
/// - **corrected**: the linear MLS fit reproduces a linear field exactly, so h inside the
///   fluid it reads p there, and the hydrostatic term carries it to the face: `rho0 g (H - y)`
///   to round-off, on the floor, on a side wall, near the surface too.
/// - **the control**, Shepard on the floor: a weighted mean of particle pressures, every
///   particle at least dx/2 above the floor, so at most `rho0 g (H - dx/2)`: short by at least
///   `rho0 g dx/2` = 49 Pa, far outside the corrected reading's round-off.
fn the_hydrostatic_field_reads_true_on_the_walls<V: Vector>() {
    let heights = [0.0, 0.005, 0.05, 0.105, HEIGHT - DX / 2.0];
    for kernel_set in KernelSetName::ALL {
        let scene = column(V::DIM, kernel_set);
        let moment = gradient_moment(kernel_set, V::DIM);
        let particles = lattice_state::<V>(&scene, hydrostatic);
        let side = |reading, y| probe::<V>(&format!("{reading}-{y}"), 0.0, y).read_by(reading);
        let mut probes: Vec<Probe> = Vec::new();
        for y in heights.into_iter().filter(|&y| y > 0.0) {
            probes.push(side(ProbeReading::Corrected, y));
        }
        for y in interior_rows() {
            probes.push(side(ProbeReading::WallForce, y));
        }
        let mut on_floor = |name: &str, reading| {
            let mut p = probe::<V>(name, WIDTH / 2.0, 0.0).read_by(reading);
            p.position[0] = WIDTH / 2.0;
            probes.push(p);
        };
        on_floor("floor-force", ProbeReading::WallForce);
        on_floor("floor-corrected", ProbeReading::Corrected);
        on_floor("floor-shepard", ProbeReading::Shepard);
        let samples = wall_samples(&scene, &particles, &probes);
        let round_off = 1e-12 * RHO0 * G * HEIGHT;
        for (probe, s) in probes.iter().zip(&samples) {
            let truth = hydrostatic(probe.position[1]);
            let (want, tolerance) = match probe.reading {
                Some(ProbeReading::WallForce) => (moment * truth, round_off),
                Some(ProbeReading::Corrected) => (truth, round_off),
                _ => continue,
            };
            assert!(
                (s.pressure - want).abs() <= tolerance,
                "{kernel_set} {}D {}: {} Pa, want {want} Pa",
                V::DIM,
                probe.name,
                s.pressure
            );
        }
        let shepard = samples.last().unwrap().pressure;
        let short = hydrostatic(0.0) - shepard;
        assert!(
            short >= RHO0 * G * DX / 2.0 - round_off,
            "control, {kernel_set} {}D: Shepard on the floor reads {shepard} Pa, short by {short} Pa",
            V::DIM
        );
    }
}

#[test]
fn the_hydrostatic_field_reads_true_on_the_walls_2d() {
    the_hydrostatic_field_reads_true_on_the_walls::<DVec2>();
}

#[test]
fn the_hydrostatic_field_reads_true_on_the_walls_3d() {
    the_hydrostatic_field_reads_true_on_the_walls::<DVec3>();
}

/// A reading that needs a face is refused off one (in the fluid, at a corner, without a
/// tank), and a bad diameter is refused, each naming the probe.
#[test]
fn wall_readings_off_a_face_and_bad_diameters_are_refused() {
    let scene = column(2, KernelSetName::WendlandC2);
    let cases = [
        (
            probe::<DVec2>("inside", 0.05, 0.1).read_by(ProbeReading::WallForce),
            "one wall face",
        ),
        (
            probe::<DVec2>("corner", 0.0, 0.0).read_by(ProbeReading::Corrected),
            "one wall face",
        ),
        (
            probe::<DVec2>("thin", 0.0, 0.1).with_diameter(0.0),
            "positive finite",
        ),
        (
            probe::<DVec2>("nan", 0.0, 0.1).with_diameter(f64::NAN),
            "positive finite",
        ),
    ];
    for (bad, part) in cases {
        let mut s = scene.clone();
        s.probes = vec![bad.clone()];
        let message = s.validate().unwrap_err().to_string();
        assert!(
            message.contains(part) && message.contains(&format!("{:?}", bad.name)),
            "{message}"
        );
    }
    let on_face = probe::<DVec2>("wall", 0.0, 0.1).read_by(ProbeReading::WallForce);
    let error =
        ProbeSampler::<DVec2>::new(std::slice::from_ref(&on_face), &scene.params).unwrap_err();
    assert!(
        matches!(error, ProbeError::NotOnFace { .. }),
        "without a tank: {error:?}"
    );
    // The control: the same probe on the tank's face, and the default reading there.
    let mut s = scene.clone();
    s.probes = vec![on_face, probe::<DVec2>("default", WIDTH, 0.1)];
    let sampler = s.probe_sampler::<DVec2>(&s.params).unwrap();
    assert_eq!(
        sampler.readings().collect::<Vec<_>>(),
        [ProbeReading::WallForce, ProbeReading::WallForce]
    );
}

/// A scene's `reading` and `diameter` keys load, reach the sampler and survive a round
/// trip; an unknown reading is refused by name.
#[test]
fn readings_and_diameters_load_from_a_scene_and_round_trip() {
    let probes = "[[probes]]\nname = \"sensor\"\nposition = [1.2, 0.05]\nreading = \"corrected\"\ndiameter = 0.009\n\
                  [[probes]]\nname = \"gauge\"\nposition = [0.6, 0.05]\n";
    let scene = dam_break_with("", probes).unwrap();
    assert_eq!(scene.probes[0].reading, Some(ProbeReading::Corrected));
    assert_eq!(scene.probes[0].diameter, Some(0.009));
    let sampler = scene.probe_sampler::<DVec2>(&scene.params).unwrap();
    assert_eq!(
        sampler.readings().collect::<Vec<_>>(),
        [ProbeReading::Corrected, ProbeReading::Shepard]
    );
    assert_eq!(
        Scene::from_toml_str(&scene.to_toml_string()).unwrap(),
        scene
    );
    let error = dam_break_with("", &probes.replace("corrected", "pitot")).unwrap_err();
    assert!(error.to_string().contains("pitot"), "{error}");
}
