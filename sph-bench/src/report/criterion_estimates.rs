//! criterion's results under `target/criterion`: for every benchmark, its ids from
//! `new/benchmark.json` and its **median** time per iteration from `new/estimates.json`.
//!
//! The median, not the slope: the slope exists only for criterion's linear sampling, and
//! the peers' benchmarks use flat sampling (one long step per sample), so the median is the
//! one estimate every benchmark has. It is also robust to the odd slow sample of a shared
//! machine.

use serde::Deserialize;
use std::fs;
use std::path::{Path, PathBuf};

/// One benchmark's ids and median time.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// criterion's group id (the concept, e.g. `limit_pass`).
    pub group: String,
    /// criterion's function id (e.g. `grid-3d-2t`), if the benchmark has one.
    pub function: Option<String>,
    /// criterion's parameter (the fluid particle count), if the benchmark has one.
    pub parameter: Option<String>,
    /// Median time per iteration (ns).
    pub median_ns: f64,
}

/// Why criterion's results could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CriterionError {
    /// The folder holds no benchmark results.
    #[error(
        "no criterion results under {path}: run `cargo bench -p sph-bench` first (and \
         `cargo bench -p sph-bench --features peers --bench peers` for salva3d), or point \
         --criterion at criterion's folder"
    )]
    Missing {
        /// The folder searched.
        path: PathBuf,
    },
    /// A file or folder could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A file is not the JSON criterion writes.
    #[error("{path} is not criterion's {what} (rerun the benchmark to rewrite it): {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Which of criterion's files it should be.
        what: &'static str,
        /// The parser's error.
        source: serde_json::Error,
    },
}

/// The part of criterion's `benchmark.json` the report reads.
#[derive(Debug, Deserialize)]
struct BenchmarkIds {
    group_id: String,
    function_id: Option<String>,
    value_str: Option<String>,
}

/// The part of criterion's `estimates.json` the report reads.
#[derive(Debug, Deserialize)]
struct Estimates {
    median: PointEstimate,
}

#[derive(Debug, Deserialize)]
struct PointEstimate {
    point_estimate: f64,
}

/// Every benchmark under `root` (criterion's output folder), in path order.
///
/// A benchmark is a folder `new/` holding `benchmark.json` and `estimates.json` (criterion's
/// latest run; `base/` and `change/` hold older runs and comparisons and are not read).
pub fn read_estimates(root: &Path) -> Result<Vec<Estimate>, CriterionError> {
    let mut found = Vec::new();
    if root.is_dir() {
        visit(root, &mut found)?;
    }
    if found.is_empty() {
        return Err(CriterionError::Missing {
            path: root.to_owned(),
        });
    }
    Ok(found)
}

fn visit(folder: &Path, found: &mut Vec<Estimate>) -> Result<(), CriterionError> {
    let read_error = |source| CriterionError::Read {
        path: folder.to_owned(),
        source,
    };
    let mut entries: Vec<PathBuf> = fs::read_dir(folder)
        .map_err(read_error)?
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .map_err(read_error)?;
    entries.sort();
    for path in entries.iter().filter(|p| p.is_dir()) {
        match path.file_name().and_then(|n| n.to_str()) {
            Some("new") if path.join("benchmark.json").is_file() => found.push(read_one(path)?),
            Some("report" | "base" | "change") => {}
            _ => visit(path, found)?,
        }
    }
    Ok(())
}

fn read_one(new: &Path) -> Result<Estimate, CriterionError> {
    let ids: BenchmarkIds = read_json(&new.join("benchmark.json"), "benchmark.json")?;
    let estimates: Estimates = read_json(&new.join("estimates.json"), "estimates.json")?;
    Ok(Estimate {
        group: ids.group_id,
        function: ids.function_id,
        parameter: ids.value_str,
        median_ns: estimates.median.point_estimate,
    })
}

fn read_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &'static str,
) -> Result<T, CriterionError> {
    let text = fs::read_to_string(path).map_err(|source| CriterionError::Read {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| CriterionError::Parse {
        path: path.to_owned(),
        what,
        source,
    })
}

/// A fake criterion folder for tests: one benchmark per `(group, function, parameter,
/// median ns)`, written as criterion lays them out (with a `base/` copy at 10x the time
/// that must not be read).
#[cfg(test)]
pub(crate) fn fake_criterion_tree(root: &Path, benchmarks: &[(&str, &str, &str, f64)]) {
    for &(group, function, parameter, ns) in benchmarks {
        let folder = root.join(group).join(function).join(parameter);
        for (run, median) in [("new", ns), ("base", 10.0 * ns)] {
            let dir = folder.join(run);
            fs::create_dir_all(&dir).unwrap();
            let ids = format!(
                r#"{{"group_id":"{group}","function_id":"{function}","value_str":"{parameter}",
                "throughput":null,"full_id":"{group}/{function}/{parameter}",
                "directory_name":"{group}/{function}/{parameter}","title":"{group}/{function}/{parameter}"}}"#
            );
            let estimate = |v: f64| {
                format!(
                    r#"{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":{v},"upper_bound":{v}}},"point_estimate":{v},"standard_error":0.0}}"#
                )
            };
            let estimates = format!(
                r#"{{"mean":{},"median":{},"median_abs_dev":{},"slope":null,"std_dev":{}}}"#,
                estimate(1.5 * median),
                estimate(median),
                estimate(0.0),
                estimate(0.0)
            );
            fs::write(dir.join("benchmark.json"), ids).unwrap();
            fs::write(dir.join("estimates.json"), estimates).unwrap();
        }
    }
    fs::create_dir_all(root.join("report")).unwrap();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_median_of_the_latest_run() {
        let dir = tempfile::tempdir().unwrap();
        fake_criterion_tree(
            dir.path(),
            &[
                ("limit_pass", "grid-3d-2t", "64000", 4.0e6),
                ("step", "cubic-3d-1t", "8000", 2.0e6),
            ],
        );
        let estimates = read_estimates(dir.path()).unwrap();
        assert_eq!(estimates.len(), 2, "{estimates:?}");
        let limit = &estimates[0];
        assert_eq!(limit.group, "limit_pass");
        assert_eq!(limit.function.as_deref(), Some("grid-3d-2t"));
        assert_eq!(limit.parameter.as_deref(), Some("64000"));
        // The median of `new/`, not the mean (1.5x) nor the `base/` run (10x).
        assert_eq!(limit.median_ns, 4.0e6);
    }

    #[test]
    fn a_missing_or_empty_folder_says_to_run_the_benchmarks() {
        let dir = tempfile::tempdir().unwrap();
        for root in [dir.path().join("nothing"), dir.path().to_owned()] {
            let error = read_estimates(&root).unwrap_err();
            assert!(matches!(error, CriterionError::Missing { .. }), "{error}");
            assert!(
                error.to_string().contains("cargo bench -p sph-bench"),
                "{error}"
            );
        }
    }

    #[test]
    fn a_broken_estimates_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        fake_criterion_tree(dir.path(), &[("step", "cubic-3d-2t", "8000", 1.0)]);
        let broken = dir.path().join("step/cubic-3d-2t/8000/new/estimates.json");
        fs::write(&broken, "{\"mean\": 1}").unwrap();
        let error = read_estimates(dir.path()).unwrap_err();
        assert!(
            matches!(&error, CriterionError::Parse { path, .. } if path == &broken),
            "{error}"
        );
    }
}
