//! Engine physics on lattices and pairs, each claim with a control that must fail it.

use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{Kernel, KernelSet, KernelSetName, KernelSetVisitor};
use sph_core::lattice::block_points;
use sph_core::neighbours::NeighbourGrid;
use sph_core::passes::ForcePasses;
use sph_core::*;

const RHO0: f64 = 1000.0;
const DX: f64 = 0.01;
const H: f64 = 2.0 * DX;

/// A lattice block of `n` points per side with mass `mass`, all fluid.
fn lattice<V: Vector>(n: usize, mass: f64) -> Particles<V> {
    let mut p = Particles::new();
    for x in block_points(V::ZERO, &vec![n; V::DIM], DX) {
        p.push(Kind::Fluid, x, V::ZERO, mass, RHO0);
    }
    p
}

/// Indices of particles at least one support radius from every face of an n-block.
fn interior<V: Vector>(p: &Particles<V>, n: usize) -> Vec<usize> {
    let side = n as f64 * DX;
    (0..p.len())
        .filter(|&i| (0..V::DIM).all(|a| (H..=side - H).contains(&p.position[i].component(a))))
        .collect()
}

/// The force passes with the neighbour lists of `p`'s positions.
fn passes<V: Vector>(p: &Particles<V>) -> ForcePasses<V> {
    let mut g = NeighbourGrid::new(H);
    g.build(&p.position);
    let mut passes = ForcePasses::default();
    passes.find_neighbours(&g, p);
    passes
}

fn params(set: KernelSetName, form: PressureForm) -> Params {
    Params {
        h: H,
        kernel_set: set,
        pressure_form: form,
        viscosity: Viscosity::None,
        gravity: 0.0,
        ..Params::default()
    }
}

/// With lattice mass, an interior particle of the ideal lattice has rho = rho0 to round-off
/// (a sum of ~50 positive terms: relative error ~ 50 eps < 1e-12). Control: the naive mass
/// rho0 dx^D misses by the kernel's lattice sum: by 2.8e-5 (cubic, 3D) up to 3.8e-2
/// (Wendland C2, 2D) at h = 2 dx, far above the tolerance.
#[test]
fn an_interior_lattice_particle_with_lattice_mass_has_rest_density() {
    struct Density<V>(std::marker::PhantomData<V>);
    impl<V: Vector> KernelSetVisitor<V> for Density<V> {
        type Output = (f64, f64);
        fn visit<S: KernelSet<V>>(self, set: S) -> (f64, f64) {
            let n = 9;
            let centre_density = |mass: f64| {
                let mut p = lattice::<V>(n, mass);
                passes(&p).density(&set.density(), &mut p);
                let i = interior(&p, n)[0];
                p.density[i]
            };
            let exact = centre_density(lattice_mass(&set.density(), RHO0, DX));
            let naive = centre_density(RHO0 * DX.powi(V::DIM as i32));
            (exact, naive)
        }
    }
    for set in KernelSetName::ALL {
        for (dim, (exact, naive)) in [
            (2, set.visit::<DVec2, _>(H, Density(Default::default()))),
            (3, set.visit::<DVec3, _>(H, Density(Default::default()))),
        ] {
            assert!(
                (exact / RHO0 - 1.0).abs() < 1e-12,
                "{set} {dim}D: rho = {exact}"
            );
            assert!(
                (naive / RHO0 - 1.0).abs() > 1e-6,
                "{set} {dim}D control: rho = {naive}"
            );
        }
    }
}

/// Two particles of equal mass with positive pressures: for every form and kernel set the
/// force on i is along r_ij = x_i - x_j and pushes i away from j; for the three conservative
/// forms a_j = -a_i to the last bit (the coefficient is symmetric and
/// grad W_ji = -grad W_ij exactly), for the control it is not (p_i != p_j).
#[test]
fn pair_forces_are_repulsive_radial_and_equal_and_opposite() {
    struct Pair(PressureForm);
    impl KernelSetVisitor<DVec3> for Pair {
        type Output = Vec<(DVec3, DVec3, DVec3)>;
        fn visit<S: KernelSet<DVec3>>(self, set: S) -> Self::Output {
            let params = params(set.name(), self.0);
            [0.1, 0.35, 0.6, 0.95]
                .iter()
                .map(|&q| {
                    let mut p = Particles::<DVec3>::new();
                    let r_ij = DVec3::new(0.3, -0.5, 0.8).normalize() * (q * H);
                    p.push(Kind::Fluid, r_ij, DVec3::ZERO, 0.002, RHO0);
                    p.push(Kind::Fluid, DVec3::ZERO, DVec3::ZERO, 0.002, RHO0);
                    p.density = vec![1010.0, 990.0];
                    p.pressure = vec![400.0, 150.0];
                    passes(&p).accelerations(&set, &mut p, &params);
                    (r_ij, p.acceleration[0], p.acceleration[1])
                })
                .collect()
        }
    }
    for set in KernelSetName::ALL {
        for form in PressureForm::ALL {
            for (r_ij, a_i, a_j) in set.visit::<DVec3, _>(H, Pair(form)) {
                let label = format!("{set} {form} at r = {:.3} h", r_ij.length() / H);
                assert!(
                    a_i.dot(r_ij) > 0.0,
                    "{label}: a_i = {a_i} does not push i away"
                );
                assert!(
                    a_i.cross(r_ij).length() <= 1e-12 * a_i.length() * r_ij.length(),
                    "{label}: not radial"
                );
                if form.conserves_momentum() {
                    assert_eq!(a_j, -a_i, "{label}: pair forces not equal and opposite");
                } else {
                    assert!(
                        (a_i + a_j).length() > 1e-3 * a_i.length(),
                        "{label}: the control conserved momentum"
                    );
                }
            }
        }
    }
}

/// A linear pressure field p = p0 + G.x on a lattice with uniform density. Since
/// `sum_j gradW_ij = 0` for an interior particle (lattice symmetry), every form reduces to
/// `a_i = -(m/rho^2) sum_j (G.(x_j - x_i)) gradW_ij = -mu G / rho` (times 1/2 for
/// MeanPressure), where mu is the lattice gradient moment `sum_j V (x_j - x_i)_a dW_a` of the
/// pressure kernel, computed here independently. So the forms agree with -grad p/rho only to
/// within the factor mu; MeanPressure gives half. Round-off: p0 sum_j |gradW| eps relative.
#[test]
fn a_linear_pressure_field_gives_the_lattice_moment_times_minus_grad_p_over_rho() {
    struct Field<V>(PressureForm, std::marker::PhantomData<V>);
    impl<V: Vector> KernelSetVisitor<V> for Field<V> {
        type Output = Vec<(V, V, f64)>;
        fn visit<S: KernelSet<V>>(self, set: S) -> Self::Output {
            let n = if V::DIM == 2 { 12 } else { 8 };
            let mass = RHO0 * DX.powi(V::DIM as i32);
            let mut p = lattice::<V>(n, mass);
            let gradient = V::from_fn(|a| [3.0e4, -2.0e4, 1.0e4][a]);
            p.pressure = p
                .position
                .iter()
                .map(|&x| 500.0 + gradient.dot(x))
                .collect();
            passes(&p).accelerations(&set, &mut p, &params(set.name(), self.0));
            let mut mu = 0.0;
            sph_core::lattice::for_each_point_around_origin::<V>(2, DX, |x_j| {
                mu += DX.powi(V::DIM as i32)
                    * x_j.component(0)
                    * set.pressure().grad_i(V::ZERO, x_j).component(0);
            });
            let expected = gradient * (-mu / RHO0);
            interior(&p, n)
                .into_iter()
                .map(|i| (p.acceleration[i], expected, mu))
                .collect()
        }
    }
    for set in KernelSetName::ALL {
        for form in PressureForm::ALL {
            let share = if form == PressureForm::MeanPressure {
                0.5
            } else {
                1.0
            };
            let check = |results: Vec<(_, _, f64)>, dim: usize, length: &dyn Fn(&_) -> f64| {
                for (a, expected, mu) in results {
                    let (a, expected): (DVec3, DVec3) = (a, expected);
                    let error = (a - expected * share).length() / length(&expected);
                    assert!(
                        error < 1e-9,
                        "{set} {form} {dim}D: a = {a}, expected {share} * {expected} (mu = {mu})"
                    );
                    // Against the continuum -grad p / rho, the miss is the moment's |1 - mu|.
                    let continuum = expected / mu;
                    let miss = (a - continuum).length() / continuum.length();
                    assert!(
                        (miss - (1.0 - share * mu).abs()).abs() < 1e-9,
                        "{set} {form}: miss {miss}"
                    );
                }
            };
            let to3 = |v: Vec<(DVec2, DVec2, f64)>| {
                v.into_iter()
                    .map(|(a, e, m)| (a.extend(0.0), e.extend(0.0), m))
                    .collect()
            };
            check(
                to3(set.visit::<DVec2, _>(H, Field(form, Default::default()))),
                2,
                &|e: &DVec3| e.length(),
            );
            check(
                set.visit::<DVec3, _>(H, Field(form, Default::default())),
                3,
                &|e: &DVec3| e.length(),
            );
        }
    }
}

/// What a dropped block did: the largest rise of total energy above its start, relative to
/// the potential energy the drop releases, and the lowest fluid y and extreme x seen.
struct Drop {
    energy_rise: f64,
    lowest_y: f64,
    x_range: (f64, f64),
}

fn drop_block(
    mut particles: Particles<DVec2>,
    params: &Params,
    seconds: f64,
    drop_height: f64,
) -> Drop {
    let mut solver = Solver::new(params).unwrap();
    solver.compute_forces(&mut particles, params);
    let start = sph_core::diagnostics::totals(&particles, params).energy();
    let scale = particles
        .mass
        .iter()
        .zip(&particles.kind)
        .filter(|(_, k)| **k == Kind::Fluid)
        .map(|(m, _)| m)
        .sum::<f64>()
        * params.gravity
        * drop_height;
    let mut d = Drop {
        energy_rise: f64::NEG_INFINITY,
        lowest_y: f64::INFINITY,
        x_range: (f64::INFINITY, f64::NEG_INFINITY),
    };
    while solver.time() < seconds {
        if solver.step(&mut particles, params).is_err() {
            d.energy_rise = f64::INFINITY; // blew up: the energy certainly did not stay bounded
            return d;
        }
        let e = sph_core::diagnostics::totals(&particles, params).energy();
        d.energy_rise = d.energy_rise.max((e - start) / scale);
        for i in (0..particles.len()).filter(|&i| particles.kind[i] == Kind::Fluid) {
            let x = particles.position[i];
            d.lowest_y = d.lowest_y.min(x.y);
            d.x_range = (d.x_range.0.min(x.x), d.x_range.1.max(x.x));
        }
    }
    d
}

fn drop_params(set: KernelSetName) -> Params {
    Params {
        h: H,
        sound_speed: 20.0,
        eos: Eos::LinearClamped,
        kernel_set: set,
        viscosity: Viscosity::Artificial {
            alpha: 0.1,
            beta: 0.0,
        },
        time_step: TimeStep::Adaptive {
            max_dt: 1e-3,
            min_dt: None,
        },
        ..Params::default()
    }
}

/// A 10 x 10 block dropped 0.1 m in a reflecting box with restitution 0.5 and artificial
/// viscosity: no particle leaves the box, and the total energy never rises above its start
/// by more than 1 % of the released potential energy (symplectic Euler's energy error is
/// O(dt) and bounded; the damping only removes energy). Control: a fixed dt of ten times
/// the CFL bound (allowed explicitly) must fail the same bound.
#[test]
fn a_block_dropped_in_a_reflecting_box_stays_inside_and_loses_energy() {
    let block = |time_step: TimeStep| {
        let mut params = drop_params(KernelSetName::Muller);
        params.time_step = time_step;
        params.reflecting_box = Some(ReflectingBox {
            min: [0.0; 3],
            max: [0.3, 0.6, 0.0],
            restitution: 0.5,
        });
        let mut p = Particles::new();
        let mass = RHO0 * DX * DX;
        for x in block_points(DVec2::new(0.1, 0.1), &[10, 10], DX) {
            p.push(Kind::Fluid, x, DVec2::ZERO, mass, RHO0);
        }
        drop_block(p, &params, 0.6, 0.1)
    };
    let damped = block(TimeStep::Adaptive {
        max_dt: 1e-3,
        min_dt: None,
    });
    assert!(
        damped.lowest_y >= 0.0 && damped.x_range.0 >= 0.0 && damped.x_range.1 <= 0.3,
        "left the box"
    );
    assert!(
        damped.energy_rise < 0.01,
        "energy rose by {} of the released energy",
        damped.energy_rise
    );
    let cfl_bound = 0.2 * H / 20.0;
    let unstable = block(TimeStep::Fixed {
        dt: 10.0 * cfl_bound,
        allow_unstable: true,
    });
    assert!(
        unstable.energy_rise > 0.01,
        "control: dt = 10x the CFL bound only rose {}",
        unstable.energy_rise
    );
}

/// A dam-break block in a tank of wall particles, for every kernel set: no fluid particle
/// passes the first wall layer (centres at -dx/2 and W + dx/2), and energy does not rise
/// by more than 1 % of the released potential energy. Control: the same block with the wall
/// particles removed falls through the floor.
#[test]
fn a_block_in_a_walled_tank_never_crosses_a_wall() {
    let scene = |set: KernelSetName| {
        let text = format!(
            r#"
            dim = 2
            spacing = {DX}
            end_time = 0.5
            [geometry]
            kind = "dam-break"
            fluid = [0.1, 0.15]
            tank = [0.3, 0.25]
            [params]
            h = {H}
            rho0 = {RHO0}
            sound_speed = 20.0
            kernel_set = "{set}"
            gravity = 9.81
            eos = {{ kind = "linear-clamped" }}
            viscosity = {{ kind = "artificial", alpha = 0.1, beta = 0.0 }}
            time_step = {{ kind = "adaptive", max_dt = 1e-3 }}
            "#
        );
        Scene::from_toml_str(&text).unwrap()
    };
    for set in KernelSetName::ALL {
        let s = scene(set);
        let d = drop_block(s.build::<DVec2>().unwrap(), &s.params, s.end_time, 0.15);
        assert!(
            d.lowest_y > -0.5 * DX,
            "{set}: a particle reached y = {}",
            d.lowest_y
        );
        assert!(
            d.x_range.0 > -0.5 * DX && d.x_range.1 < 0.3 + 0.5 * DX,
            "{set}: x range {:?}",
            d.x_range
        );
        assert!(
            d.energy_rise < 0.01,
            "{set}: energy rose by {}",
            d.energy_rise
        );
    }
    let s = scene(KernelSetName::Muller);
    let all = s.build::<DVec2>().unwrap();
    let mut no_walls = Particles::new();
    for i in (0..all.len()).filter(|&i| all.kind[i] == Kind::Fluid) {
        no_walls.push(
            Kind::Fluid,
            all.position[i],
            all.velocity[i],
            all.mass[i],
            RHO0,
        );
    }
    let d = drop_block(no_walls, &s.params, 0.3, 0.15);
    assert!(
        d.lowest_y < -0.5 * DX,
        "control: without walls the block stayed above {}",
        d.lowest_y
    );
}
