//! Continuity density: a pair's rate against its closed form, a block in uniform motion
//! (free fall, with a kicked particle as the control), a uniform compression at the
//! analytic rate (with a flipped velocity difference as the control), the hydrostatic
//! correction of the diffusion (Molteni & Colagrossi's term as the control), the pairing of
//! the forms in the energy balance, and the scene options.

use sph_core::continuity::{ContinuityForm, density_rate_pass, hydrostatic_density};
use sph_core::glam::{DVec2, DVec3};
use sph_core::kernels::{CubicSpline, Kernel, KernelSetName};
use sph_core::lattice::block_points;
use sph_core::neighbours::NeighbourGrid;
use sph_core::*;

const RHO0: f64 = 1000.0;
const DX: f64 = 0.01;
const H: f64 = 2.0 * DX;

fn params(form: PressureForm) -> Params {
    Params {
        h: H,
        kernel_set: KernelSetName::Cubic,
        pressure_form: form,
        viscosity: Viscosity::None,
        gravity: 0.0,
        density: DensityFormulation::Continuity,
        ..Params::default()
    }
}

fn rates<V: Vector>(p: &Particles<V>, params: &Params) -> Vec<f64> {
    let mut grid = NeighbourGrid::new(H);
    grid.build(&p.position);
    let mut rate = Vec::new();
    density_rate_pass(&grid, &CubicSpline::<V>::new(H), p, params, &mut rate);
    rate
}

/// Two fluid particles of different mass and density closing in, against the closed form by
/// hand. With `x_ij = x_i - x_j = (-0.012, -0.004)` m, `r = sqrt(1.6e-4)` = 0.012649 m,
/// `q = r/h` = 0.63246 and the cubic spline written out here (`K = 40/(7 pi h^2)`,
/// `dW/dr = -6 K/h (1 - q)^2` for q > 1/2: -1.8429e5), `v_ij = (0.5, 0.05)` m/s gives
/// `X = v_ij . gradW_ij = dW/dr (v_ij . x_ij)/r` = 9.0329e4 1/s^2, and the rates are
/// `m_j X`, `m_i X` (mass-weighted: 6323.0 and 9936.1) or `rho_i V_j X`, `rho_j V_i X`
/// (volume-weighted: 6516.6 and 9641.0) kg/m^2/s. Bound 1e-12 relative: round-off of the two
/// evaluations (a few ulps each). A wrong kernel constant, sign, velocity difference or
/// weight fails it; the pair symmetry alone (the old test) passed most of these.
#[test]
fn a_closing_pair_changes_density_by_the_closed_form() {
    let (x_j, v_i, v_j) = (
        DVec2::new(0.012, 0.004),
        DVec2::new(0.3, 0.1),
        DVec2::new(-0.2, 0.05),
    );
    let (m, rho) = ([0.11, 0.07], [1010.0, 980.0]);
    let x_ij = -x_j;
    let r = x_ij.length();
    let q = r / H;
    let norm = 40.0 / (7.0 * std::f64::consts::PI * H * H);
    assert!(q > 0.5 && q < 1.0, "the outer piece: q = {q}");
    let dw_dr = -6.0 * norm / H * (1.0 - q) * (1.0 - q);
    let x = dw_dr * (v_i - v_j).dot(x_ij) / r;
    assert!((x - 9.0329e4).abs() < 0.0001e4, "the hand figure: {x}");
    for form in [PressureForm::DensityWeighted, PressureForm::PressureSum] {
        let mut p = Particles::<DVec2>::new();
        p.push(Kind::Fluid, DVec2::ZERO, v_i, m[0], RHO0);
        p.push(Kind::Fluid, x_j, v_j, m[1], RHO0);
        p.density = rho.to_vec();
        let got = rates(&p, &params(form));
        let expected = match ContinuityForm::paired_with(form) {
            ContinuityForm::MassWeighted => [m[1] * x, m[0] * x],
            ContinuityForm::VolumeWeighted => {
                [rho[0] * m[1] / rho[1] * x, rho[1] * m[0] / rho[0] * x]
            }
        };
        for a in 0..2 {
            assert!(
                (got[a] - expected[a]).abs() < 1e-12 * expected[a],
                "{form:?}, particle {a}: rate {} against the closed form {} (bound 1e-12 \
                 relative: round-off)",
                got[a],
                expected[a]
            );
        }
    }
}

/// A block moving as a whole, falling under gravity from a uniform velocity v0, without
/// pressure (linear law at rho0) or viscosity: every `v_ij` is exactly zero (every particle
/// gets the same kicks, bit for bit), so every density stays exactly rho0, and each particle
/// follows the integrator's free fall: leapfrog (velocity Verlet) is exact for a constant
/// acceleration, `x0 + v0 t - g t^2/2`; symplectic Euler (`v += dt a; x += dt v`) adds
/// `-g dt t/2`, `x0 + v0 t - g dt^2 n (n + 1)/2` after n steps. Bound 1e-12 m: round-off of
/// 50 additions to coordinates of order 0.1 m (50 x 1.4e-17 m). Control: one particle given a
/// different velocity changes its neighbours' densities (a rate using `v_i` instead of
/// `v_i - v_j` would fail the first part; one of the wrong order in dt the second).
#[test]
fn a_block_in_uniform_motion_keeps_its_density_and_falls_freely() {
    let (v0, g, dt, steps) = (DVec2::new(0.7, 0.4), 9.81, 1e-4, 50);
    let block = |kick: Option<usize>| {
        let mut p = Particles::<DVec2>::new();
        for x in block_points(DVec2::ZERO, &[12, 12], DX) {
            p.push(Kind::Fluid, x, v0, RHO0 * DX * DX, RHO0);
        }
        if let Some(i) = kick {
            p.velocity[i] += DVec2::new(0.1, 0.0);
        }
        p
    };
    for integrator in [Integrator::SymplecticEuler, Integrator::Leapfrog] {
        let params = Params {
            integrator,
            gravity: g,
            time_step: TimeStep::Fixed {
                dt,
                allow_unstable: false,
            },
            ..params(PressureForm::PressureSum)
        };
        let run = |mut p: Particles<DVec2>| {
            let mut solver = Solver::new(&params).unwrap();
            for _ in 0..steps {
                solver.step(&mut p, &params).unwrap();
            }
            p
        };
        let start = block(None);
        let mass: f64 = start.mass.iter().sum();
        let p = run(start.clone());
        assert!(
            p.density.iter().all(|&rho| rho == RHO0),
            "{integrator:?}: a density moved in uniform motion"
        );
        assert_eq!(p.mass.iter().sum::<f64>(), mass);
        let (n, t) = (steps as f64, steps as f64 * dt);
        let fall = match integrator {
            Integrator::Leapfrog => 0.5 * g * t * t,
            Integrator::SymplecticEuler => g * dt * dt * n * (n + 1.0) / 2.0,
        };
        let worst = (0..p.len())
            .map(|i| {
                let x0 = start.position[start.id.iter().position(|&id| id == p.id[i]).unwrap()];
                (p.position[i] - (x0 + v0 * t - DVec2::new(0.0, fall))).length()
            })
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-12,
            "{integrator:?}: {worst:e} m off the free fall (bound 1e-12 m: round-off)"
        );
        let kicked = run(block(Some(70)));
        assert!(
            kicked.density.iter().filter(|&&rho| rho != RHO0).count() > 1,
            "control: a particle moving against the block must change densities"
        );
    }
}

/// `v = -eps x` on a lattice: `d rho/dt = -rho div v = D eps rho0` in the continuum; the
/// SPH sum over a full interior support is `D eps rho0 mu`, mu the kernel's lattice gradient
/// moment `sum_j V (x_j - x_i)_x (gradW_ij)_x`, here computed directly, for both forms (all
/// densities equal): to round-off. Control: the velocity difference taken as v_j - v_i.
fn uniform_compression<V: Vector>() {
    let (n, eps) = (12, 0.5);
    let k = CubicSpline::<V>::new(H);
    let volume = DX.powi(V::DIM as i32);
    let mut mu = 0.0;
    sph_core::lattice::for_each_point_around_origin::<V>(2, DX, |x_j| {
        mu += volume * x_j.component(0) * k.grad_w(-x_j).component(0);
    });
    let expected = V::DIM as f64 * eps * RHO0 * mu;
    for form in [PressureForm::DensityWeighted, PressureForm::PressureSum] {
        for sign in [1.0, -1.0] {
            let mut p = Particles::<V>::new();
            for x in block_points(V::ZERO, &vec![n; V::DIM], DX) {
                p.push(Kind::Fluid, x, x * (-eps * sign), RHO0 * volume, RHO0);
            }
            let r = rates(&p, &params(form));
            let side = n as f64 * DX;
            let inside = |x: V| (0..V::DIM).all(|a| (H..=side - H).contains(&x.component(a)));
            let worst = (0..p.len())
                .filter(|&i| inside(p.position[i]))
                .map(|i| (r[i] - expected).abs() / expected)
                .fold(0.0, f64::max);
            if sign > 0.0 {
                assert!(worst < 1e-12, "{}D {form:?}: {worst:e}", V::DIM);
            } else {
                assert!(
                    (worst - 2.0).abs() < 1e-9,
                    "the flipped difference must miss by 2x"
                );
            }
        }
    }
}

#[test]
fn a_uniform_compression_changes_density_at_the_analytic_rate() {
    uniform_compression::<DVec2>();
    uniform_compression::<DVec3>();
}

/// A lattice column at the hydrostatic density of the linear law, at rest: Fourtakas'
/// diffusion is zero to round-off (the density difference of every pair is the hydrostatic
/// one); Molteni & Colagrossi's is not (the control), and moves mass upward (positive rate at
/// the top, where the neighbours below are denser).
#[test]
fn fourtakas_diffusion_leaves_a_hydrostatic_column_alone() {
    let (nx, ny) = (6, 20);
    let surface = ny as f64 * DX;
    let rate_of = |diffusion| {
        let params = Params {
            gravity: 9.81,
            sound_speed: 5.0,
            density_diffusion: Some(diffusion),
            ..params(PressureForm::DensityWeighted)
        };
        let mut p = Particles::<DVec2>::new();
        for x in block_points(DVec2::ZERO, &[nx, ny], DX) {
            p.push(Kind::Fluid, x, DVec2::ZERO, RHO0 * DX * DX, RHO0);
        }
        for i in 0..p.len() {
            p.density[i] = hydrostatic_density(&params, surface, p.position[i].y);
        }
        (rates(&p, &params), p)
    };
    let (fourtakas, _) = rate_of(DensityDiffusion::Fourtakas { delta: 0.1 });
    // The rate of a density step of rho0 g dx / c^2 ~ 4e-3 is delta h c (4e-3)/dx ~ 4e-2;
    // round-off of the densities (1e-13 relative, 1e-10 absolute) gives ~1e-9.
    let largest = fourtakas.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
    assert!(
        largest < 1e-8,
        "Fourtakas on a hydrostatic column: {largest:e}"
    );
    let (molteni, p) = rate_of(DensityDiffusion::MolteniColagrossi { delta: 0.1 });
    let top = (0..p.len())
        .find(|&i| {
            p.position[i].y > surface - DX
                && p.position[i].x > 2.0 * DX
                && p.position[i].x < 4.0 * DX
        })
        .unwrap();
    assert!(
        molteni[top] > 1e-3,
        "Molteni-Colagrossi diffuses up the column: {}",
        molteni[top]
    );
}

#[test]
fn scene_files_take_the_density_options_and_refuse_diffusion_without_continuity() {
    let base = r#"
        dim = 2
        spacing = 0.01
        end_time = 0.01
        [geometry]
        kind = "column"
        width = [0.1]
        height = 0.2
        [params]
        h = 0.02
        rho0 = 1000.0
        sound_speed = 20.0
        kernel_set = "cubic"
        time_step = { kind = "adaptive", max_dt = 1e-3 }
    "#;
    let with = |extra: &str| Scene::from_toml_str(&format!("{base}\n{extra}"));
    let scene =
        with("density = \"continuity\"\ndensity_diffusion = { kind = \"fourtakas\", delta = 0.1 }")
            .unwrap();
    assert_eq!(scene.params.density, DensityFormulation::Continuity);
    assert_eq!(
        scene.params.density_diffusion,
        Some(DensityDiffusion::Fourtakas { delta: 0.1 })
    );
    // The column starts at the hydrostatic density, rho0 + rho0 g (H - y)/c^2.
    let p = scene.build::<DVec2>().unwrap();
    let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    for i in fluid {
        let expected = RHO0 + RHO0 * 9.81 * (0.2 - p.position[i].y) / 400.0;
        assert!(
            (p.density[i] - expected).abs() < 1e-9,
            "{} vs {expected}",
            p.density[i]
        );
    }
    let rest = Scene::from_toml_str(&format!(
        "initial_density = \"rest\"\n{base}\ndensity = \"continuity\""
    ))
    .unwrap();
    let p = rest.build::<DVec2>().unwrap();
    assert!(p.density.iter().all(|&rho| rho == RHO0));
    let error = with("density_diffusion = { kind = \"fourtakas\", delta = 0.1 }").unwrap_err();
    assert!(
        error.to_string().contains("density = \"continuity\""),
        "{error}"
    );
    let error =
        with("density = \"continuity\"\ndensity_diffusion = { kind = \"fourtakas\", delta = 3.0 }")
            .unwrap_err();
    assert!(error.to_string().contains("[0, 1]"), "{error}");
    assert!(with("density = \"continuum\"").is_err());
}
