//! Two runs with the same statistics: a warm-started case against the same case started cold.
//!
//! Each run's samples from `from` on are cut into blocks of `block` seconds and analysed block by
//! block ([`crate::commands::analyze::block_summaries`]); each summary number (bed height, Δp, mid-bed
//! `⟨|v_z|⟩`, the tails `|u_z| > 0.9` and `|u_z| < 0.1` of `f_p(u_z)`, `⟨|I ω|⟩`) has its mean
//! over the blocks and standard error `e = s/√n`. The runs agree on a number when their means
//! differ by at most `sigmas` combined errors `√(e_a² + e_b²)`; the check passes when they agree
//! on every number.

use super::finished_run::FinishedRun;
use super::outcome::CheckOutcome;
use crate::commands::analyze::block_summaries;
use anyhow::{Context, Result};
use serde::Deserialize;

/// `SameStatistics((runs: ["cold", "warm"], from: 1.0, block: 0.5, sigmas: 2.5, source: "..."))`
/// in a case's `checks`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SameStatistics {
    /// The two runs compared: the reference first.
    pub runs: Vec<String>,
    /// Start of the window (s), the same for both.
    pub from: f64,
    /// Length of the blocks whose scatter gives the errors (s).
    pub block: f64,
    /// Largest difference of the means in combined standard errors.
    pub sigmas: f64,
    /// Why the runs should agree.
    pub source: String,
}

impl SameStatistics {
    /// Compare the block means of the two runs (`runs`: those of [`Self::runs`], in order).
    pub fn evaluate(&self, runs: &[&FinishedRun]) -> Result<CheckOutcome> {
        let (a, b) = (runs[0], runs[1]);
        let means = |run: &FinishedRun| -> Result<_> {
            let blocks = block_summaries(&run.folder, Some(self.from), self.block).with_context(|| format!("run {}", run.name))?;
            Ok((blocks.blocks.len(), blocks.means()))
        };
        let ((blocks_a, means_a), (blocks_b, means_b)) = (means(a)?, means(b)?);
        let mut worst = (0.0_f64, "");
        let mut notes = vec![format!(
            "{blocks_a} blocks of {} s from t = {} s in {}, {blocks_b} in {}; each number: mean over the blocks ± its standard error",
            self.block, self.from, a.name, b.name
        )];
        for ((label, unit, mean_a, error_a), (_, _, mean_b, error_b)) in means_a.iter().zip(&means_b) {
            if !(mean_a.is_finite() && mean_b.is_finite()) {
                continue;
            }
            let combined = error_a.hypot(*error_b);
            // Equal means are no apart whatever their errors (bit-identical runs have none).
            let distance = if mean_a == mean_b {
                0.0
            } else {
                (mean_b - mean_a).abs() / combined
            };
            notes.push(format!(
                "{label}: {mean_a:.5e} ± {error_a:.2e} against {mean_b:.5e} ± {error_b:.2e} {unit}: {distance:.2} combined errors apart"
            ));
            if distance.is_nan() || distance > worst.0 {
                worst = (distance, label);
            }
        }
        Ok(CheckOutcome {
            quantity: format!("the block-mean statistics of {} against {}", b.name, a.name),
            run: format!("{}, {}", a.name, b.name),
            measured: format!("largest difference {:.2} combined errors ({})", worst.0, worst.1),
            reference: "the same means".into(),
            tolerance: format!("{} combined errors on each number", self.sigmas),
            pass: worst.0 <= self.sigmas,
            source: self.source.clone(),
            notes,
            figures: Vec::new(),
        })
    }
}
