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
    use sph_verify::report::SummaryRow;
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let row = |check: &str, item: &str| SummaryRow::finding(check, item, 1.0, "", "");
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

#[test]
fn a_long_list_is_cut_with_the_count_left_out() {
    use sph_verify::report::listed;
    let names: Vec<String> = (0..20).map(|i| format!("run number {i}")).collect();
    let text = listed(&names, 60);
    assert!(text.len() <= 60 + " and 20 more".len(), "{text}");
    assert!(text.starts_with("run number 0, run number 1"), "{text}");
    let shown = text.matches("run number").count();
    assert!(
        text.ends_with(&format!(" and {} more", 20 - shown)),
        "{text}"
    );
    // Control: a list that fits is given whole.
    assert_eq!(listed(&names[..2], 60), "run number 0, run number 1");
}

#[test]
fn timings_keep_the_sections_not_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    report.time("momentum", 2.0);
    report.time("kernels", 1.0);
    report.write_timings("quick").unwrap();
    // A second run times kernels alone: momentum keeps its row, kernels is replaced.
    let again = Report::new(dir.path(), sections()).unwrap();
    again.time("kernels", 3.0);
    let path = again.write_timings("default").unwrap();
    let rows: Vec<sph_verify::report::TimingRow> = csv::Reader::from_path(path)
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap();
    let of = |section: &str| rows.iter().find(|r| r.section == section).unwrap();
    assert_eq!(rows.len(), 2, "{rows:?}");
    assert_eq!(rows[0].section, "kernels", "in the summary's order");
    assert_eq!(
        (of("kernels").seconds, of("kernels").size.as_str()),
        (3.0, "default")
    );
    assert_eq!(
        (of("momentum").seconds, of("momentum").size.as_str()),
        (2.0, "quick")
    );
}

/// A table named `.csv.gz` is written gzipped and reads back the same as a plain one.
#[test]
fn a_gz_table_is_gzipped_and_reads_back() {
    use sph_verify::report::table_reader;
    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Row {
        name: String,
        value: f64,
    }
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let rows = || {
        [("a", 1.5), ("b", -2.0)].map(|(name, value)| Row {
            name: name.into(),
            value,
        })
    };
    let gz = report.write_csv("t.csv.gz", rows()).unwrap();
    let plain = report.write_csv("t.csv", rows()).unwrap();
    // The gzip magic number; the plain table starts with its header (the control).
    assert_eq!(std::fs::read(&gz).unwrap()[..2], [0x1f, 0x8b]);
    assert!(
        std::fs::read_to_string(&plain)
            .unwrap()
            .starts_with("name,value\n")
    );
    let read = |path| -> Vec<Row> {
        table_reader(path)
            .unwrap()
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap()
    };
    assert_eq!(read(&gz), rows());
    assert_eq!(read(&plain), rows());
}
