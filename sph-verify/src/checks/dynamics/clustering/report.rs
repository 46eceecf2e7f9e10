//! The clustering study's tables, plots and summary rows.

use super::metrics::histogram;
use super::{
    BIN_WIDTH, CLUSTERED_FRACTION, ClusteringRun, ClusteringStudy, HISTOGRAM_BINS, SECTION,
    SceneKind,
};
use crate::checks::dynamics::configuration::eos_name;
use crate::plot::{ColourMap, Figure, MapFigure, Panel, Series};
use crate::report::{Criterion, Report, ReportError, SummaryRow};
use serde::Serialize;
use sph_core::{Eos, PressureForm};
use sph_kernels::KernelSetName;
use std::path::PathBuf;

/// The form of the snapshot, g(r) and time plots (the CSVs have every form).
const PLOTTED_FORM: PressureForm = PressureForm::DensityWeighted;
/// The colour scale of the snapshots (nearest-neighbour distance over dx): blue at 0, red at
/// 1.1, a little above the tension block's starting 1.05.
const SNAPSHOT_RANGE: std::ops::Range<f64> = 0.0..1.1;

/// One row of `clustering.csv`: one sample of one run.
#[derive(Debug, Serialize)]
struct SampleRow {
    scene: &'static str,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    step: u64,
    time: f64,
    acoustic_times: f64,
    nn_min_over_dx: f64,
    nn_p1_over_dx: f64,
    nn_p5_over_dx: f64,
    close_fraction: f64,
    close_pairs: usize,
}

/// One row of `clustering_runs.csv`.
#[derive(Debug, Serialize)]
struct RunRow {
    scene: &'static str,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    fluid_particles: usize,
    dx: f64,
    end_time: f64,
    reached_time: f64,
    completed: bool,
    failure_step: Option<u64>,
    max_close_fraction: f64,
    clusters: bool,
    final_nn_min_over_dx: f64,
    final_nn_p1_over_dx: f64,
    final_nn_p5_over_dx: f64,
    final_close_fraction: f64,
    final_close_pairs: usize,
    failure: String,
}

/// One row of `clustering_pair_correlation.csv`.
#[derive(Debug, Serialize)]
struct PairCorrelationRow {
    scene: &'static str,
    kernel_set: &'static str,
    form: &'static str,
    eos: &'static str,
    r_low_over_dx: f64,
    r_high_over_dx: f64,
    g: f64,
    /// The number density n0 of the normalisation `g_k = C_k / (N_f n0 pi (r_{k+1}^2 - r_k^2))`.
    n0_per_m2: f64,
}

/// One row of `clustering_nn_histogram.csv`: the three forms pooled.
#[derive(Debug, Serialize)]
struct HistogramRow {
    scene: &'static str,
    kernel_set: &'static str,
    eos: &'static str,
    nn_low_over_dx: f64,
    nn_high_over_dx: f64,
    fraction: f64,
}

/// Writes the tables, plots and summary rows.
pub fn write_clustering_report(
    report: &Report,
    study: &ClusteringStudy,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = vec![
        report.write_csv("clustering.csv", sample_rows(study))?,
        report.write_csv("clustering_runs.csv", study.runs.iter().map(run_row))?,
        report.write_csv(
            "clustering_pair_correlation.csv",
            pair_correlation_rows(study),
        )?,
        report.write_csv("clustering_nn_histogram.csv", histogram_rows(study))?,
    ];
    files.extend(report.save_figure("clustering_nn_histograms", &histogram_figure(study))?);
    files.extend(report.save_figure("clustering_fraction", &fraction_figure(study))?);
    files.extend(report.save_figure(
        "clustering_pair_correlation",
        &pair_correlation_figure(study),
    )?);
    for scene in SceneKind::ALL {
        if let Some(figure) = snapshot_figure(study, scene) {
            let stem = format!("clustering_snapshots_{}", scene.as_str().replace('-', "_"));
            files.extend(report.save_figure(&stem, &figure)?);
        }
    }
    files.push(report.update_summary(SECTION, &summary_rows(study))?);
    Ok(files)
}

fn names(run: &ClusteringRun) -> (&'static str, &'static str, &'static str, &'static str) {
    let c = &run.case.configuration;
    (
        run.case.scene.as_str(),
        c.kernel_set_name(),
        c.form_name(),
        c.eos_name(),
    )
}

fn sample_rows(study: &ClusteringStudy) -> Vec<SampleRow> {
    study
        .runs
        .iter()
        .flat_map(|run| {
            let (scene, kernel_set, form, eos) = names(run);
            run.samples.iter().map(move |s| SampleRow {
                scene,
                kernel_set,
                form,
                eos,
                step: s.step,
                time: s.time,
                acoustic_times: s.time / run.acoustic_time,
                nn_min_over_dx: s.statistics.min,
                nn_p1_over_dx: s.statistics.p1,
                nn_p5_over_dx: s.statistics.p5,
                close_fraction: s.statistics.close_fraction,
                close_pairs: s.statistics.close_pairs,
            })
        })
        .collect()
}

fn run_row(run: &ClusteringRun) -> RunRow {
    let (scene, kernel_set, form, eos) = names(run);
    let last = run.last();
    RunRow {
        scene,
        kernel_set,
        form,
        eos,
        fluid_particles: run.fluid_particles,
        dx: run.dx,
        end_time: run.end_time,
        reached_time: last.time,
        completed: run.failure.is_none(),
        failure_step: run.failure.as_ref().map(|f| f.step),
        max_close_fraction: run.max_close_fraction(),
        clusters: run.clusters(),
        final_nn_min_over_dx: last.statistics.min,
        final_nn_p1_over_dx: last.statistics.p1,
        final_nn_p5_over_dx: last.statistics.p5,
        final_close_fraction: last.statistics.close_fraction,
        final_close_pairs: last.statistics.close_pairs,
        failure: run
            .failure
            .as_ref()
            .map_or(String::new(), |f| f.message.clone()),
    }
}

fn pair_correlation_rows(study: &ClusteringStudy) -> Vec<PairCorrelationRow> {
    study
        .runs
        .iter()
        .flat_map(|run| {
            let (scene, kernel_set, form, eos) = names(run);
            run.pair_correlation
                .iter()
                .enumerate()
                .map(move |(k, &g)| PairCorrelationRow {
                    scene,
                    kernel_set,
                    form,
                    eos,
                    r_low_over_dx: k as f64 * BIN_WIDTH,
                    r_high_over_dx: (k + 1) as f64 * BIN_WIDTH,
                    g,
                    n0_per_m2: run.number_density,
                })
        })
        .collect()
}

/// The end-state nearest-neighbour distances of a set in one scene and equation of state,
/// its three forms pooled, as a histogram of [`HISTOGRAM_BINS`] bins.
fn pooled_histogram(
    study: &ClusteringStudy,
    scene: SceneKind,
    eos: Eos,
    set: KernelSetName,
) -> Vec<f64> {
    let pooled: Vec<f64> = study
        .of(scene, eos)
        .filter(|r| r.case.configuration.kernel_set == set)
        .flat_map(|r| r.end_nearest.iter().copied())
        .collect();
    histogram(&pooled, BIN_WIDTH, HISTOGRAM_BINS)
}

fn histogram_rows(study: &ClusteringStudy) -> Vec<HistogramRow> {
    let mut rows = Vec::new();
    for (scene, eos) in study.scene_eoses() {
        for &set in &study.config.kernel_sets {
            let fractions = pooled_histogram(study, scene, eos, set);
            rows.extend(
                fractions
                    .iter()
                    .enumerate()
                    .map(|(k, &fraction)| HistogramRow {
                        scene: scene.as_str(),
                        kernel_set: set.as_str(),
                        eos: eos_name(eos),
                        nn_low_over_dx: k as f64 * BIN_WIDTH,
                        nn_high_over_dx: (k + 1) as f64 * BIN_WIDTH,
                        fraction,
                    }),
            );
        }
    }
    rows
}

/// The palette index of a kernel set, so that a set keeps its colour in every plot.
fn set_colour(set: KernelSetName) -> usize {
    KernelSetName::ALL
        .iter()
        .position(|&s| s == set)
        .unwrap_or(0)
}

/// One panel per kernel set, one step curve per scene and equation of state.
fn histogram_figure(study: &ClusteringStudy) -> Figure {
    let pairs = study.scene_eoses();
    let panels = study
        .config
        .kernel_sets
        .iter()
        .map(|&set| Panel {
            title: format!("{set}: nearest neighbours at the end (three forms pooled)"),
            x_label: "nearest-neighbour distance / dx (last bin: 1.45 and beyond)".into(),
            y_label: "fraction of fluid particles per 0.05 dx".into(),
            series: pairs
                .iter()
                .enumerate()
                .map(|(colour, &(scene, eos))| Series {
                    label: format!("{}, {}", scene.as_str(), eos_name(eos)),
                    points: steps(&pooled_histogram(study, scene, eos, set)),
                    colour,
                })
                .collect(),
            // The unperturbed lattices (all in one bin) reach 1: clipped, so that the spread
            // of the others shows (the CSV has every bin).
            y_range: Some(0.0..0.6),
            ..Panel::default()
        })
        .collect();
    Figure {
        title: "Nearest-neighbour histograms per kernel set".into(),
        panels,
        columns: 2,
    }
}

/// A histogram as the corners of its step curve.
fn steps(fractions: &[f64]) -> Vec<(f64, f64)> {
    fractions
        .iter()
        .enumerate()
        .flat_map(|(k, &f)| [(k as f64 * BIN_WIDTH, f), ((k + 1) as f64 * BIN_WIDTH, f)])
        .collect()
}

/// The runs of [`PLOTTED_FORM`] in one scene and equation of state, one per kernel set.
fn plotted(
    study: &ClusteringStudy,
    scene: SceneKind,
    eos: Eos,
) -> impl Iterator<Item = &ClusteringRun> {
    study
        .of(scene, eos)
        .filter(|r| r.case.configuration.form == PLOTTED_FORM)
}

/// One panel per scene and equation of state, the clustering fraction against time per set.
fn fraction_figure(study: &ClusteringStudy) -> Figure {
    let panels = study
        .scene_eoses()
        .into_iter()
        .map(|(scene, eos)| Panel {
            title: format!("{}, {}, form A", scene.as_str(), eos_name(eos)),
            x_label: "t c / h".into(),
            y_label: "fraction with a neighbour < 0.5 dx".into(),
            series: plotted(study, scene, eos)
                .map(|run| Series {
                    label: run.case.configuration.kernel_set_name().into(),
                    points: run
                        .samples
                        .iter()
                        .map(|s| (s.time / run.acoustic_time, s.statistics.close_fraction))
                        .collect(),
                    colour: set_colour(run.case.configuration.kernel_set),
                })
                .collect(),
            y_range: Some(0.0..1.0),
            reference: Some((CLUSTERED_FRACTION, "clusters above".into())),
            ..Panel::default()
        })
        .collect();
    Figure {
        title: "Clustering over time (density-weighted form)".into(),
        panels,
        columns: 2,
    }
}

/// One panel per scene and equation of state, g(r) at the end per set.
fn pair_correlation_figure(study: &ClusteringStudy) -> Figure {
    let panels = study
        .scene_eoses()
        .into_iter()
        .map(|(scene, eos)| Panel {
            title: format!("{}, {}, form A", scene.as_str(), eos_name(eos)),
            x_label: "r / dx".into(),
            y_label: "g(r) (per the starting lattice's density)".into(),
            series: plotted(study, scene, eos)
                .map(|run| Series {
                    label: run.case.configuration.kernel_set_name().into(),
                    points: steps(&run.pair_correlation),
                    colour: set_colour(run.case.configuration.kernel_set),
                })
                .collect(),
            ..Panel::default()
        })
        .collect();
    Figure {
        title: "Pair correlation at the end (density-weighted form)".into(),
        panels,
        columns: 2,
    }
}

/// The end states of one scene, one column per kernel set and one row per equation of
/// state, particles coloured by their nearest-neighbour distance; `None` if it did not run.
fn snapshot_figure(study: &ClusteringStudy, scene: SceneKind) -> Option<MapFigure> {
    let panels: Vec<ColourMap> = study
        .scene_eoses()
        .into_iter()
        .filter(|&(s, _)| s == scene)
        .flat_map(|(_, eos)| plotted(study, scene, eos))
        .map(|run| {
            let c = &run.case.configuration;
            let stopped = run
                .failure
                .as_ref()
                .map_or(String::new(), |f| format!(", blew up at step {}", f.step));
            ColourMap {
                title: format!(
                    "{}, {}: {:.0} % < 0.5 dx at t c/h = {:.0}{stopped}",
                    c.kernel_set_name(),
                    c.eos_name(),
                    100.0 * run.last().statistics.close_fraction,
                    run.last().time / run.acoustic_time,
                ),
                points: run
                    .end_positions
                    .iter()
                    .zip(&run.end_nearest)
                    .map(|(x, &nn)| (x.x, x.y, nn))
                    .collect(),
                range: SNAPSHOT_RANGE,
                value_label: "nearest neighbour / dx".into(),
            }
        })
        .collect();
    (!panels.is_empty()).then(|| MapFigure {
        title: format!(
            "{} at the end, coloured by nearest-neighbour distance (density-weighted form)",
            scene.as_str()
        ),
        panels,
        columns: study.config.kernel_sets.len(),
    })
}

/// Whether a case is the control: the tension block with the clamped law, which has no
/// tension.
fn is_control(scene: SceneKind, eos: Eos) -> bool {
    scene == SceneKind::Tension && eos.clamps_tension()
}

fn summary_rows(study: &ClusteringStudy) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = study
        .scene_eoses()
        .into_iter()
        .flat_map(|(scene, eos)| {
            study
                .config
                .kernel_sets
                .iter()
                .map(move |&set| case_row(study, scene, eos, set))
        })
        .collect();
    rows.extend(control_rows(study));
    rows.extend(claim_rows(study));
    rows
}

/// The largest clustering fraction of one set in one case, the worst of its forms, with
/// the form that reached it and the runs that blew up.
fn case_row(study: &ClusteringStudy, scene: SceneKind, eos: Eos, set: KernelSetName) -> SummaryRow {
    let runs: Vec<&ClusteringRun> = study
        .of(scene, eos)
        .filter(|r| r.case.configuration.kernel_set == set)
        .collect();
    let worst = study.worst_close_fraction(scene, eos, set);
    // The form that reached the worst fraction, where any particle came that close.
    let worst_form = runs
        .iter()
        .filter(|r| {
            let fraction = r.max_close_fraction();
            fraction > 0.0 || fraction.is_nan()
        })
        .max_by(|a, b| a.max_close_fraction().total_cmp(&b.max_close_fraction()))
        .map_or(String::new(), |r| {
            format!("worst form {}; ", r.case.configuration.form_name())
        });
    let failures: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let f = r.failure.as_ref()?;
            Some(format!(
                "{} at t = {:.3} s",
                r.case.configuration.form_name(),
                f.time
            ))
        })
        .collect();
    let failures = if failures.is_empty() {
        "none blew up".to_owned()
    } else {
        format!(
            "{} of {} blew up: {}",
            failures.len(),
            runs.len(),
            failures.join(", ")
        )
    };
    let particles = runs.first().map_or(0, |r| r.fluid_particles);
    SummaryRow::finding(
        SECTION,
        format!(
            "largest clustering fraction (fluid particles with a neighbour closer than 0.5 \
             dx), worst of the forms: {}, {particles} fluid particles, {}, {set}",
            scene.as_str(),
            eos_name(eos)
        ),
        worst,
        "",
        format!("{worst_form}{failures}; a run clusters above {CLUSTERED_FRACTION}"),
    )
}

/// The control: without tension (the clamped law) the tension block does not cluster, so
/// the clustering of the linear law is the tension's. Two conditions, a row each: no run
/// clusters (its largest fraction at most [`CLUSTERED_FRACTION`]; NaN fails), and every run
/// completes.
fn control_rows(study: &ClusteringStudy) -> Vec<SummaryRow> {
    let control: Vec<&ClusteringRun> = study
        .runs
        .iter()
        .filter(|r| is_control(r.case.scene, r.case.configuration.eos))
        .collect();
    if control.is_empty() {
        return Vec::new();
    }
    let worst = crate::report::max_nan(control.iter().map(|r| r.max_close_fraction()));
    let blown = control.iter().filter(|r| r.failure.is_some()).count();
    vec![
        SummaryRow::judged(
            SECTION,
            "control: largest clustering fraction of the tension block with the clamped law (no \
             tension), every set and form",
            worst,
            "",
            Criterion::at_most(CLUSTERED_FRACTION),
            "without tension no set may cluster: the linear law's clustering is the tension's",
        ),
        SummaryRow::judged(
            SECTION,
            format!(
                "control: runs of the tension block with the clamped law that blew up, of {}",
                control.len()
            ),
            blown as f64,
            "",
            Criterion::at_most(0.0),
            "every control run must complete",
        ),
    ]
}

/// The verdict on the notes' claim, by the rule of the module documentation: over the cases
/// (scene and equation of state, the control left out) in which poly6-only clusters, muller
/// avoids clustering if none of its forms clusters; supported if it does in all of them, not
/// supported if in none, mixed otherwise. Two findings: the cases muller avoids clustering
/// in (the verdict's figure), and those it clusters less than poly6-only in.
fn claim_rows(study: &ClusteringStudy) -> [SummaryRow; 2] {
    let worst = |scene, eos, set| study.worst_close_fraction(scene, eos, set);
    let clusters = |fraction: f64| fraction.is_nan() || fraction > CLUSTERED_FRACTION;
    let tested: Vec<(SceneKind, Eos)> = study
        .scene_eoses()
        .into_iter()
        .filter(|&(scene, eos)| !is_control(scene, eos))
        .filter(|&(scene, eos)| clusters(worst(scene, eos, KernelSetName::Poly6Only)))
        .collect();
    let avoided = tested
        .iter()
        .filter(|&&(scene, eos)| !clusters(worst(scene, eos, KernelSetName::Muller)))
        .count();
    let verdict = match (avoided, tested.len() - avoided) {
        (0, 0) => "not tested (poly6-only clustered nowhere)",
        (_, 0) => "supported",
        (0, _) => "not supported",
        _ => "mixed",
    };
    let less = tested
        .iter()
        .filter(|&&(s, e)| {
            worst(s, e, KernelSetName::Muller) < worst(s, e, KernelSetName::Poly6Only)
        })
        .count();
    let (low, high) = verdict_range(study);
    let claim = "notes' claim, the muller set's spiky gradient \"avoids clustering\"";
    [
        SummaryRow::finding(
            SECTION,
            format!(
                "{claim}: cases where muller avoids clustering (no form clusters), of the {} \
                 where poly6-only clusters",
                tested.len()
            ),
            avoided as f64,
            "",
            format!(
                "**{verdict}** (supported if in all, not supported if in none); the same for \
                 any threshold in [{low:.3}, {high:.3})"
            ),
        ),
        SummaryRow::finding(
            SECTION,
            format!(
                "{claim}: cases where muller's worst fraction is below poly6-only's, of the {}",
                tested.len()
            ),
            less as f64,
            "",
            "not the rule's figure: muller may cluster less than poly6-only and still cluster",
        ),
    ]
}

/// The range of thresholds around [`CLUSTERED_FRACTION`] within which no worst-form
/// fraction of muller or poly6-only (in any non-control case) crosses it, so the verdict
/// stays the same: from the largest such fraction at or below the threshold (0 if none) to
/// the smallest above it (1 if none).
fn verdict_range(study: &ClusteringStudy) -> (f64, f64) {
    let fractions: Vec<f64> = study
        .scene_eoses()
        .into_iter()
        .filter(|&(scene, eos)| !is_control(scene, eos))
        .flat_map(|(scene, eos)| {
            [KernelSetName::Muller, KernelSetName::Poly6Only]
                .map(|set| study.worst_close_fraction(scene, eos, set))
        })
        .filter(|f| !f.is_nan())
        .collect();
    let low = fractions
        .iter()
        .copied()
        .filter(|&f| f <= CLUSTERED_FRACTION)
        .fold(0.0, f64::max);
    let high = fractions
        .iter()
        .copied()
        .filter(|&f| f > CLUSTERED_FRACTION)
        .fold(1.0, f64::min);
    (low, high)
}
