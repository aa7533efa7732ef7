//! The hydrodynamic pitching torque as a system of its own (SPEC §5; Mema 2019, Eqs. 17–18),
//! switched on by the scenario (`gas.forces.pitching_torque`): `T = ½ C_T ρ_f (π/8) d_v³ |v'|² ê_T` about the centre of mass,
//! with `C_T(Re, α)` from the Zastawny or the Sanjeevi fit and no voidage factor.
//!
//! It sees the gas the drag saw ([`SlipState`], with the drag's Reynolds number), runs on
//! coupling steps after the drag, adds to `HydroForce.torque` (which the drag has reset) and is
//! held in between. The integrator adds it to the contact torque. It is not fed back to the gas
//! (the paper's choice).

use crate::components::{HydroForce, Pose};
use crate::drag_closure::{GasProperties, ReynoldsConvention};
use crate::fitted_range::{FittedRange, SANJEEVI_RANGE, ZASTAWNY_RANGE};
use crate::force_model::{ClosureColumn, ForceModel, Refusal, finite_coefficients};
use crate::gas_settings::GasSettings;
use crate::hydrodynamics::{CoupledParticles, SlipState, with_first_rows};
use crate::lift_torque_closure::{OrientationFit, SanjeeviTorque, ZastawnyTorque, pitching_torque};
use crate::particle_arrays::PARTICLE_CHUNK;
use crate::schedule::{Phase, StepBuilder};
use crate::shape::Shape;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which fit gives the pitching-torque coefficient, with its coefficients (SPEC §5, Table 1):
/// - `Zastawny`, Zastawny et al. (2012):
///   `C_T = (c1/Re^c2 + c3/Re^c4) sin(α)^(c5 + c6 Re^c7) cos(α)^(c8 + c9 Re^c10)`;
/// - `Sanjeevi`, Sanjeevi et al. (2018):
///   `C_T = (c1/Re^c2 + c3/Re^c4) sin(α)^(1 + c5 Re^c6) cos(α)^(1 + c7 Re^c8)`.
pub type TorqueClosure = OrientationFit<ZastawnyTorque, SanjeeviTorque>;

/// The pitching-torque model of a run, as the scenario gives it under
/// `gas.forces.pitching_torque`.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueModel {
    /// The coefficient fit.
    pub closure: TorqueClosure,
}

impl ForceModel for TorqueModel {
    fn describe(&self) -> String {
        format!("pitching torque, {}", self.closure.fitted_range().source)
    }

    fn check(&self) -> Vec<Refusal> {
        finite_coefficients("closure", self.closure.coefficients())
    }

    fn install(&self, world: &mut World, step: &mut StepBuilder) {
        world.insert_resource(*self);
        step.add_coupled(Phase::Hydrodynamics, compute_pitching_torque);
    }

    fn fitted_range(&self) -> Option<FittedRange> {
        Some(self.closure.fitted_range())
    }

    /// `C_T(Re, α)` of both fits with the paper's coefficients (SPEC §5, Eq. 18).
    fn closure_columns() -> Vec<ClosureColumn> {
        vec![
            ClosureColumn {
                name: "ct_zastawny",
                quantity: "pitching-torque coefficient C_T",
                fit: ZASTAWNY_RANGE,
                coefficient: |re, alpha| ZastawnyTorque::default().coefficient(re, alpha),
            },
            ClosureColumn {
                name: "ct_sanjeevi",
                quantity: "pitching-torque coefficient C_T",
                fit: SANJEEVI_RANGE,
                coefficient: |re, alpha| SanjeeviTorque::default().coefficient(re, alpha),
            },
        ]
    }
}

impl TorqueModel {
    /// Pitching torque on a particle of shape `shape` with unit axis `axis` in slip `slip` and
    /// void fraction `voidage` (which enters only through a superficial Reynolds number):
    /// `T = ½ C_T(Re, α) ρ_f (π/8) d_v³ |v'|² ê_T` (Eqs. 17–18), `α = incidence_angle(u, v')`.
    pub fn torque(
        &self,
        shape: &Shape,
        gas: &GasProperties,
        reynolds: ReynoldsConvention,
        axis: DVec3,
        slip: DVec3,
        voidage: f64,
    ) -> DVec3 {
        self.torque_in(gas.density, axis, &SlipState::at(shape, gas, reynolds, axis, slip, voidage))
    }

    /// Pitching torque on a particle of unit axis `axis` in gas of density `density`, from what
    /// the drag saw at it (`state`: slip, `d_v`, Re, α); as [`torque`](Self::torque).
    pub fn torque_in(&self, density: f64, axis: DVec3, state: &SlipState) -> DVec3 {
        let slip = state.gas.slip;
        // No slip, no force: the fits diverge as Re → 0 while |v'|² → 0 (∞ · 0).
        if slip == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let coefficient = self.closure.coefficient(state.reynolds, state.incidence);
        pitching_torque(coefficient, density, state.diameter, axis, slip)
    }
}

/// Pitching torque on every particle, added to `HydroForce.torque`.
pub fn compute_pitching_torque(
    mut particles: Query<(&Pose, &SlipState, &mut HydroForce)>,
    coupled: CoupledParticles,
    settings: Res<GasSettings>,
    model: Res<TorqueModel>,
) {
    let density = settings.density;
    let tables = particles.contiguous_iter_mut().expect("particle components are table-stored");
    for (start, (poses, states, mut hydro)) in with_first_rows(tables, |(poses, ..)| poses.len()) {
        (poses, states, hydro.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .filter(|&(r, _)| coupled.couples(start + r))
            .for_each(|(_, (pose, state, hydro))| hydro.torque += model.torque_in(density, pose.axis(), state));
    }
}
