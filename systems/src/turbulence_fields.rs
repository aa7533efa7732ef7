//! The turbulence state of the gas, per cell: k, ε, the eddy viscosity and the wall-function
//! viscosities the momentum equation uses at the walls. [`crate::turbulence`] advances it.

use crate::fluid_grid::FluidGrid;
use crate::gas_settings::GasSettings;
use crate::k_epsilon::{KEpsilonConstants, KEpsilonSettings};
use crate::wall_function::{WallCell, friction_velocity};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The turbulence state per gas cell, carried by [`GasFields::turbulence`](crate::gas_fields::GasFields::turbulence) (the momentum
/// predictor reads the viscosities from there; `None` is the laminar gas).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TurbulenceFields {
    /// Turbulent kinetic energy k per cell (m²/s²).
    pub k: Vec<f64>,
    /// Dissipation rate ε per cell (m²/s³).
    pub epsilon: Vec<f64>,
    /// Eddy viscosity `μ_t = ρ C_μ k²/ε` per cell (Pa s).
    pub eddy_viscosity: Vec<f64>,
    /// Per cell, the wall viscosity `μ_w` of [`WallCell`] at its faces normal to x, y and z: the
    /// effective viscosity the momentum equation uses at a wall face of the cell (side walls, and
    /// the distributor for z). Only the components of cells that touch such a wall are used.
    pub wall_viscosity: Vec<DVec3>,
}

impl TurbulenceFields {
    /// The uniform state `k`, `epsilon` on `grid`, with its viscosities.
    pub fn uniform(grid: &FluidGrid, k: f64, epsilon: f64, settings: &GasSettings, constants: &KEpsilonConstants) -> Self {
        let cells = grid.cell_count();
        let mut fields = Self {
            k: vec![k; cells],
            epsilon: vec![epsilon; cells],
            eddy_viscosity: Vec::new(),
            wall_viscosity: Vec::new(),
        };
        fields.update_viscosities(grid, settings, constants);
        fields
    }

    /// The inflow turbulence of `model` everywhere: the state of a gas that starts as a plug of
    /// inflow gas.
    pub fn inflow(grid: &FluidGrid, settings: &GasSettings, model: &KEpsilonSettings) -> Self {
        let v = settings.inflow_velocity;
        Self::uniform(grid, model.inflow_k(v), model.inflow_epsilon(v), settings, &model.constants)
    }

    /// Recompute `μ_t = ρ C_μ k²/ε` and the wall viscosities from k and ε.
    pub fn update_viscosities(&mut self, grid: &FluidGrid, settings: &GasSettings, constants: &KEpsilonConstants) {
        let (rho, mu) = (settings.density, settings.viscosity);
        let h = grid.spacing;
        self.eddy_viscosity = self
            .k
            .par_iter()
            .zip(&self.epsilon)
            .map(|(k, e)| rho * constants.c_mu * k * k / e)
            .collect();
        self.wall_viscosity = self
            .k
            .par_iter()
            .map(|&k| {
                let u_star = friction_velocity(constants, k);
                let wall = |axis: usize| WallCell::with_friction_velocity(constants, u_star, 0.5 * h[axis], rho, mu).viscosity;
                DVec3::new(wall(0), wall(1), wall(2))
            })
            .collect();
    }
}
