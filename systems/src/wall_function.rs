//! Standard wall functions (Launder & Spalding 1974) for the k–ε model of [`crate::turbulence`]:
//! the log law of the wall applied at the centre of a near-wall cell, a distance `y` (half a cell)
//! from the wall.
//!
//! With the friction velocity from the cell's turbulent kinetic energy, `u* = C_μ^¼ k^½`, and
//! `y* = ρ u* y / μ`:
//!
//! - above the switch `y* > y*_lam` (11.225) the cell lies in the log layer,
//!   `U/u_τ = ln(E y*)/κ`, and the wall shear is `τ_w = ρ κ u* U / ln(E y*)` for a tangential
//!   speed `U` at the cell centre; below it the cell lies in the viscous sublayer, `τ_w = μ U / y`;
//! - either way `τ_w = μ_w U / y` with the wall viscosity `μ_w = μ y* κ / ln(E y*)` (log layer)
//!   or `μ_w = μ` (sublayer), which is what the momentum equation sees at a wall face;
//! - the production of k in the cell is `P_k = τ_w u* / (κ y)` in the log layer (`τ_w ∂U/∂n` with
//!   the log-law gradient) and zero in the sublayer;
//! - the dissipation in the cell is fixed to `ε = C_μ^¾ k^{3/2} / (κ y)`.
//!
//! At `y* = 11.225` the two branches of `U⁺` differ by 2 % with κ = 0.41, E = 9.8 (the switch is
//! the crossing for κ = 0.4187, E = 9.793); the switch is kept at the customary value.

use crate::k_epsilon::KEpsilonConstants;

/// The friction velocity `u* = C_μ^¼ k^½` (m/s) of a cell with turbulent kinetic energy `k`.
pub fn friction_velocity(constants: &KEpsilonConstants, k: f64) -> f64 {
    constants.c_mu.powf(0.25) * k.sqrt()
}

/// The log law at one near-wall cell centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallCell {
    /// Friction velocity from the turbulent kinetic energy, `u* = C_μ^¼ k^½` (m/s).
    pub friction_velocity: f64,
    /// Dimensionless wall distance `y* = ρ u* y / μ`.
    pub y_star: f64,
    /// Wall viscosity `μ_w` with `τ_w = μ_w U / y` (Pa s).
    pub viscosity: f64,
    /// Distance from the wall `y` (m).
    pub distance: f64,
}

impl WallCell {
    /// The log law at a cell centre a distance `distance` from the wall, with turbulent kinetic
    /// energy `k` (m²/s²), in a gas of density `density` and viscosity `viscosity`.
    pub fn new(constants: &KEpsilonConstants, k: f64, distance: f64, density: f64, viscosity: f64) -> Self {
        Self::with_friction_velocity(constants, friction_velocity(constants, k), distance, density, viscosity)
    }

    /// [`Self::new`] from the friction velocity `u* = C_μ^¼ k^½` ([`friction_velocity`]), for a
    /// cell whose three walls share it.
    pub fn with_friction_velocity(
        constants: &KEpsilonConstants,
        friction_velocity: f64,
        distance: f64,
        density: f64,
        viscosity: f64,
    ) -> Self {
        let y_star = density * friction_velocity * distance / viscosity;
        let wall_viscosity = if y_star > constants.y_star_laminar {
            viscosity * y_star * constants.kappa / (constants.log_law_e * y_star).ln()
        } else {
            viscosity
        };
        Self {
            friction_velocity,
            y_star,
            viscosity: wall_viscosity,
            distance,
        }
    }

    /// Whether the cell centre lies in the log layer (`y* > y*_lam`).
    pub fn in_log_layer(&self, constants: &KEpsilonConstants) -> bool {
        self.y_star > constants.y_star_laminar
    }

    /// Wall shear stress `τ_w = μ_w U / y` for tangential speed `speed` at the cell centre (Pa).
    pub fn shear(&self, speed: f64) -> f64 {
        self.viscosity * speed / self.distance
    }

    /// Production of turbulent kinetic energy in the cell, `τ_w u* / (κ y)` in the log layer and
    /// zero in the viscous sublayer (W/m³).
    pub fn production(&self, constants: &KEpsilonConstants, speed: f64) -> f64 {
        if self.in_log_layer(constants) {
            self.shear(speed) * self.friction_velocity / (constants.kappa * self.distance)
        } else {
            0.0
        }
    }
}

/// Dissipation of a near-wall cell, `ε = C_μ^¾ k^{3/2} / (κ y)` (m²/s³).
pub fn wall_dissipation(constants: &KEpsilonConstants, k: f64, distance: f64) -> f64 {
    constants.c_mu.powf(0.75) * k.powf(1.5) / (constants.kappa * distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 1.2;
    const MU: f64 = 1.8e-5;

    /// In the log layer in local equilibrium (`k = u_τ²/√C_μ`), the wall shear of a cell whose
    /// speed follows the log law, `U = u_τ ln(E y⁺)/κ`, is `ρ u_τ²` exactly: the two are the same
    /// law written twice, so the tolerance is rounding.
    #[test]
    fn log_law_speed_gives_back_the_friction_velocity() {
        let c = KEpsilonConstants::default();
        let u_tau = 0.3;
        let y = 0.004;
        let k = u_tau * u_tau / c.c_mu.sqrt();
        let cell = WallCell::new(&c, k, y, RHO, MU);
        assert!((cell.friction_velocity - u_tau).abs() < 1e-14);
        let y_plus = RHO * u_tau * y / MU;
        let speed = u_tau * (c.log_law_e * y_plus).ln() / c.kappa;
        let tau = cell.shear(speed);
        assert!((tau / (RHO * u_tau * u_tau) - 1.0).abs() < 1e-12, "{tau}");
        // Equilibrium: production τ_w u*/(κ y) equals the fixed dissipation ρ ε.
        let production = cell.production(&c, speed);
        let dissipation = RHO * wall_dissipation(&c, k, y);
        assert!((production / dissipation - 1.0).abs() < 1e-12, "{production} vs {dissipation}");
    }

    /// Below the switch the shear is the viscous `μ U / y` and there is no production.
    #[test]
    fn viscous_sublayer_is_laminar() {
        let c = KEpsilonConstants::default();
        let k = 1e-6;
        let cell = WallCell::new(&c, k, 0.001, RHO, MU);
        assert!(cell.y_star < c.y_star_laminar);
        assert_eq!(cell.viscosity, MU);
        assert_eq!(cell.shear(2.0), MU * 2.0 / 0.001);
        assert_eq!(cell.production(&c, 2.0), 0.0);
    }
}
