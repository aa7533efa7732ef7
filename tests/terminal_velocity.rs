//! A single rod released from rest in still air, with one-way coupling (the gas does not feel the
//! rod) and drag plus the pressure-gradient force only, falls without turning and reaches the
//! terminal velocity the drag closure predicts for its orientation: `K_p(v_t) v_t = (m − ρ_f V) g`
//! (weight minus the buoyancy of the hydrostatic gas pressure), found here by bisection on the
//! closure. Within 1 %: after 6 s the approach `v = v_t tanh(g t / v_t)` of a quadratic drag
//! law leaves 1.6e-3 of v_t for the fastest case (end first, v_t ≈ 16.5 m/s; broadside,
//! v_t ≈ 8 m/s, under 1e-6), and the coupling lag (forces held for 10 DEM steps of 0.1 ms) is
//! negligible at these time scales. With no contacts the stiffness only sets the allowed DEM
//! step, so a soft k_n = 100 N/m allows a 0.1 ms step.

use glam::DVec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::{ParticleInit, Simulation};
use spheroflow_systems::drag_closure::{DragOptions, GasProperties, drag};
use std::path::Path;

const SCENARIO: &str = r#"
Scenario(
    domain: DomainSpec(size: (1.0, 1.0, 100.0)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: Explicit(particles: [ExplicitParticle(position: (0.5, 0.5, 99.9))]),
    ),
    contact: ContactSpec(normal_stiffness: 100.0, restitution: 0.43, friction: 0.46),
    wall_contact: ContactSpec(normal_stiffness: 100.0, restitution: 0.43, friction: 0.46),
    time_step: 1.0e-4,
    end_time: 6.0,
    gas: Some(GasSpec(cell_size: 1.0, inflow_velocity: 0.0, coupling: OneWay, time_step: 1.0e-3, turbulence: Laminar)),
)
"#;

fn predicted_terminal_speed(axis: DVec3) -> f64 {
    let path = Path::new("terminal.ron");
    let plan = validate(parse_scenario(SCENARIO, path).unwrap(), path).unwrap();
    let shape = plan.shape;
    let gas = GasProperties::default();
    let net_weight = (plan.mass.mass - gas.density * shape.volume()) * 9.81;
    let force = |v: f64| {
        drag(&shape, &gas, &DragOptions::default(), axis, DVec3::new(0.0, 0.0, v), 1.0)
            .force
            .z
    };
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < net_weight {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn free_rod_reaches_the_closure_terminal_velocity() {
    let path = Path::new("terminal.ron");
    for axis in [DVec3::X, DVec3::Z, DVec3::new(1.0, 0.0, 1.0).normalize()] {
        let plan = validate(parse_scenario(SCENARIO, path).unwrap(), path).unwrap();
        let steps = plan.steps;
        let start = ParticleInit::at_rest(DVec3::new(0.5, 0.5, 99.9), glam::DQuat::from_rotation_arc(DVec3::Z, axis));
        let mut sim = Simulation::with_particles(plan, &[start], 1).unwrap();
        for _ in 0..steps {
            sim.step();
        }
        let p = sim.snapshot()[0];
        let expected = predicted_terminal_speed(axis);
        let speed = -p.velocity.linear.z;
        eprintln!(
            "axis {axis}: fell {:.2} m, speed {speed:.4} m/s, closure terminal speed {expected:.4} m/s",
            99.9 - p.pose.position.z
        );
        assert!(((speed - expected) / expected).abs() < 0.01, "axis {axis}: {speed} vs {expected}");
        // Drag along the slip and no torque: the rod neither drifts sideways nor turns.
        assert!(p.velocity.linear.truncate().length() < 1e-9 * speed);
        assert!((p.pose.axis() - axis).length() < 1e-9);
    }
}
