//! The analysis grid: the gas grid of SPEC §4 over the box `[0, size]`, cubic cells of edge
//! `cell_size`, cell `(i, j, k)` spanning `[i, i + 1) × [j, j + 1) × [k, k + 1)` cell edges.
//! Runs without gas give the cell size themselves.

use super::AnalysisError;
use crate::input::scenario::Scenario;
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

/// The cells the analyses average over.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalysisGrid {
    /// Edge of the cubic cells (m).
    pub cell_size: f64,
    /// Number of cells along x, y, z: `ceil(size / cell_size)` (a part cell at the top or side
    /// counts as a cell; with the gas grid the cells divide the box exactly).
    pub dims: [usize; 3],
}

impl AnalysisGrid {
    /// The grid of cells of edge `cell_size` over the box `[0, size]`; refused unless both are
    /// positive and finite and the grid has at most 10⁸ cells.
    pub fn new(size: DVec3, cell_size: f64) -> Result<Self, AnalysisError> {
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(AnalysisError::Grid(format!(
                "the cell size must be a positive length, not {cell_size} m"
            )));
        }
        if !(size.is_finite() && size.min_element() > 0.0) {
            return Err(AnalysisError::Grid(format!("the box must have positive edges, not {size} m")));
        }
        // A relative 1e-9 off a whole number of cells is the rounding of size / cell_size.
        let counts = (size / cell_size * (1.0 - 1e-9)).ceil().max(DVec3::ONE);
        if counts.element_product() > 1e8 {
            return Err(AnalysisError::Grid(format!(
                "cells of {cell_size} m over the box {size} m make {} cells, more than 1e8",
                counts.element_product()
            )));
        }
        Ok(Self {
            cell_size,
            dims: [counts.x as usize, counts.y as usize, counts.z as usize],
        })
    }

    /// The grid of a scenario: its gas grid (`gas.cell_size`), or for a run without gas cells of
    /// `cell_size`; refused when neither is given.
    pub fn of_scenario(scenario: &Scenario, cell_size: Option<f64>) -> Result<Self, AnalysisError> {
        match (scenario.gas.as_ref().map(|g| g.cell_size), cell_size) {
            (_, Some(size)) | (Some(size), None) => Self::new(scenario.domain.size, size),
            (None, None) => Err(AnalysisError::Grid(
                "a run without gas needs a cell size for the analysis grid".into(),
            )),
        }
    }

    /// Index of the cell along `axis` (0 = x, 1 = y, 2 = z) holding the coordinate `c` (m): a
    /// point on a wall, or beyond it by no more than the rounding of a single-precision
    /// coordinate (a relative 1e-6 of the box), belongs to the cell at the wall; `None` farther
    /// outside the box or not finite.
    pub fn index(&self, axis: usize, c: f32) -> Option<usize> {
        let cells = f64::from(c) / self.cell_size;
        let n = self.dims[axis] as f64;
        let slack = 1e-6 * n;
        if !(cells >= -slack && cells <= n + slack) {
            return None;
        }
        Some((cells.max(0.0) as usize).min(self.dims[axis] - 1))
    }

    /// The cell `(i, j, k)` holding the point `p`, `None` outside the box.
    pub fn cell(&self, p: Vec3) -> Option<[usize; 3]> {
        Some([self.index(0, p.x)?, self.index(1, p.y)?, self.index(2, p.z)?])
    }

    /// Centre coordinate (m) of cell `index` along an axis: `(index + ½) · cell_size`.
    pub fn centre(&self, index: usize) -> f64 {
        (index as f64 + 0.5) * self.cell_size
    }

    /// The middle cell row in y, `(n_y − 1) / 2` (integer division): 4 of 10 (the paper's
    /// `0.06 ≤ y ≤ 0.075` m), 1 of 3.
    pub fn middle_row(&self) -> usize {
        (self.dims[1] - 1) / 2
    }

    /// Flat index of the cell `(i, k)` of an x–z plane, `i` fastest.
    pub fn plane_index(&self, i: usize, k: usize) -> usize {
        i + self.dims[0] * k
    }

    /// Number of cells of an x–z plane.
    pub fn plane_cells(&self) -> usize {
        self.dims[0] * self.dims[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's reactor gives 10 × 10 × 66 cells and row 4; a point on the top wall is in the
    /// top cell; points outside are in none; bad sizes are refused.
    #[test]
    fn paper_grid() {
        let grid = AnalysisGrid::new(DVec3::new(0.15, 0.15, 0.99), 0.015).unwrap();
        assert_eq!(grid.dims, [10, 10, 66]);
        assert_eq!(grid.middle_row(), 4);
        assert_eq!(grid.cell(Vec3::new(0.0, 0.07, 0.99)), Some([0, 4, 65]));
        assert_eq!(grid.cell(Vec3::new(-0.001, 0.07, 0.5)), None);
        assert_eq!(grid.cell(Vec3::new(f32::NAN, 0.07, 0.5)), None);
        assert!((grid.centre(4) - 0.0675).abs() < 1e-12);
        assert_eq!(AnalysisGrid::new(DVec3::new(0.045, 0.045, 0.18), 0.015).unwrap().dims, [3, 3, 12]);
        assert_eq!(AnalysisGrid::new(DVec3::new(0.045, 0.045, 0.18), 0.015).unwrap().middle_row(), 1);
        assert!(AnalysisGrid::new(DVec3::ONE, 0.0).is_err());
        assert!(AnalysisGrid::new(DVec3::ONE, f64::NAN).is_err());
        assert!(AnalysisGrid::new(DVec3::ONE, 1e-6).is_err());
    }
}
