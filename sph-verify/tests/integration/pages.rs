//! The generated pages: each check's page and the index, and the README's generated blocks,
//! which must be what the report writes from the committed summary, with no table of measured
//! figures outside them.

use sph_verify::checks::{CHECKS, sections};
use sph_verify::pages::{
    CLAIMS, VERDICTS, block, block_end, block_start, claim_table, rewrite_block, write_check_page,
    write_index,
};
use sph_verify::report::{Criterion, Report, SummaryRow, Verdict};

fn workspace_file(name: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_owned() + name).unwrap()
}

/// The committed summary's rows.
fn committed_rows() -> Vec<SummaryRow> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/results/summary.csv");
    csv::Reader::from_path(path)
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap()
}

/// The README's lines outside every generated block and every fenced code block.
fn prose_lines(readme: &str) -> Vec<&str> {
    let (mut in_block, mut in_code) = (false, false);
    let mut lines = Vec::new();
    for line in readme.lines() {
        if line.starts_with("<!-- sph-verify:") {
            in_block = true;
        } else if line.starts_with("<!-- /sph-verify:") {
            in_block = false;
        } else if line.starts_with("```") {
            in_code = !in_code;
        } else if !in_block && !in_code {
            lines.push(line);
        }
    }
    lines
}

/// A markdown table row outside the generated blocks: a table of figures must be generated.
fn hand_typed_tables(readme: &str) -> Vec<&str> {
    prose_lines(readme)
        .into_iter()
        .filter(|line| line.trim_start().starts_with('|'))
        .collect()
}

#[test]
fn the_readmes_verdicts_are_what_the_report_writes_from_the_committed_summary() {
    let readme = workspace_file("README.md");
    let rows = committed_rows();
    let written = block(&readme, VERDICTS).expect("the README has the verdict block");
    assert_eq!(written, claim_table(&rows, "data/results/"));
    // Control: one verdict changed in the summary changes the block.
    let mut changed = rows.clone();
    let row = changed.iter_mut().find(|r| r.verdict == Verdict::Pass);
    row.unwrap().verdict = Verdict::Fail;
    assert_ne!(written, claim_table(&changed, "data/results/"));
}

#[test]
fn the_readme_has_no_table_outside_its_generated_blocks() {
    let readme = workspace_file("README.md");
    assert_eq!(hand_typed_tables(&readme), Vec::<&str>::new());
    // Control: a table typed into the prose is found; the same inside a block is not.
    let typed = readme.replacen("## Two commands", "| figure | 1.0 |\n\n## Two commands", 1);
    assert_eq!(hand_typed_tables(&typed), ["| figure | 1.0 |"]);
    let start = block_start(VERDICTS);
    assert!(readme.contains(&start) && readme.contains(&block_end(VERDICTS)));
}

#[test]
fn a_block_is_rewritten_between_its_markers_only() {
    let text = format!("a\n{}\nold\n{}\nb\n", block_start("x"), block_end("x"));
    let new = rewrite_block(&text, "x", "new\n").unwrap();
    assert_eq!(block(&new, "x"), Some("new\n"));
    assert!(new.starts_with("a\n") && new.ends_with("\nb\n"));
    // A README without the markers is an error that names them.
    let error = rewrite_block("a\nb\n", "x", "new\n")
        .unwrap_err()
        .to_string();
    assert!(error.contains(&block_start("x")), "{error}");
}

/// A check's page: its preamble, its rows as a table, its tables and plots as written; the
/// index lists it with its tally.
#[test]
fn a_check_page_holds_its_preamble_rows_files_and_the_index_links_it() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let check = CHECKS.iter().find(|c| c.name() == "kernels").unwrap();
    let rows = [
        SummaryRow::judged("kernels", "a", 1.0, "", Criterion::below(2.0), "fine"),
        SummaryRow::judged("kernels", "b", 3.0, "m", Criterion::below(2.0), "too large"),
    ];
    report.update_summary("kernels", &rows).unwrap();
    let table = report.write_csv("kernels.csv", [("x", 1.0)]).unwrap();
    let [png, svg] = [
        report.plots().join("kernel_shapes.png"),
        report.plots().join("kernel_shapes.svg"),
    ];
    report.record("kernels", &[table, png, svg]);
    let page = write_check_page(&report, *check).unwrap().unwrap();
    let page = std::fs::read_to_string(page).unwrap();
    assert!(page.starts_with(check.preamble().unwrap().trim_end()));
    assert!(page.contains("| a | 1 | < 2 | pass | fine |"), "{page}");
    assert!(
        page.contains("| b | 3 m | < 2 m | **FAIL** | too large |"),
        "{page}"
    );
    assert!(page.contains("[`kernels.csv`](kernels.csv)"), "{page}");
    assert!(
        page.contains(
            "![kernel_shapes](../plots/kernel_shapes.png) ([SVG](../plots/kernel_shapes.svg))"
        ),
        "{page}"
    );
    let index = std::fs::read_to_string(write_index(&report).unwrap()).unwrap();
    assert!(
        index.contains("| kernels | kernels | 1 pass, 1 FAIL | [kernels.md](kernels.md) |"),
        "{index}"
    );
    // A section that did not run is not listed by section; its claim's line says so.
    assert!(!index.contains("| momentum |"), "{index}");
    assert!(
        index.contains("| 1 pass, 1 FAIL | [kernels](kernels.md), [dynamics](dynamics.md) |"),
        "{index}"
    );
    assert!(
        index.contains("| not run | [solvers](solvers.md) |"),
        "{index}"
    );
}

/// Every section of the report answers exactly one claim of the index.
#[test]
fn a_section_answers_one_claim() {
    for section in sections() {
        let claims = CLAIMS
            .iter()
            .filter(|c| c.sections.contains(&section))
            .count();
        assert_eq!(claims, 1, "section {section} answers {claims} claims");
    }
    // Control: every claim's sections are sections of the report.
    for claim in CLAIMS {
        for section in claim.sections {
            assert!(sections().contains(section), "{}: {section}", claim.title);
        }
    }
}

/// Typed rows render their value, unit and criterion, and a summary of rows read back is the
/// same rows.
#[test]
fn typed_rows_render_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let rows = [
        SummaryRow::judged("kernels", "error", 1.1e-16, "", Criterion::below(1e-10), ""),
        SummaryRow::judged(
            "kernels",
            "drift",
            f64::NAN,
            "%",
            Criterion::at_most(1.0),
            "",
        ),
        SummaryRow::finding("kernels", "front", 2.25, "m", "at t = 1 s"),
    ];
    assert_eq!(rows[0].verdict, Verdict::Pass);
    assert_eq!(rows[1].verdict, Verdict::Fail, "a NaN figure fails");
    assert_eq!(rows[2].verdict, Verdict::Finding);
    assert_eq!(rows[0].criterion_markdown(), "< 1.00e-10");
    assert_eq!(rows[1].value_markdown(), "NaN%");
    assert_eq!(rows[2].value_markdown(), "2.250 m");
    assert_eq!(rows[2].criterion_markdown(), "");
    report.update_summary("kernels", &rows).unwrap();
    let back = report.summary_rows().unwrap();
    assert_eq!(back[0], rows[0]);
    // A pipe in an item or a note is escaped, so that it does not end its cell.
    let piped = SummaryRow::finding("momentum", "max |F|", 1.0, "N", "");
    report.update_summary("momentum", &[piped]).unwrap();
    let summary = std::fs::read_to_string(report.results().join("summary.md")).unwrap();
    assert!(
        summary.contains("| momentum | max \\|F\\| | 1 N |"),
        "{summary}"
    );
    assert!(back[1].value.is_nan() && back[1].verdict == Verdict::Fail);
    assert_eq!(back[2], rows[2]);
}

/// A summary.csv written by an older version (other columns) is replaced, not an error.
#[test]
fn an_old_summary_is_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let old = "check,item,measured,criterion,verdict\nkernels,a,1,< 2,pass\n";
    std::fs::write(report.results().join("summary.csv"), old).unwrap();
    assert!(report.summary_rows().unwrap().is_empty());
    let row = SummaryRow::finding("momentum", "a", 1.0, "", "");
    report
        .update_summary("momentum", std::slice::from_ref(&row))
        .unwrap();
    assert_eq!(report.summary_rows().unwrap(), [row]);
}

/// Every check's preamble names the command that regenerates it and cites no file a clone of
/// the project lacks.
#[test]
fn every_preamble_has_a_title_and_its_command_and_cites_nothing_outside_the_project() {
    for check in CHECKS {
        let Some(preamble) = check.preamble() else {
            continue;
        };
        assert!(preamble.starts_with("# "), "{}: no title", check.name());
        let command = format!("cargo run --release -p sph-verify -- {}", check.name());
        assert!(
            preamble.contains(&command),
            "{}: no {command:?}",
            check.name()
        );
        for outside in ["shared/", "DESIGN.md", "REF1-PROTOCOL"] {
            assert!(
                !preamble.contains(outside),
                "{} cites {outside}",
                check.name()
            );
        }
    }
}
