//! Orientation distribution (SPEC §7, Fig. 8, Eq. 20): the density `f_p(u_z)` of the axis's
//! vertical component over `[−1, 1]` in [`BINS`] bins of width `h = 0.05`, over all particles and
//! samples, `f_p(bin) = n(bin) / (N h)` with `N` the particle-samples counted, so `Σ f_p h = 1`.
//!
//! The sign of a rod's axis is arbitrary (`u` and `−u` are the same rod), so each particle counts
//! half in the bin of `u_z` and half in the mirror bin, the bin of `−u_z`: `f_p` is the density of
//! `u_z` under a random choice of sign, symmetric about 0, as the paper's figure is. A rod with
//! `u_z = 0` counts half in each of the two bins that meet at 0. Counts are integers (two halves
//! per particle), so the result does not depend on the order of the samples.
//!
//! The fractions of particle-samples with `|u_z| > 0.9` (along the flow) and `|u_z| < 0.1`
//! (across it) are counted alongside.

use super::csv_number;
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// Number of bins over `[−1, 1]`.
pub const BINS: usize = 40;
/// Bin width `h` of `u_z`.
pub const BIN_WIDTH: f64 = 2.0 / BINS as f64;

/// Running histogram of `u_z`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationDistribution {
    /// Half-counts per bin (each particle-sample adds 1 to its bin and 1 to the mirror bin).
    half_counts: Vec<u64>,
    /// Particle-samples counted.
    particles: u64,
    /// Particle-samples with `|u_z| > 0.9`.
    along: u64,
    /// Particle-samples with `|u_z| < 0.1`.
    across: u64,
}

impl Default for OrientationDistribution {
    fn default() -> Self {
        Self {
            half_counts: vec![0; BINS],
            particles: 0,
            along: 0,
            across: 0,
        }
    }
}

/// Bin of `u_z`: bin `b` holds `−1 + b h ≤ u_z < −1 + (b + 1) h`, the last bin also `u_z = 1`;
/// values beyond ±1 (round-off of a unit vector) go to the end bins.
fn bin(uz: f32) -> usize {
    let b = ((f64::from(uz) + 1.0) / BIN_WIDTH).floor();
    b.clamp(0.0, (BINS - 1) as f64) as usize
}

impl OrientationDistribution {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        self.half_counts.len() == other.half_counts.len()
    }

    /// No samples yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Count the axes of `sample` (axes with a non-finite `u_z` are skipped).
    pub fn add(&mut self, sample: &Sample) {
        for p in &sample.particles {
            let uz = p.axis.z;
            if !uz.is_finite() {
                continue;
            }
            let b = bin(uz);
            self.half_counts[b] += 1;
            self.half_counts[BINS - 1 - b] += 1;
            self.particles += 1;
            self.along += u64::from(uz.abs() > 0.9);
            self.across += u64::from(uz.abs() < 0.1);
        }
    }

    /// Lower edge of bin `b`, `−1 + b h`, computed as `(b − 20) h` so the edge at 0 is exact.
    pub fn bin_start(b: usize) -> f64 {
        (b as f64 - (BINS / 2) as f64) * BIN_WIDTH
    }

    /// `f_p` per bin (NaN before any particle).
    pub fn density(&self) -> [f64; BINS] {
        let norm = 2.0 * self.particles as f64 * BIN_WIDTH;
        std::array::from_fn(|b| self.half_counts[b] as f64 / norm)
    }

    /// Particle-samples counted.
    pub fn particles(&self) -> u64 {
        self.particles
    }

    /// Fraction of particle-samples with `|u_z| > 0.9` (NaN before any particle).
    pub fn fraction_along(&self) -> f64 {
        self.along as f64 / self.particles as f64
    }

    /// Fraction of particle-samples with `|u_z| < 0.1` (NaN before any particle).
    pub fn fraction_across(&self) -> f64 {
        self.across as f64 / self.particles as f64
    }
}

impl OrientationDistribution {
    /// The CSV table: `bin,u_z_low,u_z_high,u_z_centre,f_p`, one row per bin from `u_z = −1`.
    pub fn csv(&self) -> String {
        let mut out = String::from("bin,u_z_low,u_z_high,u_z_centre,f_p\n");
        for (b, f) in self.density().iter().enumerate() {
            let (lo, hi) = (Self::bin_start(b), Self::bin_start(b + 1));
            out += &format!(
                "{b},{},{},{},{}\n",
                csv_number(lo),
                csv_number(hi),
                csv_number((lo + hi) / 2.0),
                csv_number(*f)
            );
        }
        out
    }

    /// `f_p` as a histogram outline: each bin's value held across its width.
    fn outline(&self) -> Vec<(f64, f64)> {
        self.density()
            .iter()
            .enumerate()
            .flat_map(|(b, &f)| [(Self::bin_start(b), f), (Self::bin_start(b + 1), f)])
            .collect()
    }
}

/// Fig. 8: `f_p(u_z)` of every case of `cases` (`(name, distribution)`) on one pair of axes, as
/// histogram outlines; `subtitle` says over what.
pub fn figure(cases: &[(&str, &OrientationDistribution)], subtitle: &str) -> LineFamily {
    LineFamily {
        title: "Distribution of the axis's vertical component (Fig. 8, Eq. 20)".into(),
        subtitle: format!("bins of 0.05, u and −u counted half each; {subtitle}"),
        x_label: "vertical axis component u_z (–)".into(),
        y_label: "density f_p(u_z) (–)".into(),
        x_range: (-1.0, 1.0),
        y_range: None,
        curves: cases
            .iter()
            .map(|(name, d)| Curve {
                label: (*name).into(),
                points: d.outline(),
            })
            .collect(),
    }
}
