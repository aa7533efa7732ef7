//! The DEM time step and the simulation clock.

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// The DEM time step `Δt` (s).
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeStep {
    /// Step length (s).
    pub dt: f64,
}

/// Steps taken. Simulated time is `step · Δt` (no accumulated rounding).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SimulationClock {
    /// Completed DEM steps.
    pub step: u64,
}

/// Advance the clock by one step (the last system of every step).
pub fn advance_clock(mut clock: ResMut<SimulationClock>) {
    clock.step += 1;
}
