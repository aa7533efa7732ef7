//! The half cells between the gas's boundaries (side walls and distributor) and the first cell
//! centres (scenario key `gas.boundary_half_cells`).
//!
//! On the staggered grid the momentum control volume of a face spans the two cell centres either
//! side of it, and each cell's exchange with the particles (`β`, `β ū_p`, `f_explicit`) goes half
//! to each of its two faces. A face on a side wall or the distributor has a fixed velocity and no
//! momentum equation, so the half of a boundary cell's reaction that belongs to it reaches no
//! equation: the wall-normal half of the drag beside a side wall, the bottom half-cell's drag
//! above the distributor. The pressure between the boundary and the first centre is left to a
//! linear extrapolation ([`BoundaryHalfCells::OneSided`], the rule before 2026-12-17).
//!
//! [`BoundaryHalfCells::Balanced`] gives each of those half cells its own momentum balance in the
//! `−ε∇p` form of the face equations, steady and with the boundary's fixed velocity `u_b`
//! (zero at a wall, the inflow's `V_f/ε` at the distributor). For the half cell of cell `c` on
//! the side `s` (−1 below, +1 above) of axis `a`:
//!
//! `−ε_c s (p_b − p_c)/(h_a/2) + ρ ε_c g_a − (β_c u_b − (β ū_p)_{c,a}) + f_{c,a} = 0`,
//!
//! so the pressure on the boundary is `p_b = p_c + s (h_a/2) (ρ ε_c g_a − β_c u_b + (β ū_p)_{c,a} + f_{c,a}) / ε_c`
//! ([`boundary_pressure`]). The boundary then carries the half cell's reaction: the force between
//! the walls, and the distributor's pressure, now hold every particle's reaction. With the
//! advective convection the inflow's momentum is already in the first face's upwind difference,
//! which reaches back to the distributor, so it is not counted again. With the conservative form
//! ([`crate::conservative_convection`]) the half cell passes on momentum between the boundary's
//! flux `ρ ε u_b²` and the flux through the cell centre that the first face's control volume
//! takes, and its balance holds that difference too: `p_b` gains `−s (F_upper − F_lower)/ε_c`. The particles in a boundary cell feel the cell's
//! mean pressure gradient, the mean of the half cell's and that between the first two centres
//! ([`pressure_gradient`]), as every interior cell's central difference is the mean of its two
//! halves.

use crate::conservative_convection::centre_momentum_flux;
use crate::gas_fields::GasFields;
use crate::gas_settings::{BoundaryHalfCells, ConvectionForm, GasSettings};
use glam::DVec3;

/// Pressure on the boundary face of cell `cell` on side `side` (−1 below, +1 above) of axis
/// `axis` from the half cell's momentum balance (module docs). The face must be a side wall or
/// the distributor, not the outlet.
pub fn boundary_pressure(fields: &GasFields, settings: &GasSettings, cell: [usize; 3], axis: usize, side: isize) -> f64 {
    let g = &fields.grid;
    let c = g.flat(cell[0], cell[1], cell[2]);
    let eps = fields.void_fraction[c];
    let mut face = cell;
    face[axis] += usize::from(side > 0);
    let boundary_velocity = fields.velocity_component(axis)[fields.face_index(axis, face)];
    let ex = &fields.exchange;
    let force = settings.density * eps * settings.gravity[axis] - ex.beta[c] * boundary_velocity
        + ex.beta_velocity[c][axis]
        + ex.explicit_force[c][axis];
    let side = side as f64;
    let balanced = fields.pressure[c] + side * 0.5 * g.spacing[axis] * force / eps;
    match settings.numerics.convection_form {
        ConvectionForm::Advective => balanced,
        ConvectionForm::Conservative => {
            let through_centre = centre_momentum_flux(fields, settings, axis, cell);
            let through_boundary = settings.density * fields.void_fraction_old[c] * boundary_velocity * boundary_velocity;
            // The momentum the half cell passes on, from its lower side to its upper side.
            let (lower, upper) = if side > 0.0 {
                (through_centre, through_boundary)
            } else {
                (through_boundary, through_centre)
            };
            balanced - side * (upper - lower) / eps
        }
    }
}

/// Pressure gradient at the centre of cell `c` as the particles feel it: the cell's one-sided
/// or central difference ([`GasFields::pressure_gradient`]) with [`BoundaryHalfCells::OneSided`];
/// with [`BoundaryHalfCells::Balanced`] the mean of the gradients over the cell's two halves
/// along each axis, each towards the next centre, the boundary's pressure
/// ([`boundary_pressure`]) or the outlet's `p = 0`, half a cell away.
pub fn pressure_gradient(fields: &GasFields, settings: &GasSettings, c: usize) -> DVec3 {
    if settings.numerics.boundary_half_cells == BoundaryHalfCells::OneSided {
        return fields.pressure_gradient(c);
    }
    let g = &fields.grid;
    let at = g.coords(c);
    let p = fields.pressure[c];
    let mut gradient = DVec3::ZERO;
    for a in 0..3 {
        let (m, n, h) = (at[a], g.dims[a], g.spacing[a]);
        let neighbour = |m: usize| {
            let mut q = at;
            q[a] = m;
            fields.pressure[g.flat(q[0], q[1], q[2])]
        };
        let below = if m == 0 {
            (p - boundary_pressure(fields, settings, at, a, -1)) / (0.5 * h)
        } else {
            (p - neighbour(m - 1)) / h
        };
        let above = if m + 1 < n {
            (neighbour(m + 1) - p) / h
        } else if a == 2 {
            (0.0 - p) / (0.5 * h)
        } else {
            (boundary_pressure(fields, settings, at, a, 1) - p) / (0.5 * h)
        };
        gradient[a] = 0.5 * (below + above);
    }
    gradient
}

/// Pressure drop across the bed (Pa), the mean pressure on the distributor relative to the
/// outlet: with [`BoundaryHalfCells::OneSided`] the bottom layer's mean pressure extrapolated half
/// a cell down from the mean of the layer above; with [`BoundaryHalfCells::Balanced`] the mean of
/// the bottom cells' [`boundary_pressure`].
pub fn pressure_drop(fields: &GasFields, settings: &GasSettings) -> f64 {
    let [nx, ny, nz] = fields.grid.dims;
    let layer_mean = |k: usize| (0..nx * ny).map(|c| fields.pressure[c + k * nx * ny]).sum::<f64>() / (nx * ny) as f64;
    match settings.numerics.boundary_half_cells {
        BoundaryHalfCells::OneSided => {
            let bottom = layer_mean(0);
            let above = if nz > 1 { layer_mean(1) } else { bottom };
            bottom + 0.5 * (bottom - above)
        }
        BoundaryHalfCells::Balanced => {
            (0..nx * ny)
                .map(|c| boundary_pressure(fields, settings, fields.grid.coords(c), 2, -1))
                .sum::<f64>()
                / (nx * ny) as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid_grid::FluidGrid;
    use crate::gas_settings::GasNumerics;
    use crate::vans::advance_gas;

    fn settings(boundary_half_cells: BoundaryHalfCells) -> GasSettings {
        GasSettings {
            density: 1.2,
            viscosity: 1.8e-5,
            inflow_velocity: 0.0,
            time_step: 1e-4,
            pressure_tolerance: 1e-13,
            pressure_max_iterations: 1000,
            gravity: DVec3::ZERO,
            numerics: GasNumerics {
                boundary_half_cells,
                ..GasNumerics::default()
            },
        }
    }

    /// A laminar gas at rest on 4 × 3 × 6 cells of 1 cm, void fraction 0.6, no inflow or
    /// gravity, with an upward force density `F` on the gas in the bottom layer of cells alone.
    /// The force is uniform across the layer, so it is held by pressure with the gas at rest
    /// (`−ε ∇p + f = 0`): the pressure rises by `h F/ε` across the bottom layer and is the
    /// outlet's 0 above it. So the distributor's pressure is exactly `−h F/ε`, the force on the
    /// gas carried by the distributor. The balanced half cell gives it (to 1e-9 of itself, the
    /// pressure solve's tolerance); the one-sided extrapolation gives only three quarters. The
    /// bottom cells' gradient, `F/ε` in the continuum, is read as `¾ F/ε` balanced (the half
    /// cell's `F/ε` and `F/(2ε)` across the first face, where the face's control volume holds
    /// half the layer's force) and `½ F/ε` one-sided.
    #[test]
    fn the_distributor_carries_the_bottom_half_cells_force() {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.01),
            dims: [4, 3, 6],
        };
        let (force, eps, h) = (50.0, 0.6, 0.01);
        for rule in [BoundaryHalfCells::OneSided, BoundaryHalfCells::Balanced] {
            let s = settings(rule);
            let mut gas = GasFields::new(grid, 0.0);
            gas.void_fraction.fill(eps);
            gas.void_fraction_old.fill(eps);
            for c in 0..grid.dims[0] * grid.dims[1] {
                gas.exchange.explicit_force[c].z = force;
            }
            for _ in 0..5 {
                advance_gas(&mut gas, &s);
            }
            let largest_speed = gas.u.iter().chain(&gas.v).chain(&gas.w).fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(largest_speed < 1e-9, "the gas moves at {largest_speed} m/s");
            let exact = -h * force / eps;
            let drop = pressure_drop(&gas, &s);
            let gradient = pressure_gradient(&gas, &s, grid.flat(1, 1, 0)).z;
            match rule {
                BoundaryHalfCells::Balanced => {
                    assert!((drop / exact - 1.0).abs() < 1e-9, "distributor {drop} Pa against {exact} Pa");
                    assert!((gradient / (0.75 * force / eps) - 1.0).abs() < 1e-9, "gradient {gradient} Pa/m");
                }
                BoundaryHalfCells::OneSided => {
                    assert!((drop / (0.75 * exact) - 1.0).abs() < 1e-9, "extrapolated {drop} Pa");
                    assert!(
                        (gradient / (0.5 * force / eps) - 1.0).abs() < 1e-9,
                        "one-sided gradient {gradient} Pa/m"
                    );
                }
            }
        }
    }

    /// The half-cell balance at a side wall, worked out by hand on a state set directly: the
    /// pressure `p_c` in a wall cell whose particles push the gas with `β ū_p = B` and a force `f`
    /// along x (the wall's velocity is zero, so `β` itself does not enter). Beside the wall at
    /// x = 0 the pressure on the wall is `p_c − (h/2)(B + f)/ε`, beside the one at x = L it is
    /// `p_c + (h/2)(B + f)/ε`: in both the half cell's force pushes against the wall. The cells'
    /// gradient is the mean of the half cell's, `(B + f)/ε`, and the one towards the next centre.
    #[test]
    fn a_side_wall_takes_its_half_cells_force() {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::new(0.02, 0.01, 0.01),
            dims: [3, 2, 2],
        };
        let s = settings(BoundaryHalfCells::Balanced);
        let mut gas = GasFields::new(grid, 0.0);
        let (eps, beta, b, f, p) = (0.5, 400.0, 30.0, -4.0, 7.0);
        let (low, high) = (grid.flat(0, 1, 1), grid.flat(2, 1, 1));
        let middle = grid.flat(1, 1, 1);
        for c in [low, high] {
            gas.void_fraction[c] = eps;
            gas.exchange.beta[c] = beta;
            gas.exchange.beta_velocity[c].x = b;
            gas.exchange.explicit_force[c].x = f;
            gas.pressure[c] = p;
        }
        gas.pressure[middle] = 5.0;
        let shift = 0.5 * 0.02 * (b + f) / eps;
        let on_low_wall = boundary_pressure(&gas, &s, [0, 1, 1], 0, -1);
        let on_high_wall = boundary_pressure(&gas, &s, [2, 1, 1], 0, 1);
        assert!((on_low_wall - (p - shift)).abs() < 1e-12, "{on_low_wall}");
        assert!((on_high_wall - (p + shift)).abs() < 1e-12, "{on_high_wall}");
        let toward_middle = (5.0 - p) / 0.02;
        let gradient = pressure_gradient(&gas, &s, low).x;
        assert!((gradient - 0.5 * ((b + f) / eps + toward_middle)).abs() < 1e-9, "{gradient}");
        let gradient = pressure_gradient(&gas, &s, high).x;
        assert!((gradient - 0.5 * ((b + f) / eps - toward_middle)).abs() < 1e-9, "{gradient}");
    }
}
