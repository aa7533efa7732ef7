//! Head-on collisions recover the coefficient of restitution the scenario asks for (SPEC §2).
//!
//! Independent answer: the clamped linear spring–dashpot `m* ẍ = −max(k x + η ẋ, 0)` is a damped
//! oscillator of natural frequency `ω₀ = √(k/m*)` and damping ratio `ζ = η / (2 √(m* k))` until
//! the force reaches zero, which happens at phase `θ = acos(2ζ² − 1)` of the damped oscillation
//! (`ω_d t = θ`, `ω_d = ω₀ √(1 − ζ²)`); the separation speed then is `v₀ exp(−ζ θ / √(1 − ζ²))`
//! and the force stays zero (overlap shrinking at constant speed keeps `k x + η ẋ < 0`). So
//!
//! `e(ζ) = exp(−ζ acos(2ζ² − 1) / √(1 − ζ²))`,   contact (force) duration `t_f = θ / ω_d`.
//!
//! These tests compute `e(ζ)` and its inverse with their own code ([`rebound`], [`zeta_for`]),
//! not the model's.
//!
//! Time step. The dashpot force jumps to `η v₀` when contact begins, between two steps, so the
//! velocity-Verlet rebound carries a first-order error whose sign depends on where in a step the
//! contact begins. A one-dimensional replica of the scheme (half kick, drift, force from the new
//! position and the half-step velocity, half kick), swept over all entry phases, gives these
//! worst-case relative errors of `e` for the paper particle (k_n = 1e4 N/m):
//!
//! | dt     | pair, e = 0.43 | wall, e = 0.43 | flat rod (√2 ζ), e = 0.43 | any, e = 0.9 |
//! |--------|----------------|----------------|---------------------------|--------------|
//! | 1e-5 s | −5.7 %…+3.1 %  | −4.1 %…+2.1 %  | −8.6 %…+3.7 %             | ≤ 0.8 %      |
//! | 1e-6 s | −0.6 %…+0.3 %  | −0.4 %…+0.2 %  | −0.9 %…+0.3 %             | ≤ 0.07 %     |
//! | 2e-7 s | −0.12 %…+0.06 %| −0.08 %…+0.04 %| −0.18 %…+0.07 %           | ≤ 0.014 %    |
//!
//! At the production step (1e-5 s, about 23 steps per pair collision) a 1 % check would test the
//! step, not the law, and even 1e-6 s leaves no margin for the flat rod; so these tests run at
//! 2e-7 s (about 1150 steps per pair collision), where the discretisation error is at most a fifth
//! of the 1 % tolerance.

use glam::DVec3;
use spheroflow::input::scenario::{ContactSpec, CreationSpec, ExplicitParticle, ParticleSpec, Scenario};
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::{ParticleSnapshot, Simulation};
use spheroflow_systems::contact_law::NormalDamping;
use std::path::Path;

/// Paper particle: total length L (m).
const LENGTH: f64 = 0.012;
/// Paper particle: width 2R (m).
const DIAMETER: f64 = 0.003;
/// Paper particle: density (kg/m³).
const DENSITY: f64 = 1395.0;
/// Normal stiffness (N/m).
const K_N: f64 = 1.0e4;
/// Time step small enough for a 1 % check (see the module comment).
const DT: f64 = 2.0e-7;
/// Approach speed (m/s).
const SPEED: f64 = 0.5;
/// Relative tolerance on `e`.
const TOLERANCE: f64 = 0.01;

/// Rebound of the clamped spring–dashpot with damping ratio `ζ < 1` (module comment).
fn rebound(zeta: f64) -> f64 {
    (-zeta * (2.0 * zeta * zeta - 1.0).acos() / (1.0 - zeta * zeta).sqrt()).exp()
}

/// The damping ratio whose clamped rebound is `e` (bisection; `rebound` falls from 1 to 0).
fn zeta_for(e: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if rebound(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Damping ratio of the logarithmic-decrement formula of SPEC §2.
fn zeta_log(e: f64) -> f64 {
    let ln = e.ln();
    -ln / (std::f64::consts::PI.powi(2) + ln * ln).sqrt()
}

fn scenario(particles: Vec<ExplicitParticle>, e: f64, friction: f64, damping: NormalDamping) -> Scenario {
    let contact = ContactSpec {
        normal_stiffness: K_N,
        tangential_stiffness: None,
        restitution: e,
        friction,
        rolling_friction: 0.0,
    };
    Scenario {
        normal_damping: damping,
        gravity: DVec3::ZERO,
        ..Scenario::new(
            DVec3::splat(0.06),
            ParticleSpec::spherocylinders(CreationSpec::Explicit { particles }, LENGTH, DIAMETER, DENSITY),
            contact,
            DT,
            1.0,
        )
    }
}

/// What one collision did.
struct Outcome {
    /// Particle states once the contact is over.
    after: Vec<ParticleSnapshot>,
    /// Steps at which some contact force was non-zero.
    force_steps: u64,
    /// Mass of one particle (kg).
    mass: f64,
}

/// Run until some contact force has appeared and then been zero for 100 steps.
fn collide(scenario: Scenario) -> Outcome {
    let plan = validate(scenario, Path::new("inline.ron")).expect("valid scenario");
    let mass = plan.mass.mass;
    let mut sim = Simulation::new(plan, 1).expect("simulation");
    let (mut force_steps, mut quiet) = (0u64, 0u64);
    for _ in 0..100_000 {
        sim.step();
        let touching = sim.snapshot().iter().any(|p| p.contact.force != DVec3::ZERO);
        if touching {
            force_steps += 1;
            quiet = 0;
        } else if force_steps > 0 {
            quiet += 1;
            if quiet == 100 {
                return Outcome {
                    after: sim.snapshot(),
                    force_steps,
                    mass,
                };
            }
        }
    }
    panic!("the collision did not end within 100 000 steps");
}

fn particle(position: DVec3, axis: DVec3, velocity: DVec3) -> ExplicitParticle {
    ExplicitParticle {
        position,
        axis,
        velocity,
        angular_velocity: DVec3::ZERO,
    }
}

/// A small gap (m) between the bodies at the start; an odd value so that contact begins at some
/// generic point inside a step.
const GAP: f64 = 1.234_5e-6;

/// Two rods on the line x, ends facing, closing at `SPEED`: `e = −Δv_after / Δv_before`.
fn end_to_end(e: f64, friction: f64, damping: NormalDamping) -> (f64, Outcome) {
    let c = DVec3::splat(0.03);
    let offset = DVec3::X * (0.5 * LENGTH + 0.5 * GAP);
    let particles = vec![
        particle(c - offset, DVec3::X, DVec3::X * (0.5 * SPEED)),
        particle(c + offset, DVec3::X, DVec3::X * (-0.5 * SPEED)),
    ];
    let out = collide(scenario(particles, e, friction, damping));
    let rebound = (out.after[1].velocity.linear - out.after[0].velocity.linear).x / SPEED;
    (rebound, out)
}

/// Two parallel rods (axes along x) side by side in y, closing along y at `SPEED`.
fn side_by_side(e: f64, friction: f64, damping: NormalDamping) -> (f64, Outcome) {
    let c = DVec3::splat(0.03);
    let offset = DVec3::Y * (0.5 * DIAMETER + 0.5 * GAP);
    let particles = vec![
        particle(c - offset, DVec3::X, DVec3::Y * (0.5 * SPEED)),
        particle(c + offset, DVec3::X, DVec3::Y * (-0.5 * SPEED)),
    ];
    let out = collide(scenario(particles, e, friction, damping));
    let rebound = (out.after[1].velocity.linear - out.after[0].velocity.linear).y / SPEED;
    (rebound, out)
}

/// A rod with its axis vertical moving down at `SPEED` onto the floor (one end-sphere contact).
fn end_on_floor(e: f64, friction: f64, damping: NormalDamping) -> (f64, Outcome) {
    let z = 0.5 * (LENGTH - DIAMETER) + 0.5 * DIAMETER + GAP;
    let particles = vec![particle(DVec3::new(0.03, 0.03, z), DVec3::Z, DVec3::Z * -SPEED)];
    let out = collide(scenario(particles, e, friction, damping));
    let rebound = out.after[0].velocity.linear.z / SPEED;
    (rebound, out)
}

/// A rod with its axis horizontal moving down at `SPEED` onto the floor (both end spheres touch).
fn flat_on_floor(e: f64, friction: f64, damping: NormalDamping) -> (f64, Outcome) {
    let particles = vec![particle(DVec3::new(0.03, 0.03, 0.5 * DIAMETER + GAP), DVec3::X, DVec3::Z * -SPEED)];
    let out = collide(scenario(particles, e, friction, damping));
    let rebound = out.after[0].velocity.linear.z / SPEED;
    (rebound, out)
}

fn assert_close(measured: f64, expected: f64, what: &str) {
    let rel = measured / expected - 1.0;
    eprintln!("{what}: e = {measured:.6}, expected {expected:.6}, relative error {rel:+.3e}");
    assert!(
        rel.abs() < TOLERANCE,
        "{what}: measured e = {measured:.6}, expected {expected:.6} (relative error {rel:+.3e})"
    );
}

/// The bodies move only along the collision line: no sideways velocity, no spin.
fn assert_head_on(out: &Outcome, line: DVec3, what: &str) {
    for p in &out.after {
        let v = p.velocity.linear;
        let sideways = (v - v.dot(line) * line).length();
        let spin = p.velocity.angular.length() * 0.5 * LENGTH;
        assert!(
            sideways < 1e-9 * SPEED && spin < 1e-9 * SPEED,
            "{what}: sideways velocity {sideways:.3e} m/s, spin ω L/2 = {spin:.3e} m/s"
        );
    }
}

type Case = fn(f64, f64, NormalDamping) -> (f64, Outcome);

const SINGLE_CONTACT_CASES: [(&str, Case, DVec3); 3] = [
    ("rods end to end", end_to_end, DVec3::X),
    ("rods side by side", side_by_side, DVec3::Y),
    ("rod end-first on the floor", end_on_floor, DVec3::Z),
];

/// (a)–(c) One contact point, default `ExactRestitution` damping: the rebound is the input `e`
/// to 1 % (for e = 0.43 and 0.9), in a pair collision end to end, side by side (m* = m/2) and an
/// end-first wall collision (m* = m). The discretisation error at dt = 2e-7 s is at most 0.12 %
/// (module comment), so 1 % is a test of the law.
///
/// Friction: in a head-on collision through the contact normal the relative velocity at the
/// contact point has no tangential part and no spin, so the Coulomb and rolling terms have nothing
/// to act on; the test runs μ = 0 and μ = 0.46 and requires the same rebound to 1e-12, and
/// checks the bodies neither spin nor move sideways (to 1e-9 of the speed: rounding only).
#[test]
fn single_contact_rebounds_with_input_restitution() {
    for (what, case, line) in SINGLE_CONTACT_CASES {
        for e in [0.43, 0.9] {
            let (frictionless, out) = case(e, 0.0, NormalDamping::ExactRestitution);
            assert_close(frictionless, e, &format!("{what}, e = {e}, μ = 0"));
            assert_head_on(&out, line, what);
            let (rough, out) = case(e, 0.46, NormalDamping::ExactRestitution);
            assert!(
                (rough - frictionless).abs() < 1e-12,
                "{what}, e = {e}: friction changed a head-on rebound from {frictionless} to {rough}"
            );
            assert_head_on(&out, line, what);
        }
    }
}

/// (d) A rod falling flat onto the floor touches it with both end spheres at once. Each is a
/// wall contact with `m* = m` and `η_n = 2 ζ √(m k_n)`, so the rod's centre obeys
/// `m ẍ = −2 k_n x − 2 η_n ẋ` (each force clamped, but both are equal, so the sum clamps when
/// each does): natural frequency `ω₀' = √(2 k_n / m)`, damping ratio
/// `ζ' = 2 η_n / (2 √(2 k_n m)) = √2 ζ`. Hence `e_flat = e(√2 ζ)` with `ζ` the damping ratio of the
/// requested `e` (0.3258 for e = 0.43, 0.8627 for e = 0.9), checked to 1 % (discretisation ≤ 0.18 %).
///
/// The force lasts `t_f = acos(2ζ'² − 1) / (ω₀' √(1 − ζ'²))` (1.817e-4 s for e = 0.43, below
/// the undamped half period `π/ω₀' = 2.313e-4 s`); the count of steps with a force is checked
/// against it to 1 % (one step is 0.11 % of it; the O(dt) shift of the clamp instant is smaller).
/// The rod is symmetric about its centre, so it must not start to turn: `ω L/2 < 1e-9 v`.
#[test]
fn flat_rod_rebounds_with_two_contact_restitution() {
    for e in [0.43, 0.9] {
        let zeta_flat = 2f64.sqrt() * zeta_for(e);
        let (measured, out) = flat_on_floor(e, 0.0, NormalDamping::ExactRestitution);
        assert_close(measured, rebound(zeta_flat), &format!("flat rod, e = {e}"));
        assert_head_on(&out, DVec3::Z, "flat rod");

        let omega0 = (2.0 * K_N / out.mass).sqrt();
        let t_f = (2.0 * zeta_flat * zeta_flat - 1.0).acos() / (omega0 * (1.0 - zeta_flat * zeta_flat).sqrt());
        let duration = out.force_steps as f64 * DT;
        eprintln!("flat rod, e = {e}: force lasted {duration:.5e} s, predicted {t_f:.5e} s");
        assert!(
            (duration / t_f - 1.0).abs() < 0.01,
            "flat rod, e = {e}: force lasted {duration:.4e} s, expected {t_f:.4e} s"
        );
    }
}

/// With `normal_damping: LogarithmicDecrement` the dashpot is `ζ_log = −ln e / √(π² + ln² e)`,
/// which is exact only for an unclamped dashpot; the clamped law then rebounds with `e(ζ_log)`:
/// 0.4951 for e = 0.43 (15 % livelier than asked), 0.9020 for e = 0.9. Checked to 1 % on the
/// single-contact collisions (discretisation ≤ 0.12 %); for e = 0.43 the test also checks that the
/// rebound is *not* the input e, so the two damping choices are really different.
#[test]
fn logarithmic_decrement_rebounds_with_clamped_restitution() {
    for (what, case, line) in SINGLE_CONTACT_CASES {
        for e in [0.43, 0.9] {
            let (measured, out) = case(e, 0.0, NormalDamping::LogarithmicDecrement);
            assert_close(measured, rebound(zeta_log(e)), &format!("{what}, logarithmic decrement, e = {e}"));
            assert_head_on(&out, line, what);
            if e < 0.5 {
                assert!(measured / e - 1.0 > 0.1, "{what}: logarithmic decrement gave {measured}");
            }
        }
    }
}
