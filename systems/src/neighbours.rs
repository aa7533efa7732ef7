//! Verlet neighbour list with a skin on a cell grid (SPEC §2; ARCHITECTURE "Speed").
//!
//! Each build gives every particle a share `s_i` of the skin: the distance any point of its axis
//! may move before the list must be rebuilt. A pair `(i, j)` is listed when the two axis segments
//! come within `R_i + R_j + s_i + s_j`; a wall when an end-sphere centre comes within `R + 2 s_i`
//! of it. The list stays valid while no point of any axis `i` has moved by more than `s_i` since
//! the build: the gap of an unlisted pair then shrinks by at most `s_i + s_j` and stays positive.
//! A point at `λ` on an axis moves by `|Δr + λ Δu| ≤ |Δr| + (l/2) |Δu|`, so this bound covers the
//! sweep of the ends by rotation. Contact histories travel with their pair (or particle–wall
//! pair) across rebuilds.
//!
//! The share follows the particle's own speed (see [`share_of`]): at least `skin / 2`, the share
//! of the classic Verlet list with one skin, and more for a particle fast enough to use that up
//! within [`SHARE_HORIZON_STEPS`] steps. In a bubbling bed a few fast particles in the bubbles'
//! wakes would otherwise trigger a rebuild for all every few steps; with their larger shares the
//! list lasts about the horizon, while the slow majority lists no more pairs than before.
//!
//! The build bins particle centres in cells no smaller than `L_max + 2 s_max` (the largest centre
//! distance of a listed pair), so each particle only looks at the 27 cells around its own: the
//! cost grows linearly with the number of particles. Each build also puts the particle arrays in
//! cell order, so that neighbours are close in memory; histories are carried across that
//! renumbering.

use crate::contact_law::ContactHistory;
use crate::domain::{Domain, Wall};
use crate::grouping::{exclusive_scan, group, group_offsets, split_by};
use crate::lanes::{Lanes, Real, V3, block};
use crate::particle_arrays::{PARTICLE_CHUNK, ParticleArrays, ParticleGeometry, ParticleMotion};
use crate::segment::closest_points_of;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Most neighbour-grid cells per particle: a box mostly empty gets larger cells.
const MAX_CELLS_PER_PARTICLE: usize = 8;

/// Particles handled by one parallel task of the list build.
const BUILD_CHUNK: usize = 512;

/// The DEM steps a build's shares anticipate: a particle whose axis moves faster than
/// `(skin / 2) / (SHARE_HORIZON_STEPS dt)` gets the share it would use up in that many steps.
/// At the paper's 10 µs step that is 0.4 ms, with which its bubbling bed rebuilt half as often
/// as with one skin (26 builds in 900 steps against 53) for 4 % more listed pairs (BENCHMARKS.md,
/// 2026-12-23).
pub const SHARE_HORIZON_STEPS: f64 = 40.0;

/// The largest share, in skins: it bounds the pairs a fast particle lists and the grid's cells.
pub const LARGEST_SHARE: f64 = 1.5;

/// What a neighbour build needs of the whole bed besides the particles it lists: the count (which
/// sizes the grid), the largest share of the skin and the longest particle (whose sum sizes the
/// cells).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedExtent {
    /// Particles in the bed.
    pub particles: usize,
    /// The largest share of the skin of any particle at this build (m).
    pub largest_share: f64,
    /// The longest particle, tip to tip, `2 (l/2 + R)` (m).
    pub longest: f64,
}

/// A particle pair whose history is carried across a rebuild.
type CarriedPair = (ParticlePair, ContactHistory);

/// A particle–wall pair whose history is carried across a rebuild.
type CarriedWall = (WallPair, WallHistory);

/// A listed particle pair, `first < second`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ParticlePair {
    /// Index of the first particle.
    pub first: u32,
    /// Index of the second particle.
    pub second: u32,
}

/// A listed particle–wall pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct WallPair {
    /// Index of the particle.
    pub particle: u32,
    /// Index of the wall in [`Domain::walls`] order.
    pub wall: u8,
}

/// History of a particle–wall pair: one per end sphere (`−l/2`, `+l/2`).
pub type WallHistory = [ContactHistory; 2];

/// The share of the skin of a particle whose axis points move at most at `speed` (m/s):
/// `s = clamp(speed · horizon, skin / 2, LARGEST_SHARE · skin)`, with `horizon` the time of
/// [`SHARE_HORIZON_STEPS`] steps.
#[inline]
pub fn share_of(speed: f64, horizon: f64, skin: f64) -> f64 {
    (speed * horizon).clamp(0.5 * skin, LARGEST_SHARE * skin)
}

/// The share of the skin of a particle at `g` moving as `m`: [`share_of`] the largest speed of its
/// axis points, `|v| + |ω| l/2`.
#[inline]
fn particle_share(g: &ParticleGeometry, m: &ParticleMotion, horizon: f64, skin: f64) -> f64 {
    share_of(m.velocity.length() + m.angular_velocity.length() * g.half_shaft, horizon, skin)
}

/// The neighbour list and the contact histories it carries.
#[derive(Resource, Debug)]
pub struct NeighbourList {
    /// Skin distance: the least distance by which a pair's listing reach exceeds its contact
    /// range, two shares of `skin / 2` (m).
    pub skin: f64,
    /// The time a build's shares anticipate, [`SHARE_HORIZON_STEPS`] DEM steps (s).
    pub horizon: f64,
    /// Listed particle pairs, sorted by `(first, second)`.
    pub pairs: Vec<ParticlePair>,
    /// Contact history of each listed pair (same index as `pairs`).
    pub pair_history: Vec<ContactHistory>,
    /// `pairs[first_offsets[i]..first_offsets[i + 1]]` are the pairs whose first particle is `i`.
    pub first_offsets: Vec<u32>,
    /// `second_pairs[second_offsets[i]..second_offsets[i + 1]]` index the pairs whose second
    /// particle is `i`, in increasing order.
    pub second_offsets: Vec<u32>,
    /// Pair indices grouped by second particle (see `second_offsets`).
    pub second_pairs: Vec<u32>,
    /// Listed particle–wall pairs, sorted by `(particle, wall)`.
    pub wall_pairs: Vec<WallPair>,
    /// History of each particle–wall pair.
    pub wall_history: Vec<WallHistory>,
    /// `wall_pairs[wall_offsets[i]..wall_offsets[i + 1]]` are the wall pairs of particle `i`.
    pub wall_offsets: Vec<u32>,
    /// Centres at the last build.
    reference_position: Vec<DVec3>,
    /// Axes at the last build.
    reference_axis: Vec<DVec3>,
    /// Each particle's share of the skin at the last build (m).
    reference_share: Vec<f64>,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// An empty list with the given skin for DEM steps of `time_step`; the first update builds
    /// it.
    pub fn new(skin: f64, time_step: f64) -> Self {
        Self {
            skin,
            horizon: SHARE_HORIZON_STEPS * time_step,
            pairs: Vec::new(),
            pair_history: Vec::new(),
            first_offsets: Vec::new(),
            second_offsets: Vec::new(),
            second_pairs: Vec::new(),
            wall_pairs: Vec::new(),
            wall_history: Vec::new(),
            wall_offsets: Vec::new(),
            reference_position: Vec::new(),
            reference_axis: Vec::new(),
            reference_share: Vec::new(),
            builds: 0,
        }
    }

    /// Whether some particle's axis point may have moved by more than its share since the last
    /// build.
    pub fn needs_rebuild(&self, states: &[ParticleGeometry]) -> bool {
        let n = states.len();
        if self.builds == 0 || [self.reference_position.len(), self.reference_axis.len(), self.reference_share.len()] != [n; 3] {
            return true;
        }
        states
            .par_iter()
            .zip(self.reference_position.par_iter().zip(self.reference_axis.par_iter()))
            .zip(self.reference_share.par_iter())
            .with_min_len(1024)
            .any(|((s, (r0, u0)), &share)| {
                let (dr2, du2) = (
                    (s.position - *r0).length_squared(),
                    s.half_shaft * s.half_shaft * (s.axis - *u0).length_squared(),
                );
                // (a + b)² ≤ 2(a² + b²): below half of share² the exact test cannot fail.
                dr2 + du2 > 0.5 * share * share && dr2.sqrt() + du2.sqrt() > share
            })
    }

    /// Each particle's share of the skin as of the last build, by array index (m).
    pub fn shares(&self) -> &[f64] {
        &self.reference_share
    }

    /// Each particle's centre at the last build, by array index (m).
    pub fn reference_positions(&self) -> &[DVec3] {
        &self.reference_position
    }

    /// Each particle's axis at the last build, by array index.
    pub fn reference_axes(&self) -> &[DVec3] {
        &self.reference_axis
    }

    /// Rebuild the list inside `domain`, renumbering the particle arrays in cell order and
    /// carrying over the histories of pairs that stay listed.
    pub fn rebuild(&mut self, arrays: &mut ParticleArrays, domain: &Domain) {
        let extent = self.extent(arrays);
        self.rebuild_in(arrays, domain, extent);
    }

    /// The bed's extent as the arrays hold it: their count, their largest share of the skin and
    /// their longest length. A process of a decomposed bed takes the whole bed's from all of
    /// them, so that it builds on the whole bed's grid.
    pub fn extent(&self, arrays: &ParticleArrays) -> BedExtent {
        let skin = self.skin;
        BedExtent {
            particles: arrays.len(),
            largest_share: arrays
                .geometry
                .par_iter()
                .zip(arrays.motion.par_iter())
                .with_min_len(PARTICLE_CHUNK)
                .map(|(g, m)| particle_share(g, m, self.horizon, skin))
                .reduce(|| 0.5 * skin, f64::max),
            longest: arrays
                .geometry
                .par_iter()
                .map(|s| 2.0 * (s.half_shaft + s.radius))
                .reduce(|| 0.0, f64::max),
        }
    }

    /// [`Self::rebuild`] on the grid of a bed of `extent`. In a decomposed bed
    /// ([`ParticleArrays::owned`]) no pair of two ghosts is listed, nor a ghost's walls: their
    /// owners list them.
    pub fn rebuild_in(&mut self, arrays: &mut ParticleArrays, domain: &Domain, extent: BedExtent) {
        self.rebuild_with(arrays, domain, extent, None);
    }

    /// [`Self::rebuild_in`] with each particle's share of the skin given (by array index) rather
    /// than taken from its speed: the list a build made, made again from the centres, axes and
    /// shares it recorded ([`Self::reference_positions`], [`Self::reference_axes`],
    /// [`Self::shares`]) in the arrays' geometry.
    pub fn rebuild_with_shares(&mut self, arrays: &mut ParticleArrays, domain: &Domain, extent: BedExtent, shares: &[f64]) {
        self.rebuild_with(arrays, domain, extent, Some(shares));
    }

    fn rebuild_with(&mut self, arrays: &mut ParticleArrays, domain: &Domain, extent: BedExtent, given_shares: Option<&[f64]>) {
        let n = arrays.len();
        let same_particles = n == self.reference_position.len();
        let (horizon, skin) = (self.horizon, self.skin);
        let share = |(g, m): (&ParticleGeometry, &ParticleMotion)| particle_share(g, m, horizon, skin);
        let largest_share = extent.largest_share;
        let reach = extent.longest + 2.0 * largest_share;
        let grid = CellGrid::new(domain, reach, extent.particles);
        let (cell_of, cell_start, permutation) = bin(&arrays.geometry, &arrays.rows_in_order(), &grid);
        // Renumber in cell order: new index k is old index permutation[k].
        let (old_pairs, old_walls) = if same_particles {
            self.renumbered_history(&permutation)
        } else {
            Default::default()
        };
        arrays.permute(&permutation);
        let cell_of: Vec<u32> = permutation
            .par_iter()
            .with_min_len(PARTICLE_CHUNK)
            .map(|&p| cell_of[p as usize])
            .collect();
        // The shares in the new order, in the last build's storage (its shares are spent).
        let mut shares = std::mem::take(&mut self.reference_share);
        shares.clear();
        match given_shares {
            Some(given) => shares.extend(permutation.iter().map(|&p| given[p as usize])),
            None => shares.par_extend(
                arrays
                    .geometry
                    .par_iter()
                    .zip(arrays.motion.par_iter())
                    .with_min_len(PARTICLE_CHUNK)
                    .map(share),
            ),
        }
        let old_offsets = group_offsets(&old_pairs, n, |(p, _)| p.first);
        let states = &arrays.geometry[..];
        let owned = &arrays.owned[..];

        // A bed of equal particles tests centres against one reach, from the centres alone: the
        // columns x, y, z of the centres, one after the other in the arrays' scratch.
        let columns: Option<&[f64]> = match arrays.uniform {
            Some(_) => Some(arrays.scratch.fill(3 * n, |k| {
                let axis = (k >= n) as usize + (k >= 2 * n) as usize;
                states[k - axis * n].position[axis]
            })),
            None => None,
        };
        let search = Search {
            states,
            grid: &grid,
            cell_start: &cell_start,
            shares: &shares,
            centres: arrays.uniform.zip(columns).map(|(u, columns)| Centres {
                x: &columns[..n],
                y: &columns[n..2 * n],
                z: &columns[2 * n..],
                range: u.radius + u.radius + u.half_shaft + u.half_shaft + largest_share,
            }),
        };
        // First the partners of each particle, chunk by chunk, and how many each has: four bytes
        // a pair. Besides the carried histories, the new list (in the old one's storage) is then
        // the only full list held.
        let mut counts = vec![0u32; n];
        let partners: Vec<Vec<u32>> = counts
            .par_chunks_mut(BUILD_CHUNK)
            .enumerate()
            .map(|(c, counts)| {
                let mut partners = Vec::new();
                let mut near = Vec::new();
                for (k, count) in counts.iter_mut().enumerate() {
                    let i = c * BUILD_CHUNK + k;
                    let before = partners.len();
                    search.partners(i, cell_of[i], &mut near, &mut partners);
                    if !owned.is_empty() && !owned[i] {
                        let mut kept = before;
                        for at in before..partners.len() {
                            partners[kept] = partners[at];
                            kept += owned[partners[at] as usize] as usize;
                        }
                        partners.truncate(kept);
                    }
                    *count = (partners.len() - before) as u32;
                }
                partners
            })
            .collect();
        self.first_offsets = exclusive_scan(&counts);
        drop(counts);
        // Then the list in the old one's place, each chunk writing its own pairs.
        let total = self.first_offsets[n] as usize;
        refill(&mut self.pairs, total, ParticlePair { first: 0, second: 0 });
        refill(&mut self.pair_history, total, ContactHistory::default());
        let first_offsets = &self.first_offsets;
        let lengths =
            || (0..partners.len()).map(|c| (first_offsets[((c + 1) * BUILD_CHUNK).min(n)] - first_offsets[c * BUILD_CHUNK]) as usize);
        let pair_chunks = split_by(&mut self.pairs, lengths());
        let history_chunks = split_by(&mut self.pair_history, lengths());
        (partners, pair_chunks, history_chunks)
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (partners, pairs, history))| {
                let mut at = 0;
                for i in c * BUILD_CHUNK..((c + 1) * BUILD_CHUNK).min(n) {
                    let mine = &partners[at..at + (first_offsets[i + 1] - first_offsets[i]) as usize];
                    // The old pairs of i and its partners are both sorted by the second
                    // particle: one merge carries the histories over.
                    let old = &old_pairs[old_offsets[i] as usize..old_offsets[i + 1] as usize];
                    let mut o = 0;
                    for (k, &j) in mine.iter().enumerate() {
                        while o < old.len() && old[o].0.second < j {
                            o += 1;
                        }
                        pairs[at + k] = ParticlePair {
                            first: i as u32,
                            second: j,
                        };
                        if o < old.len() && old[o].0.second == j {
                            history[at + k] = old[o].1;
                        }
                    }
                    at += mine.len();
                }
            });
        (self.second_offsets, self.second_pairs) = group(&self.pairs, n, |p| p.second);
        self.rebuild_walls(states, owned, &shares, domain, &old_walls);
        self.reference_position.clear();
        self.reference_position
            .par_extend(states.par_iter().with_min_len(PARTICLE_CHUNK).map(|s| s.position));
        self.reference_axis.clear();
        self.reference_axis
            .par_extend(states.par_iter().with_min_len(PARTICLE_CHUNK).map(|s| s.axis));
        self.reference_share = shares;
        self.builds += 1;
    }

    /// The non-zero histories with their pairs, renumbered so that old index `permutation[k]`
    /// becomes `k`, sorted.
    fn renumbered_history(&self, permutation: &[u32]) -> (Vec<CarriedPair>, Vec<CarriedWall>) {
        let (_, inverse) = group(permutation, permutation.len(), |&p| p);
        // Counted, then written in place: a filtering `collect` holds every thread's pieces and
        // the joined list at once at its end, and this list is a build's largest transient.
        let carried = |h: &&ContactHistory| **h != ContactHistory::default();
        let counts: Vec<usize> = self
            .pair_history
            .par_chunks(BUILD_CHUNK)
            .map(|h| h.iter().filter(carried).count())
            .collect();
        let unset = (ParticlePair { first: 0, second: 0 }, ContactHistory::default());
        let mut pairs: Vec<CarriedPair> = vec![unset; counts.iter().sum()];
        (
            self.pairs.par_chunks(BUILD_CHUNK),
            self.pair_history.par_chunks(BUILD_CHUNK),
            split_by(&mut pairs, counts.into_iter()),
        )
            .into_par_iter()
            .for_each(|(listed, history, out)| {
                for (slot, (p, h)) in out.iter_mut().zip(listed.iter().zip(history).filter(|(_, h)| carried(h))) {
                    let (a, b) = (inverse[p.first as usize], inverse[p.second as usize]);
                    *slot = (
                        ParticlePair {
                            first: a.min(b),
                            second: a.max(b),
                        },
                        oriented(*h, a < b),
                    );
                }
            });
        pairs.par_sort_unstable_by_key(|(p, _)| *p);
        let mut walls: Vec<CarriedWall> = self
            .wall_pairs
            .par_iter()
            .zip(&self.wall_history)
            .filter(|(_, h)| **h != WallHistory::default())
            .map(|(p, h)| {
                (
                    WallPair {
                        particle: inverse[p.particle as usize],
                        wall: p.wall,
                    },
                    *h,
                )
            })
            .collect();
        walls.par_sort_unstable_by_key(|(p, _)| *p);
        (pairs, walls)
    }

    /// List the walls within `R + 2 s` of either end sphere of each particle (`s` its share,
    /// `shares` by array index) but ghosts (not `owned`, when given), carrying over the
    /// (renumbered, sorted) old wall histories.
    fn rebuild_walls(&mut self, states: &[ParticleGeometry], owned: &[bool], shares: &[f64], domain: &Domain, old: &[CarriedWall]) {
        let walls = domain.walls();
        let chunks: Vec<Vec<CarriedWall>> = states
            .par_chunks(BUILD_CHUNK)
            .zip(shares.par_chunks(BUILD_CHUNK))
            .enumerate()
            .map(|(c, (chunk, shares))| {
                let mut listed = Vec::new();
                for (k, (s, share)) in chunk.iter().zip(shares).enumerate() {
                    if owned.get(c * BUILD_CHUNK + k) == Some(&false) {
                        continue;
                    }
                    for (w, wall) in walls.iter().enumerate() {
                        if end_distance(wall, s) < s.radius + 2.0 * share {
                            let pair = WallPair {
                                particle: (c * BUILD_CHUNK + k) as u32,
                                wall: w as u8,
                            };
                            let carried = old.binary_search_by_key(&pair, |(p, _)| *p).map(|k| old[k].1).unwrap_or_default();
                            listed.push((pair, carried));
                        }
                    }
                }
                listed
            })
            .collect();
        let total = chunks.iter().map(Vec::len).sum();
        refill(&mut self.wall_pairs, total, WallPair { particle: 0, wall: 0 });
        refill(&mut self.wall_history, total, WallHistory::default());
        let lengths = || chunks.iter().map(Vec::len);
        (
            chunks.par_iter(),
            split_by(&mut self.wall_pairs, lengths()),
            split_by(&mut self.wall_history, lengths()),
        )
            .into_par_iter()
            .for_each(|(listed, pairs, history)| {
                for ((pair, carried), (p, h)) in listed.iter().zip(pairs.iter_mut().zip(history.iter_mut())) {
                    *p = *pair;
                    *h = *carried;
                }
            });
        self.wall_offsets = group_offsets(&self.wall_pairs, states.len(), |p| p.particle);
    }
}

/// Make `list` `len` copies of `value`, in its own storage and on every thread: the places a
/// rebuild then writes chunk by chunk.
fn refill<T: Clone + Send>(list: &mut Vec<T>, len: usize, value: T) {
    list.clear();
    list.par_extend(rayon::iter::repeat_n(value, len));
}

/// Sort particle indices into the cells of `grid` (counting sort, deterministic), each cell's
/// members in increasing query row: the cell of each particle, the CSR starts of the cells, and
/// the particles in cell order. `by_row` lists the array indices in increasing row order.
///
/// Ordering by row, not by the previous array order, makes the order of any two particles, and
/// so the order of every particle's contact sums, a function of where the particles are now and
/// which they are: any subset of the bed (a process's share of a decomposed bed) is put in the
/// same relative order as the whole.
fn bin(states: &[ParticleGeometry], by_row: &[u32], grid: &CellGrid) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let cell_of: Vec<u32> = states
        .par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .map(|s| grid.cell_index(s.position))
        .collect();
    let (cell_start, places) = group(by_row, grid.cell_count(), |&k| cell_of[k as usize]);
    let members = places
        .par_iter()
        .with_min_len(PARTICLE_CHUNK)
        .map(|&place| by_row[place as usize])
        .collect();
    (cell_of, cell_start, members)
}

/// The rows of cells, as `(dy, dz)`, whose cells at `dx = −1, 0, 1` come after a cell in flat
/// order, in increasing flat order: with the particles numbered in cell order, their members and
/// those of the next cell in x are exactly the neighbours of a particle that come after its cell.
const FORWARD_ROWS: [[isize; 2]; 4] = [[1, 0], [-1, 1], [0, 1], [1, 1]];

/// What the search for a particle's partners reads: the geometry in cell order and the cells.
struct Search<'a> {
    states: &'a [ParticleGeometry],
    grid: &'a CellGrid,
    /// `cell_start[c]..cell_start[c + 1]` are the members of cell `c`.
    cell_start: &'a [u32],
    /// Each particle's share of the skin (in cell order).
    shares: &'a [f64],
    /// For a bed of equal particles: the centres by coordinate and the one centre reach.
    centres: Option<Centres<'a>>,
}

/// The particle centres by coordinate (in cell order), and the centre distance below which a
/// pair of the bed's equal particles may come within reach, less the share of the first,
/// `2R + l + s_max`.
struct Centres<'a> {
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    range: f64,
}

impl Search<'_> {
    /// Particles `j > i` whose axes come within `R_i + R_j + s_i + s_j` of particle `i`'s axis (in
    /// cell `cell`), in increasing order: the later members of `i`'s own cell, then the members
    /// of the 13 neighbour cells after it in flat order (a half stencil: each pair is looked at
    /// once). Four candidates at a time in AVX registers where the processor has them, else two;
    /// either way the same list. `near` is scratch space.
    fn partners(&self, i: usize, cell: u32, near: &mut Vec<u32>, out: &mut Vec<u32>) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2, checked just above.
                unsafe { self.partners_avx2(i, cell, near, out) };
            } else {
                self.partners_in_lanes::<2>(i, cell, near, out);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.partners_in_lanes::<2>(i, cell, near, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn partners_avx2(&self, i: usize, cell: u32, near: &mut Vec<u32>, out: &mut Vec<u32>) {
        self.partners_in_lanes::<4>(i, cell, near, out);
    }

    /// [`Self::partners`], `N` candidates at a time, in two stages: the centres within reach
    /// (`|r_j − r_i| < R_i + R_j + s_i + s_j + l_i/2 + l_j/2`, or the bound `s_max` for `s_j` in a
    /// bed of equal particles), kept in a list without a branch, then the closest points of the
    /// axes for those alone.
    #[inline(always)]
    fn partners_in_lanes<const N: usize>(&self, i: usize, cell: u32, near: &mut Vec<u32>, out: &mut Vec<u32>) {
        let (states, grid, cell_start, shares) = (self.states, self.grid, self.cell_start, self.shares);
        let si = &states[i];
        let (ri, ui) = (V3::<Lanes<N>>::splat(si.position), V3::<Lanes<N>>::splat(si.axis));
        let (radius_i, half_i) = (Lanes::<N>::splat(si.radius), Lanes::<N>::splat(si.half_shaft));
        let share_i = Lanes::<N>::splat(shares[i]);
        // The forward cells of a row of x are neighbours in flat order, so their members are
        // one run of indices: the rest of this cell and the next one in x, then three cells of
        // the next row in y, then three of each of three rows in the next layer.
        let [cx, cy, cz] = grid.cell_coords(cell);
        let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(grid.dims[0] - 1));
        let row =
            |y: usize, z: usize, from: usize| cell_start[grid.flat(from, y, z)] as usize..cell_start[grid.flat(x1, y, z) + 1] as usize;
        let own = i + 1..row(cy, cz, cx).end;
        let forward = FORWARD_ROWS.iter().filter_map(|&[dy, dz]| {
            let (y, z) = (cy as isize + dy, cz + dz as usize);
            (y >= 0 && (y as usize) < grid.dims[1] && z < grid.dims[2]).then(|| row(y as usize, z, x0))
        });
        near.clear();
        let mut count = 0;
        for range in std::iter::once(own).chain(forward) {
            near.resize(count + range.len() + N, 0);
            let mut start = range.start;
            if let Some(centres) = &self.centres {
                // Whole blocks read the centres straight from their columns.
                let centre_range = centres.range + shares[i];
                let range2 = Lanes::<N>::splat(centre_range * centre_range);
                while start + N <= range.end {
                    let rj = V3::new(
                        Lanes::from_fn(|l| centres.x[start + l]),
                        Lanes::from_fn(|l| centres.y[start + l]),
                        Lanes::from_fn(|l| centres.z[start + l]),
                    );
                    let within = Lanes::lt((ri - rj).length_squared(), range2);
                    for l in 0..N {
                        near[count] = (start + l) as u32;
                        count += within.lane(l) as usize;
                    }
                    start += N;
                }
            }
            while start < range.end {
                let (filled, j) = block::<N>(start, range.end);
                let g = j.map(|j| &states[j]);
                let rj = V3::gather(g.map(|g| g.position));
                let (radius_j, half_j) = (Lanes(g.map(|g| g.radius)), Lanes(g.map(|g| g.half_shaft)));
                let centre_range = radius_i + radius_j + share_i + Lanes(j.map(|j| shares[j])) + half_i + half_j;
                let within = Lanes::lt((ri - rj).length_squared(), centre_range * centre_range);
                for (l, &j) in j.iter().enumerate() {
                    if l < filled {
                        near[count] = j as u32;
                        count += within.lane(l) as usize;
                    }
                }
                start += filled;
            }
        }
        let first = out.len();
        out.resize(first + count + N, 0);
        let mut found = first;
        let mut start = 0;
        while start < count {
            let (filled, k) = block::<N>(start, count);
            let j = k.map(|k| near[k] as usize);
            let g = j.map(|j| &states[j]);
            let (rj, uj) = (V3::gather(g.map(|g| g.position)), V3::gather(g.map(|g| g.axis)));
            let (radius_j, half_j) = (Lanes(g.map(|g| g.radius)), Lanes(g.map(|g| g.half_shaft)));
            let contact_range = radius_i + radius_j + share_i + Lanes(j.map(|j| shares[j]));
            let (_, _, separation) = closest_points_of(ri, ui, half_i, rj, uj, half_j);
            let within = Lanes::lt(separation.length_squared(), contact_range * contact_range);
            for (l, &j) in j.iter().enumerate() {
                if l < filled {
                    out[found] = j as u32;
                    found += within.lane(l) as usize;
                }
            }
            start += filled;
        }
        out.truncate(found);
    }
}

/// A pair's history as seen from its first particle: the tangential displacement and the
/// rolling torque are those of the first relative to the second, so they change sign when the
/// renumbering swaps the two (`keep == false`).
#[inline]
fn oriented(h: ContactHistory, keep: bool) -> ContactHistory {
    if keep {
        h
    } else {
        ContactHistory {
            tangential: -h.tangential,
            rolling: -h.rolling,
        }
    }
}

/// Smallest distance of the two end-sphere centres `r ± (l/2) u` from a wall.
#[inline]
fn end_distance(wall: &Wall, s: &ParticleGeometry) -> f64 {
    wall.distance(s.position) - s.half_shaft * wall.inward_normal().dot(s.axis).abs()
}

/// A uniform grid of cubes no smaller than the neighbour reach, over the domain.
#[derive(Clone, Copy, Debug)]
struct CellGrid {
    origin: DVec3,
    inverse_cell: DVec3,
    dims: [usize; 3],
}

impl CellGrid {
    /// Cells no smaller than `reach`, and no more of them than `MAX_CELLS_PER_PARTICLE` per
    /// particle (larger cells in a sparse box), so the binning stays linear in the particles.
    fn new(domain: &Domain, reach: f64, particles: usize) -> Self {
        let size = domain.size();
        let limit = (MAX_CELLS_PER_PARTICLE * particles).max(64) as f64;
        let mut cell = reach;
        while (size / cell).floor().max(DVec3::ONE).element_product() > limit {
            cell *= 1.25;
        }
        let dims = [0, 1, 2].map(|a| ((size[a] / cell).floor() as usize).max(1));
        let inverse_cell = DVec3::new(dims[0] as f64 / size.x, dims[1] as f64 / size.y, dims[2] as f64 / size.z);
        Self {
            origin: domain.min,
            inverse_cell,
            dims,
        }
    }

    fn cell_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Cell of a point; points outside the box go to the nearest boundary cell, which keeps
    /// every pair within reach in the same or adjacent cells.
    fn cell_index(&self, p: DVec3) -> u32 {
        let rel = (p - self.origin) * self.inverse_cell;
        let c = [0, 1, 2].map(|a| {
            let f = rel[a].floor();
            if f.is_nan() || f < 0.0 {
                0
            } else {
                (f as usize).min(self.dims[a] - 1)
            }
        });
        self.flat(c[0], c[1], c[2]) as u32
    }

    fn flat(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }

    fn cell_coords(&self, c: u32) -> [usize; 3] {
        let c = c as usize;
        [
            c % self.dims[0],
            (c / self.dims[0]) % self.dims[1],
            c / (self.dims[0] * self.dims[1]),
        ]
    }
}

/// Rebuild the neighbour list when the skin criterion (or a change of particle count) says so.
pub fn update_neighbours(mut arrays: ResMut<ParticleArrays>, domain: Res<Domain>, mut list: ResMut<NeighbourList>) {
    if list.needs_rebuild(&arrays.geometry) {
        list.rebuild(&mut arrays, &domain);
    }
}

/// Histories of touching contacts, for checkpoints: `(first, second, history)` of particle pairs
/// (`first < second`) and `(particle, wall, history)` of wall pairs, by query row, sorted.
/// Untouched pairs carry nothing.
pub type HistoryExport = (Vec<(u32, u32, ContactHistory)>, Vec<(u32, u8, WallHistory)>);

impl NeighbourList {
    /// The non-zero histories, numbered by query row (`order` maps array index to row).
    pub fn export_history(&self, order: &[u32]) -> HistoryExport {
        let mut pairs: Vec<_> = self
            .pairs
            .iter()
            .zip(&self.pair_history)
            .filter(|(_, h)| **h != ContactHistory::default())
            .map(|(p, h)| {
                let (a, b) = (order[p.first as usize], order[p.second as usize]);
                (a.min(b), a.max(b), oriented(*h, a < b))
            })
            .collect();
        pairs.sort_unstable_by_key(|&(a, b, _)| (a, b));
        let mut walls: Vec<_> = self
            .wall_pairs
            .iter()
            .zip(&self.wall_history)
            .filter(|(_, h)| **h != WallHistory::default())
            .map(|(p, h)| (order[p.particle as usize], p.wall, *h))
            .collect();
        walls.sort_unstable_by_key(|&(a, w, _)| (a, w));
        (pairs, walls)
    }

    /// Restore histories for `n` particles whose arrays are in query order; the next update
    /// rebuilds the list and carries them over to the pairs that are still listed. Entries must be
    /// sorted as [`Self::export_history`] writes them.
    pub fn restore_history(&mut self, n: usize, history: HistoryExport) {
        let (pairs, walls) = history;
        self.pairs = pairs.iter().map(|&(first, second, _)| ParticlePair { first, second }).collect();
        self.pair_history = pairs.iter().map(|&(_, _, h)| h).collect();
        self.first_offsets = group_offsets(&self.pairs, n, |p| p.first);
        self.wall_pairs = walls.iter().map(|&(particle, wall, _)| WallPair { particle, wall }).collect();
        self.wall_history = walls.iter().map(|&(_, _, h)| h).collect();
        self.wall_offsets = group_offsets(&self.wall_pairs, n, |p| p.particle);
        self.reference_position = vec![DVec3::ZERO; n];
        self.reference_axis = vec![DVec3::ZERO; n];
        self.reference_share = vec![0.5 * self.skin; n];
        self.builds = 0;
    }

    /// A list of `n` particles in query order still to be built, holding the histories
    /// `history` (by query row): what a decomposed bed's checkpoint holds, whose processes each
    /// built their own list. A run restored from it builds the list at its first step.
    pub fn unbuilt_state(n: usize, history: HistoryExport) -> NeighbourState {
        let (pairs, walls) = history;
        NeighbourState {
            order: (0..n as u32).collect(),
            pairs: pairs
                .into_iter()
                .map(|(first, second, h)| (ParticlePair { first, second }, h))
                .collect(),
            wall_pairs: walls
                .into_iter()
                .map(|(particle, wall, h)| (WallPair { particle, wall }, h))
                .collect(),
            reference_position: vec![DVec3::ZERO; n],
            reference_axis: vec![DVec3::ZERO; n],
            builds: 0,
        }
    }

    /// The list exactly as it stands, with the arrays' spatial order `order`, so that a run
    /// restored from it (see [`Self::restore_state`]) rebuilds at the same steps, lists the same
    /// pairs in the same order and so sums every contact force in the same order: bit for bit the
    /// same run.
    pub fn state(&self, order: &[u32]) -> NeighbourState {
        NeighbourState {
            order: order.to_vec(),
            pairs: self.pairs.iter().zip(&self.pair_history).map(|(p, h)| (*p, *h)).collect(),
            wall_pairs: self.wall_pairs.iter().zip(&self.wall_history).map(|(p, h)| (*p, *h)).collect(),
            reference_position: self.reference_position.clone(),
            reference_axis: self.reference_axis.clone(),
            builds: self.builds,
        }
    }

    /// Put back a list saved by [`Self::state`] and [`Self::shares`] for `n` particles, and the
    /// arrays' order with it. No shares (a list saved before they existed, which was built with
    /// one skin) are `skin / 2` each, the shares that list was built with. A state that cannot
    /// belong to `n` particles (an order that is not a permutation, pairs out of range or out of
    /// order, lengths that differ, shares that are negative or not finite) is refused with the
    /// reason and leaves both untouched.
    pub fn restore_state(&mut self, arrays: &mut ParticleArrays, n: usize, state: NeighbourState, shares: Vec<f64>) -> Result<(), String> {
        state.check(n)?;
        let shares = if shares.is_empty() { vec![0.5 * self.skin; n] } else { shares };
        if shares.len() != n {
            return Err(format!("its neighbour list holds {} skin shares for {n} particles", shares.len()));
        }
        if let Some(s) = shares.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(format!("its neighbour list holds a skin share of {s} m, not a finite distance ≥ 0"));
        }
        self.install(arrays, n, state, shares);
        Ok(())
    }

    /// Put back a list for `n` particles that is known to be sound (see [`Self::restore_state`]),
    /// its order (query rows, which a process of a decomposed bed holds only some of) with it.
    pub(crate) fn install(&mut self, arrays: &mut ParticleArrays, n: usize, state: NeighbourState, shares: Vec<f64>) {
        let (pairs, pair_history): (Vec<ParticlePair>, Vec<ContactHistory>) = state.pairs.into_iter().unzip();
        let (wall_pairs, wall_history): (Vec<WallPair>, Vec<WallHistory>) = state.wall_pairs.into_iter().unzip();
        self.pairs = pairs;
        self.pair_history = pair_history;
        self.first_offsets = group_offsets(&self.pairs, n, |p| p.first);
        (self.second_offsets, self.second_pairs) = group(&self.pairs, n, |p| p.second);
        self.wall_pairs = wall_pairs;
        self.wall_history = wall_history;
        self.wall_offsets = group_offsets(&self.wall_pairs, n, |p| p.particle);
        self.reference_position = state.reference_position;
        self.reference_axis = state.reference_axis;
        self.reference_share = shares;
        self.builds = state.builds;
        arrays.order = state.order;
        arrays.index_ranks();
    }
}

/// A saved [`NeighbourList`] (see [`NeighbourList::state`]): the arrays' order, the listed pairs
/// with their histories (array indices), the centres and axes of the last build and the build
/// count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NeighbourState {
    /// Query row of each array index ([`ParticleArrays::order`]).
    pub order: Vec<u32>,
    /// Listed particle pairs and their histories, sorted by pair.
    pub pairs: Vec<(ParticlePair, ContactHistory)>,
    /// Listed particle–wall pairs and their histories, sorted by pair.
    pub wall_pairs: Vec<(WallPair, WallHistory)>,
    /// Centres at the last build, per array index (m).
    pub reference_position: Vec<DVec3>,
    /// Axes at the last build, per array index.
    pub reference_axis: Vec<DVec3>,
    /// Builds so far.
    pub builds: u64,
}

impl NeighbourState {
    /// Why this state cannot be the list of `n` particles, if it cannot.
    fn check(&self, n: usize) -> Result<(), String> {
        let mut seen = vec![false; n];
        let permutation = self.order.len() == n
            && self.order.iter().all(|&row| {
                let fresh = (row as usize) < n && !seen[row as usize];
                if fresh {
                    seen[row as usize] = true;
                }
                fresh
            });
        if !permutation {
            return Err(format!("its particle order is not an order of {n} particles"));
        }
        if self.reference_position.len() != n || self.reference_axis.len() != n {
            return Err(format!("its neighbour list was built for another number of particles than {n}"));
        }
        if !self.reference_position.iter().chain(&self.reference_axis).all(|v| v.is_finite()) {
            return Err("its neighbour list holds positions or axes that are not finite".into());
        }
        let pairs_fit =
            self.pairs.iter().all(|(p, _)| p.first < p.second && (p.second as usize) < n) && self.pairs.windows(2).all(|w| w[0].0 < w[1].0);
        let walls_fit = self.wall_pairs.iter().all(|(p, _)| (p.particle as usize) < n && p.wall < 6)
            && self.wall_pairs.windows(2).all(|w| w[0].0 < w[1].0);
        if !(pairs_fit && walls_fit) {
            return Err("its neighbour list names particles or walls that do not exist".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rod(position: DVec3, axis: DVec3) -> ParticleGeometry {
        ParticleGeometry {
            position,
            axis: axis.normalize(),
            radius: 0.0015,
            half_shaft: 0.0045,
        }
    }

    fn arrays(geometry: Vec<ParticleGeometry>) -> ParticleArrays {
        let n = geometry.len();
        let mut a = ParticleArrays {
            motion: vec![ParticleMotion::default(); n],
            geometry,
            ..Default::default()
        };
        a.reset_order(n);
        a
    }

    fn domain() -> Domain {
        Domain {
            min: DVec3::ZERO,
            max: DVec3::splat(0.1),
        }
    }

    /// The list holds exactly the pairs whose axes come within R_i + R_j + s_i + s_j (checked
    /// against every pair), and exactly the walls within R + 2 s_i of an end, whatever the cell
    /// each particle falls in, with shares from skin/2 to their cap; each share is the rule's for
    /// the particle's own speed.
    #[test]
    fn lists_exactly_the_pairs_within_reach() {
        let mut geometry = Vec::new();
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..400 {
            let p = DVec3::new(next(), next(), next()) * 0.1;
            let u = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            geometry.push(rod(p, u));
        }
        let mut a = arrays(geometry);
        // Every fifth rod at rest, the others at up to 3 m/s, so that shares span skin/2 to
        // their cap.
        for m in a.motion.iter_mut().enumerate().filter(|(k, _)| k % 5 != 0).map(|(_, m)| m) {
            m.velocity = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 3.0;
            m.angular_velocity = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 300.0;
        }
        let (skin, dt) = (5e-4, 1e-5);
        let mut list = NeighbourList::new(skin, dt);
        list.rebuild(&mut a, &domain());
        let (g, m, shares) = (&a.geometry, &a.motion, list.shares());
        // Each share is the rule's, from the particle's own motion after the renumbering.
        for k in 0..g.len() {
            let speed = m[k].velocity.length() + m[k].angular_velocity.length() * g[k].half_shaft;
            assert_eq!(
                shares[k],
                (speed * (SHARE_HORIZON_STEPS * dt)).clamp(0.5 * skin, LARGEST_SHARE * skin)
            );
        }
        let spread = |f: fn(f64, f64) -> f64| shares.iter().copied().reduce(f).unwrap();
        assert!(
            spread(f64::min) == 0.5 * skin
                && spread(f64::max) == LARGEST_SHARE * skin
                && shares.iter().any(|&s| s > 0.5 * skin && s < LARGEST_SHARE * skin),
            "the shares do not span their range"
        );
        let mut expected = Vec::new();
        for i in 0..g.len() {
            for j in i + 1..g.len() {
                let cp =
                    crate::segment::closest_points(g[i].position, g[i].axis, g[i].half_shaft, g[j].position, g[j].axis, g[j].half_shaft);
                if cp.distance() < g[i].radius + g[j].radius + shares[i] + shares[j] {
                    expected.push(ParticlePair {
                        first: i as u32,
                        second: j as u32,
                    });
                }
            }
        }
        assert!(expected.len() > 50, "too few pairs to test: {}", expected.len());
        assert_eq!(list.pairs, expected);
        // Walls: either end-sphere centre within R + 2 s of the wall.
        let mut expected_walls = Vec::new();
        for (k, g) in g.iter().enumerate() {
            for (w, wall) in domain().walls().iter().enumerate() {
                let ends = [g.position - g.half_shaft * g.axis, g.position + g.half_shaft * g.axis];
                if ends.iter().any(|&e| wall.distance(e) < g.radius + 2.0 * shares[k]) {
                    expected_walls.push(WallPair {
                        particle: k as u32,
                        wall: w as u8,
                    });
                }
            }
        }
        assert!(expected_walls.len() > 10, "too few wall pairs to test: {}", expected_walls.len());
        assert_eq!(list.wall_pairs, expected_walls);
    }

    /// A history follows its physical pair through a rebuild that renumbers the particles.
    #[test]
    fn history_survives_rebuild_and_renumbering() {
        // Three rods in a row along x, each touching the next; the first sits last in the table.
        let mut a = arrays(vec![
            rod(DVec3::new(0.05, 0.05, 0.05), DVec3::Y),
            rod(DVec3::new(0.0529, 0.05, 0.05), DVec3::Y),
            rod(DVec3::new(0.0471, 0.05, 0.05), DVec3::Y),
        ]);
        let mut list = NeighbourList::new(5e-4, 1e-5);
        list.rebuild(&mut a, &domain());
        // Mark each pair's history with the query rows it joins, antisymmetrically: a history is
        // that of the first particle relative to the second, so swapping them flips its sign.
        let mark = |(a, b): (u32, u32)| {
            let d = a as f64 - b as f64;
            ContactHistory {
                tangential: DVec3::new(d, 2.0 * d, d * (1.0 + a.max(b) as f64)),
                rolling: DVec3::new(-d, 0.5 * d, 3.0 * d),
            }
        };
        for (p, h) in list.pairs.iter().zip(list.pair_history.iter_mut()) {
            *h = mark((a.order[p.first as usize], a.order[p.second as usize]));
        }
        assert_eq!(list.pairs.len(), 2);
        // Mirror the row in x so that the outer rods swap cells and the numbering changes.
        let order_before = a.order.clone();
        for g in a.geometry.iter_mut() {
            g.position.x = 0.1 - g.position.x;
        }
        list.rebuild(&mut a, &domain());
        assert_ne!(a.order, order_before, "the rebuild did not renumber");
        assert_eq!(list.pairs.len(), 2);
        for (p, h) in list.pairs.iter().zip(&list.pair_history) {
            assert_eq!(*h, mark((a.order[p.first as usize], a.order[p.second as usize])));
        }
    }

    /// A list saved by `state` and `shares` and restored into fresh arrays and a fresh list is the
    /// same list: the same pairs and histories in the same order, the same offsets, the same
    /// order and ranks, the same shares and build count, and the same rebuild decision for a
    /// move; a state or shares that do not fit the particle count are refused and change
    /// nothing.
    #[test]
    fn state_restores_the_list_exactly() {
        let mut a = arrays(vec![
            rod(DVec3::new(0.05, 0.05, 0.05), DVec3::Y),
            rod(DVec3::new(0.0529, 0.05, 0.05), DVec3::Y),
            rod(DVec3::new(0.0471, 0.05, 0.05), DVec3::Y),
            rod(DVec3::new(0.05, 0.05, 0.0012), DVec3::X),
        ]);
        let mut list = NeighbourList::new(5e-4, 1e-5);
        list.rebuild(&mut a, &domain());
        for (k, h) in list.pair_history.iter_mut().enumerate() {
            h.tangential = DVec3::new(k as f64 + 1.0, -2.0, 0.5);
        }
        list.wall_history[0][1].rolling = DVec3::new(0.0, 3.0, 0.0);
        let state = list.state(&a.order);
        let shares = vec![2e-4, 3e-4, 4e-4, 5e-4];
        list.reference_share = shares.clone();

        let mut b = arrays(a.geometry.clone());
        let mut restored = NeighbourList::new(5e-4, 1e-5);
        assert!(
            restored.restore_state(&mut b, 3, state.clone(), shares[..3].to_vec()).is_err(),
            "three particles cannot hold four"
        );
        for wrong in [
            shares[..3].to_vec(),
            vec![2e-4, -1e-4, 4e-4, 5e-4],
            vec![2e-4, f64::NAN, 4e-4, 5e-4],
        ] {
            let refused = restored.restore_state(&mut b, 4, state.clone(), wrong.clone());
            assert!(refused.unwrap_err().contains("skin share"), "{wrong:?}");
        }
        assert_eq!(restored.builds, 0);
        // A state without shares (from a format before them) was built with one skin.
        let mut one_skin = NeighbourList::new(5e-4, 1e-5);
        one_skin
            .restore_state(&mut arrays(a.geometry.clone()), 4, state.clone(), Vec::new())
            .unwrap();
        assert_eq!(one_skin.shares(), &[2.5e-4; 4]);
        restored.restore_state(&mut b, 4, state, shares.clone()).unwrap();
        assert_eq!(restored.shares(), &shares[..]);
        assert_eq!((&restored.pairs, &restored.pair_history), (&list.pairs, &list.pair_history));
        assert_eq!(
            (&restored.wall_pairs, &restored.wall_history),
            (&list.wall_pairs, &list.wall_history)
        );
        assert_eq!(
            (&restored.first_offsets, &restored.second_offsets),
            (&list.first_offsets, &list.second_offsets)
        );
        assert_eq!(
            (&restored.second_pairs, &restored.wall_offsets),
            (&list.second_pairs, &list.wall_offsets)
        );
        assert_eq!((&b.order, &b.rank, restored.builds), (&a.order, &a.rank, list.builds));
        for shift in [1e-4, 2.2e-4, 3e-4, 4.5e-4, 6e-4] {
            let moved: Vec<ParticleGeometry> = a
                .geometry
                .iter()
                .map(|g| ParticleGeometry {
                    position: g.position + DVec3::new(shift, 0.0, 0.0),
                    ..*g
                })
                .collect();
            assert_eq!(restored.needs_rebuild(&moved), list.needs_rebuild(&moved), "shift {shift}");
        }
    }

    /// Every pair in contact is listed as long as each particle has moved less than its own share.
    /// 300 rods, a fifth at rest and the others at up to 3 m/s, so that shares differ: the
    /// unlisted pairs closest to their listing reach `R_i + R_j + s_i + s_j` are driven straight
    /// at each other, each rod by 0.98 of its share (the sharpest case of the bound), the rest
    /// turned so that an end moves by that much; then every pair is checked. A move of 1.02 of the
    /// share of any one particle calls for a rebuild.
    #[test]
    fn no_contact_is_missed_while_each_particle_stays_within_its_share() {
        let mut seed = 777u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut geometry = Vec::new();
        for _ in 0..300 {
            let p = DVec3::new(next(), next(), next()) * 0.05 + 0.025;
            geometry.push(rod(p, DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5)));
        }
        let mut a = arrays(geometry);
        for m in a.motion.iter_mut().enumerate().filter(|(k, _)| k % 5 != 0).map(|(_, m)| m) {
            m.velocity = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 3.0;
        }
        let mut list = NeighbourList::new(5e-4, 1e-5);
        list.rebuild(&mut a, &domain());
        let built = a.geometry.clone();
        let shares = list.shares().to_vec();
        let closest = |g: &[ParticleGeometry], i: usize, j: usize| {
            crate::segment::closest_points(g[i].position, g[i].axis, g[i].half_shaft, g[j].position, g[j].axis, g[j].half_shaft)
        };
        // Unlisted pairs by how far outside their reach they are, closest first.
        let mut unlisted = Vec::new();
        for i in 0..built.len() {
            for j in i + 1..built.len() {
                let pair = ParticlePair {
                    first: i as u32,
                    second: j as u32,
                };
                if list.pairs.binary_search(&pair).is_err() {
                    let outside = closest(&built, i, j).distance() - built[i].radius - built[j].radius - shares[i] - shares[j];
                    unlisted.push((outside, i, j));
                }
            }
        }
        unlisted.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut moved = built.clone();
        let mut done = vec![false; built.len()];
        let mut driven = 0;
        for &(outside, i, j) in &unlisted {
            if outside < 0.05 * (shares[i] + shares[j]) && !done[i] && !done[j] {
                let toward = closest(&built, i, j).separation.normalize();
                moved[i].position += 0.98 * shares[i] * toward;
                moved[j].position -= 0.98 * shares[j] * toward;
                done[i] = true;
                done[j] = true;
                driven += 1;
            }
        }
        for (k, g) in moved.iter_mut().enumerate().filter(|(k, _)| !done[*k]) {
            // An end moves by 2 h sin(θ/2) in a turn by θ.
            let theta = 2.0 * (0.98 * shares[k] / (2.0 * g.half_shaft)).asin();
            g.axis = glam::DQuat::from_axis_angle(g.axis.any_orthonormal_vector(), theta) * g.axis;
        }
        assert!(driven >= 10, "too few pairs near their reach to test: {driven}");
        assert!(!list.needs_rebuild(&moved), "moves within every share called for a rebuild");
        let mut closer = 0;
        for i in 0..moved.len() {
            for j in i + 1..moved.len() {
                let gap = closest(&moved, i, j).distance() - moved[i].radius - moved[j].radius;
                closer += (gap < 0.1 * (shares[i] + shares[j])) as usize;
                if gap < 0.0 {
                    let pair = ParticlePair {
                        first: i as u32,
                        second: j as u32,
                    };
                    assert!(list.pairs.binary_search(&pair).is_ok(), "the touching pair {pair:?} is not listed");
                }
            }
        }
        assert!(closer > 0, "no unlisted pair came near contact: the test is not sharp");
        for k in [0, 150, 299] {
            let mut over = built.clone();
            over[k].position.x += 1.02 * shares[k];
            assert!(list.needs_rebuild(&over), "a move past the share of particle {k} kept the list");
        }
    }

    /// The rebuild criterion: a translation below skin/2 keeps the list; a rotation that sweeps a
    /// rod's end by more than skin/2 while its centre stays put triggers a rebuild.
    #[test]
    fn rebuild_criterion_counts_rotation() {
        let skin = 5e-4;
        let mut a = arrays(vec![rod(DVec3::splat(0.05), DVec3::X), rod(DVec3::splat(0.02), DVec3::Z)]);
        let mut list = NeighbourList::new(skin, 1e-5);
        list.rebuild(&mut a, &domain());
        a.geometry[0].position.x += 0.49 * 0.5 * skin;
        assert!(!list.needs_rebuild(&a.geometry));
        // End displacement of a rotation by θ: 2 h sin(θ/2) ≈ h θ; pick θ so it is 0.3 skin.
        let theta = 0.3 * skin / 0.0045;
        a.geometry[0].position.x -= 0.49 * 0.5 * skin;
        a.geometry[0].axis = DVec3::new(theta.cos(), theta.sin(), 0.0);
        assert!(list.needs_rebuild(&a.geometry));
    }
}
