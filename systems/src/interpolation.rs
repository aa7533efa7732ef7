//! How the gas is read at a particle's centre, and how the particle's reaction goes back to the
//! gas (SPEC §4: "the fluid velocity interpolated to the location of particle i", Mema 2019
//! after Eq. 8).
//!
//! - **Centre cell** (the default): the gas velocity, void fraction and pressure gradient of the
//!   cell holding the centre; the reaction goes to that cell.
//! - **Trilinear**: the weights of the eight cell centres around the particle centre. Along each
//!   axis, with `s = (x − x_0)/h − ½` the position in units of cells from the first centre,
//!   `i = ⌊s⌋` and `t = s − i`, the two centres `i` and `i + 1` get `1 − t` and `t`. The weights are
//!   the products over the three axes. Within half a cell of a wall there is no centre beyond, so
//!   `t` is clamped: the value is held at the wall-side centre's, which keeps every weight in
//!   [0, 1]. Their sum is 1, so a field constant in space is read exactly, and one linear in
//!   space exactly away from the walls. The reaction `−F` goes to the same cells with the same
//!   weights, so the gas receives exactly what the particles feel (`Σ_c w_c = 1`).

use crate::fluid_grid::FluidGrid;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};

/// How the gas is read at a particle and its reaction spread back (scenario key
/// `gas.interpolation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum GasInterpolation {
    /// The cell holding the particle's centre.
    #[default]
    CentreCell,
    /// Trilinear between the eight cell centres around it.
    Trilinear,
}

impl GasInterpolation {
    /// Where a particle at `p` reads the gas and sends its reaction under this method.
    #[inline]
    pub fn reading(self, grid: &FluidGrid, p: DVec3) -> Reading {
        Reading {
            cell: grid.nearest_cell(p),
            weights: match self {
                Self::CentreCell => None,
                Self::Trilinear => Some(CellWeights::trilinear(grid, p)),
            },
        }
    }

    /// Number of cells a reading of this method hands a value to ([`Reading::spread`]): 1 for
    /// the centre cell, the 8 of [`CellWeights`] for trilinear weights.
    pub fn cells_per_reading(self) -> usize {
        match self {
            Self::CentreCell => 1,
            Self::Trilinear => 8,
        }
    }
}

/// Where a particle reads the gas and sends its reaction: the cell holding its centre, and with
/// the trilinear method the weights of the cells around it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The cell holding the particle's centre (the nearest cell for one on the boundary).
    pub cell: usize,
    /// The trilinear weights, or `None` for the centre cell alone.
    pub weights: Option<CellWeights>,
}

impl Reading {
    /// The field `f` at the particle: `f(cell)`, or `Σ_c w_c f(c)`.
    #[inline]
    pub fn sample<T: Add<Output = T> + Mul<f64, Output = T>>(&self, f: impl Fn(usize) -> T) -> T {
        match &self.weights {
            None => f(self.cell),
            Some(w) => w.blend(f),
        }
    }

    /// Hand `value` to `add` for the cells it goes to: all of it to the cell, or `w_c value`
    /// to each weighted cell.
    #[inline]
    pub fn spread<T: Mul<f64, Output = T> + Copy>(&self, value: T, mut add: impl FnMut(usize, T)) {
        match &self.weights {
            None => add(self.cell, value),
            Some(w) => {
                for (&c, &weight) in w.cells.iter().zip(&w.weights) {
                    add(c, value * weight);
                }
            }
        }
    }
}

/// Eight cells and their weights `w_c ≥ 0`, `Σ w_c = 1` (cells may repeat at the walls).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellWeights {
    /// The cells' flat indices.
    pub cells: [usize; 8],
    /// Their weights.
    pub weights: [f64; 8],
}

/// Along one axis of `n` cells, the lower of the two centres around position `s` (in cells from
/// the first centre) and the weight of the upper one, clamped at the ends.
#[inline]
fn axis_weights(s: f64, n: usize) -> (usize, usize, f64) {
    if n == 1 || s.is_nan() {
        return (0, 0, 0.0);
    }
    let last = (n - 2) as f64;
    let lower = s.floor().clamp(0.0, last);
    let t = (s - lower).clamp(0.0, 1.0);
    let i = lower as usize;
    (i, i + 1, t)
}

impl CellWeights {
    /// The trilinear weights of point `p` (module documentation).
    pub fn trilinear(grid: &FluidGrid, p: DVec3) -> Self {
        let s = (p - grid.origin) / grid.spacing - 0.5;
        let [(i0, i1, tx), (j0, j1, ty), (k0, k1, tz)] = [0, 1, 2].map(|a| axis_weights(s[a], grid.dims[a]));
        let mut cells = [0; 8];
        let mut weights = [0.0; 8];
        for (n, (k, wz)) in [(k0, 1.0 - tz), (k1, tz)].into_iter().enumerate() {
            for (m, (j, wy)) in [(j0, 1.0 - ty), (j1, ty)].into_iter().enumerate() {
                for (l, (i, wx)) in [(i0, 1.0 - tx), (i1, tx)].into_iter().enumerate() {
                    let at = 4 * n + 2 * m + l;
                    cells[at] = grid.flat(i, j, k);
                    weights[at] = wx * wy * wz;
                }
            }
        }
        Self { cells, weights }
    }

    /// `Σ_c w_c f(c)`.
    #[inline]
    pub fn blend<T: Add<Output = T> + Mul<f64, Output = T>>(&self, f: impl Fn(usize) -> T) -> T {
        let mut sum = f(self.cells[0]) * self.weights[0];
        for k in 1..8 {
            sum = sum + f(self.cells[k]) * self.weights[k];
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> FluidGrid {
        FluidGrid {
            origin: DVec3::new(-0.1, 0.0, 0.2),
            spacing: DVec3::new(0.015, 0.02, 0.01),
            dims: [5, 4, 7],
        }
    }

    /// Points spread over the box and a little beyond it, from a fixed linear congruential
    /// sequence.
    fn points(n: usize) -> Vec<DVec3> {
        let g = grid();
        let size = g.spacing * DVec3::new(5.0, 4.0, 7.0);
        let mut state = 12345u64;
        let mut next = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| g.origin + DVec3::new(next(), next(), next()) * size * 1.2 - 0.1 * size)
            .collect()
    }

    /// The weights are non-negative and sum to 1 everywhere, outside the box included (rounding
    /// allowance 1e-15), so the reaction the gas receives is exactly what the particles feel.
    #[test]
    fn weights_are_a_partition_of_unity() {
        for p in points(2000) {
            let w = CellWeights::trilinear(&grid(), p);
            assert!(w.weights.iter().all(|&x| (0.0..=1.0).contains(&x)), "{p}: {w:?}");
            assert!((w.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15, "{p}: {w:?}");
        }
    }

    /// A field linear in the cell centres, `f = a · x_c + b`, is read exactly anywhere between
    /// the first and last centres along every axis (trilinear interpolation is exact for linear
    /// functions); at a cell centre the weight is all on that cell. The allowance, 1e-12 of
    /// values of order 1, is the rounding of the position in cell units.
    #[test]
    fn linear_fields_are_read_exactly_between_the_centres() {
        let g = grid();
        let (a, b) = (DVec3::new(3.0, -2.0, 5.0), 0.7);
        let field = |c: usize| {
            let [i, j, k] = g.coords(c);
            a.dot(g.cell_centre(i, j, k)) + b
        };
        let (low, high) = (g.cell_centre(0, 0, 0), g.cell_centre(4, 3, 6));
        let mut checked = 0;
        for p in points(2000).into_iter().filter(|p| p.cmpge(low).all() && p.cmple(high).all()) {
            let read = CellWeights::trilinear(&g, p).blend(field);
            assert!((read - (a.dot(p) + b)).abs() < 1e-13, "{p}: {read} vs {}", a.dot(p) + b);
            checked += 1;
        }
        assert!(checked > 300, "{checked} points inside");
        let centre = CellWeights::trilinear(&g, g.cell_centre(2, 1, 3));
        let own = centre.cells.iter().position(|&c| c == g.flat(2, 1, 3)).expect("the cell itself");
        assert!((centre.weights[own] - 1.0).abs() < 1e-12, "{centre:?}");
    }

    /// Within half a cell of a wall the value is held at the wall-side centre's along that axis:
    /// a point between the wall x = x_0 and the first centre reads what the first centre's plane
    /// gives at its y and z.
    #[test]
    fn beside_a_wall_the_value_is_held() {
        let g = grid();
        let field = |c: usize| {
            let [i, j, k] = g.coords(c);
            (i * 100 + j * 10 + k) as f64
        };
        let inner = g.cell_centre(0, 1, 2) + DVec3::new(0.0, 0.3 * g.spacing.y, 0.6 * g.spacing.z);
        let beside = inner - DVec3::new(0.4 * g.spacing.x, 0.0, 0.0);
        let read = |p| CellWeights::trilinear(&g, p).blend(field);
        assert!((read(beside) - read(inner)).abs() < 1e-12, "{} vs {}", read(beside), read(inner));
        assert!((read(inner) - (12.0 + 0.3 * 10.0 + 0.6)).abs() < 1e-12, "{}", read(inner));
    }
}
