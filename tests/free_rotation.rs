//! Torque-free rotation of a rod and of a sphere (SPEC §3: "A free tumbling rod must keep its
//! kinetic energy and angular momentum to better than 1e-6 relative over 1e5 steps").
//!
//! Independent answers. For a symmetric top with body inertia `diag(I_t, I_t, I_a)` and no
//! torque, `L` is constant, and with `I⁻¹ = 1/I_t + (1/I_a − 1/I_t) u uᵀ` the angular velocity is
//! `ω = L/I_t + (1/I_a − 1/I_t)(L·u) u`, so the axis moves as `du/dt = ω × u = (L/I_t) × u`: it
//! precesses about `L` at the fixed rate `|L|/I_t` on a cone of constant half-angle, and
//! `L·u` (hence the kinetic energy `½ L·ω`) is constant. The whole orientation (including the spin
//! about the axis) is also checked against a fine fourth-order Runge–Kutta integration of the
//! quaternion equation `q̇ = ½ ω q`, `ω = I⁻¹(q) L`, written here and sharing nothing with the
//! model's closed-form rotor. A sphere (`I_a = I_t`) has `ω = L/I` constant and turns about it
//! uniformly.
//!
//! Tolerances: the SPEC's 1e-6 for energy and momentum and the brief's 1e-6 for the precession.
//! The model's rotor is exact for free motion, so only rounding (≈ 1e-16 per step, ≈ 1e-11 after
//! 1e5 steps) should show; the RK4 reference (step dt/4, ω dt/4 ≤ 4e-4) is accurate to ≈ 1e-12.

use glam::{DQuat, DVec3};
use spheroflow::input::scenario::{ContactSpec, CreationSpec, ExplicitParticle, ParticleSpec, Scenario};
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::shape::MassProperties;
use std::f64::consts::TAU;
use std::path::Path;

const DT: f64 = 1.0e-5;
const STEPS: usize = 100_000;
/// Steps between samples of the precession angle (it advances ≤ 0.02 rad per sample).
const SAMPLE: usize = 10;

/// A particle alone at the centre of a 1 m box without gravity: it never reaches a wall.
/// The stiffness only matters to the validator's steps-per-collision rule (there are no contacts).
fn lone_particle(length: f64, diameter: f64, stiffness: f64, axis: DVec3, angular_velocity: DVec3) -> Simulation {
    let contact = ContactSpec {
        normal_stiffness: stiffness,
        tangential_stiffness: None,
        restitution: 0.43,
        friction: 0.46,
        rolling_friction: 0.46,
    };
    let scenario = Scenario {
        gravity: DVec3::ZERO,
        ..Scenario::new(
            DVec3::ONE,
            ParticleSpec::spherocylinders(
                CreationSpec::Explicit {
                    particles: vec![ExplicitParticle {
                        position: DVec3::splat(0.5),
                        axis,
                        velocity: DVec3::ZERO,
                        angular_velocity,
                    }],
                },
                length,
                diameter,
                1395.0,
            ),
            contact,
            DT,
            1.0,
        )
    };
    let plan = validate(scenario, Path::new("inline.ron")).expect("valid scenario");
    Simulation::new(plan, 1).expect("simulation")
}

/// `ω = I⁻¹ L` for orientation `q` (lab frame).
fn omega(q: DQuat, l: DVec3, m: &MassProperties) -> DVec3 {
    let u = q * DVec3::Z;
    l / m.transverse + (1.0 / m.axial - 1.0 / m.transverse) * l.dot(u) * u
}

/// Classical RK4 for `q̇ = ½ (0, ω) q`, `ω = I⁻¹(q) L`, over `steps` steps of `h`.
fn rk4_orientation(mut q: DQuat, l: DVec3, m: &MassProperties, h: f64, steps: usize) -> DQuat {
    let rate = |q: DQuat| {
        let w = omega(q.normalize(), l, m);
        DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * q * 0.5
    };
    for _ in 0..steps {
        let k1 = rate(q);
        let k2 = rate(q + k1 * (0.5 * h));
        let k3 = rate(q + k2 * (0.5 * h));
        let k4 = rate(q + k3 * h);
        q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    q.normalize()
}

/// Paper rod (L = 12 mm, 2R = 3 mm, k_n = 1e4 N/m) tumbling with a generic angular velocity
/// (not along a principal axis: 150 rad/s about the rod axis plus 36 rad/s across it, so that
/// `L` lies 1.10 rad from the axis, `I_t/I_a ≈ 10`) for 1e5 steps of 1e-5 s.
///
/// Checks, each to 1e-6 relative (see the module comment for why so much margin is expected):
/// kinetic energy `½ L·ω` and lab-frame angular momentum constant; the angle between `u` and `L`
/// constant; the azimuth of `u` about `L` advancing at `|L|/I_t` (about 33 rad in all, checked at
/// every sample); and the whole orientation after 1 s equal to the RK4 reference (the body x
/// axis, which also follows the spin about `u`, to 1e-6).
#[test]
fn tumbling_rod_precesses_as_a_symmetric_top() {
    let axis = DVec3::new(1.0, 2.0, 3.0).normalize();
    let across = DVec3::new(40.0, -25.0, 90.0);
    let w0 = 150.0 * axis + 0.4 * (across - across.dot(axis) * axis);
    let mut sim = lone_particle(0.012, 0.003, 1.0e4, axis, w0);
    let mass = sim.plan.mass;
    let first = sim.snapshot()[0];
    let (q0, l0) = (first.pose.orientation, first.angular_momentum);
    let e0 = sim.energy().kinetic();
    let l_hat = l0.normalize();
    // An orthonormal frame (e1, e2) normal to L for the azimuth.
    let e1 = (axis - axis.dot(l_hat) * l_hat).normalize();
    let e2 = l_hat.cross(e1);
    let cone = axis.dot(l_hat).acos();
    let rate = l0.length() / mass.transverse;
    eprintln!("rod: cone half-angle {cone:.4} rad");
    assert!(cone > 0.3 && cone < 1.3, "the test wants a generic tumble; cone half-angle {cone}");

    let (mut azimuth, mut last) = (0.0_f64, 0.0_f64);
    let (mut worst_energy, mut worst_momentum, mut worst_cone, mut worst_azimuth) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for step in 1..=STEPS {
        sim.step();
        if step % SAMPLE != 0 {
            continue;
        }
        let p = sim.snapshot()[0];
        let t = step as f64 * DT;
        let u = p.pose.axis();
        worst_energy = worst_energy.max((sim.energy().kinetic() / e0 - 1.0).abs());
        worst_momentum = worst_momentum.max((p.angular_momentum - l0).length() / l0.length());
        worst_cone = worst_cone.max((u.dot(l_hat).clamp(-1.0, 1.0).acos() / cone - 1.0).abs());
        let phi = u.dot(e2).atan2(u.dot(e1));
        let mut turn = phi - last;
        turn -= TAU * (turn / TAU).round();
        azimuth += turn;
        last = phi;
        worst_azimuth = worst_azimuth.max((azimuth / (rate * t) - 1.0).abs());
    }
    eprintln!(
        "rod: |L|/I_t = {rate:.6} rad/s, azimuth after 1 s {azimuth:.9} rad; worst relative errors: \
         energy {worst_energy:.2e}, momentum {worst_momentum:.2e}, cone angle {worst_cone:.2e}, azimuth {worst_azimuth:.2e}"
    );
    assert!(worst_energy < 1e-6, "kinetic energy drifted by {worst_energy:.3e}");
    assert!(worst_momentum < 1e-6, "angular momentum drifted by {worst_momentum:.3e}");
    assert!(worst_cone < 1e-6, "angle between u and L changed by {worst_cone:.3e}");
    assert!(worst_azimuth < 1e-6, "precession rate off by {worst_azimuth:.3e}");

    let reference = rk4_orientation(q0, l0, &mass, 0.25 * DT, 4 * STEPS);
    let q = sim.snapshot()[0].pose.orientation;
    let body_x = (q * DVec3::X - reference * DVec3::X).length();
    let body_z = (q * DVec3::Z - reference * DVec3::Z).length();
    eprintln!("rod: orientation after 1 s differs from RK4 by {body_x:.2e} (body x), {body_z:.2e} (axis)");
    assert!(
        body_x < 1e-6 && body_z < 1e-6,
        "orientation off the RK4 reference: {body_x:.3e}, {body_z:.3e}"
    );
}

/// A sphere (length = diameter = 3 mm; k_n = 1e3 N/m only so that the validator accepts
/// dt = 1e-5 s for this lighter particle): `I_a = I_t`, so `ω = L/I` must stay constant (to 1e-12
/// relative: rounding only) and the body turn uniformly about `ω̂` by `|ω| t` (checked on a body
/// vector normal to `ω` after 1e5 steps, 1e-6 relative to the total angle of 110 rad), and the
/// kinetic energy keep to 1e-6.
#[test]
fn sphere_spins_at_constant_angular_velocity() {
    let w0 = DVec3::new(30.0, -70.0, 80.0);
    let mut sim = lone_particle(0.003, 0.003, 1.0e3, DVec3::new(0.3, -0.2, 1.0), w0);
    let first = sim.snapshot()[0];
    let e0 = sim.energy().kinetic();
    let w_hat = w0.normalize();
    // A body-fixed vector normal to ω, and its frame normal to ω.
    let b_body = first.pose.orientation.inverse() * w_hat.any_orthonormal_vector();
    let e1 = w_hat.any_orthonormal_vector();
    let e2 = w_hat.cross(e1);
    let (mut angle, mut last, mut worst_omega, mut worst_energy) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for step in 1..=STEPS {
        sim.step();
        if step % SAMPLE != 0 {
            continue;
        }
        let p = sim.snapshot()[0];
        worst_omega = worst_omega.max((p.velocity.angular - w0).length() / w0.length());
        worst_energy = worst_energy.max((sim.energy().kinetic() / e0 - 1.0).abs());
        let b = p.pose.orientation * b_body;
        let phi = b.dot(e2).atan2(b.dot(e1));
        let mut turn = phi - last;
        turn -= TAU * (turn / TAU).round();
        angle += turn;
        last = phi;
    }
    let expected = w0.length() * STEPS as f64 * DT;
    eprintln!("sphere: turned {angle:.9} rad, expected {expected:.9}; worst |Δω|/|ω| {worst_omega:.2e}, energy {worst_energy:.2e}");
    assert!(worst_omega < 1e-12, "ω changed by {worst_omega:.3e} relative");
    assert!(worst_energy < 1e-6, "kinetic energy changed by {worst_energy:.3e}");
    assert!((angle / expected - 1.0).abs() < 1e-6, "turned {angle} rad, expected {expected}");
}
