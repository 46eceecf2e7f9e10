//! The dam break's tables, plots, animation and summary rows.

use super::experiment::{Comparison, Point, compare};
use super::probes::{ProbeTrace, impact_speed};
use super::{DamBreakCheck, FRONT_END, Run, SECTION, Study, animation, release};
use crate::plot::{Figure, MeasuredFigure, MeasuredPanel, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict};
use serde::Serialize;
use sph_core::PressureForm;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// The times (in T) at which the front is quoted.
const QUOTED_T: [f64; 3] = [1.0, 2.0, 3.0];

/// One row of `dam_break_front.csv`: one sample of one run.
#[derive(Debug, Serialize)]
struct SampleRow {
    case: Study,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    walls: &'static str,
    dim: usize,
    a_over_dx: usize,
    t: f64,
    #[serde(rename = "T")]
    t_scaled: f64,
    #[serde(rename = "Z")]
    z: f64,
    /// The plain maximum x of the fluid over a (spray included).
    z_any: f64,
    tau: f64,
    #[serde(rename = "H")]
    h: f64,
    mean_velocity_x: f64,
    max_speed: f64,
}

/// One row of `dam_break_runs.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    case: Study,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    walls: &'static str,
    dim: usize,
    a_over_dx: usize,
    outcome: &'static str,
    left_tank: bool,
    steps: u64,
    reached_t: f64,
    #[serde(rename = "reached_T")]
    reached_t_scaled: f64,
    front_points: Option<usize>,
    front_rms: Option<f64>,
    front_shift: Option<f64>,
    front_rms_shifted: Option<f64>,
    height_points: Option<usize>,
    height_rms: Option<f64>,
    height_shift: Option<f64>,
    height_rms_shifted: Option<f64>,
    /// Over the points every run reaches (tau <= 2.26).
    height_points_early: Option<usize>,
    height_rms_early: Option<f64>,
    #[serde(rename = "Z_T1")]
    z_t1: Option<f64>,
    #[serde(rename = "Z_T2")]
    z_t2: Option<f64>,
    #[serde(rename = "Z_T3")]
    z_t3: Option<f64>,
    initial_acceleration_over_g: f64,
    failure: String,
}

/// One row of `dam_break_probes.csv`: one probe's sample in one run.
#[derive(Debug, Serialize)]
struct ProbeRow<'a> {
    case: Study,
    a_over_dx: usize,
    dim: usize,
    probe: &'a str,
    y: f64,
    t: f64,
    #[serde(rename = "T")]
    t_scaled: f64,
    pressure: f64,
    pressure_over_rho_g_2a: f64,
    kernel_sum: f64,
    wet: bool,
}

/// The measured wall-impact peaks of dam-break experiments, in `rho g H` (H = 2a): of order
/// 1 to 3 (Zhou et al. 1999; Lobovsky et al. 2014).
const MEASURED_PEAKS: (f64, f64) = (1.0, 3.0);

/// Writes the tables, the plots, the animation and the summary rows.
pub fn write_dam_break_report(
    report: &Report,
    check: &DamBreakCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv("dam_break_front.csv", sample_rows(check))?,
        report.write_csv(
            "dam_break_runs.csv",
            check.runs.iter().map(|r| run_row(check, r)),
        )?,
    ];
    files.extend(report.save_figure("dam_break_front", &resolution_figure(check))?);
    if check.runs.iter().any(|r| !r.probes.is_empty()) {
        files.push(report.write_csv("dam_break_probes.csv", probe_rows(check))?);
        files.extend(report.save_figure("dam_break_probes", &probe_figure(check))?);
    }
    let sweep = check.sweep();
    if !sweep.is_empty() {
        files.extend(report.save_figure(
            "dam_break_front_configurations",
            &sweep_figure(check, &sweep, Quantity::Front),
        )?);
        files.extend(report.save_figure(
            "dam_break_height_configurations",
            &sweep_figure(check, &sweep, Quantity::Height),
        )?);
    }
    if let Some(run) = check.runs.iter().find(|r| !r.frames.is_empty()) {
        let path = report.plots().join("dam_break.gif");
        files.push(animation::write_animation(run, &path)?);
    }
    files.push(report.update_summary(SECTION, &summary_rows(check))?);
    Ok(files)
}

/// The run's front against Table 2, over the points before the far wall (Z < 4); only for
/// a sound run ([`Run::is_sound`]): a run that blew up or lost fluid through the wall is
/// reported as such, not fitted (one parameter fitted to the first point or two of a run
/// that stopped early would match them exactly).
pub fn front_comparison(check: &DamBreakCheck, run: &Run) -> Option<Comparison> {
    let cap = run.scales.tank / run.scales.width;
    run.is_sound()
        .then(|| compare(&run.front_curve(), &check.experiment.front, cap))
        .flatten()
}

/// The run's height against Table 6 up to `tau_end`, for a sound run.
pub fn height_comparison(check: &DamBreakCheck, run: &Run, tau_end: f64) -> Option<Comparison> {
    let curve: Vec<(f64, f64)> = run
        .height_curve()
        .into_iter()
        .take_while(|&(tau, _)| tau <= tau_end)
        .collect();
    run.is_sound()
        .then(|| compare(&curve, &check.experiment.height, f64::INFINITY))
        .flatten()
}

/// The end in tau of the runs that stop at [`FRONT_END`]: the height range every run
/// covers, over which resolutions and configurations compare.
fn common_tau_end() -> f64 {
    FRONT_END / std::f64::consts::SQRT_2
}

fn sample_rows(check: &DamBreakCheck) -> Vec<SampleRow> {
    let mut rows = Vec::new();
    for run in &check.runs {
        let (c, s) = (&run.case.configuration, run.scales);
        rows.extend(run.samples.iter().map(|x| SampleRow {
            case: run.case.study,
            kernel_set: c.kernel_set_name(),
            form: c.form_name(),
            eos: c.eos_name(),
            walls: c.walls.as_str(),
            dim: run.case.dim,
            a_over_dx: run.case.a_over_dx,
            t: x.time,
            t_scaled: x.time * s.t_rate(),
            z: x.surface.front / s.width,
            z_any: x.surface.front_any / s.width,
            tau: x.time * s.tau_rate(),
            h: x.surface.height / s.height,
            mean_velocity_x: x.mean_velocity_x,
            max_speed: x.max_speed,
        }));
    }
    rows
}

fn probe_rows(check: &DamBreakCheck) -> Vec<ProbeRow<'_>> {
    let mut rows = Vec::new();
    for run in &check.runs {
        let s = run.scales;
        for trace in &run.probes {
            rows.extend(trace.readings.iter().map(|r| ProbeRow {
                case: run.case.study,
                a_over_dx: run.case.a_over_dx,
                dim: run.case.dim,
                probe: &trace.name,
                y: trace.y,
                t: r.time,
                t_scaled: r.time * s.t_rate(),
                pressure: r.pressure,
                pressure_over_rho_g_2a: r.pressure / s.pressure(),
                kernel_sum: r.kernel_sum,
                wet: r.wet,
            }));
        }
    }
    rows
}

fn run_row(check: &DamBreakCheck, run: &Run) -> RunRow {
    let c = &run.case.configuration;
    let front = front_comparison(check, run);
    let height = height_comparison(check, run, f64::INFINITY);
    let early = height_comparison(check, run, common_tau_end());
    let reached = run.samples.last().map_or(0.0, |s| s.time);
    RunRow {
        case: run.case.study,
        kernel_set: c.kernel_set_name(),
        form: c.form_name(),
        eos: c.eos_name(),
        walls: c.walls.as_str(),
        dim: run.case.dim,
        a_over_dx: run.case.a_over_dx,
        outcome: if run.failure.is_none() {
            "completed"
        } else {
            "blew up"
        },
        left_tank: run.left_tank(),
        steps: run.steps,
        reached_t: reached,
        reached_t_scaled: reached * run.scales.t_rate(),
        front_points: front.map(|f| f.points),
        front_rms: front.map(|f| f.rms),
        front_shift: front.map(|f| f.shift),
        front_rms_shifted: front.map(|f| f.rms_shifted),
        height_points: height.map(|f| f.points),
        height_rms: height.map(|f| f.rms),
        height_shift: height.map(|f| f.shift),
        height_rms_shifted: height.map(|f| f.rms_shifted),
        height_points_early: early.map(|f| f.points),
        height_rms_early: early.map(|f| f.rms),
        z_t1: run.front_at(QUOTED_T[0]),
        z_t2: run.front_at(QUOTED_T[1]),
        z_t3: run.front_at(QUOTED_T[2]),
        initial_acceleration_over_g: release::measured_over_g(run),
        failure: run.failure.clone().unwrap_or_default(),
    }
}

/// The two curves a figure can show.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Quantity {
    Front,
    Height,
}

impl Quantity {
    /// The run's curve, the front's up to a little past [`FRONT_END`] (after it the front
    /// stands at the far wall).
    fn curve(self, run: &Run) -> Vec<(f64, f64)> {
        match self {
            Quantity::Front => run
                .front_curve()
                .into_iter()
                .take_while(|&(t, _)| t <= FRONT_END + 0.3)
                .collect(),
            Quantity::Height => run.height_curve(),
        }
    }

    fn measured(self, check: &DamBreakCheck) -> Vec<(f64, f64)> {
        let points: &[Point] = match self {
            Quantity::Front => &check.experiment.front,
            Quantity::Height => &check.experiment.height,
        };
        points.iter().map(|p| (p.time, p.value)).collect()
    }

    fn panel(self, title: String, series: Vec<Series>, check: &DamBreakCheck) -> MeasuredPanel {
        let (x_label, y_label, y_range) = match self {
            Quantity::Front => ("T = t sqrt(2 g / a)", "Z = x_front / a", 1.0..4.2),
            Quantity::Height => ("tau = t sqrt(g / a)", "H = height / (2a)", 0.0..1.05),
        };
        MeasuredPanel {
            panel: Panel {
                title,
                x_label: x_label.into(),
                y_label: y_label.into(),
                series,
                y_range: Some(y_range),
                ..Panel::default()
            },
            measured: self.measured(check),
            measured_label: "Martin & Moyce 1952".into(),
            legend_left: self == Quantity::Front,
        }
    }
}

fn resolution_figure(check: &DamBreakCheck) -> MeasuredFigure {
    let runs: Vec<&Run> = check
        .runs
        .iter()
        .filter(|r| r.case.study != Study::Configurations)
        .filter(|r| r.case.configuration == super::Configuration::example())
        .collect();
    let series = |quantity: Quantity| {
        runs.iter()
            .enumerate()
            .map(|(colour, run)| Series {
                label: format!("{}D, a/dx = {}", run.case.dim, run.case.a_over_dx),
                points: quantity.curve(run),
                colour,
            })
            .collect()
    };
    let label = super::Configuration::example().label();
    MeasuredFigure {
        title: format!("Dam break (n^2 = 2), {label}: resolutions against the experiment"),
        panels: vec![
            Quantity::Front.panel("Surge front".into(), series(Quantity::Front), check),
            Quantity::Height.panel(
                "Residual column at the back wall".into(),
                series(Quantity::Height),
                check,
            ),
        ],
        columns: 2,
    }
}

/// `p / (rho0 g 2a)` against T, one panel per probe (in the first sampled run's order),
/// every sampled run as a line.
fn probe_figure(check: &DamBreakCheck) -> Figure {
    let sampled: Vec<&Run> = check.runs.iter().filter(|r| !r.probes.is_empty()).collect();
    let panels = sampled[0]
        .probes
        .iter()
        .map(|probe| {
            let series = sampled
                .iter()
                .enumerate()
                .filter_map(|(colour, run)| {
                    let trace = run.probes.iter().find(|t| t.name == probe.name)?;
                    let s = run.scales;
                    Some(Series {
                        label: format!("{}D, a/dx = {}", run.case.dim, run.case.a_over_dx),
                        points: trace
                            .readings
                            .iter()
                            .map(|r| (r.time * s.t_rate(), r.pressure / s.pressure()))
                            .collect(),
                        colour,
                    })
                })
                .collect();
            Panel {
                title: format!(
                    "far wall, y = {} m (y / 2a = {:.3})",
                    probe.y,
                    probe.y / sampled[0].scales.height
                ),
                x_label: "T = t sqrt(2 g / a)".into(),
                y_label: "p / (rho0 g 2a)".into(),
                series,
                reference: Some((1.0, "rho0 g 2a".into())),
                ..Panel::default()
            }
        })
        .collect();
    Figure {
        title: format!(
            "Dam break, {}: far-wall pressure probes (unsmoothed, every {} ms)",
            super::Configuration::example().label(),
            probe_interval_ms(sampled[0])
        ),
        panels,
        columns: 2,
    }
}

fn sweep_figure(check: &DamBreakCheck, sweep: &[&Run], quantity: Quantity) -> MeasuredFigure {
    let panels = KernelSetName::ALL
        .iter()
        .map(|&set| {
            let series = sweep
                .iter()
                .filter(|r| r.case.configuration.kernel_set == set)
                .enumerate()
                .map(|(colour, run)| {
                    let c = &run.case.configuration;
                    let stopped = match (&run.failure, run.left_tank()) {
                        (Some(_), _) => " (blew up)",
                        (None, true) => " (left the tank)",
                        (None, false) => "",
                    };
                    Series {
                        label: format!("{} / {}{stopped}", c.form_name(), c.eos_name()),
                        points: quantity.curve(run),
                        colour,
                    }
                })
                .collect();
            quantity.panel(set.as_str().into(), series, check)
        })
        .collect();
    let what = match quantity {
        Quantity::Front => "surge front Z(T)",
        Quantity::Height => "column height H(tau)",
    };
    MeasuredFigure {
        title: format!(
            "Dam break at a/dx = {}: {what} for every form and equation of state",
            check.config.sweep_resolution
        ),
        panels,
        columns: 2,
    }
}

fn percent(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{:.1} %", 100.0 * x))
}

fn quoted_fronts(run: &Run) -> String {
    QUOTED_T
        .iter()
        .map(|&t| run.front_at(t).map_or("-".into(), |z| format!("{z:.2}")))
        .collect::<Vec<_>>()
        .join(", ")
}

fn outcome(run: &Run) -> String {
    let reached = run
        .samples
        .last()
        .map_or(0.0, |s| s.time * run.scales.t_rate());
    match &run.failure {
        None if run.left_tank() => format!(
            "**fluid left the tank** through the far wall (not caught by the blow-up limits; {} steps)",
            run.steps
        ),
        None => format!("completed ({} steps)", run.steps),
        Some(_) => format!("blew up at T = {reached:.2} (step {})", run.steps + 1),
    }
}

fn comparison_text(
    front: Option<Comparison>,
    height: Option<Comparison>,
    early: Option<Comparison>,
) -> String {
    let front = front.map_or("front: no point reached".into(), |f| {
        format!(
            "front RMS vs experiment {} over {} points, {} with a time shift of {:+.3} in T",
            percent(Some(f.rms)),
            f.points,
            percent(Some(f.rms_shifted)),
            f.shift
        )
    });
    let height = height.map_or("height: no point reached".into(), |h| {
        format!(
            "height RMS {} over {} points ({} shifted by {:+.3} in tau)",
            percent(Some(h.rms)),
            h.points,
            percent(Some(h.rms_shifted)),
            h.shift
        )
    });
    let early = early.map_or(String::new(), |h| {
        format!(
            ", {} over the {} points with tau <= {:.2} that every run reaches",
            percent(Some(h.rms)),
            h.points,
            common_tau_end()
        )
    });
    format!("{front}; {height}{early}")
}

fn summary_rows(check: &DamBreakCheck) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = check
        .runs
        .iter()
        .filter(|r| r.case.study != Study::Configurations)
        .map(|run| example_row(check, run))
        .collect();
    rows.extend(probe_summary_rows(check));
    rows.extend(convergence_row(check));
    rows.extend(release_row(check));
    let sweep = check.sweep();
    rows.extend(
        KernelSetName::ALL
            .iter()
            .filter_map(|&set| kernel_set_row(check, &sweep, set)),
    );
    rows
}

fn example_row(check: &DamBreakCheck, run: &Run) -> SummaryRow {
    SummaryRow::new(
        SECTION,
        format!(
            "dam break {}D, a/dx = {}, {}",
            run.case.dim,
            run.case.a_over_dx,
            run.case.configuration.label()
        ),
        format!(
            "{}; front Z at T = 1, 2, 3: {}; {}",
            outcome(run),
            quoted_fronts(run),
            comparison_text(
                front_comparison(check, run),
                height_comparison(check, run, f64::INFINITY),
                height_comparison(check, run, common_tau_end())
            )
        ),
        "Martin & Moyce (1952) n^2 = 2, Tables 2 and 6 (front: points with Z < 4; RMS of the relative difference; the shift minimises it)".into(),
        Verdict::Finding,
    )
}

/// One row per probe of the example at [`DamBreakConfig::probe_resolution`]: when it first
/// got wet and its peak pressure over `rho0 g 2a`, against the measured impact peaks and the
/// acoustic scale `rho0 c U`.
///
/// [`DamBreakConfig::probe_resolution`]: super::DamBreakConfig::probe_resolution
fn probe_summary_rows(check: &DamBreakCheck) -> Vec<SummaryRow> {
    let Some(run) = check.example_at(check.config.probe_resolution) else {
        return Vec::new();
    };
    run.probes
        .iter()
        .map(|trace| {
            SummaryRow::new(
                SECTION,
                format!(
                    "dam break probe {} (y = {} m, y / 2a = {:.3}), a/dx = {}",
                    trace.name,
                    trace.y,
                    trace.y / run.scales.height,
                    run.case.a_over_dx
                ),
                probe_text(run, trace),
                format!(
                    "wall-impact peaks measured in dam breaks are of order {}-{} rho g H, H = 2a \
                     (Zhou et al. 1999, Lobovsky et al. 2014); a WCSPH acoustic spike would be \
                     of order rho0 c U, U the surge front's speed at the wall; sampled every {} \
                     ms, unsmoothed",
                    MEASURED_PEAKS.0,
                    MEASURED_PEAKS.1,
                    probe_interval_ms(run)
                ),
                Verdict::Finding,
            )
        })
        .collect()
}

/// The probe's first wet time and peak, with the acoustic scale of the impact.
fn probe_text(run: &Run, trace: &ProbeTrace) -> String {
    let s = run.scales;
    let (Some(wet), Some(peak)) = (trace.first_wet(), trace.peak()) else {
        let reached = run.samples.last().map_or(0.0, |x| x.time * s.t_rate());
        return format!("**never wet** up to T = {reached:.2}: no peak measured");
    };
    let ratio = peak.pressure / s.pressure();
    let speed = impact_speed(run, run.case.scene().params.h);
    let acoustic = speed.map(|u| s.sound_speed * u / (s.gravity * s.height));
    let order = if ratio > MEASURED_PEAKS.1 {
        let share = acoustic.map_or("-".into(), |c| format!("{:.2}", ratio / c));
        format!("**above the measured order**, {share} of the acoustic scale")
    } else if ratio < MEASURED_PEAKS.0 {
        "**below the measured order**".to_owned()
    } else {
        "within the measured order".to_owned()
    };
    let scale = match (speed, acoustic) {
        (Some(u), Some(c)) => format!("acoustic scale c U / (g 2a) = {c:.1} with U = {u:.2} m/s"),
        _ => "the front never reached the wall: no acoustic scale".to_owned(),
    };
    format!(
        "first wet at T = {:.3}; peak p / (rho0 g 2a) = {ratio:.2} at T = {:.3}: {order} \
         ({scale})",
        wet.time * s.t_rate(),
        peak.time * s.t_rate()
    )
}

/// The run's probe interval in ms.
fn probe_interval_ms(run: &Run) -> f64 {
    1e3 * run.case.scene().probe_sampling_interval()
}

/// The change of Z at T = 1, 2, 3 between successive resolutions of the example.
fn convergence_row(check: &DamBreakCheck) -> Option<SummaryRow> {
    let runs: Vec<&Run> = check
        .config
        .resolutions
        .iter()
        .filter_map(|&n| check.example_at(n))
        .collect();
    if runs.len() < 3 {
        return None;
    }
    let change = |a: &Run, b: &Run| -> Option<f64> {
        QUOTED_T
            .iter()
            .map(|&t| Some((b.front_at(t)? - a.front_at(t)?).abs()))
            .try_fold(0.0_f64, |m, d| Some(m.max(d?)))
    };
    let changes: Vec<Option<f64>> = runs.windows(2).map(|w| change(w[0], w[1])).collect();
    let text = runs
        .windows(2)
        .zip(&changes)
        .map(|(w, d)| {
            format!(
                "a/dx {} -> {}: {}",
                w[0].case.a_over_dx,
                w[1].case.a_over_dx,
                d.map_or("-".into(), |d| format!("{d:.3}"))
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let shrinking = changes
        .windows(2)
        .all(|w| matches!((w[0], w[1]), (Some(a), Some(b)) if b < a));
    Some(SummaryRow::new(
        SECTION,
        "dam break convergence with resolution (example configuration)".into(),
        format!(
            "largest change of Z at T = 1, 2, 3 between resolutions: {text}: {}",
            if shrinking {
                "shrinking"
            } else {
                "**not shrinking**"
            }
        ),
        "converging if each refinement changes the front less than the one before".into(),
        Verdict::Finding,
    ))
}

/// The centre of mass's early acceleration against the potential-flow value.
fn release_row(check: &DamBreakCheck) -> Option<SummaryRow> {
    let run = check
        .config
        .resolutions
        .iter()
        .rev()
        .find_map(|&n| check.example_at(n))?;
    let s = run.scales;
    let expected = release::initial_acceleration_over_g(s.width, s.height);
    let measured = release::measured_over_g(run);
    Some(SummaryRow::new(
        SECTION,
        format!(
            "dam break initial acceleration of the centre of mass (a/dx = {})",
            run.case.a_over_dx
        ),
        format!(
            "a_x / g = {measured:.3} (mean over {}), potential flow {expected:.4} (ratio {:.2}); \
             the hydrostatic wall force would give {:.2}",
            release::WINDOW_TEXT,
            measured / expected,
            s.height / (2.0 * s.width)
        ),
        "potential-flow pressure at t = 0+ (lap p = 0, p = 0 on the free surfaces): the wall's force over the fluid's mass".into(),
        Verdict::Finding,
    ))
}

/// One kernel set's runs in the sweep: how many completed, and their RMS against the
/// experiment.
fn kernel_set_row(check: &DamBreakCheck, sweep: &[&Run], set: KernelSetName) -> Option<SummaryRow> {
    let runs: Vec<&Run> = sweep
        .iter()
        .copied()
        .filter(|r| r.case.configuration.kernel_set == set)
        .collect();
    if runs.is_empty() {
        return None;
    }
    let completed: Vec<&Run> = runs.iter().copied().filter(|r| r.is_sound()).collect();
    let blown: Vec<String> = runs
        .iter()
        .filter(|r| !r.is_sound())
        .map(|r| {
            let c = &r.case.configuration;
            let reached = r.samples.last().map_or(0.0, |s| s.time * r.scales.t_rate());
            let what = if r.failure.is_some() {
                format!("blew up at T = {reached:.2}")
            } else {
                "fluid left the tank".to_owned()
            };
            format!("{}/{} {what}", short_form(c.form), c.eos_name())
        })
        .collect();
    let per_run: Vec<String> = completed
        .iter()
        .map(|r| {
            let c = &r.case.configuration;
            let f = front_comparison(check, r);
            format!(
                "{}/{}: Z = {} (RMS {}, {} shifted {:+.2})",
                short_form(c.form),
                c.eos_name(),
                quoted_fronts(r),
                percent(f.map(|f| f.rms)),
                percent(f.map(|f| f.rms_shifted)),
                f.map_or(f64::NAN, |f| f.shift)
            )
        })
        .collect();
    Some(SummaryRow::new(
        SECTION,
        format!(
            "dam break a/dx = {}, kernel set {}",
            check.config.sweep_resolution,
            set.as_str()
        ),
        format!(
            "completed {}/{} to T = {FRONT_END} with the fluid in the tank; failed: {}; front at T = 1, 2, 3 and RMS vs experiment: {}",
            completed.len(),
            runs.len(),
            if blown.is_empty() {
                "none".into()
            } else {
                blown.join(", ")
            },
            per_run.join("; ")
        ),
        "Martin & Moyce (1952) Table 2 (points with Z < 4)".into(),
        Verdict::Finding,
    ))
}

fn short_form(form: PressureForm) -> &'static str {
    match form {
        PressureForm::DensityWeighted => "A",
        PressureForm::MeanPressure => "B",
        PressureForm::PressureSum => "B-sum",
        PressureForm::NonConservative => "control",
    }
}
