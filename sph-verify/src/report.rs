//! The report: CSV tables under `results/`, plots under `plots/`, and `results/summary.md`,
//! one row per measured figure of every check that has been run.

use crate::plot::{Drawing, PlotError};
use serde::{Deserialize, Serialize};
use sph_core::PressureForm;
use sph_core::io::{OutputError, ensure_folder, write_atomically};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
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

/// How a summary row's value must compare with its bound to pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    /// `value < bound`.
    #[serde(rename = "<")]
    Below,
    /// `value <= bound`.
    #[serde(rename = "<=")]
    AtMost,
    /// `value > bound`.
    #[serde(rename = ">")]
    Above,
    /// `value >= bound`.
    #[serde(rename = ">=")]
    AtLeast,
}

impl Comparison {
    /// Whether `value` compares with `bound` as required; never for a NaN value or bound,
    /// so that a figure that could not be measured fails.
    ///
    /// ```
    /// use sph_verify::report::Comparison;
    /// assert!(Comparison::Below.holds(0.5, 1.0));
    /// assert!(!Comparison::Below.holds(1.0, 1.0));
    /// assert!(Comparison::AtMost.holds(1.0, 1.0));
    /// assert!(!Comparison::AtLeast.holds(f64::NAN, 0.0));
    /// ```
    pub fn holds(self, value: f64, bound: f64) -> bool {
        match self {
            Comparison::Below => value < bound,
            Comparison::AtMost => value <= bound,
            Comparison::Above => value > bound,
            Comparison::AtLeast => value >= bound,
        }
    }

    /// The comparison's symbol, as `summary.csv` writes it.
    pub fn symbol(self) -> &'static str {
        match self {
            Comparison::Below => "<",
            Comparison::AtMost => "<=",
            Comparison::Above => ">",
            Comparison::AtLeast => ">=",
        }
    }
}

/// A pass criterion: the bound a value must meet, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// How the value must compare with the bound.
    pub comparison: Comparison,
    /// The bound, in the row's unit.
    pub bound: f64,
}

impl Criterion {
    /// The value must be below `bound`.
    pub fn below(bound: f64) -> Self {
        Self {
            comparison: Comparison::Below,
            bound,
        }
    }

    /// The value must be at most `bound`.
    pub fn at_most(bound: f64) -> Self {
        Self {
            comparison: Comparison::AtMost,
            bound,
        }
    }

    /// The value must be above `bound`.
    pub fn above(bound: f64) -> Self {
        Self {
            comparison: Comparison::Above,
            bound,
        }
    }

    /// The value must be at least `bound`.
    pub fn at_least(bound: f64) -> Self {
        Self {
            comparison: Comparison::AtLeast,
            bound,
        }
    }

    /// Whether `value` meets the criterion (never for NaN).
    pub fn holds(self, value: f64) -> bool {
        self.comparison.holds(value, self.bound)
    }
}

/// One row of the summary: one measured figure, typed, so that tests assert on the number
/// and the Markdown is rendered from it. A row with a criterion is judged by it
/// ([`SummaryRow::judged`]); a row without one is a finding ([`SummaryRow::finding`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// The section it belongs to (e.g. "kernels").
    pub check: String,
    /// What was measured.
    pub item: String,
    /// The measured figure (NaN if it could not be measured).
    pub value: f64,
    /// The figure's unit ("" for a pure number).
    pub unit: String,
    /// How the figure must compare with the bound; none for a finding.
    pub comparison: Option<Comparison>,
    /// The bound it is judged against, in the same unit; none for a finding.
    pub bound: Option<f64>,
    /// Pass, fail or finding: from the value and the criterion.
    pub verdict: Verdict,
    /// A short note: what the figure means, or where it comes from.
    pub text: String,
}

impl SummaryRow {
    /// A row of section `check` judged against `criterion`: it passes if `value` meets it,
    /// and a NaN value fails.
    ///
    /// ```
    /// use sph_verify::report::{Criterion, SummaryRow, Verdict};
    /// let row = SummaryRow::judged("kernels", "max abs(I - 1)", 1e-16, "", Criterion::below(1e-10), "");
    /// assert_eq!(row.verdict, Verdict::Pass);
    /// let row = SummaryRow::judged("kernels", "max abs(I - 1)", 1e-3, "", Criterion::below(1e-10), "");
    /// assert_eq!(row.verdict, Verdict::Fail);
    /// ```
    pub fn judged(
        check: &str,
        item: impl Into<String>,
        value: f64,
        unit: &str,
        criterion: Criterion,
        text: impl Into<String>,
    ) -> Self {
        Self {
            check: check.to_owned(),
            item: item.into(),
            value,
            unit: unit.to_owned(),
            comparison: Some(criterion.comparison),
            bound: Some(criterion.bound),
            verdict: Verdict::from_pass(criterion.holds(value)),
            text: text.into(),
        }
    }

    /// A finding of section `check`: a measured figure that answers a claim without a pass
    /// criterion.
    pub fn finding(
        check: &str,
        item: impl Into<String>,
        value: f64,
        unit: &str,
        text: impl Into<String>,
    ) -> Self {
        Self {
            check: check.to_owned(),
            item: item.into(),
            value,
            unit: unit.to_owned(),
            comparison: None,
            bound: None,
            verdict: Verdict::Finding,
            text: text.into(),
        }
    }

    /// The criterion the row was judged by, if any.
    pub fn criterion(&self) -> Option<Criterion> {
        Some(Criterion {
            comparison: self.comparison?,
            bound: self.bound?,
        })
    }

    /// The value with its unit, as a table shows it ([`format_figure`]).
    pub fn value_markdown(&self) -> String {
        with_unit(format_figure(self.value), &self.unit)
    }

    /// The criterion as a table shows it, e.g. "< 1.0e-10", or "" for a finding.
    pub fn criterion_markdown(&self) -> String {
        self.criterion().map_or_else(String::new, |c| {
            format!(
                "{} {}",
                c.comparison.symbol(),
                with_unit(format_figure(c.bound), &self.unit)
            )
        })
    }
}

/// `text` as a Markdown table cell: a `|` in it (an absolute value, `|F|`) escaped, so that it
/// does not end the cell.
pub fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// `figure` followed by `unit` (a space between them unless the unit is "%" or empty).
fn with_unit(figure: String, unit: &str) -> String {
    match unit {
        "" => figure,
        "%" => format!("{figure}%"),
        unit => format!("{figure} {unit}"),
    }
}

/// A figure as the summary shows it: an integer as it is, four significant digits between
/// 0.01 and 10^5, scientific notation with three significant digits outside, "NaN" for NaN.
///
/// ```
/// use sph_verify::report::format_figure;
/// assert_eq!(format_figure(12.0), "12");
/// assert_eq!(format_figure(0.012346), "0.01235");
/// assert_eq!(format_figure(3.14159), "3.142");
/// assert_eq!(format_figure(1.1e-16), "1.10e-16");
/// assert_eq!(format_figure(f64::NAN), "NaN");
/// ```
pub fn format_figure(value: f64) -> String {
    let magnitude = value.abs();
    if value.is_nan() {
        "NaN".to_owned()
    } else if value.is_infinite() {
        if value > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else if value == value.round() && magnitude < 1e9 {
        format!("{value:.0}")
    } else if (1e-2..1e5).contains(&magnitude) {
        let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value:.2e}")
    }
}

/// Whether `path` names a gzipped table (`NAME.csv.gz`).
fn is_gzipped(path: &Path) -> bool {
    path.to_string_lossy().ends_with(".csv.gz")
}

/// A CSV reader of the table at `path`, plain or gzipped (`NAME.csv.gz`), as the report
/// writes them ([`Report::write_csv`]).
pub fn table_reader(path: &Path) -> Result<csv::Reader<Box<dyn std::io::Read>>, csv::Error> {
    let file = std::fs::File::open(path)?;
    let input: Box<dyn std::io::Read> = if is_gzipped(path) {
        Box::new(flate2::read::GzDecoder::new(std::io::BufReader::new(file)))
    } else {
        Box::new(std::io::BufReader::new(file))
    };
    Ok(csv::Reader::from_reader(input))
}

/// The columns of `summary.csv`, [`SummaryRow`]'s fields.
const SUMMARY_COLUMNS: [&str; 8] = [
    "check",
    "item",
    "value",
    "unit",
    "comparison",
    "bound",
    "verdict",
    "text",
];

/// An output folder with `results/` and `plots/` in it.
#[derive(Debug)]
pub struct Report {
    root: PathBuf,
    /// The summary's sections in the order it lists them.
    sections: Vec<&'static str>,
    /// The files each section wrote in this run, for its check's page.
    written: Mutex<BTreeMap<String, Vec<PathBuf>>>,
    /// The wall-clock seconds each section took in this run.
    seconds: Mutex<BTreeMap<String, f64>>,
}

/// One row of `results/timings.csv`: how long a section took when it last ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRow {
    /// The summary section.
    pub section: String,
    /// Wall-clock seconds, measurement and writing.
    pub seconds: f64,
    /// The threads it ran on.
    pub threads: usize,
    /// The sweeps' size: quick, default or full.
    pub size: String,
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
            seconds: Mutex::default(),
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

    /// Records that `section` took `seconds` in this run.
    pub fn time(&self, section: &str, seconds: f64) {
        let mut timed = self.seconds.lock().unwrap_or_else(|e| e.into_inner());
        timed.insert(section.to_owned(), seconds);
    }

    /// Updates `results/timings.csv`: the sections timed in this run (at `size`, on the
    /// current rayon pool) replace their rows, the others keep theirs from an earlier run; in
    /// the summary's order. A wall-clock record, so it differs on every run.
    pub fn write_timings(&self, size: &str) -> Result<PathBuf, ReportError> {
        let path = self.results().join("timings.csv");
        let mut rows: Vec<TimingRow> = if path.exists() {
            let table_error = |source| ReportError::Table {
                path: path.clone(),
                source,
            };
            let mut reader = csv::Reader::from_path(&path).map_err(table_error)?;
            reader
                .deserialize()
                .collect::<Result<_, _>>()
                .map_err(table_error)?
        } else {
            Vec::new()
        };
        let timed = self.seconds.lock().unwrap_or_else(|e| e.into_inner());
        rows.retain(|row| !timed.contains_key(&row.section));
        rows.extend(timed.iter().map(|(section, &seconds)| TimingRow {
            section: section.clone(),
            seconds,
            threads: rayon::current_num_threads(),
            size: size.to_owned(),
        }));
        rows.sort_by_key(|row| self.section_rank(&row.section));
        self.write_csv("timings.csv", rows)
    }

    /// Every row of the summary so far (`results/summary.csv`), in the summary's order.
    pub fn summary_rows(&self) -> Result<Vec<SummaryRow>, ReportError> {
        self.read_summary(&self.results().join("summary.csv"))
    }

    /// Writes `results/NAME` as CSV with a header from the rows' field names, gzipped if
    /// NAME ends in `.csv.gz` (for the largest tables; [`table_reader`] reads either).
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
        if is_gzipped(&path) {
            write_atomically(&path, |w| {
                let mut gz = flate2::write::GzEncoder::new(w, flate2::Compression::default());
                gz.write_all(&bytes)?;
                gz.finish().map(drop)
            })?;
        } else {
            write_atomically(&path, |w| w.write_all(&bytes))?;
        }
        Ok(path)
    }

    /// Draws `plots/STEM.png`, and `plots/STEM.svg` for a figure drawn as lines
    /// ([`Drawing::has_vector`]); returns the files written.
    pub fn save_figure(
        &self,
        stem: &str,
        figure: &impl Drawing,
    ) -> Result<Vec<PathBuf>, ReportError> {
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
        let mut reader = csv::Reader::from_path(table).map_err(table_error)?;
        if reader.headers().map_err(table_error)? != SUMMARY_COLUMNS.as_slice() {
            // A summary written by an older version, in other columns: its rows are
            // rewritten by the checks as they run.
            return Ok(Vec::new());
        }
        reader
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
         that answers a claim without a pass criterion. [summary.csv](summary.csv) holds the \
         same rows, the figure and its bound as numbers.\n\n\
         | check | item | value | criterion | verdict | note |\n|---|---|---|---|---|---|\n",
    );
    for row in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            row.check,
            cell(&row.item),
            row.value_markdown(),
            row.criterion_markdown(),
            row.verdict.as_markdown(),
            cell(&row.text)
        );
    }
    md
}

/// `names` joined by ", ", as many as fit in about `budget` characters, then "and N more".
pub fn listed(names: &[String], budget: usize) -> String {
    let mut text = String::new();
    for (i, name) in names.iter().enumerate() {
        if !text.is_empty() && text.len() + name.len() + 2 > budget {
            let _ = write!(text, " and {} more", names.len() - i);
            return text;
        }
        if !text.is_empty() {
            text.push_str(", ");
        }
        text.push_str(name);
    }
    text
}

/// The median of `values` (the mean of the middle two for an even count), NaN for none.
///
/// ```
/// use sph_verify::report::median;
/// assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
/// assert_eq!(median([4.0, 1.0, 2.0, 3.0]), 2.5);
/// assert!(median([]).is_nan());
/// ```
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut sorted: Vec<f64> = values.into_iter().collect();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        n => (sorted[(n - 1) / 2] + sorted[n / 2]) / 2.0,
    }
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
