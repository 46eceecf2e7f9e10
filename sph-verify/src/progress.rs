//! Progress indication for checks that take more than a moment.

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Duration;

/// A progress bar on standard error, or nothing (in tests and when output is not a terminal
/// that wants it). Checks take `&Progress` and call [`Progress::inc`] as they go.
#[derive(Debug, Clone)]
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A progress bar labelled with the check's name.
    pub fn bar(label: &str) -> Self {
        let bar = ProgressBar::new(0).with_prefix(label.to_owned());
        let style = ProgressStyle::with_template(
            "{prefix:>14} [{bar:30}] {pos}/{len} {elapsed_precise} (eta {eta}) {msg}",
        )
        .expect("the template is valid")
        .progress_chars("=> ");
        bar.set_style(style);
        bar.enable_steady_tick(Duration::from_millis(200));
        Self(Some(bar))
    }

    /// No output at all.
    pub fn hidden() -> Self {
        Self(None)
    }

    /// Shows `message` after the bar (e.g. the run's estimated size).
    pub fn set_message(&self, message: &str) {
        if let Some(bar) = &self.0 {
            bar.set_message(message.to_owned());
        }
    }

    /// Sets the number of steps to come.
    pub fn set_length(&self, steps: u64) {
        if let Some(bar) = &self.0 {
            bar.set_length(steps);
        }
    }

    /// Counts `steps` more steps as done.
    pub fn inc(&self, steps: u64) {
        if let Some(bar) = &self.0 {
            bar.inc(steps);
        }
    }

    /// Sets the number of steps done.
    pub fn set_position(&self, steps: u64) {
        if let Some(bar) = &self.0 {
            bar.set_position(steps);
        }
    }

    /// Prints `warning: MESSAGE` on standard error, above the bar if it is shown.
    pub fn warn(&self, message: &str) {
        match &self.0 {
            Some(bar) if !bar.is_hidden() => bar.println(format!("warning: {message}")),
            _ => eprintln!("warning: {message}"),
        }
    }

    /// The message after the bar and its position out of its length (`None` without a bar).
    pub fn state(&self) -> Option<(String, u64, u64)> {
        let bar = self.0.as_ref()?;
        Some((bar.message(), bar.position(), bar.length().unwrap_or(0)))
    }

    /// Ends the bar, leaving its last state on screen.
    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish();
        }
    }
}
