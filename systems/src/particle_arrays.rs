//! A contiguous copy of the particle state that the contact and neighbour loops read.
//!
//! The ECS components stay the state of record; once per step [`gather_particles`] copies what
//! the hot loops need into two arrays, geometry (one cache line per particle, all a pair test
//! reads) and motion (read only for touching pairs). The arrays are kept in a spatial order — the
//! order of the neighbour grid's cells, refreshed at each neighbour-list build — so that
//! neighbours sit close in memory. `order[k]` is the query row (the particle's place in the
//! component tables) of array index `k`, and `rank` is its inverse.

use crate::components::{Pose, Velocity};
use crate::shape::{MassProperties, Shape};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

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
    /// Angular velocity `ω` (rad/s).
    pub angular_velocity: DVec3,
    /// Mass (kg).
    pub mass: f64,
}

/// The gathered particle state, in spatial order.
#[derive(Resource, Default, Debug)]
pub struct ParticleArrays {
    /// Geometry per array index.
    pub geometry: Vec<ParticleGeometry>,
    /// Motion per array index.
    pub motion: Vec<ParticleMotion>,
    /// Query row of each array index.
    pub order: Vec<u32>,
    /// Array index of each query row.
    pub rank: Vec<u32>,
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

    /// Reorder so that new index `k` holds what old index `permutation[k]` held.
    pub fn permute(&mut self, permutation: &[u32]) {
        self.geometry = permutation.iter().map(|&p| self.geometry[p as usize]).collect();
        self.motion = permutation.iter().map(|&p| self.motion[p as usize]).collect();
        self.order = permutation.iter().map(|&p| self.order[p as usize]).collect();
        self.index_ranks();
    }

    /// Set the order to the identity (query order), e.g. after the particle count changed.
    pub fn reset_order(&mut self, n: usize) {
        self.order = (0..n as u32).collect();
        self.index_ranks();
    }

    /// Recompute `rank` as the inverse of `order`.
    pub fn index_ranks(&mut self) {
        self.rank.resize(self.order.len(), 0);
        for (k, &row) in self.order.iter().enumerate() {
            self.rank[row as usize] = k as u32;
        }
    }
}

/// The query whose table order defines the query rows of particles.
pub type ParticleQuery<'w, 's> = Query<'w, 's, (&'static Pose, &'static Velocity, &'static Shape, &'static MassProperties)>;

/// Copy pose, velocity, shape and mass of every particle into [`ParticleArrays`], in its order.
pub fn gather_particles(particles: ParticleQuery, mut arrays: ResMut<ParticleArrays>) {
    let arrays = arrays.as_mut();
    let n = particles.iter().len();
    if arrays.order.len() != n {
        arrays.reset_order(n);
    }
    arrays.geometry.resize(n, ParticleGeometry::default());
    arrays.motion.resize(n, ParticleMotion::default());
    let chunks: Vec<_> = particles.contiguous_iter().expect("particle components are table-stored").collect();
    let starts: Vec<usize> = chunks
        .iter()
        .scan(0, |start, c| {
            let s = *start;
            *start += c.0.len();
            Some(s)
        })
        .collect();
    let order = &arrays.order;
    (&mut arrays.geometry, &mut arrays.motion, order)
        .into_par_iter()
        .with_min_len(512)
        .for_each(|(geometry, motion, &row)| {
            let row = row as usize;
            let c = starts.partition_point(|&s| s <= row) - 1;
            let (pose, velocity, shape, mass) = &chunks[c];
            let r = row - starts[c];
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
        });
}
