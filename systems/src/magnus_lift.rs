//! The rotational (Magnus) lift on a spinning particle, a force model of its own: a particle
//! that turns relative to the gas while it slips through it is pushed across the slip,
//!
//! `F_M = (π/8) ρ_f d_v² |v'| C_LR (Ω × v_r)/|Ω|`, `Ω = ω − ½ ∇×u_f`, `v_r = v_p − u_f = −v'`,
//!
//! with the spin ratio `Γ = d_v |Ω| / (2 |v'|)` and the particle Reynolds number
//! `Re_p = ρ_f |v'| d_v / μ_f` of the single particle (no voidage: the fits are for one particle
//! in clear fluid). The coefficient `C_LR` is one of:
//! - Rubinow & Keller (1961), creeping flow: `C_LR = 2Γ`, that is `F_M = (π/8) ρ_f d³ Ω × v_r`;
//! - Oesterlé & Bui Dinh (1998), fitted to spinning spheres at `10 < Re_p < 140`:
//!   `C_LR = 0.45 + (2Γ − 0.45) exp(−0.075 Γ^0.4 Re_p^0.7)`, which tends to Rubinow & Keller's
//!   `2Γ` as `Re_p → 0`.
//!
//! For a rod the sphere's law is taken with the volume-equivalent diameter `d_v`, as the
//! rotational torque takes it. The particle's rotation is measured against the gas's local
//! rotation `½ ∇×u_f` of the cell the drag read ([`GasFields::cell_vorticity`], [`SlipState`]).
//! It runs on coupling steps after the drag, adds to `HydroForce.lift` (which the drag has
//! reset) and is held in between; in two-way coupling its reaction `−F_M / V_cell` joins the
//! exchange, where the drag read the gas.
//!
//! Switched on by `gas.forces.magnus_lift: Some((closure: OesterleBuiDinh))`.

use crate::components::{HydroForce, Pose, Velocity};
use crate::drag_closure::GasProperties;
use crate::fitted_range::FittedRange;
use crate::force_model::{ForceModel, Refusal};
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::exchange_sums::ParticleTerm;
use crate::hydrodynamics::{CoupledParticles, Coupling, CouplingMode, SlipState, add_explicit_reaction, append_table, with_first_rows};
use crate::particle_arrays::PARTICLE_CHUNK;
use crate::rotational_torque::relative_rotation;
use crate::schedule::{Phase, StepBuilder};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Oesterlé & Bui Dinh (1998) measured spinning spheres at `10 < Re_p < 140`.
pub const OESTERLE_BUI_DINH_RANGE: FittedRange = FittedRange {
    low: 10.0,
    high: 140.0,
    source: "Oesterlé & Bui Dinh (1998)",
    key: "oesterle_bui_dinh",
};

/// Which law gives the rotational lift coefficient `C_LR(Γ, Re_p)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MagnusClosure {
    /// Rubinow & Keller (1961), creeping flow: `C_LR = 2Γ`.
    RubinowKeller,
    /// Oesterlé & Bui Dinh (1998): `C_LR = 0.45 + (2Γ − 0.45) exp(−0.075 Γ^0.4 Re_p^0.7)`.
    OesterleBuiDinh,
}

impl MagnusClosure {
    /// `C_LR` at spin ratio `spin_ratio` `Γ ≥ 0` and particle Reynolds number `reynolds`.
    pub fn coefficient(&self, spin_ratio: f64, reynolds: f64) -> f64 {
        match self {
            Self::RubinowKeller => 2.0 * spin_ratio,
            Self::OesterleBuiDinh => {
                0.45 + (2.0 * spin_ratio - 0.45) * (-0.075 * spin_ratio.powf(0.4) * reynolds.powf(0.7)).exp()
            }
        }
    }
}

/// The Magnus-lift model of a run, as the scenario gives it under `gas.forces.magnus_lift`.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnusLiftModel {
    /// The coefficient law.
    pub closure: MagnusClosure,
}

impl MagnusLiftModel {
    /// Magnus lift on a particle of volume-equivalent diameter `diameter` in gas `gas`, slipping
    /// at `slip` `v' = u_f − v_p` and turning at `rotation` `Ω` relative to the gas:
    /// `F_M = (π/8) ρ_f d² |v'| C_LR(Γ, Re_p) (Ω × v_r)/|Ω|` with `v_r = −v'`. Zero without slip
    /// or without rotation.
    pub fn force(&self, gas: &GasProperties, diameter: f64, slip: DVec3, rotation: DVec3) -> DVec3 {
        let (speed, spin) = (slip.length(), rotation.length());
        if speed == 0.0 || spin == 0.0 {
            return DVec3::ZERO;
        }
        let spin_ratio = diameter * spin / (2.0 * speed);
        let reynolds = gas.density * speed * diameter / gas.viscosity;
        let coefficient = self.closure.coefficient(spin_ratio, reynolds);
        PI / 8.0 * gas.density * diameter * diameter * speed * coefficient * rotation.cross(-slip) / spin
    }
}

impl ForceModel for MagnusLiftModel {
    fn describe(&self) -> String {
        match self.closure {
            MagnusClosure::RubinowKeller => "Magnus lift, Rubinow & Keller (1961): C_LR = 2Γ".into(),
            MagnusClosure::OesterleBuiDinh => {
                "Magnus lift, Oesterlé & Bui Dinh (1998): C_LR = 0.45 + (2Γ − 0.45) exp(−0.075 Γ^0.4 Re_p^0.7)".into()
            }
        }
    }

    fn check(&self) -> Vec<Refusal> {
        Vec::new()
    }

    fn install(&self, world: &mut World, step: &mut StepBuilder) {
        world.insert_resource(*self);
        step.add_coupled(Phase::Hydrodynamics, compute_magnus_lift);
    }

    fn fitted_range(&self) -> Option<FittedRange> {
        (self.closure == MagnusClosure::OesterleBuiDinh).then_some(OESTERLE_BUI_DINH_RANGE)
    }
}

/// Magnus lift on every particle, added to `HydroForce.lift`; in two-way coupling its reaction
/// `−F_M / V_cell` goes to the explicit force of the cells the drag read, summed exactly.
pub fn compute_magnus_lift(
    mut particles: Query<(&Pose, &Velocity, &SlipState, &mut HydroForce)>,
    coupled: CoupledParticles,
    settings: Res<GasSettings>,
    coupling: Res<Coupling>,
    model: Res<MagnusLiftModel>,
    mut gas: ResMut<GasFields>,
) {
    let properties = settings.properties();
    let fields = &*gas;
    let mut per_particle: Vec<ParticleTerm<3>> = Vec::new();
    let tables = particles.contiguous_iter_mut().expect("particle components are table-stored");
    for (start, (poses, velocities, states, mut hydro)) in with_first_rows(tables, |(poses, ..)| poses.len()) {
        let chunk: Vec<ParticleTerm<3>> = (poses, velocities, states, hydro.bypass_change_detection())
            .into_par_iter()
            .enumerate()
            .with_min_len(PARTICLE_CHUNK)
            .map(|(r, (pose, velocity, state, hydro))| {
                if !coupled.couples(start + r) {
                    return None;
                }
                let rotation = relative_rotation(velocity.angular, fields.cell_vorticity(state.gas.cell));
                let force = model.force(&properties, state.diameter, state.gas.slip, rotation);
                hydro.lift += force;
                Some((pose.position, force.to_array()))
            })
            .collect();
        append_table(&mut per_particle, chunk);
    }
    if coupling.mode == CouplingMode::TwoWay {
        add_explicit_reaction(gas.as_mut(), coupling.interpolation, &per_particle, coupled.group());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const AIR: GasProperties = GasProperties {
        density: 1.2,
        viscosity: 1.8e-5,
    };

    /// Rubinow & Keller's creeping-flow lift `F = (π/8) ρ d³ ω × v` of a sphere spinning at `ω`
    /// and moving at `v` through still gas, hand-written: a few roundings (1e-14 relative).
    #[test]
    fn rubinow_keller_is_the_creeping_flow_lift() {
        let model = MagnusLiftModel {
            closure: MagnusClosure::RubinowKeller,
        };
        let d: f64 = 0.003;
        for (omega, v) in [
            (DVec3::new(0.0, 0.0, 50.0), DVec3::new(0.3, 0.0, 0.0)),
            (DVec3::new(12.0, -7.0, 3.0), DVec3::new(-0.1, 0.4, 0.25)),
        ] {
            let want = PI / 8.0 * AIR.density * d.powi(3) * omega.cross(v);
            let got = model.force(&AIR, d, -v, omega);
            assert!((got - want).length() <= 1e-14 * want.length(), "{got} vs {want}");
        }
    }

    /// A sphere moving along +x through still gas with its spin along +z is pushed along +y
    /// (`ω × v`: the Magnus effect of a ball with topspin drops it, with backspin lifts it), and
    /// the force is square to both the spin and the slip.
    #[test]
    fn lift_is_across_spin_and_slip() {
        let model = MagnusLiftModel {
            closure: MagnusClosure::OesterleBuiDinh,
        };
        let f = model.force(&AIR, 0.003, DVec3::new(-2.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 400.0));
        assert!(f.y > 0.0 && f.x == 0.0 && f.z == 0.0, "{f}");
        let (slip, spin) = (DVec3::new(0.3, -1.1, 0.7), DVec3::new(-90.0, 20.0, 310.0));
        let g = model.force(&AIR, 0.003, slip, spin);
        assert!(g.dot(slip).abs() <= 1e-12 * g.length() * slip.length());
        assert!(g.dot(spin).abs() <= 1e-12 * g.length() * spin.length());
    }

    /// The fit at hand-worked points (Python's `math`, 16 digits), and its creeping-flow limit:
    /// at `Re_p = 1e-6` the exponential is `1 − 0.075 Γ^0.4 Re^0.7`, 4e-6 below one at Γ = 1, so
    /// the fit lies within 1e-5 of Rubinow & Keller's `2Γ`.
    #[test]
    fn oesterle_fit_at_hand_worked_points() {
        let fit = MagnusClosure::OesterleBuiDinh;
        for (gamma, re, want) in [
            (1.0, 100.0, 0.6855905607581614),
            (0.5, 20.0, 0.7962437065081143),
            (3.0, 140.0, 0.5872183001967671),
            (0.2, 10.0, 0.40895924182350485),
        ] {
            let got = fit.coefficient(gamma, re);
            assert!((got - want).abs() <= 1e-14, "Γ {gamma}, Re {re}: {got} vs {want}");
        }
        let creeping = fit.coefficient(1.0, 1e-6);
        assert!((creeping - 2.0).abs() <= 1e-5, "{creeping}");
    }

    /// No slip or no rotation relative to the gas: no force (not NaN).
    #[test]
    fn no_slip_or_no_spin_no_force() {
        let model = MagnusLiftModel {
            closure: MagnusClosure::OesterleBuiDinh,
        };
        assert_eq!(model.force(&AIR, 0.003, DVec3::ZERO, DVec3::new(0.0, 0.0, 100.0)), DVec3::ZERO);
        assert_eq!(model.force(&AIR, 0.003, DVec3::new(1.0, 0.0, 0.0), DVec3::ZERO), DVec3::ZERO);
    }
}
