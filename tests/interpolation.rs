//! The gas read at the particles and the reaction spread back, with either method of
//! `gas.interpolation`: what the gas receives is exactly what the particles feel.
//!
//! After a coupling step of a bubbling column of 300 rods, every particle's drag coefficient
//! `K_p = F_D · v' / |v'|²` (the drag lies along its slip `v'`) and lift `F_L` are read back. The
//! exchange must then hold, summed over the cells, `Σ β V = Σ K_p`, `Σ (β u_p) V = Σ K_p v_p` and
//! `Σ f_explicit V = −Σ F_L`. The trilinear weights sum to 1 (`systems/src/interpolation.rs`), so
//! spreading changes where the reaction goes and not how much of it there is. The allowance, 1e-12
//! of the totals, is the rounding of a few hundred additions. The two methods must also differ, or
//! the option did nothing.

use glam::DVec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::components::{HydroForce, Pose, Velocity};
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::hydrodynamics::{Coupling, LocalGas, SlipState};
use std::path::Path;

fn scenario(interpolation: &str) -> String {
    format!(
        r#"
Scenario(
    domain: DomainSpec(size: (0.06, 0.045, 0.15)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 300, region: Some(RegionSpec(min: (0.0, 0.0, 0.0), max: (0.06, 0.045, 0.06))), seed: 3),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.01,
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.0, interpolation: {interpolation}, forces: (lift: Some((closure: Zastawny(())))))),
)
"#
    )
}

/// `(Σ β V, Σ (β u_p) V, Σ f_explicit V)` of the exchange and `(Σ K_p, Σ K_p v_p, −Σ F_L)` of the
/// particles, right after the 20th coupling step.
fn totals(interpolation: &str) -> ([f64; 7], [f64; 7]) {
    let path = Path::new("interpolation.ron");
    let plan = validate(parse_scenario(&scenario(interpolation), path).unwrap(), path).unwrap();
    let mut sim = Simulation::new(plan, 2).unwrap();
    // Coupling steps are steps 0, 10, 20, …: after 191 steps the last one was the step just
    // taken, so the positions and the gas are those the drag saw.
    for _ in 0..191 {
        sim.step();
    }
    let world = sim.world_mut();
    let mut query = world.query::<(&Pose, &Velocity, &HydroForce, &SlipState)>();
    let world = &*world;
    let gas = world.resource::<GasFields>();
    let method = world.resource::<Coupling>().interpolation;
    let volume = gas.grid.cell_volume();
    let ex = &gas.exchange;
    let beta: f64 = ex.beta.iter().sum::<f64>() * volume;
    let beta_velocity: DVec3 = ex.beta_velocity.iter().copied().sum::<DVec3>() * volume;
    let explicit: DVec3 = ex.explicit_force.iter().copied().sum::<DVec3>() * volume;
    let mut particles = (0.0, DVec3::ZERO, DVec3::ZERO);
    for (pose, velocity, hydro, state) in query.iter(world) {
        let slip = state.gas.slip;
        let k = hydro.drag.dot(slip) / slip.length_squared();
        // The particle velocity the drag saw: the gas it read, less the slip (positions have not
        // moved since; the second half kick changed the velocity).
        let (read, _) = LocalGas::read(gas, method, pose, velocity);
        let seen = velocity.linear + read.slip - slip;
        particles.0 += k;
        particles.1 += k * seen;
        particles.2 -= hydro.lift;
    }
    (
        [
            beta,
            beta_velocity.x,
            beta_velocity.y,
            beta_velocity.z,
            explicit.x,
            explicit.y,
            explicit.z,
        ],
        [
            particles.0,
            particles.1.x,
            particles.1.y,
            particles.1.z,
            particles.2.x,
            particles.2.y,
            particles.2.z,
        ],
    )
}

#[test]
fn the_gas_receives_what_the_particles_feel() {
    let mut drag = Vec::new();
    for method in ["CentreCell", "Trilinear"] {
        let (gas, particles) = totals(method);
        let names = ["Σ β V", "Σ β u_p V (x)", "(y)", "(z)", "Σ f_explicit V (x)", "(y)", "(z)"];
        let scale = [
            gas[0],
            gas[3].abs(),
            gas[3].abs(),
            gas[3].abs(),
            gas[6].abs(),
            gas[6].abs(),
            gas[6].abs(),
        ];
        for k in 0..7 {
            assert!(
                (gas[k] - particles[k]).abs() <= 1e-12 * scale[k],
                "{method}, {}: gas {} against particles {}",
                names[k],
                gas[k],
                particles[k]
            );
        }
        assert!(gas[0] > 0.0 && gas[6].abs() > 0.0, "{method}: no drag or lift to compare: {gas:?}");
        drag.push(gas[0]);
    }
    assert_ne!(drag[0], drag[1], "the two methods gave the same drag");
}
