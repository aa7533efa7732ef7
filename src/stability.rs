//! Placeholder of the stability guards, replaced by the guards branch.

use crate::simulation::Simulation;

/// Limits of the guards.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuardSpec;

/// A failed guard.
#[derive(Debug, thiserror::Error)]
#[error("unstable")]
pub struct Instability;

/// Check the guards.
pub fn check_stability(_sim: &mut Simulation, _limits: &GuardSpec) -> Result<(), Instability> {
    Ok(())
}
