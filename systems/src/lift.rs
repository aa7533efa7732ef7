//! The lift force as a system of its own (SPEC §5; Mema 2019, Eqs. 13–14), switched on by the
//! scenario (`gas.forces.lift`): `F_L = ½ C_L ρ_f (π/4) d_v² |v'|² ê_L`, with `C_L(Re, α)` from the Zastawny or the
//! Sanjeevi fit, optionally times the Di Felice factor `ε_f^(2−χ)`.
//!
//! It sees the gas the drag saw ([`SlipState`]: the cell of the particle's centre, its void
//! fraction, the slip of the cell-centre gas velocity, and the drag's Reynolds number and
//! incidence). It runs on coupling steps after [`compute_drag`](crate::hydrodynamics::compute_drag)
//! and the force is held in between. In two-way coupling its reaction `−Σ F_L / V_cell` joins
//! the exchange the drag system has just started, in the particle's cell.

use crate::components::{HydroForce, Pose};
use crate::drag_closure::{GasProperties, ReynoldsConvention, di_felice_exponent};
use crate::fitted_range::{FittedRange, SANJEEVI_RANGE, ZASTAWNY_RANGE};
use crate::force_model::{ClosureColumn, ForceModel, Refusal, finite_coefficients};
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::exchange_sums::ParticleTerm;
use crate::hydrodynamics::{CoupledParticles, Coupling, CouplingMode, SlipState, add_explicit_reaction, append_table, with_first_rows};
use crate::lift_torque_closure::{OrientationFit, SanjeeviLift, ZastawnyLift, lift_force};
use crate::particle_arrays::PARTICLE_CHUNK;
use crate::schedule::{Phase, StepBuilder};
use crate::shape::Shape;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which fit gives the lift coefficient, with its coefficients (SPEC §5, Table 1):
/// - `Zastawny`, Zastawny et al. (2012):
///   `C_L = (b1/Re^b2 + b3/Re^b4) sin(α)^(b5 + b6 Re^b7) cos(α)^(b8 + b9 Re^b10)`;
/// - `Sanjeevi`, Sanjeevi et al. (2018):
///   `C_L = (b1/Re + b2/Re^b3 + b4/Re^b5) sin(α)^(1 + b6 Re^b7) cos(α)^(1 + b8 Re^b9)`.
pub type LiftClosure = OrientationFit<ZastawnyLift, SanjeeviLift>;

/// The lift model of a run, as the scenario gives it under `gas.forces.lift`.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftModel {
    /// The coefficient fit.
    pub closure: LiftClosure,
    /// Multiply the lift by the Di Felice factor `ε_f^(2−χ(Re))` (the authors' 2017 variant);
    /// off (default) in the paper.
    #[serde(default)]
    pub voidage_factor: bool,
}

impl ForceModel for LiftModel {
    fn describe(&self) -> String {
        let fit = self.closure.fitted_range().source;
        if self.voidage_factor {
            format!("lift, {fit}, times the Di Felice factor ε_f^(2−χ)")
        } else {
            format!("lift, {fit}")
        }
    }

    fn check(&self) -> Vec<Refusal> {
        finite_coefficients("closure", self.closure.coefficients())
    }

    fn install(&self, world: &mut World, step: &mut StepBuilder) {
        world.insert_resource(*self);
        step.add_coupled(Phase::Hydrodynamics, compute_lift);
    }

    fn fitted_range(&self) -> Option<FittedRange> {
        Some(self.closure.fitted_range())
    }

    /// `C_L(Re, α)` of both fits with the paper's coefficients (SPEC §5, Eq. 14).
    fn closure_columns() -> Vec<ClosureColumn> {
        vec![
            ClosureColumn {
                name: "cl_zastawny",
                quantity: "lift coefficient C_L",
                fit: ZASTAWNY_RANGE,
                coefficient: |re, alpha| ZastawnyLift::default().coefficient(re, alpha),
            },
            ClosureColumn {
                name: "cl_sanjeevi",
                quantity: "lift coefficient C_L",
                fit: SANJEEVI_RANGE,
                coefficient: |re, alpha| SanjeeviLift::default().coefficient(re, alpha),
            },
        ]
    }
}

impl LiftModel {
    /// Lift on a particle of shape `shape` with unit axis `axis` in slip `slip` and void fraction
    /// `voidage`: `F_L = ½ C_L(Re, α) ρ_f (π/4) d_v² |v'|² ê_L` (Eqs. 13–14), times
    /// `ε_f^(2−χ(Re))` when [`voidage_factor`](Self::voidage_factor) is set; `Re` in the
    /// convention `reynolds`, `α = incidence_angle(u, v')`.
    pub fn force(&self, shape: &Shape, gas: &GasProperties, reynolds: ReynoldsConvention, axis: DVec3, slip: DVec3, voidage: f64) -> DVec3 {
        self.force_in(gas.density, axis, &SlipState::at(shape, gas, reynolds, axis, slip, voidage))
    }

    /// Lift on a particle of unit axis `axis` in gas of density `density`, from what the drag saw
    /// at it (`state`: slip, void fraction, `d_v`, Re, α); as [`force`](Self::force).
    pub fn force_in(&self, density: f64, axis: DVec3, state: &SlipState) -> DVec3 {
        let slip = state.gas.slip;
        // No slip, no force: the fits diverge as Re → 0 while |v'|² → 0 (∞ · 0).
        if slip == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let coefficient = self.closure.coefficient(state.reynolds, state.incidence);
        let factor = if self.voidage_factor {
            state.gas.voidage.powf(2.0 - di_felice_exponent(state.reynolds))
        } else {
            1.0
        };
        factor * lift_force(coefficient, density, state.diameter, axis, slip)
    }
}

/// Lift on every particle, added to `HydroForce.lift` (which the drag has reset); in two-way
/// coupling its reaction `−F_L / V_cell` is added to `GasFields.exchange.explicit_force` of the
/// particle's cell, summed exactly ([`add_explicit_reaction`]).
pub fn compute_lift(
    mut particles: Query<(&Pose, &SlipState, &mut HydroForce)>,
    coupled: CoupledParticles,
    settings: Res<GasSettings>,
    coupling: Res<Coupling>,
    model: Res<LiftModel>,
    mut gas: ResMut<GasFields>,
) {
    let density = settings.density;
    let mut per_particle: Vec<ParticleTerm<3>> = Vec::new();
    let tables = particles.contiguous_iter_mut().expect("particle components are table-stored");
    for (start, (poses, states, mut hydro)) in with_first_rows(tables, |(poses, ..)| poses.len()) {
        let chunk: Vec<ParticleTerm<3>> = (poses, states, hydro.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .map(|(r, (pose, state, hydro))| {
                if !coupled.couples(start + r) {
                    return None;
                }
                let force = model.force_in(density, pose.axis(), state);
                hydro.lift += force;
                // The reaction goes where the drag read the gas, with its weights.
                Some((pose.position, force.to_array()))
            })
            .collect();
        append_table(&mut per_particle, chunk);
    }
    if coupling.mode == CouplingMode::TwoWay {
        add_explicit_reaction(gas.as_mut(), coupling.interpolation, &per_particle, coupled.group());
    }
}
