//! The parameters of the standard k–ε model (Launder & Spalding 1974; SPEC §4): which turbulence
//! model the gas has, the model's constants and floors, the inflow turbulence and the parts of the
//! production it keeps. The model itself is [`crate::turbulence`].

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Default floor of the turbulent kinetic energy k (m²/s²), [`KEpsilonConstants::k_floor`].
pub const K_FLOOR: f64 = 1e-10;

/// Default floor of the dissipation ε (m²/s³), [`KEpsilonConstants::epsilon_floor`].
pub const EPSILON_FLOOR: f64 = 1e-12;

/// The turbulence model of the gas.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Turbulence {
    /// No turbulence model: the momentum equation has the molecular viscosity only.
    Laminar,
    /// Standard k–ε with wall functions (the model of Mema 2019).
    #[default]
    KEpsilon,
}

/// The constants of the standard k–ε model and of its wall functions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KEpsilonConstants {
    /// `C_μ` of the eddy viscosity `μ_t = ρ C_μ k²/ε`.
    pub c_mu: f64,
    /// `C_1` of the production of ε.
    pub c_1: f64,
    /// `C_2` of the destruction of ε.
    pub c_2: f64,
    /// Turbulent Prandtl number of k, `σ_k`.
    pub sigma_k: f64,
    /// Turbulent Prandtl number of ε, `σ_ε`.
    pub sigma_epsilon: f64,
    /// von Kármán constant κ of the log law.
    pub kappa: f64,
    /// Constant E of the log law `U⁺ = ln(E y⁺)/κ` (smooth walls).
    pub log_law_e: f64,
    /// `y*` below which a near-wall cell is in the viscous sublayer.
    pub y_star_laminar: f64,
    /// Smallest k the model keeps (m²/s²), default [`K_FLOOR`].
    pub k_floor: f64,
    /// Smallest ε the model keeps (m²/s³), default [`EPSILON_FLOOR`].
    pub epsilon_floor: f64,
}

impl Default for KEpsilonConstants {
    /// SPEC §4: C_μ = 0.09, C_1 = 1.44, C_2 = 1.92, σ_k = 1.0, σ_ε = 1.3; κ = 0.41, E = 9.8,
    /// switch at y* = 11.225; floors [`K_FLOOR`] and [`EPSILON_FLOOR`].
    fn default() -> Self {
        Self {
            c_mu: 0.09,
            c_1: 1.44,
            c_2: 1.92,
            sigma_k: 1.0,
            sigma_epsilon: 1.3,
            kappa: 0.41,
            log_law_e: 9.8,
            y_star_laminar: 11.225,
            k_floor: K_FLOOR,
            epsilon_floor: EPSILON_FLOOR,
        }
    }
}

/// The k–ε model of a run: its constants and the turbulence of the inflow.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KEpsilonSettings {
    /// Model constants.
    pub constants: KEpsilonConstants,
    /// Turbulence intensity I of the inflow: `k_in = 3/2 (I V_f)²`.
    pub inflow_intensity: f64,
    /// Length scale ℓ of the inflow turbulence: `ε_in = C_μ^¾ k_in^{3/2} / ℓ` (m).
    pub inflow_length_scale: f64,
    /// Which parts of the production the model keeps.
    pub production: Production,
}

/// The production of k in a flow whose resolved velocity has a divergence: `∇·u ≠ 0` in the
/// volume-averaged flow wherever the void fraction changes (scenario key
/// `gas.k_epsilon.production`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Production {
    /// `P_k = μ_t 2 S:S`, the incompressible form (the rule before 2026-12-17).
    #[default]
    Shear,
    /// The whole production, as OpenFOAM's `kEpsilon` has it. It uses the deviatoric strain,
    /// `P_k = μ_t (2 S:S − ⅔ (∇·u)²)`, and the dilatation terms `−⅔ ρ k ∇·u` in the k equation and
    /// `−⅔ C_1 ρ ε ∇·u` in the ε equation. Where `∇·u > 0` these are sinks and are taken implicitly;
    /// where it is negative, sources taken explicitly (OpenFOAM's `SuSp`).
    Complete,
}

impl KEpsilonSettings {
    /// Turbulent kinetic energy of the inflow `3/2 (I V_f)²` at superficial velocity
    /// `inflow_velocity`, at least the floor [`KEpsilonConstants::k_floor`] (m²/s²).
    pub fn inflow_k(&self, inflow_velocity: f64) -> f64 {
        (1.5 * (self.inflow_intensity * inflow_velocity).powi(2)).max(self.constants.k_floor)
    }

    /// Dissipation of the inflow `C_μ^¾ k_in^{3/2} / ℓ`, at least the floor
    /// [`KEpsilonConstants::epsilon_floor`] (m²/s³).
    pub fn inflow_epsilon(&self, inflow_velocity: f64) -> f64 {
        let k = self.inflow_k(inflow_velocity);
        (self.constants.c_mu.powf(0.75) * k.powf(1.5) / self.inflow_length_scale).max(self.constants.epsilon_floor)
    }
}
