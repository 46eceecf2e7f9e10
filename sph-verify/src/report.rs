//! The report: CSV tables under `results/`, plots under `plots/`, and `results/summary.md`,
//! one row per measured figure of every check that has been run.

use crate::plot::{Drawing, PlotError};
use serde::{Deserialize, Serialize};
use sph_core::PressureForm;
use sph_core::io::{OutputError, ensure_folder, write_atomically};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A table could not be encoded, or the existing summary could not be read back.
    #[error("table {path}: {source}")]
    Table {
        /// The CSV file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
}

/// The palette index of a pressure form, so that a form keeps its colour in every plot.
pub(crate) fn form_colour(form: PressureForm) -> usize {
    PressureForm::ALL
        .iter()
        .position(|&f| f == form)
        .unwrap_or(0)
}

/// The verdict of one summary row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// The measured figure meets its criterion.
    #[serde(rename = "pass")]
    Pass,
    /// The measured figure misses its criterion.
    #[serde(rename = "FAIL")]
    Fail,
    /// A measurement without a pass criterion: the answer to a claim, as measured.
    #[serde(rename = "finding")]
    Finding,
}

impl Verdict {
    /// Pass if `ok`, else fail.
    pub fn from_pass(ok: bool) -> Self {
        if ok { Verdict::Pass } else { Verdict::Fail }
    }

    /// As a table shows it: `pass`, `**FAIL**` (bold, to be seen) or `finding`.
    pub fn as_markdown(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "**FAIL**",
            Verdict::Finding => "finding",
        }
    }
}

/// One row of `summary.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// The check it belongs to (e.g. "kernels").
    pub check: String,
    /// What was measured.
    pub item: String,
    /// The measured figure(s).
    pub measured: String,
    /// The criterion or reference it is judged against.
    pub criterion: String,
    /// Pass, fail or finding.
    pub verdict: Verdict,
}

impl SummaryRow {
    /// A row of `check`.
    pub fn new(
        check: &str,
        item: String,
        measured: String,
        criterion: String,
        verdict: Verdict,
    ) -> Self {
        Self {
            check: check.to_owned(),
            item,
            measured,
            criterion,
            verdict,
        }
    }
}

/// An output folder with `results/` and `plots/` in it.
#[derive(Debug)]
pub struct Report {
    root: PathBuf,
    /// The summary's sections in the order it lists them.
    sections: Vec<&'static str>,
    /// The files each section wrote in this run, for its check's page.
    written: Mutex<BTreeMap<String, Vec<PathBuf>>>,
}

impl Report {
    /// Opens (creating if needed) the report folder `root`, whose summary lists `sections` in
    /// their order (the check registry's, `checks::sections()`) and any other section after
    /// them; says so if the folder cannot be written.
    pub fn new(root: &Path, sections: Vec<&'static str>) -> Result<Self, ReportError> {
        let report = Self {
            root: root.to_owned(),
            sections,
            written: Mutex::default(),
        };
        ensure_folder(&report.results())?;
        ensure_folder(&report.plots())?;
        Ok(report)
    }

    /// The folder of CSV tables and the summary.
    pub fn results(&self) -> PathBuf {
        self.root.join("results")
    }

    /// The folder of plots.
    pub fn plots(&self) -> PathBuf {
        self.root.join("plots")
    }

    /// Records that `section` wrote `files` in this run (the last record of a section wins).
    pub fn record(&self, section: &str, files: &[PathBuf]) {
        let mut written = self.written.lock().unwrap_or_else(|e| e.into_inner());
        written.insert(section.to_owned(), files.to_vec());
    }

    /// The files `section` wrote in this run, in the order it listed them (none if it did
    /// not run).
    pub fn written(&self, section: &str) -> Vec<PathBuf> {
        let written = self.written.lock().unwrap_or_else(|e| e.into_inner());
        written.get(section).cloned().unwrap_or_default()
    }

    /// Every row of the summary so far (`results/summary.csv`), in the summary's order.
    pub fn summary_rows(&self) -> Result<Vec<SummaryRow>, ReportError> {
        self.read_summary(&self.results().join("summary.csv"))
    }

    /// Writes `results/NAME` as CSV with a header from the rows' field names.
    pub fn write_csv<T: Serialize>(
        &self,
        name: &str,
        rows: impl IntoIterator<Item = T>,
    ) -> Result<PathBuf, ReportError> {
        let path = self.results().join(name);
        let table_error = |source| ReportError::Table {
            path: path.clone(),
            source,
        };
        let mut writer = csv::Writer::from_writer(Vec::new());
        for row in rows {
            writer.serialize(row).map_err(table_error)?;
        }
        let bytes = writer
            .into_inner()
            .map_err(|e| table_error(e.into_error().into()))?;
        write_atomically(&path, |w| w.write_all(&bytes))?;
        Ok(path)
    }

    /// Draws `plots/STEM.png` and `plots/STEM.svg`.
    pub fn save_figure(
        &self,
        stem: &str,
        figure: &impl Drawing,
    ) -> Result<[PathBuf; 2], ReportError> {
        Ok(figure.save(&self.plots().join(stem))?)
    }

    /// Replaces the rows of `check` in the summary (kept in `results/summary.csv`, so that
    /// running one check keeps the others' rows), orders the rows by their section's place in
    /// the report's sections (checks run one at a time in any order give the summary of
    /// `all`) and rewrites `results/summary.md`.
    pub fn update_summary(&self, check: &str, rows: &[SummaryRow]) -> Result<PathBuf, ReportError> {
        let table = self.results().join("summary.csv");
        let mut all: Vec<SummaryRow> = self.read_summary(&table)?;
        all.retain(|row| row.check != check);
        all.extend_from_slice(rows);
        all.sort_by_key(|row| self.section_rank(&row.check));
        self.write_csv("summary.csv", &all)?;
        let path = self.results().join("summary.md");
        let markdown = summary_markdown(&all);
        write_atomically(&path, |w| w.write_all(markdown.as_bytes()))?;
        Ok(path)
    }

    /// The position of `section` in the report's sections; after all of them if it is not
    /// one.
    fn section_rank(&self, section: &str) -> usize {
        self.sections
            .iter()
            .position(|&s| s == section)
            .unwrap_or(usize::MAX)
    }

    fn read_summary(&self, table: &Path) -> Result<Vec<SummaryRow>, ReportError> {
        if !table.exists() {
            return Ok(Vec::new());
        }
        let table_error = |source| ReportError::Table {
            path: table.to_owned(),
            source,
        };
        csv::Reader::from_path(table)
            .map_err(table_error)?
            .deserialize()
            .collect::<Result<_, _>>()
            .map_err(table_error)
    }
}

/// The summary as a Markdown table, rows in the order given.
pub fn summary_markdown(rows: &[SummaryRow]) -> String {
    let mut md = String::from(
        "# sph-lab verification summary\n\n\
         Generated by `cargo run --release -p sph-verify`. `finding` marks a measurement \
         that answers a claim without a pass criterion.\n\n\
         | check | item | measured | criterion | verdict |\n|---|---|---|---|---|\n",
    );
    for row in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            row.check,
            row.item,
            row.measured,
            row.criterion,
            row.verdict.as_markdown()
        );
    }
    md
}

/// The largest of `values`, NaN if any value is NaN or there are none: a NaN figure (or no
/// figure at all) must not pass as small ([`f64::max`] drops NaN, and a fold from zero or
/// minus infinity turns an empty or all-NaN list into a passing number).
pub(crate) fn max_nan(values: impl IntoIterator<Item = f64>) -> f64 {
    extreme_nan(values, f64::max)
}

/// The smallest of `values`, NaN if any value is NaN or there are none: a NaN figure (or no
/// figure at all) must not pass as large ([`f64::min`] drops NaN, and a fold from infinity
/// turns an empty or all-NaN list into infinity, which passes any "must exceed" bound).
pub(crate) fn min_nan(values: impl IntoIterator<Item = f64>) -> f64 {
    extreme_nan(values, f64::min)
}

/// `values` folded with `pick`, NaN if any value is NaN or there are none.
fn extreme_nan(values: impl IntoIterator<Item = f64>, pick: fn(f64, f64) -> f64) -> f64 {
    let mut values = values.into_iter();
    let Some(first) = values.next() else {
        return f64::NAN;
    };
    values.fold(first, |m, v| {
        if m.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            pick(m, v)
        }
    })
}
