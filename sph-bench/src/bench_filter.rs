//! A guess, from the bench binary's arguments, at which benchmarks criterion will run: for
//! the benchmarks whose set-up is long (the `solver_step` windows settle a block for tens
//! of steps), so that `cargo bench ... -- 2d` does not settle the 3D blocks for nothing, and
//! so that a set-up that fails can leave its benchmark out instead of panicking inside
//! criterion (which stops every benchmark after it).
//!
//! criterion keeps its filter private; this reads its command line the way criterion 0.8
//! does (one free argument, the filter, a regex matched against the full id
//! `group/function/parameter`, or the exact id with `--exact`). A filter that is not a plain
//! string (it has regex syntax) admits everything: the guess errs on the side of settling.

/// criterion 0.8's options that take a value (the next argument, unless written `--opt=value`).
const OPTIONS_WITH_VALUES: [&str; 16] = [
    "--color",
    "--save-baseline",
    "--baseline",
    "--baseline-lenient",
    "--format",
    "--profile-time",
    "--load-baseline",
    "--sample-size",
    "--warm-up-time",
    "--measurement-time",
    "--nresamples",
    "--noise-threshold",
    "--confidence-level",
    "--significance-level",
    "--plotting-backend",
    "--output-format",
];

/// Which ids criterion's filter admits, as far as this module can tell.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BenchFilter {
    /// Every id (no filter, or one with regex syntax).
    All,
    /// Ids containing this string.
    Containing(String),
    /// This id only (`--exact`).
    Exactly(String),
}

impl BenchFilter {
    /// The filter of a bench binary started with `args` (without the program name).
    ///
    /// ```
    /// use sph_bench::bench_filter::BenchFilter;
    /// let args = |a: &[&str]| BenchFilter::from_args(a.iter().map(|s| s.to_string()));
    /// assert_eq!(args(&["--bench"]), BenchFilter::All);
    /// assert_eq!(args(&["--bench", "2d"]), BenchFilter::Containing("2d".into()));
    /// assert_eq!(args(&["--sample-size", "10", "--bench"]), BenchFilter::All);
    /// assert_eq!(args(&["--bench", "dfsph-.*-2t"]), BenchFilter::All);
    /// ```
    pub fn from_args(args: impl IntoIterator<Item = String>) -> Self {
        let mut args = args.into_iter();
        let mut filter = None;
        let mut exact = false;
        while let Some(arg) = args.next() {
            if OPTIONS_WITH_VALUES.contains(&arg.as_str()) {
                args.next();
            } else if arg == "--exact" {
                exact = true;
            } else if !arg.starts_with('-') {
                filter.get_or_insert(arg);
            }
        }
        match filter {
            None => Self::All,
            Some(f) if exact => Self::Exactly(f),
            Some(f) if f.contains(|c: char| "\\.+*?()|[]{}^$".contains(c)) => Self::All,
            Some(f) => Self::Containing(f),
        }
    }

    /// The filter of this process's arguments.
    pub fn from_env() -> Self {
        Self::from_args(std::env::args().skip(1))
    }

    /// Whether criterion may run the benchmark `group/function/parameter`.
    ///
    /// ```
    /// use sph_bench::bench_filter::BenchFilter;
    /// let two_d = BenchFilter::Containing("2d".into());
    /// assert!(two_d.may_run("solver_step", "dfsph-2d-1t", "8100"));
    /// assert!(!two_d.may_run("solver_step", "dfsph-3d-1t", "8000"));
    /// assert!(BenchFilter::All.may_run("solver_step", "dfsph-3d-1t", "8000"));
    /// ```
    pub fn may_run(&self, group: &str, function: &str, parameter: &str) -> bool {
        let id = format!("{group}/{function}/{parameter}");
        match self {
            Self::All => true,
            Self::Containing(part) => id.contains(part.as_str()),
            Self::Exactly(exact) => id == *exact,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter(args: &[&str]) -> BenchFilter {
        BenchFilter::from_args(args.iter().map(|s| s.to_string()))
    }

    #[test]
    fn option_values_are_not_taken_for_the_filter() {
        // `cargo bench --bench solver_step -- --measurement-time 5 3d/` passes these.
        let f = filter(&["--measurement-time", "5", "--bench", "3d-2t/"]);
        assert_eq!(f, BenchFilter::Containing("3d-2t/".into()));
        assert!(f.may_run("solver_step", "iisph-3d-2t", "64000"));
        assert!(!f.may_run("solver_step", "iisph-3d-1t", "64000"));
        // `--opt=value` is one argument.
        assert_eq!(filter(&["--sample-size=10", "--bench"]), BenchFilter::All);
        // Control: without the option, its value would be the filter.
        assert_eq!(
            filter(&["5", "--bench"]),
            BenchFilter::Containing("5".into())
        );
    }

    #[test]
    fn an_exact_filter_admits_its_id_only() {
        let f = filter(&["--bench", "--exact", "solver_step/wcsph-2d-2t/8100"]);
        assert!(f.may_run("solver_step", "wcsph-2d-2t", "8100"));
        assert!(!f.may_run("solver_step", "wcsph-2d-2t", "81000"));
    }
}
