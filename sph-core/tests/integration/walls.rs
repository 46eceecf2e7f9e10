//! Wall treatments: the pressure the wall pass gives the wall particles of a tank from the
//! fluid beside them, on imposed fields, for Adami's Shepard mean and its first-order
//! (linear MLS) fit (`sph_core::WallTreatment`).
//!
//! The fluid is a column on the lattice at rest with density rho0 and an imposed pressure;
//! the walls get `p_w = sum_f beta_wf (p_f + rho0 g . (x_w - x_f))`. Both treatments carry
//! the hydrostatic profile into the walls exactly (the values `p_f + rho0 g (y_f - y_w)` are
//! all `rho0 g (H - y_w)`); only the first-order fit also carries a pressure that varies
//! along the wall.

use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{Kernel, WendlandC2};
use sph_core::neighbours::NeighbourGrid;
use sph_core::passes::ForcePasses;
use sph_core::{Kind, Particles, Scene, Vector, WallTreatment};

const DX: f64 = 0.01;
/// The column's height and width (and depth in 3D), m.
const HEIGHT: f64 = 0.1;
const WIDTH: f64 = 0.08;
const RHO0: f64 = 1000.0;
const G: f64 = 9.81;

/// The column in its tank in `V::DIM` dimensions at support radius `h`, Wendland C2.
fn column<V: Vector>(h: f64, walls: WallTreatment) -> Scene {
    let width = vec![WIDTH; V::DIM - 1];
    Scene::from_toml_str(&format!(
        "dim = {}\nspacing = {DX}\nend_time = 0.01\n[geometry]\nkind = \"column\"\n\
         width = {width:?}\nheight = {HEIGHT}\n[params]\nh = {h}\nrho0 = {RHO0}\n\
         sound_speed = 20.0\nkernel_set = \"wendland-c2\"\ngravity = {G}\n\
         walls = \"{walls}\"\ntime_step = {{ kind = \"fixed\", dt = 1e-4 }}\n",
        V::DIM
    ))
    .unwrap()
}

/// The walls' pressures after the wall pass, with the fluid at rho0 and pressure
/// `pressure(x)`: `(x_w, p_w)` of every wall particle with a fluid neighbour.
fn wall_pressures<V: Vector>(scene: &Scene, pressure: impl Fn(V) -> f64) -> Vec<(V, f64)> {
    let params = &scene.params;
    let mut particles: Particles<V> = scene.build().unwrap();
    for i in 0..particles.len() {
        if particles.kind[i] == Kind::Fluid {
            particles.density[i] = RHO0;
            particles.pressure[i] = pressure(particles.position[i]);
        }
    }
    let mut grid = NeighbourGrid::new(params.h);
    grid.build(&particles.position);
    let mut passes = ForcePasses::default();
    passes.find_neighbours(&grid, &particles);
    passes.wall_pressure(&WendlandC2::<V>::new(params.h), &mut particles, params);
    let wetted = |w: usize| {
        let mut wet = false;
        grid.for_each_neighbour(w, |j, _, r2| {
            wet |= particles.kind[j] == Kind::Fluid && r2 < params.h * params.h
        });
        wet
    };
    (0..particles.len())
        .filter(|&w| particles.kind[w] == Kind::Wall && wetted(w))
        .map(|w| (particles.position[w], particles.pressure[w]))
        .collect()
}

fn hydrostatic<V: Vector>(x: V) -> f64 {
    RHO0 * G * (HEIGHT - x.component(1))
}

/// Round-off of a wall pressure: sums of at most ~50 values of order `rho0 g H`, the
/// first-order weights amplified by at most ~MAX_REACH^2 = 25 (the slope's inverse
/// covariance times the mean offset, twice), so ~50 x 25 eps = 3e-13 of `rho0 g H`; the
/// bound is 1e-11.
const ROUND_OFF: f64 = 1e-11 * RHO0 * G * HEIGHT;

/// The hydrostatic field: every wetted wall below the water line, corners included, reads
/// `rho0 g (H - y_w)` to round-off with either treatment, at h = 2 dx and 3 dx (above it the
/// truth is a tension, which the walls clamp at 0).
///
/// Control, the same walls without the hydrostatic term (gravity 0 in the pass, the fluid's
/// pressures kept): on the floor some wall particle is short by at least `rho0 g dx/2`
/// with either treatment. Adami's mean of the fluid's pressures is short everywhere; the
/// first-order fit is short where the wall particle sees one fluid row and the slope across
/// it is not determined: every floor wall at h = 2 dx, the second layer at h = 3 dx. At
/// h = 3 dx the first layer sees two rows and, h away from the side walls, fits the slope
/// across them: it reads the linear profile exactly without the hydrostatic term.
fn the_hydrostatic_profile_continues_into_the_walls<V: Vector>() {
    for treatment in WallTreatment::ALL {
        for h in [2.0 * DX, 3.0 * DX] {
            let scene = column::<V>(h, treatment);
            let walls = wall_pressures::<V>(&scene, hydrostatic);
            assert!(!walls.is_empty());
            for &(x, p) in walls.iter().filter(|(x, _)| x.component(1) < HEIGHT) {
                assert!(
                    (p - hydrostatic(x)).abs() <= ROUND_OFF,
                    "{}D {treatment} h = {h}: wall at {x:?} reads {p} Pa, want {} Pa",
                    V::DIM,
                    hydrostatic(x)
                );
            }
            let mut without = scene.clone();
            without.params.gravity = 0.0;
            let floor: Vec<(V, f64)> = wall_pressures::<V>(&without, hydrostatic)
                .into_iter()
                .filter(|(x, _)| x.component(1) < 0.0)
                .map(|(x, p)| (x, hydrostatic(x) - p))
                .collect();
            let short = floor.iter().map(|f| f.1).fold(0.0, f64::max);
            assert!(
                short >= RHO0 * G * DX / 2.0 - ROUND_OFF,
                "control, {}D {treatment} h = {h}: without the hydrostatic term the floor is \
                 short by only {short} Pa",
                V::DIM
            );
            if treatment == WallTreatment::AdamiMls && h > 2.5 * DX {
                let away = |x: &V| {
                    let mut along = (0..V::DIM).filter(|&k| k != 1);
                    along.all(|k| (h..WIDTH - h).contains(&x.component(k)))
                };
                let first_layer = floor
                    .iter()
                    .filter(|(x, _)| x.component(1) > -DX && away(x));
                let off = first_layer.fold(0.0f64, |m, f| m.max(f.1.abs()));
                assert!(
                    off <= ROUND_OFF,
                    "{}D {treatment} h = {h}: off by {off} Pa",
                    V::DIM
                );
            }
        }
    }
}

#[test]
fn the_hydrostatic_profile_continues_into_the_walls_2d() {
    the_hydrostatic_profile_continues_into_the_walls::<DVec2>();
}

#[test]
fn the_hydrostatic_profile_continues_into_the_walls_3d() {
    the_hydrostatic_profile_continues_into_the_walls::<DVec3>();
}

/// A pressure that also varies along the floor, `rho0 g (H - y) + s x` with `s = rho0 g`:
/// under the fluid (`0 < x_w < W`, and z in 3D) the floor's wall particles see the fluid
/// rows above them, spread along the floor (at least two points in a row), so the
/// first-order fit is exact to round-off, at h = 2 dx (one row, fitted along it) and 3 dx
/// (two rows, fitted along and across). Control: Adami's mean is exact only where the fluid lies symmetrically about the
/// wall particle; within h of a side wall it reads the mean x of a one-sided row, off by
/// `s (x_mean - x_w)`, at least `s dx / 10` at the first column (measured below).
fn a_pressure_along_the_floor_is_extrapolated_to_first_order<V: Vector>() {
    let slope = RHO0 * G;
    let field = |x: V| hydrostatic(x) + slope * x.component(0);
    let under_the_fluid = |x: V| {
        let mut along = (0..V::DIM).filter(|&k| k != 1);
        x.component(1) < 0.0 && along.all(|k| (0.0..WIDTH).contains(&x.component(k)))
    };
    for h in [2.0 * DX, 3.0 * DX] {
        let mut worst = [0.0f64; 2];
        for (k, treatment) in WallTreatment::ALL.into_iter().enumerate() {
            let walls = wall_pressures::<V>(&column::<V>(h, treatment), field);
            for &(x, p) in walls.iter().filter(|(x, _)| under_the_fluid(*x)) {
                worst[k] = worst[k].max((p - field(x)).abs());
            }
        }
        let [adami, mls] = worst;
        eprintln!(
            "{}D h = {h}: largest floor error adami {adami:.3e} Pa, adami-mls {mls:.3e} Pa",
            V::DIM
        );
        assert!(
            mls <= ROUND_OFF,
            "{}D h = {h}: the first-order walls miss the floor's linear field by {mls} Pa",
            V::DIM
        );
        assert!(
            adami >= slope * DX / 10.0,
            "control, {}D h = {h}: Adami's mean misses the floor's linear field by only \
             {adami} Pa",
            V::DIM
        );
    }
}

#[test]
fn a_pressure_along_the_floor_is_extrapolated_to_first_order_2d() {
    a_pressure_along_the_floor_is_extrapolated_to_first_order::<DVec2>();
}

#[test]
fn a_pressure_along_the_floor_is_extrapolated_to_first_order_3d() {
    a_pressure_along_the_floor_is_extrapolated_to_first_order::<DVec3>();
}

/// `walls` loads from a scene file, defaults to `adami`, round-trips, and an unknown name
/// is refused with the accepted ones.
#[test]
fn the_wall_treatment_is_a_scene_option() {
    let scene = column::<DVec2>(2.0 * DX, WallTreatment::AdamiMls);
    assert_eq!(scene.params.walls, WallTreatment::AdamiMls);
    let text = scene.to_toml_string();
    assert_eq!(
        Scene::from_toml_str(&text).unwrap().params.walls,
        WallTreatment::AdamiMls
    );
    let default = text.replace("walls = \"adami-mls\"\n", "");
    assert_ne!(default, text);
    assert_eq!(
        Scene::from_toml_str(&default).unwrap().params.walls,
        WallTreatment::Adami
    );
    let error = Scene::from_toml_str(&text.replace("\"adami-mls\"", "\"mdbc\""))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("adami-mls") && error.contains("mdbc"),
        "{error}"
    );
}
