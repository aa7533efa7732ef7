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
//! and `rank` is its inverse. A process of a decomposed bed ([`crate::decomposed_bed`]) holds
//! only some rows, its own particles and its ghosts (`owned`); the rows it does not hold have the
//! place [`ABSENT`].

use crate::components::{AngularMomentum, ContactForce, HydroForce, Pose, Velocity};
use crate::domain::Domain;
use crate::scratch::Scratch;
use crate::shape::{MassProperties, Shape};
use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};
use rayon::prelude::*;

/// Particles per parallel task of the array loops.
pub const PARTICLE_CHUNK: usize = 512;

/// The place ([`ParticleArrays::rank`]) of a query row the arrays do not hold.
pub const ABSENT: u32 = u32::MAX;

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

/// The mass, inertia, radius and shaft shared by every particle of a bed of equal particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformParticles {
    /// Mass and inertia.
    pub mass_properties: MassProperties,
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
    /// Mass and inertia per array index; empty in a bed of equal particles, whose one mass and
    /// inertia are [`UniformParticles::mass_properties`].
    pub mass: Vec<MassProperties>,
    /// Query row of each array index.
    pub order: Vec<u32>,
    /// Array index of each query row ([`ABSENT`] for a row the arrays do not hold).
    pub rank: Vec<u32>,
    /// Empty when the arrays hold the whole bed. In a process of a decomposed bed, whether each
    /// array index is a particle the process owns; the others are ghosts, copies of particles
    /// other processes own ([`crate::decomposed_bed`]).
    pub owned: Vec<bool>,
    /// The mass, radius and shaft every particle has, when all have the same (set by the gather).
    pub uniform: Option<UniformParticles>,
    /// Whether the arrays hold the current state. While they do not (before the first step, or
    /// after the components were changed from outside the step), the components do, and the next
    /// step gathers them first.
    pub live: bool,
    /// Whether the components hold everything the arrays hold (after [`publish_state`]).
    pub published: bool,
    /// Where [`ParticleArrays::permute`] gathers each array, and the neighbour search lays out
    /// its columns of centres.
    pub scratch: Scratch,
}

/// Reorder `list` so that new index `k` holds what old index `permutation[k]` held, gathering
/// it into `scratch` and copying it back.
fn reorder<T: Copy + Send + Sync>(list: &mut [T], permutation: &[u32], scratch: &mut Scratch) {
    if list.len() != permutation.len() {
        return;
    }
    let gathered = scratch.fill(list.len(), |k| list[permutation[k] as usize]);
    list.par_chunks_mut(PARTICLE_CHUNK)
        .zip(gathered.par_chunks(PARTICLE_CHUNK))
        .for_each(|(to, from)| to.copy_from_slice(from));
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
    ///
    /// Each array is gathered into [`ParticleArrays::scratch`] and copied back, so that a
    /// rebuild allocates nothing here (see [`crate::scratch`]).
    pub fn permute(&mut self, permutation: &[u32]) {
        let scratch = &mut self.scratch;
        reorder(&mut self.geometry, permutation, scratch);
        reorder(&mut self.motion, permutation, scratch);
        reorder(&mut self.rotation, permutation, scratch);
        reorder(&mut self.load, permutation, scratch);
        reorder(&mut self.mass, permutation, scratch);
        reorder(&mut self.order, permutation, scratch);
        reorder(&mut self.owned, permutation, scratch);
        self.index_ranks();
    }

    /// Whether this process owns array index `k`: always, unless the bed is decomposed.
    #[inline]
    pub fn owns(&self, k: usize) -> bool {
        self.owned.get(k).copied().unwrap_or(true)
    }

    /// Whether this process owns the particle of query row `row`: always in a whole bed; in a
    /// decomposed one, not for ghosts and rows held elsewhere.
    #[inline]
    pub fn owns_row(&self, row: usize) -> bool {
        held(self, row).is_some()
    }

    /// The array indices in increasing query row.
    pub fn rows_in_order(&self) -> std::borrow::Cow<'_, [u32]> {
        if self.rank.len() == self.order.len() {
            std::borrow::Cow::Borrowed(&self.rank)
        } else {
            std::borrow::Cow::Owned(self.rank.iter().copied().filter(|&k| k != ABSENT).collect())
        }
    }

    /// Set the order to the identity (query order), e.g. after the particle count changed.
    pub fn reset_order(&mut self, n: usize) {
        self.order = (0..n as u32).collect();
        self.index_ranks();
    }

    /// Recompute `rank` as the inverse of `order`: over the rows up to the highest held, those not
    /// held [`ABSENT`].
    pub fn index_ranks(&mut self) {
        let rows = self.order.iter().max().map_or(0, |&r| r as usize + 1);
        if rows == self.order.len() {
            // Every row is in `order` once: grouping the places by row gives each row its one place.
            self.rank = crate::grouping::group(&self.order, rows, |&row| row).1;
        } else {
            self.rank = vec![ABSENT; rows];
            for (k, &row) in self.order.iter().enumerate() {
                self.rank[row as usize] = k as u32;
            }
        }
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
    // The whole bed, which a decomposed bed's next step splits again.
    arrays.owned.clear();
    arrays.geometry.resize(n, ParticleGeometry::default());
    arrays.motion.resize(n, ParticleMotion::default());
    arrays.rotation.resize(n, ParticleRotation::default());
    arrays.load.resize(n, ParticleLoad::default());
    let chunks: Vec<_> = particles.contiguous_iter().expect("particle components are table-stored").collect();
    let starts = chunk_starts(chunks.iter().map(|c| c.0.len()));
    let first = chunks.iter().find_map(|(.., shape, mass)| shape.first().zip(mass.first()));
    arrays.uniform = first.and_then(|(&shape0, &mass0)| {
        // Over each table's particles in parallel: a bed of one kind of particle is one table.
        let same = chunks.iter().all(|(.., shape, mass)| {
            shape.par_iter().with_min_len(PARTICLE_CHUNK).all(|&s| s == shape0)
                && mass.par_iter().with_min_len(PARTICLE_CHUNK).all(|&m| m == mass0)
        });
        same.then_some(UniformParticles {
            mass_properties: mass0,
            radius: shape0.radius,
            half_shaft: shape0.half_shaft(),
        })
    });
    // One mass and inertia for a bed of equal particles; one per particle otherwise.
    if arrays.uniform.is_some() {
        arrays.mass = Vec::new();
    } else {
        arrays.mass.resize(n, MassProperties::new(1.0, 1.0, 1.0));
        (&mut arrays.mass, &arrays.order)
            .into_par_iter()
            .with_min_len(PARTICLE_CHUNK)
            .for_each(|(mass_out, &row)| {
                let (c, r) = locate(&starts, row);
                let (.., mass) = &chunks[c];
                *mass_out = mass[r];
            });
    }
    (
        &mut arrays.geometry,
        &mut arrays.motion,
        &mut arrays.rotation,
        &mut arrays.load,
        &arrays.order,
    )
        .into_par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(geometry, motion, rotation, load, &row)| {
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

/// The array index of query row `row` when this process owns it: always in a whole bed; in a
/// decomposed one, not for ghosts and rows held elsewhere.
#[inline]
fn held(arrays: &ParticleArrays, row: usize) -> Option<usize> {
    let k = *arrays.rank.get(row)?;
    (k != ABSENT && arrays.owns(k as usize)).then_some(k as usize)
}

/// How many particles ahead the coupling's copies between the arrays and the components ask for
/// the memory they will read ([`prefetch`]): the arrays are in the neighbour search's order and
/// the components in the query's, so each particle's read lands on cache lines of its own.
const PREFETCH_AHEAD: usize = 16;

/// Ask the processor to bring `item`'s cache line in (x86-64 only; a hint that changes no value).
#[inline(always)]
fn prefetch<T>(item: Option<&T>) {
    #[cfg(target_arch = "x86_64")]
    if let Some(item) = item {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: SSE is part of every x86-64 processor, and a prefetch reads no memory the
        // program sees and cannot fault.
        unsafe { _mm_prefetch::<_MM_HINT_T0>((item as *const T).cast()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = item;
}

/// Copy pose and velocity from the arrays into the components (coupling steps, before the gas
/// systems read them).
pub fn publish_motion(mut particles: Query<(&mut Pose, &mut Velocity)>, arrays: Res<ParticleArrays>) {
    let mut start = 0;
    for (mut poses, mut velocities) in particles.contiguous_iter_mut().expect("particle components are table-stored") {
        let len = poses.len();
        (poses.bypass_change_detection(), velocities.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .for_each(|(r, (pose, velocity))| {
                if let Some(ahead) = held(&arrays, start + r + PREFETCH_AHEAD) {
                    prefetch(arrays.geometry.get(ahead));
                    prefetch(arrays.motion.get(ahead));
                    prefetch(arrays.rotation.get(ahead));
                }
                if let Some(k) = held(&arrays, start + r) {
                    (*pose, *velocity) = pose_and_velocity(&arrays, k);
                }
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
    let order = &arrays.order;
    (&mut arrays.load, order)
        .into_par_iter()
        .enumerate()
        .with_min_len(PARTICLE_CHUNK)
        .for_each(|(k, (load, &row))| {
            if let Some(&ahead) = order.get(k + PREFETCH_AHEAD) {
                let (c, r) = locate(&starts, ahead);
                prefetch(chunks[c].get(r));
            }
            let (c, r) = locate(&starts, row);
            let hydro = &chunks[c][r];
            load.hydro_force = hydro.total_force();
            load.hydro_torque = hydro.torque;
        });
}

/// Copy the whole state from the arrays into the components, so that code outside the step reads
/// the current state from them; whether it did (nothing is done when they already hold it). In a
/// decomposed bed it writes the particles this process owns:
/// [`publish_bed_state`](crate::decomposed_bed::publish_bed_state) completes them.
pub fn publish_state(world: &mut World) -> bool {
    world.resource_scope(|world, mut arrays: Mut<ParticleArrays>| {
        if !arrays.live || arrays.published {
            return false;
        }
        let arrays = arrays.as_mut();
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
                    let Some(k) = held(arrays, start + r) else {
                        return;
                    };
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
        true
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_ecs::system::RunSystemOnce;

    /// The gather finds a bed of equal particles and holds their one mass and inertia, and holds
    /// one each, in array order, for a bed of unequal ones (a rod among shorter ones).
    #[test]
    fn gather_holds_one_mass_for_equal_particles_and_one_each_otherwise() {
        let rod = Shape::from_length_and_diameter(0.012, 0.003);
        let short = Shape::from_length_and_diameter(0.006, 0.003);
        let gathered = |shapes: &[Shape]| {
            let mut world = World::new();
            world.insert_resource(ParticleArrays::default());
            for (k, &shape) in shapes.iter().enumerate() {
                world.spawn((
                    Pose {
                        position: DVec3::splat(0.01 * k as f64),
                        orientation: DQuat::IDENTITY,
                    },
                    Velocity::default(),
                    AngularMomentum::default(),
                    ContactForce::default(),
                    HydroForce::default(),
                    shape,
                    shape.mass_properties(1395.0),
                ));
            }
            world.run_system_once(gather_particles).expect("the gather runs");
            world.remove_resource::<ParticleArrays>().expect("the arrays stay a resource")
        };
        let equal = gathered(&[rod, rod, rod]);
        assert_eq!(equal.uniform.map(|u| u.mass_properties), Some(rod.mass_properties(1395.0)));
        assert!(equal.mass.is_empty(), "no mass per particle in a bed of equal particles");
        let shapes = [short, rod, short];
        let mixed = gathered(&shapes);
        assert_eq!(mixed.uniform, None);
        let each: Vec<MassProperties> = mixed
            .order
            .iter()
            .map(|&row| shapes[row as usize].mass_properties(1395.0))
            .collect();
        assert_eq!(mixed.mass, each);
    }

    /// `permute` gives every array the order it is asked for, read against a direct gather of the
    /// arrays as they were: new index `k` holds what old index `permutation[k]` held, bit for bit,
    /// through a scratch reused by arrays of four element sizes (and skipping the empty masses of
    /// a bed of equal particles). A second permutation checks the scratch's old contents do not
    /// leak into the next.
    #[test]
    fn permute_reorders_every_array_as_asked() {
        let n = 1300;
        let x = |k: usize, c: f64| (k as f64 + c) * 1e-3;
        let mut arrays = ParticleArrays {
            geometry: (0..n)
                .map(|k| ParticleGeometry {
                    position: DVec3::new(x(k, 0.1), x(k, 0.2), x(k, 0.3)),
                    axis: DVec3::Z,
                    radius: x(k, 0.4),
                    half_shaft: x(k, 0.5),
                })
                .collect(),
            motion: (0..n)
                .map(|k| ParticleMotion {
                    velocity: DVec3::splat(x(k, 0.6)),
                    angular_velocity: DVec3::splat(-x(k, 0.7)),
                    mass: x(k, 0.8),
                })
                .collect(),
            rotation: (0..n)
                .map(|k| ParticleRotation {
                    orientation: DQuat::from_rotation_z(x(k, 0.9)),
                    angular_momentum: DVec3::splat(x(k, 1.0)),
                })
                .collect(),
            load: (0..n)
                .map(|k| ParticleLoad {
                    contact_force: DVec3::splat(x(k, 1.1)),
                    ..ParticleLoad::default()
                })
                .collect(),
            ..ParticleArrays::default()
        };
        arrays.reset_order(n);
        for multiplier in [7919, 104_729] {
            let permutation: Vec<u32> = (0..n).map(|k| ((k * multiplier + 3) % n) as u32).collect();
            let before = (
                arrays.geometry.clone(),
                arrays.motion.clone(),
                arrays.rotation.clone(),
                arrays.load.clone(),
                arrays.order.clone(),
            );
            arrays.permute(&permutation);
            for (k, &p) in permutation.iter().enumerate() {
                let p = p as usize;
                assert_eq!(arrays.geometry[k].position, before.0[p].position);
                assert_eq!(arrays.geometry[k].half_shaft, before.0[p].half_shaft);
                assert_eq!(arrays.motion[k].mass, before.1[p].mass);
                assert_eq!(arrays.rotation[k].orientation, before.2[p].orientation);
                assert_eq!(arrays.load[k].contact_force, before.3[p].contact_force);
                assert_eq!(arrays.order[k], before.4[p]);
                assert_eq!(arrays.rank[arrays.order[k] as usize] as usize, k, "rank is the inverse of order");
            }
            assert!(arrays.mass.is_empty());
        }
    }
}
