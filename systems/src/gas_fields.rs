//! The gas state on a staggered (MAC) grid over [`FluidGrid`]: void fraction and pressure at cell
//! centres, interstitial velocity components on the cell faces normal to them, and the
//! particle–gas momentum exchange gathered per cell, and the turbulence state when the gas has a
//! turbulence model.

use crate::fluid_grid::FluidGrid;
use crate::pressure_poisson::SolveReport;
use crate::turbulence_fields::TurbulenceFields;
use bevy_ecs::resource::Resource;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Momentum exchange with the particles per cell, gathered at a coupling step (Eq. 8 with the
/// drag treated semi-implicitly): `R_fp = −β (u_f − ū_p) − F_explicit`, where
/// `β = Σ K_p / V_cell` and `β ū_p = Σ K_p v_p / V_cell` over the particles of the cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MomentumExchange {
    /// `β = Σ K_p / V_cell` (kg/(m³ s)).
    pub beta: Vec<f64>,
    /// `Σ K_p v_p / V_cell` (N/m³ per (m/s)·(m/s), i.e. kg/(m² s²)).
    pub beta_velocity: Vec<DVec3>,
    /// Explicit force density the particles exert on the gas other than drag, e.g. `Σ F_L/V_cell`
    /// with its sign as felt by the gas (N/m³).
    pub explicit_force: Vec<DVec3>,
}

impl MomentumExchange {
    /// No exchange on `cells` cells.
    pub fn zero(cells: usize) -> Self {
        Self {
            beta: vec![0.0; cells],
            beta_velocity: vec![DVec3::ZERO; cells],
            explicit_force: vec![DVec3::ZERO; cells],
        }
    }
}

/// The gas state.
#[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GasFields {
    /// The grid.
    pub grid: FluidGrid,
    /// Void fraction ε_f per cell at the current time.
    pub void_fraction: Vec<f64>,
    /// Void fraction per cell at the previous gas step.
    pub void_fraction_old: Vec<f64>,
    /// x-velocity on x-faces, `(nx + 1) ny nz`, x fastest (m/s).
    pub u: Vec<f64>,
    /// y-velocity on y-faces, `nx (ny + 1) nz` (m/s).
    pub v: Vec<f64>,
    /// z-velocity on z-faces, `nx ny (nz + 1)` (m/s).
    pub w: Vec<f64>,
    /// Pressure per cell, relative to the outlet (Pa).
    pub pressure: Vec<f64>,
    /// Exchange with the particles.
    pub exchange: MomentumExchange,
    /// The last pressure solve.
    pub last_solve: Option<SolveReport>,
    /// k, ε and the eddy and wall viscosities of the k–ε model (`None`: laminar gas, the
    /// momentum equation has the molecular viscosity only).
    pub turbulence: Option<TurbulenceFields>,
}

impl GasFields {
    /// Gas at rest with ε = 1 everywhere, and a uniform inflow `inflow_velocity` already set on
    /// every z-face (a plug flow that satisfies continuity in an empty column); laminar until
    /// [`Self::turbulence`] is set.
    pub fn new(grid: FluidGrid, inflow_velocity: f64) -> Self {
        let [nx, ny, nz] = grid.dims;
        let cells = grid.cell_count();
        Self {
            grid,
            void_fraction: vec![1.0; cells],
            void_fraction_old: vec![1.0; cells],
            u: vec![0.0; (nx + 1) * ny * nz],
            v: vec![0.0; nx * (ny + 1) * nz],
            w: vec![inflow_velocity; nx * ny * (nz + 1)],
            pressure: vec![0.0; cells],
            exchange: MomentumExchange::zero(cells),
            last_solve: None,
            turbulence: None,
        }
    }

    /// Why these fields cannot be the gas of their grid, if they cannot: a field whose length is
    /// not its number of cells or faces (a checkpoint written by another build, or tampered with).
    pub fn field_size_mismatch(&self) -> Option<String> {
        let [nx, ny, nz] = self.grid.dims;
        let cells = self.grid.cell_count();
        let mut sizes = vec![
            ("void fraction", self.void_fraction.len(), cells),
            ("previous void fraction", self.void_fraction_old.len(), cells),
            ("x-velocity", self.u.len(), (nx + 1) * ny * nz),
            ("y-velocity", self.v.len(), nx * (ny + 1) * nz),
            ("z-velocity", self.w.len(), nx * ny * (nz + 1)),
            ("pressure", self.pressure.len(), cells),
            ("exchange coefficient", self.exchange.beta.len(), cells),
            ("exchange velocity", self.exchange.beta_velocity.len(), cells),
            ("exchange force", self.exchange.explicit_force.len(), cells),
        ];
        if let Some(t) = &self.turbulence {
            sizes.extend([
                ("k", t.k.len(), cells),
                ("ε", t.epsilon.len(), cells),
                ("eddy viscosity", t.eddy_viscosity.len(), cells),
                ("wall viscosity", t.wall_viscosity.len(), cells),
            ]);
        }
        sizes
            .into_iter()
            .find(|&(_, len, expected)| len != expected)
            .map(|(name, len, expected)| format!("its gas {name} has {len} values, its grid needs {expected}"))
    }

    /// Index of x-face `(i, j, k)`, `i ≤ nx`.
    #[inline]
    pub fn x_face(&self, i: usize, j: usize, k: usize) -> usize {
        i + (self.grid.dims[0] + 1) * (j + self.grid.dims[1] * k)
    }

    /// Index of y-face `(i, j, k)`, `j ≤ ny`.
    #[inline]
    pub fn y_face(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.grid.dims[0] * (j + (self.grid.dims[1] + 1) * k)
    }

    /// Index of z-face `(i, j, k)`, `k ≤ nz`.
    #[inline]
    pub fn z_face(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.grid.dims[0] * (j + self.grid.dims[1] * k)
    }

    /// The velocity component on the faces normal to `axis` (0, 1, 2: `u`, `v`, `w`).
    #[inline]
    pub fn velocity_component(&self, axis: usize) -> &[f64] {
        match axis {
            0 => &self.u,
            1 => &self.v,
            _ => &self.w,
        }
    }

    /// Index in [`Self::velocity_component`] of face `(i, j, k)` normal to `axis`.
    #[inline]
    pub fn face_index(&self, axis: usize, [i, j, k]: [usize; 3]) -> usize {
        match axis {
            0 => self.x_face(i, j, k),
            1 => self.y_face(i, j, k),
            _ => self.z_face(i, j, k),
        }
    }

    /// Interstitial gas velocity at the centre of cell `c`: the mean of its two faces per axis.
    pub fn cell_velocity(&self, c: usize) -> DVec3 {
        let [i, j, k] = self.grid.coords(c);
        DVec3::new(
            0.5 * (self.u[self.x_face(i, j, k)] + self.u[self.x_face(i + 1, j, k)]),
            0.5 * (self.v[self.y_face(i, j, k)] + self.v[self.y_face(i, j + 1, k)]),
            0.5 * (self.w[self.z_face(i, j, k)] + self.w[self.z_face(i, j, k + 1)]),
        )
    }

    /// Pressure gradient at the centre of cell `c` by central differences (one-sided at walls;
    /// towards the outlet the fixed pressure 0 on the top face).
    pub fn pressure_gradient(&self, c: usize) -> DVec3 {
        let [i, j, k] = self.grid.coords(c);
        let [nx, ny, nz] = self.grid.dims;
        let h = self.grid.spacing;
        let p = |i: usize, j: usize, k: usize| self.pressure[self.grid.flat(i, j, k)];
        let axis = |lo: f64, hi: f64, span: f64| (hi - lo) / span;
        let gx = match (i > 0, i + 1 < nx) {
            (true, true) => axis(p(i - 1, j, k), p(i + 1, j, k), 2.0 * h.x),
            (false, true) => axis(p(i, j, k), p(i + 1, j, k), h.x),
            (true, false) => axis(p(i - 1, j, k), p(i, j, k), h.x),
            (false, false) => 0.0,
        };
        let gy = match (j > 0, j + 1 < ny) {
            (true, true) => axis(p(i, j - 1, k), p(i, j + 1, k), 2.0 * h.y),
            (false, true) => axis(p(i, j, k), p(i, j + 1, k), h.y),
            (true, false) => axis(p(i, j - 1, k), p(i, j, k), h.y),
            (false, false) => 0.0,
        };
        let gz = match (k > 0, k + 1 < nz) {
            (true, true) => axis(p(i, j, k - 1), p(i, j, k + 1), 2.0 * h.z),
            (false, true) => axis(p(i, j, k), p(i, j, k + 1), h.z),
            // Top cell: towards the outlet face at p = 0, half a cell above.
            (_, false) => axis(p(i, j, k), 0.0, 0.5 * h.z),
        };
        DVec3::new(gx, gy, gz)
    }

    /// Vorticity `∇×u = (∂w/∂y − ∂v/∂z, ∂u/∂z − ∂w/∂x, ∂v/∂x − ∂u/∂y)` at the centre of cell `c`,
    /// from the cell-centre velocities ([`Self::cell_velocity`]) by central differences,
    /// one-sided in the cells beside a boundary, and no derivative along an axis of one cell.
    /// Exact for a velocity linear in space.
    pub fn cell_vorticity(&self, c: usize) -> DVec3 {
        let at = self.grid.coords(c);
        let derivative = |axis: usize| {
            let (m, n, h) = (at[axis], self.grid.dims[axis], self.grid.spacing[axis]);
            let velocity = |m: usize| {
                let mut q = at;
                q[axis] = m;
                self.cell_velocity(self.grid.flat(q[0], q[1], q[2]))
            };
            match (m > 0, m + 1 < n) {
                (true, true) => (velocity(m + 1) - velocity(m - 1)) / (2.0 * h),
                (false, true) => (velocity(m + 1) - velocity(m)) / h,
                (true, false) => (velocity(m) - velocity(m - 1)) / h,
                (false, false) => DVec3::ZERO,
            }
        };
        let (dx, dy, dz) = (derivative(0), derivative(1), derivative(2));
        DVec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x)
    }

    /// Void fraction on a face: the mean of the two cells it separates, or that of the one cell
    /// on a boundary face. `axis` 0, 1, 2 for x-, y-, z-faces; `(i, j, k)` the face's index.
    #[inline]
    pub fn face_void_fraction(&self, axis: usize, i: usize, j: usize, k: usize) -> f64 {
        let n = self.grid.dims[axis];
        let idx = [i, j, k];
        let m = idx[axis];
        let cell = |m: usize| {
            let mut c = idx;
            c[axis] = m;
            self.void_fraction[self.grid.flat(c[0], c[1], c[2])]
        };
        if m == 0 {
            cell(0)
        } else if m == n {
            cell(n - 1)
        } else {
            0.5 * (cell(m - 1) + cell(m))
        }
    }

    /// Gas mass flux `ρ Σ ε w dA` through the z-faces of layer `k` (kg/s), `k ≤ nz`.
    pub fn mass_flux_through_layer(&self, k: usize, density: f64) -> f64 {
        let [nx, ny, _] = self.grid.dims;
        let area = self.grid.spacing.x * self.grid.spacing.y;
        let mut flux = 0.0;
        for j in 0..ny {
            for i in 0..nx {
                flux += density * self.face_void_fraction(2, i, j, k) * self.w[self.z_face(i, j, k)] * area;
            }
        }
        flux
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A velocity linear in space, `u = a y`, `v = b z`, `w = c x` set on the faces, has the
    /// uniform vorticity `(−b, −c, −a)`; central and one-sided differences are both exact for it,
    /// so every cell, boundary cells included, gives it (to rounding of the differences: 1e-12).
    #[test]
    fn vorticity_of_a_linear_field() {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::new(0.01, 0.02, 0.015),
            dims: [3, 4, 5],
        };
        let (a, b, c) = (3.0, -2.0, 5.0);
        let mut gas = GasFields::new(grid, 0.0);
        let [nx, ny, nz] = grid.dims;
        let h = grid.spacing;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..=nx {
                    let face = gas.x_face(i, j, k);
                    gas.u[face] = a * (j as f64 + 0.5) * h.y;
                }
            }
        }
        for k in 0..nz {
            for j in 0..=ny {
                for i in 0..nx {
                    let face = gas.y_face(i, j, k);
                    gas.v[face] = b * (k as f64 + 0.5) * h.z;
                }
            }
        }
        for k in 0..=nz {
            for j in 0..ny {
                for i in 0..nx {
                    let face = gas.z_face(i, j, k);
                    gas.w[face] = c * (i as f64 + 0.5) * h.x;
                }
            }
        }
        for cell in 0..grid.cell_count() {
            let curl = gas.cell_vorticity(cell);
            assert!((curl - DVec3::new(-b, -c, -a)).length() < 1e-12, "cell {cell}: {curl}");
        }
    }
}
