//! Velocity Verlet for translation (Mema 2019, Eq. 1) and the symmetric rotation splitting
//! (Eq. 2, SPEC §3), as the two halves of the step.
//!
//! First half: `v ← v + (F/m) Δt/2`, `r ← r + v Δt`, `L ← L + T Δt/2`, free-rotor update of `q` over
//! `Δt`. Second half, after the forces of the new positions: `v ← v + (F/m) Δt/2`,
//! `L ← L + T Δt/2`. `F` is contact + hydrodynamic + gravity `m g`; `T` is contact + hydrodynamic.

use crate::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use crate::free_rotor;
use crate::shape::MassProperties;
use crate::time::TimeStep;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Gravitational acceleration `g` (m/s²).
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gravity(pub DVec3);

/// What the integrator advances.
type MotionQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static mut Pose,
        &'static mut Velocity,
        &'static mut AngularMomentum,
        &'static MassProperties,
        &'static ContactForce,
        &'static HydroForce,
    ),
>;

/// Run `kick` on every particle in parallel, table by table.
fn for_each_particle(
    particles: &mut MotionQuery,
    kick: impl Fn(&mut Pose, &mut Velocity, &mut AngularMomentum, &MassProperties, DVec3, DVec3) + Sync,
) {
    for (mut pose, mut velocity, mut momentum, mass, contact, hydro) in
        particles.contiguous_iter_mut().expect("particle components are table-stored")
    {
        (
            pose.bypass_change_detection(),
            velocity.bypass_change_detection(),
            momentum.bypass_change_detection(),
            mass,
            contact,
            hydro,
        )
            .into_par_iter()
            .with_min_len(512)
            .for_each(|(pose, velocity, momentum, mass, contact, hydro)| {
                let force = contact.force + hydro.total_force();
                let torque = contact.torque + hydro.torque;
                kick(pose, velocity, momentum, mass, force, torque);
            });
    }
}

/// First half of the step: half kick, drift, rotor.
pub fn integrate_first_half(mut particles: MotionQuery, step: Res<TimeStep>, gravity: Res<Gravity>) {
    let (dt, g) = (step.dt, gravity.0);
    for_each_particle(&mut particles, |pose, velocity, momentum, mass, force, torque| {
        velocity.linear += (force * mass.inverse_mass + g) * (0.5 * dt);
        pose.position += velocity.linear * dt;
        momentum.0 += torque * (0.5 * dt);
        pose.orientation = free_rotor::rotate(pose.orientation, momentum.0, mass, dt);
        velocity.angular = free_rotor::angular_velocity(pose.orientation, momentum.0, mass);
    });
}

/// Second half of the step: half kick with the new forces.
pub fn integrate_second_half(mut particles: MotionQuery, step: Res<TimeStep>, gravity: Res<Gravity>) {
    let (dt, g) = (step.dt, gravity.0);
    for_each_particle(&mut particles, |pose, velocity, momentum, mass, force, torque| {
        velocity.linear += (force * mass.inverse_mass + g) * (0.5 * dt);
        momentum.0 += torque * (0.5 * dt);
        velocity.angular = free_rotor::angular_velocity(pose.orientation, momentum.0, mass);
    });
}
