//! The configurations every dynamics study runs: kernel set x symmetric pressure form x
//! equation of state (with Adami's walls), the first-order walls' configurations beside
//! them, and the scenes they share.

use serde::Serialize;
use sph_core::{Eos, Params, PressureForm, Scene, WallTreatment};
use sph_kernels::KernelSetName;

/// The three symmetric pressure forms (the non-conservative control is left out: the
/// momentum check shows it fails).
pub const FORMS: [PressureForm; 3] = [
    PressureForm::DensityWeighted,
    PressureForm::MeanPressure,
    PressureForm::PressureSum,
];

/// The equations of state the engine's earlier findings make matter: the notes' linear law,
/// the same clamped (no tension) and Tait with gamma = 7.
pub const EOSES: [Eos; 3] = [Eos::Linear, Eos::LinearClamped, Eos::Tait { gamma: 7.0 }];

/// The example dam break, read at build time so that the check does not depend on the
/// working folder: a column of width a = 0.4 m and height 2a against the left wall of a tank
/// 4a long (Martin & Moyce's n^2 = 2 case).
pub const DAM_BREAK_SCENE: &str = include_str!("../../../../data/scenes/dam_break_2d.toml");

/// One configuration of the engine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Configuration {
    /// Which kernel serves density, pressure gradient and viscosity.
    pub kernel_set: KernelSetName,
    /// The pressure symmetrisation.
    pub form: PressureForm,
    /// The equation of state.
    pub eos: Eos,
    /// How the walls take their pressure.
    pub walls: WallTreatment,
}

impl Configuration {
    /// The example scene's configuration (muller, form A, linear clamped).
    pub fn example() -> Self {
        let scene = Scene::from_toml_str(DAM_BREAK_SCENE).expect("the example scene is valid");
        Self::of(&scene.params)
    }

    /// The configuration of `params`.
    pub fn of(params: &Params) -> Self {
        Self {
            kernel_set: params.kernel_set,
            form: params.pressure_form,
            eos: params.eos,
            walls: params.walls,
        }
    }

    /// Every kernel set x form x equation of state (36), sets outermost, in report order.
    pub fn all() -> Vec<Self> {
        Self::with_eoses(&EOSES)
    }

    /// Every kernel set x form, each with every equation of state in `eoses`.
    pub fn with_eoses(eoses: &[Eos]) -> Vec<Self> {
        let mut all = Vec::new();
        for kernel_set in KernelSetName::ALL {
            for form in FORMS {
                for &eos in eoses {
                    all.push(Self {
                        kernel_set,
                        form,
                        eos,
                        walls: WallTreatment::Adami,
                    });
                }
            }
        }
        all
    }

    /// Every kernel set with the example's form and equation of state and the first-order
    /// walls (`adami-mls`): the wall treatment's runs beside their Adami counterparts.
    pub fn first_order_walls() -> Vec<Self> {
        let example = Self::example();
        KernelSetName::ALL
            .map(|kernel_set| Self {
                kernel_set,
                walls: WallTreatment::AdamiMls,
                ..example
            })
            .to_vec()
    }

    /// The same configuration with Adami's walls.
    pub fn with_adami_walls(&self) -> Self {
        Self {
            walls: WallTreatment::Adami,
            ..*self
        }
    }

    /// Sets this configuration in `params`.
    pub fn apply(&self, params: &mut Params) {
        params.kernel_set = self.kernel_set;
        params.pressure_form = self.form;
        params.eos = self.eos;
        params.walls = self.walls;
    }

    /// The kernel set's name, as in scene files.
    pub fn kernel_set_name(&self) -> &'static str {
        self.kernel_set.as_str()
    }

    /// The form's name, as in scene files.
    pub fn form_name(&self) -> &'static str {
        self.form.as_str()
    }

    /// The equation of state's name: `linear`, `linear-clamped` or `tait`.
    pub fn eos_name(&self) -> &'static str {
        eos_name(self.eos)
    }

    /// `kernel set / form / eos`, and `/ walls` for walls other than Adami's, for labels.
    pub fn label(&self) -> String {
        let label = format!(
            "{} / {} / {}",
            self.kernel_set_name(),
            self.form_name(),
            self.eos_name()
        );
        match self.walls {
            WallTreatment::Adami => label,
            walls => format!("{label} / {walls}"),
        }
    }
}

/// An equation of state's name, as in scene files.
pub fn eos_name(eos: Eos) -> &'static str {
    match eos {
        Eos::Linear => "linear",
        Eos::LinearClamped => "linear-clamped",
        Eos::Tait { .. } => "tait",
    }
}

/// The example dam break (`data/scenes/dam_break_2d.toml`) at resolution `a/dx` (h = 2 dx
/// as in the example), in `dim` dimensions (3D: the column and tank 0.4 m deep, a/dx over
/// the depth too, the scene's probes on the middle plane), with `configuration`, run to
/// `end_time`.
pub fn dam_break_scene(
    a_over_dx: usize,
    dim: usize,
    configuration: &Configuration,
    end_time: f64,
) -> Scene {
    let mut scene = Scene::from_toml_str(DAM_BREAK_SCENE).expect("the example scene is valid");
    let ratio = scene.params.h / scene.spacing;
    let sph_core::Geometry::DamBreak(dam) = &mut scene.geometry else {
        unreachable!("the example scene is a dam break")
    };
    let a = dam.fluid[0];
    if dim == 3 {
        dam.fluid.push(a);
        dam.tank.push(a);
        // The far-wall probes on the tank's middle plane.
        for probe in &mut scene.probes {
            probe.position.push(a / 2.0);
        }
    }
    scene.dim = dim;
    scene.spacing = a / a_over_dx as f64;
    scene.params.h = ratio * scene.spacing;
    scene.end_time = end_time;
    configuration.apply(&mut scene.params);
    scene
}
