//! The momentum budget of a gas column (shared by tests/fixed_bed.rs and tests/fluidisation.rs).
//!
//! Over the column the forces on the gas balance its momentum change:
//! `A p_in = ρ_f g (A H − V_s) + Σ_p (F_D + F_p)_z + A ρ_f V² (1 − 1/ε_in) + F_wall + dP_gas/dt` —
//! the distributor pressure carries the gas weight, the reaction of every hydrodynamic force on
//! the particles (drag and `−V∇p`), the momentum the gas loses between the distributor
//! (interstitial inflow `V/ε_in`) and the outlet (`V`), the shear of the side walls and the
//! change of the gas's own momentum.

use spheroflow_systems::gas_fields::GasFields;
/// The distributor pressure `p_in`, extrapolated half a cell down from the means of the two
/// lowest layers, and a bound on that extrapolation's error: half a cell times the change of the
/// layer-mean gradient between the first two faces (Pa).
pub fn distributor_pressure(gas: &GasFields) -> (f64, f64) {
    let per_layer = gas.grid.dims[0] * gas.grid.dims[1];
    let h = gas.grid.spacing.z;
    let layer = |k: usize| gas.pressure[k * per_layer..(k + 1) * per_layer].iter().sum::<f64>() / per_layer as f64;
    let (g01, g12) = ((layer(0) - layer(1)) / h, (layer(1) - layer(2)) / h);
    (layer(0) + 0.5 * h * g01, 0.5 * h * (g12 - g01).abs())
}

/// Mean void fraction of the bottom layer, the `ε_in` of the inflow face.
pub fn inflow_voidage(gas: &GasFields) -> f64 {
    let per_layer = gas.grid.dims[0] * gas.grid.dims[1];
    gas.void_fraction[..per_layer].iter().sum::<f64>() / per_layer as f64
}

/// Magnitude of the side walls' shear on the gas (N): over every cell beside a side wall,
/// `μ_w |w| / (h/2)` times the wall face area, with `μ_w` the wall-function viscosity of the cell
/// under k–ε or the molecular `μ` of a laminar gas.
pub fn wall_shear(gas: &GasFields, viscosity: f64) -> f64 {
    let g = &gas.grid;
    let [nx, ny, _] = g.dims;
    let h = g.spacing;
    (0..g.cell_count())
        .map(|cell| {
            let [i, j, _] = g.coords(cell);
            let w = gas.cell_velocity(cell).z.abs();
            let mu = |axis: usize| gas.turbulence.as_ref().map_or(viscosity, |t| t.wall_viscosity[cell][axis]);
            let x_walls = usize::from(i == 0) + usize::from(i + 1 == nx);
            let y_walls = usize::from(j == 0) + usize::from(j + 1 == ny);
            x_walls as f64 * mu(0) * w / (0.5 * h.x) * h.y * h.z + y_walls as f64 * mu(1) * w / (0.5 * h.y) * h.x * h.z
        })
        .sum()
}

/// The gas's z-momentum `Σ ρ ε w V` over the z-faces, each worth a cell's volume (half at the
/// distributor and the outlet) (kg m/s).
pub fn gas_momentum(gas: &GasFields, density: f64) -> f64 {
    let nz = gas.grid.dims[2];
    (0..=nz)
        .map(|k| {
            let weight = if k == 0 || k == nz { 0.5 } else { 1.0 };
            weight * gas.mass_flux_through_layer(k, density) * gas.grid.spacing.z
        })
        .sum()
}
