//! The check registry: one name and one set of summary sections per check, the summary in
//! registry order, and `--help` built from it; the registry sits above the report, which
//! does not import it.

use sph_verify::checks::{CHECKS, sections};
use sph_verify::report::{Criterion, Report, SummaryRow};
use std::collections::HashSet;
use std::process::Command;

#[test]
fn every_check_has_its_own_subcommand_and_summary_sections() {
    let mut names = HashSet::from(["all", "simulate", "help"]);
    for check in CHECKS {
        assert!(
            names.insert(check.name()),
            "subcommand {} is taken",
            check.name()
        );
        assert!(
            !check.about().is_empty() && !check.about().contains('\n'),
            "{}: the about text must be one line: {:?}",
            check.name(),
            check.about()
        );
    }
    let sections = sections();
    let unique: HashSet<_> = sections.iter().collect();
    assert_eq!(
        unique.len(),
        sections.len(),
        "a section is written twice: {sections:?}"
    );
}

#[test]
fn the_summary_is_in_registry_order_whatever_order_the_checks_ran_in() {
    let dir = tempfile::tempdir().unwrap();
    let report = Report::new(dir.path(), sections()).unwrap();
    let row =
        |section: &str| SummaryRow::judged(section, "item", 1.0, "", Criterion::below(2.0), "");
    // Backwards, with a section no check writes in the middle: it goes last.
    let mut ran: Vec<&str> = sections().into_iter().rev().collect();
    ran.insert(1, "unregistered");
    for section in &ran {
        report.update_summary(section, &[row(section)]).unwrap();
    }
    let summary = std::fs::read_to_string(dir.path().join("results/summary.md")).unwrap();
    let listed: Vec<&str> = summary
        .lines()
        .filter_map(|line| line.strip_prefix("| ")?.split(" | ").next())
        .filter(|&section| section != "check")
        .collect();
    let mut expected = sections();
    expected.push("unregistered");
    assert_eq!(listed, expected, "{summary}");
}

#[test]
fn help_lists_every_check_with_its_about_line() {
    let output = Command::new(env!("CARGO_BIN_EXE_sph-verify"))
        .arg("--help")
        .output()
        .expect("sph-verify runs");
    assert!(output.status.success());
    let help = String::from_utf8_lossy(&output.stdout);
    for check in CHECKS {
        assert!(
            help.lines().any(|line| {
                let mut words = line.split_whitespace();
                words.next() == Some(check.name()) && line.ends_with(check.about())
            }),
            "{} is not listed with {:?}:\n{help}",
            check.name(),
            check.about()
        );
    }
}

/// The registry imports the report and the report does not import the registry (it takes the
/// section order from its caller): `report.rs` has no line of code naming `crate::checks`,
/// where the registry's `checks/mod.rs` names `crate::report` (the control).
#[test]
fn the_report_does_not_import_the_check_registry() {
    let names = |source: &str, path: &str| {
        source
            .lines()
            .filter(|line| !line.trim_start().starts_with("//"))
            .any(|line| line.contains(path))
    };
    let report = include_str!("../../src/report.rs");
    let registry = include_str!("../../src/checks/mod.rs");
    assert!(!names(report, "crate::checks"));
    assert!(names(registry, "crate::report"));
}
