//! Mapping of particle volume onto the gas grid and the void fraction (SPEC §4; Mema et al. 2019,
//! section 3).
//!
//! Each particle carries `n_sp` evenly spaced satellite points filling its volume, each worth
//! `V/n_sp`; a point adds its share to the cell it falls in, so the solid volume of cell `c` is
//!
//! ```text
//! V_s(c) = Σ_p Σ_{k : r_p + q_p s_k q_p* ∈ c} V_p / n_sp
//! ```
//!
//! and its void fraction is `ε_f(c) = max(1 − V_s(c) / V_cell, ε_min)` with `ε_min` the scenario's
//! floor (default 0.3). A particle's shares sum to its volume `V` (see
//! [`SatellitePoints::map_particle`] for how this is kept exact), and points that fall outside the
//! grid are given to the nearest cell (each index clamped to the grid), so no volume is lost.
//! The cheaper [`CentreCell`] method gives all of `V` to the cell holding the centre.
//!
//! [`SolidVolumeMapper::map_bed`] maps a whole bed in parallel; the result does not depend on the
//! thread count because each particle's shares are computed on their own and then added to the
//! cells exactly ([`crate::exact_sum`]), which makes the sums independent of their order.

use crate::components::{Pose, axis_of};
use crate::exact_sum::{ExactCells, largest_magnitude, shared_fixed_point};
use crate::fluid_grid::{FluidGrid, clamped_index};
use crate::process_group::ProcessGroup;
use crate::shape::Shape;
use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// Default number of satellite points per particle.
///
/// For the paper particle (R = 1.5 mm, L = 12 mm) 100 points give a spacing of about 0.9 mm
/// (`(V/100)^(1/3)`): 13 discs along the axis of 8 or 9 points each, so the width is resolved by
/// about three points. A cell face cutting the rod at a random place and orientation then gets
/// the split of volume between its two cells right to 0.8 % of `V` on average and 3 % at worst
/// (`tests/void_fraction.rs`; the error falls like `n^(-2/3)`, so 400 points would give 0.3 %),
/// small beside the 15 mm cells' own coarseness, while a rod that crosses a face costs about a
/// hundred point rotations.
pub const DEFAULT_SATELLITE_POINTS: usize = 100;

/// Default floor `ε_min` of the void fraction (SPEC §4).
pub const DEFAULT_VOID_FLOOR: f64 = 0.3;

/// How particle volume is mapped onto the gas grid (scenario key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum VoidFractionMethod {
    /// `points` satellite points per particle, each worth `V/points`, each added to the cell it
    /// falls in (Mema et al. 2019, section 3). See [`SatellitePoints`].
    SatellitePoints {
        /// Number of satellite points `n_sp` per particle (at least 1).
        points: usize,
    },
    /// All of a particle's volume to the cell holding its centre. See [`CentreCell`].
    CentreCell,
}

impl Default for VoidFractionMethod {
    /// Satellite points, [`DEFAULT_SATELLITE_POINTS`] per particle.
    fn default() -> Self {
        Self::SatellitePoints {
            points: DEFAULT_SATELLITE_POINTS,
        }
    }
}

/// Part of one particle's volume that lies in one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellShare {
    /// Flat index of the cell ([`FluidGrid::flat`]).
    pub cell: usize,
    /// Solid volume given to the cell (m³).
    pub volume: f64,
}

/// Flat index of the cell holding the point at relative coordinates `rel`, clamped to the grid.
#[inline]
fn clamped_cell(grid: &FluidGrid, rel: DVec3) -> usize {
    grid.nearest_cell_in_cell_units(rel)
}

/// Position of `p` in cell units, `(p − origin) / spacing`, as [`FluidGrid::cell_of`] computes it.
#[inline]
fn relative(grid: &FluidGrid, p: DVec3) -> DVec3 {
    (p - grid.origin) / grid.spacing
}

/// Satellite points of one spherocylinder shape: `n` points filling the body, in the body frame
/// (axis = body z, centre at the origin), each worth `V/n`.
///
/// # Construction
///
/// The body is parametrised by `(s, a, φ)`: `s ∈ [0, 1]` the fraction of the volume below height
/// `z` along the axis, `a = r²/ρ(z)² ∈ [0, 1]` the fraction of the cross-section (a disc of radius
/// `ρ(z)`: `R` on the shaft, `√(R² − (|z| − l/2)²)` in the caps) inside radius `r`, and the angle
/// `φ`. In these coordinates the volume element is uniform, `dV = V ds da dφ / 2π`, so any
/// partition of the unit box `(s, a, φ/2π)` into `n` boxes of equal size is a partition of the body
/// into `n` pieces of equal volume `V/n`; each point sits at the middle (in `s`, `a`, `φ`) of its
/// piece. The partition is:
///
/// - along the axis, about `L/Δ` slabs, `Δ = (V/n)^(1/3)` the mean spacing, first laid out with
///   equal thickness; slab `j` is given `m_j` points by rounding the cumulative volume fractions
///   of those thicknesses (`C_j = round(n F(z_j))`, `m_j = C_{j+1} − C_j`, so `Σ m_j = n`), and
///   its bounds are then moved to the exact volume fractions `C_j / n`, so that every slab holds
///   exactly `m_j V/n`. The slab count is made odd when `n` is odd, and the counts are mirrored
///   about the centre, so the layout is symmetric under `z → −z`;
/// - each slab's `m_j` points lie on the disc at its volume-median height, in rings of equal
///   area per point: about `√(m_j/π)` rings (so a piece is as wide as it is long), the innermost
///   one a ring of at least 3 pie slices and the others with point counts in proportion to
///   their area; alternate rings and slabs are turned by half a slice. A slab of one point puts
///   it on the axis.
///
/// Every point is strictly inside the body. The centroid of the points is the centre (to
/// rounding) by the symmetry of each ring and of the slab layout; the radial second moment is
/// exact on the shaft (`a` is sampled at the middle of each ring, and `Σ cos²φ = k/2` over a ring
/// of `k ≥ 3` equally spaced points), while the axial one is low by at most `t²/12` per slab of
/// thickness `t`, the midpoint rule's error.
#[derive(Clone, Debug, PartialEq)]
pub struct SatellitePoints {
    shape: Shape,
    volume: f64,
    weight: f64,
    points: Vec<DVec3>,
    /// The x, y and z coordinates of the points, each in one array (what the counting loop
    /// reads, several points at a time).
    columns: [Vec<f64>; 3],
}

impl SatellitePoints {
    /// The satellite points of `shape` (`R > 0`), `requested` of them (at least 1; exactly
    /// `max(requested, 1)` are made), each of weight `V / n`.
    pub fn new(shape: Shape, requested: usize) -> Self {
        assert!(
            shape.radius > 0.0 && shape.shaft >= 0.0,
            "satellite points need R > 0 and l ≥ 0, got {shape:?}"
        );
        let n = requested.max(1);
        let volume = shape.volume();
        let profile = Profile::new(shape);
        let spacing = (volume / n as f64).cbrt();
        let length = shape.length();
        let mut slabs = ((length / spacing).round() as usize).max(1);
        if !n.is_multiple_of(2) && slabs.is_multiple_of(2) {
            slabs += 1;
        }
        // Cumulative point counts at the slab bounds, mirrored so that C_k + C_{slabs−k} = n.
        let mut cumulative = vec![0usize; slabs + 1];
        for k in 0..=slabs {
            cumulative[k] = if 2 * k < slabs {
                let z = -0.5 * length + k as f64 * length / slabs as f64;
                (n as f64 * profile.volume_below(z) / volume).round() as usize
            } else if 2 * k == slabs {
                n / 2
            } else {
                n - cumulative[slabs - k]
            };
        }
        let mut points = Vec::with_capacity(n);
        for j in 0..slabs {
            let m = cumulative[j + 1] - cumulative[j];
            if m == 0 {
                continue;
            }
            let z = profile.height_at_fraction(cumulative[j] + cumulative[j + 1], 2 * n);
            let rho = profile.disc_radius(z);
            if m == 1 {
                points.push(DVec3::new(0.0, 0.0, z));
                continue;
            }
            let rings = ring_counts(m);
            let mut inside = 0;
            for (k, &count) in rings.iter().enumerate() {
                let a = (2 * inside + count) as f64 / (2 * m) as f64;
                inside += count;
                let r = rho * a.sqrt();
                let turn = 0.5 * ((k + j) % 2) as f64;
                for i in 0..count {
                    let phi = TAU * (i as f64 + 0.5 + turn) / count as f64;
                    points.push(DVec3::new(r * phi.cos(), r * phi.sin(), z));
                }
            }
        }
        debug_assert_eq!(points.len(), n);
        Self {
            shape,
            volume,
            weight: volume / n as f64,
            columns: [0, 1, 2].map(|a| points.iter().map(|p| p[a]).collect()),
            points,
        }
    }

    /// The shape the points fill.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The points, body frame (m).
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// Nominal weight of each point, `V / n` (m³).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Append to `out` the shares of the particle at `position` with orientation `orientation`
    /// (body → lab): point `s_k` lies at `position + orientation · s_k` and is added to the cell
    /// holding it, clamped to the grid.
    ///
    /// Each cell touched gets one share, `count · V/n`, except the one with the most points, which
    /// gets `V` minus the others (added in the order they are listed), so the shares sum to `V`
    /// to within one rounding. When the particle's bounding box lies in one cell (the common case
    /// for cells larger than the rod) the points are skipped and all of `V` goes there, which is
    /// what the points would give. Cost: a bounding-box test, plus for a particle that crosses a
    /// face one coordinate and one comparison per point and crossed plane (6 flops each), then a
    /// few bit operations per 64 points (`count_by_planes`); `benches/void_fraction.rs`
    /// measures about 0.25 µs per particle on one thread at `n = 100` (2026-12-23, a 2-core
    /// AMD EPYC VM), where 83 % of randomly placed paper rods cross a face of the paper's 15 mm
    /// cells.
    #[inline(always)]
    pub fn map_particle(&self, grid: &FluidGrid, position: DVec3, orientation: DQuat, out: &mut Vec<CellShare>) {
        let rel = relative(grid, position);
        let half_extent = (self.shape.half_shaft() * axis_of(orientation).abs() + self.shape.radius) / grid.spacing;
        let (lo, hi) = (rel - half_extent, rel + half_extent);
        let single = (0..3).all(|a| clamped_index(lo[a], grid.dims[a]) == clamped_index(hi[a], grid.dims[a]));
        if single {
            out.push(CellShare {
                cell: clamped_cell(grid, rel),
                volume: self.volume,
            });
            return;
        }
        // Body frame → cell units: p_rel = rel + diag(1/spacing) M s_k.
        let inverse = grid.spacing.recip();
        let m = DMat3::from_quat(orientation);
        let m = DMat3::from_cols(m.x_axis * inverse, m.y_axis * inverse, m.z_axis * inverse);
        let start = out.len();
        let first = [0, 1, 2].map(|a| clamped_index(lo[a], grid.dims[a]));
        let last = [0, 1, 2].map(|a| clamped_index(hi[a], grid.dims[a]));
        if (0..3).all(|a| last[a] - first[a] <= 1) {
            self.count_by_planes(grid, rel, &m, first, last, out);
        } else {
            self.count_by_lookup(grid, rel, &m, out);
        }
        let shares = &mut out[start..];
        let largest = (0..shares.len()).fold(0, |best, k| if shares[k].volume > shares[best].volume { k } else { best });
        let mut others = 0.0;
        for (k, share) in shares.iter_mut().enumerate() {
            if k != largest {
                share.volume *= self.weight;
                others += share.volume;
            }
        }
        shares[largest].volume = self.volume - others;
    }

    /// Count the points per cell when the bounding box spans at most two cells along each axis
    /// (always so for cells at least as large as the particle): a point's cell then differs from
    /// the first cell `first` only by which side of the one plane `first[a] + 1` it lies on along
    /// each crossed axis `a`, so one coordinate and one comparison per crossed axis place it. The
    /// coordinates are computed as [`Self::count_by_lookup`] computes them and `x ≥ first + 1` is
    /// exactly `floor(x) ≥ first + 1`, so both give the same counts, listed in the same order
    /// (that of each cell's first point).
    #[inline(always)]
    fn count_by_planes(&self, grid: &FluidGrid, rel: DVec3, m: &DMat3, first: [usize; 3], last: [usize; 3], out: &mut Vec<CellShare>) {
        let planes = [0, 1, 2].map(|a| (first[a] + 1) as f64);
        let mut counts = [0u32; 8];
        let mut first_point = [usize::MAX; 8];
        let n = self.points.len();
        // A block of up to 64 points at a time: along each crossed axis, one bit per point for
        // the side of the plane it lies on (the loop has no branch, so the compiler runs it on
        // several points per instruction); a corner's points are then the AND of its sides'
        // bits, counted by `count_ones` and the first found by `trailing_zeros`.
        for start in (0..n).step_by(POINT_BLOCK) {
            let len = (n - start).min(POINT_BLOCK);
            let [xs, ys, zs] = [0, 1, 2].map(|c| &self.columns[c][start..start + len]);
            let block = if len == POINT_BLOCK { u64::MAX } else { (1u64 << len) - 1 };
            let mut above = [0u64; 3];
            for a in (0..3).filter(|&a| last[a] > first[a]) {
                let (mx, my, mz, r, plane) = (m.x_axis[a], m.y_axis[a], m.z_axis[a], rel[a], planes[a]);
                above[a] = xs.iter().zip(ys).zip(zs).enumerate().fold(0u64, |bits, (k, ((&x, &y), &z))| {
                    let coordinate = r + (mx * x + my * y + mz * z);
                    bits | (u64::from(coordinate >= plane) << k)
                });
            }
            // Along an axis not crossed every point lies below the plane (its bits stay 0), so
            // the corners above it get no points.
            for c in 0..8usize {
                let points = (0..3).fold(block, |points, a| points & if (c >> a) & 1 == 1 { above[a] } else { !above[a] });
                if points != 0 {
                    if counts[c] == 0 {
                        first_point[c] = start + points.trailing_zeros() as usize;
                    }
                    counts[c] += points.count_ones();
                }
            }
        }
        let mut corners = [0usize; 8];
        let mut touched = 0;
        for (c, &count) in counts.iter().enumerate() {
            if count > 0 {
                corners[touched] = c;
                touched += 1;
            }
        }
        let corners = &mut corners[..touched];
        corners.sort_unstable_by_key(|&c| first_point[c]);
        for &c in corners.iter() {
            let cell = grid.flat(first[0] + (c & 1), first[1] + ((c >> 1) & 1), first[2] + ((c >> 2) & 1));
            // Counted in the volume slot; integers are exact in f64.
            out.push(CellShare {
                cell,
                volume: counts[c] as f64,
            });
        }
    }

    /// Count the points per cell by looking up each point's cell, listing the cells in the order
    /// of their first point: the general case, for a particle spanning more than two cells along
    /// an axis.
    fn count_by_lookup(&self, grid: &FluidGrid, rel: DVec3, m: &DMat3, out: &mut Vec<CellShare>) {
        let start = out.len();
        let mut last = start;
        for &s in &self.points {
            let cell = clamped_cell(grid, rel + *m * s);
            if out.get(last).is_none_or(|share| share.cell != cell) {
                last = match out[start..].iter().position(|share| share.cell == cell) {
                    Some(k) => start + k,
                    None => {
                        out.push(CellShare { cell, volume: 0.0 });
                        out.len() - 1
                    }
                };
            }
            // Counted in the volume slot; integers are exact in f64.
            out[last].volume += 1.0;
        }
    }
}

/// The cheaper mapping: all of a particle's volume `V` to the cell holding its centre (clamped to
/// the grid, so none is lost). Cost: one cell look-up per particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentreCell {
    shape: Shape,
    volume: f64,
}

impl CentreCell {
    /// The centre-cell mapping of `shape`.
    pub fn new(shape: Shape) -> Self {
        Self {
            shape,
            volume: shape.volume(),
        }
    }

    /// The shape mapped.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Append to `out` the one share `(cell of position, V)`.
    pub fn map_particle(&self, grid: &FluidGrid, position: DVec3, out: &mut Vec<CellShare>) {
        out.push(CellShare {
            cell: clamped_cell(grid, relative(grid, position)),
            volume: self.volume,
        });
    }
}

/// The mapping of one shape by one [`VoidFractionMethod`].
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeMapping {
    /// See [`SatellitePoints`].
    SatellitePoints(SatellitePoints),
    /// See [`CentreCell`].
    CentreCell(CentreCell),
}

impl ShapeMapping {
    /// The mapping of `shape` by `method` (satellite points are built here, once).
    pub fn new(method: VoidFractionMethod, shape: Shape) -> Self {
        match method {
            VoidFractionMethod::SatellitePoints { points } => Self::SatellitePoints(SatellitePoints::new(shape, points)),
            VoidFractionMethod::CentreCell => Self::CentreCell(CentreCell::new(shape)),
        }
    }

    /// Append the shares of a particle at `pose` to `out`; they sum to `V`.
    #[inline(always)]
    pub fn map_particle(&self, grid: &FluidGrid, pose: &Pose, out: &mut Vec<CellShare>) {
        match self {
            Self::SatellitePoints(points) => points.map_particle(grid, pose.position, pose.orientation, out),
            Self::CentreCell(centre) => centre.map_particle(grid, pose.position, out),
        }
    }
}

/// Satellite points placed per block of [`SatellitePoints::map_particle`]'s counting loop: one
/// bit each in a `u64`.
const POINT_BLOCK: usize = 64;

/// Particles per parallel task of [`SolidVolumeMapper::map_bed`].
const CHUNK: usize = 256;

/// Maps whole beds: keeps one [`ShapeMapping`] per distinct shape met (built on first sight) and
/// the scratch buffers, so that repeated calls do not allocate.
#[derive(Clone, Debug, Default)]
pub struct SolidVolumeMapper {
    method: VoidFractionMethod,
    mappings: Vec<ShapeMapping>,
    index: HashMap<(u64, u64), u32>,
    kinds: Vec<u32>,
    buffers: Vec<Vec<CellShare>>,
}

impl SolidVolumeMapper {
    /// A mapper using `method` for every shape.
    pub fn new(method: VoidFractionMethod) -> Self {
        Self { method, ..Self::default() }
    }

    /// The method used.
    pub fn method(&self) -> VoidFractionMethod {
        self.method
    }

    /// Fill `solid` (resized to the grid's cell count) with the solid volume `V_s(c)` (m³) of every
    /// cell, particle `i` having pose `poses[i]` and shape `shapes[i]`.
    ///
    /// Each particle's shares are computed in parallel (rayon, [`ShapeMapping::map_particle`]),
    /// then added to the cells exactly ([`crate::exact_sum`], one fixed-point addition per share,
    /// on every thread): every cell's sum is the same bits in any order, so the result is
    /// bit-identical for any number of threads. The total over all cells equals the particles'
    /// total volume to rounding.
    pub fn map_bed(&mut self, grid: &FluidGrid, poses: &[Pose], shapes: &[Shape], solid: &mut Vec<f64>) {
        self.map_part(grid, poses, shapes, &|_| true, None, solid);
    }

    /// [`Self::map_bed`] for the particles `mapped(i)` of the bed, and every process's share of
    /// it: the solid volume of each cell is summed exactly over the mapped particles
    /// ([`crate::exact_sum`]) and then over the processes of `group`, so that it is the same bits
    /// whichever process maps which particle, and in whichever order.
    pub fn map_part(
        &mut self,
        grid: &FluidGrid,
        poses: &[Pose],
        shapes: &[Shape],
        mapped: &(dyn Fn(usize) -> bool + Sync),
        group: Option<&dyn ProcessGroup>,
        solid: &mut Vec<f64>,
    ) {
        assert_eq!(poses.len(), shapes.len(), "one shape per pose");
        crate::serial_time::on_one_thread(|| {
            self.kinds.clear();
            let mut previous: Option<(Shape, u32)> = None;
            for &shape in shapes {
                let kind = match previous {
                    Some((s, kind)) if s == shape => kind,
                    _ => {
                        let key = (shape.radius.to_bits(), shape.shaft.to_bits());
                        let kind = match self.index.get(&key) {
                            Some(&kind) => kind,
                            None => {
                                self.mappings.push(ShapeMapping::new(self.method, shape));
                                let kind = (self.mappings.len() - 1) as u32;
                                self.index.insert(key, kind);
                                kind
                            }
                        };
                        previous = Some((shape, kind));
                        kind
                    }
                };
                self.kinds.push(kind);
            }
        });
        let chunks = poses.len().div_ceil(CHUNK);
        if self.buffers.len() < chunks {
            self.buffers.resize_with(chunks, Vec::new);
        }
        let mappings = &self.mappings;
        let (count, largest) = poses
            .par_chunks(CHUNK)
            .zip(self.kinds.par_chunks(CHUNK))
            .zip(self.buffers[..chunks].par_iter_mut())
            .enumerate()
            .map(|(chunk, ((poses, kinds), buffer))| {
                buffer.clear();
                let run = ParticleRun {
                    mappings,
                    grid,
                    poses,
                    kinds,
                    mapped: &|i| mapped(chunk * CHUNK + i),
                };
                map_chunk(&run, buffer);
                (buffer.len() as u64, largest_magnitude(buffer.iter().map(|share| share.volume)))
            })
            .reduce(|| (0, 0.0), |(n, x), (m, y)| (n + m, x.max(y)));
        let point = shared_fixed_point(count, largest, group);
        let mut sums = ExactCells::of_items(grid.cell_count(), [point], &self.buffers[..chunks], 4096 / CHUNK, |sums, buffer| {
            for share in buffer {
                sums.add(share.cell, [share.volume]);
            }
        });
        sums.gather(group);
        solid.clear();
        solid.extend((0..grid.cell_count()).map(|c| sums.value(c, 0)));
    }
}

/// A run of particles to map: their poses, the index of each one's mapping among `mappings`, and
/// which of them to map (`mapped(i)` for the run's `i`-th).
struct ParticleRun<'a> {
    mappings: &'a [ShapeMapping],
    grid: &'a FluidGrid,
    poses: &'a [Pose],
    kinds: &'a [u32],
    mapped: &'a dyn Fn(usize) -> bool,
}

/// Append the shares of the particles of `run` to `buffer`, with AVX2 where the processor has it
/// (the same shares either way: the loops do the same operations, more at a time).
fn map_chunk(run: &ParticleRun, buffer: &mut Vec<CellShare>) {
    #[inline(always)]
    fn map(run: &ParticleRun, buffer: &mut Vec<CellShare>) {
        for (i, (pose, &kind)) in run.poses.iter().zip(run.kinds).enumerate() {
            if (run.mapped)(i) {
                run.mappings[kind as usize].map_particle(run.grid, pose, buffer);
            }
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn map_avx2(run: &ParticleRun, buffer: &mut Vec<CellShare>) {
        map(run, buffer);
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        unsafe { map_avx2(run, buffer) };
        return;
    }
    map(run, buffer);
}

/// Fill `void` (resized like `solid`) with the void fraction of every cell,
/// `ε_f = max(1 − V_s / V_cell, void_floor)` (SPEC §4; default floor [`DEFAULT_VOID_FLOOR`]).
pub fn void_fraction(grid: &FluidGrid, solid: &[f64], void_floor: f64, void: &mut Vec<f64>) {
    let cell_volume = grid.cell_volume();
    void.clear();
    void.extend(solid.iter().map(|&s| (1.0 - s / cell_volume).max(void_floor)));
}

/// Point counts of the rings of a disc of `m ≥ 2` equal-area points, innermost first: about
/// `√(m/π)` rings, so that each piece is about as wide as it is long; the innermost holds at least
/// 3 (unless `m = 2`) and the others share the rest in proportion to their area, `2k − 1` for ring
/// `k` of equal-width rings, by rounding cumulative sums.
fn ring_counts(m: usize) -> Vec<usize> {
    let rings = ((m as f64 / PI).sqrt().round() as usize).max(1);
    if rings == 1 {
        return vec![m];
    }
    let first = ((m as f64 / (rings * rings) as f64).round() as usize).max(3);
    let rest = m - first;
    let mut counts = vec![first];
    let mut previous = 0;
    for k in 2..=rings {
        let cumulative = (rest as f64 * (k * k - 1) as f64 / (rings * rings - 1) as f64).round() as usize;
        counts.push(cumulative - previous);
        previous = cumulative;
    }
    counts
}

/// The cross-section profile of a spherocylinder along its axis.
struct Profile {
    radius: f64,
    half_shaft: f64,
    cap: f64,
}

impl Profile {
    fn new(shape: Shape) -> Self {
        let radius = shape.radius;
        Self {
            radius,
            half_shaft: shape.half_shaft(),
            cap: 2.0 / 3.0 * PI * radius * radius * radius,
        }
    }

    /// Volume of the part below height `z ≤ 0`.
    fn volume_below(&self, z: f64) -> f64 {
        let (r, h) = (self.radius, self.half_shaft);
        if z <= -h {
            let t = (z + h + r).clamp(0.0, r);
            PI * t * t * (r - t / 3.0)
        } else {
            self.cap + PI * r * r * (z + h)
        }
    }

    /// Height `z ≤ 0` below which the volume is `v ≤ V/2`.
    fn height_below(&self, v: f64) -> f64 {
        let (r, h) = (self.radius, self.half_shaft);
        if v >= self.cap {
            return (v - self.cap) / (PI * r * r) - h;
        }
        // In the lower cap, π t² (R − t/3) = v for the height t above the tip; the left side rises
        // on [0, R], so bisect to the last representable step.
        let (mut lo, mut hi) = (0.0, r);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if PI * mid * mid * (r - mid / 3.0) < v {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi) - h - r
    }

    /// Height below which the fraction `p/q` of the volume lies; exactly antisymmetric,
    /// `z(q − p, q) = −z(p, q)`.
    fn height_at_fraction(&self, p: usize, q: usize) -> f64 {
        let volume = 2.0 * (self.cap + PI * self.radius * self.radius * self.half_shaft);
        if 2 * p == q {
            0.0
        } else if 2 * p < q {
            self.height_below(volume * p as f64 / q as f64)
        } else {
            -self.height_below(volume * (q - p) as f64 / q as f64)
        }
    }

    /// Radius `ρ(z)` of the cross-section at height `z`.
    fn disc_radius(&self, z: f64) -> f64 {
        let beyond = (z.abs() - self.half_shaft).max(0.0);
        (self.radius * self.radius - beyond * beyond).max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plane comparisons give exactly the counts, in the same order, that looking up every
    /// point's cell gives: 10 000 random poses each of the paper rod and of a sphere of its volume
    /// around the cell corners of a 15 mm grid (where every particle crosses planes), with the
    /// default 100 points (a full block of [`POINT_BLOCK`] and a part one), 40 (one part block)
    /// and 300 (several, the last partly filled), compared share by share, bit for bit.
    #[test]
    fn plane_counts_equal_cell_lookups() {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.015),
            dims: [4, 4, 4],
        };
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let shapes = [
            Shape::from_length_and_diameter(0.012, 0.003),
            Shape::from_length_and_diameter(0.0053, 0.0053),
        ];
        for (shape, count) in shapes
            .into_iter()
            .flat_map(|shape| [(shape, DEFAULT_SATELLITE_POINTS), (shape, 40), (shape, 300)])
        {
            let points = SatellitePoints::new(shape, count);
            for _ in 0..10_000 {
                let position = DVec3::splat(0.03) + 0.012 * DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
                let orientation = DQuat::from_axis_angle(DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize(), 6.3 * next());
                let rel = relative(&grid, position);
                let half_extent = (shape.half_shaft() * axis_of(orientation).abs() + shape.radius) / grid.spacing;
                let first = [0, 1, 2].map(|a| clamped_index(rel[a] - half_extent[a], 4));
                let last = [0, 1, 2].map(|a| clamped_index(rel[a] + half_extent[a], 4));
                let m = DMat3::from_quat(orientation);
                let m = DMat3::from_cols(m.x_axis / 0.015, m.y_axis / 0.015, m.z_axis / 0.015);
                let (mut by_planes, mut by_lookup) = (Vec::new(), Vec::new());
                points.count_by_planes(&grid, rel, &m, first, last, &mut by_planes);
                points.count_by_lookup(&grid, rel, &m, &mut by_lookup);
                assert_eq!(by_planes, by_lookup, "at {position}, {orientation}");
            }
        }
    }

    /// Every ring of every disc layout used holds at least 3 points (so the ring's transverse
    /// second moment is exact) and the counts add up; checked for all m up to 5000.
    #[test]
    fn ring_counts_are_balanced() {
        assert_eq!(ring_counts(2), vec![2]);
        for m in 3..5000 {
            let counts = ring_counts(m);
            assert_eq!(counts.iter().sum::<usize>(), m, "m = {m}");
            assert!(counts.iter().all(|&c| c >= 3), "m = {m}: {counts:?}");
        }
    }

    /// The cap inversion against the forward formula: `volume_below(height_below(v)) = v` to
    /// 1e-14 relative (bisection ends at one ulp in t).
    #[test]
    fn profile_inverts() {
        let p = Profile::new(Shape::from_length_and_diameter(0.012, 0.003));
        let half = p.volume_below(0.0);
        for k in 1..100 {
            let v = half * k as f64 / 100.0;
            let z = p.height_below(v);
            assert!((p.volume_below(z) - v).abs() <= 1e-14 * half, "k = {k}");
        }
    }

    /// The clamped index agrees with `FluidGrid::cell_of` inside the grid and gives the nearest
    /// cell outside it.
    #[test]
    fn clamping_matches_cell_of() {
        let grid = FluidGrid {
            origin: DVec3::new(-0.1, 0.0, 0.2),
            spacing: DVec3::new(0.015, 0.01, 0.02),
            dims: [4, 3, 5],
        };
        for i in 0..50 {
            for j in 0..40 {
                let p = grid.origin + DVec3::new(-0.02 + i as f64 * 0.0017, -0.015 + j as f64 * 0.0013, 0.05);
                let clamped = clamped_cell(&grid, relative(&grid, p));
                match grid.cell_of(p) {
                    Some(c) => assert_eq!(clamped, c),
                    None => {
                        let q = p.clamp(grid.origin, grid.origin + grid.spacing * DVec3::new(4.0, 3.0, 5.0) - 1e-9);
                        assert_eq!(Some(clamped), grid.cell_of(q));
                    }
                }
            }
        }
    }
}
