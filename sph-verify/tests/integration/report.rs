//! The report's files: written where asked, readable, and a clear error where they cannot be.

use sph_verify::checks::Size;
use sph_verify::checks::kernels::{self, KernelCheckConfig, write_kernel_report};
use sph_verify::checks::sections;
use sph_verify::progress::Progress;
use sph_verify::report::Report;

#[test]
fn the_kernel_report_writes_readable_tables_plots_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let check = kernels::run(&KernelCheckConfig::new(Size::Quick), &Progress::hidden());
    write_kernel_report(&report, &check).unwrap();

    let mut table = csv::Reader::from_path(dir.path().join("results/kernels.csv")).unwrap();
    let header: Vec<String> = table.headers().unwrap().iter().map(str::to_owned).collect();
    for column in [
        "kernel",
        "dim",
        "quantity",
        "value",
        "reference",
        "error",
        "pass",
    ] {
        assert!(
            header.iter().any(|h| h == column),
            "missing column {column}: {header:?}"
        );
    }
    assert_eq!(table.records().count(), 5 * 2 * 3 + 5 * 2 * 2);

    let lattice = csv::Reader::from_path(dir.path().join("results/kernel_lattice.csv"))
        .unwrap()
        .records()
        .count();
    assert_eq!(lattice, check.lattice.len());

    for stem in ["kernel_shapes", "kernel_lattice_2d", "kernel_lattice_3d"] {
        let png = std::fs::read(dir.path().join(format!("plots/{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is not a PNG");
        let svg = std::fs::read_to_string(dir.path().join(format!("plots/{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("poly6"),
            "{stem}.svg has no labelled curves"
        );
    }
    let summary = std::fs::read_to_string(dir.path().join("results/summary.md")).unwrap();
    assert!(summary.contains("| kernels | integral of W"), "{summary}");
    assert!(!summary.contains("FAIL"), "{summary}");
    // No temporary file is left behind by the atomic writes.
    for sub in ["results", "plots"] {
        for entry in std::fs::read_dir(dir.path().join(sub)).unwrap() {
            let name = entry.unwrap().file_name();
            assert!(
                !name.to_string_lossy().contains(".tmp"),
                "left behind: {name:?}"
            );
        }
    }
}

#[test]
fn rerunning_one_check_keeps_the_other_checks_summary_rows() {
    use sph_verify::report::{SummaryRow, Verdict};
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let row = |check: &str, item: &str| SummaryRow {
        check: check.into(),
        item: item.into(),
        measured: "1".into(),
        criterion: "-".into(),
        verdict: Verdict::Pass,
    };
    report.update_summary("a", &[row("a", "first")]).unwrap();
    report.update_summary("b", &[row("b", "second")]).unwrap();
    report.update_summary("a", &[row("a", "third")]).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("results/summary.md")).unwrap();
    assert!(
        summary.contains("second") && summary.contains("third"),
        "{summary}"
    );
    assert!(!summary.contains("first"), "stale row kept: {summary}");
}

#[test]
fn an_output_folder_that_cannot_be_created_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let err = Report::new(&file, sections()).unwrap_err().to_string();
    assert!(err.contains("a-file") && err.contains("--out"), "{err}");
}
