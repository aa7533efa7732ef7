//! A contiguous copy of the particle state that the contact and neighbour loops read.
//!
//! The ECS components stay the state of record; once per step [`gather_particles`] copies what
//! the hot loops need, in table order, into one array so that neighbour look-ups are plain
//! indexing. Index `k` here is the particle's row in query order, the same order in which
//! contact forces are written back.

use crate::components::{Pose, Velocity};
use crate::shape::{MassProperties, Shape};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// What a contact evaluation needs of one particle, packed in two cache lines.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct ParticleState {
    /// Centre of mass `r` (m).
    pub position: DVec3,
    /// Unit axis `u`.
    pub axis: DVec3,
    /// Velocity `v_p` (m/s).
    pub velocity: DVec3,
    /// Angular velocity `ω` (rad/s).
    pub angular_velocity: DVec3,
    /// Cylinder radius `R` (m).
    pub radius: f64,
    /// Half shaft length `l/2` (m).
    pub half_shaft: f64,
    /// Mass (kg).
    pub mass: f64,
}

/// The gathered particle states, in query order.
#[derive(Resource, Default, Debug)]
pub struct ParticleArrays {
    /// One entry per particle.
    pub states: Vec<ParticleState>,
}

/// The query whose table order defines particle indices.
pub type ParticleQuery<'w, 's> = Query<'w, 's, (&'static Pose, &'static Velocity, &'static Shape, &'static MassProperties)>;

/// Copy pose, velocity, shape and mass of every particle into [`ParticleArrays`].
pub fn gather_particles(particles: ParticleQuery, mut arrays: ResMut<ParticleArrays>) {
    let arrays = arrays.as_mut();
    arrays.states.resize(particles.iter().len(), ParticleState::default());
    let mut offset = 0;
    for (pose, velocity, shape, mass) in particles.contiguous_iter().expect("particle components are table-stored") {
        let out = &mut arrays.states[offset..offset + pose.len()];
        (out, pose, velocity, shape, mass)
            .into_par_iter()
            .for_each(|(out, pose, velocity, shape, mass)| {
                *out = ParticleState {
                    position: pose.position,
                    axis: pose.axis(),
                    velocity: velocity.linear,
                    angular_velocity: velocity.angular,
                    radius: shape.radius,
                    half_shaft: shape.half_shaft(),
                    mass: mass.mass,
                };
            });
        offset += pose.len();
    }
}
