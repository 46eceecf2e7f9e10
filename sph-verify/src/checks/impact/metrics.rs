//! The figures of a run's sensor history against the experiment's curve (see the [check's
//! documentation](super)), in the experiment's units: p / (rho0 g H) against
//! T = t sqrt(g/H).

use super::reference::Curve;

/// The window of the peak's mean (s): 1 ms.
pub const PEAK_WINDOW: f64 = 1e-3;
/// The window of the history's mean (s): 50 ms.
pub const HISTORY_WINDOW: f64 = 50e-3;
/// The level (over rho0 g H) whose first crossing by the 1 ms mean is the impact.
pub const IMPACT_LEVEL: f64 = 0.1;
/// The history's interval in T (a shorter run: to its end).
pub const HISTORY_T: (f64, f64) = (2.2, 7.0);

/// One sensor's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFigures {
    /// When the 1 ms mean first exceeds [`IMPACT_LEVEL`] (T), if it does.
    pub impact: Option<f64>,
    /// The largest 1 ms mean (over rho0 g H).
    pub peak: f64,
    /// When it is reached (T).
    pub peak_time: f64,
    /// The RMS of the 50 ms mean minus the experiment's curve over [`HISTORY_T`], at the
    /// run's samples (over rho0 g H); `None` if the run stopped before its end.
    pub history_rms: Option<f64>,
    /// The same against the experiment's curve through the same 50 ms mean (like with
    /// like: the digitised curve keeps its impact spike, the run's mean does not).
    pub history_rms_smoothed: Option<f64>,
    /// The fraction of samples from the impact on that read p <= 0 (0 without an impact).
    pub non_positive: f64,
}

/// The centred moving mean of `values` at `times` over `window` (s): at each sample, the
/// mean of the samples within half a window either side (fewer at the ends). Linear time.
pub fn moving_mean(times: &[f64], values: &[f64], window: f64) -> Vec<f64> {
    let (mut low, mut high, mut sum) = (0, 0, 0.0);
    let mut means = Vec::with_capacity(times.len());
    for &t in times {
        while high < times.len() && times[high] <= t + window / 2.0 {
            sum += values[high];
            high += 1;
        }
        while times[low] < t - window / 2.0 {
            sum -= values[low];
            low += 1;
        }
        means.push(sum / (high - low) as f64);
    }
    means
}

/// The figures of a series (`pressures` over rho0 g H at `times` in T) against `curve`;
/// `scale` is sqrt(g/H), which turns the windows' seconds into T; `complete` says whether
/// the run reached the history's end.
pub fn figures(
    times: &[f64],
    pressures: &[f64],
    scale: f64,
    curve: &Curve,
    complete: bool,
) -> SensorFigures {
    let peak_mean = moving_mean(times, pressures, PEAK_WINDOW * scale);
    let history = moving_mean(times, pressures, HISTORY_WINDOW * scale);
    let first = peak_mean.iter().position(|&p| p > IMPACT_LEVEL);
    let (peak_at, peak) =
        peak_mean.iter().enumerate().fold(
            (0, f64::MIN),
            |best, (k, &p)| if p > best.1 { (k, p) } else { best },
        );
    let experiment: Vec<f64> = times.iter().map(|&t| curve.at(t)).collect();
    let smoothed = moving_mean(times, &experiment, HISTORY_WINDOW * scale);
    let rms = |against: &[f64]| {
        let squares: Vec<f64> = (0..times.len())
            .filter(|&k| (HISTORY_T.0..=HISTORY_T.1).contains(&times[k]))
            .map(|k| (history[k] - against[k]).powi(2))
            .collect();
        (complete && !squares.is_empty())
            .then(|| (squares.iter().sum::<f64>() / squares.len() as f64).sqrt())
    };
    let after = first.map_or(&[][..], |k| &pressures[k..]);
    let non_positive = if after.is_empty() {
        0.0
    } else {
        after.iter().filter(|&&p| p <= 0.0).count() as f64 / after.len() as f64
    };
    SensorFigures {
        impact: first.map(|k| times[k]),
        peak,
        peak_time: times.get(peak_at).copied().unwrap_or(0.0),
        history_rms: rms(&experiment),
        history_rms_smoothed: rms(&smoothed),
        non_positive,
    }
}
