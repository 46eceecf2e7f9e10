//! The bench plot: ns per fluid particle against the fluid particle count, log-log, one
//! line per pass or peer, on 2 threads: the neighbour structures, the passes and the steps
//! (each with the limit pass, the floor), in 3D and in 2D.
//!
//! The engine's passes and step are drawn for the `cubic` set only (the block's; the other
//! kernel sets are in the CSV and would add near-identical lines); the neighbour structures
//! and the peers for every variant.

use crate::THREADS;
use crate::report::table::{BenchRow, LIMIT_GROUP, LIMIT_VARIANTS, SOLVER_STEP_GROUP, STEP_GROUP};
use sph_core::kernels::KernelSetName;
use sph_verify::plot::{LogLogFigure, LogLogPanel, Panel, Series};
use std::collections::{BTreeMap, BTreeSet};

/// The kernel set of the engine's lines.
pub const PLOTTED_SET: &str = "cubic";

/// Height of one legend row as a fraction of a panel's plotting height (12 px type in
/// about 300 px), for the headroom above the curves that keeps the legend off them.
const LEGEND_ROW: f64 = 0.055;

/// The three columns of the plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    /// `neighbour_*`, and the limit pass over the list (the one over the grid is the
    /// `neighbour_query`/`grid` line already).
    Neighbours,
    /// The engine's density, wall and acceleration passes, with the limit pass.
    Passes,
    /// The full steps, ours (per kernel set and per pressure solver) and the peers', with the
    /// limit pass.
    Steps,
}

impl Part {
    const ALL: [Part; 3] = [Part::Neighbours, Part::Passes, Part::Steps];

    fn title(self) -> &'static str {
        match self {
            Self::Neighbours => "neighbour structures",
            Self::Passes => "passes",
            Self::Steps => "steps",
        }
    }

    /// True if the panel shows `group`/`variant`; `limit` is the limit pass variant the
    /// passes are compared with.
    fn shows(self, group: &str, variant: &str, limit: &str) -> bool {
        match (self, group) {
            (Self::Neighbours, LIMIT_GROUP) => variant != "grid",
            (_, LIMIT_GROUP) => variant == limit,
            (Self::Neighbours, g) => g.starts_with("neighbour_"),
            (Self::Steps, g) => is_step(g),
            (Self::Passes, g) => !g.starts_with("neighbour_") && !is_step(g),
        }
    }
}

/// True for the groups of full steps.
fn is_step(group: &str) -> bool {
    group == STEP_GROUP || group == SOLVER_STEP_GROUP
}

/// True for the rows the plot draws (at any size and thread count).
fn is_plotted(row: &BenchRow) -> bool {
    let variant = row.measurement.variant.as_str();
    variant == PLOTTED_SET || variant.parse::<KernelSetName>().is_err()
}

/// The figure: 3D (top) and 2D (bottom), neighbour structures, passes and steps (left to
/// right), at the largest thread count; a panel with nothing measured but the limit pass is
/// left out.
pub fn figure(rows: &[BenchRow]) -> LogLogFigure {
    let threads = THREADS[THREADS.len() - 1];
    // One colour per line, the same in every panel.
    let labels: Vec<String> = rows
        .iter()
        .filter(|r| is_plotted(r))
        .map(label)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    // The limit pass the table divides by: over the list where it was measured.
    let limit = |dim: usize| {
        let measured = |v: &&str| {
            rows.iter().any(|r| {
                let m = &r.measurement;
                m.group == LIMIT_GROUP && m.variant == *v && m.dim == dim
            })
        };
        LIMIT_VARIANTS
            .into_iter()
            .find(measured)
            .unwrap_or(LIMIT_VARIANTS[1])
    };
    let panel = |dim: usize, part: Part| {
        let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for row in rows.iter().filter(|r| {
            let m = &r.measurement;
            let shown = part.shows(&m.group, &m.variant, limit(dim));
            is_plotted(r) && shown && m.dim == dim && m.threads == threads
        }) {
            let point = (row.measurement.n as f64, row.ns_per_particle);
            lines.entry(label(row)).or_default().push(point);
        }
        let y_range = with_legend_room(lines.values().flatten().map(|p| p.1), lines.len());
        let series = lines
            .into_iter()
            .map(|(label, mut points)| {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                let colour = labels.iter().position(|l| *l == label).unwrap_or(0);
                Series {
                    label,
                    points,
                    colour,
                }
            })
            .collect();
        LogLogPanel {
            panel: Panel {
                title: format!("{dim}D block, {threads} threads: {}", part.title()),
                x_label: "fluid particles N".into(),
                y_label: "ns per fluid particle".into(),
                series,
                y_range,
                markers: true,
                ..Panel::default()
            },
        }
    };
    LogLogFigure {
        title: format!(
            "Cost per particle and iteration against N (criterion medians; engine: {PLOTTED_SET} set)"
        ),
        panels: [3, 2]
            .into_iter()
            .flat_map(|dim| Part::ALL.map(|part| panel(dim, part)))
            .filter(|p| {
                p.panel
                    .series
                    .iter()
                    .any(|s| !s.label.starts_with(LIMIT_GROUP))
            })
            .collect(),
        columns: Part::ALL.len(),
    }
}

/// A y range from the data's (widened by 1.2 each way) up to where a legend of `rows` rows
/// fits above the curves, or `None` for no data.
fn with_legend_room(
    values: impl Iterator<Item = f64>,
    rows: usize,
) -> Option<std::ops::Range<f64>> {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let (lo, hi) = (lo / 1.2, hi * 1.2);
    let legend = (LEGEND_ROW * (rows + 1) as f64).min(0.7);
    let decades = (hi / lo).log10().max(0.5) / (1.0 - legend);
    Some(lo..lo * 10_f64.powf(decades))
}

fn label(row: &BenchRow) -> String {
    format!("{} {}", row.measurement.group, row.measurement.variant)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::table::{Measurement, rows};

    #[test]
    fn the_panels_show_the_cubic_set_the_peers_and_the_list_limit() {
        let at = |group: &str, variant: &str, threads: usize| Measurement {
            group: group.into(),
            variant: variant.into(),
            dim: 3,
            n: 8000,
            threads,
            ns_per_iteration: 8e5,
        };
        let rows = rows(
            &[
                at("limit_pass", "grid", 2),
                at("limit_pass", "list", 2),
                at("neighbour_query", "grid", 2),
                at("neighbour_query", "kiddo", 2),
                at("step", "cubic", 2),
                at("step", "wendland-c2", 2),
                at("step", "salva-dfsph", 2),
                at("step", "cubic", 1),
                at("solver_step", "dfsph", 2),
            ],
            |_, _| None,
        );
        let figure = figure(&rows);
        let labels: Vec<Vec<&str>> = figure
            .panels
            .iter()
            .map(|p| p.panel.series.iter().map(|s| s.label.as_str()).collect())
            .collect();
        // No passes were measured and nothing in 2D: two panels (the solver steps are steps,
        // not passes). The grid limit pass is the neighbour_query/grid line, the other kernel
        // sets are left to the CSV, and the one point of each line is the 2-thread one.
        assert_eq!(
            labels,
            [
                vec![
                    "limit_pass list",
                    "neighbour_query grid",
                    "neighbour_query kiddo"
                ],
                vec![
                    "limit_pass list",
                    "solver_step dfsph",
                    "step cubic",
                    "step salva-dfsph"
                ],
            ]
        );
        assert!(
            figure.panels.iter().all(|p| p
                .panel
                .series
                .iter()
                .all(|s| s.points == [(8000.0, 100.0)]))
        );
    }

    #[test]
    fn the_legend_gets_the_room_above_the_curves() {
        // One decade of data and 5 rows: the legend takes 0.33 of the height, so the axis
        // spans 1.158 / 0.67 decades from 100 / 1.2.
        let range = with_legend_room([100.0, 1000.0].into_iter(), 5).unwrap();
        let decades = (range.end / range.start).log10();
        assert!((decades - (1200.0_f64 / (100.0 / 1.2)).log10() / 0.67).abs() < 1e-9);
        assert!(with_legend_room(std::iter::empty(), 3).is_none());
    }
}
