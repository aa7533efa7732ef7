//! A fluidised bed: 2 000 paper rods in a 0.075 × 0.075 m column (5 × 5 gas cells of 0.015 m),
//! two-way coupling, inflow 2.89 m/s (the paper's), started from a random insertion with the gas
//! already on; the window WINDOW_START–END follows the start-up (the bed has fallen, compacted
//! and risen into bubbling).
//!
//! 1. **The particles' momentum budget**, exactly: with velocity Verlet the particles' total
//!    momentum changes over a step by `Δt` times the mean of the total force at its two ends;
//!    particle–particle contacts cancel in pairs, so what is left is gravity, the hydrodynamic
//!    forces (drag and `−V∇p`) and the wall and distributor contacts. Summed over the window the
//!    budget must close to round-off: 1e-9 of the momentum the weight imparts over the window.
//! 2. **The gas's momentum budget, on average** (tests/common): the distributor pressure carries
//!    the gas weight, the reaction of all hydrodynamic forces on the particles, the momentum the
//!    gas loses between distributor and outlet, the side-wall shear and the change of the gas's
//!    own momentum over the window. The time-mean residual without the wall shear must lie within
//!    the time-mean of the bound of the distributor pressure's half-cell extrapolation plus the
//!    wall shear itself.
//!
//! Printed, not asserted: the time-mean pressure drop against the weight per area minus
//! buoyancy. Measured in beds of 2 000–8 000 rods (0.06–0.15 m wide) it is 4–12 % below the
//! weight, because the distributor and walls carry that share through contacts (the granular
//! pressure of a bubbling bed of 5 mm particles, and the bed resting on the distributor between
//! slugs in narrow columns); (1) and (2) show that the deficit is carried by contacts and not
//! lost by the coupling.

mod common;

use common::{distributor_pressure, gas_momentum, inflow_voidage, wall_shear};
use glam::DVec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::gas_fields::GasFields;
use std::path::Path;

const WIDTH: f64 = 0.075;
const HEIGHT: f64 = 0.30;
const COUNT: usize = 2000;
const VELOCITY: f64 = 2.89;
const DT: f64 = 1e-5;
const WINDOW_START: f64 = 0.4;
const END: f64 = 1.0;
const RHO: f64 = 1.2;
const G: f64 = 9.81;
const MU: f64 = 1.8e-5;

fn scenario() -> String {
    format!(
        r#"
Scenario(
    domain: DomainSpec(size: ({WIDTH}, {WIDTH}, {HEIGHT})),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: {COUNT}, region: Some(RegionSpec(min: (0.0, 0.0, 0.0), max: ({WIDTH}, {WIDTH}, 0.2))), seed: 5),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: {DT:e},
    end_time: {END},
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: {VELOCITY})),
)
"#
    )
}

/// Total momentum of the particles and the total force on them except gravity.
fn particle_state(sim: &mut Simulation, mass: f64) -> (DVec3, DVec3, DVec3) {
    let snapshot = sim.snapshot();
    let momentum = snapshot.iter().map(|p| mass * p.velocity.linear).sum();
    let hydro = snapshot.iter().map(|p| p.hydro.drag + p.hydro.pressure).sum();
    let contact = snapshot.iter().map(|p| p.contact.force).sum();
    (momentum, hydro, contact)
}

#[test]
fn fluidised_bed_momentum_budgets() {
    let path = Path::new("fluidisation.ron");
    let plan = validate(parse_scenario(&scenario(), path).unwrap(), path).unwrap();
    let (mass, volume) = (plan.mass.mass, plan.shape.volume());
    let mut sim = Simulation::new(plan, 2).unwrap();
    let area = WIDTH * WIDTH;
    let weight = COUNT as f64 * (mass - RHO * volume) * G / area;
    let gravity = DVec3::new(0.0, 0.0, -(COUNT as f64) * mass * G);

    let steps = (END / DT).round() as u64;
    let first = (WINDOW_START / DT).round() as u64;
    let (mut pressure_sum, mut gas_residual_sum, mut bound_sum, mut support_sum, mut samples) = (0.0, 0.0, 0.0, 0.0, 0usize);
    let mut gas_momentum_span: Option<(f64, f64)> = None;
    let (mut impulse, mut start_momentum, mut previous_force) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for step in 1..=steps {
        sim.step();
        if step < first {
            continue;
        }
        let (momentum, hydro, contact) = particle_state(&mut sim, mass);
        let force = hydro + contact + gravity;
        if step == first {
            start_momentum = momentum;
        } else {
            impulse += 0.5 * DT * (previous_force + force);
        }
        previous_force = force;
        if step % 10 == 0 {
            let gas = sim.world().resource::<GasFields>();
            let (inlet, extrapolation) = distributor_pressure(gas);
            pressure_sum += inlet - RHO * G * HEIGHT;
            let solid = COUNT as f64 * volume;
            let budget = RHO * G * (area * HEIGHT - solid) + hydro.z + area * RHO * VELOCITY * VELOCITY * (1.0 - 1.0 / inflow_voidage(gas));
            gas_residual_sum += area * inlet - budget;
            bound_sum += area * extrapolation + wall_shear(gas, MU);
            support_sum += contact.z / area;
            samples += 1;
            let p = gas_momentum(gas, RHO);
            gas_momentum_span.get_or_insert((p, p)).1 = p;
        }
        if step == steps {
            let change = momentum - start_momentum;
            let scale = gravity.length() * (END - WINDOW_START);
            let error = (change - impulse).length() / scale;
            eprintln!("particle momentum change {change} vs impulse {impulse}: {error:e} of the weight's impulse");
            assert!(error < 1e-9, "particle momentum budget off by {error:e}");
        }
    }
    let mean = pressure_sum / samples as f64;
    let (first_momentum, last_momentum) = gas_momentum_span.unwrap();
    let gas_momentum_rate = (last_momentum - first_momentum) / (END - WINDOW_START);
    let gas_residual = gas_residual_sum / samples as f64 - gas_momentum_rate;
    let bound = bound_sum / samples as f64;
    eprintln!(
        "mean ΔP = {mean:.2} Pa over {WINDOW_START}–{END} s, weight − buoyancy {weight:.2} Pa ({:+.2} %), carried by contacts {:.2} Pa; \
         gas budget residual {gas_residual:.2e} N (bound {bound:.2e} N; weight {:.3} N)",
        100.0 * (mean / weight - 1.0),
        support_sum / samples as f64,
        weight * area
    );
    assert!(
        gas_residual.abs() <= bound,
        "gas momentum budget residual {gas_residual} N, bound {bound} N"
    );
}
