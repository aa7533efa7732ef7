//! The Reynolds numbers the lift and pitching-torque fits were fitted over, and how much of a bed
//! lies outside them (issue: the paper's bed runs at Re of order 1000–3000).
//!
//! - Zastawny et al. (2012, Int. J. Multiphase Flow 39, 227–239) fitted their coefficients to
//!   resolved simulations of single particles at `0.1 ≤ Re ≤ 300`.
//! - Sanjeevi et al. (2018, Int. J. Multiphase Flow 106, 325–337) fitted theirs at
//!   `0.1 ≤ Re ≤ 2000`.
//!
//! Outside those ranges a fit is extrapolated. The paper evaluated both fits wherever the bed took
//! them, without clamping, and so does this code. What it adds is a report of how often that
//! happens. `check` prints the ranges, `closures` marks extrapolated rows, and the run log gives
//! the share of particles outside each active fit.

use crate::components::{Pose, Velocity};
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::hydrodynamics::{Coupling, LocalGas, SlipState};
use crate::shape::Shape;
use bevy_ecs::prelude::*;

/// The Reynolds numbers a fit was made for, and where that is published.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FittedRange {
    /// Smallest Reynolds number of the fit's data.
    pub low: f64,
    /// Largest Reynolds number of the fit's data.
    pub high: f64,
    /// The publication of the fit.
    pub source: &'static str,
    /// Its short name in column names (`zastawny` in `zastawny_extrapolated`).
    pub key: &'static str,
}

/// Zastawny et al. (2012): `0.1 ≤ Re ≤ 300`.
pub const ZASTAWNY_RANGE: FittedRange = FittedRange {
    low: 0.1,
    high: 300.0,
    source: "Zastawny et al. (2012)",
    key: "zastawny",
};

/// Sanjeevi et al. (2018): `0.1 ≤ Re ≤ 2000`.
pub const SANJEEVI_RANGE: FittedRange = FittedRange {
    low: 0.1,
    high: 2000.0,
    source: "Sanjeevi et al. (2018)",
    key: "sanjeevi",
};

impl FittedRange {
    /// Whether `reynolds` lies inside the fitted range (ends included).
    pub fn contains(&self, reynolds: f64) -> bool {
        (self.low..=self.high).contains(&reynolds)
    }

    /// The share of `reynolds` outside the range, in [0, 1]; 0 for no particles.
    pub fn share_outside(&self, reynolds: &[f64]) -> f64 {
        if reynolds.is_empty() {
            return 0.0;
        }
        let outside = reynolds.iter().filter(|&&re| !self.contains(re)).count();
        outside as f64 / reynolds.len() as f64
    }
}

/// Every particle's Reynolds number as the drag would evaluate it in the present state: the gas
/// read as the drag reads it ([`LocalGas::read`]), in the drag's convention. It is worked out from
/// the particles and the gas alone, so it is the same after a resume from a checkpoint. Empty
/// without a gas.
pub fn particle_reynolds(world: &mut World) -> Vec<f64> {
    let mut query = world.query::<(&Pose, &Velocity, &Shape)>();
    let world = &*world;
    let (Some(gas), Some(settings), Some(coupling)) = (
        world.get_resource::<GasFields>(),
        world.get_resource::<GasSettings>(),
        world.get_resource::<Coupling>(),
    ) else {
        return Vec::new();
    };
    let properties = settings.properties();
    query
        .iter(world)
        .map(|(pose, velocity, shape)| {
            let (local, _) = LocalGas::read(gas, coupling.interpolation, pose, velocity);
            SlipState::new(shape, &properties, coupling.drag.reynolds, pose.axis(), local).reynolds
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ends belong to the range; the share counts both sides.
    #[test]
    fn ends_are_inside_and_both_sides_count() {
        assert!(ZASTAWNY_RANGE.contains(0.1) && ZASTAWNY_RANGE.contains(300.0));
        assert!(!ZASTAWNY_RANGE.contains(300.5) && !ZASTAWNY_RANGE.contains(0.05));
        let re = [0.01, 1.0, 250.0, 1000.0, 2500.0];
        assert_eq!(ZASTAWNY_RANGE.share_outside(&re), 3.0 / 5.0);
        assert_eq!(SANJEEVI_RANGE.share_outside(&re), 2.0 / 5.0);
        assert_eq!(SANJEEVI_RANGE.share_outside(&[]), 0.0);
    }
}
