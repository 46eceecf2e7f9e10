//! The contenders: a pressure solver, its pairing, its wall treatment and, for WCSPH, the
//! sound speed, applied to a scene of the check.

use serde::Serialize;
use sph_core::{OnNonConvergence, PressureForm, PressureSolver, Scene, TimeStep, WallTreatment};

/// The notes' sound speed, "far below the real 1500 m/s (e.g. 1 m/s)" (m/s).
pub const NOTES_SOUND_SPEED: f64 = 1.0;
/// The low sound speed over the free-fall speed `sqrt(2 g H)`: 3, where the density varies
/// by about `(v/c)^2` = 11 % instead of the 1 % of the usual 10 (the example dam break's
/// 40 m/s is 10.1 `sqrt(2 g H)`).
pub const LOW_SOUND_SPEED_FACTOR: f64 = 3.0;
/// The implicit solvers' largest step (s), as in `data/scenes/dam_break_2d_dfsph.toml`.
pub const IMPLICIT_MAX_DT: f64 = 5e-3;
/// The implicit solvers' CFL number: `dt <= 0.2 h / v_max` (0.4 dx / v_max at h = 2 dx,
/// SPlisHSPlasH's rule at its default CFL factor), as in the example scenes.
pub const IMPLICIT_CFL: f64 = 0.2;

/// Which sound speed a contender runs at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SoundSpeed {
    /// The scene's own: about 10 `sqrt(2 g H)` for the dam break (40 m/s), `10 sqrt(g H)` for
    /// the column. With an implicit solver it only scales the artificial viscosity, which
    /// then matches WCSPH's at this speed.
    Scene,
    /// [`LOW_SOUND_SPEED_FACTOR`] times the free-fall speed from the fluid's height.
    Low,
    /// The notes' [`NOTES_SOUND_SPEED`].
    Notes,
}

/// One contender of the check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Contender {
    /// WCSPH, IISPH or DFSPH.
    pub solver: PressureSolver,
    /// The pairing of the pressure acceleration.
    pub form: PressureForm,
    /// The sound speed (WCSPH's stiffness; the implicit solvers' viscosity scale).
    pub sound_speed: SoundSpeed,
    /// How the walls take their pressure.
    pub walls: WallTreatment,
}

impl Contender {
    /// WCSPH at the scene's, the low and the notes' sound speed (form A), then IISPH and
    /// DFSPH each with form A (the papers' pairing) and with the pressure-sum pairing, all
    /// with Adami's walls; then WCSPH at the scene's sound speed, IISPH and DFSPH (form A)
    /// with the first-order walls.
    pub fn all() -> Vec<Self> {
        let wcsph =
            [SoundSpeed::Scene, SoundSpeed::Low, SoundSpeed::Notes].map(|sound_speed| Self {
                solver: PressureSolver::Wcsph,
                form: PressureForm::DensityWeighted,
                sound_speed,
                walls: WallTreatment::Adami,
            });
        let implicit = [PressureSolver::Iisph, PressureSolver::Dfsph]
            .into_iter()
            .flat_map(|solver| {
                [PressureForm::DensityWeighted, PressureForm::PressureSum].map(|form| Self {
                    solver,
                    form,
                    sound_speed: SoundSpeed::Scene,
                    walls: WallTreatment::Adami,
                })
            });
        let first_order = PressureSolver::ALL.map(|solver| Self {
            solver,
            form: PressureForm::DensityWeighted,
            sound_speed: SoundSpeed::Scene,
            walls: WallTreatment::AdamiMls,
        });
        wcsph
            .into_iter()
            .chain(implicit)
            .chain(first_order)
            .collect()
    }

    /// WCSPH at the scene's sound speed: the baseline the others are compared with.
    pub fn is_baseline(&self) -> bool {
        self.solver == PressureSolver::Wcsph
            && self.sound_speed == SoundSpeed::Scene
            && self.walls == WallTreatment::Adami
    }

    /// The sound speed this contender gives a scene whose fluid is `height` high (m/s).
    pub fn sound_speed_in(&self, scene: &Scene, height: f64) -> f64 {
        match self.sound_speed {
            SoundSpeed::Scene => scene.params.sound_speed,
            SoundSpeed::Low => {
                LOW_SOUND_SPEED_FACTOR * (2.0 * scene.params.gravity * height).sqrt()
            }
            SoundSpeed::Notes => NOTES_SOUND_SPEED,
        }
    }

    /// Sets the contender in `scene` (fluid `height` high): solver, pairing and sound speed;
    /// for an implicit solver also [`IMPLICIT_MAX_DT`], [`IMPLICIT_CFL`] and unconverged
    /// steps reported rather than stopping the run (the check counts them).
    pub fn apply(&self, scene: &mut Scene, height: f64) {
        scene.params.sound_speed = self.sound_speed_in(scene, height);
        scene.params.solver = self.solver;
        scene.params.pressure_form = self.form;
        scene.params.walls = self.walls;
        if self.solver.is_implicit() {
            scene.params.time_step = TimeStep::Adaptive {
                max_dt: IMPLICIT_MAX_DT,
                min_dt: None,
            };
            scene.params.cfl = IMPLICIT_CFL;
            scene.params.pressure_solve.on_non_convergence = OnNonConvergence::Warn;
        }
    }

    /// A label for tables and plots, e.g. "WCSPH c = 40 m/s", "DFSPH pressure-sum",
    /// "IISPH, adami-mls walls".
    pub fn label(&self, sound_speed: f64) -> String {
        let solver = self.solver.as_str().to_uppercase();
        let label = match (self.solver.is_implicit(), self.form) {
            (false, _) => format!("{solver} c = {} m/s", (sound_speed * 10.0).round() / 10.0),
            (true, PressureForm::DensityWeighted) => solver,
            (true, form) => format!("{solver} {}", form.as_str()),
        };
        match self.walls {
            WallTreatment::Adami => label,
            walls => format!("{label}, {walls} walls"),
        }
    }
}
