//! A rod sliding along its axis on the floor decelerates at `μ g` and stops (SPEC §2, Coulomb cap).
//!
//! Independent answer: a rod lying on the floor under gravity rests on its two end spheres with
//! normal forces summing to `m g` (vertical equilibrium). While it slides, each contact's
//! tangential force is capped at `μ |F_n|` and points against the slip, so the total friction is
//! `μ m g` along `−x` and `ẍ = −μ g` exactly, whatever the split of the load between the ends.
//! (Friction acts at the contact points, a radius below the centre, so it pitches the rod
//! nose-down: the front end takes `ΔN = μ m g R / (l/2)` more load and the rear end as much less,
//! 15 % of `m g` for μ = 0.46 — the sum, and so the deceleration, is unchanged.) Rolling friction
//! only adds torques, which the floor answers with the same kind of load shift.
//!
//! Velocity Verlet is exact for a constant acceleration, so in steady sliding the slope of
//! `v(t)` should equal `μ g` to rounding; the 1 % tolerance of the brief leaves room for the
//! pitch and bounce transient the sudden friction starts (decayed within a few ms, and kept out
//! of the fit window).
//!
//! Start: at rest vertically, at the equilibrium overlap `δ = m g / (2 k_n)` per end (5.3e-8 m),
//! with the previous-step contact force set to `m g` upwards so that the first half kick is in
//! balance; given `v₀ = 0.2 m/s` along its axis (+x).

use glam::{DQuat, DVec3};
use spheroflow::input::scenario::{ContactSpec, CreationSpec, ExplicitParticle, ParticleSpec, Scenario};
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::{ParticleInit, Simulation};
use spheroflow_systems::components::ContactForce;
use spheroflow_systems::contact_law::RollingModel;
use std::path::Path;

const LENGTH: f64 = 0.012;
const DIAMETER: f64 = 0.003;
const K_N: f64 = 1.0e4;
const G: f64 = 9.81;
const DT: f64 = 1.0e-5;
const V0: f64 = 0.2;
/// Start of the fit window: the bounce and pitch transients (periods 0.46 and 0.34 ms, damping
/// ratios √2 ζ = 0.45 and ζ √(2 m (l/2)² / I_t) = 0.62) have decayed by far more than 1e3 by then.
const FIT_START: f64 = 0.005;

/// One sample of the sliding rod.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    x: f64,
    v: DVec3,
    spin: f64,
}

/// Slide the paper rod with friction `mu` and rolling friction `mu_r` (model `rolling`) until
/// `extra` seconds after the analytic stop time; one sample per step.
fn slide(mu: f64, mu_r: f64, rolling: RollingModel, extra: f64) -> (Vec<Sample>, Wall) {
    let contact = ContactSpec {
        normal_stiffness: K_N,
        tangential_stiffness: None,
        restitution: 0.43,
        friction: mu,
        rolling_friction: mu_r,
    };
    let r = 0.5 * DIAMETER;
    let scenario = Scenario {
        rolling,
        gravity: DVec3::new(0.0, 0.0, -G),
        ..Scenario::new(
            DVec3::new(0.1, 0.04, 0.04),
            // Only for validation; the particle is placed below with `with_particles`.
            ParticleSpec::spherocylinders(
                CreationSpec::Explicit {
                    particles: vec![ExplicitParticle {
                        position: DVec3::new(0.03, 0.02, r),
                        axis: DVec3::X,
                        velocity: DVec3::ZERO,
                        angular_velocity: DVec3::ZERO,
                    }],
                },
                LENGTH,
                DIAMETER,
                1395.0,
            ),
            contact,
            DT,
            1.0,
        )
    };
    let plan = validate(scenario, Path::new("inline.ron")).expect("valid scenario");
    let m = plan.mass.mass;
    let law = plan.laws.wall;
    let wall = Wall {
        mass: m,
        tangential_stiffness: law.tangential_stiffness,
        tangential_damping: law.tangential_damping_ratio * 2.0 * law.damping_ratio * (m * K_N).sqrt(),
    };
    let overlap = m * G / (2.0 * K_N);
    let init = ParticleInit {
        velocity: DVec3::X * V0,
        contact: ContactForce {
            force: DVec3::Z * (m * G),
            torque: DVec3::ZERO,
        },
        ..ParticleInit::at_rest(DVec3::new(0.03, 0.02, r - overlap), DQuat::from_rotation_arc(DVec3::Z, DVec3::X))
    };
    let mut sim = Simulation::with_particles(plan, &[init], 1).expect("simulation");
    let steps = ((V0 / (mu * G) + extra) / DT).ceil() as usize;
    let mut samples = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step();
        let p = sim.snapshot()[0];
        samples.push(Sample {
            t: sim.time(),
            x: p.pose.position.x,
            v: p.velocity.linear,
            spin: p.velocity.angular.length(),
        });
    }
    (samples, wall)
}

/// The rod's mass and the floor's tangential spring and dashpot per contact.
struct Wall {
    mass: f64,
    /// `k_t` (N/m).
    tangential_stiffness: f64,
    /// `η_t = η_n = 2 ζ √(m k_n)` (N s/m).
    tangential_damping: f64,
}

/// Least-squares slope of `v_x(t)`.
fn slope(samples: &[Sample]) -> f64 {
    let n = samples.len() as f64;
    let mt = samples.iter().map(|s| s.t).sum::<f64>() / n;
    let mv = samples.iter().map(|s| s.v.x).sum::<f64>() / n;
    let sxy: f64 = samples.iter().map(|s| (s.t - mt) * (s.v.x - mv)).sum();
    let sxx: f64 = samples.iter().map(|s| (s.t - mt).powi(2)).sum();
    sxy / sxx
}

/// Checks one run: deceleration `μ g` to 1 % over the window from `FIT_START` until the speed
/// falls to 10 % of `v₀`; then the stop.
///
/// Stopping. Coulomb sliding would end at `t = v₀/(μ g)`. The model's trial force
/// `−k_t δ_t − η_t v_t` includes a dashpot, and once the slip speed falls below about
/// `τ μ g` (`τ = η_t / k_t` ≈ 2.3e-4 s, so ≈ 1e-3 m/s) it no longer exceeds the cap: the contacts
/// stick and the last slip dies away through the overdamped spring–dashpot on the time scale
/// `τ`. So the rod must stop (first `v_x ≤ 0`) between `v₀/(μ g)` and `v₀/(μ g) + 3τ`.
/// Afterwards each end's tangential spring holds at most the stretch `μ N_end / k_t` (`N_end` <
/// `m g`), which may relax by moving the rod back, at a speed no more than the largest spring
/// force over the dashpot, `μ m g / η_t`; then it must be at rest. The test requires: no backward
/// motion beyond `μ m g / k_t` (≈ 1e-7 m, a millionth of the sliding distance), no speed above
/// `μ m g / η_t` (≈ 5e-4 m/s) after the stop, and below 1e-6 m/s 20 ms later (≈ 90 τ).
fn check(mu: f64, mu_r: f64, rolling: RollingModel) {
    let what = format!("μ = {mu}, μ_r = {mu_r} ({rolling:?})");
    let (samples, wall) = slide(mu, mu_r, rolling, 0.03);
    let (m, k_t, eta_t) = (wall.mass, wall.tangential_stiffness, wall.tangential_damping);
    let end = samples.iter().position(|s| s.v.x < 0.1 * V0).expect("the rod slows down");
    let window: Vec<Sample> = samples[..end].iter().copied().filter(|s| s.t >= FIT_START).collect();
    let a = -slope(&window);
    let rel = a / (mu * G) - 1.0;
    // Largest departure of v from the fitted line over the window: steady sliding.
    let (t0, v0) = (window[0].t, window[0].v.x);
    let wobble = window.iter().map(|s| (s.v.x - (v0 - a * (s.t - t0))).abs()).fold(0.0, f64::max);
    eprintln!(
        "{what}: deceleration {a:.6} m/s², μ g = {:.6}, relative error {rel:+.2e}; largest departure from the line {wobble:.2e} m/s",
        mu * G
    );
    assert!(rel.abs() < 0.01, "{what}: deceleration {a} m/s², expected μ g = {}", mu * G);

    // The stop: the first sample with v_x ≤ 0 (the slide is over), near the analytic time.
    let stop = samples.iter().position(|s| s.v.x <= 0.0).expect("the rod stops");
    let t_stop = samples[stop].t;
    let predicted = V0 / (mu * G);
    let tau = eta_t / k_t;
    assert!(
        t_stop >= predicted && t_stop <= predicted + 3.0 * tau,
        "{what}: stopped at {t_stop:.6} s; Coulomb sliding stops at {predicted:.6} s, the dashpot may delay it by 3 τ = {:.2e} s",
        3.0 * tau
    );
    let x_stop = samples[stop].x;
    let after = &samples[stop..];
    let back = after.iter().map(|s| x_stop - s.x).fold(0.0, f64::max);
    let fastest = after.iter().map(|s| s.v.length()).fold(0.0, f64::max);
    let last = after.last().unwrap();
    let late = after
        .iter()
        .filter(|s| s.t > t_stop + 0.02)
        .map(|s| s.v.length())
        .fold(0.0, f64::max);
    let bound = mu * m * G / k_t;
    let creep = mu * m * G / eta_t;
    eprintln!(
        "{what}: stopped at {t_stop:.6} s (Coulomb {predicted:.6} s, delay {:.2} τ); crept back {back:.2e} m (bound {bound:.2e}); \
         speed after the stop ≤ {fastest:.2e} m/s (bound {creep:.2e}), after 20 ms ≤ {late:.2e} m/s, final spin {:.2e} rad/s",
        (t_stop - predicted) / tau,
        last.spin
    );
    assert!(
        back < bound,
        "{what}: slid back {back:.3e} m after stopping (tangential spring allows {bound:.3e})"
    );
    assert!(
        fastest < creep,
        "{what}: moved at {fastest:.3e} m/s after stopping (spring relaxation allows {creep:.3e})"
    );
    assert!(late < 1e-6, "{what}: still moving at {late:.3e} m/s 20 ms after stopping");
}

/// μ = 0.3 without rolling friction.
#[test]
fn slides_to_rest_mu_03_no_rolling_friction() {
    check(0.3, 0.0, RollingModel::Epsd2);
}

/// μ = 0.46 (the paper's) without rolling friction.
#[test]
fn slides_to_rest_mu_046_no_rolling_friction() {
    check(0.46, 0.0, RollingModel::Epsd2);
}

/// μ = 0.3 with the default rolling friction model (EPSD2) at the paper's μ_r = 0.46.
#[test]
fn slides_to_rest_mu_03_rolling_friction() {
    check(0.3, 0.46, RollingModel::Epsd2);
}

/// μ = 0.46 with the default rolling friction model (EPSD2) at the paper's μ_r = 0.46.
#[test]
fn slides_to_rest_mu_046_rolling_friction() {
    check(0.46, 0.46, RollingModel::Epsd2);
}

/// μ = 0.46 with the alternative constant-directional-torque rolling model (CDT) at μ_r = 0.46:
/// its torque keeps full strength for the tiniest spin, so this checks it does not make the
/// sliding rod chatter or change its deceleration.
#[test]
fn slides_to_rest_mu_046_cdt_rolling_friction() {
    check(0.46, 0.46, RollingModel::Cdt);
}
