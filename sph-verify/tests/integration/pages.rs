//! The generated pages: each check's page and the index, and the README's generated blocks,
//! which must be what the report writes from the committed summary, with no table of measured
//! figures outside them.

use sph_verify::checks::{CHECKS, sections};
use sph_verify::pages::{
    VERDICTS, block, block_end, block_start, rewrite_block, verdict_table, write_check_page,
    write_index,
};
use sph_verify::report::{Report, SummaryRow, Verdict};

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
    assert_eq!(written, verdict_table(&rows, "data/results/"));
    // Control: one verdict changed in the summary changes the block.
    let mut changed = rows.clone();
    let row = changed.iter_mut().find(|r| r.verdict == Verdict::Pass);
    row.unwrap().verdict = Verdict::Fail;
    assert_ne!(written, verdict_table(&changed, "data/results/"));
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
        SummaryRow::new(
            "kernels",
            "a".into(),
            "1".into(),
            "< 2".into(),
            Verdict::Pass,
        ),
        SummaryRow::new(
            "kernels",
            "b".into(),
            "3".into(),
            "< 2".into(),
            Verdict::Fail,
        ),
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
    assert!(page.contains("| a | 1 | < 2 | pass |"), "{page}");
    assert!(page.contains("| b | 3 | < 2 | **FAIL** |"), "{page}");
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
    // A section that did not run is not listed.
    assert!(!index.contains("| momentum |"), "{index}");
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
