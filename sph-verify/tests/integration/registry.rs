//! The check registry: one subcommand per check, and `--help` built from it.

use sph_verify::checks::CHECKS;
use std::collections::HashSet;
use std::process::Command;

#[test]
fn every_check_has_its_own_subcommand() {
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
