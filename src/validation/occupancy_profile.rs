//! The paper's Fig. 5: the bed's occupancy against height, and its expansion.
//!
//! `⟨n_p⟩(z)`, the mean number of particle centres per cell of each layer over the samples after
//! `from` ([`crate::analysis::occupancy`]), against what the paper states of it (Mema et al.
//! 2019, Sect. 4): a dip in the layers below `dip_below` (the inflow pushes the rods into the
//! layers above: their mean lies below the largest layer's), and a dilute top, `⟨n_p⟩` at most
//! `dilute_limit` in every layer above `dilute_above`. The bed height (the 99th percentile of the
//! centres' heights, [`crate::analysis::time_series::bed_height`]) is given with its time mean and
//! its fluctuation, the standard deviation over the samples: the bed's expansion.

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::analysis::block_means::mean_and_spread;
use crate::analysis::occupancy;
use crate::commands::analyze::window_analysis;
use anyhow::{Context, Result, bail};
use serde::Deserialize;

/// `Occupancy((run: "...", from: 2.0, dip_below: 0.06, dilute_above: 0.45, dilute_limit: 2.0,
/// source: "..."))` in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occupancy {
    /// The run (it must sample the bed).
    pub run: String,
    /// Start of the window (s): after the start-up.
    pub from: f64,
    /// Height below which the layers dip (m).
    pub dip_below: f64,
    /// Height above which the bed is dilute (m).
    pub dilute_above: f64,
    /// Largest `⟨n_p⟩` of a layer above `dilute_above`.
    pub dilute_limit: f64,
    /// Where the statements come from.
    pub source: String,
}

impl Occupancy {
    /// Read the occupancy profile and the bed height of the run after `from`.
    pub fn evaluate(&self, run: &FinishedRun) -> Result<CheckOutcome> {
        let analysis = window_analysis(&run.folder, self.from).with_context(|| format!("run {}", run.name))?;
        let layers = analysis.occupancy().layers();
        let below: Vec<f64> = layers.iter().filter(|l| l.z < self.dip_below).map(|l| l.mean_per_cell).collect();
        let Some((peak_z, peak)) = layers
            .iter()
            .filter(|l| l.z >= self.dip_below)
            .map(|l| (l.z, l.mean_per_cell))
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            bail!("run {}: no layer lies above dip_below = {} m", run.name, self.dip_below);
        };
        if below.is_empty() {
            bail!("run {}: no layer lies below dip_below = {} m", run.name, self.dip_below);
        }
        let dip = below.iter().sum::<f64>() / below.len() as f64;
        let top = layers
            .iter()
            .filter(|l| l.z > self.dilute_above)
            .map(|l| (l.z, l.mean_per_cell))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let heights: Vec<f64> = analysis.time_series().states().iter().filter_map(|s| s.bed_height).collect();
        let (height, fluctuation) = mean_and_spread(&heights);
        let dips = dip < peak;
        let dilute = top.is_none_or(|(_, n)| n <= self.dilute_limit);
        let (top_z, top_n) = top.unwrap_or((f64::NAN, f64::NAN));
        let window = format!("run {}, {} samples from t = {} s", run.name, heights.len(), self.from);
        Ok(CheckOutcome {
            quantity: format!(
                "⟨n_p⟩ below {} m against the bed's largest layer, and above {} m",
                self.dip_below, self.dilute_above
            ),
            run: run.name.clone(),
            measured: format!(
                "{dip:.2} below {} m against {peak:.2} at z = {peak_z:.4} m; at most {top_n:.2} above {} m (z = {top_z:.4} m)",
                self.dip_below, self.dilute_above
            ),
            reference: format!(
                "a dip (below the largest layer); at most {} above {} m",
                self.dilute_limit, self.dilute_above
            ),
            tolerance: "as stated".into(),
            pass: dips && dilute,
            source: self.source.clone(),
            notes: vec![
                format!(
                    "bed height (99th percentile of the centres): time mean {height:.4} m, fluctuation (standard deviation over the samples) {fluctuation:.4} m"
                ),
                format!(
                    "⟨n_p⟩ per layer: {}",
                    layers
                        .iter()
                        .map(|l| format!("{:.4} m: {:.2}", l.z, l.mean_per_cell))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ],
            figures: vec![(
                "occupancy".into(),
                occupancy::figure(&[(run.name.as_str(), analysis.occupancy())], &window),
            )],
        })
    }
}
