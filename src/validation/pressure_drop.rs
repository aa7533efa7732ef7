//! A fluidised bed's pressure drop: its time mean against the bed's buoyant weight per area, and
//! its dominant period against a measured bubbling cycle.
//!
//! **Mean.** Once a bed is fluidised the gas carries it: the time mean of the pressure drop
//! across it, less the gas column's own weight `ρ_f |g| H` (`H` the box height: the log's
//! `pressure_drop_Pa` is the pressure at the distributor against the outlet's), equals
//! `N (ρ_p − ρ_f) V |g| / A` with `A` the cross-section (the mixture's momentum balance; the wall
//! shear on the gas is what is left). The window from `from` to the run's end is cut into blocks
//! of `block` seconds; the spread of the block means (their standard deviation) is the scatter
//! between windows, and that over `√n` the statistical error of the mean.
//!
//! **Period.** The dominant period of the mean-removed pressure drop over the same kind of
//! window ([`dominant_period`]), or of the bed height (the bed cycle,
//! [`crate::analysis::time_series::TimeSeries::bed_cycle`]), against the reference period,
//! resolved to `P² / T` for a window `T`.

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::analysis::block_means::mean_and_spread;
use crate::analysis::time_series::dominant_period;
use crate::commands::analyze::window_analysis;
use crate::output::plot::{Curve, LineFamily};
use anyhow::{Context, Result, bail};
use serde::Deserialize;

/// `MeanPressureDrop((run: "...", from: 1.0, block: 0.5, tolerance: 0.03, source: "..."))` in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanPressureDrop {
    /// The run.
    pub run: String,
    /// Start of the averaging window (s): after the start-up.
    pub from: f64,
    /// Length of the blocks whose means give the scatter (s).
    pub block: f64,
    /// Largest relative difference of the mean from the buoyant weight per area.
    pub tolerance: f64,
    /// Where the reference comes from.
    pub source: String,
}

/// What a [`BubblingPeriod`] check takes the period of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
pub enum CycleSignal {
    /// The pressure drop of the run's log.
    #[default]
    PressureDrop,
    /// The bed height of the run's samples (the bed cycle; the run must sample the bed).
    BedHeight,
}

/// `BubblingPeriod((run: "...", from: 1.0, reference: 1.2, tolerance: 0.25, source: "..."))` in a
/// case's `checks`, with `signal: BedHeight` for the bed cycle.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BubblingPeriod {
    /// The run.
    pub run: String,
    /// The signal whose period is taken (default: the pressure drop).
    #[serde(default)]
    pub signal: CycleSignal,
    /// Start of the window (s).
    pub from: f64,
    /// The reference period (s).
    pub reference: f64,
    /// Largest relative difference of the period from the reference.
    pub tolerance: f64,
    /// Where the reference comes from.
    pub source: String,
}

/// The means of the consecutive whole blocks of `block` seconds of `series` from `from`: block `k`
/// holds the points with `from + k block ≤ t < from + (k + 1) block`; a last block that the
/// series does not reach the end of is left out.
pub fn block_means(series: &[(f64, f64)], from: f64, block: f64) -> Vec<(f64, f64)> {
    let Some(&(end, _)) = series.last() else {
        return Vec::new();
    };
    let whole = ((end - from) / block + 1e-9).floor().max(0.0) as usize;
    (0..whole)
        .filter_map(|k| {
            let (t0, t1) = (from + k as f64 * block, from + (k + 1) as f64 * block);
            let inside: Vec<f64> = series.iter().filter(|p| p.0 >= t0 && p.0 < t1).map(|p| p.1).collect();
            (!inside.is_empty()).then(|| (0.5 * (t0 + t1), inside.iter().sum::<f64>() / inside.len() as f64))
        })
        .collect()
}

impl MeanPressureDrop {
    /// Compare the mean bed pressure drop after `from` with the buoyant weight per area.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        let column = run.gas_column()?;
        let particles = run.final_state()?.particle_count();
        let weight = run.buoyant_weight_per_area(particles)?;
        let bed = run.bed_pressure_drop()?;
        let window: Vec<f64> = bed.iter().filter(|p| p.0 >= self.from).map(|p| p.1).collect();
        let blocks = block_means(&bed, self.from, self.block);
        if blocks.len() < 2 {
            bail!(
                "run {} reaches t = {:.3} s: fewer than two blocks of {} s after t = {} s; run it longer",
                run.name,
                bed.last().map_or(0.0, |p| p.0),
                self.block,
                self.from
            );
        }
        let (mean, _) = mean_and_spread(&window);
        let (_, spread) = mean_and_spread(&blocks.iter().map(|b| b.1).collect::<Vec<_>>());
        let error = spread / (blocks.len() as f64).sqrt();
        let difference = (mean - weight) / weight;
        let end = bed.last().map_or(self.from, |p| p.0);
        let figure = LineFamily {
            title: "Pressure drop across the bed".into(),
            subtitle: format!(
                "run {}: less the gas column {column:.2} Pa; mean after {} s {mean:.1} Pa, buoyant weight per area {weight:.1} Pa",
                run.name, self.from
            ),
            x_label: "t (s)".into(),
            y_label: "Δp − ρ_f g H (Pa)".into(),
            x_range: (bed.first().map_or(0.0, |p| p.0), end),
            y_range: None,
            curves: vec![
                Curve {
                    label: "Δp − ρ_f g H".into(),
                    points: bed.clone(),
                },
                Curve {
                    label: format!("means of {} s blocks", self.block),
                    points: blocks.clone(),
                },
                Curve {
                    label: "N (ρ_p − ρ_f) V g / A".into(),
                    points: vec![(self.from, weight), (end, weight)],
                },
            ],
        };
        Ok(CheckOutcome {
            quantity: format!("time-mean Δp − ρ_f g H from {} s", self.from),
            run: run.name.clone(),
            measured: format!("{mean:.1} ± {error:.1} Pa"),
            reference: format!("{weight:.1} Pa"),
            tolerance: format!("{:.1} %", 100.0 * self.tolerance),
            pass: difference.abs() <= self.tolerance,
            source: self.source.clone(),
            notes: vec![
                format!("relative difference {:+.2} %", 100.0 * difference),
                format!(
                    "{} blocks of {} s: spread {spread:.1} Pa ({:.2} % of the weight), statistical error of the mean {error:.1} Pa",
                    blocks.len(),
                    self.block,
                    100.0 * spread / weight
                ),
                format!("{particles} particles, gas column {column:.2} Pa"),
            ],
            figures: vec![(format!("{}_pressure_drop", run.name), figure)],
        })
    }
}

impl BubblingPeriod {
    /// Compare the dominant period of the signal after `from` with the reference.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        let (bubbling, what) = match self.signal {
            CycleSignal::PressureDrop => {
                let signal: Vec<(f64, f64)> = run.bed_pressure_drop()?.into_iter().filter(|p| p.0 >= self.from).collect();
                (dominant_period(&signal), "Δp")
            }
            CycleSignal::BedHeight => {
                let analysis = window_analysis(&run.folder, self.from).with_context(|| format!("run {}", run.name))?;
                (analysis.time_series().bed_cycle(), "the bed height")
            }
        };
        let bubbling = bubbling.map_err(|why| anyhow::anyhow!("run {}: no period of {what}: {why}", run.name))?;
        let resolution = bubbling.period * bubbling.period * bubbling.resolution;
        let difference = (bubbling.period - self.reference) / self.reference;
        Ok(CheckOutcome {
            quantity: format!("dominant period of {what} from {} s", self.from),
            run: run.name.clone(),
            measured: format!("{:.3} s (± {resolution:.3} s)", bubbling.period),
            reference: format!("{} s", self.reference),
            tolerance: format!("{:.0} %", 100.0 * self.tolerance),
            pass: difference.abs() <= self.tolerance,
            source: self.source.clone(),
            notes: vec![
                format!("frequency {:.3} Hz over a {:.2} s window", bubbling.frequency, bubbling.window),
                format!("relative difference {:+.1} %", 100.0 * difference),
            ],
            figures: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points at the middles of 0.01 s intervals up to 2.5 s, 1 before t = 1.25 s and 3 after:
    /// the blocks from 0.5 s of 0.5 s mean 1, 2 (half and half) and 3, and the block from 2 s,
    /// which the series does not finish, is left out.
    #[test]
    fn block_means_take_whole_blocks() {
        let series: Vec<(f64, f64)> = (0..249)
            .map(|i| ((i as f64 + 0.5) * 0.01, if i < 125 { 1.0 } else { 3.0 }))
            .collect();
        let blocks = block_means(&series, 0.5, 0.5);
        assert_eq!(blocks.iter().map(|b| b.1).collect::<Vec<_>>(), vec![1.0, 2.0, 3.0], "{blocks:?}");
    }
}
