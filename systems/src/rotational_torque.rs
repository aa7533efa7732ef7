//! The rotational (spin) drag torque as a system of its own, switched on by the scenario: the gas
//! resists a particle's rotation relative to it,
//! `T_R = −(ρ_f/2) (d_v/2)⁵ C_R(Re_R) |Ω| Ω`, `Ω = ω − ½ ∇×u_f`, `Re_R = ρ_f |Ω| d_v² / μ_f`
//! (the form Zastawny et al. 2012 fit for non-spherical particles; `gas.forces.rotational_torque`), with `C_R` from the Stokes
//! limit of a sphere or a power-law sum whose coefficients are data.
//!
//! `ω` is the particle's angular velocity and `½ ∇×u_f` the local rotation rate of the gas: the
//! vorticity of the cell-centre velocity of the particle's cell ([`GasFields::cell_vorticity`]),
//! the cell the drag used ([`SlipState`]). The resistance is taken isotropic, the same about the
//! rod's axis and across it, with the volume-equivalent diameter `d_v` as the length. It runs on
//! coupling steps after the drag and adds to `HydroForce.torque`, which the drag has reset; the
//! value is held in between. It is not fed back to the gas.

use crate::components::{HydroForce, Velocity};
use crate::drag_closure::GasProperties;
use crate::force_model::{ForceModel, Refusal, finite_coefficients};
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::hydrodynamics::{CoupledParticles, SlipState, with_first_rows};
use crate::lift_torque_closure::coefficient_list;
use crate::particle_arrays::PARTICLE_CHUNK;
use crate::schedule::{Phase, StepBuilder};
use crate::shape::Shape;
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A power-law sum for the rotational torque coefficient, `C_R = r1/Re_R^r2 + r3/Re_R^r4`: the
/// form of the fits of Zastawny et al. (2012) for non-spherical particles. For a sphere, Loth
/// (2008)'s `T_R = −π μ_f d³ Ω (1 + 5/(64π) Re_R^0.6)` is `r = [64π, 1, 5, 0.4]`; with `r2 = 1`,
/// `r3 = 0` it is a linear damper `T_R = −(r1 μ_f d_v³/64) Ω`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerLawRotation {
    /// `r1 … r4`.
    #[serde(with = "coefficient_list")]
    pub r: [f64; 4],
}

/// Which law gives the rotational torque coefficient `C_R(Re_R)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RotationalClosure {
    /// Stokes flow about a rotating sphere: `C_R = 64π/Re_R`, that is `T_R = −π μ_f d_v³ Ω`
    /// (the rotlet `8π μ R³ Ω`; Rubinow & Keller 1961), in creeping flow (small `Re_R`).
    Stokes,
    /// `C_R = r1/Re_R^r2 + r3/Re_R^r4` with the scenario's coefficients.
    PowerLaw(PowerLawRotation),
}

impl RotationalClosure {
    /// `C_R(Re_R)` for `Re_R > 0`.
    pub fn coefficient(&self, re: f64) -> f64 {
        match self {
            Self::Stokes => 64.0 * PI / re,
            Self::PowerLaw(fit) => fit.r[0] / re.powf(fit.r[1]) + fit.r[2] / re.powf(fit.r[3]),
        }
    }

    /// The law's coefficients, in order (`r1 …`; none for `Stokes`).
    pub fn coefficients(&self) -> &[f64] {
        match self {
            Self::Stokes => &[],
            Self::PowerLaw(fit) => &fit.r,
        }
    }
}

/// The rotational-torque model of a run, as the scenario gives it under
/// `gas.forces.rotational_torque`.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationalTorqueModel {
    /// The coefficient law.
    pub closure: RotationalClosure,
}

impl ForceModel for RotationalTorqueModel {
    fn describe(&self) -> String {
        match self.closure {
            RotationalClosure::Stokes => "rotational torque, Stokes: C_R = 64π/Re_R".into(),
            RotationalClosure::PowerLaw(fit) => format!(
                "rotational torque, power law C_R = r1/Re_R^r2 + r3/Re_R^r4 with r = {:?}",
                fit.r
            ),
        }
    }

    fn check(&self) -> Vec<Refusal> {
        finite_coefficients("closure", self.closure.coefficients())
    }

    fn install(&self, world: &mut World, step: &mut StepBuilder) {
        world.insert_resource(*self);
        step.add_coupled(Phase::Hydrodynamics, compute_rotational_torque);
    }
}

impl RotationalTorqueModel {
    /// Rotational torque on a particle of shape `shape` turning at `relative_rotation` `Ω` to the
    /// gas: `T_R = −(ρ_f/2) (d_v/2)⁵ C_R(Re_R) |Ω| Ω`, `Re_R = ρ_f |Ω| d_v² / μ_f`. Exactly zero at
    /// `Ω = 0`, where `C_R` diverges while `|Ω| Ω` vanishes.
    pub fn torque(&self, shape: &Shape, gas: &GasProperties, relative_rotation: DVec3) -> DVec3 {
        if relative_rotation == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let dv = shape.volume_equivalent_diameter();
        let spin = relative_rotation.length();
        let re = gas.density * spin * dv * dv / gas.viscosity;
        -0.5 * gas.density * (0.5 * dv).powi(5) * self.closure.coefficient(re) * spin * relative_rotation
    }
}

/// Rotation of a particle turning at `angular_velocity` `ω` relative to gas of vorticity
/// `vorticity`: `Ω = ω − ½ ∇×u_f`.
pub fn relative_rotation(angular_velocity: DVec3, vorticity: DVec3) -> DVec3 {
    angular_velocity - 0.5 * vorticity
}

/// Rotational torque on every particle, added to `HydroForce.torque`.
pub fn compute_rotational_torque(
    mut particles: Query<(&Velocity, &Shape, &SlipState, &mut HydroForce)>,
    coupled: CoupledParticles,
    settings: Res<GasSettings>,
    model: Res<RotationalTorqueModel>,
    gas: Res<GasFields>,
) {
    let properties = settings.properties();
    let fields = &*gas;
    let tables = particles.contiguous_iter_mut().expect("particle components are table-stored");
    for (start, (velocities, shapes, states, mut hydro)) in with_first_rows(tables, |(velocities, ..)| velocities.len()) {
        (velocities, shapes, states, hydro.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .filter(|&(r, _)| coupled.couples(start + r))
            .for_each(|(_, (velocity, shape, state, hydro))| {
                let rotation = relative_rotation(velocity.angular, fields.cell_vorticity(state.gas.cell));
                hydro.torque += model.torque(shape, &properties, rotation);
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Stokes law gives the rotlet `T_R = −π μ d_v³ Ω` for any spin (the `Re_R` it divides by
    /// cancels: a few roundings, 1e-14 relative), and zero, not NaN, at `Ω = 0`.
    #[test]
    fn stokes_law_is_the_rotlet() {
        let sphere = Shape::from_length_and_diameter(0.004, 0.004);
        let gas = GasProperties {
            density: 1.2,
            viscosity: 1.8e-5,
        };
        let model = RotationalTorqueModel {
            closure: RotationalClosure::Stokes,
        };
        for omega in [DVec3::new(0.0, 0.0, 1e-6), DVec3::new(3.0, -40.0, 7.0), DVec3::new(2e4, 0.0, 0.0)] {
            let want = -PI * gas.viscosity * 0.004f64.powi(3) * omega;
            let got = model.torque(&sphere, &gas, omega);
            assert!((got - want).length() <= 1e-14 * want.length(), "Ω {omega}: {got} vs {want}");
        }
        assert_eq!(model.torque(&sphere, &gas, DVec3::ZERO), DVec3::ZERO);
    }

    /// Loth (2008)'s sphere law written as the power-law sum `r = [64π, 1, 5, 0.4]` is
    /// `−π μ d³ Ω (1 + 5/(64π) Re_R^0.6)`, hand-written here: 1e-13 relative. The torque opposes
    /// Ω and is zero at Ω = 0.
    #[test]
    fn power_law_matches_loth_sphere_law() {
        let sphere = Shape::from_length_and_diameter(0.005, 0.005);
        let gas = GasProperties {
            density: 1.2,
            viscosity: 1.8e-5,
        };
        let model = RotationalTorqueModel {
            closure: RotationalClosure::PowerLaw(PowerLawRotation {
                r: [64.0 * PI, 1.0, 5.0, 0.4],
            }),
        };
        for omega in [DVec3::new(0.0, 1.0, 0.0), DVec3::new(30.0, -4.0, 100.0), DVec3::new(0.0, 0.0, -3e3)] {
            let re = 1.2 * omega.length() * 0.005 * 0.005 / 1.8e-5;
            let want = -PI * 1.8e-5 * 0.005f64.powi(3) * omega * (1.0 + 5.0 / (64.0 * PI) * re.powf(0.6));
            let got = model.torque(&sphere, &gas, omega);
            assert!((got - want).length() <= 1e-13 * want.length(), "Ω {omega}: {got} vs {want}");
            assert!(got.dot(omega) < 0.0);
        }
        assert_eq!(model.torque(&sphere, &gas, DVec3::ZERO), DVec3::ZERO);
    }

    /// The particle turns relative to the gas's own rotation `½ ∇×u`: a particle co-rotating with
    /// the gas feels nothing.
    #[test]
    fn co_rotating_particle_feels_no_torque() {
        let vorticity = DVec3::new(0.0, 0.0, 8.0);
        assert_eq!(relative_rotation(DVec3::new(0.0, 0.0, 4.0), vorticity), DVec3::ZERO);
    }
}
