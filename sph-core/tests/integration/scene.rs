//! Scene files: every validation error, loaded from TOML text (and from a file), with its
//! message checked to name the field and say what to change; each bound with a control just
//! on the valid side; round trips through `to_toml_string`; the example scenes.

use sph_core::geometry::Column;
use sph_core::glam::{DVec2, DVec3};
use sph_core::{Geometry, Kind, ParamError, Particles, Scene, SceneError, Vector};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// A small 2D dam break: 10 x 10 fluid particles in a 20 x 15 tank, h = 2 dx, walls of the
/// default thickness. CFL bound at rest: 0.2 h/c = 4e-4 s.
const DAM_2D: &str = r#"
dim = 2
spacing = 0.02
end_time = 0.05
[geometry]
kind = "dam-break"
fluid = [0.2, 0.2]
tank = [0.4, 0.3]
[params]
h = 0.04
rho0 = 1000.0
sound_speed = 20.0
kernel_set = "muller"
gravity = 9.81
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#;

/// A 2D column 10 particles wide and 10 high.
const COLUMN_2D: &str = r#"
dim = 2
spacing = 0.02
end_time = 0.05
[geometry]
kind = "column"
width = [0.2]
height = 0.2
[params]
h = 0.04
rho0 = 1000.0
sound_speed = 20.0
kernel_set = "cubic"
gravity = 9.81
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#;

/// A 3D blob of radius 4 dx, no walls.
const BLOB_3D: &str = r#"
dim = 3
spacing = 0.02
end_time = 0.05
[geometry]
kind = "blob"
radius = 0.08
spin = 1.0
[params]
h = 0.04
rho0 = 1000.0
sound_speed = 20.0
kernel_set = "muller"
gravity = 0.0
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#;

/// Values of the bases above.
const H: f64 = 0.04;
const RHO0: f64 = 1000.0;
const C: f64 = 20.0;
/// The default CFL number of `Params`.
const CFL: f64 = 0.2;

/// `base` with the line `old` (which must occur exactly once, as a whole line) replaced by
/// `new` (which may hold several lines).
pub(super) fn edit(base: &str, old: &str, new: &str) -> String {
    let hits = base.lines().filter(|line| *line == old).count();
    assert_eq!(
        hits, 1,
        "test bug: line {old:?} occurs {hits} times in\n{base}"
    );
    base.lines()
        .map(|line| if line == old { new } else { line })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `base` with `extra` (a `key = value` line) added to its top-level table.
fn with_top(base: &str, extra: &str) -> String {
    edit(
        base,
        "end_time = 0.05",
        &format!("end_time = 0.05\n{extra}"),
    )
}

/// `base` with `extra` added to its [params] table.
fn with_param(base: &str, extra: &str) -> String {
    edit(base, "[params]", &format!("[params]\n{extra}"))
}

/// `base` with `extra` added to its [geometry] table.
fn with_geometry(base: &str, extra: &str) -> String {
    edit(base, "[geometry]", &format!("[geometry]\n{extra}"))
}

/// The scene, which must load and validate.
pub(super) fn accepted(text: &str) -> Scene {
    Scene::from_toml_str(text)
        .unwrap_or_else(|e| panic!("the scene should load, got: {e}\n--- scene:{text}"))
}

/// The error of a scene that must be rejected, and its message.
pub(super) fn rejected(text: &str) -> (SceneError, String) {
    match Scene::from_toml_str(text) {
        Ok(scene) => {
            panic!("the scene should be rejected, it loaded as {scene:?}\n--- scene:{text}")
        }
        Err(e) => {
            let message = e.to_string();
            (e, message)
        }
    }
}

pub(super) fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(
            message.contains(part),
            "the message should contain {part:?}: {message:?}"
        );
    }
}

/// A `ParamError::NotPositive` for `field`, its value checked by `value_ok`.
fn assert_param_not_positive(text: &str, field: &str, value_ok: impl Fn(f64) -> bool) {
    let (error, message) = rejected(text);
    match &error {
        SceneError::Param(ParamError::NotPositive { field: f, value }) => {
            assert_eq!(*f, field, "field of {message:?}");
            assert!(value_ok(*value), "value {value} in {message:?}");
        }
        other => panic!("expected ParamError::NotPositive for {field}, got {other:?}: {message}"),
    }
    assert_mentions(
        &message,
        &[&format!("{field} = "), "must be positive and finite"],
    );
}

/// A `SceneError::Field` for `field`, with `fix` in its message.
fn assert_field_error(text: &str, field: &str, fix: &str) {
    let (error, message) = rejected(text);
    match &error {
        SceneError::Field { field: f, .. } => assert_eq!(f, field, "field of {message:?}"),
        other => panic!("expected SceneError::Field for {field}, got {other:?}: {message}"),
    }
    assert_mentions(&message, &[&format!("{field} = "), fix]);
}

#[test]
fn the_bases_are_valid() {
    for base in [DAM_2D, COLUMN_2D, BLOB_3D] {
        let scene = accepted(base);
        let fluid = match scene.dim {
            2 => scene.build::<DVec2>().unwrap().fluid_count(),
            _ => scene.build::<DVec3>().unwrap().fluid_count(),
        };
        assert!(fluid > 0, "{fluid} fluid particles in\n{base}");
    }
}

/// (line to replace, its replacement, field named by the error, check of the value reported).
type ValueCase = (&'static str, &'static str, &'static str, fn(f64) -> bool);

#[test]
fn non_positive_or_nan_parameters_name_the_field() {
    let cases: [ValueCase; 9] = [
        ("h = 0.04", "h = -0.02", "h", |v| v == -0.02),
        ("h = 0.04", "h = 0.0", "h", |v| v == 0.0),
        ("h = 0.04", "h = nan", "h", f64::is_nan),
        ("rho0 = 1000.0", "rho0 = 0", "rho0", |v| v == 0.0),
        ("rho0 = 1000.0", "rho0 = -1000.0", "rho0", |v| v == -1000.0),
        (
            "sound_speed = 20.0",
            "sound_speed = nan",
            "sound_speed",
            f64::is_nan,
        ),
        (
            "sound_speed = 20.0",
            "sound_speed = inf",
            "sound_speed",
            f64::is_infinite,
        ),
        (
            "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
            "time_step = { kind = \"adaptive\", max_dt = -1e-3 }",
            "time_step.max_dt",
            |v| v == -1e-3,
        ),
        (
            "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
            "time_step = { kind = \"fixed\", dt = 0.0 }",
            "time_step.dt",
            |v| v == 0.0,
        ),
    ];
    for (old, new, field, value_ok) in cases {
        assert_param_not_positive(&edit(DAM_2D, old, new), field, value_ok);
    }
    assert_param_not_positive(&with_param(DAM_2D, "cfl = 0.0"), "cfl", |v| v == 0.0);
    assert_param_not_positive(
        &with_param(DAM_2D, "max_speed = nan"),
        "max_speed",
        f64::is_nan,
    );
    assert_param_not_positive(
        &with_param(DAM_2D, "eos = { kind = \"tait\", gamma = -7.0 }"),
        "eos.gamma",
        |v| v == -7.0,
    );
}

#[test]
fn negative_viscosity_and_non_finite_gravity_name_the_field() {
    let (error, message) = rejected(&with_param(
        DAM_2D,
        "viscosity = { kind = \"muller\", mu = -0.1 }",
    ));
    assert!(
        matches!(error, SceneError::Param(ParamError::Negative { field: "viscosity.mu", value }) if value == -0.1),
        "{error:?}"
    );
    assert_mentions(&message, &["viscosity.mu = -0.1", "zero or positive"]);
    let (error, message) = rejected(&with_param(
        DAM_2D,
        "viscosity = { kind = \"artificial\", alpha = nan, beta = 0.0 }",
    ));
    assert!(
        matches!(
            error,
            SceneError::Param(ParamError::Negative {
                field: "viscosity.alpha",
                ..
            })
        ),
        "{error:?}"
    );
    assert_mentions(&message, &["viscosity.alpha = NaN"]);
    let (error, message) = rejected(&edit(DAM_2D, "gravity = 9.81", "gravity = inf"));
    assert!(
        matches!(
            error,
            SceneError::Param(ParamError::NotFinite {
                field: "gravity",
                ..
            })
        ),
        "{error:?}"
    );
    assert_mentions(&message, &["gravity = inf", "finite"]);
    // control: zero viscosity and negative gravity are allowed
    accepted(&with_param(
        DAM_2D,
        "viscosity = { kind = \"muller\", mu = 0.0 }",
    ));
    accepted(&edit(DAM_2D, "gravity = 9.81", "gravity = -9.81"));
}

#[test]
fn non_positive_or_nan_scene_values_name_the_field() {
    let fix = "must be positive and finite";
    for bad in ["spacing = nan", "spacing = 0.0", "spacing = -0.02"] {
        assert_field_error(&edit(DAM_2D, "spacing = 0.02", bad), "spacing", fix);
    }
    for bad in ["end_time = 0.0", "end_time = nan"] {
        assert_field_error(&edit(DAM_2D, "end_time = 0.05", bad), "end_time", fix);
    }
}

#[test]
fn non_positive_or_nan_geometry_sizes_name_the_entry() {
    let fix = "must be positive and finite";
    let dam = [
        (
            "fluid = [0.2, 0.2]",
            "fluid = [0.2, -0.1]",
            "geometry.fluid[1]",
        ),
        (
            "fluid = [0.2, 0.2]",
            "fluid = [0.0, 0.2]",
            "geometry.fluid[0]",
        ),
        ("tank = [0.4, 0.3]", "tank = [nan, 0.3]", "geometry.tank[0]"),
        ("tank = [0.4, 0.3]", "tank = [0.4, 0.0]", "geometry.tank[1]"),
    ];
    for (old, new, field) in dam {
        assert_field_error(&edit(DAM_2D, old, new), field, fix);
    }
    let column = [
        ("height = 0.2", "height = 0.0", "geometry.height"),
        ("height = 0.2", "height = nan", "geometry.height"),
        ("width = [0.2]", "width = [-0.2]", "geometry.width[0]"),
        (
            "height = 0.2",
            "height = 0.2\ntank_height = -1.0",
            "geometry.tank_height",
        ),
    ];
    for (old, new, field) in column {
        assert_field_error(&edit(COLUMN_2D, old, new), field, fix);
    }
    assert_field_error(
        &edit(BLOB_3D, "radius = 0.08", "radius = 0.0"),
        "geometry.radius",
        fix,
    );
    assert_field_error(
        &edit(BLOB_3D, "spin = 1.0", "spin = nan"),
        "geometry.spin",
        "must be a finite number",
    );
    // one size per dimension
    let one_per_dim = "give one size per dimension";
    assert_field_error(
        &edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.2]"),
        "geometry.fluid",
        one_per_dim,
    );
    assert_field_error(
        &edit(COLUMN_2D, "width = [0.2]", "width = [0.2, 0.2]"),
        "geometry.width",
        one_per_dim,
    );
    assert_field_error(
        &edit(DAM_2D, "dim = 2", "dim = 3"),
        "geometry.fluid",
        one_per_dim,
    );
}

/// The rule is the one the message states, h >= 1.2 dx: `h = 1.0000001 dx` used to pass
/// although the text said 1.2.
#[test]
fn h_below_1_2_spacings_is_rejected() {
    for h in [0.02, 0.019, 0.01, 0.020000002, 0.0239] {
        let (error, message) = rejected(&edit(DAM_2D, "h = 0.04", &format!("h = {h:?}")));
        match error {
            SceneError::Param(ParamError::SupportBelowSpacing { h: got, dx, ratio }) => {
                assert_eq!((got, dx, ratio), (h, 0.02, h / 0.02), "{message}");
            }
            other => panic!("h = {h}: expected SupportBelowSpacing, got {other:?}"),
        }
        assert_mentions(
            &message,
            &[&format!("h = {h}"), "dx = 0.02", "use h >= 1.2 dx"],
        );
    }
    // control: 1.2 dx itself is valid
    accepted(&edit(DAM_2D, "h = 0.04", "h = 0.024"));
}

/// poly6's W(0): 4/(pi h^2) in 2D, 315/(64 pi h^3) in 3D (the density kernel of `muller`).
fn poly6_w0(dim: usize, h: f64) -> f64 {
    match dim {
        2 => 4.0 / (PI * h * h),
        _ => 315.0 / (64.0 * PI * h.powi(3)),
    }
}

#[test]
fn a_mass_above_the_self_contribution_bound_is_rejected() {
    for (base, dim) in [(DAM_2D, 2), (BLOB_3D, 3)] {
        let w0 = poly6_w0(dim, H);
        let bound = RHO0 / w0;
        // control: just below the bound
        let below = bound * (1.0 - 1e-9);
        let scene = accepted(&with_top(base, &format!("mass = {below:?}")));
        assert!(
            matches!(scene.mass, sph_core::Mass::Value(m) if m == below),
            "{dim}D: mass {:?}, wrote {below}",
            scene.mass
        );
        let above = bound * (1.0 + 1e-9);
        let (error, message) = rejected(&with_top(base, &format!("mass = {above:?}")));
        match error {
            SceneError::Mass(ParamError::SelfContribution {
                mass,
                self_density,
                rho0,
                ratio,
                h,
                min_h,
                max_mass,
            }) => {
                assert_eq!((mass, rho0, h), (above, RHO0, H), "{message}");
                // The suggested h and the suggested mass load (the h of the error itself,
                // the control, did not).
                let at_min_h = with_top(base, &format!("mass = {above:?}"))
                    .replace(&format!("h = {H:?}"), &format!("h = {min_h:?}"));
                assert!(at_min_h.contains(&format!("h = {min_h:?}")), "{at_min_h}");
                accepted(&at_min_h);
                accepted(&with_top(base, &format!("mass = {max_mass:?}")));
                assert!(min_h > H && max_mass < above, "{min_h} {max_mass}");
                let expected = above * w0;
                assert!(
                    (self_density - expected).abs() < 1e-9 * expected,
                    "{dim}D: m W(0) = {self_density}, expected {expected} from W(0) = {w0} \
                     (tolerance 1e-9 relative: round-off of the kernel constant)"
                );
                assert!(ratio > 1.0, "{dim}D: ratio {ratio}");
            }
            other => panic!("{dim}D: expected SelfContribution, got {other:?}"),
        }
        assert_mentions(
            &message,
            &[
                "mass m = ",
                "m W(0)",
                "rho0 = 1000",
                "lower the mass below",
                "or raise h from 0.04 to at least",
            ],
        );
    }
}

#[test]
fn non_positive_or_nan_mass_names_the_field() {
    for bad in ["mass = -1.0", "mass = 0.0", "mass = nan"] {
        let (error, message) = rejected(&with_top(DAM_2D, bad));
        assert!(
            matches!(
                error,
                SceneError::Mass(ParamError::NotPositive { field: "mass", .. })
            ),
            "{bad}: {error:?}"
        );
        assert_mentions(&message, &["mass = ", "must be positive and finite"]);
    }
}

/// `mass` is a top-level scene field, but its errors come through `SceneError::Param`, whose
/// message starts "invalid [params]:", which sends the user to the wrong table.
#[test]
fn mass_errors_do_not_point_to_the_params_table() {
    for bad in [
        "mass = -1.0".to_owned(),
        format!("mass = {:?}", 2.0 * RHO0 / poly6_w0(2, H)),
    ] {
        let (_, message) = rejected(&with_top(DAM_2D, &bad));
        assert!(
            !message.contains("[params]"),
            "{bad}: the message sends the user to [params]: {message:?}"
        );
    }
}

/// A misspelt mass rule should list the valid choices (a number or "lattice").
#[test]
fn a_misspelt_mass_rule_lists_the_choices() {
    let (error, message) = rejected(&with_top(DAM_2D, "mass = \"latice\""));
    assert!(matches!(error, SceneError::Parse { .. }), "{error:?}");
    assert_mentions(&message, &["mass", "lattice"]);
}

#[test]
fn a_fixed_dt_above_the_cfl_bound_is_rejected_unless_allowed() {
    let bound = CFL * H / C;
    let fixed = |dt: f64, allow: bool| {
        edit(
            DAM_2D,
            "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
            &format!("time_step = {{ kind = \"fixed\", dt = {dt:?}, allow_unstable = {allow} }}"),
        )
    };
    // control: just below
    accepted(&fixed(bound * (1.0 - 1e-9), false));
    let above = bound * (1.0 + 1e-9);
    let (error, message) = rejected(&fixed(above, false));
    match error {
        SceneError::Param(ParamError::TimeStepTooLarge {
            dt,
            bound: b,
            limit,
        }) => {
            assert_eq!(dt, above, "{message}");
            assert!(
                (b - bound).abs() < 1e-12 * bound,
                "bound {b}, expected cfl h/c = {bound} (tolerance 1e-12 relative)"
            );
            assert!(limit.starts_with("CFL"), "limit {limit:?}");
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_mentions(
        &message,
        &[
            "time_step.dt = ",
            "lower dt",
            "time_step.allow_unstable = true",
        ],
    );
    // allow_unstable lets it (and far larger steps) pass
    accepted(&fixed(above, true));
    accepted(&fixed(50.0 * bound, true));
    // a smaller cfl number lowers the bound
    let (error, _) = rejected(&with_param(&fixed(0.9 * bound, false), "cfl = 0.1"));
    assert!(
        matches!(
            error,
            SceneError::Param(ParamError::TimeStepTooLarge { .. })
        ),
        "{error:?}"
    );
}

/// The viscous bound is checked at load time with the 2D effective viscosity whatever the
/// scene's dimension, while the solver's steps use the scene's own: a 3D scene with strong
/// artificial viscosity is rejected at a dt within the engine's own 3D bound. Here alpha = 20,
/// c = 20, h = 0.04: 2D bound 0.5 (2+2) h/(alpha c) = 2e-4 s, 3D bound 0.5 (3+2) h/(alpha c)
/// = 2.5e-4 s, CFL bound 4e-4 s; dt = 2.2e-4 s.
#[test]
fn the_load_time_viscous_bound_uses_the_scenes_dimension() {
    let viscous = "viscosity = { kind = \"artificial\", alpha = 20.0, beta = 0.0 }";
    let fixed = |allow: bool| {
        with_param(
            &edit(
                BLOB_3D,
                "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
                &format!(
                    "time_step = {{ kind = \"fixed\", dt = 2.2e-4, allow_unstable = {allow} }}"
                ),
            ),
            viscous,
        )
    };
    let params = accepted(&fixed(true)).params;
    let bound_3d = params.step_bounds(3, 0.0, 0.0).limit().0;
    assert!(
        bound_3d > 2.2e-4,
        "the engine's own 3D bound at rest: {bound_3d}"
    );
    accepted(&fixed(false));
}

#[test]
fn an_empty_fluid_is_rejected() {
    let cases = [
        edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.01, 0.2]"),
        edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.2, 0.019]"),
        edit(COLUMN_2D, "height = 0.2", "height = 0.01"),
        edit(BLOB_3D, "radius = 0.08", "radius = 0.009"),
    ];
    for text in cases {
        let (error, message) = rejected(&text);
        assert!(
            matches!(error, SceneError::EmptyFluid { spacing } if spacing == 0.02),
            "{error:?}\n{text}"
        );
        assert_mentions(
            &message,
            &["no fluid particles", "at least one spacing (0.02 m)"],
        );
    }
    // control: exactly one spacing gives one row
    let scene = accepted(&edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.2, 0.02]"));
    let fluid = scene.build::<DVec2>().unwrap().fluid_count();
    assert_eq!(fluid, 10, "one row of 10");
}

#[test]
fn walls_thinner_than_the_support_radius_are_rejected() {
    // h = 2 dx needs 2 layers
    let (error, message) = rejected(&with_geometry(DAM_2D, "wall_layers = 1"));
    match error {
        SceneError::WallsTooThin {
            layers,
            thickness,
            h,
            needed,
        } => assert_eq!((layers, thickness, h, needed), (1, 0.02, H, 2), "{message}"),
        other => panic!("expected WallsTooThin, got {other:?}"),
    }
    assert_mentions(
        &message,
        &[
            "geometry.wall_layers = 1",
            "thinner than h = 0.04",
            "use at least 2 layers",
        ],
    );
    let (error, _) = rejected(&with_geometry(COLUMN_2D, "wall_layers = 0"));
    assert!(
        matches!(error, SceneError::WallsTooThin { needed: 2, .. }),
        "{error:?}"
    );
    // h = 2.5 dx needs 3
    let (error, _) = rejected(&with_geometry(
        &edit(DAM_2D, "h = 0.04", "h = 0.05"),
        "wall_layers = 2",
    ));
    assert!(
        matches!(error, SceneError::WallsTooThin { needed: 3, .. }),
        "{error:?}"
    );
    // control: exactly enough
    accepted(&with_geometry(DAM_2D, "wall_layers = 2"));
    accepted(&with_geometry(COLUMN_2D, "wall_layers = 2"));
}

fn wall_count<V: Vector>(particles: &Particles<V>) -> usize {
    particles.kind.iter().filter(|&&k| k == Kind::Wall).count()
}

/// `wall_layers` is validated but `build` always uses ceil(h/dx) layers: asking for thicker
/// walls has no effect. The tank is 20 x 15 cells, open at the top: k layers give
/// (20 + 2k)(15 + k) - 20 * 15 wall particles.
#[test]
fn explicit_wall_layers_set_the_wall_thickness() {
    for layers in [2usize, 3, 4] {
        let scene = accepted(&with_geometry(DAM_2D, &format!("wall_layers = {layers}")));
        let walls = wall_count(&scene.build::<DVec2>().unwrap());
        let expected = (20 + 2 * layers) * (15 + layers) - 20 * 15;
        assert_eq!(walls, expected, "wall_layers = {layers}");
    }
}

#[test]
fn the_default_walls_cover_the_support_radius() {
    // control for the test above: the default is ceil(h/dx) = 2 layers
    let scene = accepted(DAM_2D);
    let walls = wall_count(&scene.build::<DVec2>().unwrap());
    assert_eq!(walls, 24 * 17 - 20 * 15, "2 layers around a 20 x 15 tank");
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let (error, message) = rejected(&edit(
        DAM_2D,
        "kernel_set = \"muller\"",
        "kernel_set = \"poly7\"",
    ));
    assert!(matches!(error, SceneError::Parse { .. }), "{error:?}");
    assert_mentions(
        &message,
        &[
            "kernel_set",
            "poly7",
            "poly6-only",
            "muller",
            "cubic",
            "wendland-c2",
        ],
    );
    let (error, message) = rejected(&with_param(DAM_2D, "pressure_form = \"mean\""));
    assert!(matches!(error, SceneError::Parse { .. }), "{error:?}");
    assert_mentions(
        &message,
        &[
            "pressure_form",
            "mean",
            "density-weighted",
            "mean-pressure",
            "pressure-sum",
            "non-conservative",
        ],
    );
    let (_, message) = rejected(&with_param(DAM_2D, "integrator = \"rk4\""));
    assert_mentions(&message, &["rk4", "symplectic-euler", "leapfrog"]);
    let (_, message) = rejected(&edit(DAM_2D, "kind = \"dam-break\"", "kind = \"dambreak\""));
    assert_mentions(&message, &["dambreak", "column", "dam-break", "blob"]);
    // control: every valid name loads
    for set in ["poly6-only", "muller", "cubic", "wendland-c2"] {
        accepted(&edit(
            DAM_2D,
            "kernel_set = \"muller\"",
            &format!("kernel_set = \"{set}\""),
        ));
    }
    for form in [
        "density-weighted",
        "mean-pressure",
        "pressure-sum",
        "non-conservative",
    ] {
        accepted(&with_param(DAM_2D, &format!("pressure_form = \"{form}\"")));
    }
}

#[test]
fn unknown_fields_are_rejected_by_name() {
    let cases = [
        (with_top(DAM_2D, "frame = 3"), "frame"),
        (
            with_param(DAM_2D, "viscocity = { kind = \"none\" }"),
            "viscocity",
        ),
        (with_geometry(DAM_2D, "tanks = [0.4, 0.3]"), "tanks"),
        (
            with_param(
                DAM_2D,
                "reflecting_box = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0], restitution = 0.5, friction = 0.1 }",
            ),
            "friction",
        ),
    ];
    for (text, name) in cases {
        let (error, message) = rejected(&text);
        assert!(
            matches!(error, SceneError::Parse { .. }),
            "{name}: {error:?}"
        );
        assert_mentions(&message, &["unknown field", name]);
    }
}

/// Misspelt keys inside the tagged inline tables (`time_step`, `viscosity`, `eos`) are
/// silently dropped, while every other table rejects unknown keys: `allow_unstabel = true`,
/// or a `mu` given to the artificial viscosity, load without a word.
#[test]
fn unknown_fields_in_tagged_tables_are_rejected() {
    let adaptive = "time_step = { kind = \"adaptive\", max_dt = 1e-3 }";
    let cases = [
        (
            "time_step = { kind = \"adaptive\", max_dt = 1e-3, cfl = 0.1 }",
            Some(adaptive),
        ),
        (
            "time_step = { kind = \"fixed\", dt = 1e-4, allow_unstabel = true }",
            Some(adaptive),
        ),
        (
            "viscosity = { kind = \"artificial\", alpha = 0.05, beta = 0.0, mu = 1.0 }",
            None,
        ),
        ("eos = { kind = \"linear\", gamma = 7.0 }", None),
        ("viscosity = { kind = \"none\", mu = 1.0 }", None),
        ("eos = { kind = \"tait\" }", None),
    ];
    let loaded: Vec<&str> = cases
        .iter()
        .filter(|(line, replaces)| {
            let text = match replaces {
                Some(old) => edit(DAM_2D, old, line),
                None => with_param(DAM_2D, line),
            };
            Scene::from_toml_str(&text).is_ok()
        })
        .map(|(line, _)| *line)
        .collect();
    assert!(
        loaded.is_empty(),
        "{} of {} scenes with an unknown key loaded: {loaded:#?}",
        loaded.len(),
        cases.len()
    );
}

#[test]
fn a_dimension_other_than_2_or_3_is_rejected() {
    for dim in [0, 1, 4] {
        assert_field_error(
            &edit(DAM_2D, "dim = 2", &format!("dim = {dim}")),
            "dim",
            "use 2 or 3",
        );
    }
}

#[test]
fn a_fluid_larger_than_the_tank_is_rejected() {
    let fix = "the fluid must fit inside the tank";
    assert_field_error(
        &edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.5, 0.2]"),
        "geometry.fluid[0]",
        fix,
    );
    assert_field_error(
        &edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.2, 0.31]"),
        "geometry.fluid[1]",
        fix,
    );
    // control: a fluid that fills the tank exactly fits
    let scene = accepted(&edit(DAM_2D, "fluid = [0.2, 0.2]", "fluid = [0.4, 0.3]"));
    assert_eq!(scene.build::<DVec2>().unwrap().fluid_count(), 20 * 15);
}

/// A column higher than its tank walls (`tank_height < height`) is the column's form of "fluid
/// larger than the tank", but it loads: the water stands above the walls.
#[test]
fn a_column_higher_than_its_tank_is_rejected() {
    let (error, message) = rejected(&edit(
        COLUMN_2D,
        "height = 0.2",
        "height = 0.2\ntank_height = 0.1",
    ));
    assert!(matches!(error, SceneError::Field { .. }), "{error:?}");
    assert_mentions(&message, &["geometry.tank_height"]);
}

/// A reflecting box documents restitution in [0, 1]; above 1 every bounce adds energy. A box
/// with min above max clamps every particle onto one corner.
#[test]
fn a_restitution_above_one_is_rejected() {
    let boxes = [
        "reflecting_box = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0], restitution = 2.0 }",
        "reflecting_box = { min = [1.0, 1.0, 0.0], max = [0.0, 0.0, 0.0], restitution = 0.5 }",
    ];
    let loaded: Vec<&str> = boxes
        .into_iter()
        .filter(|line| Scene::from_toml_str(&with_param(DAM_2D, line)).is_ok())
        .collect();
    assert!(loaded.is_empty(), "invalid boxes that loaded: {loaded:#?}");
}

#[test]
fn a_scene_round_trips_through_toml() {
    let full = r#"
dim = 2
spacing = 0.02
mass = 0.4
end_time = 0.25
frames = 7
[geometry]
kind = "column"
width = [0.2]
height = 0.2
tank_height = 0.3
wall_layers = 3
[params]
h = 0.05
rho0 = 998.5
sound_speed = 15.0
eos = { kind = "tait", gamma = 7.0 }
pressure_form = "pressure-sum"
kernel_set = "wendland-c2"
viscosity = { kind = "muller", mu = 0.125 }
gravity = 9.81
time_step = { kind = "fixed", dt = 1e-4, allow_unstable = true }
cfl = 0.3
integrator = "leapfrog"
max_speed = 50.0
reorder_interval = 7
reflecting_box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.4, 0.0], restitution = 0.5 }
"#;
    let scene = accepted(full);
    let Geometry::Column(Column { wall_layers, .. }) = scene.geometry else {
        panic!("{:?}", scene.geometry)
    };
    assert_eq!(wall_layers, Some(3), "parsed geometry");
    assert_eq!(scene.params.reorder_interval, 7, "parsed params");
    for original in [scene, accepted(DAM_2D), accepted(BLOB_3D)] {
        let text = original.to_toml_string();
        let back = Scene::from_toml_str(&text)
            .unwrap_or_else(|e| panic!("the written scene does not load: {e}\n{text}"));
        assert_eq!(back, original, "round trip through\n{text}");
        assert_eq!(back.to_toml_string(), text, "the text is stable");
    }
}

pub(super) fn example_scenes() -> Vec<PathBuf> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .unwrap_or_else(|e| panic!("{}: {e}", folder.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_example_scenes_load_validate_and_build() {
    let files = example_scenes();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in ["blob_3d", "column_2d", "dam_break_2d", "dam_break_3d"] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
    for file in &files {
        let scene = Scene::from_file(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        scene.validate().unwrap();
        let (fluid, walls) = match scene.dim {
            2 => {
                let p = scene.build::<DVec2>().unwrap();
                (p.fluid_count(), wall_count(&p))
            }
            _ => {
                let p = scene.build::<DVec3>().unwrap();
                (p.fluid_count(), wall_count(&p))
            }
        };
        assert!(fluid > 0, "{}: no fluid", file.display());
        let has_walls = !matches!(scene.geometry, Geometry::Blob(_));
        assert_eq!(walls > 0, has_walls, "{}: {walls} walls", file.display());
        let back = Scene::from_toml_str(&scene.to_toml_string()).unwrap();
        assert_eq!(back, scene, "{} round trip", file.display());
    }
}

#[test]
fn errors_from_a_file_name_the_field_or_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // a valid file
    let good = dir.path().join("good.toml");
    std::fs::write(&good, DAM_2D).unwrap();
    assert_eq!(Scene::from_file(&good).unwrap(), accepted(DAM_2D));
    // a validation error names the field
    let bad = dir.path().join("bad_h.toml");
    std::fs::write(&bad, edit(DAM_2D, "h = 0.04", "h = -0.02")).unwrap();
    let error = Scene::from_file(&bad).unwrap_err();
    assert!(
        matches!(error, SceneError::Param(ParamError::NotPositive { field: "h", value }) if value == -0.02),
        "{error:?}"
    );
    assert_mentions(
        &error.to_string(),
        &["h = -0.02", "must be positive and finite"],
    );
    // a parse error names the file and the key
    let typo = dir.path().join("typo.toml");
    std::fs::write(
        &typo,
        edit(DAM_2D, "kernel_set = \"muller\"", "kernel_set = \"poly7\""),
    )
    .unwrap();
    let error = Scene::from_file(&typo).unwrap_err();
    match &error {
        SceneError::Parse { path, .. } => assert_eq!(path, &typo),
        other => panic!("expected Parse, got {other:?}"),
    }
    assert_mentions(
        &error.to_string(),
        &[
            &typo.display().to_string(),
            "kernel_set",
            "poly7",
            "wendland-c2",
        ],
    );
    // a missing file names the file
    let missing = dir.path().join("missing.toml");
    let error = Scene::from_file(&missing).unwrap_err();
    assert!(
        matches!(&error, SceneError::Read { path, .. } if path == &missing),
        "{error:?}"
    );
    assert_mentions(
        &error.to_string(),
        &["cannot read scene file", &missing.display().to_string()],
    );
}

/// A wrong type inside `[geometry]` named only the table (`invalid type: map, expected f64`
/// at the `[geometry]` line) in 25 of 102 cases: now every field of every kind is named.
#[test]
fn a_wrong_type_in_the_geometry_names_the_field() {
    let kinds: [(&str, &str, &[&str]); 3] = [
        (
            DAM_2D,
            "kind = \"dam-break\"",
            &["fluid", "tank", "wall_layers"],
        ),
        (
            COLUMN_2D,
            "kind = \"column\"",
            &["width", "height", "tank_height", "wall_layers"],
        ),
        (
            BLOB_3D,
            "kind = \"blob\"",
            &["radius", "spin", "random_velocity", "seed"],
        ),
    ];
    for (base, kind_line, fields) in kinds {
        for field in fields {
            // Replace the field if the base has it, else add it after the kind.
            let without: String = base
                .lines()
                .filter(|line| !line.starts_with(&format!("{field} =")))
                .collect::<Vec<_>>()
                .join("\n");
            for bad in ["{ a = 1 }", "\"text\"", "[[1.0]]"] {
                let text = edit(
                    &without,
                    kind_line,
                    &format!("{kind_line}\n{field} = {bad}"),
                );
                let (error, message) = rejected(&text);
                assert!(matches!(error, SceneError::Parse { .. }), "{error:?}");
                assert_mentions(&message, &[&format!("geometry.{field}: invalid type")]);
            }
        }
        accepted(base);
    }
    // an unknown or missing kind lists the kinds
    let (_, message) = rejected(&edit(DAM_2D, "kind = \"dam-break\"", "kind = \"dam\""));
    assert_mentions(
        &message,
        &[
            "geometry.kind = \"dam\"",
            "\"column\", \"dam-break\" or \"blob\"",
        ],
    );
    let (_, message) = rejected(&edit(DAM_2D, "kind = \"dam-break\"", ""));
    assert_mentions(&message, &["geometry needs a kind"]);
    let (_, message) = rejected(&with_geometry(DAM_2D, "radius = 0.1"));
    assert_mentions(&message, &["unknown field `radius`"]);
}

/// toml says only "duplicate key" and shows the line.
#[test]
fn a_duplicated_key_is_named() {
    let (_, message) = rejected(&edit(DAM_2D, "h = 0.04", "h = 0.04\nh = 0.05"));
    assert_mentions(&message, &["duplicate key `h`", "give each key once"]);
    let (_, message) = rejected(&with_geometry(DAM_2D, "fluid = [0.1, 0.1]"));
    assert_mentions(&message, &["duplicate key `fluid`"]);
}

/// `h = 1e300` was reported as `invalid mass: mass = NaN`, a value derived from it.
#[test]
fn an_out_of_range_h_is_reported_as_h() {
    for h in ["1e300", "1e-300", "2e12"] {
        let (error, message) = rejected(&edit(DAM_2D, "h = 0.04", &format!("h = {h}")));
        assert!(
            matches!(
                error,
                SceneError::Param(ParamError::SupportOutOfRange { .. })
            ),
            "h = {h}: {error:?}"
        );
        assert_mentions(&message, &["h = ", "1e-12 m to 1e12 m"]);
        assert!(!message.contains("mass"), "{message}");
    }
    // control: small and large scenes within the range, at their own spacing
    let scaled = |h: f64| {
        let text = edit(DAM_2D, "h = 0.04", &format!("h = {h:?}"));
        let text = edit(&text, "spacing = 0.02", &format!("spacing = {:?}", h / 2.0));
        let text = edit(
            &text,
            "fluid = [0.2, 0.2]",
            &format!("fluid = [{0:?}, {0:?}]", 5.0 * h),
        );
        let text = edit(
            &text,
            "tank = [0.4, 0.3]",
            &format!("tank = [{:?}, {:?}]", 10.0 * h, 7.5 * h),
        );
        // ten CFL steps at rest, 0.2 h / c each; no gravity (at 1e9 m it would outrun c)
        let text = edit(
            &text,
            "end_time = 0.05",
            &format!("end_time = {:?}", 0.1 * h),
        );
        let text = edit(&text, "gravity = 9.81", "gravity = 0.0");
        edit(
            &text,
            "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
            &format!("time_step = {{ kind = \"adaptive\", max_dt = {h:?} }}"),
        )
    };
    // ... and they run: the ends of the range stay finite through ten steps
    for h in [1e-9, 1e9] {
        let scene = accepted(&scaled(h));
        let mut particles = scene.build::<DVec2>().unwrap();
        let mut solver = sph_core::Solver::<DVec2>::new(&scene.params).unwrap();
        for _ in 0..10 {
            solver
                .step(&mut particles, &scene.params)
                .unwrap_or_else(|e| panic!("h = {h}: {e}"));
        }
    }
}

/// A 1 MB string value gave a 3 MB error message.
#[test]
fn a_huge_quoted_value_is_cut_in_the_message() {
    let long = "x".repeat(1_000_000);
    let text = edit(
        DAM_2D,
        "kernel_set = \"muller\"",
        &format!("kernel_set = \"{long}\""),
    );
    let (_, message) = rejected(&text);
    assert!(message.len() < 2000, "{} bytes", message.len());
    assert_mentions(&message, &["kernel_set", "more characters)"]);
    // control: a short wrong value is quoted whole
    let (_, message) = rejected(&edit(
        DAM_2D,
        "kernel_set = \"muller\"",
        "kernel_set = \"mul\"",
    ));
    assert_mentions(&message, &["`mul`"]);
    assert!(!message.contains("more characters"), "{message}");
}

/// `reflecting_box.max = [5.0, 5.0, 5.0, "junk?"]` and a 100-entry `min` loaded (serde's
/// arrays ignore entries past the third).
#[test]
fn reflecting_box_corners_have_exactly_three_entries() {
    let with_box = |min: &str, max: &str| {
        with_param(
            DAM_2D,
            &format!("reflecting_box = {{ min = {min}, max = {max}, restitution = 0.5 }}"),
        )
    };
    let three = "[0.0, 0.0, 0.0]";
    let hundred = format!("[{}]", vec!["0.0"; 100].join(", "));
    for (min, max, part) in [
        (three, "[5.0, 5.0, 5.0, \"junk?\"]", "invalid type"),
        (
            three,
            "[5.0, 5.0, 5.0, 6.0]",
            "reflecting_box.max has 4 entries",
        ),
        (
            hundred.as_str(),
            "[5.0, 5.0, 5.0]",
            "reflecting_box.min has 100 entries",
        ),
        (three, "[5.0, 5.0]", "reflecting_box.max has 2 entries"),
    ] {
        let (_, message) = rejected(&with_box(min, max));
        assert_mentions(&message, &[part]);
    }
    let scene = accepted(&with_box(three, "[5.0, 5.0, 5.0]"));
    assert_eq!(scene.params.reflecting_box.unwrap().max, [5.0; 3]);
}

/// `frames = 0` silently became 1.
#[test]
fn zero_frames_are_rejected() {
    assert_field_error(&with_top(DAM_2D, "frames = 0"), "frames", "use at least 1");
    assert_eq!(accepted(&with_top(DAM_2D, "frames = 1")).frames, 1);
}

/// A missing `gravity` meant 0 in a scene file while `Params::default()` used 9.81: both are
/// now 9.81, and `gravity = 0.0` turns it off.
#[test]
fn a_missing_gravity_is_standard_gravity_as_in_code() {
    let without: String = DAM_2D
        .lines()
        .filter(|line| !line.starts_with("gravity"))
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(without, DAM_2D, "test bug: the base sets gravity");
    let scene = accepted(&without);
    assert_eq!(scene.params.gravity, sph_core::params::STANDARD_GRAVITY);
    assert_eq!(scene.params.gravity, sph_core::Params::default().gravity);
    assert_eq!(scene.params.gravity, 9.81);
    assert_eq!(
        accepted(&with_param(&without, "gravity = 0.0"))
            .params
            .gravity,
        0.0
    );
}
