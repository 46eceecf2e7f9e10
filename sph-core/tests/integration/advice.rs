//! The advice API (`survival::advice`): the geometry holds the volume asked for and the
//! nearest whole-lattice count; a block's and a tank's sizes give that block and tank to the
//! lattice's rounding, their volume and their shape; the sound speed gives the target density
//! variation; every bad request is refused naming its option, each beside a control just on
//! the valid side; the scene validates, builds the advised count and survives a TOML round
//! trip; the step estimate is within its bound of a run's steps (the count at rest is not);
//! the calibration's mass ends in the scene and its failure is passed through.

use sph_core::glam::{DVec2, DVec3};
use sph_core::params::STANDARD_GRAVITY;
use sph_core::survival::advice::{
    Advice, AdviceError, AdviceOption, AdviceRequest, MAX_DENSITY_VARIATION, Shape, Sizes, Water,
    advise,
};
use sph_core::survival::calibration::{CalibrationError, CalibrationOptions};
use sph_core::{Geometry, Mass, MassRule, Scene, Simulation};

/// Relative round-off of the few operations between a request and its figures (a cube
/// root, products and quotients of f64s: a few ulps).
const ROUND_OFF: f64 = 1e-12;

/// A request without calibration (the calibration has its own tests below).
fn request(volume_litres: f64, particles: usize, dim: usize, shape: Shape) -> AdviceRequest {
    AdviceRequest {
        dim,
        water: Water::Volume {
            volume_litres,
            shape,
        },
        calibration: None,
        ..AdviceRequest::new(volume_litres, particles)
    }
}

/// A request for a block `fluid` in a tank `tank` (`WxH[xD]`), without calibration, in the
/// sizes' dimension.
fn block(fluid: &str, tank: &str, particles: usize) -> AdviceRequest {
    let (fluid, tank): (Sizes, Sizes) = (fluid.parse().unwrap(), tank.parse().unwrap());
    AdviceRequest {
        dim: fluid.as_slice().len(),
        water: Water::Block { fluid, tank },
        calibration: None,
        ..AdviceRequest::new(1.0, particles)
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

/// A column of `volume_litres`.
fn volume(volume_litres: f64) -> Water {
    Water::Volume {
        volume_litres,
        shape: Shape::Column,
    }
}

#[test]
fn bad_requests_are_refused_naming_the_option() {
    let good = request(1.0, 800, 2, Shape::Column);
    let cases: Vec<(AdviceRequest, AdviceOption)> = vec![
        (
            AdviceRequest {
                water: volume(0.0),
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                water: volume(-1.0),
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                water: volume(f64::NAN),
                ..good
            },
            AdviceOption::Volume,
        ),
        (
            AdviceRequest {
                water: volume(f64::INFINITY),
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
            water: volume(1e-6),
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
        // A dam break's steps are counted at the bound in motion, after the impact at most
        // all of them; a column's at rest.
        let steps = a.step_estimate();
        let bound = match shape {
            Shape::Column => at_rest,
            Shape::DamBreak => a.steps.dt,
        };
        assert_eq!(steps.run, (scene.end_time / bound).ceil(), "{shape} {dim}D");
        assert!(steps.after_impact <= steps.run);
    }
}

/// About how many spacings high a block `asked` of `particles` is: `(N H^D / V)^(1/D)`.
fn n_y_estimate(particles: usize, asked: &[f64]) -> usize {
    let volume: f64 = asked.iter().product();
    let dim = asked.len() as f64;
    (particles as f64 * asked[1].powf(dim) / volume)
        .powf(1.0 / dim)
        .ceil() as usize
}

/// Whether each of `lattice`'s sizes is a whole number of spacings `dx` within half a spacing
/// of the one asked for (to round-off): the rounding the advice states.
fn within_lattice_rounding(lattice: &[f64], asked: &[f64], dx: f64) -> bool {
    lattice.len() == asked.len()
        && lattice.iter().zip(asked).all(|(&l, &a)| {
            let spacings = l / dx;
            (spacings - spacings.round()).abs() <= 1e-9 && (l - a).abs() <= dx / 2.0 + 1e-12
        })
}

#[test]
fn sizes_give_the_block_and_the_tank_asked_for_to_the_lattice_rounding() {
    for (fluid, tank, particles, shape) in [
        // The example's sizes: already a whole lattice at dx = 1 cm.
        ("0.4x0.8", "1.6x1.0", 3200, Shape::DamBreak),
        ("0.3x0.6", "1.2x0.75", 1800, Shape::DamBreak),
        // Not a whole lattice: the count is nearest at H/dx = 55, where the width 0.33 m is
        // 36.3 spacings; at 56 it is 36.96, which rounds less.
        ("0.33x0.5", "1.0x0.7", 2000, Shape::DamBreak),
        ("0.6x0.3", "1.2x0.5", 800, Shape::DamBreak),
        ("0.2x0.4", "0.2x0.5", 800, Shape::Column),
        ("0.25x0.3x0.1", "0.9x0.5x0.1", 6000, Shape::DamBreak),
        ("0.2x0.3x0.15", "0.2x0.45x0.15", 3000, Shape::Column),
    ] {
        let request = block(fluid, tank, particles);
        let a = advice(&request);
        let g = &a.geometry;
        let case = format!("{fluid} in {tank}, {particles}");
        let Water::Block {
            fluid: asked,
            tank: tank_asked,
        } = request.water
        else {
            unreachable!()
        };
        let (asked, tank_asked) = (asked.as_slice(), tank_asked.as_slice());
        assert_eq!(g.shape, shape, "{case}");
        // The height is kept: dx = H / n_y.
        assert_eq!(g.height, asked[1], "{case}");
        assert!(close(a.spacing, asked[1] / g.counts[1] as f64), "{case}");
        let dx = a.spacing;
        // The block and the tank: whole spacings within dx/2 of the sizes asked for.
        assert!(
            within_lattice_rounding(&g.fluid(), asked, dx),
            "{case}: {g:?}"
        );
        assert!(
            within_lattice_rounding(&g.tank, tank_asked, dx),
            "{case}: {g:?}"
        );
        for (axis, (&size, &n)) in g.fluid().iter().zip(&g.counts).enumerate() {
            assert!(close(size, n as f64 * dx), "{case}: axis {axis}");
            assert!(
                close(g.fluid_change()[axis], size / asked[axis] - 1.0),
                "{case}: the reported change of axis {axis}"
            );
        }
        assert_eq!(
            (g.fluid_asked.as_slice(), g.tank_asked.as_slice()),
            (asked, tank_asked)
        );
        // The count is the nearest among the neighbouring heights' lattices.
        let count = |n_y: usize| -> i64 {
            let dx = asked[1] / n_y as f64;
            asked
                .iter()
                .enumerate()
                .map(|(axis, &s)| {
                    if axis == 1 {
                        n_y as i64
                    } else {
                        (s / dx).round() as i64
                    }
                })
                .product()
        };
        // The height's count is the count-nearest one or a neighbour that rounds the sizes
        // less: |n_a dx / W_a - 1| at most, over the axes.
        let miss = |n_y: usize| (count(n_y) - particles as i64).abs();
        let rounding = |n_y: usize| {
            let dx = asked[1] / n_y as f64;
            asked
                .iter()
                .map(|&s| ((s / dx).round() * dx / s - 1.0).abs())
                .fold(0.0, f64::max)
        };
        let nearest = (1..10 * n_y_estimate(particles, asked))
            .min_by_key(|&n_y| miss(n_y))
            .unwrap();
        let n_y = g.counts[1];
        assert_eq!(count(n_y), g.fluid_particles as i64, "{case}");
        assert!(
            n_y.abs_diff(nearest) <= 1,
            "{case}: n_y = {n_y}, nearest {nearest}"
        );
        assert!(
            rounding(n_y) <= rounding(nearest) + 1e-12,
            "{case}: rounds {} against {} at the nearest count",
            rounding(n_y),
            rounding(nearest)
        );
        // The scene builds that block in that tank.
        let scene = a.scene();
        let built = match request.dim {
            2 => scene.build::<DVec2>().unwrap().fluid_count(),
            _ => scene.build::<DVec3>().unwrap().fluid_count(),
        };
        assert_eq!(built, g.fluid_particles, "{case}");
        assert_eq!(scene.geometry.tank(), Some(g.tank.clone()), "{case}");
        assert_eq!(scene.geometry.fluid_size(request.dim), g.fluid(), "{case}");
        let counts: Vec<usize> = scene
            .geometry
            .fluid_counts(request.dim, dx)
            .iter()
            .map(|&n| n as usize)
            .collect();
        assert_eq!(counts, g.counts, "{case}");
        // The control: a block a spacing wider than it was asked for is not within the
        // rounding.
        let mut wider = g.fluid();
        wider[0] += dx;
        assert!(!within_lattice_rounding(&wider, asked, dx), "{case}");
    }
}

#[test]
fn the_example_sizes_are_the_example_scene_and_a_volume_is_their_fixed_proportions() {
    let a = advice(&block("0.4x0.8", "1.6x1.0", 3200));
    let example = Scene::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../data/scenes/dam_break_2d.toml"
    )))
    .unwrap();
    assert_eq!(a.scene().geometry, example.geometry);
    assert_eq!(a.scene().spacing, example.spacing);
    let probes: Vec<Vec<f64>> = a
        .scene()
        .probes
        .iter()
        .map(|p| p.position.clone())
        .collect();
    let expected: Vec<Vec<f64>> = example.probes.iter().map(|p| p.position.clone()).collect();
    assert_eq!(probes.len(), expected.len());
    for (probe, expected) in probes.iter().zip(&expected) {
        assert!(
            probe.iter().zip(expected).all(|(p, e)| close(*p, *e)),
            "{probe:?}"
        );
    }
    // A volume is a block b x 2b (x b) in its shape's tank: the same geometry.
    for (shape, dim, litres, particles) in [
        (Shape::Column, 2, 1.0, 2000),
        (Shape::DamBreak, 2, 128.0, 3200),
        (Shape::DamBreak, 3, 2.5, 20_000),
    ] {
        let by_volume = advice(&request(litres, particles, dim, shape));
        let g = &by_volume.geometry;
        let fluid = match dim {
            2 => Sizes::new_2d(g.width, g.height),
            _ => Sizes::new_3d(g.width, g.height, g.depth),
        };
        let by_sizes = advice(&AdviceRequest {
            water: Water::block_in(fluid, shape),
            ..by_volume.request
        });
        assert_eq!(by_sizes.geometry.counts, g.counts, "{shape} {dim}D");
        assert_eq!(by_sizes.geometry.shape, shape);
        assert_eq!(
            by_sizes.scene().geometry,
            by_volume.scene().geometry,
            "{shape} {dim}D"
        );
    }
}

#[test]
fn the_volume_follows_from_the_sizes_and_a_2d_slice_is_as_deep_as_the_block_is_wide() {
    // 2D: a slice W deep, V = W H W; 3D: V = W H D.
    let two = advice(&block("0.3x0.6", "1.2x0.75", 1800));
    assert!(close(two.geometry.volume(), 0.3 * 0.6 * 0.3));
    assert_eq!(two.geometry.depth, two.geometry.width);
    let three = advice(&block("0.2x0.3x0.1", "0.9x0.5x0.1", 6000));
    assert!(close(three.geometry.volume(), 0.2 * 0.3 * 0.1));
    // A rounded block's volume is the lattice's: the lattice sizes' product.
    let rounded = advice(&block("0.33x0.5", "1.0x0.7", 2000));
    let g = &rounded.geometry;
    assert!(g.width != 0.33 && close(g.volume(), g.width * 0.5 * g.width));
    // The same block by volume: 54 l is b = (V/2)^(1/3) = 0.3 m, H = 0.6 m.
    let by_volume = advice(&request(54.0, 1800, 2, Shape::DamBreak));
    assert_eq!(by_volume.geometry.counts, two.geometry.counts);
    assert!(close(by_volume.geometry.width, 0.3) && close(by_volume.geometry.height, 0.6));
    // The control: the slice is not 1 m deep (that volume, 180 l, is another block).
    let metre_deep = advice(&request(180.0, 1800, 2, Shape::DamBreak));
    assert!(!close(metre_deep.geometry.width, two.geometry.width));
    // A block alone is in its shape's tank: a column's own width, a dam break's 4 W, both
    // 1.25 H high.
    let fluid: Sizes = "0.3x0.6x0.2".parse().unwrap();
    assert_eq!(
        Shape::Column.tank_for(fluid),
        Sizes::new_3d(0.3, 0.6 * 1.25, 0.2)
    );
    assert_eq!(
        Shape::DamBreak.tank_for(fluid),
        Sizes::new_3d(1.2, 0.6 * 1.25, 0.2)
    );
    let column = advice(&AdviceRequest {
        water: Water::block_in("0.3x0.6".parse().unwrap(), Shape::Column),
        ..block("0.3x0.6", "1.2x0.75", 1800)
    });
    assert_eq!(column.geometry.shape, Shape::Column);
    assert!(column.scene().relax.is_some());
}

#[test]
fn sizes_are_read_as_wxh_or_wxhxd() {
    assert_eq!("0.3x0.6".parse::<Sizes>(), Ok(Sizes::new_2d(0.3, 0.6)));
    assert_eq!(
        "0.3x0.6x0.2".parse::<Sizes>(),
        Ok(Sizes::new_3d(0.3, 0.6, 0.2))
    );
    assert_eq!(Sizes::new_3d(0.3, 0.6, 0.2).to_string(), "0.3x0.6x0.2");
    // Any number is read (advise says which are no sizes); a wrong count or text is not.
    assert!("-1x0.6".parse::<Sizes>().is_ok());
    for bad in ["0.3", "0.3x0.6x0.2x0.1", "0.3xwide", "0.3,0.6", ""] {
        let error = bad.parse::<Sizes>().unwrap_err();
        assert!(error.contains(&format!("{bad:?}")), "{bad}: {error}");
    }
}

#[test]
fn bad_sizes_are_refused_naming_the_option() {
    let good = block("0.3x0.6", "1.2x0.75", 1800);
    let with = |fluid: &str, tank: &str| AdviceRequest {
        water: Water::Block {
            fluid: fluid.parse().unwrap(),
            tank: tank.parse().unwrap(),
        },
        ..good
    };
    // 20,000 particles: a 3D block 0.1 m deep is 9 spacings deep.
    let three = |fluid: &str, tank: &str| AdviceRequest {
        dim: 3,
        particles: 20_000,
        ..with(fluid, tank)
    };
    let cases: Vec<(AdviceRequest, AdviceOption, &str)> = vec![
        // A wrong count of sizes for the dimension.
        (
            with("0.3x0.6x0.2", "1.2x0.75"),
            AdviceOption::Fluid,
            "3 sizes for a 2D scene",
        ),
        (
            three("0.3x0.6", "1.2x0.75x0.2"),
            AdviceOption::Fluid,
            "2 sizes for a 3D scene",
        ),
        (
            with("0.3x0.6", "1.2x0.75x0.2"),
            AdviceOption::Tank,
            "3 sizes for a 2D scene",
        ),
        // Sizes that are not positive and finite.
        (
            with("-0.3x0.6", "1.2x0.75"),
            AdviceOption::Fluid,
            "-0.3 is not a size",
        ),
        (
            with("0.3x0", "1.2x0.75"),
            AdviceOption::Fluid,
            "0 is not a size",
        ),
        (
            with("NaNx0.6", "1.2x0.75"),
            AdviceOption::Fluid,
            "NaN is not a size",
        ),
        (
            with("0.3xinf", "1.2x0.75"),
            AdviceOption::Fluid,
            "inf is not a size",
        ),
        (
            with("0.3x0.6", "1.2x-0.75"),
            AdviceOption::Tank,
            "-0.75 is not a size",
        ),
        (
            with("0.3x0.6", "infx0.75"),
            AdviceOption::Tank,
            "inf is not a size",
        ),
        // The block outside the tank.
        (
            with("1.3x0.6", "1.2x0.75"),
            AdviceOption::Tank,
            "at least 1.3 m long",
        ),
        (
            with("0.3x0.8", "1.2x0.75"),
            AdviceOption::Tank,
            "at least 0.8 m high",
        ),
        (
            three("0.3x0.6x0.3", "1.2x0.75x0.2"),
            AdviceOption::Tank,
            "at least 0.3 m deep",
        ),
        // A dam break without room above (dx = 1 cm): level with the tank, or less than half
        // a spacing below its top.
        (with("0.3x0.6", "1.2x0.6"), AdviceOption::Tank, "room above"),
        (
            with("0.3x0.6", "1.2x0.604"),
            AdviceOption::Tank,
            "room above",
        ),
        // As long as the tank but shallower: the surge would run along z.
        (
            three("0.3x0.6x0.1", "0.3x0.75x0.2"),
            AdviceOption::Fluid,
            "not its depth",
        ),
    ];
    for (bad, option, says) in cases {
        let error = refused(&bad);
        assert_eq!(error.option(), Some(option), "{bad:?}: {error}");
        let message = error.to_string();
        let named = error.named(|_| "NAME").to_string();
        assert!(
            message.contains(option.field())
                && named.contains(&format!("{option} (NAME)"))
                && message.contains(says),
            "{bad:?}: the message names {option:?} and says {says:?}: {message}; {named}"
        );
    }
    // The controls, just on the valid side: a spacing of room above, a block as large as
    // its tank (a column, its tank as high as the water), a 3D block as deep as its tank.
    for ok in [
        with("0.3x0.6", "1.2x0.61"),
        with("0.3x0.6", "0.3x0.6"),
        three("0.3x0.6x0.2", "1.2x0.75x0.2"),
        three("0.3x0.6x0.1", "1.2x0.75x0.2"),
    ] {
        advice(&ok);
    }
}

#[test]
fn a_block_too_narrow_for_three_supports_is_refused_with_the_count_needed() {
    // 0.02 m x 0.6 m at 800 particles: n_y = 154, 5 spacings across, under 3 h = 6 dx. Six
    // need n_y >= 5.5 x 0.6 / 0.02 = 165, 990 particles, for which the lattice takes
    // n_y = 166 (0.02 m is 5.53 spacings there, nearer 6 than the 5.5 at 165): 996.
    let narrow = |particles| block("0.02x0.6", "1.2x0.75", particles);
    let error = refused(&narrow(800));
    assert!(
        matches!(
            error,
            AdviceError::TooFewParticles {
                across: 5,
                needed: 996,
                ..
            }
        ),
        "{error}"
    );
    assert!(
        error.to_string().contains("at least 996 particles"),
        "{error}"
    );
    // The control: the count needed is enough, and gives 6 across.
    assert_eq!(advice(&narrow(996)).geometry.counts[0], 6);
}

/// The largest relative miss of a step estimate against a run's steps: measured within 4 %
/// for every dam break tried (2D and 3D, 200 to 3200 particles, tanks 2 to 5 times the
/// block's length), under the 11 to 12 % by which the steps at rest miss at 800 particles
/// and more.
const STEP_BOUND: f64 = 0.08;

/// A run's steps: the relaxation's and the run's to its end time.
fn run_steps(scene: &Scene) -> (u64, u64) {
    let mut simulation = Simulation::new(scene).unwrap();
    let relaxed = simulation.relax().unwrap().map_or(0, |r| r.steps);
    simulation.run_until(scene.end_time, &mut ()).unwrap();
    (relaxed, simulation.steps())
}

#[test]
fn the_step_estimate_is_within_its_bound_of_a_runs_steps_and_the_count_at_rest_is_not() {
    let miss = |estimate: f64, steps: u64| (estimate / steps as f64 - 1.0).abs();
    // A dam break in the example's proportions at 800 particles (measured: 5645 steps, 5500
    // estimated, 5000 at rest).
    let dam = advice(&block("0.3x0.6", "1.2x0.75", 800));
    let (relaxed, steps) = run_steps(dam.scene());
    let estimate = dam.step_estimate();
    assert_eq!((relaxed, estimate.relaxation), (0, 0.0));
    assert!(
        miss(estimate.run, steps) <= STEP_BOUND,
        "{estimate:?} against {steps}"
    );
    let (at_rest, _) = dam.steps.at_rest.smallest();
    let counted_at_rest = (dam.scene().end_time / at_rest).ceil();
    assert!(
        miss(counted_at_rest, steps) > STEP_BOUND,
        "{counted_at_rest} against {steps}"
    );
    // Its steps after the impact: from (L - a)/sqrt(g H) = 0.9/sqrt(9.81 x 0.6) s at dt.
    let impact = 0.9 / (STANDARD_GRAVITY * 0.6).sqrt();
    assert!(close(dam.impact_time().unwrap(), impact));
    let after = ((dam.scene().end_time - impact) / dam.steps.dt).ceil();
    assert_eq!(estimate.after_impact, after);
    // A column stays at rest: its relaxation's and its run's steps at the bound at rest.
    let column = advice(&request(1.0, 200, 2, Shape::Column));
    let (relaxed, steps) = run_steps(column.scene());
    let estimate = column.step_estimate();
    assert!(
        miss(estimate.relaxation, relaxed) <= STEP_BOUND,
        "{estimate:?}: {relaxed}"
    );
    assert!(
        miss(estimate.run, steps) <= STEP_BOUND,
        "{estimate:?}: {steps}"
    );
    assert_eq!((column.impact_time(), estimate.after_impact), (None, 0.0));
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
