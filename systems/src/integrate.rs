//! Velocity Verlet for translation (Mema 2019, Eq. 1) and the symmetric rotation splitting
//! (Eq. 2, SPEC §3), as the two halves of the step.
//!
//! First half: `v ← v + (F/m) Δt/2`, `r ← r + v Δt`, `L ← L + T Δt/2`, free-rotor update of `q` over
//! `Δt`. Second half, after the forces of the new positions: `v ← v + (F/m) Δt/2`,
//! `L ← L + T Δt/2`. `F` is contact + hydrodynamic + gravity `m g`; `T` is contact + hydrodynamic.
//! Both halves advance the particle arrays, the live state between coupling steps
//! (`particle_arrays`).

use crate::components::axis_of;
use crate::free_rotor;
use crate::particle_arrays::{PARTICLE_CHUNK, ParticleArrays};
use crate::time::TimeStep;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Gravitational acceleration `g` (m/s²).
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gravity(pub DVec3);

/// First half of the step on the arrays: half kick, drift, rotor; the geometry's axis follows
/// the new orientation.
pub fn integrate_first_half(mut arrays: ResMut<ParticleArrays>, step: Res<TimeStep>, gravity: Res<Gravity>) {
    let (dt, g) = (step.dt, gravity.0);
    let arrays = arrays.as_mut();
    arrays.published = false;
    (
        &mut arrays.geometry,
        &mut arrays.motion,
        &mut arrays.rotation,
        &arrays.load,
        &arrays.mass,
    )
        .into_par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(geometry, motion, rotation, load, mass)| {
            let force = load.contact_force + load.hydro_force;
            let torque = load.contact_torque + load.hydro_torque;
            motion.velocity += (force * mass.inverse_mass + g) * (0.5 * dt);
            geometry.position += motion.velocity * dt;
            rotation.angular_momentum += torque * (0.5 * dt);
            rotation.orientation = free_rotor::rotate(rotation.orientation, rotation.angular_momentum, mass, dt);
            motion.angular_velocity = free_rotor::angular_velocity(rotation.orientation, rotation.angular_momentum, mass);
            geometry.axis = axis_of(rotation.orientation);
        });
}

/// Second half of the step on the arrays: half kick with the new forces.
pub fn integrate_second_half(mut arrays: ResMut<ParticleArrays>, step: Res<TimeStep>, gravity: Res<Gravity>) {
    let (dt, g) = (step.dt, gravity.0);
    let arrays = arrays.as_mut();
    arrays.published = false;
    (&mut arrays.motion, &mut arrays.rotation, &arrays.load, &arrays.mass)
        .into_par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(motion, rotation, load, mass)| {
            let force = load.contact_force + load.hydro_force;
            let torque = load.contact_torque + load.hydro_torque;
            motion.velocity += (force * mass.inverse_mass + g) * (0.5 * dt);
            rotation.angular_momentum += torque * (0.5 * dt);
            motion.angular_velocity = free_rotor::angular_velocity(rotation.orientation, rotation.angular_momentum, mass);
        });
}
