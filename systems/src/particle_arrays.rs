//! The particle state the DEM step advances, as contiguous arrays in spatial order.
//!
//! Between coupling steps the arrays are the live state: the integrator, the neighbour list and
//! the contact pass read and write them and nothing else, in the order of the neighbour grid's
//! cells (refreshed at each neighbour-list build), so that neighbours sit close in memory. The ECS
//! components stay the model's public face, and the two are kept in step at fixed points:
//!
//! - [`gather_particles`], the first system of the step, copies the components into the arrays
//!   when the components are newer (the first step, or after code outside the step changed them);
//! - [`publish_motion`] copies pose and velocity into the components on coupling steps, before
//!   the gas systems read them, and [`collect_hydrodynamic_forces`] takes the forces those systems
//!   wrote back into the arrays;
//! - [`publish_state`] copies everything into the components for code outside the step (outputs,
//!   checkpoints, guards), which the simulation calls before it lets such code read the world.
//!
//! `order[k]` is the query row (the particle's place in the component tables) of array index `k`,
//! and `rank` is its inverse.

use crate::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use crate::domain::Domain;
use crate::shape::{MassProperties, Shape};
use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};
use rayon::prelude::*;

/// Particles per parallel task of the array loops.
pub const PARTICLE_CHUNK: usize = 512;

/// What a pair test needs of one particle: one cache line.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct ParticleGeometry {
    /// Centre of mass `r` (m).
    pub position: DVec3,
    /// Unit axis `u`.
    pub axis: DVec3,
    /// Cylinder radius `R` (m).
    pub radius: f64,
    /// Half shaft length `l/2` (m).
    pub half_shaft: f64,
}

/// What a contact force needs of one particle besides its geometry.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct ParticleMotion {
    /// Velocity `v_p` (m/s).
    pub velocity: DVec3,
    /// Angular velocity `ω = I⁻¹ L` (rad/s).
    pub angular_velocity: DVec3,
    /// Mass (kg).
    pub mass: f64,
}

/// The rotational state the integrator advances besides `ω`.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct ParticleRotation {
    /// Orientation (body frame to lab frame).
    pub orientation: DQuat,
    /// Angular momentum `L` about the centre, lab frame (kg m²/s).
    pub angular_momentum: DVec3,
}

/// The forces and torques on one particle the integrator applies: the contact sums of the last
/// contact pass and the hydrodynamic forces held since the last coupling step.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct ParticleLoad {
    /// Sum of the contact forces (N).
    pub contact_force: DVec3,
    /// Sum of the contact torques about the centre (N m).
    pub contact_torque: DVec3,
    /// Total hydrodynamic force `F_D + F_p + F_L` ([`HydroForce::total_force`]) (N).
    pub hydro_force: DVec3,
    /// Hydrodynamic torque (N m).
    pub hydro_torque: DVec3,
}

/// The mass, radius and shaft shared by every particle of a bed of equal particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformParticles {
    /// Mass (kg).
    pub mass: f64,
    /// Cylinder radius `R` (m).
    pub radius: f64,
    /// Half shaft length `l/2` (m).
    pub half_shaft: f64,
}

/// The particle state, in spatial order.
#[derive(Resource, Default, Debug)]
pub struct ParticleArrays {
    /// Geometry per array index.
    pub geometry: Vec<ParticleGeometry>,
    /// Motion per array index.
    pub motion: Vec<ParticleMotion>,
    /// Orientation and angular momentum per array index.
    pub rotation: Vec<ParticleRotation>,
    /// Forces and torques per array index.
    pub load: Vec<ParticleLoad>,
    /// Mass and inertia per array index.
    pub mass: Vec<MassProperties>,
    /// Query row of each array index.
    pub order: Vec<u32>,
    /// Array index of each query row.
    pub rank: Vec<u32>,
    /// The mass, radius and shaft every particle has, when all have the same (set by the gather).
    pub uniform: Option<UniformParticles>,
    /// Whether the arrays hold the current state. While they do not (before the first step, or
    /// after the components were changed from outside the step), the components do, and the next
    /// step gathers them first.
    pub live: bool,
    /// Whether the components hold everything the arrays hold (after [`publish_state`]).
    pub published: bool,
}

impl ParticleArrays {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.geometry.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.geometry.is_empty()
    }

    /// Whether every particle's state (centre, axis, orientation, velocities, angular momentum,
    /// contact and hydrodynamic forces and torques) is finite and every centre lies in `domain`;
    /// `None` when the arrays are not the live state. A finite sum of a particle's values clears
    /// it in one test, since NaN and ±inf carry through a sum.
    pub fn finite_and_inside(&self, domain: &Domain) -> Option<bool> {
        if !self.live {
            return None;
        }
        Some(
            (&self.geometry, &self.motion, &self.rotation, &self.load)
                .into_par_iter()
                .with_min_len(4 * PARTICLE_CHUNK)
                .all(|(g, m, r, l)| {
                    let q = r.orientation;
                    let sum = g.position
                        + g.axis
                        + m.velocity
                        + m.angular_velocity
                        + r.angular_momentum
                        + l.contact_force
                        + l.contact_torque
                        + l.hydro_force
                        + l.hydro_torque;
                    (sum.element_sum() + q.x + q.y + q.z + q.w).is_finite() && domain.contains(g.position)
                }),
        )
    }

    /// Reorder so that new index `k` holds what old index `permutation[k]` held.
    pub fn permute(&mut self, permutation: &[u32]) {
        fn reorder<T: Copy + Send + Sync>(v: &mut Vec<T>, permutation: &[u32]) {
            if v.len() == permutation.len() {
                *v = permutation
                    .par_iter()
                    .with_min_len(PARTICLE_CHUNK)
                    .map(|&p| v[p as usize])
                    .collect();
            }
        }
        reorder(&mut self.geometry, permutation);
        reorder(&mut self.motion, permutation);
        reorder(&mut self.rotation, permutation);
        reorder(&mut self.load, permutation);
        reorder(&mut self.mass, permutation);
        reorder(&mut self.order, permutation);
        self.index_ranks();
    }

    /// Set the order to the identity (query order), e.g. after the particle count changed.
    pub fn reset_order(&mut self, n: usize) {
        self.order = (0..n as u32).collect();
        self.index_ranks();
    }

    /// Recompute `rank` as the inverse of `order`.
    pub fn index_ranks(&mut self) {
        // Every row is in `order` once: grouping the places by row gives each row its one place.
        self.rank = crate::grouping::group(&self.order, self.order.len(), |&row| row).1;
    }
}

/// The components the arrays are gathered from and published to.
pub type StateQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Pose,
        &'static Velocity,
        &'static AngularMomentum,
        &'static ContactForce,
        &'static HydroForce,
        &'static Shape,
        &'static MassProperties,
    ),
>;

/// Where each query row sits: `starts[c]` is the first row of table chunk `c`.
fn chunk_starts(lengths: impl Iterator<Item = usize>) -> Vec<usize> {
    lengths
        .scan(0, |start, len| {
            let s = *start;
            *start += len;
            Some(s)
        })
        .collect()
}

/// The chunk holding query row `row` and the row's place in it.
#[inline]
fn locate(starts: &[usize], row: u32) -> (usize, usize) {
    let row = row as usize;
    let c = starts.partition_point(|&s| s <= row) - 1;
    (c, row - starts[c])
}

/// Copy the whole state of every particle from the components into [`ParticleArrays`], in its
/// order, when the components are newer (see the module doc); otherwise do nothing.
pub fn gather_particles(particles: StateQuery, mut arrays: ResMut<ParticleArrays>) {
    if arrays.live {
        return;
    }
    let arrays = arrays.as_mut();
    let n = particles.iter().len();
    if arrays.order.len() != n {
        arrays.reset_order(n);
    }
    arrays.geometry.resize(n, ParticleGeometry::default());
    arrays.motion.resize(n, ParticleMotion::default());
    arrays.rotation.resize(n, ParticleRotation::default());
    arrays.load.resize(n, ParticleLoad::default());
    arrays.mass.resize(n, MassProperties::new(1.0, 1.0, 1.0));
    let chunks: Vec<_> = particles.contiguous_iter().expect("particle components are table-stored").collect();
    let starts = chunk_starts(chunks.iter().map(|c| c.0.len()));
    (
        &mut arrays.geometry,
        &mut arrays.motion,
        &mut arrays.rotation,
        &mut arrays.load,
        &mut arrays.mass,
        &arrays.order,
    )
        .into_par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(geometry, motion, rotation, load, mass_out, &row)| {
            let (c, r) = locate(&starts, row);
            let (pose, velocity, momentum, contact, hydro, shape, mass) = &chunks[c];
            *geometry = ParticleGeometry {
                position: pose[r].position,
                axis: pose[r].axis(),
                radius: shape[r].radius,
                half_shaft: shape[r].half_shaft(),
            };
            *motion = ParticleMotion {
                velocity: velocity[r].linear,
                angular_velocity: velocity[r].angular,
                mass: mass[r].mass,
            };
            *rotation = ParticleRotation {
                orientation: pose[r].orientation,
                angular_momentum: momentum[r].0,
            };
            *load = ParticleLoad {
                contact_force: contact[r].force,
                contact_torque: contact[r].torque,
                hydro_force: hydro[r].total_force(),
                hydro_torque: hydro[r].torque,
            };
            *mass_out = mass[r];
        });
    arrays.uniform = arrays.geometry.first().zip(arrays.motion.first()).and_then(|(g0, m0)| {
        let same = arrays
            .geometry
            .par_iter()
            .all(|g| g.radius == g0.radius && g.half_shaft == g0.half_shaft)
            && arrays.motion.par_iter().all(|m| m.mass == m0.mass);
        same.then_some(UniformParticles {
            mass: m0.mass,
            radius: g0.radius,
            half_shaft: g0.half_shaft,
        })
    });
    arrays.live = true;
    arrays.published = true;
}

/// Pose and velocity of array index `k`, as components.
#[inline]
fn pose_and_velocity(arrays: &ParticleArrays, k: usize) -> (Pose, Velocity) {
    let (g, m, r) = (&arrays.geometry[k], &arrays.motion[k], &arrays.rotation[k]);
    (
        Pose {
            position: g.position,
            orientation: r.orientation,
        },
        Velocity {
            linear: m.velocity,
            angular: m.angular_velocity,
        },
    )
}

/// Copy pose and velocity from the arrays into the components (coupling steps, before the gas
/// systems read them).
pub fn publish_motion(mut particles: Query<(&mut Pose, &mut Velocity)>, arrays: Res<ParticleArrays>) {
    let rank = &arrays.rank;
    let mut start = 0;
    for (mut poses, mut velocities) in particles.contiguous_iter_mut().expect("particle components are table-stored") {
        let len = poses.len();
        (poses.bypass_change_detection(), velocities.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .for_each(|(r, (pose, velocity))| {
                (*pose, *velocity) = pose_and_velocity(&arrays, rank[start + r] as usize);
            });
        start += len;
    }
}

/// Take the hydrodynamic forces the gas systems wrote into the components (coupling steps, after
/// the `Hydrodynamics` phase) into the arrays.
pub fn collect_hydrodynamic_forces(particles: Query<&HydroForce>, mut arrays: ResMut<ParticleArrays>) {
    let arrays = arrays.as_mut();
    let chunks: Vec<&[HydroForce]> = particles.contiguous_iter().expect("hydrodynamic forces are table-stored").collect();
    let starts = chunk_starts(chunks.iter().map(|c| c.len()));
    (&mut arrays.load, &arrays.order)
        .into_par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(load, &row)| {
            let (c, r) = locate(&starts, row);
            let hydro = &chunks[c][r];
            load.hydro_force = hydro.total_force();
            load.hydro_torque = hydro.torque;
        });
}

/// Copy the whole state from the arrays into the components, so that code outside the step reads
/// the current state from them. Does nothing when they already hold it.
pub fn publish_state(world: &mut World) {
    world.resource_scope(|world, mut arrays: Mut<ParticleArrays>| {
        if !arrays.live || arrays.published {
            return;
        }
        let arrays = arrays.as_mut();
        let rank = &arrays.rank;
        let mut query = world.query::<(&mut Pose, &mut Velocity, &mut AngularMomentum, &mut ContactForce)>();
        let mut start = 0;
        for (mut poses, mut velocities, mut momenta, mut contacts) in
            query.contiguous_iter_mut(world).expect("particle components are table-stored")
        {
            let len = poses.len();
            (
                poses.bypass_change_detection(),
                velocities.bypass_change_detection(),
                momenta.bypass_change_detection(),
                contacts.bypass_change_detection(),
            )
                .into_par_iter()
                .enumerate()
                .with_min_len(PARTICLE_CHUNK)
                .for_each(|(r, (pose, velocity, momentum, contact))| {
                    let k = rank[start + r] as usize;
                    (*pose, *velocity) = pose_and_velocity(arrays, k);
                    momentum.0 = arrays.rotation[k].angular_momentum;
                    let load = &arrays.load[k];
                    *contact = ContactForce {
                        force: load.contact_force,
                        torque: load.contact_torque,
                    };
                });
            start += len;
        }
        arrays.published = true;
    });
}
