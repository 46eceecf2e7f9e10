//! The pages the report writes for readers: each check's `results/NAME.md` (its hand-written
//! preamble, then its summary rows, its tables and its plots, all generated) and the index
//! `results/README.md`, one line per claim and one per section with its verdicts. The claims'
//! table goes into the workspace README between the markers `<!-- sph-verify:verdicts -->`
//! and `<!-- /sph-verify:verdicts -->` ([`rewrite_block`]), so that no measured figure there
//! is typed by hand.

use crate::checks::{CHECKS, Check};
use crate::report::{Report, ReportError, SummaryRow, Verdict, cell, table_reader};
use sph_core::io::write_atomically;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The README's block of verdicts, rewritten by the report ([`verdict_table`]).
pub const VERDICTS: &str = "verdicts";

/// The opening marker of the generated block `name`.
pub fn block_start(name: &str) -> String {
    format!("<!-- sph-verify:{name} -->")
}

/// The closing marker of the generated block `name`.
pub fn block_end(name: &str) -> String {
    format!("<!-- /sph-verify:{name} -->")
}

/// A README's generated block could not be rewritten.
#[derive(Debug, thiserror::Error)]
pub enum BlockError {
    /// The opening or the closing marker is missing, or they are out of order.
    #[error("the README has no block {start} ... {end} (add both markers, on lines of their own)")]
    Missing {
        /// The opening marker.
        start: String,
        /// The closing marker.
        end: String,
    },
}

/// `text` with the content of its block `name` replaced by `content` (the markers kept).
///
/// ```
/// use sph_verify::pages::rewrite_block;
/// let text = "intro\n<!-- sph-verify:x -->\nold\n<!-- /sph-verify:x -->\nend\n";
/// let new = rewrite_block(text, "x", "new\n").unwrap();
/// assert_eq!(new, "intro\n<!-- sph-verify:x -->\nnew\n<!-- /sph-verify:x -->\nend\n");
/// assert!(rewrite_block(text, "y", "").is_err());
/// ```
pub fn rewrite_block(text: &str, name: &str, content: &str) -> Result<String, BlockError> {
    let (start, end) = (block_start(name), block_end(name));
    let missing = || BlockError::Missing {
        start: start.clone(),
        end: end.clone(),
    };
    let open = text.find(&start).ok_or_else(missing)? + start.len();
    let close = open + text[open..].find(&end).ok_or_else(missing)?;
    Ok(format!("{}\n{content}{}", &text[..open], &text[close..]))
}

/// The content of `text`'s block `name`, if it has one.
pub fn block<'a>(text: &'a str, name: &str) -> Option<&'a str> {
    let (start, end) = (block_start(name), block_end(name));
    let open = text.find(&start)? + start.len() + 1;
    let close = open + text.get(open..)?.find(&end)?;
    Some(&text[open..close])
}

/// How many rows of `rows` have each verdict, e.g. "12 pass, 1 FAIL, 3 findings".
pub fn tally(rows: &[&SummaryRow]) -> String {
    let count = |verdict| rows.iter().filter(|r| r.verdict == verdict).count();
    let parts = [
        (count(Verdict::Pass), "pass", "pass"),
        (count(Verdict::Fail), "FAIL", "FAIL"),
        (count(Verdict::Finding), "finding", "findings"),
    ];
    let shown: Vec<String> = parts
        .iter()
        .filter(|(n, _, _)| *n > 0)
        .map(|&(n, one, many)| format!("{n} {}", if n == 1 { one } else { many }))
        .collect();
    if shown.is_empty() {
        "not run".to_owned()
    } else {
        shown.join(", ")
    }
}

/// A claim the report answers, and the sections whose rows answer it.
#[derive(Debug, Clone, Copy)]
pub struct Claim {
    /// The claim, in a few words.
    pub title: &'static str,
    /// The summary sections that measure it.
    pub sections: &'static [&'static str],
}

/// The claims of the notes the project started from, then the other questions the bench
/// answers, each with the sections that measure it: every section answers one
/// (`a_section_answers_one_claim`, in the tests).
pub const CLAIMS: &[Claim] = &[
    Claim {
        title: "Parameters: a low sound speed, the mass lowered to rho0, m W(0) below rho0, \
                parameters re-derived on rescaling",
        sections: &[
            "survival-too-dense",
            "survival-calibration",
            "survival-mass-curve",
            "survival-self-contribution",
            "survival-eos",
            "survival-rescaling",
        ],
    },
    Claim {
        title: "Pressure symmetrisation: form A (Monaghan 1992) against form B (Müller et al. \
                2003), said to be more accurate near boundaries",
        sections: &["momentum", "momentum-drift", "hydrostatic", "divergence"],
    },
    Claim {
        title: "Kernel sets: `muller` (poly6, spiky, viscosity) against `poly6-only`, `cubic` \
                and `wendland-c2`",
        sections: &[
            "kernels",
            "dynamics-clustering",
            "dynamics-stability",
            "dynamics-damping",
            "dynamics-dam-break",
        ],
    },
    Claim {
        title: "Density formulations in motion: summation against continuity",
        sections: &["density"],
    },
    Claim {
        title: "Pressure solvers: WCSPH against IISPH and DFSPH",
        sections: &["solvers"],
    },
    Claim {
        title: "Wall pressures of a dam break against Lobovsky et al. (2014)",
        sections: &["impact"],
    },
];

/// The check that writes `section`.
fn check_of(section: &str) -> Option<&'static dyn Check> {
    CHECKS
        .iter()
        .copied()
        .find(|check| check.sections().contains(&section))
}

/// One line per claim ([`CLAIMS`]): the claim, the verdicts of the rows that answer it, and
/// links to the pages of the checks that measure it (`pages` as in [`verdict_table`]).
pub fn claim_table(rows: &[SummaryRow], pages: &str) -> String {
    let mut md = String::from("| claim | verdicts | pages |\n|---|---|---|\n");
    for claim in CLAIMS {
        let of_claim: Vec<&SummaryRow> = rows
            .iter()
            .filter(|r| claim.sections.contains(&r.check.as_str()))
            .collect();
        let mut names: Vec<&str> = claim
            .sections
            .iter()
            .filter_map(|section| check_of(section))
            .map(|check| check.name())
            .collect();
        names.dedup();
        let links: Vec<String> = names
            .iter()
            .map(|name| format!("[{name}]({pages}{name}.md)"))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            claim.title,
            tally(&of_claim),
            links.join(", ")
        );
    }
    md
}

/// The table of every section that has summary rows: its check, what the check measures, the
/// section's verdicts and a link to the check's page (`pages` is the pages' folder as the
/// reader sees it, e.g. "" beside them or "data/results/" from the workspace root).
pub fn verdict_table(rows: &[SummaryRow], pages: &str) -> String {
    let mut md = String::from("| check | section | verdicts | page |\n|---|---|---|---|\n");
    for check in CHECKS {
        for section in check.sections() {
            let of_section: Vec<&SummaryRow> = rows.iter().filter(|r| r.check == section).collect();
            if of_section.is_empty() {
                continue;
            }
            let name = check.name();
            let _ = writeln!(
                md,
                "| {name} | {section} | {} | [{name}.md]({pages}{name}.md) |",
                tally(&of_section)
            );
        }
    }
    md
}

/// Writes `results/README.md`, the index of the pages, from the summary so far.
pub fn write_index(report: &Report) -> Result<PathBuf, ReportError> {
    let rows = report.summary_rows()?;
    let mut md = String::from(
        "# sph-lab verification results\n\n\
         Generated by `cargo run --release -p sph-verify`. One line per claim, then one per \
         section of the report: the verdicts of its rows (`finding` marks a measurement that \
         answers a claim without a pass criterion) and the pages of its checks, with the \
         set-up, the findings, the tables and the plots. [summary.md](summary.md) lists every \
         row.\n\n",
    );
    md.push_str(&claim_table(&rows, ""));
    md.push_str("\nBy section:\n\n");
    md.push_str(&verdict_table(&rows, ""));
    let path = report.results().join("README.md");
    write_atomically(&path, |w| w.write_all(md.as_bytes()))?;
    Ok(path)
}

/// Writes `results/NAME.md` for `check`, which has just run: its preamble, then for each of
/// its sections the summary rows, and the tables and plots that section wrote. Nothing for a
/// check without a preamble (it writes its own page).
pub fn write_check_page(
    report: &Report,
    check: &dyn Check,
) -> Result<Option<PathBuf>, ReportError> {
    let Some(preamble) = check.preamble() else {
        return Ok(None);
    };
    let rows = report.summary_rows()?;
    let mut md = preamble.trim_end().to_owned();
    md.push_str("\n\n## Findings\n");
    let sections = check.sections();
    for section in &sections {
        if sections.len() > 1 {
            let _ = write!(md, "\n### {section}\n");
        }
        md.push('\n');
        md.push_str(&findings(rows.iter().filter(|r| r.check == *section)));
        md.push_str(&files(&report.written(section)));
    }
    let path = report.results().join(format!("{}.md", check.name()));
    write_atomically(&path, |w| w.write_all(md.as_bytes()))?;
    Ok(Some(path))
}

/// The summary rows as a table: item, value, criterion, verdict, note.
fn findings<'a>(rows: impl Iterator<Item = &'a SummaryRow>) -> String {
    let mut md =
        String::from("| item | value | criterion | verdict | note |\n|---|---|---|---|---|\n");
    for row in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            cell(&row.item),
            row.value_markdown(),
            row.criterion_markdown(),
            row.verdict.as_markdown(),
            cell(&row.text)
        );
    }
    md
}

/// The tables (linked, with their columns) and the plots (shown, the SVG linked) in `files`.
fn files(files: &[PathBuf]) -> String {
    let name = |path: &Path| path.file_name().map(|n| n.to_string_lossy().into_owned());
    let mut md = String::new();
    let tables: Vec<&PathBuf> = files
        .iter()
        .filter(|p| {
            let name = p.to_string_lossy();
            name.ends_with(".csv") || name.ends_with(".csv.gz")
        })
        .filter(|p| !p.ends_with("summary.csv"))
        .collect();
    if !tables.is_empty() {
        md.push_str("\nTables:\n\n");
        for path in tables {
            let Some(file) = name(path) else { continue };
            let _ = writeln!(md, "- [`{file}`]({file}){}", columns(path));
        }
    }
    let plots: Vec<String> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png" || e == "gif"))
        .filter_map(|p| name(p))
        .collect();
    if !plots.is_empty() {
        md.push_str("\nPlots:\n");
        for file in plots {
            let stem = file
                .rsplit_once('.')
                .map_or(file.as_str(), |(stem, _)| stem);
            let has_svg = files.iter().any(|p| p.ends_with(format!("{stem}.svg")));
            let svg = if has_svg {
                format!(" ([SVG](../plots/{stem}.svg))")
            } else {
                String::new()
            };
            let _ = write!(md, "\n![{stem}](../plots/{file}){svg}\n");
        }
    }
    md
}

/// ": columns a, b, c" from a CSV file's header (nothing if it cannot be read).
fn columns(path: &Path) -> String {
    let header = table_reader(path).and_then(|mut r| r.headers().cloned());
    match header {
        Ok(header) => format!(": {}", header.iter().collect::<Vec<_>>().join(", ")),
        Err(_) => String::new(),
    }
}

/// Rewrites the verdict block of the README at `readme` from the summary of `report` (the
/// pages linked as `data/results/NAME.md`, the README sitting beside `data/`).
pub fn update_readme(report: &Report, readme: &Path) -> Result<(), anyhow::Error> {
    let text = std::fs::read_to_string(readme)?;
    let table = claim_table(&report.summary_rows()?, "data/results/");
    let text = rewrite_block(&text, VERDICTS, &table)?;
    write_atomically(readme, |w| w.write_all(text.as_bytes()))?;
    Ok(())
}
