//! Check 4: the Ref \[1\] divergence test. SPH gradient and divergence operators on analytic
//! fields, on the unit square (cube) with periodic, free-surface and walled boundaries, and
//! the Helmholtz-Hodge projection of F. Colin, R. Egli and F. Y. Lin, "Computing a null
//! divergence velocity field using smoothed particle hydrodynamics", J. Comput. Phys. 217
//! (2006) 680-692.
//!
//! Only the paper's title page and the opening of its abstract could be read: it presents an
//! SPH Helmholtz-Hodge projection, a new vector Laplacian and "test problems for understanding
//! the limitations of diffe[rent ...]". Its operators, fields, boundary treatment, norms and
//! results are not known here, nor whether it compares the two pressure symmetrisations or
//! claims anything near boundaries. This check tests the notes' claim: that the mean-pressure form `(p_i + p_j)/(2 rho_i rho_j)` gives more
//! accurate differentials than form A, "in particular near boundaries where densities can be
//! small due to lack of neighbours".
//!
//! What is run, for each kernel set (the pressure-gradient kernel in the operators, the
//! density kernel in the summation density), each h/dx and each layout:
//! - [`particles`]: the particle sets, regions and the extension of fields to walls;
//! - [`fields`]: the analytic fields;
//! - [`operators`]: six gradients and seven divergences;
//! - [`errors`]: the norms and the scale factor;
//! - [`projection`]: the projection, for five operator pairs and two Laplacians.
//!
//! The mass is `rho0 dx^D` throughout (not the lattice mass), so the summation density of a
//! full lattice is the kernel's lattice sum times rho0; a configuration whose self
//! contribution `m W(0)` exceeds rho0 (the engine would reject it) is computed but marked
//! invalid, and left out of the verdicts.

pub mod errors;
pub mod fields;
pub mod operators;
pub mod particles;
pub mod projection;
mod report;

pub use report::write_divergence_report;

use super::{Check, Size, run_part};
use crate::progress::Progress;
use crate::report::{Report, ReportError};
use errors::{Errors, Sample};
use fields::{ScalarField, VectorField};
use operators::{Divergence, Gradient, corrections, divergence, gradient};
use particles::{Boundary, Density, Layout, ParticleSet, RHO0, Region};
use projection::{Laplacian, PAIRINGS, Projection, project};
use sph_core::kernels::{Kernel, KernelSet, KernelSetName, KernelSetVisitor};
use sph_core::{Vector, WallTreatment};
use sph_kernels::glam::{DVec2, DVec3};

/// The check's subcommand and summary section.
const NAME: &str = "divergence";

/// The divergence check in [`super::CHECKS`] ("the Ref \[1\] divergence test" of the card).
#[derive(Debug)]
pub struct DivergenceTest;

impl Check for DivergenceTest {
    fn name(&self) -> &'static str {
        NAME
    }

    fn about(&self) -> &'static str {
        "The Ref [1] divergence test: SPH gradient and divergence operators on analytic fields \
         near free surfaces, walls and in a periodic box, and the Helmholtz-Hodge projection"
    }

    /// None: the divergence check writes its whole page, `results/divergence.md`, with its
    /// tables of errors.
    fn preamble(&self) -> Option<&'static str> {
        None
    }

    fn run(&self, size: Size, report: &Report) -> Result<(), ReportError> {
        let config = DivergenceCheckConfig::new(size);
        run_part(report, NAME, |p| run(&config, p), write_divergence_report)
    }
}

/// The seed of the perturbed lattices.
pub const SEED: u64 = 2006;
/// The kernel set of the error maps.
pub const MAP_KERNEL_SET: KernelSetName = KernelSetName::WendlandC2;
/// The resolution and h/dx of the error maps (2D, free surface).
pub const MAP_N: usize = 32;
/// h/dx of the error maps.
pub const MAP_H_OVER_DX: f64 = 2.0;

/// The sizes the check runs at.
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceCheckConfig {
    /// Particles per side in 2D.
    pub n_2d: Vec<usize>,
    /// Particles per side in 3D.
    pub n_3d: Vec<usize>,
    /// h/dx values.
    pub h_over_dx: Vec<f64>,
    /// Perturbations, in units of dx (0: the regular lattice).
    pub perturbations: Vec<f64>,
    /// The kernel sets.
    pub kernel_sets: Vec<KernelSetName>,
    /// Resolutions of the projection (2D).
    pub projection_n_2d: Vec<usize>,
    /// Resolutions of the projection (3D).
    pub projection_n_3d: Vec<usize>,
    /// h/dx values of the projection.
    pub projection_h_over_dx: Vec<f64>,
    /// Perturbations of the projection.
    pub projection_perturbations: Vec<f64>,
}

impl DivergenceCheckConfig {
    /// The sizes of `size`.
    pub fn new(size: Size) -> Self {
        if size == Size::Quick {
            Self {
                n_2d: vec![16, 32],
                n_3d: vec![8],
                h_over_dx: vec![2.0, 3.0],
                perturbations: vec![0.0, 0.3],
                kernel_sets: KernelSetName::ALL.to_vec(),
                projection_n_2d: vec![16, 32],
                projection_n_3d: vec![8],
                projection_h_over_dx: vec![2.0],
                projection_perturbations: vec![0.0, 0.3],
            }
        } else {
            Self {
                n_2d: vec![16, 32, 64],
                n_3d: vec![16],
                h_over_dx: vec![1.5, 2.0, 3.0],
                perturbations: vec![0.0, 0.1, 0.3],
                kernel_sets: KernelSetName::ALL.to_vec(),
                projection_n_2d: vec![16, 32, 64],
                projection_n_3d: vec![16],
                projection_h_over_dx: vec![2.0],
                projection_perturbations: vec![0.0, 0.3],
            }
        }
    }
}

/// Which particle set, kernel set and density a row belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// 2 or 3.
    pub dim: usize,
    /// The particle set.
    pub layout: Layout,
    /// The kernel set.
    pub kernel_set: KernelSetName,
    /// How densities are set.
    pub density: Density,
    /// `m W(0) / rho0` of the density kernel: above 1 the engine rejects the configuration.
    pub self_ratio: f64,
}

impl Case {
    /// Whether the engine would accept it (`m W(0) <= rho0`).
    pub fn is_valid(&self) -> bool {
        self.self_ratio <= 1.0
    }
}

/// Whether a row is about a gradient or a divergence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Operator {
    /// A gradient of a scalar field.
    Gradient(Gradient),
    /// A divergence of a vector field.
    Divergence(Divergence),
}

impl Operator {
    /// "gradient" or "divergence".
    pub fn kind(self) -> &'static str {
        match self {
            Operator::Gradient(_) => "gradient",
            Operator::Divergence(_) => "divergence",
        }
    }

    /// The operator's name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Operator::Gradient(g) => g.as_str(),
            Operator::Divergence(d) => d.as_str(),
        }
    }
}

/// One operator on one field in one region of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorResult {
    /// The case.
    pub case: Case,
    /// The operator.
    pub operator: Operator,
    /// The field's name.
    pub field: &'static str,
    /// The region.
    pub region: Region,
    /// The figures.
    pub errors: Errors,
}

/// The summation density of one case in one region, over rho0.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityResult {
    /// The case.
    pub case: Case,
    /// The region.
    pub region: Region,
    /// Smallest rho/rho0.
    pub min: f64,
    /// Mean rho/rho0.
    pub mean: f64,
    /// Largest rho/rho0.
    pub max: f64,
}

/// One projection of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionResult {
    /// The case.
    pub case: Case,
    /// The divergence D.
    pub divergence: Divergence,
    /// The gradient G.
    pub gradient: Gradient,
    /// The Laplacian L.
    pub laplacian: Laplacian,
    /// What it achieved.
    pub projection: Projection,
}

/// The gradient errors of one particle set (2D) for the error maps.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorMap {
    /// The field.
    pub field: ScalarField,
    /// The perturbation.
    pub perturbation: f64,
    /// The gradient operator.
    pub operator: Gradient,
    /// Whether the result was divided by its best-fit scale factor first.
    pub rescaled: bool,
    /// (x, y, |G_i - G(x_i)| / max |G(x)|) per fluid particle.
    pub points: Vec<(f64, f64, f64)>,
}

/// Everything the check measured.
#[derive(Debug, Clone, Default)]
pub struct DivergenceCheck {
    /// Operator errors.
    pub operators: Vec<OperatorResult>,
    /// Summation densities.
    pub densities: Vec<DensityResult>,
    /// Projections.
    pub projections: Vec<ProjectionResult>,
    /// Error maps.
    pub maps: Vec<ErrorMap>,
}

/// The particle sets of one dimension: every resolution, h/dx, perturbation and boundary.
fn layouts(
    boundaries: &[Boundary],
    ns: &[usize],
    h_over_dx: &[f64],
    perturbations: &[f64],
) -> Vec<Layout> {
    let mut layouts = Vec::new();
    for &boundary in boundaries {
        for &n in ns {
            for &h_over_dx in h_over_dx {
                for &perturbation in perturbations {
                    layouts.push(Layout {
                        n,
                        h_over_dx,
                        perturbation,
                        boundary,
                        seed: SEED,
                    });
                }
            }
        }
    }
    layouts
}

/// The boundaries of the projections: Adami's walls only (the first-order walls are
/// measured by the operators; their projections are left out for the report's budget).
pub(crate) const PROJECTED: [Boundary; 3] = [
    Boundary::Periodic,
    Boundary::FreeSurface,
    Boundary::Walls(WallTreatment::Adami),
];

/// Runs the check.
pub fn run(config: &DivergenceCheckConfig, progress: &Progress) -> DivergenceCheck {
    let sets = config.kernel_sets.len();
    let all = &Boundary::ALL;
    let operator_2d = layouts(all, &config.n_2d, &config.h_over_dx, &config.perturbations);
    let operator_3d = layouts(all, &config.n_3d, &config.h_over_dx, &config.perturbations);
    let (h, projected) = (&config.projection_h_over_dx, &PROJECTED);
    let perturbations = &config.projection_perturbations;
    let projection_2d = layouts(projected, &config.projection_n_2d, h, perturbations);
    let projection_3d = layouts(projected, &config.projection_n_3d, h, perturbations);
    let total =
        (operator_2d.len() + operator_3d.len() + projection_2d.len() + projection_3d.len()) * sets;
    progress.set_length(total as u64);
    let mut check = DivergenceCheck::default();
    for &kernel_set in &config.kernel_sets {
        for &layout in &operator_2d {
            study::<DVec2>(&mut check, layout, kernel_set, Study::Operators);
            progress.inc(1);
        }
        for &layout in &operator_3d {
            study::<DVec3>(&mut check, layout, kernel_set, Study::Operators);
            progress.inc(1);
        }
        for &layout in &projection_2d {
            study::<DVec2>(&mut check, layout, kernel_set, Study::Projection);
            progress.inc(1);
        }
        for &layout in &projection_3d {
            study::<DVec3>(&mut check, layout, kernel_set, Study::Projection);
            progress.inc(1);
        }
    }
    check.maps = error_maps(config);
    check
}

/// What to do with one particle set.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Study {
    /// Operator errors (summation density; and rest density on the free surface) and the
    /// densities.
    Operators,
    /// The projections.
    Projection,
}

fn study<V: Vector>(
    check: &mut DivergenceCheck,
    layout: Layout,
    kernel_set: KernelSetName,
    what: Study,
) {
    kernel_set.visit::<V, _>(
        layout.h(),
        OneSet {
            check,
            layout,
            what,
        },
    );
}

/// [`study`] for one kernel set, statically dispatched.
struct OneSet<'a> {
    check: &'a mut DivergenceCheck,
    layout: Layout,
    what: Study,
}

impl<V: Vector> KernelSetVisitor<V> for OneSet<'_> {
    type Output = ();
    fn visit<S: KernelSet<V>>(self, set: S) {
        let case = |density| Case {
            dim: V::DIM,
            layout: self.layout,
            kernel_set: set.name(),
            density,
            self_ratio: RHO0 * self.layout.dx().powi(V::DIM as i32) * set.density().w(0.0) / RHO0,
        };
        match self.what {
            Study::Operators => {
                let densities = match self.layout.boundary {
                    Boundary::FreeSurface => &[Density::Summation, Density::Rest][..],
                    _ => &[Density::Summation][..],
                };
                for &density in densities {
                    let particles = ParticleSet::<V>::new(self.layout, density, &set.density());
                    if density == Density::Summation {
                        self.check
                            .densities
                            .extend(density_results(case(density), &particles));
                    }
                    self.check.operators.extend(operator_results(
                        case(density),
                        &particles,
                        &set.pressure(),
                    ));
                }
            }
            Study::Projection => {
                let particles =
                    ParticleSet::<V>::new(self.layout, Density::Summation, &set.density());
                for pair in PAIRINGS {
                    for &laplacian in Laplacian::for_pair(pair) {
                        self.check.projections.push(ProjectionResult {
                            case: case(Density::Summation),
                            divergence: pair.0,
                            gradient: pair.1,
                            laplacian,
                            projection: project(&particles, &set.pressure(), pair, laplacian, 1.0),
                        });
                    }
                }
            }
        }
    }
}

fn density_results<V: Vector>(case: Case, particles: &ParticleSet<V>) -> Vec<DensityResult> {
    Region::ALL
        .iter()
        .map(|&region| {
            let ratios: Vec<f64> = particles
                .members(region)
                .iter()
                .map(|&i| particles.density[i] / RHO0)
                .collect();
            DensityResult {
                case,
                region,
                min: crate::report::min_nan(ratios.iter().copied()),
                mean: ratios.iter().sum::<f64>() / ratios.len() as f64,
                max: crate::report::max_nan(ratios.iter().copied()),
            }
        })
        .collect()
}

/// Every gradient on every scalar field and every divergence on every vector field (the
/// linear field is left out of periodic sets, where it is not periodic); with rest density
/// (the control) only the forms it is about, form A, mean-pressure and pressure-sum.
pub fn operator_results<V: Vector, K: Kernel<V>>(
    case: Case,
    particles: &ParticleSet<V>,
    kernel: &K,
) -> Vec<OperatorResult> {
    let correction = corrections(particles, kernel);
    let regions: Vec<(Region, Vec<usize>)> = Region::ALL
        .iter()
        .map(|&r| (r, particles.members(r)))
        .collect();
    let fluid = &particles.positions[..particles.fluid];
    let mut results = Vec::new();
    let mut push = |operator, field, samples: &dyn Fn(&[usize]) -> Vec<Sample>| {
        for (region, members) in &regions {
            results.push(OperatorResult {
                case,
                operator,
                field,
                region: *region,
                errors: Errors::of(&samples(members)),
            });
        }
    };
    let periodic = particles.layout.boundary == Boundary::Periodic;
    for field in ScalarField::ALL
        .into_iter()
        .filter(|f| !periodic || f.is_periodic())
    {
        let values = particles.scalar(|x| field.value(x));
        let exact: Vec<V> = fluid.iter().map(|&x| field.gradient(x)).collect();
        for op in Gradient::ALL
            .into_iter()
            .filter(|&op| case.density == Density::Summation || op.is_pressure_form())
        {
            let computed = gradient(particles, kernel, op, &values, &correction);
            push(Operator::Gradient(op), field.as_str(), &|members| {
                vector_samples(&computed, &exact, members)
            });
        }
    }
    for field in VectorField::ALL {
        let values = particles.vector(|x| field.value(x));
        let exact: Vec<f64> = fluid.iter().map(|&x| field.divergence(x)).collect();
        let reference: Vec<f64> = fluid
            .iter()
            .map(|&x| match field {
                VectorField::DivergenceFree => field.gradient_scale(x),
                _ => field.divergence(x).abs(),
            })
            .collect();
        for op in Divergence::ALL
            .into_iter()
            .filter(|&op| case.density == Density::Summation || op.is_pressure_form())
        {
            let computed = divergence(particles, kernel, op, &values, &correction);
            push(Operator::Divergence(op), field.as_str(), &|members| {
                members
                    .iter()
                    .map(|&i| Sample {
                        computed: [computed[i], 0.0, 0.0],
                        exact: [exact[i], 0.0, 0.0],
                        reference: reference[i],
                    })
                    .collect()
            });
        }
    }
    results
}

/// The samples of a vector result over `members`, each referenced to |exact|.
fn vector_samples<V: Vector>(computed: &[V], exact: &[V], members: &[usize]) -> Vec<Sample> {
    let array = |v: V| std::array::from_fn(|a| if a < V::DIM { v.component(a) } else { 0.0 });
    members
        .iter()
        .map(|&i| Sample {
            computed: array(computed[i]),
            exact: array(exact[i]),
            reference: exact[i].length(),
        })
        .collect()
}

/// The error maps: form A, mean-pressure (as written and rescaled) and pressure-sum on the
/// free-surface square, for the linear field and phi, regular and most perturbed.
fn error_maps(config: &DivergenceCheckConfig) -> Vec<ErrorMap> {
    let perturbations = [
        0.0,
        config.perturbations.iter().copied().fold(0.0, f64::max),
    ];
    let mut maps = Vec::new();
    for perturbation in perturbations {
        let layout = Layout {
            n: MAP_N,
            h_over_dx: MAP_H_OVER_DX,
            perturbation,
            boundary: Boundary::FreeSurface,
            seed: SEED,
        };
        maps.extend(MAP_KERNEL_SET.visit::<DVec2, _>(layout.h(), MapsOf(layout)));
    }
    maps
}

/// The error maps of one layout, for one kernel set.
struct MapsOf(Layout);

impl KernelSetVisitor<DVec2> for MapsOf {
    type Output = Vec<ErrorMap>;
    fn visit<S: KernelSet<DVec2>>(self, set: S) -> Vec<ErrorMap> {
        let particles = ParticleSet::<DVec2>::new(self.0, Density::Summation, &set.density());
        let correction = corrections(&particles, &set.pressure());
        let fluid = &particles.positions[..particles.fluid];
        let mut maps = Vec::new();
        for field in [ScalarField::Linear, ScalarField::Phi] {
            let values = particles.scalar(|x| field.value(x));
            let exact: Vec<DVec2> = fluid.iter().map(|&x| field.gradient(x)).collect();
            let scale = exact.iter().map(|g| g.length()).fold(0.0, f64::max);
            let forms = [
                (Gradient::FormA, false),
                (Gradient::MeanPressure, false),
                (Gradient::MeanPressure, true),
                (Gradient::PressureSum, false),
            ];
            for (operator, rescaled) in forms {
                let computed =
                    gradient(&particles, &set.pressure(), operator, &values, &correction);
                let all: Vec<usize> = (0..particles.fluid).collect();
                let s = if rescaled {
                    Errors::of(&vector_samples(&computed, &exact, &all)).scale_factor
                } else {
                    1.0
                };
                let points = fluid
                    .iter()
                    .zip(computed.iter().zip(&exact))
                    .map(|(x, (g, e))| (x.x, x.y, (*g / s - *e).length() / scale))
                    .collect();
                maps.push(ErrorMap {
                    field,
                    perturbation: self.0.perturbation,
                    operator,
                    rescaled,
                    points,
                });
            }
        }
        maps
    }
}
