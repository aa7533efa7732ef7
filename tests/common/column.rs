//! The column the force-model tests hold their particles in (tests/lift_torque.rs,
//! tests/rotational_torque.rs, tests/magnus_lift.rs, tests/held_rod_drag.rs, tests/force_models.rs): 0.06 × 0.06 × 0.30 m in cells of 15 mm
//! (4 × 4 × 20), laminar gas rising from the distributor, the paper's contact law, steps of
//! 1e-5 s and the gas every 10 of them.

use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::Simulation;
use std::path::Path;

/// The paper's rod (L = 12 mm, 2R = 3 mm), as a scenario's `shape`.
pub const PAPER_ROD: &str = "Spherocylinder(length: 0.012, diameter: 0.003)";

/// The column's scenario: `particles` (a list of `ExplicitParticle`s) of `shape` at ρ_p = 1395
/// kg/m³, gas rising at `inflow` (m/s) with the further gas keys `gas_keys`, and `extra` scenario
/// keys (a line of them, each ending in a comma).
pub fn column(shape: &str, particles: &str, inflow: f64, gas_keys: &str, extra: &str) -> String {
    format!(
        r#"
Scenario(
    domain: DomainSpec(size: (0.06, 0.06, 0.30)),
    particles: ParticleSpec(
        shape: {shape},
        density: 1395.0,
        creation: Explicit(particles: [{particles}]),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46),
    time_step: 1.0e-5,
    end_time: 1.0,
    {extra}
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: {inflow}, turbulence: Laminar, pressure_tolerance: 1e-10, {gas_keys})),
)
"#
    )
}

/// The simulation of scenario text `text`, on `threads` threads.
pub fn simulation(text: &str, threads: usize) -> Simulation {
    let path = Path::new("column.ron");
    let plan = validate(parse_scenario(text, path).unwrap(), path).unwrap();
    Simulation::new(plan, threads).unwrap()
}
