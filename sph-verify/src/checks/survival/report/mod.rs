//! The survival check's tables, plots and summary rows: one module per study, and what they
//! share (the columns of a settling run, colours, number formats).

mod calibration;
mod eos;
mod mass_curve;
mod rescaling;
mod self_contribution;
mod too_dense;

pub use calibration::write_calibration;
pub use eos::write_eos;
pub use mass_curve::write_mass_curve;
pub use rescaling::write_rescaling;
pub use self_contribution::write_self_contribution;
pub use too_dense::write_too_dense;

use super::{LitreColumn, Outcome, RHO0, SettlingRun};
use crate::checks::dynamics::configuration::eos_name;
use serde::Serialize;
use sph_core::params::STANDARD_GRAVITY;
use sph_core::survival::calibration::Settled;
use sph_core::survival::sound_speed::free_fall_speed;
use sph_kernels::KernelSetName;

/// The error message of a failed run ("" for none).
fn failure<T>(result: &Result<T, String>) -> String {
    result.as_ref().err().cloned().unwrap_or_default()
}

/// `rho0 g H` of a settled run's own column (Pa).
fn pressure_scale(s: &Settled) -> f64 {
    RHO0 * STANDARD_GRAVITY * s.initial_height
}

/// The palette index of a kernel set, so that a set keeps its colour in every plot.
fn set_colour(set: KernelSetName) -> usize {
    KernelSetName::ALL
        .iter()
        .position(|&s| s == set)
        .unwrap_or(0)
}

/// One quantity of a bar chart: its label, an optional reference line, and how to read it
/// from a run's state `T`.
struct Metric<'a, T> {
    label: &'a str,
    reference: Option<(f64, String)>,
    value: Box<dyn Fn(&T) -> f64 + 'a>,
}

impl<'a, T> Metric<'a, T> {
    fn new(label: &'a str, value: impl Fn(&T) -> f64 + 'a) -> Self {
        Self {
            label,
            reference: None,
            value: Box::new(value),
        }
    }

    /// The same with a reference line at `value`, labelled `text`.
    fn with_reference(self, value: f64, text: impl Into<String>) -> Self {
        Self {
            reference: Some((value, text.into())),
            ..self
        }
    }
}

/// The distinct kernel sets of `sets`, in their order (a study's runs' sets).
fn distinct_sets(sets: impl IntoIterator<Item = KernelSetName>) -> Vec<KernelSetName> {
    let mut distinct = Vec::new();
    for set in sets {
        if !distinct.contains(&set) {
            distinct.push(set);
        }
    }
    distinct
}

/// The dimensionless figures of a settling run, NaN for a failed one: the last columns of
/// the settling-run tables.
#[derive(Debug, Clone, Copy, Serialize)]
struct SettledFigures {
    mean_density_ratio: f64,
    mean_pressure_over_rho0_g_h: f64,
    pressure_error: f64,
    settled_height_over_h: f64,
    escaped_fraction: f64,
    max_speed: f64,
    max_speed_over_free_fall: f64,
    steps: Option<u64>,
}

impl SettledFigures {
    fn of(result: &Result<Settled, String>) -> Self {
        match result {
            Ok(s) => Self::of_settled(s),
            Err(_) => Self {
                mean_density_ratio: f64::NAN,
                mean_pressure_over_rho0_g_h: f64::NAN,
                pressure_error: f64::NAN,
                settled_height_over_h: f64::NAN,
                escaped_fraction: f64::NAN,
                max_speed: f64::NAN,
                max_speed_over_free_fall: f64::NAN,
                steps: None,
            },
        }
    }

    fn of_settled(s: &Settled) -> Self {
        Self {
            mean_density_ratio: s.mean_density_ratio,
            mean_pressure_over_rho0_g_h: s.mean_pressure / pressure_scale(s),
            pressure_error: s.pressure_error,
            settled_height_over_h: s.settled_height / s.initial_height,
            escaped_fraction: s.escaped_fraction,
            max_speed: s.max_speed,
            max_speed_over_free_fall: s.max_speed
                / free_fall_speed(STANDARD_GRAVITY, s.initial_height),
            steps: Some(s.steps),
        }
    }
}

/// The first columns of the settling-run tables (too dense, mass curve, EOS), before the
/// run's [`SettledFigures`] (the csv crate writes a tuple of flat structs as one row).
#[derive(Debug, Serialize)]
struct SettlingRow {
    kernel_set: KernelSetName,
    sound_speed_rule: &'static str,
    sound_speed: f64,
    g_h_over_c2: f64,
    eos: &'static str,
    mass_over_lattice: f64,
    mass: f64,
    outcome: &'static str,
    failure: String,
}

/// A settling run's row: its case, then its figures.
fn settling_row(column: &LitreColumn, run: &SettlingRun) -> (SettlingRow, SettledFigures) {
    let c = run.case.sound_speed.value(column);
    let row = SettlingRow {
        kernel_set: run.case.kernel_set,
        sound_speed_rule: run.case.sound_speed.as_str(),
        sound_speed: c,
        g_h_over_c2: STANDARD_GRAVITY * column.height() / (c * c),
        eos: eos_name(run.case.eos),
        mass_over_lattice: run.case.mass_factor,
        mass: run.case.mass_factor * run.lattice_mass,
        outcome: Outcome::of(&run.result).as_str(),
        failure: failure(&run.result),
    };
    (row, SettledFigures::of(&run.result))
}

/// `(group, member)` pairs as "group: member, member; group: member", the groups in the
/// order they first appear ("" for none): a summary note.
fn grouped_text(pairs: impl IntoIterator<Item = (String, String)>) -> String {
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for (group, member) in pairs {
        match groups.iter_mut().find(|g| g.0 == group) {
            Some(found) => found.1.push(member),
            None => groups.push((group, vec![member])),
        }
    }
    groups
        .iter()
        .map(|(group, members)| format!("{group}: {}", members.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The runs among `runs` that did not settle, grouped by how they ended, for a summary
/// note: "escaped: poly6-only (10 %); failed (blow-up): muller" ("" if every run settled).
/// `label` names a run in its group.
fn unsettled_note<'a>(
    runs: impl IntoIterator<Item = &'a SettlingRun>,
    label: impl Fn(&SettlingRun) -> String,
) -> String {
    grouped_text(runs.into_iter().filter_map(|run| {
        Some(match (&run.result, Outcome::of(&run.result)) {
            (_, Outcome::Settled) => return None,
            (Ok(s), Outcome::Escaped) => (
                "escaped".to_owned(),
                format!("{} ({:.0} %)", label(run), 100.0 * s.escaped_fraction),
            ),
            (Err(reason), _) => (format!("failed ({})", failure_kind(reason)), label(run)),
            (Ok(_), other) => (other.as_str().to_owned(), label(run)),
        })
    }))
}

/// A short name for a failure's message: "blow-up", "no interior" or the message.
fn failure_kind(reason: &str) -> String {
    if reason.contains("blow-up") {
        "blow-up".into()
    } else if reason.contains("no interior") {
        "no interior particles left".into()
    } else {
        reason.into()
    }
}

/// The smallest and largest of the finite `values` (`None` if there are none).
fn extremes(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |range, v| match range {
            None => Some((v, v)),
            Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
        })
}

/// `lo to hi` of the finite `values` with `digits` decimals, one figure if both read the
/// same ("none" if there are none).
fn range_text(values: impl IntoIterator<Item = f64>, digits: usize) -> String {
    extremes(values).map_or("none".into(), |(lo, hi)| {
        let (lo, hi) = (format!("{lo:.digits$}"), format!("{hi:.digits$}"));
        if lo == hi {
            lo
        } else {
            format!("{lo} to {hi}")
        }
    })
}
