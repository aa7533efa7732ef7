//! Contact forces between spherocylinders and with the walls (SPEC §2).
//!
//! Particle pairs: the closest points of the two axes (Vega & Lago) give the normal
//! `n = (s_j − s_i)/d`, the overlap `δ_n = R_i + R_j − d` and the contact point, midway between
//! the two surface points `s_i + R_i n` and `s_j − R_j n`. Walls: each end sphere closer than `R` to
//! a face is a contact of its own. Forces act at the contact point, `T_i = (r_c − r_i) × F`.
//!
//! Forces are evaluated once per listed pair; each particle sums its own pairs in list order (see
//! [`compute_contacts`]), so the result does not depend on the number of threads.

use crate::contact_law::{ContactHistory, ContactLaw, PairLaw};
use crate::domain::{Domain, Wall};
use crate::neighbours::{NeighbourList, WallHistory};
use crate::particle_arrays::{PARTICLE_CHUNK, ParticleArrays, ParticleGeometry, ParticleMotion, UniformParticles};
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

/// What a touching particle pair leaves for its second particle, and its overlap.
#[derive(Clone, Copy, Debug, Default)]
pub struct SecondShare {
    /// Force on the first particle; the second feels `−force`.
    pub force: DVec3,
    /// Torque on the second particle about its centre.
    pub torque: DVec3,
    /// Overlap (m).
    pub overlap: f64,
}

/// The contacts of one particle–wall pair at the last evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallContact {
    /// The larger overlap of the pair's end spheres (m); zero when not touching.
    pub overlap: f64,
    /// Number of touching end spheres (0, 1 or 2).
    pub contacts: u32,
}

/// Per-pair results of the last contact evaluation: what the per-particle sums and the
/// diagnostics (contact counts, overlaps) need.
#[derive(Resource, Default, Debug)]
pub struct ContactResults {
    /// Whether each listed particle pair touches.
    pub touching: Vec<bool>,
    /// The second particle's share of each listed pair; only entries that touch are written.
    pub pairs: Vec<SecondShare>,
    /// One entry per listed particle–wall pair.
    pub walls: Vec<WallContact>,
}

impl ContactResults {
    /// Number of touching contact points (particle–particle, particle–wall).
    pub fn contact_count(&self) -> (u64, u64) {
        (
            self.touching.par_iter().map(|&t| t as u64).sum(),
            self.walls.par_iter().map(|w| w.contacts as u64).sum(),
        )
    }

    /// Overlap of listed pair `k`: zero when it does not touch.
    #[inline]
    pub fn pair_overlap(&self, k: usize) -> f64 {
        if self.touching[k] { self.pairs[k].overlap } else { 0.0 }
    }

    /// Largest overlap over all contacts (m).
    pub fn max_overlap(&self) -> f64 {
        let pairs = (0..self.touching.len())
            .into_par_iter()
            .map(|k| self.pair_overlap(k))
            .reduce(|| 0.0, f64::max);
        pairs.max(self.walls.par_iter().map(|w| w.overlap).reduce(|| 0.0, f64::max))
    }

    /// The deepest overlap of all contacts, `None` when nothing touches. Ties go to the lower
    /// entry, particle pairs before wall pairs, so the answer does not depend on how the search is
    /// split over threads.
    pub fn deepest_overlap(&self) -> Option<DeepestOverlap> {
        let deepest = |overlaps: &(dyn Fn(usize) -> f64 + Sync), len: usize| {
            (0..len)
                .into_par_iter()
                .map(|k| (k, overlaps(k)))
                .filter(|(_, o)| *o > 0.0)
                .reduce_with(|a, b| if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) { b } else { a })
        };
        let pair = deepest(&|k| self.pair_overlap(k), self.touching.len()).map(|(k, overlap)| DeepestOverlap {
            contact: OverlapContact::Pair(k),
            overlap,
        });
        let wall = deepest(&|k| self.walls[k].overlap, self.walls.len()).map(|(k, overlap)| DeepestOverlap {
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

/// The particle–particle law for particles `a` and `b` (of masses `ma`, `mb`): reduced mass
/// `m* = m_a m_b / (m_a + m_b)` and the rolling radius of their radii.
#[inline]
fn particle_law(law: &ContactLaw, a: &ParticleGeometry, b: &ParticleGeometry, ma: f64, mb: f64) -> PairLaw {
    law.prepare(ma * mb / (ma + mb), rolling_radius(a.radius, b.radius))
}

/// The particle–wall law for particle `a` of mass `ma`: `m* = m_a`, `R_r = R`.
#[inline]
fn wall_law(law: &ContactLaw, a: &ParticleGeometry, ma: f64) -> PairLaw {
    law.prepare(ma, a.radius)
}

/// The laws for the pairs of this bed: prepared once when every particle has the same mass and
/// radius (a scenario's particles all share one shape and density), else per pair.
#[derive(Clone, Copy)]
enum BedLaws {
    Uniform { particle: PairLaw, wall: PairLaw },
    PerPair { particle: ContactLaw, wall: ContactLaw },
}

impl BedLaws {
    fn new(laws: &ContactLaws, arrays: &ParticleArrays) -> Self {
        match arrays.uniform {
            Some(UniformParticles { mass, radius }) => {
                let g = ParticleGeometry {
                    radius,
                    ..ParticleGeometry::default()
                };
                Self::Uniform {
                    particle: particle_law(&laws.particle, &g, &g, mass, mass),
                    wall: wall_law(&laws.wall, &g, mass),
                }
            }
            None => Self::PerPair {
                particle: laws.particle,
                wall: laws.wall,
            },
        }
    }

    #[inline]
    fn particle(&self, a: &ParticleGeometry, b: &ParticleGeometry, ma: f64, mb: f64) -> PairLaw {
        match self {
            Self::Uniform { particle, .. } => *particle,
            Self::PerPair { particle, .. } => particle_law(particle, a, b, ma, mb),
        }
    }

    #[inline]
    fn wall(&self, a: &ParticleGeometry, ma: f64) -> PairLaw {
        match self {
            Self::Uniform { wall, .. } => *wall,
            Self::PerPair { wall, .. } => wall_law(wall, a, ma),
        }
    }
}

/// One touching particle pair: the force on the first particle and the torques on both.
struct PairResponse {
    force: DVec3,
    torque_first: DVec3,
    torque_second: DVec3,
    overlap: f64,
}

/// Contact between particles `a` and `b` (closest points of their axes); `None`, with the
/// history cleared, when they do not touch. The motion arrays are only read for touching pairs.
#[inline]
fn particle_pair(
    laws: &BedLaws,
    a: &ParticleGeometry,
    b: &ParticleGeometry,
    (ma, mb): (&ParticleMotion, &ParticleMotion),
    history: &mut ContactHistory,
    dt: f64,
) -> Option<PairResponse> {
    let cp = closest_points(a.position, a.axis, a.half_shaft, b.position, b.axis, b.half_shaft);
    let reach = a.radius + b.radius;
    let d2 = cp.separation.length_squared();
    if d2 >= reach * reach || d2 == 0.0 {
        if *history != ContactHistory::default() {
            *history = ContactHistory::default();
        }
        return None;
    }
    let d = d2.sqrt();
    let n = cp.separation / d;
    let s_a = a.position + cp.lambda * a.axis;
    // Midway between the surface points s_a + R_a n and s_b − R_b n, with s_b = s_a + d n.
    let contact = s_a + (0.5 * (d + a.radius - b.radius)) * n;
    let arm_a = contact - a.position;
    let arm_b = contact - b.position;
    let overlap = reach - d;
    let relative_velocity = (ma.velocity + ma.angular_velocity.cross(arm_a)) - (mb.velocity + mb.angular_velocity.cross(arm_b));
    let law = laws.particle(a, b, ma.mass, mb.mass);
    let r = law.respond(
        n,
        overlap,
        relative_velocity,
        ma.angular_velocity - mb.angular_velocity,
        history,
        dt,
    );
    Some(PairResponse {
        force: r.force,
        torque_first: arm_a.cross(r.force) + r.rolling_torque,
        torque_second: arm_b.cross(-r.force) - r.rolling_torque,
        overlap,
    })
}

/// Contacts of particle `a`'s end spheres with one wall: the force, the torque about the
/// centre, and the contacts made.
#[inline]
fn wall_pair(
    laws: &BedLaws,
    a: &ParticleGeometry,
    ma: &ParticleMotion,
    wall: &Wall,
    history: &mut WallHistory,
    dt: f64,
) -> (DVec3, DVec3, WallContact) {
    let inward = wall.inward_normal();
    let (mut force, mut torque, mut contact_out) = (DVec3::ZERO, DVec3::ZERO, WallContact::default());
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
        let overlap = a.radius - d;
        let law = laws.wall(a, ma.mass);
        let r = law.respond(
            -inward,
            overlap,
            ma.velocity + ma.angular_velocity.cross(arm),
            ma.angular_velocity,
            &mut history[slot],
            dt,
        );
        force += r.force;
        torque += arm.cross(r.force) + r.rolling_torque;
        contact_out.overlap = contact_out.overlap.max(overlap);
        contact_out.contacts += 1;
    }
    (force, torque, contact_out)
}

/// Split `items` into consecutive pieces of the given lengths.
fn split_by<T>(mut items: &mut [T], lengths: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    lengths
        .map(|len| {
            let (head, tail) = std::mem::take(&mut items).split_at_mut(len);
            items = tail;
            head
        })
        .collect()
}

/// Evaluate all listed contacts and write each particle's total into its place in the arrays.
///
/// Two passes over the particles, each split into chunks that run in parallel. The first takes
/// each particle's pairs as the first particle: it sums their forces and torques on it as it goes
/// and leaves the second particle's share of each touching pair in [`ContactResults`]. The second
/// adds to each particle, in pair order, the shares of the pairs it is second in, then its wall
/// contacts. Every particle's sum runs in list order (first-particle pairs, second-particle
/// pairs, walls) whatever the thread count.
pub fn compute_contacts(
    mut arrays: ResMut<ParticleArrays>,
    laws: Res<ContactLaws>,
    domain: Res<Domain>,
    step: Res<TimeStep>,
    mut list: ResMut<NeighbourList>,
    mut results: ResMut<ContactResults>,
) {
    let dt = step.dt;
    let bed_laws = BedLaws::new(&laws, &arrays);
    let arrays = arrays.as_mut();
    arrays.published = false;
    let n = arrays.len();
    let (geometry, motion, load) = (&arrays.geometry[..], &arrays.motion[..], &mut arrays.load[..]);
    let list = list.as_mut();
    let results = results.as_mut();
    results.touching.resize(list.pairs.len(), false);
    results.pairs.resize(list.pairs.len(), SecondShare::default());
    results.walls.resize(list.wall_pairs.len(), WallContact::default());

    let chunk_bounds: Vec<(usize, usize)> = (0..n.div_ceil(PARTICLE_CHUNK))
        .map(|c| (c * PARTICLE_CHUNK, ((c + 1) * PARTICLE_CHUNK).min(n)))
        .collect();
    let span = |offsets: &[u32], (p0, p1): (usize, usize)| (offsets[p1] - offsets[p0]) as usize;
    let first_offsets = &list.first_offsets;
    let pairs = &list.pairs;
    {
        let lengths = || chunk_bounds.iter().map(|&b| span(first_offsets, b));
        let loads = split_by(load, chunk_bounds.iter().map(|(p0, p1)| p1 - p0));
        let histories = split_by(&mut list.pair_history, lengths());
        let touching = split_by(&mut results.touching, lengths());
        let shares = split_by(&mut results.pairs, lengths());
        (chunk_bounds.par_iter(), loads, histories, touching, shares)
            .into_par_iter()
            .for_each(|(&(p0, p1), loads, histories, touching, shares)| {
                let base = first_offsets[p0] as usize;
                for (i, out) in (p0..p1).zip(loads.iter_mut()) {
                    let (a, ma) = (&geometry[i], &motion[i]);
                    let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
                    let range = first_offsets[i] as usize..first_offsets[i + 1] as usize;
                    for (local, pair) in (range.start - base..).zip(&pairs[range]) {
                        let j = pair.second as usize;
                        match particle_pair(&bed_laws, a, &geometry[j], (ma, &motion[j]), &mut histories[local], dt) {
                            Some(r) => {
                                force += r.force;
                                torque += r.torque_first;
                                touching[local] = true;
                                shares[local] = SecondShare {
                                    force: r.force,
                                    torque: r.torque_second,
                                    overlap: r.overlap,
                                };
                            }
                            None => touching[local] = false,
                        }
                    }
                    out.contact_force = force;
                    out.contact_torque = torque;
                }
            });
    }

    let walls = domain.walls();
    let wall_offsets = &list.wall_offsets;
    let (second_offsets, second_pairs) = (&list.second_offsets, &list.second_pairs);
    let (touching, shares) = (&results.touching, &results.pairs);
    let wall_pairs = &list.wall_pairs;
    let lengths = || chunk_bounds.iter().map(|&b| span(wall_offsets, b));
    let loads = split_by(load, chunk_bounds.iter().map(|(p0, p1)| p1 - p0));
    let wall_histories = split_by(&mut list.wall_history, lengths());
    let wall_results = split_by(&mut results.walls, lengths());
    (chunk_bounds.par_iter(), loads, wall_histories, wall_results)
        .into_par_iter()
        .for_each(|(&(p0, p1), loads, histories, wall_out)| {
            let base = wall_offsets[p0] as usize;
            for (i, out) in (p0..p1).zip(loads.iter_mut()) {
                let (mut force, mut torque) = (out.contact_force, out.contact_torque);
                for &k in &second_pairs[second_offsets[i] as usize..second_offsets[i + 1] as usize] {
                    let k = k as usize;
                    if touching[k] {
                        force -= shares[k].force;
                        torque += shares[k].torque;
                    }
                }
                for w in wall_offsets[i] as usize..wall_offsets[i + 1] as usize {
                    let local = w - base;
                    let wall = &walls[wall_pairs[w].wall as usize];
                    let (f, t, contact) = wall_pair(&bed_laws, &geometry[i], &motion[i], wall, &mut histories[local], dt);
                    force += f;
                    torque += t;
                    wall_out[local] = contact;
                }
                out.contact_force = force;
                out.contact_torque = torque;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The deepest overlap is found over pairs and walls; equal overlaps go to the lower entry and
    /// to a pair before a wall, on 5 000 entries (enough to split over threads) as on a few; pairs
    /// that do not touch count for nothing whatever their stale share holds.
    #[test]
    fn deepest_overlap_breaks_ties_to_the_lowest_entry() {
        assert_eq!(ContactResults::default().deepest_overlap(), None);
        let mut results = ContactResults {
            touching: vec![false; 5000],
            pairs: vec![SecondShare::default(); 5000],
            walls: vec![
                WallContact {
                    overlap: 1e-4,
                    contacts: 1,
                },
                WallContact {
                    overlap: 2e-4,
                    contacts: 1,
                },
            ],
        };
        for (k, overlap) in [(4000, 2e-4), (1200, 2e-4), (300, 1e-4)] {
            results.touching[k] = true;
            results.pairs[k].overlap = overlap;
        }
        results.pairs[100].overlap = 9e-4;
        let deepest = results.deepest_overlap();
        assert_eq!(
            deepest,
            Some(DeepestOverlap {
                contact: OverlapContact::Pair(1200),
                overlap: 2e-4
            })
        );
        assert_eq!(results.contact_count(), (3, 2));
        results.walls[0].overlap = 3e-4;
        assert_eq!(results.deepest_overlap().map(|d| d.contact), Some(OverlapContact::Wall(0)));
        assert_eq!(results.max_overlap(), 3e-4);
    }
}
