//! A bed split over processes (issue 14) must give the whole bed's contact forces bit for bit:
//! each process holds the particles of its block and, as ghosts, those within the listing reach
//! of it (`spheroflow_systems::decomposition`), and sums each owned particle's contact forces
//! from those alone. That holds only if every process lists a particle's pairs, and so sums its
//! forces, in the whole bed's order, which is why the neighbour build orders the particles of a
//! cell by query row and not by where they happened to sit before.
//!
//! The check: 400 rods dropped at random into a small box (about 27 % solids, so most touch
//! several others), moving and spinning, their arrays shuffled. The whole bed's contact sums are
//! the reference; each block of a 2 × 2 split, its ghosts included and shuffled another way, must
//! give the same bits for every particle it owns. Floating-point addition is not associative, so
//! a particle with three or more contacts summed in another order would differ in the last bits:
//! the comparison is exact.

use bevy_ecs::prelude::*;
use bevy_ecs::system::RunSystemOnce;
use glam::DVec3;
use spheroflow_systems::contact::{ContactLaws, ContactResults, compute_contacts};
use spheroflow_systems::contact_law::{ContactLaw, RollingModel, RollingRadius};
use spheroflow_systems::decomposition::{Decomposition, largest_reach};
use spheroflow_systems::domain::Domain;
use spheroflow_systems::neighbours::{NeighbourList, update_neighbours};
use spheroflow_systems::particle_arrays::{ParticleArrays, ParticleGeometry, ParticleLoad, ParticleMotion, UniformParticles};
use spheroflow_systems::shape::Shape;
use spheroflow_systems::time::TimeStep;

const SKIN: f64 = 5e-4;
const DT: f64 = 1e-5;

/// A reproducible stream of numbers in [0, 1) (64-bit LCG).
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn vector(&mut self) -> DVec3 {
        DVec3::new(self.next() - 0.5, self.next() - 0.5, self.next() - 0.5)
    }

    /// A permutation of `0..n` (Fisher–Yates).
    fn permutation(&mut self, n: usize) -> Vec<u32> {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            p.swap(i, (self.next() * (i + 1) as f64) as usize);
        }
        p
    }
}

fn rod() -> Shape {
    Shape::from_length_and_diameter(0.012, 0.003)
}

fn domain() -> Domain {
    Domain {
        min: DVec3::ZERO,
        max: DVec3::new(0.06, 0.06, 0.03),
    }
}

/// The paper's contact law (k_n = 1e4 N/m, e = 0.43, μ = μ_r = 0.46, EPSD2).
fn law() -> ContactLaw {
    ContactLaw {
        normal_stiffness: 1e4,
        tangential_stiffness: 2.0 / 7.0 * 1e4,
        damping_ratio: 0.26,
        tangential_damping_ratio: 1.0,
        friction: 0.46,
        rolling_friction: 0.46,
        rolling: RollingModel::Epsd2,
        rolling_radius: RollingRadius::Reduced,
    }
}

/// The bed, by query row: rods at random centres and axes, at up to 0.5 m/s and 50 rad/s.
fn bed() -> Vec<(ParticleGeometry, ParticleMotion)> {
    let mut random = Stream(2019);
    let (shape, size) = (rod(), domain().size());
    let mass = shape.mass_properties(1395.0).mass;
    (0..400)
        .map(|_| {
            let position = DVec3::new(random.next(), random.next(), random.next()) * size;
            let geometry = ParticleGeometry {
                position,
                axis: random.vector().normalize(),
                radius: shape.radius,
                half_shaft: shape.half_shaft(),
            };
            let motion = ParticleMotion {
                velocity: random.vector(),
                angular_velocity: random.vector() * 100.0,
                mass,
            };
            (geometry, motion)
        })
        .collect()
}

/// The contact sums of the particles `rows` of `bed` alone (the others absent), their arrays
/// shuffled by `shuffle`: `(row, load)` for each of them.
fn contact_sums(bed: &[(ParticleGeometry, ParticleMotion)], rows: &[u32], shuffle: u64) -> Vec<(u32, ParticleLoad)> {
    let n = rows.len();
    // Local rows keep the global rows' order; array index k holds local row place[k].
    let place = Stream(shuffle).permutation(n);
    let shape = rod();
    let mut arrays = ParticleArrays {
        geometry: place.iter().map(|&r| bed[rows[r as usize] as usize].0).collect(),
        motion: place.iter().map(|&r| bed[rows[r as usize] as usize].1).collect(),
        load: vec![ParticleLoad::default(); n],
        uniform: Some(UniformParticles {
            mass_properties: shape.mass_properties(1395.0),
            radius: shape.radius,
            half_shaft: shape.half_shaft(),
        }),
        live: true,
        ..ParticleArrays::default()
    };
    arrays.rotation = vec![Default::default(); n];
    arrays.order = place;
    arrays.index_ranks();
    let mut world = World::new();
    world.insert_resource(arrays);
    world.insert_resource(ContactLaws {
        particle: law(),
        wall: law(),
    });
    world.insert_resource(domain());
    world.insert_resource(TimeStep { dt: DT });
    world.insert_resource(NeighbourList::new(SKIN, DT));
    world.insert_resource(ContactResults::default());
    world.run_system_once(update_neighbours).expect("the neighbour build runs");
    world.run_system_once(compute_contacts).expect("the contact pass runs");
    let arrays = world.resource::<ParticleArrays>();
    arrays
        .order
        .iter()
        .zip(&arrays.load)
        .map(|(&local, load)| (rows[local as usize], *load))
        .collect()
}

fn bits(load: &ParticleLoad) -> [u64; 6] {
    let [fx, fy, fz] = load.contact_force.to_array();
    let [tx, ty, tz] = load.contact_torque.to_array();
    [fx, fy, fz, tx, ty, tz].map(f64::to_bits)
}

#[test]
fn each_block_sums_its_particles_contact_forces_as_the_whole_bed_does() {
    let bed = bed();
    let everyone: Vec<u32> = (0..bed.len() as u32).collect();
    let mut whole = vec![ParticleLoad::default(); bed.len()];
    for (row, load) in contact_sums(&bed, &everyone, 7) {
        whole[row as usize] = load;
    }
    // The bed is dense: most rods touch three or more others, so the order of their sums shows.
    let pushed = whole.iter().filter(|l| l.contact_force != DVec3::ZERO).count();
    assert!(pushed > 300, "only {pushed} of 400 rods touch another");

    let reach = largest_reach(rod().length(), SKIN);
    let split = Decomposition::plan(&domain(), 4, reach).expect("four blocks of 30 mm exceed the 13.5 mm reach");
    assert_eq!(split.blocks(), [2, 2]);
    let mut owned_anywhere = 0;
    for rank in 0..split.ranks() {
        let held: Vec<u32> = everyone
            .iter()
            .copied()
            .filter(|&row| split.is_within_reach(rank, bed[row as usize].0.position, reach))
            .collect();
        for (row, load) in contact_sums(&bed, &held, 100 + rank as u64) {
            if split.owner(bed[row as usize].0.position) == rank {
                owned_anywhere += 1;
                assert_eq!(
                    bits(&load),
                    bits(&whole[row as usize]),
                    "rod {row} of block {rank}: {load:?} against the whole bed's {:?}",
                    whole[row as usize]
                );
            }
        }
    }
    assert_eq!(owned_anywhere, bed.len(), "every rod is owned by exactly one block");
}
