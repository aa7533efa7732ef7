//! One sample of the bed for the analyses of SPEC §7: every particle's centre, axis, velocity and
//! angular momentum at one moment, in single precision (what the sample file stores, so analyses
//! made during a run and afterwards from the file see the same numbers), and the gas pressure drop.

use glam::Vec3;

/// One particle in a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleSample {
    /// Centre of mass `r` (m).
    pub position: Vec3,
    /// Unit axis `u` (its sign is arbitrary: analyses use `u uᵀ` or `|u_z|`-symmetric bins).
    pub axis: Vec3,
    /// Velocity `v_p` (m/s).
    pub velocity: Vec3,
    /// Angular momentum about the centre in the lab frame, `I ω` (kg m²/s).
    pub angular_momentum: Vec3,
}

/// The bed at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Simulated time (s).
    pub time: f64,
    /// Pressure drop across the bed (Pa) as the run log gives it; `None` without gas.
    pub pressure_drop: Option<f64>,
    /// Every particle, in index order.
    pub particles: Vec<ParticleSample>,
}
