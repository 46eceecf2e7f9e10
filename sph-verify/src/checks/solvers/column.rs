//! The hydrostatic column of Check 3 with every contender: the same tank, damping phase,
//! free phase and averaging window ([`hydrostatic::run_scene`], its times those of the
//! column at `c = 10 sqrt(g H)` for every contender), with the dam break's kernel set and
//! equation of state (`muller`, linear-clamped: the set that the unclamped law throws apart
//! in Check 3), summation density.
//!
//! Every contender is measured against **incompressible water**, `p = rho0 g (H - y)` with
//! its surface at H (the exact linear-EOS column at [`REFERENCE_SOUND_SPEED`], which differs
//! from it by `g H / (2 c^2)` = 5e-8 of `rho0 g H`), not against the exact column of its own
//! sound speed as Check 3 does: the question here is what a low sound speed costs against
//! real water. The compression is the drop of the fluid's centre of mass over H (every
//! particle counts; it starts at H/2): `g H / (3 c^2)` for the exact column of sound speed c
//! (3.3e-3 at `c = 10 sqrt(g H)`), 0 for incompressible water. The core's mean density is
//! reported too, but it counts the free surface's summation deficit (about 0.8 rho0 in the
//! top layer), which hides a compression of this size. The drop also counts fluid settling
//! closer to the floor: with the implicit solvers' earlier wall term (the fluid particle's
//! own pressure only) the first layer of a 2D column at H/dx = 20 settled at 0.2 dx above
//! the floor instead of 0.5 dx, and the column dropped by about 1.2e-2 H with its density
//! held; with Adami's walls (`sph_core::incompressible`) the implicit columns at H/dx = 40
//! drop by 3.2e-3 H, WCSPH's at `c = 10 sqrt(g H)` by 6.6e-3 H.

use super::contender::Contender;
use crate::checks::dynamics::configuration::Configuration;
use crate::checks::hydrostatic::{self, Column, ColumnCase, ColumnRun};
use crate::progress::Progress;
use serde::Serialize;
use sph_core::DensityFormulation;

/// The reference column's sound speed (m/s): incompressible to 5e-8 for H = 1 m.
pub const REFERENCE_SOUND_SPEED: f64 = 1e4;

/// One contender's column.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnResult {
    /// Who ran.
    pub contender: Contender,
    /// Its sound speed (m/s).
    pub sound_speed: f64,
    /// The run and its metrics.
    pub run: ColumnRun,
}

impl ColumnResult {
    /// The drop of the centre of mass over H, time-averaged over the window (see the module
    /// documentation), if the run reached it.
    pub fn centre_drop(&self) -> Option<f64> {
        let reference = reference();
        let reference_drop = 0.5 * reference.height - reference.centre_of_mass();
        self.run
            .metrics
            .map(|m| m.compression_ratio * reference_drop / reference.height)
    }
}

/// The incompressible reference column.
fn reference() -> Column {
    Column {
        sound_speed: REFERENCE_SOUND_SPEED,
        ..Column::water()
    }
}

/// The column's configuration for the check's summary rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ColumnSetting {
    /// 2 or 3.
    pub dim: usize,
    /// H/dx.
    pub resolution: usize,
}

/// Runs `contender` on the column at `setting`, moving `progress` by the run's estimate.
pub fn run(contender: &Contender, setting: ColumnSetting, progress: &Progress) -> ColumnResult {
    let column = Column::water();
    let example = Configuration::example();
    let case = ColumnCase {
        dim: setting.dim,
        density: DensityFormulation::Summation,
        form: contender.form,
        kernel_set: example.kernel_set,
        resolution: setting.resolution,
        walls: contender.walls,
    };
    let mut scene = case.scene(&column);
    scene.params.eos = example.eos;
    contender.apply(&mut scene, column.height);
    ColumnResult {
        contender: *contender,
        sound_speed: scene.params.sound_speed,
        run: hydrostatic::run_scene(&case, &scene, &column, &reference(), progress),
    }
}

/// The steps `setting`'s column takes at `c = 10 sqrt(g H)`, for progress bars.
pub fn estimated_steps(setting: ColumnSetting) -> u64 {
    let case = ColumnCase {
        dim: setting.dim,
        density: DensityFormulation::Summation,
        form: sph_core::PressureForm::DensityWeighted,
        kernel_set: Configuration::example().kernel_set,
        resolution: setting.resolution,
        walls: sph_core::WallTreatment::Adami,
    };
    case.estimated_steps(&Column::water())
}
