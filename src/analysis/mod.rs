//! The analyses of SPEC §7: running accumulators fed one [`Sample`](crate::output::sample::Sample) at a
//! time (no sample is kept), each defined on the analysis grid ([`grid::AnalysisGrid`], the gas
//! grid), their CSV files and figures per run ([`run_analysis::RunAnalysis`]) and the overlays and
//! summary of a study ([`study_analysis::StudyAnalysis`]).

pub mod angular_momentum_map;
pub mod block_means;
pub mod grid;
pub mod mid_bed_speed;
pub mod occupancy;
pub mod orientation;
pub mod orientation_map;
pub mod run_analysis;
pub mod study_analysis;
pub mod time_series;
pub mod velocity_profile;

use crate::output::plot::PlotError;
use std::path::PathBuf;

/// Why an analysis cannot be set up or written.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The analysis grid's cell size is not a positive length, or the box is not a positive size.
    #[error("analysis grid: {0}")]
    Grid(String),
    /// A file or folder could not be written.
    #[error("cannot write {}", file.display())]
    Io {
        /// The file or folder.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Write `text` to `file` atomically, with the file named in the error.
fn write_text(file: &std::path::Path, text: &str) -> Result<(), AnalysisError> {
    crate::output::atomic::write_atomic(file, text.as_bytes()).map_err(|source| AnalysisError::Io {
        file: file.to_owned(),
        source,
    })
}

/// A number for a CSV cell: empty when not finite (no data), else the shortest form that reads
/// back to the same `f64`, in exponent form (`9.6e-9`) below 1e-4 or from 1e15 in magnitude.
fn csv_number(x: f64) -> String {
    if !x.is_finite() {
        String::new()
    } else if x != 0.0 && !(1e-4..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// A number for headings and legends: six significant digits, shortest form (no float noise
/// such as 1.9000000000000001).
fn short(x: f64) -> String {
    format!("{x:.5e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |rounded| rounded.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CSV numbers read back exactly, small ones in exponent form, missing ones empty; heading
    /// numbers lose the float noise.
    #[test]
    fn number_formats() {
        assert_eq!(csv_number(0.0675), "0.0675");
        assert_eq!(csv_number(9.626725224745266e-9), "9.626725224745266e-9");
        assert_eq!(csv_number(0.0), "0");
        assert_eq!(csv_number(f64::NAN), "");
        assert_eq!(short(1.9000000000000001), "1.9");
        assert_eq!(short(0.015), "0.015");
    }
}
