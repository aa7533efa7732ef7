//! The scatter of a run's summary numbers between windows: the analyses made again over
//! consecutive blocks of equal length, and each number's mean over the blocks with its standard
//! error `s / √n` (`s` the standard deviation of the `n` block values). Two cases differ by more
//! than their scatter when their block means differ by more than twice the combined error
//! `√(e_a² + e_b²)`. Blocks much longer than the bed's correlation time (the bubbling period,
//! and for the v_z profiles the circulation's reversals) make the block values close to
//! independent, which the error assumes. The lag-1 correlation of the block values tests it: for
//! independent values it lies within `±2/√n` (Bartlett's large-sample bound, about 95 %), so a
//! larger positive one says the blocks are too short and the error understates the scatter.

use super::run_analysis::{RunSummary, SUMMARY_HEADER};
use super::{AnalysisError, csv_number, write_text};
use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The summaries of consecutive blocks of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockSummaries {
    /// Each block's start and end time (s) and summary.
    pub blocks: Vec<(f64, f64, RunSummary)>,
}

/// The numbers of a summary that the blocks give a scatter for: name, unit, value.
fn quantities(s: &RunSummary) -> [(&'static str, &'static str, f64); 6] {
    [
        ("mean bed height", "m", s.mean_bed_height),
        ("mean Δp", "Pa", s.mean_pressure_drop),
        ("mid-bed ⟨|v_z|⟩", "m/s", s.mid_bed_speed),
        ("|u_z| > 0.9", "", s.fraction_along),
        ("|u_z| < 0.1", "", s.fraction_across),
        ("⟨|I ω|⟩", "kg m²/s", s.mean_angular_momentum),
    ]
}

/// The samples of each whole block of `block` seconds of the sample times `times` (increasing,
/// one every `interval`): block `k` holds the samples at `t_0 + k block ≤ t < t_0 + (k + 1) block`,
/// `t_0 = times[0]`, each boundary taken `slack` (half a time step) early so that a time a
/// rounding below it counts in the block it starts; a last block the samples do not fill (each
/// sample standing for the `interval` after it) is left out. Ranges index `times`.
pub fn block_ranges(times: &[f64], interval: f64, slack: f64, block: f64) -> Vec<Range<usize>> {
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Vec::new();
    };
    let whole = ((last - first + interval) / block + 1e-9).floor() as usize;
    (0..whole)
        .map(|k| {
            let (t0, t1) = (first + k as f64 * block, first + (k + 1) as f64 * block);
            times.partition_point(|&t| t < t0 - slack)..times.partition_point(|&t| t < t1 - slack)
        })
        .collect()
}

/// Mean and standard deviation `s` of `values` (the deviation with `n − 1`; NaN below two values).
pub fn mean_and_spread(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, variance.sqrt())
}

/// The lag-1 correlation of `values` in their order,
/// `r₁ = Σ_{k<n−1} (x_k − x̄)(x_{k+1} − x̄) / Σ_k (x_k − x̄)²`: near 0 for independent values, near
/// 1 for values that drift together; NaN below two values or when they are all equal.
pub fn lag_one_correlation(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return f64::NAN;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let variance: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    let covariance: f64 = values.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    if variance > 0.0 { covariance / variance } else { f64::NAN }
}

/// Mean and standard error `s / √n` of `values` ([`mean_and_spread`]).
pub fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let (mean, spread) = mean_and_spread(values);
    (mean, spread / (values.len() as f64).sqrt())
}

impl BlockSummaries {
    /// The blocks as CSV: `block_start_s,block_end_s` then the summary's columns, one row per
    /// block.
    pub fn csv(&self, name: &str) -> String {
        let mut out = format!("block_start_s,block_end_s,{SUMMARY_HEADER}\n");
        for (start, end, summary) in &self.blocks {
            let _ = write!(out, "{},{},{}", csv_number(*start), csv_number(*end), summary.csv_row(name));
        }
        out
    }

    /// Write `blocks.csv` ([`Self::csv`]) and `blocks.md` ([`Self::markdown`]) into `dir`, which
    /// exists; the files written.
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, AnalysisError> {
        let files = [
            (dir.join("blocks.csv"), self.csv(name)),
            (dir.join("blocks.md"), self.markdown(name)),
        ];
        for (file, text) in &files {
            write_text(file, text)?;
        }
        Ok(files.into_iter().map(|(f, _)| f).collect())
    }

    /// Each number's mean over the blocks ± its standard error, with the lag-1 correlation of its
    /// block values ([`lag_one_correlation`]), as a Markdown table; a correlation above `2/√n`
    /// is marked and explained under the table.
    pub fn markdown(&self, name: &str) -> String {
        let n = self.blocks.len();
        let bound = 2.0 / (n as f64).sqrt();
        let mut out = format!(
            "# Block means of {name}\n\n{n} blocks of {:.3} s from t = {} s; each number: the mean over the blocks ± its standard error s/√n.\n\n| quantity | mean ± error | unit | lag-1 correlation of the blocks |\n|---|---|---|---|\n",
            self.blocks.first().map_or(0.0, |b| b.1 - b.0),
            self.blocks.first().map_or(0.0, |b| b.0)
        );
        let mut correlated = false;
        for ((label, unit, mean, error), values) in self.means().into_iter().zip(self.values()) {
            let r = lag_one_correlation(&values);
            let mark = if r > bound {
                correlated = true;
                " (above 2/√n)"
            } else {
                ""
            };
            let _ = writeln!(
                out,
                "| {} | {mean:.5e} ± {error:.2e} | {unit} | {r:.2}{mark} |",
                label.replace('|', "\\|")
            );
        }
        if correlated {
            let _ = write!(
                out,
                "\nA lag-1 correlation above 2/√n = {bound:.2} says neighbouring blocks are not independent: the blocks are shorter than the bed's correlation time, and that number's error understates its scatter. Longer blocks (`--block`) give a fairer error.\n"
            );
        }
        out
    }

    /// Each number's values over the blocks, in block order (in the order of [`Self::means`]).
    fn values(&self) -> Vec<Vec<f64>> {
        let Some((_, _, first)) = self.blocks.first() else {
            return Vec::new();
        };
        (0..quantities(first).len())
            .map(|k| self.blocks.iter().map(|b| quantities(&b.2)[k].2).collect())
            .collect()
    }

    /// Each number's name, unit, mean over the blocks and standard error ([`mean_and_error`]);
    /// none without blocks.
    pub fn means(&self) -> Vec<(&'static str, &'static str, f64, f64)> {
        let Some((_, _, first)) = self.blocks.first() else {
            return Vec::new();
        };
        quantities(first)
            .iter()
            .zip(self.values())
            .map(|((label, unit, _), values)| {
                let (mean, error) = mean_and_error(&values);
                (*label, *unit, mean, error)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples every 0.01 s (1 000 steps of 1e-5 s) from 1 s to 7 s inclusive, their times the
    /// step count times the step as a run writes them: 601, as a run sampled from 1 s to its end
    /// at 7 s leaves. In 0.5 s blocks each block holds 50 of them and the sample at 7 s, alone in
    /// a thirteenth block, is left out, so there are 12. A time a rounding below a block's start
    /// (1.5 − 1e-12) counts in the block it starts, and a window one sample short of its last
    /// block leaves that block out (samples from 1 to 2.99 s fill four blocks, from 1 to 2.98 s
    /// three).
    #[test]
    fn blocks_are_whole_and_start_half_a_step_early() {
        let slack = 0.5e-5;
        let times: Vec<f64> = (0..=600).map(|i| (100_000 + 1_000 * i) as f64 * 1e-5).collect();
        let ranges = block_ranges(&times, 0.01, slack, 0.5);
        assert_eq!(ranges.len(), 12);
        assert!(ranges.iter().enumerate().all(|(k, r)| *r == (50 * k..50 * (k + 1))), "{ranges:?}");
        let rounded = [1.0, 1.49, 1.5 - 1e-12, 1.51, 1.99];
        assert_eq!(block_ranges(&rounded, 0.01, slack, 0.5), vec![0..2, 2..5]);
        let upto = |last: f64| -> Vec<f64> { (0..).map(|i| 1.0 + i as f64 * 0.01).take_while(|t| *t <= last + 1e-9).collect() };
        assert_eq!(block_ranges(&upto(2.99), 0.01, slack, 0.5).len(), 4);
        assert_eq!(block_ranges(&upto(2.98), 0.01, slack, 0.5).len(), 3);
        assert!(block_ranges(&[], 0.01, slack, 0.5).is_empty());
    }

    /// The spread uses `n − 1`: the values 1, 2, 3 have mean 2 and standard deviation 1.
    #[test]
    fn spread_is_the_sample_deviation() {
        assert_eq!(mean_and_spread(&[1.0, 2.0, 3.0]), (2.0, 1.0));
    }

    /// The lag-1 correlation from its definition: an alternating series 1, −1, 1, −1 has mean 0,
    /// Σ x² = 4 and neighbour products −1 three times, so r₁ = −3/4; a steady rise 1, 2, 3, 4 has
    /// deviations ∓1.5, ∓0.5, Σ = 5 and products 0.75 − 0.25 + 0.75 = 1.25, so r₁ = 1/4; equal
    /// values and a single value have none.
    #[test]
    fn lag_one_correlation_by_hand() {
        assert_eq!(lag_one_correlation(&[1.0, -1.0, 1.0, -1.0]), -0.75);
        assert_eq!(lag_one_correlation(&[1.0, 2.0, 3.0, 4.0]), 0.25);
        assert!(lag_one_correlation(&[2.0, 2.0, 2.0]).is_nan());
        assert!(lag_one_correlation(&[2.0]).is_nan());
    }

    /// 16 blocks whose mid-bed speed keeps its sign for eight blocks and then turns, as a
    /// circulation longer than the blocks makes it: mean 0, Σ x² = 16, and 14 of the 15
    /// neighbour products +1, one −1, so r₁ = 13/16 = 0.8125, above 2/√16 = 0.5, and the table
    /// marks it. The bed height alternates block by block, r₁ = −15/16: not marked.
    #[test]
    fn blocks_that_drift_together_are_marked() {
        let summary = |k: usize| RunSummary {
            samples: 10,
            mean_bed_height: if k.is_multiple_of(2) { 1.0 } else { -1.0 },
            mean_pressure_drop: 1000.0 + k as f64,
            mid_bed_speed: if k < 8 { 1.0 } else { -1.0 },
            fraction_along: 0.2,
            fraction_across: 0.1,
            mean_angular_momentum: 1e-9,
            bubbling: Err("none".into()),
            bed_cycle: Err("none".into()),
        };
        let blocks = BlockSummaries {
            blocks: (0..16).map(|k| (k as f64, k as f64 + 1.0, summary(k))).collect(),
        };
        let table = blocks.markdown("case");
        let row = |name: &str| table.lines().find(|l| l.starts_with(&format!("| {name} "))).unwrap().to_string();
        assert!(row("mid-bed").ends_with("| 0.81 (above 2/√n) |"), "{table}");
        assert!(row("mean bed height").ends_with("| -0.94 |"), "{table}");
        assert!(
            table.contains("2/√n = 0.50 says neighbouring blocks are not independent"),
            "{table}"
        );
    }

    /// The standard error of 1, 2, 3: s = 1, so 1/√3.
    #[test]
    fn standard_error() {
        let (mean, error) = mean_and_error(&[1.0, 2.0, 3.0]);
        assert_eq!(mean, 2.0);
        assert!((error - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    }
}
