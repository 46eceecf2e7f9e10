//! The stability study's tables, bar chart and summary rows.

use super::blow_up::{Health, LimitRun, Limits};
use super::{
    DENSITY_ERROR_BOUND, HIGH, LOW, PROBE_FACTORS, SECTION, SPEED_BOUND, Search, StabilityCheck,
    StabilityScene, TOLERANCE, Trial, WALL_TOLERANCE, exceeds,
};
use crate::checks::dynamics::configuration::{EOSES, FORMS, eos_name};
use crate::plot::{Bar, BarFigure, BarGroup, BarPanel, Figure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow, max_nan, median, min_nan};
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

fn summary_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = cases(check)
        .into_iter()
        .flat_map(|(scene, integrator)| {
            KernelSetName::ALL
                .into_iter()
                .filter_map(move |set| case_row(check, scene, integrator, set))
        })
        .collect();
    rows.extend(claim_rows(check));
    rows.extend(eos_rows(check));
    rows.push(monotone_row(check));
    rows.extend(wall_row(check));
    rows.extend(limit_rows(check));
    rows
}

/// The largest stable step of each first-order-walls search against its Adami counterpart
/// (the same scene, integrator and configuration otherwise): the median ratio where both are
/// stable.
fn wall_row(check: &StabilityCheck) -> Option<SummaryRow> {
    let treatment = check.wall_searches.first()?.configuration.walls;
    let pairs: Vec<(f64, f64)> = check
        .wall_searches
        .iter()
        .filter_map(|other| {
            let adami = check.searches.iter().find(|s| {
                s.scene == other.scene
                    && s.integrator == other.integrator
                    && s.configuration == other.configuration.with_adami_walls()
            })?;
            Some((adami.stable_over_acoustic(), other.stable_over_acoustic()))
        })
        .collect();
    let ratios: Vec<f64> = pairs
        .iter()
        .filter(|&&(adami, other)| adami > 0.0 && other > 0.0)
        .map(|&(adami, other)| other / adami)
        .collect();
    let count = |wanted| {
        pairs
            .iter()
            .filter(|&&(adami, other)| compare(other, adami) == wanted)
            .count()
    };
    let example = check.wall_searches[0].configuration;
    Some(SummaryRow::finding(
        SECTION,
        format!(
            "wall treatment: largest stable fixed dt with {treatment} over adami's, {} / {}: \
             median over the {} searches where both are stable",
            example.form_name(),
            example.eos_name(),
            ratios.len()
        ),
        median(ratios.clone()),
        "",
        format!(
            "range {:.2} to {:.2}; {treatment} smaller by more than 5 % in {}, larger in {} of \
             {} pairs",
            min_nan(ratios.iter().copied()),
            max_nan(ratios.iter().copied()),
            count(Comparison::Smaller),
            count(Comparison::Larger),
            pairs.len()
        ),
    ))
}

/// One kernel set over the searches of one scene and integrator: the median of the largest
/// stable dt over h/c (0 where none is stable), with its range, how many are stable, the
/// clamped law's median and the steps over the engine's CFL bound; `None` if the set was not
/// searched there.
fn case_row(
    check: &StabilityCheck,
    scene: StabilityScene,
    integrator: Integrator,
    set: KernelSetName,
) -> Option<SummaryRow> {
    let of: Vec<&Search> = searches_of(check, scene, integrator)
        .filter(|s| s.configuration.kernel_set == set)
        .collect();
    if of.is_empty() {
        return None;
    }
    let values: Vec<f64> = of.iter().map(|s| s.stable_over_acoustic()).collect();
    let stable = of.iter().filter(|s| s.bracket.stable.is_some()).count();
    let clamped = if of
        .iter()
        .all(|s| s.configuration.eos == sph_core::Eos::LinearClamped)
    {
        String::new()
    } else {
        let clamped: Vec<f64> = of
            .iter()
            .filter(|s| s.configuration.eos == sph_core::Eos::LinearClamped)
            .map(|s| s.stable_over_acoustic())
            .collect();
        format!("; linear-clamped {:.2}", median(clamped))
    };
    let over_cfl: Vec<f64> = of.iter().filter_map(|s| s.stable_over_cfl()).collect();
    let over_cfl = if over_cfl.is_empty() {
        String::new()
    } else {
        format!(
            "; {:.1} to {:.1} times the CFL bound lambda h/(c + v_max)",
            min_nan(over_cfl.iter().copied()),
            max_nan(over_cfl.iter().copied())
        )
    };
    Some(SummaryRow::finding(
        SECTION,
        format!(
            "largest stable fixed dt, {scene}, {}, {set}: median over {} forms x EOS (0 where \
             none is stable)",
            integrator.as_str(),
            values.len()
        ),
        median(values.clone()),
        "h/c",
        format!(
            "range {:.2} to {:.2}; stable in {stable} of {}{clamped}{over_cfl}",
            min_nan(values.iter().copied()),
            max_nan(values.iter().copied()),
            values.len()
        ),
    ))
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

/// Muller's stable steps against `other`'s in the matched searches where either is stable:
/// (larger, smaller, ties) by [`compare`].
fn tally(check: &StabilityCheck, other: KernelSetName) -> (usize, usize, usize) {
    let (mut larger, mut smaller, mut ties) = (0, 0, 0);
    let muller = check
        .searches
        .iter()
        .filter(|s| s.configuration.kernel_set == KernelSetName::Muller);
    for search in muller {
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
    (larger, smaller, ties)
}

/// The notes' claim, read for this study: the muller set allows larger stable steps. Rule
/// (fixed before the numbers): paired comparisons against each other set, a step larger by
/// more than the bisection's resolution counting for muller, smaller against, else a tie;
/// supported if muller's larger outnumber its smaller against each of the other three sets.
/// A row per other set, its figure larger less smaller (the claim needs it above 0), and a
/// row for how often muller has the largest step of all.
fn claim_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let others: Vec<KernelSetName> = KernelSetName::ALL
        .into_iter()
        .filter(|&s| s != KernelSetName::Muller)
        .collect();
    let tallies: Vec<(usize, usize, usize)> = others.iter().map(|&o| tally(check, o)).collect();
    let supported = tallies.iter().all(|&(larger, smaller, _)| larger > smaller);
    let verdict = if supported {
        "supported"
    } else {
        "not supported"
    };
    let mut rows: Vec<SummaryRow> = others
        .iter()
        .zip(&tallies)
        .map(|(other, &(larger, smaller, ties))| {
            SummaryRow::finding(
                SECTION,
                format!(
                    "notes' claim, muller allows larger time steps, against {other}: matched \
                     searches where muller's largest stable dt is larger by more than {:.0} %, \
                     less those where it is smaller",
                    100.0 * TOLERANCE
                ),
                larger as f64 - smaller as f64,
                "",
                format!(
                    "larger in {larger}, smaller in {smaller}, a tie in {ties}; supported if \
                     above 0 against every other set: **{verdict}**"
                ),
            )
        })
        .collect();
    let (counts, total) = largest_counts(check);
    let muller = KernelSetName::ALL
        .iter()
        .position(|&s| s == KernelSetName::Muller)
        .map_or(f64::NAN, |k| counts[k] as f64);
    let rest: Vec<String> = KernelSetName::ALL
        .into_iter()
        .zip(counts)
        .filter(|&(set, _)| set != KernelSetName::Muller)
        .map(|(set, n)| format!("{set} {n}"))
        .collect();
    rows.push(SummaryRow::finding(
        SECTION,
        format!(
            "notes' claim, muller allows larger time steps: matched searches where muller's \
             stable dt is the largest of the four sets (within {:.0} %), of {total}",
            100.0 * TOLERANCE
        ),
        muller,
        "",
        format!("the other sets: {}", rest.join(", ")),
    ));
    rows
}

/// In how many matched configurations (where any set is stable) each set has the largest
/// stable step, within the bisection's resolution, in [`KernelSetName::ALL`] order, and of
/// how many.
fn largest_counts(check: &StabilityCheck) -> ([usize; 4], usize) {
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
    (counts, total)
}

/// The equation of state against the kernel set: per law and scene, how many searches found
/// no stable step in range, and the kernel sets that have any.
fn eos_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for eos in EOSES {
        for scene in StabilityScene::ALL {
            let of: Vec<&Search> = check
                .searches
                .iter()
                .filter(|s| s.configuration.eos == eos && s.scene == scene)
                .collect();
            if of.is_empty() {
                continue;
            }
            let none = of.iter().filter(|s| s.bracket.stable.is_none()).count();
            let sets: Vec<&str> = KernelSetName::ALL
                .into_iter()
                .filter(|&set| {
                    of.iter()
                        .any(|s| s.configuration.kernel_set == set && s.bracket.stable.is_none())
                })
                .map(KernelSetName::as_str)
                .collect();
            rows.push(SummaryRow::finding(
                SECTION,
                format!(
                    "searches with no stable step down to {LOW} h/c, {}, {scene}, of {}",
                    eos_name(eos),
                    of.len()
                ),
                none as f64,
                "",
                if sets.is_empty() {
                    "every kernel set has a stable step with this law".to_owned()
                } else {
                    format!("kernel sets with any: {}", sets.join(", "))
                },
            ));
        }
    }
    rows
}

/// Searches with a stable probe above their unstable end.
fn monotone_row(check: &StabilityCheck) -> SummaryRow {
    let probed: Vec<&Search> = check
        .searches
        .iter()
        .filter(|s| !s.probes.is_empty())
        .collect();
    let broken: Vec<&&Search> = probed.iter().filter(|s| !s.monotone()).collect();
    let factors: Vec<String> = PROBE_FACTORS.iter().map(|f| format!("{f:.2}")).collect();
    let text = if broken.is_empty() {
        "stability is monotone in dt wherever probed: the reported steps are thresholds".to_owned()
    } else {
        let per_scene: Vec<String> = StabilityScene::ALL
            .into_iter()
            .map(|scene| {
                let n = broken.iter().filter(|s| s.scene == scene).count();
                format!("{scene} {n}")
            })
            .collect();
        format!(
            "{} (stable_probes in stability.csv): there the reported step is a stable step \
             beside an unstable one, not a threshold",
            per_scene.join(", ")
        )
    };
    SummaryRow::finding(
        SECTION,
        format!(
            "monotonicity: searches with a stable step above the unstable end (probes at {} \
             times it, up to {HIGH} h/c), of {}",
            factors.join(", "),
            probed.len()
        ),
        broken.len() as f64,
        "",
        text,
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

/// The blow-up limit rows, with the engine's limits lifted: the largest speed of every
/// example run and of the searches' stable runs and unstable ends, then the engine default
/// against them.
fn limit_rows(check: &StabilityCheck) -> Vec<SummaryRow> {
    let study = &check.blow_up;
    let mut rows: Vec<SummaryRow> = study
        .examples
        .iter()
        .map(|run| {
            let stopped = match run.health {
                Health::Healthy => String::new(),
                Health::Runaway => format!(
                    "; stopped by the previous limits {}, by the engine default {}",
                    stops(run.previous.first()),
                    stops(run.default.first())
                ),
            };
            SummaryRow::finding(
                SECTION,
                format!(
                    "blow-up limits lifted: largest fluid speed, {} ({})",
                    run.label,
                    run.health.as_str()
                ),
                run.run.max_speed_ratio,
                "v_s",
                format!(
                    "v_s = sqrt(2 g H); largest mean abs(rho/rho0 - 1) {:.3}{stopped}",
                    run.run.max_density_error
                ),
            )
        })
        .collect();
    let stable = stable_runs(check);
    rows.push(SummaryRow::finding(
        SECTION,
        format!(
            "blow-up limits lifted: largest fluid speed over the searches' {} stable runs \
             (healthy)",
            stable.len()
        ),
        max_nan(stable.iter().map(|(t, _)| t.run.max_speed_ratio)),
        "v_s",
        format!(
            "largest mean abs(rho/rho0 - 1) {:.3}; the speed is capped by the stability \
             criterion at {SPEED_BOUND} v_s",
            max_nan(stable.iter().map(|(t, _)| t.run.max_density_error))
        ),
    ));
    let ends = &study.unstable_ends;
    let caught =
        |pick: fn(&LimitRun) -> Option<f64>| ends.iter().filter(|r| pick(r).is_some()).count();
    rows.push(SummaryRow::finding(
        SECTION,
        format!(
            "blow-up limits lifted: median largest fluid speed of the searches' {} unstable \
             ends, rerun to their end time (runaway)",
            ends.len()
        ),
        median(ends.iter().map(|r| r.run.max_speed_ratio)),
        "v_s",
        format!(
            "stopped by the previous limits in {}, by the engine default in {}",
            caught(|r| r.previous.first()),
            caught(|r| r.default.first())
        ),
    ));
    rows.extend(default_rows(check, &stable));
    rows
}

/// The two rows that judge the engine's default limits ([`default_rows`]) against the stable
/// runs of `check`'s searches and its blow-up study.
pub fn default_limit_rows(check: &StabilityCheck) -> [SummaryRow; 2] {
    default_rows(check, &stable_runs(check))
}

/// The engine's default limits, adopted from this study, against the measured runs: a real
/// criterion in two rows, failed if the default stops a healthy run (the example dam breaks
/// to 1 s, the searches' stable runs) or misses the example's unclamped runaway at any
/// resolution run (the share stopped must be 1; NaN, so failed, if none was run). The density
/// error does not separate them (the runaway stays below the splash), so its rule stays
/// where it was.
fn default_rows(check: &StabilityCheck, stable: &[(&Trial, Limits)]) -> [SummaryRow; 2] {
    let study = &check.blow_up;
    let of = |health| -> Vec<&LimitRun> {
        let runs = study.examples.iter().filter(|r| r.health == health);
        runs.collect()
    };
    let (healthy, runaway) = (of(Health::Healthy), of(Health::Runaway));
    let spares = "engine default blow-up limits (Scene::run_params): healthy runs stopped";
    let catches = "engine default blow-up limits (Scene::run_params): share of the example's \
                   unclamped runaway resolutions stopped";
    let Some(default) = study.examples.first().map(|r| r.default_limits) else {
        let text = "not measured: no example dam break was run";
        return [
            SummaryRow::judged(SECTION, spares, f64::NAN, "", Criterion::at_most(0.0), text),
            SummaryRow::judged(
                SECTION,
                catches,
                f64::NAN,
                "",
                Criterion::at_least(1.0),
                text,
            ),
        ];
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
    let healthy_stopped = healthy
        .iter()
        .filter(|r| r.default.first().is_some())
        .count();
    let stable_stopped = stable
        .iter()
        .filter(|(t, limits)| stopped_by(limits, t.run.max_speed_ratio, t.run.max_density_error))
        .count();
    let count =
        |pick: fn(&LimitRun) -> Option<f64>| runaway.iter().filter(|r| pick(r).is_some()).count();
    let runaway_stopped = count(|r| r.default.first());
    [
        SummaryRow::judged(
            SECTION,
            format!(
                "{spares} (max_speed = {:.1} v_s, max_density_error = {}), of {} example dam \
                 breaks and {} stable search runs",
                default.speed_ratio,
                default.density_error,
                healthy.len(),
                stable.len()
            ),
            (healthy_stopped + stable_stopped) as f64,
            "",
            Criterion::at_most(0.0),
            format!(
                "healthy maxima {healthy_speed:.2} v_s and {healthy_density:.3}: margins {:.2} \
                 and {:.2} under the default",
                default.speed_ratio / healthy_speed,
                default.density_error / healthy_density,
            ),
        ),
        SummaryRow::judged(
            SECTION,
            format!("{catches}, of {}", runaway.len()),
            runaway_stopped as f64 / runaway.len() as f64,
            "",
            Criterion::at_least(1.0),
            format!(
                "the previous rule max(c, 10 v_s) = {:.1} v_s stops {} of them; v_s = sqrt(2 g \
                 H) + v0",
                previous.speed_ratio,
                count(|r| r.previous.first())
            ),
        ),
    ]
}
