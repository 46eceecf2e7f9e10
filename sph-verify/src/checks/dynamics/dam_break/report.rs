//! The dam break's tables, plots, animation and summary rows.

use super::experiment::{Comparison, Point, compare};
use super::probes::{ProbeTrace, impact_speed};
use super::{DamBreakCheck, FRONT_END, Run, SECTION, Scales, Study, animation, release};
use crate::checks::impact::metrics::{HISTORY_WINDOW, moving_mean};
use crate::plot::{Figure, MeasuredFigure, MeasuredPanel, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, median};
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
        files.extend(report.save_figure("dam_break_probes", &probe_figure(check, Signal::Raw))?);
        files.extend(report.save_figure(
            "dam_break_probes_smoothed",
            &probe_figure(check, Signal::Smoothed),
        )?);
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

    /// The experiment's points of this curve, for the plot.
    fn experiment_points(self, check: &DamBreakCheck) -> Vec<(f64, f64)> {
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
            measured: self.experiment_points(check),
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

/// How a probe figure shows the signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Signal {
    /// Every sample, as read.
    Raw,
    /// The centred moving mean over [`HISTORY_WINDOW`] (50 ms, the impact check's history
    /// mean), which shows the pressure's level under the impact's spikes.
    Smoothed,
}

/// `p / (rho0 g 2a)` against T, one panel per probe (in the first sampled run's order),
/// every sampled run as a line, raw or smoothed; the reference is the hydrostatic pressure
/// at the probe once the water has settled over the tank's floor
/// ([`Scales::settled_depth`]).
fn probe_figure(check: &DamBreakCheck, signal: Signal) -> Figure {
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
                    Some(Series {
                        label: format!("{}D, a/dx = {}", run.case.dim, run.case.a_over_dx),
                        points: probe_points(run.scales, trace, signal),
                        colour,
                    })
                })
                .collect();
            let scales = sampled[0].scales;
            let settled = (scales.settled_depth() - probe.y).max(0.0) / scales.height;
            Panel {
                title: format!(
                    "far wall, y = {} m (y / 2a = {:.3})",
                    probe.y,
                    probe.y / scales.height
                ),
                x_label: "T = t sqrt(2 g / a)".into(),
                y_label: "p / (rho0 g 2a)".into(),
                series,
                reference: Some((settled, "settled, rho0 g (d - y)".into())),
                ..Panel::default()
            }
        })
        .collect();
    let shown = match signal {
        Signal::Raw => format!("unsmoothed, every {} ms", probe_interval_ms(sampled[0])),
        Signal::Smoothed => format!("{} ms moving mean", HISTORY_WINDOW * 1e3),
    };
    Figure {
        title: format!(
            "Dam break, {}: far-wall pressure probes ({shown})",
            super::Configuration::example().label(),
        ),
        panels,
        columns: 2,
    }
}

/// A probe's readings as (T, p / (rho0 g 2a)), raw or smoothed.
fn probe_points(scales: Scales, trace: &ProbeTrace, signal: Signal) -> Vec<(f64, f64)> {
    let times: Vec<f64> = trace.readings.iter().map(|r| r.time).collect();
    let pressures: Vec<f64> = trace.readings.iter().map(|r| r.pressure).collect();
    let shown = match signal {
        Signal::Raw => pressures,
        Signal::Smoothed => moving_mean(&times, &pressures, HISTORY_WINDOW),
    };
    times
        .iter()
        .zip(shown)
        .map(|(t, p)| (t * scales.t_rate(), p / scales.pressure()))
        .collect()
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

/// `x` as a percentage (NaN for none).
fn percent(x: Option<f64>) -> f64 {
    x.map_or(f64::NAN, |x| 100.0 * x)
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
            "**fluid left the tank** (far wall; not caught by the blow-up limits; {} steps)",
            run.steps
        ),
        None => format!("completed ({} steps)", run.steps),
        Some(_) => format!("blew up at T = {reached:.2} (step {})", run.steps + 1),
    }
}

fn summary_rows(check: &DamBreakCheck) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = check
        .runs
        .iter()
        .filter(|r| r.case.study != Study::Configurations)
        .flat_map(|run| example_rows(check, run))
        .collect();
    rows.extend(probe_summary_rows(check));
    rows.extend(convergence_rows(check));
    rows.extend(release_row(check));
    let sweep = check.sweep();
    rows.extend(
        KernelSetName::ALL
            .iter()
            .flat_map(|&set| kernel_set_rows(check, &sweep, set)),
    );
    rows
}

/// A run of the example, at a resolution or in 3D: its front's RMS against Table 2 and its
/// column height's against Table 6 (NaN for a run that stopped or lost fluid: it is not
/// fitted).
fn example_rows(check: &DamBreakCheck, run: &Run) -> [SummaryRow; 2] {
    let name = format!(
        "dam break {}D, a/dx = {}, {}",
        run.case.dim,
        run.case.a_over_dx,
        run.case.configuration.label()
    );
    let front = front_comparison(check, run);
    let height = height_comparison(check, run, f64::INFINITY);
    let early = height_comparison(check, run, common_tau_end());
    let not_fitted = "not fitted: the run stopped or lost fluid";
    let front_text = front.map_or("not fitted".to_owned(), |f| {
        format!(
            "{:.1} % with a time shift of {:+.3} in T; over {} points",
            100.0 * f.rms_shifted,
            f.shift,
            f.points
        )
    });
    let height_text = height.map_or(not_fitted.to_owned(), |h| {
        let early = early.map_or(String::new(), |e| {
            format!(
                "; {:.1} % over the {} points with tau <= {:.2} that every run reaches",
                100.0 * e.rms,
                e.points,
                common_tau_end()
            )
        });
        format!(
            "over {} points; {:.1} % shifted by {:+.3} in tau{early}",
            h.points,
            100.0 * h.rms_shifted,
            h.shift
        )
    });
    [
        SummaryRow::finding(
            SECTION,
            format!("{name}: front RMS against Martin & Moyce (1952) Table 2 (Z < 4)"),
            percent(front.map(|f| f.rms)),
            "%",
            format!(
                "{}; Z at T = 1, 2, 3: {}; {front_text}",
                outcome(run),
                quoted_fronts(run)
            ),
        ),
        SummaryRow::finding(
            SECTION,
            format!("{name}: column height RMS against Martin & Moyce (1952) Table 6"),
            percent(height.map(|h| h.rms)),
            "%",
            height_text,
        ),
    ]
}

/// One row per probe of the example at [`DamBreakConfig::probe_resolution`]: its peak
/// pressure over `rho0 g 2a` (NaN if it never got wet), when it first got wet, and the peak
/// against the measured impact peaks ([`MEASURED_PEAKS`]) and the acoustic scale `rho0 c U`.
///
/// [`DamBreakConfig::probe_resolution`]: super::DamBreakConfig::probe_resolution
fn probe_summary_rows(check: &DamBreakCheck) -> Vec<SummaryRow> {
    let Some(run) = check.example_at(check.config.probe_resolution) else {
        return Vec::new();
    };
    run.probes
        .iter()
        .map(|trace| {
            let s = run.scales;
            let peak = trace.first_wet().and(trace.peak());
            SummaryRow::finding(
                SECTION,
                format!(
                    "dam break probe {} (y = {} m, y / 2a = {:.3}), a/dx = {}: peak pressure",
                    trace.name,
                    trace.y,
                    trace.y / s.height,
                    run.case.a_over_dx
                ),
                peak.map_or(f64::NAN, |p| p.pressure / s.pressure()),
                "rho0 g 2a",
                probe_text(run, trace),
            )
        })
        .collect()
}

/// The probe's first wet time and peak time, the peak against the measured order, and the
/// acoustic scale of the impact.
fn probe_text(run: &Run, trace: &ProbeTrace) -> String {
    let s = run.scales;
    let (Some(wet), Some(peak)) = (trace.first_wet(), trace.peak()) else {
        let reached = run.samples.last().map_or(0.0, |x| x.time * s.t_rate());
        return format!("**never wet** up to T = {reached:.2}: no peak measured");
    };
    let ratio = peak.pressure / s.pressure();
    let speed = impact_speed(run, run.case.scene().params.h);
    let acoustic = speed.map(|u| s.sound_speed * u / (s.gravity * s.height));
    let (low, high) = MEASURED_PEAKS;
    let order = if ratio > high {
        format!("**above** the measured {low}-{high} rho g H")
    } else if ratio < low {
        format!("**below** the measured {low}-{high} rho g H")
    } else {
        format!("within the measured {low}-{high} rho g H")
    };
    let scale = match (speed, acoustic) {
        (Some(u), Some(c)) => format!(
            "{:.2} of the acoustic scale c U / (g 2a) = {c:.1} (U = {u:.2} m/s)",
            ratio / c
        ),
        _ => "the front never reached the wall: no acoustic scale".to_owned(),
    };
    format!(
        "first wet at T = {:.3}, peak at T = {:.3}: {order}; {scale}",
        wet.time * s.t_rate(),
        peak.time * s.t_rate()
    )
}

/// The run's probe interval in ms.
fn probe_interval_ms(run: &Run) -> f64 {
    1e3 * run.case.scene().probe_sampling_interval()
}

/// The largest change of Z at T = 1, 2, 3 between successive resolutions of the example, a
/// row per refinement (NaN where a run did not reach T = 3); converging if each refinement
/// changes the front less than the one before.
fn convergence_rows(check: &DamBreakCheck) -> Vec<SummaryRow> {
    let runs: Vec<&Run> = check
        .config
        .resolutions
        .iter()
        .filter_map(|&n| check.example_at(n))
        .collect();
    if runs.len() < 3 {
        return Vec::new();
    }
    let change = |a: &Run, b: &Run| -> Option<f64> {
        QUOTED_T
            .iter()
            .map(|&t| Some((b.front_at(t)? - a.front_at(t)?).abs()))
            .try_fold(0.0_f64, |m, d| Some(m.max(d?)))
    };
    let changes: Vec<Option<f64>> = runs.windows(2).map(|w| change(w[0], w[1])).collect();
    runs.windows(2)
        .zip(&changes)
        .enumerate()
        .map(|(k, (w, &d))| {
            let text = match k.checked_sub(1).map(|j| changes[j]) {
                None => "converging if each refinement changes the front less than the one \
                         before"
                    .to_owned(),
                Some(before) => match (before, d) {
                    (Some(b), Some(d)) if d < b => {
                        format!("less than the refinement before ({b:.3}): shrinking")
                    }
                    (Some(b), _) => {
                        format!("**not less** than the refinement before ({b:.3}): not shrinking")
                    }
                    (None, _) => "**not shrinking**: the refinement before has no change".into(),
                },
            };
            SummaryRow::finding(
                SECTION,
                format!(
                    "dam break convergence (example configuration): largest change of Z at T = \
                     1, 2, 3, a/dx {} -> {}",
                    w[0].case.a_over_dx, w[1].case.a_over_dx
                ),
                d.unwrap_or(f64::NAN),
                "",
                text,
            )
        })
        .collect()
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
    Some(SummaryRow::finding(
        SECTION,
        format!(
            "dam break initial acceleration of the centre of mass a_x, mean over {} (a/dx = {})",
            release::WINDOW_TEXT,
            run.case.a_over_dx
        ),
        measured,
        "g",
        format!(
            "potential flow at t = 0+ gives {expected:.4} g (ratio {:.2}); the hydrostatic wall \
             force would give {:.2} g",
            measured / expected,
            s.height / (2.0 * s.width)
        ),
    ))
}

/// One kernel set's runs in the sweep: how many completed with the fluid in the tank, and
/// the median of their front RMS against the experiment.
fn kernel_set_rows(check: &DamBreakCheck, sweep: &[&Run], set: KernelSetName) -> Vec<SummaryRow> {
    let runs: Vec<&Run> = sweep
        .iter()
        .copied()
        .filter(|r| r.case.configuration.kernel_set == set)
        .collect();
    if runs.is_empty() {
        return Vec::new();
    }
    let name = format!(
        "dam break a/dx = {}, kernel set {}",
        check.config.sweep_resolution,
        set.as_str()
    );
    let completed: Vec<&Run> = runs.iter().copied().filter(|r| r.is_sound()).collect();
    let blew_up: Vec<f64> = runs
        .iter()
        .filter(|r| r.failure.is_some())
        .map(|r| r.samples.last().map_or(0.0, |s| s.time * r.scales.t_rate()))
        .collect();
    let left = runs
        .iter()
        .filter(|r| r.failure.is_none() && r.left_tank())
        .count();
    let mut failed = Vec::new();
    if !blew_up.is_empty() {
        failed.push(format!(
            "{} blew up (the first at T = {:.2})",
            blew_up.len(),
            crate::report::min_nan(blew_up.iter().copied())
        ));
    }
    if left > 0 {
        failed.push(format!("{left} lost fluid through the far wall"));
    }
    let failed = if failed.is_empty() {
        "none failed".to_owned()
    } else {
        failed.join(", ")
    };
    let fits: Vec<(&Run, Comparison)> = completed
        .iter()
        .filter_map(|&r| Some((r, front_comparison(check, r)?)))
        .collect();
    let label = |r: &Run| {
        let c = &r.case.configuration;
        format!("{}/{}", short_form(c.form), c.eos_name())
    };
    let rms: Vec<f64> = fits.iter().map(|(_, f)| 100.0 * f.rms).collect();
    let shifted: Vec<f64> = fits.iter().map(|(_, f)| 100.0 * f.rms_shifted).collect();
    let worst = fits
        .iter()
        .max_by(|a, b| a.1.rms.total_cmp(&b.1.rms))
        .map_or("-".to_owned(), |(r, _)| label(r));
    let spread = match fits.as_slice() {
        [] => "no run completed".to_owned(),
        [(run, f)] => format!(
            "one run, {}: Z at T = 1, 2, 3: {}; {:.1} % shifted by {:+.2} in T",
            label(run),
            quoted_fronts(run),
            100.0 * f.rms_shifted,
            f.shift
        ),
        _ => format!(
            "range {:.1} to {:.1} % (worst {worst}); {:.1} to {:.1} % with the best time shift",
            crate::report::min_nan(rms.iter().copied()),
            crate::report::max_nan(rms.iter().copied()),
            crate::report::min_nan(shifted.iter().copied()),
            crate::report::max_nan(shifted.iter().copied())
        ),
    };
    vec![
        SummaryRow::finding(
            SECTION,
            format!(
                "{name}: runs completed to T = {FRONT_END} with the fluid in the tank, of {} \
                 (forms x EOS)",
                runs.len()
            ),
            completed.len() as f64,
            "",
            failed,
        ),
        SummaryRow::finding(
            SECTION,
            format!(
                "{name}: median front RMS against Martin & Moyce (1952) Table 2 (Z < 4) over \
                 the {} completed runs",
                fits.len()
            ),
            median(rms),
            "%",
            spread,
        ),
    ]
}

fn short_form(form: PressureForm) -> &'static str {
    match form {
        PressureForm::DensityWeighted => "A",
        PressureForm::MeanPressure => "B",
        PressureForm::PressureSum => "B-sum",
        PressureForm::NonConservative => "control",
    }
}
