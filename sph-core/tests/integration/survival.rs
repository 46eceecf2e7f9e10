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
use sph_core::{Params, Scene, SceneError};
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
        // Check 1's figures at that h: lattice sum and gradient moment within 30 % of 1.
        assert!(
            (a.lattice_sum - 1.0).abs() < 0.3 && (a.gradient_moment - 1.0).abs() < 0.3,
            "{a:?}"
        );
    }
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

#[test]
fn sound_speed_and_step_advice_match_their_formulas() {
    let v = (2.0f64 * 9.81 * 0.5).sqrt();
    for eta in [0.01, 0.001] {
        let c = sound_speed_for(v, eta);
        assert!((density_variation(c, v) - eta).abs() < 1e-15 * eta.max(1.0) * 10.0);
    }
    let params = Params {
        sound_speed: 20.0,
        ..Params::default()
    };
    let advice = step_advice(&params, 2, v);
    assert_eq!(advice.in_motion, params.step_bounds(2, v, 9.81));
    assert_eq!(advice.at_rest, params.step_bounds(2, 0.0, 9.81));
    assert_eq!(advice.dt, advice.in_motion.smallest().0);
    assert!(advice.in_motion.cfl < advice.at_rest.cfl);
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
    // and the column is a sixth shallower (measured 0.82 H against 0.99 H).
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
