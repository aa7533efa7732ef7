//! The uniform gas grid over the domain (SPEC §4): `dims` cells of size `spacing`, cell
//! `(i, j, k)` spanning `origin + (i, j, k) ∘ spacing` to `origin + (i + 1, j + 1, k + 1) ∘ spacing`,
//! stored with `i` fastest.

use bevy_ecs::resource::Resource;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Geometry of the gas grid.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FluidGrid {
    /// Lower corner of cell (0, 0, 0) (m).
    pub origin: DVec3,
    /// Cell edge lengths (m).
    pub spacing: DVec3,
    /// Number of cells along x, y, z.
    pub dims: [usize; 3],
}

impl FluidGrid {
    /// Total number of cells.
    pub fn cell_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Volume of one cell (m³).
    pub fn cell_volume(&self) -> f64 {
        self.spacing.element_product()
    }

    /// Flat index of cell `(i, j, k)`.
    #[inline]
    pub fn flat(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// `(i, j, k)` of a flat index.
    #[inline]
    pub fn coords(&self, c: usize) -> [usize; 3] {
        [
            c % self.dims[0],
            (c / self.dims[0]) % self.dims[1],
            c / (self.dims[0] * self.dims[1]),
        ]
    }

    /// Centre of cell `(i, j, k)` (m).
    pub fn cell_centre(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * self.spacing
    }

    /// The cell holding point `p`, or for a point outside the grid the nearest cell (each index
    /// clamped to the grid).
    #[inline]
    pub fn nearest_cell(&self, p: DVec3) -> usize {
        self.nearest_cell_in_cell_units((p - self.origin) / self.spacing)
    }

    /// [`Self::nearest_cell`] of a point given in cell units, `(p − origin) / spacing`.
    /// Inside the grid it agrees with [`Self::cell_of`]: truncation is the floor for `x ≥ 0`,
    /// `max` sends negatives and NaN to 0, and `as usize` saturates.
    #[inline]
    pub fn nearest_cell_in_cell_units(&self, rel: DVec3) -> usize {
        self.flat(
            clamped_index(rel.x, self.dims[0]),
            clamped_index(rel.y, self.dims[1]),
            clamped_index(rel.z, self.dims[2]),
        )
    }

    /// The cell holding point `p`; points on the upper faces of the grid belong to the last cell,
    /// points outside the grid to none.
    #[inline]
    pub fn cell_of(&self, p: DVec3) -> Option<usize> {
        let rel = (p - self.origin) / self.spacing;
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = rel[a].floor();
            if f.is_nan() || f < 0.0 || rel[a] > self.dims[a] as f64 {
                return None;
            }
            c[a] = (f as usize).min(self.dims[a] - 1);
        }
        Some(self.flat(c[0], c[1], c[2]))
    }

    /// How the faces normal to axis `a` are laid out: their count along each axis (one more than
    /// the cells along `a`) and the step between neighbouring faces along each axis in their flat
    /// index, `i` fastest (as `GasFields::face_index` numbers them).
    #[inline]
    pub fn face_layout(&self, a: usize) -> ([usize; 3], [usize; 3]) {
        let mut d = self.dims;
        d[a] += 1;
        (d, [1, d[0], d[0] * d[1]])
    }

    /// Run `f` on every face normal to axis `a`, in parallel over rows of faces along x: `f` gets
    /// the face's flat index, its `(i, j, k)` and its value in `values` (a field on those faces).
    /// The rows give `(i, j, k)` without a division per face.
    pub fn for_each_face(&self, a: usize, values: &mut [f64], f: impl Fn(usize, [usize; 3], &mut f64) + Sync) {
        let (d, _) = self.face_layout(a);
        values.par_chunks_mut(d[0]).enumerate().for_each(|(row, out)| {
            let (j, k) = (row % d[1], row / d[1]);
            for (i, value) in out.iter_mut().enumerate() {
                f(row * d[0] + i, [i, j, k], value);
            }
        });
    }
}

/// Index along one axis of the cell at coordinate `x` in cell units, clamped to `[0, dim − 1]`.
#[inline]
pub fn clamped_index(x: f64, dim: usize) -> usize {
    (x.max(0.0) as usize).min(dim - 1)
}
