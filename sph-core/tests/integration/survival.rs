//! The survival kit's API: mass shortcuts, smoothing-length and sound-speed advice, rescaling
//! and the calibrated mass, each against a closed form or a control that must fail.

use sph_core::glam::DVec2;
use sph_core::kernels::{Kernel, KernelSetName, Poly6};
use sph_core::lattice::lattice_sum;
use sph_core::survival::calibration::{
    CalibrationError, CalibrationOptions, MAX_ESCAPED_FRACTION, Settled, SettlingOptions,
    calibrate_mass, settle,
};
use sph_core::survival::mass::{MassShortcut, mass_estimates};
use sph_core::survival::rescale::{RescaleError, RescaleMode, rescale};
use sph_core::survival::smoothing::{smoothing_at, smoothing_for_neighbours, volume_mass_crossing};
use sph_core::survival::sound_speed::{density_variation, sound_speed_for, step_advice};
use sph_core::{BoundKind, Params, Scene, SceneError, Viscosity};
use std::f64::consts::PI;

/// The relaxation tests' 2D column (H = 0.16 m, 8 x 16 particles, Wendland C2, form A,
/// artificial viscosity alpha = 0.02) at sound speed `c`, without a `[relax]` table.
fn column(c: f64) -> Scene {
    let text = super::relaxation::COLUMN
        .replace("{relax}", "")
        .replace("sound_speed = 12.53", &format!("sound_speed = {c:?}"));
    assert!(text.contains(&format!("sound_speed = {c:?}")));
    Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}"))
}

/// 10 sqrt(g H) for the column.
const C_HIGH: f64 = 12.53;

/// Dimensionless results of a settling run: mean density over rho0, settled height over H,
/// pressure error over rho0 g H.
fn dimensionless(s: &Settled) -> [f64; 3] {
    [
        s.mean_density_ratio,
        s.settled_height / s.initial_height,
        s.pressure_error,
    ]
}

#[test]
fn count_kept_rescaling_gives_the_same_dimensionless_column_and_unscaled_c_does_not() {
    let scene = column(C_HIGH);
    let options = SettlingOptions::default();
    let settled = |s: &Scene| settle(s, s.mass_value::<DVec2>(), &options).unwrap();
    let base = dimensionless(&settled(&scene));
    // 64 times the volume: lengths by s = 4, times and speeds by sqrt(s) = 2, masses by 16.
    // Powers of two scale every product, quotient and square root of the run exactly in
    // binary floating point, so the dimensionless results are bit for bit the same.
    let quadrupled = rescale(&scene, 64.0, RescaleMode::KeepCount).unwrap();
    assert_eq!(quadrupled.length_scale, 4.0);
    assert_eq!(dimensionless(&settled(&quadrupled.scene)), base);
    // 10 times the volume: the scale factors carry a round-off of about 1e-16 each, which a
    // damped column does not amplify much over its 524 steps (measured: 3e-15); the
    // tolerance 1e-9 is far above that and far below the control's difference.
    let tenfold = rescale(&scene, 10.0, RescaleMode::KeepCount).unwrap();
    let scaled = dimensionless(&settled(&tenfold.scene));
    for (a, b) in scaled.iter().zip(&base) {
        assert!((a - b).abs() < 1e-9 * b.abs(), "{scaled:?} vs {base:?}");
    }
    // Control: the same tenfold column with the sound speed left unscaled is a different
    // problem (Mach number sqrt(10^(1/3)) = 1.47 times higher): its density error is about
    // 10^(1/3) = 2.15 times the base's (measured 1.1375e-2 against 5.23e-3).
    let mut unscaled = tenfold.scene.clone();
    unscaled.params.sound_speed = scene.params.sound_speed;
    let control = dimensionless(&settled(&unscaled));
    let error_ratio = (control[0] - 1.0) / (base[0] - 1.0);
    assert!((error_ratio - 10f64.cbrt()).abs() < 0.2, "{error_ratio}");
}

#[test]
fn rescaling_keeps_what_its_mode_says_and_refuses_an_invalid_result() {
    let scene = column(C_HIGH);
    let n = scene.estimate().fluid_particles;
    let kept = rescale(&scene, 1.0 / 8.0, RescaleMode::KeepCount).unwrap();
    assert_eq!(kept.scene.estimate().fluid_particles, n);
    assert_eq!(kept.scene.spacing, 0.5 * scene.spacing);
    // The density variation (v/c)^2 is kept by both modes.
    let spacing = rescale(&scene, 8.0, RescaleMode::KeepSpacing).unwrap();
    assert_eq!(spacing.scene.estimate().fluid_particles, 4.0 * n);
    assert_eq!(spacing.scene.spacing, scene.spacing);
    let variation = |s: &Scene| {
        density_variation(
            s.params.sound_speed,
            (2.0 * 9.81 * s.geometry.fluid_height()).sqrt(),
        )
    };
    for r in [&kept, &spacing] {
        assert!(
            (r.density_variation - variation(&scene)).abs() < 1e-12,
            "{}",
            r.density_variation
        );
    }
    // Spacing kept, the CFL bound lambda h / c falls by sqrt(s) with c.
    let at_rest = |s: &Scene| s.params.step_bounds(2, 0.0, 9.81).cfl;
    assert!((spacing.bounds.cfl - at_rest(&scene) / 2f64.sqrt()).abs() < 1e-15);
    // Refusals: a ratio that is not a volume; a result above the particle limit (1e7) or
    // thinner than a spacing.
    assert!(matches!(
        rescale(&scene, 0.0, RescaleMode::KeepCount),
        Err(RescaleError::Ratio(_))
    ));
    assert!(matches!(
        rescale(&scene, f64::NAN, RescaleMode::KeepCount),
        Err(RescaleError::Ratio(_))
    ));
    let huge = rescale(&scene, 1e9, RescaleMode::KeepSpacing).unwrap_err();
    assert!(
        matches!(
            huge,
            RescaleError::Invalid(SceneError::TooManyParticles { .. })
        ),
        "{huge}"
    );
    let tiny = rescale(&scene, 1e-6, RescaleMode::KeepSpacing).unwrap_err();
    assert!(
        matches!(tiny, RescaleError::Invalid(SceneError::EmptyFluid { .. })),
        "{tiny}"
    );
}

#[test]
fn the_volume_mass_crossing_is_the_closed_form_of_each_density_kernel() {
    // W(0) = C / h^D, so dx^D W(0) = 1 at h/dx = C^(1/D): 2D poly6 4/pi, cubic 40/(7 pi),
    // Wendland C2 7/pi; 3D poly6 315/(64 pi), cubic 8/pi, Wendland C2 21/(2 pi). The muller set
    // sums density with poly6. Tolerance 1e-12: the round-off of a power; a constant 1 % off
    // (the control) moves the crossing by 1/D % = 5e-3 or more.
    let constants = [
        (KernelSetName::Poly6Only, 2, 4.0 / PI),
        (KernelSetName::Muller, 2, 4.0 / PI),
        (KernelSetName::Cubic, 2, 40.0 / (7.0 * PI)),
        (KernelSetName::WendlandC2, 2, 7.0 / PI),
        (KernelSetName::Poly6Only, 3, 315.0 / (64.0 * PI)),
        (KernelSetName::Cubic, 3, 8.0 / PI),
        (KernelSetName::WendlandC2, 3, 21.0 / (2.0 * PI)),
    ];
    for (set, dim, c) in constants {
        let crossing = volume_mass_crossing(set, dim);
        let exact = |c: f64| c.powf(1.0 / dim as f64);
        assert!(
            (crossing - exact(c)).abs() < 1e-12,
            "{set:?} {dim}D: {crossing}"
        );
        assert!(
            (crossing - exact(1.01 * c)).abs() > 1e-3,
            "{set:?} {dim}D control"
        );
        // Just above the crossing the mass rho0 dx^D satisfies the bound, just below it not.
        assert!(smoothing_at(set, dim, 1.001 * crossing).self_ratio_volume_mass < 1.0);
        assert!(smoothing_at(set, dim, 0.999 * crossing).self_ratio_volume_mass > 1.0);
    }
}

#[test]
fn the_self_ratio_at_the_lattice_mass_stays_below_one_and_reaches_it_at_h_equal_dx() {
    for set in KernelSetName::ALL {
        for dim in [2, 3] {
            // At h = dx the support holds only the particle itself (its nearest neighbours lie
            // at r = h, where W = 0): m W(0) = rho0 exactly, up to round-off.
            let alone = smoothing_at(set, dim, 1.0);
            assert_eq!(alone.neighbours, 0);
            assert!(
                (alone.self_ratio_lattice_mass - 1.0).abs() < 1e-12,
                "{set:?} {dim}D"
            );
            for ratio in [1.2, 1.5, 2.0, 3.0] {
                let a = smoothing_at(set, dim, ratio);
                assert!(a.neighbours > 0 && a.self_ratio_lattice_mass < 1.0, "{a:?}");
            }
        }
    }
}

#[test]
fn smoothing_for_a_neighbour_count_gives_about_that_many_lattice_neighbours() {
    for (dim, target) in [(2, 20.0), (2, 50.0), (3, 30.0), (3, 100.0)] {
        let a = smoothing_for_neighbours(KernelSetName::Cubic, dim, target);
        // The lattice count inside a disc or ball differs from its volume by about its
        // surface in cells (Gauss's circle problem): 2 pi r in 2D, 4 pi r^2 in 3D.
        let r = a.h_over_dx;
        let surface = if dim == 2 {
            2.0 * PI * r
        } else {
            4.0 * PI * r * r
        };
        assert!((a.neighbours as f64 - target).abs() < surface, "{a:?}");
        // Check 1's figures at that h, against the lattice sums computed here from the cubic
        // spline written out (bound 1e-12: round-off of a few hundred terms of order 1e-2).
        let (sum, moment, neighbours) = cubic_lattice_figures(dim, r);
        assert_eq!(a.neighbours, neighbours, "{a:?}");
        for (what, got, want) in [
            ("lattice sum", a.lattice_sum, sum),
            ("gradient moment", a.gradient_moment, moment),
        ] {
            assert!(
                (got - want).abs() < 1e-12,
                "{dim}D, {target} neighbours: {what} {got} against {want} summed by hand \
                 (bound 1e-12: round-off)"
            );
        }
    }
}

/// The cubic spline's lattice sum `sum_j W(r_j)`, gradient moment `sum_j x_j^2 |dW/dr|/r_j`
/// and neighbour count `0 < r_j < h` on the unit lattice, support h, by brute force with the
/// kernel written out (Monaghan & Lattanzio 1985 with support h: `f(q) = 6 (q^3 - q^2) + 1`
/// inside q = 1/2, `2 (1 - q)^3` outside; `f'` = `18 q^2 - 12 q`, `-6 (1 - q)^2`;
/// `K = 40/(7 pi h^2)` in 2D, `8/(pi h^3)` in 3D).
fn cubic_lattice_figures(dim: usize, h: f64) -> (f64, f64, usize) {
    let norm = if dim == 2 {
        40.0 / (7.0 * PI * h * h)
    } else {
        8.0 / (PI * h.powi(3))
    };
    let reach = h.ceil() as i64;
    let (mut sum, mut moment, mut neighbours) = (0.0, 0.0, 0);
    let zs = if dim == 2 { 0..=0 } else { -reach..=reach };
    for i in -reach..=reach {
        for j in -reach..=reach {
            for k in zs.clone() {
                let (x, y, z) = (i as f64, j as f64, k as f64);
                let r = (x * x + y * y + z * z).sqrt();
                let q = r / h;
                if q >= 1.0 {
                    continue;
                }
                let (f, df) = if q <= 0.5 {
                    (6.0 * (q * q * q - q * q) + 1.0, 18.0 * q * q - 12.0 * q)
                } else {
                    (2.0 * (1.0 - q).powi(3), -6.0 * (1.0 - q).powi(2))
                };
                sum += norm * f;
                if r > 0.0 {
                    moment += x * x * (-norm / h * df) / r;
                    neighbours += 1;
                }
            }
        }
    }
    (sum, moment, neighbours)
}

#[test]
fn the_mass_shortcuts_relate_to_the_lattice_mass_by_the_lattice_sum() {
    let (dx, rho0) = (0.01, 1000.0);
    let params = Params {
        h: 0.02,
        kernel_set: KernelSetName::Muller,
        ..Params::default()
    };
    let masses = mass_estimates(&params, dx, 2);
    let rule = |r| masses.iter().find(|m| m.rule == r).unwrap();
    let volume = rule(MassShortcut::Volume);
    assert_eq!(volume.mass, rho0 * dx * dx);
    assert_eq!(rule(MassShortcut::ReducedVolume).mass, 0.8 * volume.mass);
    // rho0 dx^D over the lattice mass rho0 / sum W is the density kernel's lattice sum
    // (poly6 for muller; 1e-12: round-off of the two sums' orders).
    let poly6 = lattice_sum(&Poly6::<DVec2>::new(0.02), dx);
    assert!(
        (volume.over_lattice - poly6).abs() < 1e-12,
        "{} {poly6}",
        volume.over_lattice
    );
    // Control: the pressure kernel's (spiky's) lattice sum is not it.
    let spiky = lattice_sum(&sph_core::kernels::Spiky::<DVec2>::new(0.02), dx);
    assert!((volume.over_lattice - spiky).abs() > 0.05);
    let w0 = Poly6::<DVec2>::new(0.02).w(0.0);
    assert!((volume.self_ratio - volume.mass * w0 / rho0).abs() < 1e-15);
    // In 3D the lattice mass is the 3D one.
    let three = mass_estimates(&params, dx, 3);
    assert_eq!(three[1].mass, rho0 * dx.powi(3));
}

/// Sound speed and step advice against hand values. `c = v/sqrt(eta)`: 3 m/s at 1 % needs
/// 30 m/s, 2 m/s at 4 % 10 m/s, 1 m/s at 1e-4 100 m/s; `(v/c)^2` of 2 m/s at 40 m/s is
/// 0.0025. The defaults (h = 0.04 m, c = 20 m/s, lambda = 0.2, artificial alpha = 0.05,
/// g = 9.81 m/s^2) at `v = sqrt(2 g 0.5 m)` = 3.1320920 m/s in 2D: CFL 0.2 x 0.04/(20 + v) =
/// 3.4583988e-4 s (at rest 0.008/20 = 4e-4 s); viscous, with Monaghan's `nu = alpha c (h/2) /
/// (2 (D + 2))` = 0.05 x 20 x 0.02/8 = 2.5e-3 m^2/s, 0.125 h^2/nu = 0.08 s (3D: nu = 2e-3,
/// 0.1 s); force 0.25 sqrt(h/g) = 1.5963771e-2 s; so dt is the CFL's, and `(v/c)^2` =
/// 9.81/400 = 0.024525. With Muller's mu = 1000 Pa s (nu = 1 m^2/s) the viscous bound
/// 0.125 x 1.6e-3 = 2e-4 s is the smallest. Bound 1e-12 relative: round-off, with the hand
/// figures typed to 8 digits checked to 1e-7.
#[test]
fn sound_speed_and_step_advice_match_hand_values() {
    let close = |got: f64, want: f64, tol: f64, what: &str| {
        assert!(
            (got - want).abs() <= tol * want.abs(),
            "{what}: {got} against {want} by hand (bound {tol:e} relative)"
        );
    };
    for (v, eta, c) in [(3.0, 0.01, 30.0), (2.0, 0.04, 10.0), (1.0, 1e-4, 100.0)] {
        close(sound_speed_for(v, eta), c, 1e-12, "sound speed");
        close(density_variation(c, v), eta, 1e-12, "density variation");
    }
    close(
        density_variation(40.0, 2.0),
        0.0025,
        1e-12,
        "density variation",
    );
    let v = (2.0f64 * 9.81 * 0.5).sqrt();
    close(v, 3.1320920, 1e-7, "free-fall speed");
    let params = Params {
        sound_speed: 20.0,
        ..Params::default()
    };
    let advice = step_advice(&params, 2, v);
    let (moving, rest) = (advice.in_motion, advice.at_rest);
    close(moving.cfl, 0.2 * 0.04 / (20.0 + v), 1e-12, "CFL in motion");
    close(moving.cfl, 3.4583988e-4, 1e-7, "CFL in motion");
    close(rest.cfl, 4e-4, 1e-12, "CFL at rest");
    close(moving.viscous, 0.08, 1e-12, "viscous");
    close(rest.viscous, 0.08, 1e-12, "viscous at rest");
    close(moving.force, 0.25 * (0.04f64 / 9.81).sqrt(), 1e-12, "force");
    close(moving.force, 1.5963771e-2, 1e-7, "force");
    close(rest.force, moving.force, 1e-12, "force at rest");
    close(advice.dt, moving.cfl, 1e-12, "dt");
    assert_eq!(advice.limit, BoundKind::Cfl);
    close(
        advice.density_variation,
        0.024525,
        1e-12,
        "density variation",
    );
    close(
        step_advice(&params, 3, v).in_motion.viscous,
        0.1,
        1e-12,
        "3D viscous",
    );
    let viscous = Params {
        viscosity: Viscosity::Muller { mu: 1000.0 },
        ..params
    };
    let advice = step_advice(&viscous, 2, v);
    close(advice.dt, 2e-4, 1e-12, "Muller's viscous bound");
    assert_eq!(advice.limit, BoundKind::Viscous);
}

/// The lattice mass of [`column`].
fn lattice_mass() -> f64 {
    column(C_HIGH).mass_value::<DVec2>()
}

#[test]
fn calibration_converges_at_a_high_sound_speed_by_making_the_column_shallower() {
    // At c = 10 sqrt(g H) the column's compression is g H / (2 c^2) = 0.50 % (measured with
    // the lattice mass: 0.52 %), above a tolerance of 0.4 %.
    let scene = column(C_HIGH);
    let options = CalibrationOptions {
        tolerance: 0.004,
        ..CalibrationOptions::default()
    };
    let mut seen = Vec::new();
    let calibration = calibrate_mass(&scene, &options, |s| seen.push(*s)).unwrap();
    assert_eq!(seen, calibration.iterates);
    let (start, end) = (calibration.iterates[0], *calibration.calibrated());
    assert_eq!(start.mass, lattice_mass());
    assert!(start.density_error() > options.tolerance, "{start:?}");
    assert!(end.density_error().abs() <= options.tolerance, "{end:?}");
    assert!(
        calibration
            .iterates
            .iter()
            .all(|s| s.escaped_fraction <= options.max_escaped)
    );
    // The density of a settled free-surface column is set by its weight, not by the mass:
    // the mass falls by a third (measured 0.65 of the lattice mass) for 0.3 % of density,
    // and the column is a sixth shallower (measured 0.82 H against 0.99 H). The bounds 0.2
    // and 0.1 are margins under these measured drops (0.35 and 0.17), not derived.
    let mass_drop = 1.0 - end.mass / start.mass;
    assert!(mass_drop > 0.2, "{mass_drop}");
    let height_drop = 1.0 - end.settled_height / start.settled_height;
    assert!(height_drop > 0.1, "{height_drop}");
    assert!(start.density_error() - end.density_error() < 0.01 * mass_drop);
}

#[test]
fn at_a_low_sound_speed_the_walls_give_way_before_the_density_reaches_rho0() {
    // At c = 3 sqrt(g H) (compression 5.6 %), the mass the iteration asks for packs the
    // fluid so close that it leaks through the wall particles (measured at 0.47 of the
    // lattice mass: a third of the fluid).
    let scene = column(0.3 * C_HIGH);
    match calibrate_mass(&scene, &CalibrationOptions::default(), |_| {}) {
        Err(CalibrationError::WallsBreached { mass, iterates }) => {
            let last = iterates.last().unwrap();
            assert_eq!(last.mass, mass);
            assert!(last.escaped_fraction > MAX_ESCAPED_FRACTION && mass < lattice_mass());
            assert!(
                iterates[..iterates.len() - 1]
                    .iter()
                    .all(|s| s.escaped_fraction <= MAX_ESCAPED_FRACTION)
            );
        }
        other => panic!("expected WallsBreached, got {other:?}"),
    }
}

#[test]
fn a_calibration_out_of_runs_or_without_a_tank_says_so() {
    // One run cannot bring the lattice mass's 0.52 % within 0.4 % (the control, with eight
    // runs, does above).
    let options = CalibrationOptions {
        tolerance: 0.004,
        max_runs: 1,
        ..CalibrationOptions::default()
    };
    match calibrate_mass(&column(C_HIGH), &options, |_| {}) {
        Err(error @ CalibrationError::NotConverged { .. }) => {
            let CalibrationError::NotConverged { iterates, .. } = &error else {
                unreachable!()
            };
            assert_eq!(iterates.len(), 1);
            assert!(error.to_string().contains("did not converge"), "{error}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let blob = Scene::from_file("../data/scenes/blob_3d.toml".as_ref()).unwrap();
    assert!(matches!(
        calibrate_mass(&blob, &CalibrationOptions::default(), |_| {}),
        Err(CalibrationError::NoTank)
    ));
}

#[test]
fn wall_mass_sets_the_walls_apart_from_the_fluid() {
    use sph_core::{Kind, Mass, MassRule};
    let lattice = lattice_mass();
    let masses = |scene: &Scene| {
        let p = scene.build::<DVec2>().unwrap();
        let of = |kind| {
            (0..p.len())
                .filter(|&i| p.kind[i] == kind)
                .map(|i| p.mass[i])
                .fold(f64::NAN, f64::max)
        };
        (of(Kind::Fluid), of(Kind::Wall))
    };
    let lighter = Scene {
        mass: Mass::Value(0.7 * lattice),
        ..column(C_HIGH)
    };
    // Control: by default the walls take the fluid's mass.
    assert_eq!(masses(&lighter), (0.7 * lattice, 0.7 * lattice));
    let walls = Scene {
        wall_mass: Some(Mass::Named(MassRule::Lattice)),
        ..lighter
    };
    assert_eq!(masses(&walls), (0.7 * lattice, lattice));
    let text = walls.to_toml_string();
    assert!(text.contains("wall_mass = \"lattice\""), "{text}");
    assert_eq!(Scene::from_toml_str(&text).unwrap(), walls);
    // A wall mass above the self-contribution bound is refused like a fluid mass.
    let heavy = Scene {
        wall_mass: Some(Mass::Value(100.0 * lattice)),
        ..walls
    };
    assert!(matches!(heavy.validate(), Err(SceneError::Mass(_))));
}
