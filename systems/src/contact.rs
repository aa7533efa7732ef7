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
use crate::grouping::split_by;
use crate::lanes::{Lanes, Real, V3, block};
use crate::neighbours::{NeighbourList, ParticlePair, WallHistory};
use crate::particle_arrays::{PARTICLE_CHUNK, ParticleArrays, ParticleGeometry, ParticleLoad, ParticleMotion, UniformParticles};
use crate::segment::closest_points_of;
use crate::shape::MassProperties;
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

/// What a particle pair leaves for its second particle, and its overlap: zero for a pair that
/// does not touch. One cache line each: the second pass reads them out of order.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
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
    /// The second particle's share of each listed pair (zero for pairs that do not touch).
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
        self.pairs[k].overlap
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

/// The particle–particle law for particles `a` and `b` (of masses `ma`, `mb`): reduced mass
/// `m* = m_a m_b / (m_a + m_b)` and the rolling radius of their radii by the law's rule
/// ([`ContactLaw::rolling_radius`]).
#[inline]
fn particle_law(law: &ContactLaw, a: &ParticleGeometry, b: &ParticleGeometry, ma: f64, mb: f64) -> PairLaw {
    law.prepare(ma * mb / (ma + mb), law.rolling_radius.of_pair(a.radius, b.radius))
}

/// The laws of the particle pairs `pair`, one per lane, in a bed of unequal particles. Out of line
/// and cold: no scenario makes such a bed (each has one shape and density); only code that sets
/// the components itself does.
#[cold]
#[inline(never)]
fn per_pair_laws<const N: usize>(
    law: &ContactLaw,
    geometry: &[ParticleGeometry],
    motion: &[ParticleMotion],
    pair: [ParticlePair; N],
) -> PairLaw<Lanes<N>> {
    PairLaw::lanes(pair.map(|p| {
        let (i, j) = (p.first as usize, p.second as usize);
        particle_law(law, &geometry[i], &geometry[j], motion[i].mass, motion[j].mass)
    }))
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
            Some(UniformParticles {
                mass_properties: MassProperties { mass, .. },
                radius,
                ..
            }) => {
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
    fn wall(&self, a: &ParticleGeometry, ma: f64) -> PairLaw {
        match self {
            Self::Uniform { wall, .. } => *wall,
            Self::PerPair { wall, .. } => wall_law(wall, a, ma),
        }
    }
}

/// One side of a particle pair, per lane.
#[derive(Clone, Copy)]
struct PairSide<R> {
    position: V3<R>,
    axis: V3<R>,
    radius: R,
    half_shaft: R,
    velocity: V3<R>,
    angular_velocity: V3<R>,
}

impl<const N: usize> PairSide<Lanes<N>> {
    /// The particles `index[0..N]` as lanes.
    #[inline(always)]
    fn gather(geometry: &[ParticleGeometry], motion: &[ParticleMotion], index: [usize; N]) -> Self {
        let g = index.map(|k| &geometry[k]);
        let m = index.map(|k| &motion[k]);
        Self {
            position: V3::gather(g.map(|g| g.position)),
            axis: V3::gather(g.map(|g| g.axis)),
            radius: Lanes(g.map(|g| g.radius)),
            half_shaft: Lanes(g.map(|g| g.half_shaft)),
            velocity: V3::gather(m.map(|m| m.velocity)),
            angular_velocity: V3::gather(m.map(|m| m.angular_velocity)),
        }
    }
}

/// The contact of one touching particle pair per lane: the force on the first particle, the
/// torques on both, the overlap and the new history.
struct PairLanes<R> {
    force: V3<R>,
    torque_first: V3<R>,
    torque_second: V3<R>,
    overlap: R,
    tangential: V3<R>,
    rolling: V3<R>,
}

/// Whether particles `a` and `b` touch in every lane (the closest points of their axes closer
/// than `R_a + R_b`), with `λ` on `a`'s axis and the separation `s_b − s_a` of the closest points.
#[inline(always)]
fn closest_contact<R: Real>(a: &PairSide<R>, b: &PairSide<R>) -> (R::Mask, R, V3<R>) {
    let (lambda, _, separation) = closest_points_of(a.position, a.axis, a.half_shaft, b.position, b.axis, b.half_shaft);
    (touches(separation, a.radius + b.radius), lambda, separation)
}

/// [`closest_contact`] of two spheres (half shafts zero) with centres `a` and `b` and radii summing
/// to `reach`: the centres are the closest points, `λ = 0` and the separation `b − a`, as
/// [`closest_points_of`] gives them for zero half shafts.
#[inline(always)]
fn centre_contact<R: Real>(a: V3<R>, b: V3<R>, reach: R) -> (R::Mask, R, V3<R>) {
    let separation = b - a;
    (touches(separation, reach), R::splat(0.0), separation)
}

/// Whether closest points `separation` apart are closer than `reach` (and not coincident).
#[inline(always)]
fn touches<R: Real>(separation: V3<R>, reach: R) -> R::Mask {
    let d2 = separation.length_squared();
    R::not(R::or(R::ge(d2, reach * reach), R::eq(d2, R::splat(0.0))))
}

/// Contact between touching particles `a` and `b` in every lane, their closest points `λ` and
/// `separation` apart, with the law `law` and the history `(δ_t, M_r)` the pair carries.
#[inline(always)]
fn touching_pair<R: Real>(
    law: &PairLaw<R>,
    a: &PairSide<R>,
    b: &PairSide<R>,
    (lambda, separation): (R, V3<R>),
    history: (V3<R>, V3<R>),
    dt: f64,
) -> PairLanes<R> {
    let reach = a.radius + b.radius;
    let d = separation.length_squared().sqrt();
    let n = separation.divided_by(d);
    let s_a = a.position + a.axis.scale(lambda);
    // Midway between the surface points s_a + R_a n and s_b − R_b n, with s_b = s_a + d n.
    let contact = s_a + n.scale(R::splat(0.5) * (d + a.radius - b.radius));
    let arm_a = contact - a.position;
    let arm_b = contact - b.position;
    let relative_velocity = (a.velocity + a.angular_velocity.cross(arm_a)) - (b.velocity + b.angular_velocity.cross(arm_b));
    let r = law.respond_of(
        n,
        reach - d,
        relative_velocity,
        a.angular_velocity - b.angular_velocity,
        history,
        dt,
    );
    PairLanes {
        force: r.force,
        torque_first: arm_a.cross(r.force) + r.rolling_torque,
        torque_second: arm_b.cross(-r.force) - r.rolling_torque,
        overlap: reach - d,
        tangential: r.tangential,
        rolling: r.rolling,
    }
}

/// A touching pair found by the first stage of [`first_pass_chunk`]: its place in the chunk, its
/// closest points and the history it carried.
#[derive(Clone, Copy)]
struct Touching {
    local: usize,
    lambda: f64,
    separation: DVec3,
    history: ContactHistory,
}

/// What the first pass of [`compute_contacts`] reads for one chunk of particles from `p0` (whose
/// pairs start at pair `base`).
struct FirstPassChunk<'a> {
    laws: &'a BedLaws,
    /// `2R` when every particle is a sphere of radius `R`: the closest points are the centres.
    spheres: Option<f64>,
    geometry: &'a [ParticleGeometry],
    motion: &'a [ParticleMotion],
    pairs: &'a [ParticlePair],
    p0: usize,
    base: usize,
    dt: f64,
}

impl FirstPassChunk<'_> {
    /// Run [`first_pass_chunk`] four pairs at a time in AVX registers where the processor has
    /// them, else two at a time in SSE2 registers (which every x86-64 has), else one: the lanes
    /// compute what a single pair does, so every path gives the same bits.
    fn run(&self, loads: &mut [ParticleLoad], histories: &mut [ContactHistory], touching: &mut [bool], shares: &mut [SecondShare]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2, checked just above.
                unsafe { self.run_avx2(loads, histories, touching, shares) };
            } else {
                first_pass_with_laws::<2>(self, loads, histories, touching, shares);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        first_pass_with_laws::<2>(self, loads, histories, touching, shares);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2(&self, loads: &mut [ParticleLoad], histories: &mut [ContactHistory], touching: &mut [bool], shares: &mut [SecondShare]) {
        first_pass_with_laws::<4>(self, loads, histories, touching, shares);
    }
}

/// [`first_pass_chunk`] with the law of each block of pairs: in a bed of equal particles one law
/// for all, prepared once; otherwise each pair's own. Two kernels, so that the one a bed of equal
/// particles runs holds no code for unequal ones: with that code inside it, how well the compiler
/// kept the kernel's lanes in registers changed from build to build by up to 15 % on the settled
/// rod bed, with the kernel's source unchanged.
#[inline(always)]
fn first_pass_with_laws<const N: usize>(
    chunk: &FirstPassChunk,
    loads: &mut [ParticleLoad],
    histories: &mut [ContactHistory],
    touching: &mut [bool],
    shares: &mut [SecondShare],
) {
    match chunk.laws {
        BedLaws::Uniform { particle, .. } => {
            let law = particle.splat::<Lanes<N>>();
            first_pass_chunk::<N>(chunk, loads, histories, touching, shares, |_| law);
        }
        BedLaws::PerPair { particle, .. } => first_pass_chunk::<N>(chunk, loads, histories, touching, shares, |pair| {
            per_pair_laws(particle, chunk.geometry, chunk.motion, pair)
        }),
    }
}

/// The first pass of [`compute_contacts`] over a chunk of particles and their pairs, `N` pairs at
/// a time, `law_of` giving the law of each block of pairs: each particle's sum over the pairs it is
/// first in, into `loads`, and each pair's share for its second particle, touching flag and new
/// history.
///
/// Two stages: the closest points of every pair, which sort out the pairs that touch (the others
/// get a zero share and a cleared history); then the contact law on those alone, so that no lane
/// works for a pair that does not touch.
#[inline(always)]
fn first_pass_chunk<const N: usize>(
    chunk: &FirstPassChunk,
    loads: &mut [ParticleLoad],
    histories: &mut [ContactHistory],
    touching: &mut [bool],
    shares: &mut [SecondShare],
    law_of: impl Fn([ParticlePair; N]) -> PairLaw<Lanes<N>>,
) {
    let FirstPassChunk {
        spheres,
        geometry,
        motion,
        pairs,
        p0,
        base,
        dt,
        ..
    } = *chunk;
    let count = histories.len();
    let mut found = vec![
        Touching {
            local: 0,
            lambda: 0.0,
            separation: DVec3::ZERO,
            history: ContactHistory::default(),
        };
        count + N
    ];
    let mut touching_count = 0;
    let mut start = 0;
    while start < count {
        let (filled, local) = block::<N>(start, count);
        // Ask for the second particles of the pairs a few blocks ahead (the first ones are near
        // each other in memory anyway).
        for ahead in pairs[(base + start + PREFETCH_PAIRS).min(base + count)..(base + start + PREFETCH_PAIRS + N).min(base + count)].iter()
        {
            prefetch(&geometry[ahead.second as usize]);
            prefetch(&motion[ahead.second as usize]);
        }
        let pair = local.map(|k| pairs[base + k]);
        let (touch, lambda, separation) = match spheres {
            Some(reach) => {
                let centres = |k: [u32; N]| V3::gather(k.map(|k| geometry[k as usize].position));
                centre_contact(centres(pair.map(|p| p.first)), centres(pair.map(|p| p.second)), Lanes([reach; N]))
            }
            None => {
                let a = PairSide::gather(geometry, motion, pair.map(|p| p.first as usize));
                let b = PairSide::gather(geometry, motion, pair.map(|p| p.second as usize));
                closest_contact(&a, &b)
            }
        };
        // Lanes by constant index (the loop unrolls), the empty ones of a last block skipped.
        for (l, &k) in local.iter().enumerate() {
            if l >= filled {
                continue;
            }
            let t = touch.lane(l);
            // Written in place and counted only when it touches: no branch to foresee. The
            // history goes with it; every pair's is cleared, and the touching ones get theirs
            // back from the second stage.
            found[touching_count] = Touching {
                local: k,
                lambda: lambda.0[l],
                separation: separation.lane(l),
                history: histories[k],
            };
            touching_count += t as usize;
            touching[k] = t;
            shares[k] = SecondShare::default();
            histories[k] = ContactHistory::default();
        }
        start += filled;
    }

    for out in loads.iter_mut() {
        out.contact_force = DVec3::ZERO;
        out.contact_torque = DVec3::ZERO;
    }
    let mut start = 0;
    while start < touching_count {
        // The entries are read in place, field by field: copying a block's entries out compiles
        // to a call to `memcpy` per block, about 3 % of the sphere bed's step.
        let (filled, entry) = block::<N>(start, touching_count);
        let entry = entry.map(|e| &found[e]);
        let pair = entry.map(|e| pairs[base + e.local]);
        let a = PairSide::gather(geometry, motion, pair.map(|p| p.first as usize));
        let b = PairSide::gather(geometry, motion, pair.map(|p| p.second as usize));
        let history = (
            V3::gather(entry.map(|e| e.history.tangential)),
            V3::gather(entry.map(|e| e.history.rolling)),
        );
        let law = law_of(pair);
        let closest = (Lanes(entry.map(|e| e.lambda)), V3::gather(entry.map(|e| e.separation)));
        let r = touching_pair(&law, &a, &b, closest, history, dt);
        for (l, e) in entry.iter().enumerate() {
            if l >= filled {
                continue;
            }
            let k = e.local;
            let out = &mut loads[pair[l].first as usize - p0];
            out.contact_force += r.force.lane(l);
            out.contact_torque += r.torque_first.lane(l);
            shares[k] = SecondShare {
                force: r.force.lane(l),
                torque: r.torque_second.lane(l),
                overlap: r.overlap.0[l],
            };
            histories[k] = ContactHistory {
                tangential: r.tangential.lane(l),
                rolling: r.rolling.lane(l),
            };
        }
        start += filled;
    }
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

/// Pairs ahead of the block being worked out whose second particles are asked for (see
/// [`prefetch`]).
const PREFETCH_PAIRS: usize = 16;

/// Particles ahead of the one being summed whose shares are asked for (see [`prefetch`]).
const PREFETCH_AHEAD: usize = 6;

/// Ask the processor to bring `value` into the cache; it goes on without waiting.
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint; it reads nothing and faults on no address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>((value as *const T).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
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
    let spheres = arrays.uniform.filter(|u| u.half_shaft == 0.0).map(|u| u.radius + u.radius);
    let arrays = arrays.as_mut();
    arrays.published = false;
    let n = arrays.len();
    let (geometry, motion, load) = (&arrays.geometry[..], &arrays.motion[..], &mut arrays.load[..]);
    let list = list.as_mut();
    let results = results.as_mut();
    let chunk_bounds: Vec<(usize, usize)> = crate::serial_time::on_one_thread(|| {
        results.touching.resize(list.pairs.len(), false);
        results.pairs.resize(list.pairs.len(), SecondShare::default());
        results.walls.resize(list.wall_pairs.len(), WallContact::default());
        (0..n.div_ceil(PARTICLE_CHUNK))
            .map(|c| (c * PARTICLE_CHUNK, ((c + 1) * PARTICLE_CHUNK).min(n)))
            .collect()
    });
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
            .for_each(|(&(p0, _), loads, histories, touching, shares)| {
                let base = first_offsets[p0] as usize;
                let chunk = FirstPassChunk {
                    laws: &bed_laws,
                    spheres,
                    geometry,
                    motion,
                    pairs,
                    p0,
                    base,
                    dt,
                };
                chunk.run(loads, histories, touching, shares);
            });
    }

    let walls = domain.walls();
    let wall_offsets = &list.wall_offsets;
    let (second_offsets, second_pairs) = (&list.second_offsets, &list.second_pairs);
    let shares = &results.pairs;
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
                // The shares sit where their first particles put them: ask for those of a
                // particle a few places ahead, so that they have arrived when it comes.
                let ahead = (i + PREFETCH_AHEAD).min(n - 1);
                for &k in &second_pairs[second_offsets[ahead] as usize..second_offsets[ahead + 1] as usize] {
                    prefetch(&shares[k as usize]);
                }
                let (mut force, mut torque) = (out.contact_force, out.contact_torque);
                // Pairs that do not touch left a zero share: adding it is what skipping it would
                // give, without a branch the predictor cannot foresee.
                for &k in &second_pairs[second_offsets[i] as usize..second_offsets[i + 1] as usize] {
                    let share = &shares[k as usize];
                    force -= share.force;
                    torque += share.torque;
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
    use crate::contact_law::RollingRadius;

    /// The paper's contact law (k_n = 1e4 N/m, k_t = 2/7 k_n, μ = μ_r = 0.46, EPSD2) with the
    /// rolling radius `rule`.
    fn paper_law(rule: RollingRadius) -> ContactLaw {
        ContactLaw {
            normal_stiffness: 1e4,
            tangential_stiffness: 2.0 / 7.0 * 1e4,
            damping_ratio: 0.32,
            tangential_damping_ratio: 1.0,
            friction: 0.46,
            rolling_friction: 0.46,
            rolling: crate::contact_law::RollingModel::Epsd2,
            rolling_radius: rule,
        }
    }

    /// The deepest overlap is found over pairs and walls; equal overlaps go to the lower entry and
    /// to a pair before a wall, on 5 000 entries (enough to split over threads) as on a few.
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

    /// Reproducible pseudo-random numbers in [−1, 1) from `seed` (a 64-bit linear congruential
    /// generator, its top 53 bits).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// For spheres (half shafts zero) the centres are the closest points: [`centre_contact`] gives
    /// the touching flag, `λ` and separation of the general [`closest_contact`] bit for bit, on
    /// pairs from coincident through touching to apart, in one lane and in four.
    #[test]
    fn centres_are_the_closest_points_of_spheres() {
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let radius = 0.0026;
        let sphere = |position: DVec3, axis: DVec3| PairSide {
            position: V3::gather([position]),
            axis: V3::gather([axis]),
            radius: Lanes([radius]),
            half_shaft: Lanes([0.0]),
            velocity: V3::gather([DVec3::ZERO]),
            angular_velocity: V3::gather([DVec3::ZERO]),
        };
        let (mut touching, mut apart) = (0, 0);
        let mut centres = Vec::new();
        for k in 0..400 {
            let a = DVec3::new(next(), next(), next()) * 0.05;
            let b = if k == 0 {
                a
            } else {
                a + DVec3::new(next(), next(), next()) * 1.6 * radius
            };
            let axes = [0; 2].map(|_| DVec3::new(next(), next(), next()).normalize());
            let general = closest_contact(&sphere(a, axes[0]), &sphere(b, axes[1]));
            let centre = centre_contact(V3::gather([a]), V3::gather([b]), Lanes([radius + radius]));
            assert_eq!(general.0.lane(0), centre.0.lane(0), "touching, pair {k}");
            assert_eq!(general.1.0[0].to_bits(), centre.1.0[0].to_bits(), "λ, pair {k}");
            let bits = |v: V3<Lanes<1>>| v.lane(0).to_array().map(f64::to_bits);
            assert_eq!(bits(general.2), bits(centre.2), "separation, pair {k}");
            if centre.0.lane(0) {
                touching += 1;
            } else {
                apart += 1;
            }
            centres.push((a, b, centre));
        }
        assert!(touching > 50 && apart > 50, "{touching} touching, {apart} apart");
        for block in centres.chunks_exact(4) {
            let four = centre_contact(
                V3::gather(std::array::from_fn::<_, 4, _>(|l| block[l].0)),
                V3::gather(std::array::from_fn(|l| block[l].1)),
                Lanes([radius + radius; 4]),
            );
            for (l, (_, _, one)) in block.iter().enumerate() {
                assert_eq!(four.0.lane(l), one.0.lane(0), "touching, lane {l}");
                assert_eq!(
                    four.2.lane(l).to_array().map(f64::to_bits),
                    one.2.lane(0).to_array().map(f64::to_bits),
                    "lane {l}"
                );
            }
        }
    }

    /// The first pass gives the same bits one, two and four pairs at a time, and through the
    /// dispatch (AVX2 where the processor has it), on 200 rods placed at random near each other,
    /// moving and spinning, whose 1 000 listed pairs touch and miss in every way (end to end,
    /// side to side, parallel, apart), with histories from earlier steps, so sliding and rolling
    /// caps apply in some lanes and not in others. The kernel a bed of unequal particles runs,
    /// which prepares each pair's law in its lanes, gives the same bits for these equal rods.
    #[test]
    fn lanes_give_the_bits_of_one_pair_at_a_time() {
        let mut next = uniform(0x9e37_79b9_7f4a_7c15);
        let n = 200;
        let geometry: Vec<ParticleGeometry> = (0..n)
            .map(|k| ParticleGeometry {
                position: DVec3::new(0.004 * (k % 10) as f64, 0.004 * ((k / 10) % 5) as f64, 0.004 * (k / 50) as f64),
                axis: if k % 7 == 0 {
                    DVec3::X
                } else {
                    DVec3::new(next(), next(), next()).normalize()
                },
                radius: 0.0015,
                half_shaft: 0.0045,
            })
            .collect();
        let motion: Vec<ParticleMotion> = (0..n)
            .map(|_| ParticleMotion {
                velocity: DVec3::new(next(), next(), next()) * 0.3,
                angular_velocity: DVec3::new(next(), next(), next()) * 40.0,
                mass: 1.0847e-4,
            })
            .collect();
        let mut pairs = Vec::new();
        for i in 0..n as u32 {
            for d in [1, 2, 3, 9, 10, 11, 49, 50] {
                if i + d < n as u32 && pairs.len() < 1000 {
                    pairs.push(ParticlePair { first: i, second: i + d });
                }
            }
        }
        let history: Vec<ContactHistory> = (0..pairs.len())
            .map(|k| match k % 3 {
                0 => ContactHistory::default(),
                _ => ContactHistory {
                    tangential: DVec3::new(next(), next(), next()) * 2e-4,
                    rolling: DVec3::new(next(), next(), next()) * 1e-5,
                },
            })
            .collect();
        let law = paper_law(RollingRadius::Reduced);
        let g0 = ParticleGeometry {
            radius: 0.0015,
            ..ParticleGeometry::default()
        };
        let laws = BedLaws::Uniform {
            particle: particle_law(&law, &g0, &g0, 1.0847e-4, 1.0847e-4),
            wall: wall_law(&law, &g0, 1.0847e-4),
        };
        let chunk = FirstPassChunk {
            laws: &laws,
            spheres: None,
            geometry: &geometry,
            motion: &motion,
            pairs: &pairs,
            p0: 0,
            base: 0,
            dt: 1e-5,
        };
        type Outcome = (Vec<[u64; 6]>, Vec<[u64; 6]>, Vec<bool>, Vec<[u64; 7]>);
        type Pass<'a> = &'a dyn Fn(&mut [ParticleLoad], &mut [ContactHistory], &mut [bool], &mut [SecondShare]);
        let run = |f: Pass| -> Outcome {
            let (mut loads, mut h) = (vec![ParticleLoad::default(); n], history.clone());
            let (mut touching, mut shares) = (vec![false; pairs.len()], vec![SecondShare::default(); pairs.len()]);
            f(&mut loads, &mut h, &mut touching, &mut shares);
            let bits = |a: DVec3, b: DVec3| [a.x, a.y, a.z, b.x, b.y, b.z].map(f64::to_bits);
            (
                loads.iter().map(|l| bits(l.contact_force, l.contact_torque)).collect(),
                h.iter().map(|h| bits(h.tangential, h.rolling)).collect(),
                touching,
                shares
                    .iter()
                    .map(|s| {
                        let b = bits(s.force, s.torque);
                        [b[0], b[1], b[2], b[3], b[4], b[5], s.overlap.to_bits()]
                    })
                    .collect(),
            )
        };
        let one = run(&|l, h, t, s| first_pass_with_laws::<1>(&chunk, l, h, t, s));
        let touching = one.2.iter().filter(|&&t| t).count();
        assert!(touching > 100 && touching < 900, "{touching} of {} pairs touch", pairs.len());
        assert_eq!(one, run(&|l, h, t, s| first_pass_with_laws::<2>(&chunk, l, h, t, s)), "two lanes");
        assert_eq!(one, run(&|l, h, t, s| first_pass_with_laws::<4>(&chunk, l, h, t, s)), "four lanes");
        assert_eq!(one, run(&|l, h, t, s| chunk.run(l, h, t, s)), "dispatched");
        // The kernel of unequal beds prepares each pair's law from the pair itself: for these equal
        // rods, the very law the equal bed's kernel prepared once.
        let per_pair = BedLaws::PerPair { particle: law, wall: law };
        let chunk = FirstPassChunk { laws: &per_pair, ..chunk };
        assert_eq!(
            one,
            run(&|l, h, t, s| first_pass_with_laws::<4>(&chunk, l, h, t, s)),
            "per-pair laws, four lanes"
        );
        assert_eq!(one, run(&|l, h, t, s| chunk.run(l, h, t, s)), "per-pair laws, dispatched");
    }

    /// The rolling radius as LIGGGHTS' EPSD2 takes it (`rolling_model_epsd2`: the wall's radius is
    /// the particle's, a pair's `R_i R_j / (R_i + R_j)`): a pair of equal rods of R = 1.5 mm rolls
    /// on `R_r = 0.75 mm`, a rod on a wall on 1.5 mm. So the pair's cap `μ_r R_r` is 0.46 × 0.75 mm
    /// and its rolling stiffness `k_t R_r²`. The former rule (the harmonic mean, `R`) doubles the
    /// pair's cap and quadruples its stiffness, and leaves the wall's alone.
    #[test]
    fn rolling_radius_of_pairs_and_walls() {
        let (radius, mass) = (0.0015, 1.0847e-4);
        let g = ParticleGeometry {
            radius,
            ..ParticleGeometry::default()
        };
        for (rule, pair_radius) in [(RollingRadius::Reduced, 0.00075), (RollingRadius::Harmonic, 0.0015)] {
            let law = paper_law(rule);
            let pair = particle_law(&law, &g, &g, mass, mass);
            let wall = wall_law(&law, &g, mass);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b;
            assert!(close(pair.rolling_cap_per_force, 0.46 * pair_radius), "{rule:?}");
            assert!(
                close(pair.rolling_stiffness, law.tangential_stiffness * pair_radius * pair_radius),
                "{rule:?}"
            );
            assert!(close(wall.rolling_cap_per_force, 0.46 * radius), "{rule:?}");
            assert!(
                close(wall.rolling_stiffness, law.tangential_stiffness * radius * radius),
                "{rule:?}"
            );
        }
    }
}
