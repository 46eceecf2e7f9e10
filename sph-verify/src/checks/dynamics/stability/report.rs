//! The stability study's tables, bar chart and summary rows.

use super::blow_up::{Health, LimitRun, Limits};
use super::{
    DENSITY_ERROR_BOUND, HIGH, LOW, PROBE_FACTORS, SECTION, SPEED_BOUND, Search, StabilityCheck,
    StabilityScene, TOLERANCE, Trial, WALL_TOLERANCE, exceeds,
};
use crate::checks::dynamics::configuration::{EOSES, FORMS, eos_name};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel, Figure, Panel, Series};
use crate::report::{Report, ReportError, SummaryRow, Verdict, max_nan};
use serde::Serialize;
use sph_core::Integrator;
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// Writes `results/stability.csv` (one row per search), `stability_trials.csv` (every run),
/// `stability_limits.csv` and `stability_limits_series.csv` (the blow-up limit study),
/// `plots/stability.{png,svg}` (the bar chart), `plots/stability_limits.{png,svg}` and the
/// summary rows.
pub fn write_stability_report(
    report: &Report,
    check: &StabilityCheck,
) -> Result<Vec<PathBuf>, ReportError> {
    let limit_runs = || {
        check
            .blow_up
            .examples
            .iter()
            .chain(&check.blow_up.unstable_ends)
    };
    let mut files = vec![
        report.write_csv(
            "stability.csv",
            check
                .searches
                .iter()
                .chain(&check.wall_searches)
                .map(search_row),
        )?,
        report.write_csv("stability_trials.csv", trial_rows(check))?,
        report.write_csv("stability_limits.csv", limit_runs().map(limit_row))?,
        report.write_csv("stability_limits_series.csv", series_rows(check))?,
    ];
    files.extend(report.save_figure("stability", &bar_figure(check))?);
    files.extend(report.save_figure("stability_limits", &limits_figure(check))?);
    files.push(report.update_summary(SECTION, &summary_rows(check))?);
    Ok(files)
}

/// The stability criterion in words, for the summary.
fn criterion_text() -> String {
    format!(
        "stable = no engine error, largest fluid speed <= {SPEED_BOUND} sqrt(2 g H), mean \
         |rho/rho0 - 1| <= {DENSITY_ERROR_BOUND}, no fluid particle more than {WALL_TOLERANCE} dx \
         past the walls or floor nor above the tank, at every step to the end time; bisection \
         to {:.0} % between {LOW} and {HIGH} h/c",
        100.0 * TOLERANCE
    )
}

/// One row of `stability.csv`.
#[derive(Debug, Serialize)]
struct SearchRow {
    scene: &'static str,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    walls: &'static str,
    integrator: &'static str,
    end_time: f64,
    h_over_c: f64,
    cfl_number: f64,
    stable_dt: Option<f64>,
    unstable_dt: Option<f64>,
    stable_dt_over_h_over_c: Option<f64>,
    unstable_dt_over_h_over_c: Option<f64>,
    stable_dt_over_cfl: Option<f64>,
    trials: usize,
    stable_max_speed_over_free_fall: Option<f64>,
    stable_max_mean_density_error: Option<f64>,
    unstable_criterion: &'static str,
    unstable_failure: String,
    probes: usize,
    stable_probes: usize,
    speed_bound_over_free_fall: f64,
    density_error_bound: f64,
    wall_tolerance_over_dx: f64,
}

fn search_row(search: &Search) -> SearchRow {
    let stable = search.stable_trial();
    let failure = search.unstable_trial().and_then(|t| t.run.failure.as_ref());
    let end_time = search
        .scene
        .scene(&search.configuration, search.integrator, 1.0)
        .end_time;
    SearchRow {
        scene: search.scene.as_str(),
        kernel_set: search.configuration.kernel_set_name(),
        form: search.configuration.form_name(),
        eos: search.configuration.eos_name(),
        walls: search.configuration.walls.as_str(),
        integrator: search.integrator.as_str(),
        end_time,
        h_over_c: search.acoustic_step,
        cfl_number: search.cfl,
        stable_dt: search.bracket.stable,
        unstable_dt: search.bracket.unstable,
        stable_dt_over_h_over_c: search.bracket.stable.map(|dt| dt / search.acoustic_step),
        unstable_dt_over_h_over_c: search.bracket.unstable.map(|dt| dt / search.acoustic_step),
        stable_dt_over_cfl: search.stable_over_cfl(),
        trials: search.trials.len(),
        stable_max_speed_over_free_fall: stable.map(|t| t.run.max_speed_ratio),
        stable_max_mean_density_error: stable.map(|t| t.run.max_density_error),
        unstable_criterion: failure.map_or("", |f| f.criterion()),
        unstable_failure: failure.map_or(String::new(), ToString::to_string),
        probes: search.probes.len(),
        stable_probes: search.probes.iter().filter(|t| t.stable()).count(),
        speed_bound_over_free_fall: SPEED_BOUND,
        density_error_bound: DENSITY_ERROR_BOUND,
        wall_tolerance_over_dx: WALL_TOLERANCE,
    }
}

/// One row of `stability_trials.csv`.
#[derive(Debug, Serialize)]
struct TrialRow {
    scene: &'static str,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    integrator: &'static str,
    kind: &'static str,
    dt: f64,
    dt_over_h_over_c: f64,
    stable: bool,
    criterion: &'static str,
    failure: String,
    steps: u64,
    reached_time: f64,
    max_speed_over_free_fall: f64,
    max_mean_density_error: f64,
    min_cfl_bound: f64,
}

fn trial_rows(check: &StabilityCheck) -> Vec<TrialRow> {
    let row = |search: &Search, kind, trial: &Trial| TrialRow {
        scene: search.scene.as_str(),
        kernel_set: search.configuration.kernel_set_name(),
        form: search.configuration.form_name(),
        eos: search.configuration.eos_name(),
        integrator: search.integrator.as_str(),
        kind,
        dt: trial.dt,
        dt_over_h_over_c: trial.dt / search.acoustic_step,
        stable: trial.stable(),
        criterion: trial.run.failure.as_ref().map_or("", |f| f.criterion()),
        failure: trial
            .run
            .failure
            .as_ref()
            .map_or(String::new(), ToString::to_string),
        steps: trial.run.steps,
        reached_time: trial.run.reached_time,
        max_speed_over_free_fall: trial.run.max_speed_ratio,
        max_mean_density_error: trial.run.max_density_error,
        min_cfl_bound: trial.run.min_cfl_bound,
    };
    check
        .searches
        .iter()
        .flat_map(|s| {
            let bisection = s.trials.iter().map(move |t| row(s, "bisection", t));
            bisection.chain(s.probes.iter().map(move |t| row(s, "probe", t)))
        })
        .collect()
}

/// One row of `stability_limits.csv`.
#[derive(Debug, Serialize)]
struct LimitRow {
    run: String,
    health: &'static str,
    reached_time: f64,
    failure: String,
    max_speed_over_free_fall: f64,
    max_mean_density_error: f64,
    previous_speed_limit_over_free_fall: f64,
    previous_density_error_limit: f64,
    previous_stops_at: Option<f64>,
    default_speed_limit_over_free_fall: f64,
    default_density_error_limit: f64,
    default_stops_at: Option<f64>,
}

fn limit_row(run: &LimitRun) -> LimitRow {
    LimitRow {
        run: run.label.clone(),
        health: run.health.as_str(),
        reached_time: run.run.reached_time,
        failure: run
            .run
            .failure
            .as_ref()
            .map_or(String::new(), ToString::to_string),
        max_speed_over_free_fall: run.run.max_speed_ratio,
        max_mean_density_error: run.run.max_density_error,
        previous_speed_limit_over_free_fall: run.previous_limits.speed_ratio,
        previous_density_error_limit: run.previous_limits.density_error,
        previous_stops_at: run.previous.first(),
        default_speed_limit_over_free_fall: run.default_limits.speed_ratio,
        default_density_error_limit: run.default_limits.density_error,
        default_stops_at: run.default.first(),
    }
}

/// One row of `stability_limits_series.csv`.
#[derive(Debug, Serialize)]
struct SeriesRow<'a> {
    run: &'a str,
    health: &'static str,
    time: f64,
    max_speed_over_free_fall: f64,
    mean_density_error: f64,
}

fn series_rows(check: &StabilityCheck) -> Vec<SeriesRow<'_>> {
    check
        .blow_up
        .examples
        .iter()
        .flat_map(|run| {
            run.samples.iter().map(move |s| SeriesRow {
                run: &run.label,
                health: run.health.as_str(),
                time: s.time,
                max_speed_over_free_fall: s.speed_ratio,
                mean_density_error: s.density_error,
            })
        })
        .collect()
}

/// The searches of one scene and integrator.
fn searches_of(
    check: &StabilityCheck,
    scene: StabilityScene,
    integrator: Integrator,
) -> impl Iterator<Item = &Search> {
    check
        .searches
        .iter()
        .filter(move |s| s.scene == scene && s.integrator == integrator)
}

/// The (scene, integrator) pairs that were searched, in report order.
fn cases(check: &StabilityCheck) -> Vec<(StabilityScene, Integrator)> {
    let mut cases = Vec::new();
    for scene in StabilityScene::ALL {
        for integrator in Integrator::ALL {
            if searches_of(check, scene, integrator).next().is_some() {
                cases.push((scene, integrator));
            }
        }
    }
    cases
}

/// The palette index of an equation of state.
fn eos_colour(eos: sph_core::Eos) -> usize {
    EOSES.iter().position(|&e| e == eos).unwrap_or(0)
}

fn bar_figure(check: &StabilityCheck) -> BarFigure {
    let panels = cases(check)
        .into_iter()
        .map(|(scene, integrator)| {
            let groups = KernelSetName::ALL
                .into_iter()
                .map(|set| {
                    let mut bars = Vec::new();
                    for (k, form) in FORMS.into_iter().enumerate() {
                        if k > 0 {
                            bars.push(None);
                        }
                        for eos in EOSES {
                            let found = searches_of(check, scene, integrator).find(|s| {
                                let c = &s.configuration;
                                c.kernel_set == set && c.form == form && c.eos == eos
                            });
                            bars.push(found.map(|s| Bar {
                                value: s.bracket.stable.map(|dt| dt / s.acoustic_step),
                                colour: eos_colour(eos),
                            }));
                        }
                    }
                    BarGroup {
                        label: set.as_str().into(),
                        bars,
                    }
                })
                .collect();
            BarPanel {
                title: format!("{scene}, {}", integrator.as_str()),
                x_label: "per set: density-weighted | mean-pressure | pressure-sum".into(),
                y_label: "largest stable dt / (h/c)".into(),
                groups,
                legend: EOSES
                    .into_iter()
                    .filter(|&eos| {
                        searches_of(check, scene, integrator).any(|s| s.configuration.eos == eos)
                    })
                    .map(|eos| (eos_name(eos).into(), eos_colour(eos)))
                    .collect(),
                missing_label: if searches_of(check, scene, integrator)
                    .any(|s| s.bracket.stable.is_none())
                {
                    format!("none stable down to {LOW} h/c")
                } else {
                    String::new()
                },
                reference: searches_of(check, scene, integrator)
                    .next()
                    .map(|s| (s.cfl, format!("CFL bound at rest, {} h/c", s.cfl))),
            }
        })
        .collect();
    BarFigure {
        title: format!(
            "Largest stable fixed dt (bisection to {:.0} %), 2D, a/dx = 10",
            100.0 * TOLERANCE
        ),
        panels,
        columns: 2,
    }
}

fn limits_figure(check: &StabilityCheck) -> Figure {
    let examples = &check.blow_up.examples;
    let series = |value: fn(&super::blow_up::LimitSample) -> f64| -> Vec<Series> {
        examples
            .iter()
            .enumerate()
            .map(|(colour, run)| Series {
                label: short_label(run),
                points: run.samples.iter().map(|s| (s.time, value(s))).collect(),
                colour,
            })
            .collect()
    };
    let end = examples
        .iter()
        .map(|r| r.run.reached_time)
        .fold(0.0, f64::max);
    let flat = |value: f64, label: String, colour: usize| Series {
        label,
        points: vec![(0.0, value), (end, value)],
        colour,
    };
    let n = examples.len();
    let mut speed = series(|s| s.speed_ratio);
    let mut density = series(|s| s.density_error);
    if let Some(run) = examples.first() {
        let (previous, default) = (run.previous_limits, run.default_limits);
        speed.push(flat(
            previous.speed_ratio,
            format!("previous max(c, 10 v_s) = {:.1} v_s", previous.speed_ratio),
            n,
        ));
        speed.push(flat(
            default.speed_ratio,
            format!("engine default {:.1} v_s", default.speed_ratio),
            n + 1,
        ));
        if previous.density_error == default.density_error {
            density.push(flat(
                default.density_error,
                format!("previous and engine default {}", default.density_error),
                n + 1,
            ));
        } else {
            density.push(flat(
                previous.density_error,
                format!("previous {}", previous.density_error),
                n,
            ));
            density.push(flat(
                default.density_error,
                format!("engine default {}", default.density_error),
                n + 1,
            ));
        }
    }
    Figure {
        title: "Blow-up limits: the example dam break, healthy (clamped) and runaway (unclamped)"
            .into(),
        panels: vec![
            Panel {
                title: "Largest fluid speed".into(),
                x_label: "t (s)".into(),
                y_label: "max |v| / v_s, v_s = sqrt(2 g H)".into(),
                series: speed,
                ..Panel::default()
            },
            Panel {
                title: "Mean density error".into(),
                x_label: "t (s)".into(),
                y_label: "mean |rho/rho0 - 1|".into(),
                series: density,
                ..Panel::default()
            },
        ],
        columns: 2,
    }
}

/// "a/dx = 40, linear-clamped" for a legend.
fn short_label(run: &LimitRun) -> String {
    let resolution = run
        .label
        .split(", ")
        .next()
        .and_then(|s| s.strip_prefix("example dam break "))
        .unwrap_or(&run.label);
    format!("{resolution}, {}", run.health.as_str())
}

/// The median of `values`, NaN for none.
fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

fn summary_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = cases(check)
        .into_iter()
        .map(|(scene, integrator)| case_row(check, scene, integrator))
        .collect();
    rows.push(claim_row(check));
    rows.push(eos_row(check));
    rows.push(monotone_row(check));
    rows.extend(wall_row(check));
    rows.extend(limit_rows(check));
    rows
}

/// The largest stable step of each first-order-walls search against its Adami counterpart
/// (the same scene, integrator and configuration otherwise).
fn wall_row(check: &StabilityCheck) -> Option<SummaryRow> {
    let treatment = check.wall_searches.first()?.configuration.walls;
    let parts: Vec<String> = check
        .wall_searches
        .iter()
        .filter_map(|other| {
            let adami = check.searches.iter().find(|s| {
                s.scene == other.scene
                    && s.integrator == other.integrator
                    && s.configuration == other.configuration.with_adami_walls()
            })?;
            Some(format!(
                "{} {} {}: {:.2} -> {:.2}",
                other.scene.as_str(),
                other.integrator.as_str(),
                other.configuration.kernel_set_name(),
                adami.stable_over_acoustic(),
                other.stable_over_acoustic()
            ))
        })
        .collect();
    let example = check.wall_searches[0].configuration;
    Some(SummaryRow::new(
        SECTION,
        format!(
            "wall treatment: largest stable fixed dt / (h/c), adami -> {treatment}, {} / {}",
            example.form_name(),
            example.eos_name()
        ),
        parts.join("; "),
        format!("{}; the same search for both treatments", criterion_text()),
        Verdict::Finding,
    ))
}

/// Per kernel set, over the searches of one scene and integrator: median (range) of the
/// largest stable dt over h/c (0 where none is stable), how many are stable, and the clamped
/// law's median.
fn case_row(check: &StabilityCheck, scene: StabilityScene, integrator: Integrator) -> SummaryRow {
    let searches: Vec<&Search> = searches_of(check, scene, integrator).collect();
    let per_set: Vec<String> = KernelSetName::ALL
        .into_iter()
        .map(|set| {
            let of: Vec<&&Search> = searches
                .iter()
                .filter(|s| s.configuration.kernel_set == set)
                .collect();
            let values: Vec<f64> = of.iter().map(|s| s.stable_over_acoustic()).collect();
            let clamped: Vec<f64> = of
                .iter()
                .filter(|s| s.configuration.eos == sph_core::Eos::LinearClamped)
                .map(|s| s.stable_over_acoustic())
                .collect();
            let stable = of.iter().filter(|s| s.bracket.stable.is_some()).count();
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = max_nan(values.iter().copied());
            format!(
                "{set} {:.2} ({lo:.2} to {hi:.2}; stable in {stable} of {}; linear-clamped {:.2})",
                median(values.clone()),
                values.len(),
                median(clamped)
            )
        })
        .collect();
    let over_cfl: Vec<f64> = searches
        .iter()
        .filter_map(|s| s.stable_over_cfl())
        .collect();
    let (lo, hi) = (
        over_cfl.iter().copied().fold(f64::INFINITY, f64::min),
        max_nan(over_cfl.iter().copied()),
    );
    SummaryRow::new(
        SECTION,
        format!(
            "largest stable fixed dt / (h/c), {scene}, {}: per kernel set, median (range) over \
             {} forms x EOS (0 where none is stable)",
            integrator.as_str(),
            searches.len() / KernelSetName::ALL.len()
        ),
        format!(
            "{}; dt over the engine's CFL bound lambda h/(c + v_max) at the stable ends: \
             {lo:.1} to {hi:.1}",
            per_set.join("; ")
        ),
        format!("none; {}", criterion_text()),
        Verdict::Finding,
    )
}

/// How muller's stable step compares with another set's in one matched configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Comparison {
    Larger,
    Smaller,
    Tie,
}

/// Compares stable steps `a` and `b` over h/c (0 for none stable): larger or smaller by more
/// than the bisection's resolution, else a tie.
fn compare(a: f64, b: f64) -> Comparison {
    if a > b * (1.0 + TOLERANCE) {
        Comparison::Larger
    } else if b > a * (1.0 + TOLERANCE) {
        Comparison::Smaller
    } else {
        Comparison::Tie
    }
}

/// The stable step over h/c of `set` in the search matching `search` but for the kernel set.
fn matched(check: &StabilityCheck, search: &Search, set: KernelSetName) -> Option<f64> {
    check
        .searches
        .iter()
        .find(|s| {
            s.scene == search.scene
                && s.integrator == search.integrator
                && s.configuration.form == search.configuration.form
                && s.configuration.eos == search.configuration.eos
                && s.configuration.kernel_set == set
        })
        .map(Search::stable_over_acoustic)
}

/// The notes' claim, read for this study: the muller set allows larger stable steps. Rule
/// (stated in the row): paired comparisons against each other set.
fn claim_row(check: &StabilityCheck) -> SummaryRow {
    let muller: Vec<&Search> = check
        .searches
        .iter()
        .filter(|s| s.configuration.kernel_set == KernelSetName::Muller)
        .collect();
    let mut supported = true;
    let mut measured = Vec::new();
    for other in KernelSetName::ALL
        .into_iter()
        .filter(|&s| s != KernelSetName::Muller)
    {
        let (mut larger, mut smaller, mut ties) = (0, 0, 0);
        for search in &muller {
            let Some(theirs) = matched(check, search, other) else {
                continue;
            };
            let ours = search.stable_over_acoustic();
            if ours == 0.0 && theirs == 0.0 {
                continue;
            }
            match compare(ours, theirs) {
                Comparison::Larger => larger += 1,
                Comparison::Smaller => smaller += 1,
                Comparison::Tie => ties += 1,
            }
        }
        supported &= larger > smaller;
        measured.push(format!(
            "against {other}: larger in {larger}, smaller in {smaller}, within 5 % in {ties}"
        ));
    }
    let largest = largest_counts(check);
    SummaryRow::new(
        SECTION,
        "the notes' claim that the muller set allows damping at fairly large time steps, read \
         here as: muller's largest stable dt exceeds the other sets' (matched scene x \
         integrator x form x EOS where either is stable)"
            .into(),
        format!(
            "{}; {}; the largest step (within 5 %) by set: {largest}",
            if supported {
                "supported"
            } else {
                "not supported"
            },
            measured.join("; ")
        ),
        format!(
            "rule, fixed before the numbers: a step larger by more than the bisection's {:.0} % \
             counts for a set, smaller against, else a tie; supported if muller's larger \
             outnumber its smaller against each of the other three sets; {}",
            100.0 * TOLERANCE,
            criterion_text()
        ),
        Verdict::Finding,
    )
}

/// In how many matched configurations (where any set is stable) each set has the largest
/// stable step, within the bisection's resolution.
fn largest_counts(check: &StabilityCheck) -> String {
    let mut counts = [0usize; 4];
    let mut total = 0;
    for search in check
        .searches
        .iter()
        .filter(|s| s.configuration.kernel_set == KernelSetName::ALL[0])
    {
        let values: Vec<f64> = KernelSetName::ALL
            .into_iter()
            .map(|set| matched(check, search, set).unwrap_or(0.0))
            .collect();
        let best = values.iter().copied().fold(0.0, f64::max);
        if best == 0.0 {
            continue;
        }
        total += 1;
        for (count, &value) in counts.iter_mut().zip(&values) {
            if compare(value, best) == Comparison::Tie {
                *count += 1;
            }
        }
    }
    let parts: Vec<String> = KernelSetName::ALL
        .into_iter()
        .zip(counts)
        .map(|(set, n)| format!("{set} {n}"))
        .collect();
    format!("{} of {total}", parts.join(", "))
}

/// The equation of state against the kernel set: how many searches per law found no stable
/// step in range.
fn eos_row(check: &StabilityCheck) -> SummaryRow {
    let parts: Vec<String> = EOSES
        .into_iter()
        .filter_map(|eos| {
            let of: Vec<&Search> = check
                .searches
                .iter()
                .filter(|s| s.configuration.eos == eos)
                .collect();
            if of.is_empty() {
                return None;
            }
            let by_scene: Vec<String> = StabilityScene::ALL
                .into_iter()
                .map(|scene| {
                    let in_scene: Vec<&&Search> = of.iter().filter(|s| s.scene == scene).collect();
                    let none = in_scene.iter().filter(|s| s.bracket.stable.is_none());
                    let sets: Vec<&str> = KernelSetName::ALL
                        .into_iter()
                        .filter(|&set| {
                            in_scene
                                .iter()
                                .filter(|s| s.configuration.kernel_set == set)
                                .any(|s| s.bracket.stable.is_none())
                        })
                        .map(KernelSetName::as_str)
                        .collect();
                    format!(
                        "{scene} {} of {}{}",
                        none.count(),
                        in_scene.len(),
                        if sets.is_empty() {
                            String::new()
                        } else {
                            format!(" ({})", sets.join(", "))
                        }
                    )
                })
                .collect();
            Some(format!("{}: {}", eos_name(eos), by_scene.join(", ")))
        })
        .collect();
    SummaryRow::new(
        SECTION,
        format!(
            "searches with no stable step down to {LOW} h/c, per equation of state (the kernel \
             sets that have any)"
        ),
        parts.join("; "),
        format!(
            "none; separates the equation of state from the kernel set; {}",
            criterion_text()
        ),
        Verdict::Finding,
    )
}

/// Searches with a stable probe above their unstable end.
fn monotone_row(check: &StabilityCheck) -> SummaryRow {
    let probed: Vec<&Search> = check
        .searches
        .iter()
        .filter(|s| !s.probes.is_empty())
        .collect();
    let broken: Vec<String> = probed
        .iter()
        .filter(|s| !s.monotone())
        .map(|s| {
            let dts: Vec<String> = s
                .probes
                .iter()
                .filter(|t| t.stable())
                .map(|t| format!("{:.2}", t.dt / s.acoustic_step))
                .collect();
            format!(
                "{} {} {} (stable end {:.2}, stable probes at {} h/c)",
                s.scene,
                s.configuration.label(),
                s.integrator.as_str(),
                s.stable_over_acoustic(),
                dts.join(", ")
            )
        })
        .collect();
    let factors: Vec<String> = PROBE_FACTORS.iter().map(|f| format!("{f:.2}")).collect();
    SummaryRow::new(
        SECTION,
        format!(
            "monotonicity: searches with a stable step above the unstable end (probes at {} \
             times it, up to {HIGH} h/c)",
            factors.join(", ")
        ),
        format!(
            "{} of {}{}",
            broken.len(),
            probed.len(),
            if broken.is_empty() {
                String::new()
            } else {
                format!(": {}", broken.join("; "))
            }
        ),
        "none; where stability is not monotone in dt the reported step is a stable step \
         beside an unstable one, not a threshold"
            .into(),
        Verdict::Finding,
    )
}

/// "at 0.050 s" or "never" for when a pair of limits stops a run.
fn stops(at: Option<f64>) -> String {
    at.map_or("never".into(), |t| format!("at {t:.3} s"))
}

/// Whether `limits` stop a run whose largest speed over v_s and mean density error are
/// `speed_ratio` and `density_error` (a NaN figure is stopped, as in the engine).
fn stopped_by(limits: &Limits, speed_ratio: f64, density_error: f64) -> bool {
    exceeds(speed_ratio, limits.speed_ratio) || exceeds(density_error, limits.density_error)
}

/// Every stable trial of the searches (bisection and probes), with the engine default of its
/// scene.
fn stable_runs(check: &StabilityCheck) -> Vec<(&Trial, Limits)> {
    check
        .searches
        .iter()
        .flat_map(|s| {
            let scene = s
                .scene
                .scene(&s.configuration, s.integrator, s.acoustic_step);
            let default = Limits::engine_default(&scene);
            let trials = s.trials.iter().chain(&s.probes);
            trials.filter(|t| t.stable()).map(move |t| (t, default))
        })
        .collect()
}

/// The blow-up limit rows: the healthy runs' maxima, the runaways', and the engine default
/// against both.
fn limit_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let study = &check.blow_up;
    let of = |health| study.examples.iter().filter(move |r| r.health == health);
    let example_text = |run: &LimitRun| {
        format!(
            "{}: {:.2} v_s, {:.3}",
            short_label(run),
            run.run.max_speed_ratio,
            run.run.max_density_error
        )
    };
    let stable = stable_runs(check);
    let stable_speed = max_nan(stable.iter().map(|(t, _)| t.run.max_speed_ratio));
    let stable_density = max_nan(stable.iter().map(|(t, _)| t.run.max_density_error));
    let healthy: Vec<String> = of(Health::Healthy).map(example_text).collect();
    let mut rows = vec![SummaryRow::new(
        SECTION,
        "blow-up limits, healthy runs: largest speed / v_s (v_s = sqrt(2 g H)) and largest mean \
         |rho/rho0 - 1|, engine limits lifted"
            .into(),
        format!(
            "example dam break (muller, form A, linear-clamped, adaptive dt) to 1 s: {}; the \
             searches' {} stable runs: {stable_speed:.2} v_s, {stable_density:.3} (speed capped \
             by the criterion at {SPEED_BOUND})",
            healthy.join("; "),
            stable.len()
        ),
        "none; a default limit must stay above these".into(),
        Verdict::Finding,
    )];
    let runaway: Vec<String> = of(Health::Runaway)
        .map(|run| {
            format!(
                "{}; stopped by the previous limits {}, by the engine default {}",
                example_text(run),
                stops(run.previous.first()),
                stops(run.default.first())
            )
        })
        .collect();
    let ends = &study.unstable_ends;
    let caught =
        |pick: fn(&LimitRun) -> Option<f64>| ends.iter().filter(|r| pick(r).is_some()).count();
    let reached = median(ends.iter().map(|r| r.run.max_speed_ratio).collect());
    rows.push(SummaryRow::new(
        SECTION,
        "blow-up limits, runaway runs: largest speed / v_s and mean |rho/rho0 - 1| reached with \
         the engine's limits lifted, and when each pair of limits stops them"
            .into(),
        format!(
            "example dam break, unclamped linear law, adaptive dt: {}; the searches' {} unstable \
             ends rerun to their end time: median largest speed {reached:.2} v_s, stopped by \
             the previous limits in {}, by the engine default in {}",
            runaway.join("; "),
            ends.len(),
            caught(|r| r.previous.first()),
            caught(|r| r.default.first())
        ),
        "none; previous (the engine's rule before this study): max_speed = max(c, 10 v_s), \
         max_density_error = max(0.5, 10 (v_s/c)^2); engine default: Scene::run_params"
            .into(),
        Verdict::Finding,
    ));
    rows.push(default_row(check, &stable));
    rows
}

/// The engine's default limits, adopted from this study, against the measured runs: a real
/// criterion, failed if the default stops a healthy run or misses the example's runaway.
fn default_row(check: &StabilityCheck, stable: &[(&Trial, Limits)]) -> SummaryRow {
    let study = &check.blow_up;
    let of = |health| -> Vec<&LimitRun> {
        let runs = study.examples.iter().filter(|r| r.health == health);
        runs.collect()
    };
    let (healthy, runaway) = (of(Health::Healthy), of(Health::Runaway));
    let Some(default) = study.examples.first().map(|r| r.default_limits) else {
        return SummaryRow::new(
            SECTION,
            "engine default blow-up limits (Scene::run_params)".into(),
            "not measured: no example dam break was run".into(),
            "the default must stop the example's runaway and spare its healthy run".into(),
            Verdict::from_pass(false),
        );
    };
    let previous = study.examples[0].previous_limits;
    let healthy_speed = max_nan(
        healthy
            .iter()
            .map(|r| r.run.max_speed_ratio)
            .chain(stable.iter().map(|(t, _)| t.run.max_speed_ratio)),
    );
    let healthy_density = max_nan(
        healthy
            .iter()
            .map(|r| r.run.max_density_error)
            .chain(stable.iter().map(|(t, _)| t.run.max_density_error)),
    );
    let healthy_stopped = healthy.iter().filter(|r| r.default.first().is_some());
    let healthy_stopped = healthy_stopped.count();
    let stable_stopped = stable
        .iter()
        .filter(|(t, limits)| stopped_by(limits, t.run.max_speed_ratio, t.run.max_density_error))
        .count();
    let when = |pick: fn(&LimitRun) -> Option<f64>| -> Vec<String> {
        let at = |r: &&LimitRun| format!("{} {}", short_label(r), stops(pick(r)));
        runaway.iter().map(at).collect()
    };
    let count = |runs: &[&LimitRun], pick: fn(&LimitRun) -> Option<f64>| {
        runs.iter().filter(|r| pick(r).is_some()).count()
    };
    let runaway_stopped = count(&runaway, |r| r.default.first());
    let previous_stopped = count(&runaway, |r| r.previous.first());
    let ends: Vec<&LimitRun> = study.unstable_ends.iter().collect();
    let spares = healthy_stopped == 0 && stable_stopped == 0;
    let catches = !runaway.is_empty() && runaway_stopped == runaway.len();
    SummaryRow::new(
        SECTION,
        format!(
            "engine default blow-up limits (Scene::run_params), adopted from this study: \
             max_speed = {:.1} v_s (v_s = sqrt(2 g H) + v0; c where v_s = 0), \
             max_density_error = max(0.5, 10 (v_s/c)^2) = {} here (unchanged); previous rule \
             max(c, 10 v_s) = {:.1} v_s here",
            default.speed_ratio, default.density_error, previous.speed_ratio
        ),
        format!(
            "stops the example's unclamped runaway in {runaway_stopped} of {} resolutions ({}; \
             the previous limits in {previous_stopped}: {}) and {} of {} unstable search ends \
             (previous: {}); spares the healthy runs: stopped {healthy_stopped} of {} example \
             dam breaks and {stable_stopped} of {} stable search runs, healthy maxima \
             {healthy_speed:.2} v_s and {healthy_density:.3}, margins {:.2} and {:.2} under the \
             default",
            runaway.len(),
            when(|r| r.default.first()).join(", "),
            when(|r| r.previous.first()).join(", "),
            count(&ends, |r| r.default.first()),
            ends.len(),
            count(&ends, |r| r.previous.first()),
            healthy.len(),
            stable.len(),
            default.speed_ratio / healthy_speed,
            default.density_error / healthy_density,
        ),
        "pass if the default stops no healthy run (the example dam breaks to 1 s, the \
         searches' stable runs) and stops the example's unclamped runaway at every resolution \
         run; the density error does not separate them (runaway below the splash), so its \
         rule stays where it was"
            .into(),
        Verdict::from_pass(spares && catches),
    )
}
