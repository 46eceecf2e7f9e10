//! The impact check's tables, plots and summary rows.

use super::metrics::{HISTORY_WINDOW, PEAK_WINDOW, SensorFigures, figures, moving_mean};
use super::reference::{self, Curve};
use super::{Change, ImpactCheck, NAME, Run, SENSORS};
use crate::plot::{MeasuredFigure, MeasuredPanel, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow};
use serde::Serialize;
use sph_core::probes::ProbeReading;
use std::path::PathBuf;

/// The goals of the shipped scene (see the check's documentation).
const IMPACT_GOAL: f64 = 0.1;
const PEAK_GOAL: (f64, f64) = (0.7, 1.6);
const RMS_GOAL: f64 = 0.15;
const NON_POSITIVE_GOAL: f64 = 0.05;

/// The history plot's and table's sample spacing (T).
const HISTORY_STEP: f64 = 5e-3;

/// One run's figures at one sensor by one reading.
#[derive(Debug, Clone, Copy)]
struct Scored<'a> {
    run: &'a Run,
    sensor: &'static str,
    reading: ProbeReading,
    figures: SensorFigures,
}

/// One row of `impact_runs.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    factor: &'static str,
    variant: String,
    dx: f64,
    sensor: &'static str,
    reading: &'static str,
    completed: bool,
    reached_t_scaled: f64,
    steps: usize,
    mean_dt: f64,
    dt_at_peak: f64,
    seconds: f64,
    impact_t_scaled: Option<f64>,
    impact_offset: Option<f64>,
    peak: f64,
    peak_ratio: f64,
    peak_t_scaled: f64,
    history_rms: Option<f64>,
    history_rms_smoothed: Option<f64>,
    non_positive_fraction: f64,
    failure: String,
}

/// One row of `impact_histories.csv`: the shipped runs' means, every [`HISTORY_STEP`].
#[derive(Debug, Serialize)]
struct HistoryRow {
    dx: f64,
    sensor: &'static str,
    reading: &'static str,
    #[serde(rename = "T")]
    t_scaled: f64,
    raw: f64,
    mean_1ms: f64,
    mean_50ms: f64,
    experiment: f64,
}

/// The check's scales: sqrt(g/H) and rho0 g H.
struct Scales {
    time: f64,
    pressure: f64,
}

fn scales(check: &ImpactCheck) -> Scales {
    let params = &check.scene.params;
    Scales {
        time: (reference::GRAVITY / reference::HEIGHT).sqrt(),
        pressure: params.rho0 * params.gravity * reference::HEIGHT,
    }
}

/// Writes the tables, the history plots and the summary rows.
pub fn write_impact_report(
    report: &Report,
    check: &ImpactCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let scored = score(check);
    let mut files = vec![
        report.write_csv("impact_runs.csv", scored.iter().map(|s| run_row(check, s)))?,
        report.write_csv("impact_histories.csv", history_rows(check))?,
    ];
    files.extend(report.save_figure("impact_histories", &history_figure(check))?);
    files.extend(report.save_figure("impact_readings", &readings_figure(check))?);
    files.push(report.update_summary(NAME, &summary_rows(check, &scored))?);
    Ok(files)
}

/// A run's series of `sensor` by `reading` in the experiment's units, with its times in T.
fn scaled_series(
    check: &ImpactCheck,
    run: &Run,
    sensor: &str,
    reading: ProbeReading,
) -> (Vec<f64>, Vec<f64>) {
    let s = scales(check);
    let series = run
        .series(&format!("{sensor}-{reading}"))
        .expect("every run carries every sensor and reading");
    (
        run.times.iter().map(|t| t * s.time).collect(),
        series.iter().map(|p| p / s.pressure).collect(),
    )
}

fn score(check: &ImpactCheck) -> Vec<Scored<'_>> {
    let curves: Vec<Curve> = SENSORS.iter().map(|(s, _)| reference::curve(s)).collect();
    let scale = scales(check).time;
    let mut scored = Vec::new();
    for run in &check.runs {
        let complete = run.failure.is_none();
        for ((sensor, _), curve) in SENSORS.iter().zip(&curves) {
            for reading in ProbeReading::ALL {
                let (times, pressures) = scaled_series(check, run, sensor, reading);
                let figures = figures(&times, &pressures, scale, curve, complete);
                scored.push(Scored {
                    run,
                    sensor,
                    reading,
                    figures,
                });
            }
        }
    }
    scored
}

fn mean_dt(run: &Run) -> f64 {
    run.steps.iter().sum::<f64>() / run.steps.len().max(1) as f64
}

fn run_row(check: &ImpactCheck, s: &Scored) -> RunRow {
    let run = s.run;
    let scale = scales(check).time;
    let curve = reference::curve(s.sensor);
    let experiment_impact = curve.first_above(super::metrics::IMPACT_LEVEL);
    let f = &s.figures;
    let peak_step = run.times.partition_point(|&t| t * scale < f.peak_time);
    RunRow {
        factor: run.variant.change.factor(),
        variant: run.variant.change.label(),
        dx: run.variant.spacing,
        sensor: s.sensor,
        reading: s.reading.as_str(),
        completed: run.failure.is_none(),
        reached_t_scaled: run.times.last().copied().unwrap_or(0.0) * scale,
        steps: run.steps.len(),
        mean_dt: mean_dt(run),
        dt_at_peak: run
            .steps
            .get(peak_step.saturating_sub(1))
            .copied()
            .unwrap_or(0.0),
        seconds: run.seconds,
        impact_t_scaled: f.impact,
        impact_offset: f.impact.zip(experiment_impact).map(|(a, b)| a - b),
        peak: f.peak,
        peak_ratio: f.peak / curve.peak(),
        peak_t_scaled: f.peak_time,
        history_rms: f.history_rms,
        history_rms_smoothed: f.history_rms_smoothed,
        non_positive_fraction: f.non_positive,
        failure: run.failure.clone().unwrap_or_default(),
    }
}

/// The shipped scene's runs (every spacing, unjittered), finest first.
fn shipped_runs(check: &ImpactCheck) -> impl Iterator<Item = &Run> {
    check
        .runs
        .iter()
        .filter(|r| r.variant.change == Change::Shipped)
}

/// The finest shipped run: the one the goals are judged on.
fn finest(check: &ImpactCheck) -> &Run {
    shipped_runs(check)
        .min_by(|a, b| a.variant.spacing.total_cmp(&b.variant.spacing))
        .expect("the study has a shipped run")
}

/// `(T, raw, 1 ms mean, 50 ms mean)` every [`HISTORY_STEP`] in T.
fn thinned(check: &ImpactCheck, run: &Run, sensor: &str, reading: ProbeReading) -> Vec<[f64; 4]> {
    let scale = scales(check).time;
    let (times, pressures) = scaled_series(check, run, sensor, reading);
    let short = moving_mean(&times, &pressures, PEAK_WINDOW * scale);
    let long = moving_mean(&times, &pressures, HISTORY_WINDOW * scale);
    let mut next = 0.0;
    let mut rows = Vec::new();
    for (k, &t) in times.iter().enumerate() {
        if t >= next {
            rows.push([t, pressures[k], short[k], long[k]]);
            next = t + HISTORY_STEP;
        }
    }
    rows
}

fn history_rows(check: &ImpactCheck) -> Vec<HistoryRow> {
    let mut rows = Vec::new();
    for run in shipped_runs(check) {
        for &(sensor, _) in &SENSORS {
            let curve = reference::curve(sensor);
            for reading in ProbeReading::ALL {
                for [t, raw, short, long] in thinned(check, run, sensor, reading) {
                    rows.push(HistoryRow {
                        dx: run.variant.spacing,
                        sensor,
                        reading: reading.as_str(),
                        t_scaled: t,
                        raw,
                        mean_1ms: short,
                        mean_50ms: long,
                        experiment: curve.at(t),
                    });
                }
            }
        }
    }
    rows
}

fn sensor_panel(sensor: &str, series: Vec<Series>) -> MeasuredPanel {
    let curve = reference::curve(sensor);
    MeasuredPanel {
        panel: Panel {
            title: format!("{sensor}, {:.0} mm above the floor", curve.height * 1e3),
            x_label: "T = t sqrt(g/H)".into(),
            y_label: "p / (rho0 g H)".into(),
            series,
            y_range: Some(-0.5..4.0),
            ..Panel::default()
        },
        measured: curve.points.clone(),
        measured_label: "Lobovsky et al. 2014".into(),
        legend_left: false,
    }
}

/// Each sensor's wall-force history of the finest shipped run: the raw samples and the
/// 1 ms mean beside the 50 ms mean, and the other spacings' 50 ms means.
fn history_figure(check: &ImpactCheck) -> MeasuredFigure {
    let finest = finest(check);
    let panels = SENSORS
        .iter()
        .map(|&(sensor, _)| {
            let rows = thinned(check, finest, sensor, ProbeReading::WallForce);
            let dx = |r: &Run| format!("dx = {} mm", r.variant.spacing * 1e3);
            let mut series = vec![
                Series {
                    label: format!("{}, 1 ms mean", dx(finest)),
                    points: rows.iter().map(|r| (r[0], r[2])).collect(),
                    colour: 7,
                },
                Series {
                    label: format!("{}, 50 ms mean", dx(finest)),
                    points: rows.iter().map(|r| (r[0], r[3])).collect(),
                    colour: 0,
                },
            ];
            let coarser = shipped_runs(check).filter(|r| !std::ptr::eq(*r, finest));
            for (colour, run) in coarser.enumerate() {
                series.push(Series {
                    label: format!("{}, 50 ms mean", dx(run)),
                    points: thinned(check, run, sensor, ProbeReading::WallForce)
                        .iter()
                        .map(|r| (r[0], r[3]))
                        .collect(),
                    colour: colour + 1,
                });
            }
            sensor_panel(sensor, series)
        })
        .collect();
    MeasuredFigure {
        title: format!(
            "Lobovsky et al. (2014), H = 300 mm, 2D: wall-force sensors ({})",
            scene_label(check)
        ),
        panels,
        columns: 3,
    }
}

/// Each sensor's 50 ms mean by each reading, finest shipped run.
fn readings_figure(check: &ImpactCheck) -> MeasuredFigure {
    let finest = finest(check);
    let panels = SENSORS
        .iter()
        .map(|&(sensor, _)| {
            let series = ProbeReading::ALL
                .iter()
                .enumerate()
                .map(|(colour, &reading)| Series {
                    label: format!("{reading}, 50 ms mean"),
                    points: thinned(check, finest, sensor, reading)
                        .iter()
                        .map(|r| (r[0], r[3]))
                        .collect(),
                    colour,
                })
                .collect();
            sensor_panel(sensor, series)
        })
        .collect();
    MeasuredFigure {
        title: format!(
            "The three wall readings of the shipped scene at dx = {} mm: wall force, Shepard \
             on the face, corrected (h inside)",
            finest.variant.spacing * 1e3
        ),
        panels,
        columns: 3,
    }
}

fn scene_label(check: &ImpactCheck) -> String {
    let p = &check.scene.params;
    format!(
        "{}, {}, {:?} density, c = {} m/s",
        p.kernel_set, p.pressure_form, p.density, p.sound_speed
    )
    .to_lowercase()
}

/// The scored figures of one run by one reading, in sensor order.
fn of<'a>(scored: &'a [Scored<'a>], run: &Run, reading: ProbeReading) -> Vec<&'a Scored<'a>> {
    scored
        .iter()
        .filter(|s| std::ptr::eq(s.run, run) && s.reading == reading)
        .collect()
}

/// The mean history RMS over the sensors, `None` if the run stopped early.
fn mean_rms(figures: &[&Scored]) -> Option<f64> {
    let values: Option<Vec<f64>> = figures.iter().map(|s| s.figures.history_rms).collect();
    values.map(|v| v.iter().sum::<f64>() / v.len() as f64)
}

/// "P1 0.562, P3 0.349, P4 0.228" ("-" for a run that stopped).
fn rms_list(figures: &[&Scored]) -> String {
    figures
        .iter()
        .map(|s| match s.figures.history_rms {
            Some(r) => format!("{} {r:.3}", s.sensor),
            None => format!("{} -", s.sensor),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The end of the history's interval (T): 7, or the study's end time if earlier.
fn end_t(check: &ImpactCheck) -> f64 {
    super::metrics::HISTORY_T
        .1
        .min(check.end_time * scales(check).time)
}

fn summary_rows(check: &ImpactCheck, scored: &[Scored]) -> Vec<SummaryRow> {
    let mut rows = goal_rows(check, scored);
    let spread = ensemble_spread(check, scored);
    if ensemble(check).len() > 1 {
        rows.push(spread_row(check, scored, spread));
    }
    rows.extend(floor_rows(check));
    rows.extend(readings_rows(check, scored, spread));
    rows.extend(factor_rows(check, scored, spread));
    rows.extend(convergence_rows(check, scored));
    rows
}

/// The goals, judged on the finest shipped run's wall-force sensors: the impact time and
/// the P1 peak (a row per bound of its band), and per sensor the history RMS and the share
/// of samples after the impact reading p <= 0.
fn goal_rows(check: &ImpactCheck, scored: &[Scored]) -> Vec<SummaryRow> {
    let run = finest(check);
    let wall = of(scored, run, ProbeReading::WallForce);
    let p1 = reference::curve("P1");
    let experiment_impact = p1.first_above(super::metrics::IMPACT_LEVEL).unwrap_or(0.0);
    let item = |what: &str| {
        format!(
            "shipped scene (dx = {} mm, wall force): {what}",
            run.variant.spacing * 1e3
        )
    };
    let impact = wall[0].figures.impact;
    let offset = impact.map(|t| t - experiment_impact);
    let ratio = wall[0].figures.peak / p1.peak();
    let peak_text = format!(
        "{:.2} rho0 g H against the experiment's {:.2}",
        wall[0].figures.peak,
        p1.peak()
    );
    let mut rows = vec![
        SummaryRow::judged(
            NAME,
            item("impact time at P1, abs(T - T_experiment)"),
            offset.map_or(f64::NAN, f64::abs),
            "",
            Criterion::at_most(IMPACT_GOAL),
            match (impact, offset) {
                (Some(t), Some(d)) => {
                    format!("T = {t:.3} against the experiment's {experiment_impact:.3} ({d:+.3})")
                }
                _ => "no impact".into(),
            },
        ),
        SummaryRow::judged(
            NAME,
            item("P1 peak, 1 ms mean, over the experiment's: the band's lower end"),
            ratio,
            "",
            Criterion::at_least(PEAK_GOAL.0),
            peak_text.clone(),
        ),
        SummaryRow::judged(
            NAME,
            item("P1 peak, 1 ms mean, over the experiment's: the band's upper end"),
            ratio,
            "",
            Criterion::at_most(PEAK_GOAL.1),
            peak_text,
        ),
    ];
    let interval = format!("T in [2.2, {:.1}]", end_t(check));
    rows.extend(wall.iter().map(|s| {
        SummaryRow::judged(
            NAME,
            item(&format!(
                "50 ms mean history against the experiment, {interval}, RMS at {}",
                s.sensor
            )),
            s.figures.history_rms.unwrap_or(f64::NAN),
            "rho0 g H",
            Criterion::at_most(RMS_GOAL),
            match s.figures.history_rms_smoothed {
                Some(r) => format!("against the experiment's own 50 ms mean: {r:.3}"),
                None => "the run stopped early".into(),
            },
        )
    }));
    rows.extend(wall.iter().map(|s| {
        SummaryRow::judged(
            NAME,
            item(&format!(
                "samples after impact reading p <= 0 at {}",
                s.sensor
            )),
            100.0 * s.figures.non_positive,
            "%",
            Criterion::at_most(100.0 * NON_POSITIVE_GOAL),
            "a dry or tensile reading where the experiment's sensor is wet",
        )
    }));
    rows
}

/// What the history RMS of the experiment's own curve is, per sensor, sampled every 0.1 ms:
/// the 50 ms mean flattens its impact spike, so no run can score below this against the raw
/// curve.
fn floor_rows(check: &ImpactCheck) -> Vec<SummaryRow> {
    let scale = scales(check).time;
    let end = end_t(check);
    SENSORS
        .iter()
        .map(|&(sensor, _)| {
            let curve = reference::curve(sensor);
            let times: Vec<f64> = (0..)
                .map(|k| k as f64 * 1e-4 * scale)
                .take_while(|&t| t <= end)
                .collect();
            let values: Vec<f64> = times.iter().map(|&t| curve.at(t)).collect();
            let f = figures(&times, &values, scale, &curve, true);
            SummaryRow::finding(
                NAME,
                format!(
                    "the history metric's floor at {sensor}: the experiment's own curve, through \
                     the 50 ms mean, against itself (RMS)"
                ),
                f.history_rms.unwrap_or(f64::NAN),
                "rho0 g H",
                format!("a goal of {RMS_GOAL} below it cannot be met by any run"),
            )
        })
        .collect()
}

/// The ensemble: the coarse shipped run and its jittered copies.
fn ensemble(check: &ImpactCheck) -> Vec<&Run> {
    let coarse = check
        .runs
        .iter()
        .filter(|r| matches!(r.variant.change, Change::Jitter(_)))
        .map(|r| r.variant.spacing)
        .next();
    check
        .runs
        .iter()
        .filter(|r| {
            Some(r.variant.spacing) == coarse
                && matches!(r.variant.change, Change::Shipped | Change::Jitter(_))
        })
        .collect()
}

/// The ensemble's spread (largest minus smallest) of the mean wall-force history RMS; 0
/// without an ensemble.
fn ensemble_spread(check: &ImpactCheck, scored: &[Scored]) -> f64 {
    let values: Vec<f64> = ensemble(check)
        .iter()
        .filter_map(|r| mean_rms(&of(scored, r, ProbeReading::WallForce)))
        .collect();
    let (low, high) = values
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    if values.len() > 1 { high - low } else { 0.0 }
}

fn spread_row(check: &ImpactCheck, scored: &[Scored], spread: f64) -> SummaryRow {
    let members = ensemble(check);
    let range = |f: &dyn Fn(&Scored) -> f64| {
        let v: Vec<f64> = members
            .iter()
            .map(|r| f(of(scored, r, ProbeReading::WallForce)[0]))
            .collect();
        let low = v.iter().copied().fold(f64::MAX, f64::min);
        let high = v.iter().copied().fold(f64::MIN, f64::max);
        format!("{low:.3} to {high:.3}")
    };
    let dx = members.first().map_or(0.0, |r| r.variant.spacing);
    SummaryRow::finding(
        NAME,
        format!(
            "ensemble spread of the mean history RMS: the shipped scene at dx = {} mm and {} \
             copies jittered by {} dx",
            dx * 1e3,
            members.len().saturating_sub(1),
            super::JITTER
        ),
        spread,
        "rho0 g H",
        format!(
            "the run-to-run noise, differences within it are ties; P1 impact T {}, P1 peak {} \
             rho0 g H",
            range(&|s| s.figures.impact.unwrap_or(f64::NAN)),
            range(&|s| s.figures.peak),
        ),
    )
}

/// One entry of a ranking: its label, a detail for its note, and its mean history RMS
/// (`None` for a run that stopped).
struct Entry {
    label: String,
    detail: String,
    rms: Option<f64>,
}

/// One finding per entry, its mean history RMS, in the entries' order, each noting where it
/// ranks: the closest (lowest), tied with it (within `spread`, the ensemble's), or how far
/// above it.
fn ranked_rows(entries: &[Entry], spread: f64, item: impl Fn(&str) -> String) -> Vec<SummaryRow> {
    let best = entries
        .iter()
        .filter_map(|e| e.rms.map(|v| (v, e.label.as_str())))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let tied = entries
        .iter()
        .filter(|e| best.is_some_and(|b| e.rms.is_some_and(|v| v - b.0 <= spread)))
        .count();
    entries
        .iter()
        .map(|e| {
            let rank = match (e.rms, best) {
                (None, _) | (_, None) => "stopped".to_owned(),
                (Some(v), Some((b, label))) if v - b <= spread => {
                    if tied == 1 {
                        "the closest".to_owned()
                    } else if v == b && e.label == label {
                        format!("the closest, {tied} tied within the spread {spread:.3}")
                    } else {
                        format!("tied with the closest, {label}, within the spread {spread:.3}")
                    }
                }
                (Some(v), Some((b, label))) => format!("{:.3} above the closest, {label}", v - b),
            };
            SummaryRow::finding(
                NAME,
                item(&e.label),
                e.rms.unwrap_or(f64::NAN),
                "rho0 g H",
                if e.detail.is_empty() {
                    rank
                } else {
                    format!("{rank}; {}", e.detail)
                },
            )
        })
        .collect()
}

/// A run's P1 peak over the experiment's, for a note.
fn peak_detail(scored: &[Scored], run: &Run, reading: ProbeReading) -> String {
    let f = of(scored, run, reading);
    format!(
        "P1 peak {:.2} x",
        f[0].figures.peak / reference::curve("P1").peak()
    )
}

/// The three wall readings of the finest shipped run, ranked by their mean history RMS.
fn readings_rows(check: &ImpactCheck, scored: &[Scored], spread: f64) -> Vec<SummaryRow> {
    let run = finest(check);
    let entries: Vec<Entry> = ProbeReading::ALL
        .iter()
        .map(|&reading| Entry {
            label: reading.to_string(),
            detail: peak_detail(scored, run, reading),
            rms: mean_rms(&of(scored, run, reading)),
        })
        .collect();
    ranked_rows(&entries, spread, |label| {
        format!(
            "wall reading {label} (shipped scene, dx = {} mm): mean history RMS over P1, P3, P4",
            run.variant.spacing * 1e3
        )
    })
}

/// Per factor and spacing (the default size varies every factor at the ensemble's spacing;
/// `--full` at 5 mm too), a row per variant and the shipped scene at its spacing, ranked
/// by their mean history RMS. The ensemble's spread, measured at its own spacing, is the tie
/// rule at every spacing.
fn factor_rows(check: &ImpactCheck, scored: &[Scored], spread: f64) -> Vec<SummaryRow> {
    let mut groups: Vec<(f64, &'static str)> = Vec::new();
    for run in &check.runs {
        let group = (run.variant.spacing, run.variant.change.factor());
        if group.1 != "ensemble" && !groups.contains(&group) {
            groups.push(group);
        }
    }
    groups
        .into_iter()
        .flat_map(|(spacing, factor)| {
            let base = check
                .runs
                .iter()
                .find(|r| r.variant.change == Change::Shipped && r.variant.spacing == spacing);
            let mut entries = Vec::new();
            let members = check
                .runs
                .iter()
                .filter(|r| r.variant.change.factor() == factor && r.variant.spacing == spacing);
            let mut shipped_label = String::new();
            for run in members {
                shipped_label = run.variant.change.shipped_label(&check.scene);
                entries.push(Entry {
                    label: run.variant.change.label(),
                    detail: entry_detail(check, scored, run),
                    rms: mean_rms(&of(scored, run, ProbeReading::WallForce)),
                });
            }
            if let Some(base) = base {
                entries.push(Entry {
                    label: format!("{shipped_label} [shipped]"),
                    detail: peak_detail(scored, base, ProbeReading::WallForce),
                    rms: mean_rms(&of(scored, base, ProbeReading::WallForce)),
                });
            }
            ranked_rows(&entries, spread, |label| {
                format!(
                    "{factor} (dx = {} mm, wall force, one factor varied): {label}, mean history \
                     RMS over P1, P3, P4",
                    spacing * 1e3
                )
            })
        })
        .collect()
}

/// A variant's P1 peak ratio, and its step at the peak for an implicit solver and where it
/// stopped if it did.
fn entry_detail(check: &ImpactCheck, scored: &[Scored], run: &Run) -> String {
    let f = of(scored, run, ProbeReading::WallForce);
    let mut detail = peak_detail(scored, run, ProbeReading::WallForce);
    if let Change::Solver(..) = run.variant.change {
        let row = run_row(check, f[0]);
        detail += &format!(", dt at the peak {:.2e} s", row.dt_at_peak);
    }
    if run.failure.is_some() {
        let reached = run.times.last().copied().unwrap_or(0.0) * scales(check).time;
        detail += &format!(", stopped at T = {reached:.2}");
    }
    detail
}

/// The shipped scene at each spacing, coarsest first: its mean history RMS, with the impact
/// time, the P1 peak and the sensors' RMS.
fn convergence_rows(check: &ImpactCheck, scored: &[Scored]) -> Vec<SummaryRow> {
    let mut runs: Vec<&Run> = shipped_runs(check).collect();
    runs.sort_by(|a, b| b.variant.spacing.total_cmp(&a.variant.spacing));
    runs.iter()
        .map(|run| {
            let f = of(scored, run, ProbeReading::WallForce);
            SummaryRow::finding(
                NAME,
                format!(
                    "shipped scene with dx (wall force), dx = {} mm: mean history RMS over P1, \
                     P3, P4",
                    run.variant.spacing * 1e3
                ),
                mean_rms(&f).unwrap_or(f64::NAN),
                "rho0 g H",
                format!(
                    "impact T {}, {}; RMS {}; convergence toward the experiment as dx falls",
                    f[0].figures
                        .impact
                        .map_or("-".into(), |t| format!("{t:.3}")),
                    peak_detail(scored, run, ProbeReading::WallForce),
                    rms_list(&f)
                ),
            )
        })
        .collect()
}
