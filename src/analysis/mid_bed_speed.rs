//! Mean vertical speed in the middle of the bed, for the study's findings: over the samples of the
//! window, the mean of `|v_z|` of the particles whose centre lies in the middle third of that
//! sample's bed, `h/3 ≤ z ≤ 2h/3` with `h` the bed height of [`super::time_series::bed_height`]:
//! `⟨|v_z|⟩_mid = Σ_t Σ_{p in band} |v_z(p, t)| / Σ_t N_band(t)`. The band follows the bed as it
//! expands, so the measure is of the bed's middle whatever its height.

use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// Running `⟨|v_z|⟩_mid`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MidBedSpeed {
    sum: f64,
    count: u64,
}

impl MidBedSpeed {
    /// No samples yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the particles of `sample` in the middle third of a bed of height `bed_height` (m).
    pub fn add(&mut self, sample: &Sample, bed_height: f64) {
        let (lo, hi) = (bed_height / 3.0, 2.0 * bed_height / 3.0);
        for p in &sample.particles {
            let z = f64::from(p.position.z);
            let vz = f64::from(p.velocity.z);
            if z >= lo && z <= hi && vz.is_finite() {
                self.sum += vz.abs();
                self.count += 1;
            }
        }
    }

    /// `⟨|v_z|⟩_mid` (m/s), NaN before any particle in the band.
    pub fn mean(&self) -> f64 {
        self.sum / self.count as f64
    }
}
