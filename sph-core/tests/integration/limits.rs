//! Scenes too large or too long to run: every reproducer of the reliability report (a panic
//! "capacity overflow", an out-of-memory abort, a hang in validation, a run that would take
//! forever) now gives a typed error that names the estimate and the limit, within a time
//! budget; each with a control that raises the limit (or stays inside it) and is accepted.

use super::scene::{accepted, assert_mentions, edit, rejected};
use sph_core::glam::{DVec2, DVec3};
use sph_core::{ParamError, Scene, SceneError, bytes_per_particle};
use std::time::{Duration, Instant};

/// The reliability report's base scene: a 10 x 20 dam break at dx = 0.04 m, h = 2 dx.
pub(super) const BASE: &str = r#"
dim = 2
spacing = 0.04
end_time = 0.004
[geometry]
kind = "dam-break"
fluid = [0.4, 0.8]
tank = [1.6, 1.0]
[params]
h = 0.08
rho0 = 1000.0
sound_speed = 40.0
kernel_set = "muller"
time_step = { kind = "adaptive", max_dt = 1e-3 }
"#;

/// `BASE` with each `(old line, new lines)` replaced.
fn scene(edits: &[(&str, &str)]) -> String {
    edits
        .iter()
        .fold(BASE.to_owned(), |text, (old, new)| edit(&text, old, new))
}

/// `text` with a `[limits]` table holding `line`.
fn with_limit(text: &str, line: &str) -> String {
    format!("{text}\n[limits]\n{line}\n")
}

/// The rejection of `text`, which must come within a second (validation allocates nothing
/// in proportion to the scene and sums over at most 41^D lattice points).
fn rejected_quickly(text: &str) -> (SceneError, String) {
    let start = Instant::now();
    let result = rejected(text);
    let took = start.elapsed();
    assert!(
        took < Duration::from_secs(1),
        "validation took {took:?} (budget 1 s)"
    );
    result
}

/// A `TooManyParticles` error whose estimate is above `at_least` particles.
fn assert_too_many_particles(text: &str, at_least: f64) {
    let (error, message) = rejected_quickly(text);
    match error {
        SceneError::TooManyParticles { estimate, limit } => {
            assert!(
                estimate.particles() >= at_least,
                "estimate {} below {at_least}",
                estimate.particles()
            );
            assert_eq!(limit, 1e7, "the default limit");
        }
        other => panic!("expected TooManyParticles, got {other:?}"),
    }
    assert_mentions(
        &message,
        &["this scene needs about", "limits.max_particles", "B)"],
    );
}

const DAM_GEOMETRY: &str = "kind = \"dam-break\"\nfluid = [0.4, 0.8]\ntank = [1.6, 1.0]";

/// The reproducers of "capacity overflow": a huge blob, column, wall or tank.
#[test]
fn huge_geometries_are_refused_with_their_particle_count() {
    let replace_geometry = |new: &str| {
        let text = BASE.replace(DAM_GEOMETRY, new);
        assert_ne!(text, BASE, "test bug: the geometry was not replaced");
        text
    };
    assert_too_many_particles(&replace_geometry("kind = \"blob\"\nradius = 1e9"), 1e20);
    assert_too_many_particles(
        &replace_geometry("kind = \"column\"\nwidth = [0.4]\nheight = 9223372036854775807"),
        1e20,
    );
    assert_too_many_particles(
        &scene(&[(
            "tank = [1.6, 1.0]",
            "tank = [1.6, 1.0]\nwall_layers = 1000000000",
        )]),
        1e18,
    );
    assert_too_many_particles(
        &scene(&[
            ("fluid = [0.4, 0.8]", "fluid = [1e6, 1e6]"),
            ("tank = [1.6, 1.0]", "tank = [1e6, 1e6]"),
        ]),
        6e14,
    );
    // control: the base scene is small
    accepted(BASE);
}

/// The reproducers of the out-of-memory abort: dx = 1e-6 m in 2D and 3D, and dx = 1e-4 m
/// in 2D (3.2e7 particles, which took 2.8 GB before any message).
#[test]
fn fine_spacings_are_refused_with_their_memory() {
    let fine = |dx: &str, h: &str| -> Vec<(String, String)> {
        vec![
            ("spacing = 0.04".into(), format!("spacing = {dx}")),
            ("h = 0.08".into(), format!("h = {h}")),
        ]
    };
    let apply = |base: &str, edits: &[(String, String)]| {
        edits
            .iter()
            .fold(base.to_owned(), |text, (old, new)| edit(&text, old, new))
    };
    assert_too_many_particles(&apply(BASE, &fine("1e-6", "2e-6")), 3e11);
    let base_3d = scene(&[
        ("dim = 2", "dim = 3"),
        ("fluid = [0.4, 0.8]", "fluid = [0.4, 0.8, 0.4]"),
        ("tank = [1.6, 1.0]", "tank = [1.6, 1.0, 0.4]"),
    ]);
    assert_too_many_particles(&apply(&base_3d, &fine("1e-6", "2e-6")), 1e17);
    let at_1e4 = apply(BASE, &fine("1e-4", "2e-4"));
    let (error, message) = rejected_quickly(&at_1e4);
    let SceneError::TooManyParticles { estimate, .. } = error else {
        panic!("expected TooManyParticles: {message}")
    };
    // 100 x 200 times the base's 10 x 20 fluid, exactly (blocks are counted, not estimated).
    assert_eq!(estimate.fluid_particles, 4000.0 * 8000.0, "{message}");
    assert_eq!(
        estimate.memory_bytes,
        estimate.particles() * bytes_per_particle(2) as f64
    );
    assert_mentions(&message, &["3.207e7 particles", "11.5 GB"]);
    // control: raising the limits opts in (validation only; nothing is built). Its 51
    // default frames of 3.2e7 particles are 1.5e11 bytes, so the output limit is raised too.
    accepted(&with_limit(
        &at_1e4,
        "max_particles = 4e7\nmax_output_bytes = 2e11",
    ));
}

/// The reproducer of the hang: `h = 1e6` summed (2 ceil(h/dx) + 1)^2 = 2.5e15 lattice points.
#[test]
fn a_huge_support_radius_is_refused_quickly_with_the_bound() {
    for h in ["1e6", "0.8000001"] {
        let ratio = h.parse::<f64>().unwrap() / 0.04;
        let (error, message) = rejected_quickly(&scene(&[("h = 0.08", &format!("h = {h}"))]));
        match error {
            SceneError::Param(ParamError::SupportAboveSpacing { ratio: r, .. }) => {
                assert!(
                    (r - ratio).abs() < 1e-9 * ratio,
                    "ratio {r}, expected {ratio}"
                )
            }
            other => panic!("h = {h}: expected SupportAboveSpacing, got {other:?}"),
        }
        let shown = format!("h = {:?}", h.parse::<f64>().unwrap());
        assert_mentions(&message, &[&shown, "use h <= 20 dx", "neighbours"]);
    }
    // control: 20 dx itself is within the bound (and then the neighbour limit speaks)
    let (error, _) = rejected_quickly(&scene(&[("h = 0.08", "h = 0.8")]));
    assert!(
        matches!(error, SceneError::TooManyNeighbours { .. }),
        "{error:?}"
    );
    accepted(&with_limit(
        &scene(&[("h = 0.08", "h = 0.8")]),
        "max_neighbours = 1300",
    ));
}

/// h = 50 dx in 3D was accepted (50 wall layers, all pairs in the first pass); 10 dx in 3D
/// (4189 neighbours) is within the h/dx bound but above the neighbour limit.
#[test]
fn too_many_neighbours_are_refused_unless_the_scene_opts_in() {
    let base_3d = scene(&[
        ("dim = 2", "dim = 3"),
        ("fluid = [0.4, 0.8]", "fluid = [0.4, 0.8, 0.4]"),
        ("tank = [1.6, 1.0]", "tank = [1.6, 1.0, 0.4]"),
    ]);
    let (error, message) = rejected_quickly(&edit(&base_3d, "h = 0.08", "h = 2.0"));
    assert!(
        matches!(
            error,
            SceneError::Param(ParamError::SupportAboveSpacing { .. })
        ),
        "h = 50 dx: {error:?}"
    );
    assert_mentions(&message, &["h = 2.0", "use h <= 20 dx"]);
    let ten_dx = edit(&base_3d, "h = 0.08", "h = 0.4");
    let (error, message) = rejected_quickly(&ten_dx);
    match error {
        SceneError::TooManyNeighbours {
            estimate, ratio, ..
        } => {
            let expected = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
            assert!((estimate.neighbours - expected).abs() < 1e-9 * expected);
            assert!((ratio - 10.0).abs() < 1e-12, "h/dx {ratio}");
        }
        other => panic!("expected TooManyNeighbours, got {other:?}"),
    }
    assert_mentions(&message, &["4.189e3 neighbours", "limits.max_neighbours"]);
    // control: the scene opts in
    accepted(&with_limit(&ten_dx, "max_neighbours = 5000"));
}

/// The reproducers of runs that would take forever: a huge sound speed, end time or
/// gravity, and a tiny max_dt.
#[test]
fn runs_of_too_many_steps_are_refused_with_the_estimate() {
    let cases: [(&str, &str, f64); 4] = [
        ("sound_speed = 40.0", "sound_speed = 1e20", 2.5e19),
        ("end_time = 0.004", "end_time = 1e300", 2.5e303),
        (
            "time_step = { kind = \"adaptive\", max_dt = 1e-3 }",
            "time_step = { kind = \"adaptive\", max_dt = 1e-300 }",
            4e297,
        ),
        // the force bound 0.25 sqrt(h/g) = 7.07e-82 s
        (
            "kernel_set = \"muller\"",
            "kernel_set = \"muller\"\ngravity = 1e160",
            5.657e78,
        ),
    ];
    for (old, new, steps) in cases {
        let text = scene(&[(old, new)]);
        let (error, message) = rejected_quickly(&text);
        match error {
            SceneError::TooManySteps { estimate, .. } => assert!(
                (estimate.steps / steps - 1.0).abs() < 0.01,
                "{new}: estimated {} steps, expected about {steps}",
                estimate.steps
            ),
            other => panic!("{new}: expected TooManySteps, got {other:?}"),
        }
        assert_mentions(&message, &["of end_time = ", "limits.max_steps"]);
    }
    // The base scene's estimate: end_time over the CFL bound at rest, 0.2 h / c = 4e-4 s
    // (gravity's force bound 0.25 sqrt(h/g) = 0.0226 s is larger).
    let estimate = accepted(BASE).estimate();
    assert_eq!(estimate.initial_dt, 0.2 * 0.08 / 40.0);
    assert_eq!(estimate.steps, 10.0);
    // control: opting in accepts the huge sound speed (validation only)
    accepted(&with_limit(
        &scene(&[("sound_speed = 40.0", "sound_speed = 1e20")]),
        "max_steps = 1e20",
    ));
}

/// A scene that skips validation and goes straight to `build` is refused there too,
/// before anything is allocated.
#[test]
fn build_validates_before_allocating() {
    let mut scene: Scene = Scene::from_toml_str(BASE).unwrap();
    scene.spacing = 1e-6;
    scene.params.h = 2e-6;
    assert!(matches!(
        scene.build::<DVec2>(),
        Err(SceneError::TooManyParticles { .. })
    ));
    // control: the base builds, with the estimate's exact count
    let base = Scene::from_toml_str(BASE).unwrap();
    let particles = base.build::<DVec2>().unwrap();
    let estimate = base.estimate();
    assert_eq!(particles.fluid_count() as f64, estimate.fluid_particles);
    assert_eq!(particles.len() as f64, estimate.particles());
}

/// The blob's estimate is its ball's volume over dx^D: within a few per cent of the count.
#[test]
fn the_blob_estimate_is_close_to_its_count() {
    for dim in [2, 3] {
        let text = format!(
            "dim = {dim}\nspacing = 0.01\nend_time = 0.01\n[geometry]\nkind = \"blob\"\n\
             radius = 0.2\n[params]\nh = 0.02\nrho0 = 1000.0\nsound_speed = 10.0\n\
             kernel_set = \"cubic\"\ngravity = 0.0\n\
             time_step = {{ kind = \"adaptive\", max_dt = 1e-3 }}\n"
        );
        let scene = accepted(&text);
        let count = match dim {
            2 => scene.build::<DVec2>().unwrap().len(),
            _ => scene.build::<DVec3>().unwrap().len(),
        } as f64;
        let estimate = scene.estimate().particles();
        // The ball's lattice count differs from its volume by the surface layer: O(dx/r),
        // here 1/20; 5 % covers it.
        assert!(
            (estimate / count - 1.0).abs() < 0.05,
            "{dim}D: estimate {estimate}, count {count}"
        );
    }
}
