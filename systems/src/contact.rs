//! Contact forces between spherocylinders and with the walls (SPEC §2).
//!
//! Particle pairs: the closest points of the two axes (Vega & Lago) give the normal
//! `n = (s_j − s_i)/d`, the overlap `δ_n = R_i + R_j − d` and the contact point, midway between
//! the two surface points `s_i + R_i n` and `s_j − R_j n`. Walls: each end sphere closer than `R` to
//! a face is a contact of its own. Forces act at the contact point, `T_i = (r_c − r_i) × F`.
//!
//! Forces are evaluated once per listed pair into a buffer, then each particle sums its own pairs
//! in list order, so the result does not depend on the number of threads.

use crate::components::ContactForce;
use crate::contact_law::{ContactHistory, ContactKinematics, ContactLaw};
use crate::domain::Domain;
use crate::neighbours::{NeighbourList, WallHistory};
use crate::particle_arrays::{ParticleArrays, ParticleGeometry, ParticleMotion};
use crate::segment::closest_points;
use crate::time::TimeStep;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The contact laws in force: between particles, and between particles and walls.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactLaws {
    /// Particle–particle law.
    pub particle: ContactLaw,
    /// Particle–wall law.
    pub wall: ContactLaw,
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairForce {
    /// Force on the first particle; the second feels `−force`.
    pub force: DVec3,
    /// Torque on the first particle about its centre.
    pub torque_first: DVec3,
    /// Torque on the second particle about its centre (zero for walls).
    pub torque_second: DVec3,
    /// Overlap (m); zero when not touching. For a wall pair, the larger of the two ends.
    pub overlap: f64,
    /// Number of touching contact points (0, 1, or 2 for a wall pair).
    pub contacts: u32,
}

/// Per-pair results of the last contact evaluation, kept for diagnostics.
#[derive(Resource, Default, Debug)]
pub struct ContactResults {
    /// One entry per listed particle pair.
    pub pairs: Vec<PairForce>,
    /// One entry per listed particle–wall pair.
    pub walls: Vec<PairForce>,
}

impl ContactResults {
    /// Number of touching contact points (particle–particle, particle–wall).
    pub fn contact_count(&self) -> (u64, u64) {
        let count = |v: &[PairForce]| v.par_iter().map(|p| p.contacts as u64).sum();
        (count(&self.pairs), count(&self.walls))
    }

    /// Largest overlap over all contacts (m).
    pub fn max_overlap(&self) -> f64 {
        let max = |v: &[PairForce]| v.par_iter().map(|p| p.overlap).reduce(|| 0.0, f64::max);
        max(&self.pairs).max(max(&self.walls))
    }

    /// The deepest overlap of all contacts, `None` when nothing touches. Ties go to the lower
    /// entry, particle pairs before wall pairs, so the answer does not depend on how the search is
    /// split over threads.
    pub fn deepest_overlap(&self) -> Option<DeepestOverlap> {
        let deepest = |v: &[PairForce]| {
            v.par_iter()
                .enumerate()
                .filter(|(_, p)| p.overlap > 0.0)
                .map(|(k, p)| (k, p.overlap))
                .reduce_with(|a, b| if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a })
        };
        let pair = deepest(&self.pairs).map(|(k, overlap)| DeepestOverlap {
            contact: OverlapContact::Pair(k),
            overlap,
        });
        let wall = deepest(&self.walls).map(|(k, overlap)| DeepestOverlap {
            contact: OverlapContact::Wall(k),
            overlap,
        });
        match (pair, wall) {
            (Some(p), Some(w)) => Some(if w.overlap > p.overlap { w } else { p }),
            (p, w) => p.or(w),
        }
    }
}

/// Where the deepest overlap is: an entry of [`ContactResults::pairs`] (and of
/// [`NeighbourList::pairs`]) or of [`ContactResults::walls`] (and of [`NeighbourList::wall_pairs`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverlapContact {
    /// Index of a particle pair.
    Pair(usize),
    /// Index of a particle–wall pair.
    Wall(usize),
}

/// The deepest overlap of a contact evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeepestOverlap {
    /// The contact.
    pub contact: OverlapContact,
    /// Its overlap (m).
    pub overlap: f64,
}

/// Rolling radius of a pair: the harmonic mean `2 R_i R_j / (R_i + R_j)` (= R for equal rods).
#[inline]
fn rolling_radius(ri: f64, rj: f64) -> f64 {
    2.0 * ri * rj / (ri + rj)
}

/// Contact between particles `a` and `b` (closest points of their axes). The motion arrays are
/// only read for touching pairs.
#[inline]
fn particle_pair(
    law: &ContactLaw,
    a: &ParticleGeometry,
    b: &ParticleGeometry,
    motion: &[ParticleMotion],
    (ia, ib): (usize, usize),
    history: &mut ContactHistory,
    dt: f64,
) -> PairForce {
    let cp = closest_points(a.position, a.axis, a.half_shaft, b.position, b.axis, b.half_shaft);
    let reach = a.radius + b.radius;
    let d2 = cp.separation.length_squared();
    if d2 >= reach * reach || d2 == 0.0 {
        *history = ContactHistory::default();
        return PairForce::default();
    }
    let (ma, mb) = (&motion[ia], &motion[ib]);
    let d = d2.sqrt();
    let n = cp.separation / d;
    let s_a = a.position + cp.lambda * a.axis;
    // Midway between the surface points s_a + R_a n and s_b − R_b n, with s_b = s_a + d n.
    let contact = s_a + (0.5 * (d + a.radius - b.radius)) * n;
    let arm_a = contact - a.position;
    let arm_b = contact - b.position;
    let kinematics = ContactKinematics {
        normal: n,
        overlap: reach - d,
        relative_velocity: (ma.velocity + ma.angular_velocity.cross(arm_a)) - (mb.velocity + mb.angular_velocity.cross(arm_b)),
        relative_spin: ma.angular_velocity - mb.angular_velocity,
        reduced_mass: ma.mass * mb.mass / (ma.mass + mb.mass),
        rolling_radius: rolling_radius(a.radius, b.radius),
    };
    let r = law.respond(&kinematics, history, dt);
    PairForce {
        force: r.force,
        torque_first: arm_a.cross(r.force) + r.rolling_torque,
        torque_second: arm_b.cross(-r.force) - r.rolling_torque,
        overlap: kinematics.overlap,
        contacts: 1,
    }
}

/// Contacts of particle `a`'s end spheres with one wall.
#[inline]
fn wall_pair(
    law: &ContactLaw,
    a: &ParticleGeometry,
    ma: &ParticleMotion,
    wall: &crate::domain::Wall,
    history: &mut WallHistory,
    dt: f64,
) -> PairForce {
    let inward = wall.inward_normal();
    let mut out = PairForce::default();
    // A sphere's two ends coincide: it has one end only.
    let ends: &[f64] = if a.half_shaft > 0.0 { &[-1.0, 1.0] } else { &[1.0] };
    for (slot, &side) in ends.iter().enumerate() {
        let centre = a.position + side * a.half_shaft * a.axis;
        let d = wall.distance(centre);
        if d >= a.radius {
            history[slot] = ContactHistory::default();
            continue;
        }
        // Midway between the particle's surface point (centre − R n_in) and the wall point.
        let contact = centre - 0.5 * (a.radius + d) * inward;
        let arm = contact - a.position;
        let kinematics = ContactKinematics {
            normal: -inward,
            overlap: a.radius - d,
            relative_velocity: ma.velocity + ma.angular_velocity.cross(arm),
            relative_spin: ma.angular_velocity,
            reduced_mass: ma.mass,
            rolling_radius: a.radius,
        };
        let r = law.respond(&kinematics, &mut history[slot], dt);
        out.force += r.force;
        out.torque_first += arm.cross(r.force) + r.rolling_torque;
        out.overlap = out.overlap.max(kinematics.overlap);
        out.contacts += 1;
    }
    out
}

/// Evaluate all listed contacts and write each particle's total into its [`ContactForce`].
pub fn compute_contacts(
    arrays: Res<ParticleArrays>,
    laws: Res<ContactLaws>,
    domain: Res<Domain>,
    step: Res<TimeStep>,
    mut list: ResMut<NeighbourList>,
    mut results: ResMut<ContactResults>,
    mut forces: Query<&mut ContactForce>,
) {
    let (geometry, motion) = (&arrays.geometry[..], &arrays.motion[..]);
    let dt = step.dt;
    let list = list.as_mut();
    let results = results.as_mut();
    results.pairs.resize(list.pairs.len(), PairForce::default());
    results.walls.resize(list.wall_pairs.len(), PairForce::default());
    let law = laws.particle;
    (&list.pairs, &mut list.pair_history, &mut results.pairs)
        .into_par_iter()
        .with_min_len(256)
        .for_each(|(p, h, out)| {
            let (i, j) = (p.first as usize, p.second as usize);
            *out = particle_pair(&law, &geometry[i], &geometry[j], motion, (i, j), h, dt);
        });
    let walls = domain.walls();
    let wall_law = laws.wall;
    (&list.wall_pairs, &mut list.wall_history, &mut results.walls)
        .into_par_iter()
        .with_min_len(256)
        .for_each(|(p, h, out)| {
            let i = p.particle as usize;
            *out = wall_pair(&wall_law, &geometry[i], &motion[i], &walls[p.wall as usize], h, dt);
        });

    let list = &*list;
    let results = &*results;
    let rank = &arrays.rank;
    let mut offset = 0;
    for mut chunk in forces.contiguous_iter_mut().expect("contact forces are table-stored") {
        let slice = chunk.bypass_change_detection();
        let len = slice.len();
        slice.par_iter_mut().enumerate().with_min_len(256).for_each(|(k, out)| {
            let i = rank[offset + k] as usize;
            let mut force = DVec3::ZERO;
            let mut torque = DVec3::ZERO;
            for pf in &results.pairs[list.first_offsets[i] as usize..list.first_offsets[i + 1] as usize] {
                force += pf.force;
                torque += pf.torque_first;
            }
            for &k in &list.second_pairs[list.second_offsets[i] as usize..list.second_offsets[i + 1] as usize] {
                let pf = &results.pairs[k as usize];
                force -= pf.force;
                torque += pf.torque_second;
            }
            for pf in &results.walls[list.wall_offsets[i] as usize..list.wall_offsets[i + 1] as usize] {
                force += pf.force;
                torque += pf.torque_first;
            }
            *out = ContactForce { force, torque };
        });
        offset += len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touching(overlap: f64) -> PairForce {
        PairForce {
            overlap,
            contacts: 1,
            ..PairForce::default()
        }
    }

    /// The deepest overlap is found over pairs and walls; equal overlaps go to the lower entry and
    /// to a pair before a wall, on 5 000 entries (enough to split over threads) as on a few.
    #[test]
    fn deepest_overlap_breaks_ties_to_the_lowest_entry() {
        assert_eq!(ContactResults::default().deepest_overlap(), None);
        let mut pairs = vec![PairForce::default(); 5000];
        pairs[4000] = touching(2e-4);
        pairs[1200] = touching(2e-4);
        pairs[300] = touching(1e-4);
        let mut results = ContactResults {
            pairs,
            walls: vec![touching(1e-4), touching(2e-4)],
        };
        let deepest = results.deepest_overlap();
        assert_eq!(
            deepest,
            Some(DeepestOverlap {
                contact: OverlapContact::Pair(1200),
                overlap: 2e-4
            })
        );
        results.walls[0] = touching(3e-4);
        assert_eq!(results.deepest_overlap().map(|d| d.contact), Some(OverlapContact::Wall(0)));
        assert_eq!(results.max_overlap(), 3e-4);
    }
}
