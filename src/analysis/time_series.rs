//! Time series of the bed: its height and the gas pressure drop at each sample, and the dominant
//! period of each. One `(t, h, Δp)` triple is kept per sample (not the particles), so a run of
//! 10⁵ samples keeps a few MB.
//!
//! - **Bed height** `h(t)`: the 99th percentile of the particle centres' heights at `t`
//!   (nearest rank: the `⌈0.99 N⌉`-th lowest of the `N` finite heights), so the few particles
//!   thrown into the freeboard do not set it.
//! - **Bubbling period**: the inverse of the dominant frequency of the mean-removed pressure
//!   drop, the peak of its power `P(f) = |Σ_n (Δp_n − ⟨Δp⟩) e^{−2πi f t_n}|²` over
//!   `f_m = m / T`, `m = 1, 2, …`, with `T = N Δt` the window (`Δt` the mean sample spacing) and
//!   `f_m` up to the Nyquist frequency `1 / (2 Δt)` or [`MAX_FREQUENCY`], whichever is lower. A
//!   Fourier peak is used rather than the spacing of mean crossings because noise on the signal
//!   adds crossings but only spreads a little power over all frequencies. The frequency is
//!   resolved to `1 / T`. The peak must be at `m ≥ 2` (two periods in the window) or no period is
//!   given.
//! - **Bed cycle**: the same transform of the bed height `h(t)`. This is the cycle the paper's
//!   Fig. 4 follows (the bed expands, reaches its largest height and falls back), so it is the
//!   one to set against its 1.2 s. The pressure drop also rises and falls with every bubble that
//!   erupts, so its peak can sit at a harmonic of the bed's cycle.

use super::csv_number;
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// Highest frequency searched for the bubbling peak (Hz): bubbling beds cycle at about 0.5 to
/// 5 Hz (the paper's cycle lasts about 1.2 s), so this leaves a wide margin and bounds the work of
/// the transform at `N · T · 25` terms.
pub const MAX_FREQUENCY: f64 = 25.0;

/// The bed at one sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedState {
    /// Simulated time (s).
    pub time: f64,
    /// Bed height `h` (m), `None` for a sample without particles.
    pub bed_height: Option<f64>,
    /// Pressure drop `Δp` (Pa), `None` without gas.
    pub pressure_drop: Option<f64>,
}

/// The dominant period of a signal: of the pressure drop (the bubbling period) or of the bed
/// height (the bed cycle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bubbling {
    /// Dominant frequency `f = m / T` (Hz).
    pub frequency: f64,
    /// Its period `1 / f` (s).
    pub period: f64,
    /// The frequency resolution `1 / T` (Hz).
    pub resolution: f64,
    /// The window `T = N Δt` (s).
    pub window: f64,
}

/// Running bed height and pressure drop.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeSeries {
    states: Vec<BedState>,
}

/// The 99th percentile (nearest rank) of the finite heights of the particle centres of `sample`.
pub fn bed_height(sample: &Sample) -> Option<f64> {
    let mut z: Vec<f32> = sample.particles.iter().map(|p| p.position.z).filter(|z| z.is_finite()).collect();
    if z.is_empty() {
        return None;
    }
    let rank = ((0.99 * z.len() as f64).ceil() as usize).clamp(1, z.len());
    let (_, h, _) = z.select_nth_unstable_by(rank - 1, f32::total_cmp);
    Some(f64::from(*h))
}

impl TimeSeries {
    /// No samples yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Record the bed height and pressure drop of `sample`; returns the bed height.
    pub fn add(&mut self, sample: &Sample) -> Option<f64> {
        let state = BedState {
            time: sample.time,
            bed_height: bed_height(sample),
            pressure_drop: sample.pressure_drop.filter(|p| p.is_finite()),
        };
        self.states.push(state);
        state.bed_height
    }

    /// The states in order of time.
    pub fn states(&self) -> Vec<BedState> {
        let mut states = self.states.clone();
        states.sort_by(|a, b| a.time.total_cmp(&b.time));
        states
    }

    /// Mean bed height over the samples with particles (NaN if none).
    pub fn mean_bed_height(&self) -> f64 {
        mean(self.states.iter().filter_map(|s| s.bed_height))
    }

    /// Mean pressure drop over the samples that have one (NaN if none).
    pub fn mean_pressure_drop(&self) -> f64 {
        mean(self.states.iter().filter_map(|s| s.pressure_drop))
    }

    /// The bubbling period of the pressure drop, or why there is none.
    pub fn bubbling(&self) -> Result<Bubbling, String> {
        self.period_of(|s| s.pressure_drop)
    }

    /// The bed cycle: the dominant period of the bed height, or why there is none.
    pub fn bed_cycle(&self) -> Result<Bubbling, String> {
        self.period_of(|s| s.bed_height)
    }

    /// The dominant period of `value` over the samples that have it, in order of time.
    fn period_of(&self, value: impl Fn(&BedState) -> Option<f64>) -> Result<Bubbling, String> {
        let signal: Vec<(f64, f64)> = self.states().iter().filter_map(|s| Some((s.time, value(s)?))).collect();
        dominant_period(&signal)
    }
}

/// Mean of `values` in the order given (NaN when empty).
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// The dominant period of `(t, x)` pairs in order of time (the transform of the module doc).
pub fn dominant_period(signal: &[(f64, f64)]) -> Result<Bubbling, String> {
    let n = signal.len();
    if n < 4 {
        return Err(format!("{n} samples; at least 4 are needed"));
    }
    let (t0, t1) = (signal[0].0, signal[n - 1].0);
    let spacing = (t1 - t0) / (n - 1) as f64;
    if !(spacing > 0.0 && spacing.is_finite()) {
        return Err("the samples do not span a time interval".into());
    }
    let window = n as f64 * spacing;
    let average = mean(signal.iter().map(|s| s.1));
    let highest = ((n / 2) as f64).min((MAX_FREQUENCY * window).floor()) as usize;
    let power = |m: usize| {
        let omega = std::f64::consts::TAU * m as f64 / window;
        let (re, im) = signal.iter().fold((0.0, 0.0), |(re, im), &(t, x)| {
            let (s, c) = (omega * (t - t0)).sin_cos();
            (re + (x - average) * c, im - (x - average) * s)
        });
        re * re + im * im
    };
    let (best, peak) = (1..=highest.max(1))
        .map(|m| (m, power(m)))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if best == 0 || peak <= 0.0 {
        return Err("the signal does not fluctuate".into());
    }
    if best < 2 {
        return Err(format!(
            "the strongest fluctuation has one period or less in the {window:.3} s window; two are needed"
        ));
    }
    let frequency = best as f64 / window;
    Ok(Bubbling {
        frequency,
        period: 1.0 / frequency,
        resolution: 1.0 / window,
        window,
    })
}

impl TimeSeries {
    /// The CSV table: `time_s,bed_height_m,pressure_drop_pa` in order of time; a missing value is
    /// empty.
    pub fn csv(&self) -> String {
        let mut out = String::from("time_s,bed_height_m,pressure_drop_pa\n");
        for s in self.states() {
            out += &format!(
                "{},{},{}\n",
                csv_number(s.time),
                s.bed_height.map_or_else(String::new, csv_number),
                s.pressure_drop.map_or_else(String::new, csv_number)
            );
        }
        out
    }

    /// Whether any sample has a pressure drop.
    pub fn has_pressure_drop(&self) -> bool {
        self.states.iter().any(|s| s.pressure_drop.is_some())
    }

    /// The time range of the samples (0 to 1 s when there are none or one).
    fn time_range(&self) -> (f64, f64) {
        let lo = self.states.iter().map(|s| s.time).fold(f64::INFINITY, f64::min);
        let hi = self.states.iter().map(|s| s.time).fold(f64::NEG_INFINITY, f64::max);
        if hi > lo { (lo, hi) } else { (0.0, 1.0) }
    }
}

/// The bed height and the pressure drop against time, `("bed_height", figure)` and
/// `("pressure_drop", figure)`, each with one curve per case of `cases`; the pressure drop only
/// when a case has one.
pub fn figures(cases: &[(&str, &TimeSeries)], subtitle: &str) -> Vec<(&'static str, LineFamily)> {
    let lo = cases.iter().map(|(_, s)| s.time_range().0).fold(f64::INFINITY, f64::min);
    let hi = cases.iter().map(|(_, s)| s.time_range().1).fold(f64::NEG_INFINITY, f64::max);
    let x_range = if hi > lo { (lo, hi) } else { (0.0, 1.0) };
    let curves = |value: fn(&BedState) -> Option<f64>| {
        cases
            .iter()
            .map(|(name, s)| Curve {
                label: (*name).into(),
                points: s.states().iter().map(|b| (b.time, value(b).unwrap_or(f64::NAN))).collect(),
            })
            .collect::<Vec<_>>()
    };
    // The range of each quantity, 5 % wider each side, so its variation fills the figure.
    let span = |value: fn(&BedState) -> Option<f64>| {
        let values = || cases.iter().flat_map(|(_, s)| s.states.iter().filter_map(value));
        let (lo, hi) = (values().fold(f64::INFINITY, f64::min), values().fold(f64::NEG_INFINITY, f64::max));
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.05 * hi.abs().max(1e-9) };
        (lo.is_finite() && hi.is_finite()).then_some((lo - pad, hi + pad))
    };
    let mut out = vec![(
        "bed_height",
        LineFamily {
            title: "Bed height against time".into(),
            subtitle: format!("99th percentile of the particle centres' heights; {subtitle}"),
            x_label: "time t (s)".into(),
            y_label: "bed height h (m)".into(),
            x_range,
            y_range: span(|b| b.bed_height),
            curves: curves(|b| b.bed_height),
        },
    )];
    if cases.iter().any(|(_, s)| s.has_pressure_drop()) {
        out.push((
            "pressure_drop",
            LineFamily {
                title: "Gas pressure drop against time".into(),
                subtitle: subtitle.into(),
                x_label: "time t (s)".into(),
                y_label: "pressure drop Δp (Pa)".into(),
                x_range,
                y_range: span(|b| b.pressure_drop),
                curves: curves(|b| b.pressure_drop),
            },
        ));
    }
    out
}
