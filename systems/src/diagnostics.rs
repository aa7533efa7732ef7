//! Whole-bed diagnostics: kinetic energies, momentum, potential energy.

use crate::components::{AngularMomentum, Pose, Velocity};
use crate::shape::MassProperties;
use bevy_ecs::prelude::*;
use glam::DVec3;

/// Sums over all particles, in query order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BedEnergy {
    /// Translational kinetic energy `Σ ½ m v²` (J).
    pub translational: f64,
    /// Rotational kinetic energy `Σ ½ L·ω` (J).
    pub rotational: f64,
    /// Gravitational potential energy `Σ −m g·r` (J).
    pub potential: f64,
    /// Largest particle speed (m/s).
    pub max_speed: f64,
    /// Total mass (kg).
    pub mass: f64,
    /// Number of particles.
    pub count: usize,
}

impl BedEnergy {
    /// Measure the bed in `world` under gravity `g`.
    pub fn measure(world: &mut World, g: DVec3) -> Self {
        let mut query = world.query::<(&Pose, &Velocity, &AngularMomentum, &MassProperties)>();
        let mut e = Self::default();
        for (pose, velocity, momentum, mass) in query.iter(world) {
            e.translational += 0.5 * mass.mass * velocity.linear.length_squared();
            e.rotational += 0.5 * momentum.0.dot(velocity.angular);
            e.potential -= mass.mass * g.dot(pose.position);
            e.max_speed = e.max_speed.max(velocity.linear.length());
            e.mass += mass.mass;
            e.count += 1;
        }
        e
    }

    /// Root-mean-square speed, mass-weighted: `√(2 E_trans / Σm)` (m/s).
    pub fn rms_speed(&self) -> f64 {
        if self.mass > 0.0 {
            (2.0 * self.translational / self.mass).sqrt()
        } else {
            0.0
        }
    }

    /// Total kinetic energy (J).
    pub fn kinetic(&self) -> f64 {
        self.translational + self.rotational
    }
}
