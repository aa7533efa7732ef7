//! The scatter of a run's summary numbers between windows: the analyses made again over
//! consecutive blocks of equal length, and each number's mean over the blocks with its standard
//! error `s / √n` (`s` the standard deviation of the `n` block values). Two cases differ by more
//! than their scatter when their block means differ by more than twice the combined error
//! `√(e_a² + e_b²)`. Blocks much longer than the bed's correlation time (the bubbling period)
//! make the block values close to independent, which the error assumes.

use super::run_analysis::{RunSummary, SUMMARY_HEADER};
use super::{AnalysisError, csv_number, write_text};
use std::fmt::Write as _;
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

/// Mean and standard deviation `s` of `values` (the deviation with `n − 1`; NaN below two values).
pub fn mean_and_spread(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, variance.sqrt())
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

    /// Each number's mean over the blocks ± its standard error, as a Markdown table.
    pub fn markdown(&self, name: &str) -> String {
        let mut out = format!(
            "# Block means of {name}\n\n{} blocks of {:.3} s from t = {} s; each number: the mean over the blocks ± its standard error s/√n.\n\n| quantity | mean ± error | unit |\n|---|---|---|\n",
            self.blocks.len(),
            self.blocks.first().map_or(0.0, |b| b.1 - b.0),
            self.blocks.first().map_or(0.0, |b| b.0)
        );
        for (label, unit, mean, error) in self.means() {
            let _ = writeln!(out, "| {} | {mean:.5e} ± {error:.2e} | {unit} |", label.replace('|', "\\|"));
        }
        out
    }

    /// Each number's name, unit, mean over the blocks and standard error ([`mean_and_error`]);
    /// none without blocks.
    pub fn means(&self) -> Vec<(&'static str, &'static str, f64, f64)> {
        let Some((_, _, first)) = self.blocks.first() else {
            return Vec::new();
        };
        quantities(first)
            .iter()
            .enumerate()
            .map(|(k, (label, unit, _))| {
                let values: Vec<f64> = self.blocks.iter().map(|b| quantities(&b.2)[k].2).collect();
                let (mean, error) = mean_and_error(&values);
                (*label, *unit, mean, error)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spread uses `n − 1`: the values 1, 2, 3 have mean 2 and standard deviation 1.
    #[test]
    fn spread_is_the_sample_deviation() {
        assert_eq!(mean_and_spread(&[1.0, 2.0, 3.0]), (2.0, 1.0));
    }

    /// The standard error of 1, 2, 3: s = 1, so 1/√3.
    #[test]
    fn standard_error() {
        let (mean, error) = mean_and_error(&[1.0, 2.0, 3.0]);
        assert_eq!(mean, 2.0);
        assert!((error - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    }
}
