//! The per-particle terms of the momentum exchange (SPEC §4, Eq. 8) summed into the gas cells: each
//! particle hands its values to the cells the gas was read from at its centre ([`Reading::spread`]:
//! all to the centre's cell, or by the trilinear weights), and every cell's sums are exact
//! ([`crate::exact_sum`]) over the particles and the processes. The drag's `Σ K_p`, `Σ K_p v_p` and
//! the explicit reaction `Σ F_p` of lift and Magnus lift are such sums.
//!
//! [`Reading::spread`]: crate::interpolation::Reading::spread

use crate::exact_sum::{ExactCells, FixedPoint, largest_magnitude, shared_fixed_point};
use crate::fluid_grid::FluidGrid;
use crate::interpolation::GasInterpolation;
use crate::process_group::ProcessGroup;
use glam::DVec3;
use rayon::prelude::*;

/// One particle's term: its centre and the `K` values it hands the cells; `None` for a particle
/// another process evaluates. A centre is a sixth of a trilinear reading's size, and the reading is
/// cheap to make again from it.
pub type ParticleTerm<const K: usize> = Option<(DVec3, [f64; K])>;

/// Fewest particles a thread adds to the cell sums ([`ExactCells::of_items`]).
const PARTICLES_PER_THREAD: usize = 4096;

/// The cell sums `Σ_p w_pc x_pk` of the `terms`, the weights `w_pc` of `interpolation` at each
/// particle's centre, summed over the processes of `group` too.
///
/// Components `0..vector_from` are scalars, each on its own fixed point; components
/// `vector_from..K` are one vector's, on one fixed point from the largest of them, so the vector's
/// sums are rounded alike whatever its direction. Each fixed point comes from the number of terms
/// and the largest magnitude, both exact in any order (a parallel reduction here), so the sums are
/// the same bits on any number of threads and processes.
pub fn spread_exactly<const K: usize>(
    grid: &FluidGrid,
    interpolation: GasInterpolation,
    terms: &[ParticleTerm<K>],
    vector_from: usize,
    group: Option<&dyn ProcessGroup>,
) -> ExactCells<K> {
    assert!(vector_from < K, "a vector of at least one component");
    let cells_per_term = interpolation.cells_per_reading() as u64;
    let (count, largest) = terms
        .par_iter()
        .flatten()
        .map(|(_, values)| (cells_per_term, values.map(|v| largest_magnitude([v]))))
        .reduce(|| (0, [0.0; K]), |(n, a), (m, b)| (n + m, std::array::from_fn(|k| a[k].max(b[k]))));
    let vector = shared_fixed_point(count, largest[vector_from..].iter().copied().fold(0.0, f64::max), group);
    let points: [FixedPoint; K] = std::array::from_fn(|k| {
        if k < vector_from {
            shared_fixed_point(count, largest[k], group)
        } else {
            vector
        }
    });
    let mut sums = ExactCells::of_items(grid.cell_count(), points, terms, PARTICLES_PER_THREAD, |sums, term| {
        if let Some((centre, values)) = term {
            interpolation
                .reading(grid, *centre)
                .spread(1.0, |c, weight| sums.add(c, values.map(|v| v * weight)));
        }
    });
    sums.gather(group);
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> FluidGrid {
        FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.1),
            dims: [3, 2, 4],
        }
    }

    /// Reproducible terms at centres across the grid (some outside it, which go to the nearest
    /// cells), of both signs and over six decades, every fifth one evaluated elsewhere.
    fn terms(n: usize) -> Vec<ParticleTerm<4>> {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|i| {
                let centre = DVec3::new(0.4 * next() - 0.05, 0.3 * next() - 0.05, 0.5 * next() - 0.05);
                let values = [0; 4].map(|_| (next() - 0.5) * 10f64.powf(6.0 * next() - 3.0));
                (i % 5 != 4).then_some((centre, values))
            })
            .collect()
    }

    /// Against a direct evaluation: each cell's sum is `Σ_p w_pc x_pk` over the evaluated terms.
    /// Each of a cell's `n_c` terms rounds to the fixed point by less than one unit, `2^−E ≤ 2^−82
    /// N X` (N terms in all, none larger than X: [`crate::exact_sum`]), and the result is rounded
    /// once more; the direct double sum, the reference, is itself within `n_c ε Σ|w x|` (Higham's
    /// bound for recursive summation). The allowed difference is the sum of the three.
    #[test]
    fn each_cell_holds_its_weighted_terms() {
        let g = grid();
        let t = terms(3000);
        for interpolation in [GasInterpolation::CentreCell, GasInterpolation::Trilinear] {
            let sums = spread_exactly(&g, interpolation, &t, 1, None);
            let mut direct = vec![[0.0f64; 4]; g.cell_count()];
            let mut magnitude = vec![[0.0f64; 4]; g.cell_count()];
            let mut count = vec![0.0f64; g.cell_count()];
            for (centre, values) in t.iter().flatten() {
                interpolation.reading(&g, *centre).spread(1.0, |c, w| {
                    count[c] += 1.0;
                    for k in 0..4 {
                        direct[c][k] += values[k] * w;
                        magnitude[c][k] += (values[k] * w).abs();
                    }
                });
            }
            let largest = t.iter().flatten().flat_map(|(_, v)| v.map(f64::abs)).fold(0.0, f64::max);
            let terms_in_all: f64 = count.iter().sum();
            let unit = terms_in_all * largest * 2f64.powi(-82);
            for c in 0..g.cell_count() {
                for k in 0..4 {
                    let got = sums.value(c, k);
                    let allowed = count[c] * unit + f64::EPSILON * (got.abs() + count[c] * magnitude[c][k]);
                    assert!(
                        (got - direct[c][k]).abs() <= allowed,
                        "{interpolation:?} cell {c}, {k}: {got} against {}",
                        direct[c][k]
                    );
                }
            }
        }
    }

    /// The defining property: the same bits whatever the order of the terms.
    #[test]
    fn the_sums_do_not_depend_on_the_order_of_the_terms() {
        let g = grid();
        let t = terms(5000);
        let mut reversed = t.clone();
        reversed.reverse();
        for interpolation in [GasInterpolation::CentreCell, GasInterpolation::Trilinear] {
            let (a, b) = (
                spread_exactly(&g, interpolation, &t, 0, None),
                spread_exactly(&g, interpolation, &reversed, 0, None),
            );
            for c in 0..g.cell_count() {
                for k in 0..4 {
                    assert_eq!(a.value(c, k).to_bits(), b.value(c, k).to_bits(), "{interpolation:?} cell {c}, {k}");
                }
            }
        }
    }
}
