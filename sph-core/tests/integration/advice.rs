//! The advice API (`survival::advice`): the geometry holds the volume asked for and the
//! nearest whole-lattice count; the sound speed gives the target density variation; every
//! bad request is refused naming its option, each beside a control just on the valid side;
//! the scene validates, builds the advised count and survives a TOML round trip; the
//! calibration's mass ends in the scene and its failure is passed through.

use sph_core::glam::{DVec2, DVec3};
use sph_core::params::STANDARD_GRAVITY;
use sph_core::survival::advice::{
    Advice, AdviceError, AdviceOption, AdviceRequest, MAX_DENSITY_VARIATION, Shape, advise,
};
use sph_core::survival::calibration::{CalibrationError, CalibrationOptions};
use sph_core::{Geometry, Mass, MassRule, Scene};

/// Relative round-off of the few operations between a request and its figures (a cube
/// root, products and quotients of f64s: a few ulps).
const ROUND_OFF: f64 = 1e-12;

/// A request without calibration (the calibration has its own tests below).
fn request(volume_litres: f64, particles: usize, dim: usize, shape: Shape) -> AdviceRequest {
    AdviceRequest {
        dim,
        shape,
        calibration: None,
        ..AdviceRequest::new(volume_litres, particles)
    }
}

fn advice(request: &AdviceRequest) -> Advice {
    advise(request, |_| {}).unwrap_or_else(|e| panic!("{request:?} is a good request: {e}"))
}

fn refused(request: &AdviceRequest) -> AdviceError {
    match advise(request, |_| {}) {
        Ok(advice) => panic!("{request:?} must be refused, got {:?}", advice.geometry),
        Err(error) => error,
    }
}

/// Fluid particles of a block m spacings wide: m x 2m (x m).
fn block_count(m: usize, dim: usize) -> i64 {
    2 * (m as i64).pow(dim as u32)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= ROUND_OFF * b.abs()
}

#[test]
fn the_geometry_holds_the_volume_and_the_nearest_whole_lattice_count() {
    for (shape, dim, litres, particles) in [
        (Shape::Column, 2, 1.0, 2000),
        (Shape::Column, 3, 0.1, 5000),
        (Shape::DamBreak, 2, 10.0, 777),
        (Shape::DamBreak, 3, 2.5, 20_000),
    ] {
        let a = advice(&request(litres, particles, dim, shape));
        let g = &a.geometry;
        let case = format!("{shape} {dim}D {litres} l {particles}");
        // The volume: width x height x depth (the slice's depth in 2D) is V, to round-off.
        assert!(
            close(g.volume(), litres * 1e-3),
            "{case}: volume {} m^3, asked {} m^3 (round-off {ROUND_OFF:e})",
            g.volume(),
            litres * 1e-3
        );
        assert!(
            close(g.height, 2.0 * g.width) && close(g.depth, g.width),
            "{case}: {g:?}"
        );
        if shape == Shape::Column {
            // H = (4 V)^(1/3).
            assert!(
                close(g.height, (4e-3 * litres).cbrt()),
                "{case}: H = {}",
                g.height
            );
        } else {
            // The example's proportions: a tank 4a long and 2.5a high (a deep in 3D).
            assert!(close(g.tank[0], 4.0 * g.width) && close(g.tank[1], 2.5 * g.width));
        }
        // A whole lattice: m x 2m (x m) with dx = width / m, whose count is nearest the
        // request among its neighbours m - 1 and m + 1 (the lattice rounding).
        let m = g.counts[0];
        assert_eq!(g.counts[1], 2 * m, "{case}");
        assert_eq!(g.fluid_particles as i64, block_count(m, dim), "{case}");
        assert!(
            close(a.spacing * m as f64, g.width),
            "{case}: dx = {}",
            a.spacing
        );
        let miss = |m: usize| (block_count(m, dim) - particles as i64).abs();
        assert!(
            miss(m) <= miss(m - 1) && miss(m) <= miss(m + 1),
            "{case}: m = {m} misses the request by {}, m - 1 by {}, m + 1 by {}",
            miss(m),
            miss(m - 1),
            miss(m + 1)
        );
        assert!(
            close(
                a.count_error(),
                g.fluid_particles as f64 / particles as f64 - 1.0
            ),
            "{case}"
        );
        assert!(close(a.h, 2.0 * a.spacing), "{case}: h = {}", a.h);
    }
}

#[test]
fn the_nearest_count_is_chosen_not_the_one_below() {
    // 2000 particles in 2D: (2000/2)^(1/2) = 31.6, so 32 x 64 = 2048 (+2.4 %) beats 31 x 62 =
    // 1922 (-3.9 %); a floor of the estimate would pick the latter.
    let a = advice(&request(1.0, 2000, 2, Shape::Column));
    assert_eq!(a.geometry.counts, [32, 64]);
    assert!(
        (a.count_error() - 0.024).abs() < 1e-12,
        "{}",
        a.count_error()
    );
}

#[test]
fn the_sound_speed_gives_the_target_density_variation() {
    for eta in [0.01, 0.003, MAX_DENSITY_VARIATION] {
        let a = advice(&AdviceRequest {
            density_variation: eta,
            ..request(1.0, 800, 2, Shape::Column)
        });
        // eta = (sqrt(2 g H) / c)^2, computed here from the geometry's H.
        let v = (2.0 * STANDARD_GRAVITY * a.geometry.height).sqrt();
        assert!(close(a.free_fall_speed, v), "{} vs {v}", a.free_fall_speed);
        let implied = (v / a.sound_speed).powi(2);
        assert!(
            close(implied, eta),
            "c = {} gives {implied}, target {eta}",
            a.sound_speed
        );
        assert!(close(a.density_variation, eta));
        assert_eq!(a.scene().params.sound_speed, a.sound_speed);
    }
    // A given sound speed is kept, and its own variation reported.
    let a = advice(&AdviceRequest {
        sound_speed: Some(12.5),
        ..request(1.0, 800, 2, Shape::Column)
    });
    assert_eq!(a.sound_speed, 12.5);
    let v2 = 2.0 * STANDARD_GRAVITY * a.geometry.height;
    assert!(close(a.density_variation, v2 / (12.5 * 12.5)));
}

#[test]
fn a_sound_speed_above_the_variation_bound_is_refused_and_one_just_inside_is_not() {
    let base = request(1.0, 800, 2, Shape::Column);
    let v = advice(&base).free_fall_speed;
    // c at exactly 10 % is the bound; 1 % lower c is past it.
    let at_bound = v / MAX_DENSITY_VARIATION.sqrt();
    let inside = advice(&AdviceRequest {
        sound_speed: Some(at_bound * 1.01),
        ..base
    });
    assert!(inside.density_variation < MAX_DENSITY_VARIATION);
    let error = refused(&AdviceRequest {
        sound_speed: Some(at_bound * 0.99),
        ..base
    });
    assert!(
        matches!(error, AdviceError::SoundSpeedTooLow { minimum, .. } if close(minimum, at_bound)),
        "{error}"
    );
    assert_eq!(error.option(), Some(AdviceOption::SoundSpeed));
    let message = error.to_string();
    assert!(
        message.contains("leave sound_speed out") && message.contains("use at least"),
        "{message}"
    );
    // A front end's name for the option replaces the field where the message says what to
    // change.
    let named = error.named(|_| "--c").to_string();
    assert!(named.contains("leave --c out"), "{named}");
    // The notes' 1 m/s, below the free-fall speed, is refused too.
    assert!(matches!(
        refused(&AdviceRequest {
            sound_speed: Some(1.0),
            ..base
        }),
        AdviceError::SoundSpeedTooLow { .. }
    ));
}

#[test]
fn bad_requests_are_refused_naming_the_option() {
    let good = request(1.0, 800, 2, Shape::Column);
    let cases: Vec<(AdviceRequest, AdviceOption)> = vec![
        (
            AdviceRequest {
                volume_litres: 0.0,
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                volume_litres: -1.0,
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                volume_litres: f64::NAN,
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                volume_litres: f64::INFINITY,
                ..good
            },
            AdviceOption::Volume,
        ),
        (AdviceRequest { dim: 1, ..good }, AdviceOption::Dim),
        (AdviceRequest { dim: 4, ..good }, AdviceOption::Dim),
        (
            AdviceRequest {
                h_over_dx: 1.1,
                ..good
            },
            AdviceOption::HOverDx,
        ),
        (
            AdviceRequest {
                h_over_dx: 21.0,
                ..good
            },
            AdviceOption::HOverDx,
        ),
        (
            AdviceRequest {
                h_over_dx: f64::NAN,
                ..good
            },
            AdviceOption::HOverDx,
        ),
        (
            AdviceRequest {
                density_variation: 0.0,
                ..good
            },
            AdviceOption::DensityVariation,
        ),
        (
            AdviceRequest {
                density_variation: 0.11,
                ..good
            },
            AdviceOption::DensityVariation,
        ),
        (
            AdviceRequest {
                density_variation: f64::NAN,
                ..good
            },
            AdviceOption::DensityVariation,
        ),
        (
            AdviceRequest {
                sound_speed: Some(-3.0),
                ..good
            },
            AdviceOption::SoundSpeed,
        ),
        (
            AdviceRequest {
                sound_speed: Some(f64::NAN),
                ..good
            },
            AdviceOption::SoundSpeed,
        ),
        (
            AdviceRequest {
                particles: 0,
                ..good
            },
            AdviceOption::Particles,
        ),
        // 2e7 fluid particles are above the default particle limit.
        (
            AdviceRequest {
                particles: 20_000_000,
                ..good
            },
            AdviceOption::Particles,
        ),
    ];
    for (bad, option) in cases {
        let error = refused(&bad);
        assert_eq!(error.option(), Some(option), "{bad:?}: {error}");
        let message = error.to_string();
        let named = error.named(|_| "NAME").to_string();
        assert!(
            message.contains(option.field()) && named.contains(&format!("{option} (NAME)")),
            "{bad:?}: the message names {option:?}: {message}; {named}"
        );
    }
    // The controls, just on the valid side of each bound.
    for ok in [
        AdviceRequest {
            volume_litres: 1e-6,
            ..good
        },
        AdviceRequest {
            dim: 3,
            particles: 432,
            ..good
        },
        AdviceRequest {
            h_over_dx: 1.2,
            ..good
        },
        AdviceRequest {
            h_over_dx: 4.0,
            particles: 4000,
            ..good
        },
        AdviceRequest {
            density_variation: 0.1,
            ..good
        },
    ] {
        advice(&ok);
    }
}

#[test]
fn too_few_particles_for_three_supports_are_refused_with_the_count_needed() {
    // h = 2 dx needs a block 6 spacings wide: 6 x 12 = 72 particles in 2D, 432 in 3D. 62 is
    // nearer 72 than 5 x 10 = 50 (the lattice rounds up to it); 61 is equally near both and
    // gets the smaller block.
    let ok = advice(&request(1.0, 62, 2, Shape::Column));
    assert_eq!(ok.geometry.fluid_particles, 72);
    for (dim, particles, needed) in [(2, 61, 72), (3, 300, 432)] {
        let error = refused(&request(1.0, particles, dim, Shape::DamBreak));
        assert!(
            matches!(error, AdviceError::TooFewParticles { needed: n, .. } if n == needed),
            "{dim}D {particles}: {error}"
        );
        assert!(
            error
                .to_string()
                .contains(&format!("at least {needed} particles"))
        );
    }
    // A larger h needs more: at h = 3 dx the block must be 9 wide (162 in 2D).
    let error = refused(&AdviceRequest {
        h_over_dx: 3.0,
        ..request(1.0, 100, 2, Shape::Column)
    });
    assert!(
        matches!(error, AdviceError::TooFewParticles { needed: 162, .. }),
        "{error}"
    );
}

#[test]
fn the_scene_validates_builds_the_advised_count_and_round_trips() {
    for (shape, dim, particles) in [
        (Shape::Column, 2, 800),
        (Shape::DamBreak, 2, 800),
        (Shape::Column, 3, 2000),
        (Shape::DamBreak, 3, 2000),
    ] {
        let a = advice(&request(0.5, particles, dim, shape));
        let scene = a.scene();
        scene.validate().unwrap();
        let fluid = match dim {
            2 => scene.build::<DVec2>().unwrap().fluid_count(),
            _ => scene.build::<DVec3>().unwrap().fluid_count(),
        };
        assert_eq!(fluid, a.geometry.fluid_particles, "{shape} {dim}D");
        assert_eq!(scene.mass, Mass::Named(MassRule::Lattice));
        let back = Scene::from_toml_str(&scene.to_toml_string()).unwrap();
        assert_eq!(&back, scene, "{shape} {dim}D: the TOML round trip");
        let crossing = a.geometry.height / a.sound_speed;
        match shape {
            Shape::Column => {
                assert!(matches!(scene.geometry, Geometry::Column(_)));
                assert!(scene.relax.is_some() && scene.probes.is_empty());
                assert!(close(scene.end_time, 20.0 * crossing));
            }
            Shape::DamBreak => {
                assert!(matches!(scene.geometry, Geometry::DamBreak(_)));
                assert!(scene.relax.is_none());
                assert_eq!(scene.probes.len(), 4);
                // On the far wall, at 0.025 to 0.25 of H.
                for probe in &scene.probes {
                    assert!(close(probe.position[0], a.geometry.tank[0]));
                    assert!(probe.position[1] <= 0.25 * a.geometry.height * (1.0 + ROUND_OFF));
                }
                let tau = scene.end_time * (STANDARD_GRAVITY / a.geometry.width).sqrt();
                assert!(close(tau, 5.0), "tau = {tau}");
            }
        }
        // The cap on the step is the bound at rest, which is at least the bound in motion.
        let (at_rest, _) = a.steps.at_rest.smallest();
        assert!(a.steps.dt <= at_rest);
        let steps = a.step_estimate();
        assert!(steps.run_at_rest <= steps.run_in_motion);
    }
}

/// A calibration settles a 10 x 20 column (m = 10, H/dx = 20) at c = 10 sqrt(2 g H): each run
/// is 13 crossings of about 50 steps, about 0.1 s.
fn calibrated_request(options: CalibrationOptions) -> AdviceRequest {
    AdviceRequest {
        calibration: Some(options),
        ..AdviceRequest::new(1.0, 200)
    }
}

#[test]
fn a_calibrated_mass_ends_in_the_scene_within_the_tolerance() {
    let options = CalibrationOptions::default();
    let mut runs = 0;
    let a = advise(&calibrated_request(options), |_| runs += 1).unwrap();
    let calibration = a.calibration.as_ref().expect("calibration was asked for");
    assert_eq!(
        runs,
        calibration.iterates.len(),
        "every settling run is reported"
    );
    let error = calibration.calibrated().density_error();
    assert!(
        error.abs() <= options.tolerance,
        "calibrated rho/rho0 - 1 = {error:e}, tolerance {:e}",
        options.tolerance
    );
    assert_eq!(a.scene().mass, Mass::Value(calibration.mass()));
    // The settling runs kept the walls at the lattice mass; so does the scene.
    assert_eq!(a.scene().wall_mass, Some(Mass::Named(MassRule::Lattice)));
    a.scene().validate().unwrap();
    // The iteration starts from the lattice mass.
    let lattice = a.scene().clone();
    let lattice = Scene {
        mass: Mass::Named(MassRule::Lattice),
        ..lattice
    };
    assert!(close(calibration.start_mass, lattice.mass_value::<DVec2>()));
}

#[test]
fn a_calibration_that_cannot_converge_passes_its_error_through() {
    // One run at a tolerance no settling run reaches (1e-12: the window's mean density
    // fluctuates far more).
    let options = CalibrationOptions {
        tolerance: 1e-12,
        max_runs: 1,
        ..CalibrationOptions::default()
    };
    match advise(&calibrated_request(options), |_| {}) {
        Err(AdviceError::Calibration(CalibrationError::NotConverged { iterates, .. })) => {
            assert_eq!(iterates.len(), 1)
        }
        other => panic!("expected the calibration's NotConverged, got {other:?}"),
    }
}
