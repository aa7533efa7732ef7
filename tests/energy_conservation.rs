//! Energy conservation of elastic (e = 1), frictionless rod collisions (SPEC §2–3).
//!
//! Independent answer: with e = 1 the dashpot is zero (ζ = 0), with μ = 0 and μ_r = 0 there is no
//! tangential or rolling force, and there is no gravity; the only forces are the normal springs
//! `k_n δ n`, applied at points on the line of centres of the two closest axis points. That is
//! exactly minus the gradient of `U = Σ ½ k_n δ²` (δ = R_i + R_j − d for pairs, R − d for each
//! end sphere near a wall), torques included (the closest points are optimal, so moving them
//! does not change `d` to first order). So the continuous model conserves
//! `H = Σ ½ m v² + Σ ½ L·ω + U`, and all that velocity Verlet with the symmetric rotor leaves is
//! discretisation error. `U` is computed here from the poses with the closest-point routine
//! (tested against a brute-force search in `tests/closest_points.rs`), over all pairs — not from
//! the model's contact list.
//!
//! What the discretisation error should look like:
//! - While a contact is on, Verlet conserves a shadow energy, not `H`: for a linear spring
//!   `H − H̃ = (ω dt)²/8 · ω² x²`, i.e. `H` wobbles by up to `(ω dt)²/4` of the energy stored in the
//!   springs. For the paper rods at dt = 1e-5 s, ω dt = 0.14 for a pair hit through the centres and
//!   up to ≈ 0.28 for hits near the tips (rotation lowers the effective mass to ≈ m/9).
//! - A contact switching on or off between steps (the force is continuous, its derivative is not)
//!   leaves a net error of each collision of order `(ω dt)² E_n` of random sign, so the errors of
//!   many collisions add as a random walk, not a drift.
//! - Exception: where the axes of two touching rods pass through parallel, the closest point jumps
//!   from one end of their overlap to the other (`d` has a kink `∝ |θ|` there, and the torque flips),
//!   so such contacts have a first-order error. Inherent in a one-point contact between rigid rods;
//!   also of random sign.
//!
//! [`pair_collisions_converge_at_second_order`] checks the smooth case directly; the box tests check
//! that a gas of 300 rods keeps `H` within a random-walk bound without drift, and that the error
//! shrinks when the step does.

use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spheroflow::input::scenario::{ContactSpec, CreationSpec, ParticleSpec, Scenario};
use spheroflow::input::validate::{RunPlan, validate};
use spheroflow::run::insertion::random_axis;
use spheroflow::run::simulation::{ParticleInit, ParticleSnapshot, Simulation};
use spheroflow_systems::segment::closest_points;
use std::collections::HashSet;
use std::path::Path;

const K_N: f64 = 1.0e4;
const LENGTH: f64 = 0.012;
const DIAMETER: f64 = 0.003;
const RADIUS: f64 = 0.5 * DIAMETER;
const HALF_SHAFT: f64 = 0.5 * (LENGTH - DIAMETER);
/// Edge of the cubic box of the gas tests (m): 300 rods fill 19 % of it.
const EDGE: f64 = 0.05;
const COUNT: usize = 300;

/// An elastic, frictionless scenario without gravity in a cube of edge `edge`.
fn plan(dt: f64, edge: f64, count: usize, seed: u64) -> RunPlan {
    let contact = ContactSpec {
        normal_stiffness: K_N,
        tangential_stiffness: None,
        restitution: 1.0,
        friction: 0.0,
        rolling_friction: 0.0,
    };
    let scenario = Scenario {
        gravity: DVec3::ZERO,
        ..Scenario::new(
            DVec3::splat(edge),
            ParticleSpec::spherocylinders(
                CreationSpec::RandomInsertion { count, region: None, seed },
                LENGTH,
                DIAMETER,
                1395.0,
            ),
            contact,
            dt,
            1.0,
        )
    };
    validate(scenario, Path::new("inline.ron")).expect("valid scenario")
}

/// `L = I ω` in the lab frame for a rod of axis `u`.
fn momentum(plan: &RunPlan, u: DVec3, w: DVec3) -> DVec3 {
    let m = plan.mass;
    m.transverse * w + (m.axial - m.transverse) * w.dot(u) * u
}

fn random_vector(rng: &mut ChaCha8Rng, scale: f64) -> DVec3 {
    DVec3::new(
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
        rng.random_range(-scale..scale),
    )
}

/// 300 paper rods inserted at random (non-overlapping, random orientations) in the box, then
/// given random velocities (components uniform in ±0.5 m/s) and angular velocities (±50 rad/s).
fn gas(dt: f64) -> Simulation {
    let plan = plan(dt, EDGE, COUNT, 3);
    let placed = Simulation::new(plan.clone(), 1).expect("insertion").snapshot();
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let inits: Vec<ParticleInit> = placed
        .iter()
        .map(|p| ParticleInit {
            velocity: random_vector(&mut rng, 0.5),
            angular_momentum: momentum(&plan, p.pose.axis(), random_vector(&mut rng, 50.0)),
            ..ParticleInit::at_rest(p.pose.position, p.pose.orientation)
        })
        .collect();
    Simulation::with_particles(plan, &inits, 1).expect("simulation")
}

/// Elastic energy `Σ ½ k_n δ²` of all touching pairs (every pair is examined) and end-sphere–wall
/// contacts in the cube `[0, edge]³`, and the set of touching pairs.
fn elastic(snap: &[ParticleSnapshot], edge: f64) -> (f64, HashSet<(usize, usize)>) {
    let mut energy = 0.0;
    let mut touching = HashSet::new();
    for (i, a) in snap.iter().enumerate() {
        let (ra, ua) = (a.pose.position, a.pose.axis());
        for (j, b) in snap.iter().enumerate().skip(i + 1) {
            if ra.distance_squared(b.pose.position) >= LENGTH * LENGTH {
                continue;
            }
            let d = closest_points(ra, ua, HALF_SHAFT, b.pose.position, b.pose.axis(), HALF_SHAFT).distance();
            if d < DIAMETER {
                energy += 0.5 * K_N * (DIAMETER - d).powi(2);
                touching.insert((i, j));
            }
        }
        for side in [-1.0, 1.0] {
            let c = ra + side * HALF_SHAFT * ua;
            for axis in 0..3 {
                for d in [c[axis], edge - c[axis]] {
                    if d < RADIUS {
                        energy += 0.5 * K_N * (RADIUS - d).powi(2);
                    }
                }
            }
        }
    }
    (energy, touching)
}

/// `H = kinetic + elastic` (J) and the touching pairs.
fn total_energy(sim: &mut Simulation, edge: f64) -> (f64, HashSet<(usize, usize)>) {
    let (u, touching) = elastic(&sim.snapshot(), edge);
    (sim.energy().kinetic() + u, touching)
}

/// What a run of the gas did to `H`.
struct GasRun {
    /// `H/H₀ − 1` at every sample.
    relative: Vec<f64>,
    /// Largest `|KE/H₀ − 1|` (the kinetic energy alone), for comparison.
    kinetic_only: f64,
    /// Largest `U/H₀`.
    elastic: f64,
    /// Pair contacts that began (counted at the samples).
    collisions: usize,
}

/// Run the gas for `duration` seconds at step `dt`, sampling `H` every `interval` seconds.
fn run_gas(dt: f64, duration: f64, interval: f64) -> GasRun {
    let mut sim = gas(dt);
    let (h0, mut touching) = total_energy(&mut sim, EDGE);
    let every = (interval / dt).round() as usize;
    let steps = (duration / dt).round() as usize;
    let mut run = GasRun {
        relative: vec![0.0],
        kinetic_only: 0.0,
        elastic: 0.0,
        collisions: 0,
    };
    for step in 1..=steps {
        sim.step();
        if step % every != 0 {
            continue;
        }
        let (h, now) = total_energy(&mut sim, EDGE);
        let kinetic = sim.energy().kinetic();
        run.relative.push(h / h0 - 1.0);
        run.kinetic_only = run.kinetic_only.max((kinetic / h0 - 1.0).abs());
        run.elastic = run.elastic.max((h - kinetic) / h0);
        run.collisions += now.difference(&touching).count();
        touching = now;
    }
    run
}

fn worst(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Rms net energy error of one collision at dt = 1e-5 s, as a fraction of the pair's energy:
/// the twenty random pair collisions of [`pair_collisions_converge_at_second_order`] leave net
/// errors with an rms of 4.4e-5 at dt = 2e-6 s (measured when this test was written; their worst
/// in-collision errors reach 1.4e-4), which scaled as dt² to 1e-5 s is 1.1e-3.
const COLLISION_ERROR_RMS: f64 = 1.1e-3;

/// A gas of 300 rods (19 % solids, speeds ≈ 0.5 m/s, e = 1, μ = μ_r = 0, no gravity) for 1e5
/// steps of 1e-5 s (1 s, about 8e4 pair collisions).
///
/// Bound. A collision exchanges about the energy of two rods, `2 H₀/300`, and leaves a net error
/// of random sign with rms [`COLLISION_ERROR_RMS`] of that; `N` collisions then add up to a random
/// walk of rms `σ = √N · 1.1e-3 · 2/300` (≈ 2e-3 for the `N` counted here, near-parallel events
/// and wall hits included in the margin). The test requires `|H/H₀ − 1| ≤ 3 σ` at every sample
/// (every 10 steps): a random walk's largest excursion exceeds three times its rms end point with
/// a probability below 1 %. For scale, the kinetic energy alone swings by the spring energy held in
/// contacts (up to ≈ 4 % of H here), which is why `U` must be counted.
///
/// Drift. The run is cut into 20 blocks of 5e3 steps. For a zero-mean random walk the block
/// changes `ΔH_k` are independent, so their mean must lie within three standard errors of zero,
/// `|mean ΔH_k| ≤ 3 s/√20` (`s` their standard deviation), while a systematic gain or loss per
/// collision would put the mean many standard errors away. And the walk's measured strength
/// `s √20` must not exceed twice the a-priori `σ`: collisions must not be worse than the pair
/// test says.
#[test]
fn gas_of_rods_conserves_energy_without_drift() {
    let run = run_gas(1e-5, 1.0, 1e-4);
    let worst_h = worst(&run.relative);
    let sigma = (run.collisions as f64).sqrt() * COLLISION_ERROR_RMS * 2.0 / COUNT as f64;
    let blocks = 20;
    let per = (run.relative.len() - 1) / blocks;
    let changes: Vec<f64> = (0..blocks).map(|k| run.relative[(k + 1) * per] - run.relative[k * per]).collect();
    let mean = changes.iter().sum::<f64>() / blocks as f64;
    let sd = (changes.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (blocks - 1) as f64).sqrt();
    let standard_error = sd / (blocks as f64).sqrt();
    let walk = sd * (blocks as f64).sqrt();
    eprintln!(
        "gas, dt = 1e-5 s, 1e5 steps: {} pair collisions, a-priori σ = {sigma:.3e}; worst |H/H0 − 1| = {worst_h:.3e}, \
         final {:+.3e}; kinetic energy alone {:.3e}; largest U/H0 {:.3e}; block changes: mean {mean:+.3e}, \
         standard error {standard_error:.3e}, walk strength {walk:.3e}",
        run.collisions,
        run.relative.last().unwrap(),
        run.kinetic_only,
        run.elastic
    );
    assert!(
        run.collisions > 10_000,
        "the gas should collide a lot: {} collisions",
        run.collisions
    );
    assert!(
        worst_h <= 3.0 * sigma,
        "total energy strayed by {worst_h:.3e} of H0 (3 σ = {:.3e})",
        3.0 * sigma
    );
    assert!(
        mean.abs() <= 3.0 * standard_error,
        "energy drifts: mean block change {mean:+.3e} against a standard error {standard_error:.3e}"
    );
    assert!(
        walk <= 2.0 * sigma,
        "energy random walk {walk:.3e} is stronger than the collisions explain ({sigma:.3e})"
    );
}

/// The same gas for 0.2 s at dt = 1e-5 s and at dt = 2.5e-6 s: the worst `|H/H₀ − 1|` (sampled
/// every 1e-4 s in both) must shrink by at least 3×. Expected: 16× for the smooth collisions
/// (second order), 4× where near-parallel events (first order) dominate; a non-conservative model
/// error would not shrink at all. (The trajectories part ways by chaos, so only the size of the
/// error, not its history, is compared.)
#[test]
fn gas_energy_error_shrinks_with_the_step() {
    let coarse = worst(&run_gas(1e-5, 0.2, 1e-4).relative);
    let fine = worst(&run_gas(2.5e-6, 0.2, 1e-4).relative);
    eprintln!(
        "gas over 0.2 s: worst |H/H0 − 1| = {coarse:.3e} at dt = 1e-5 s, {fine:.3e} at 2.5e-6 s (ratio {:.1})",
        coarse / fine
    );
    assert!(fine * 3.0 < coarse, "energy error {coarse:.3e} → {fine:.3e} when dt shrinks 4×");
}

/// Worst `|H/H₀ − 1|` of a two-rod collision run for `duration` at step `dt`, the final
/// `H/H₀ − 1` and the number of steps the rods touched.
fn pair_error(inits: &[ParticleInit], dt: f64, duration: f64) -> (f64, f64, usize) {
    let edge = 0.2;
    let mut sim = Simulation::with_particles(plan(dt, edge, 1, 1), inits, 1).expect("simulation");
    let h0 = total_energy(&mut sim, edge).0;
    let (mut worst, mut last, mut touched) = (0.0_f64, 0.0, 0);
    for _ in 0..(duration / dt).round() as usize {
        sim.step();
        let (h, touching) = total_energy(&mut sim, edge);
        touched += usize::from(!touching.is_empty());
        last = h / h0 - 1.0;
        worst = worst.max(last.abs());
    }
    (worst, last, touched)
}

/// Twenty two-rod collisions with random orientations (not within 8° of parallel), random spins
/// (±50 rad/s per component) and random directions of approach at 0.5 m/s, in a box too large to
/// touch, each run at dt = 2e-6, 5e-7 and 1.25e-7 s. For a conservative force law the worst
/// energy error of a collision is second order in dt, so each 4× step reduction must cut it by
/// more than 6× (16× expected; a first-order error, from a force or torque that is not the
/// gradient of `U`, would give 4×). Also, at 5e-7 s it must be below 2e-5 of the pair's energy,
/// and the rms net error at 2e-6 s, scaled by (1e-5/2e-6)² to the production step, must not
/// exceed [`COLLISION_ERROR_RMS`] (which the gas test relies on) by more than 20 %.
#[test]
fn pair_collisions_converge_at_second_order() {
    let plan = plan(1e-6, 0.2, 1, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut cases, mut net_squares) = (0, 0.0);
    while cases < 20 {
        let (ua, ub) = (random_axis(&mut rng), random_axis(&mut rng));
        if ua.dot(ub).abs() > 0.99 {
            continue;
        }
        let ra = DVec3::splat(0.1);
        let dir = random_axis(&mut rng);
        // Back rod b off along `dir` until the surfaces are 0.1 mm apart.
        let mut rb = ra;
        while closest_points(ra, ua, HALF_SHAFT, rb, ub, HALF_SHAFT).distance() <= DIAMETER + 1e-4 {
            rb += dir * 1e-5;
        }
        let (la, lb) = (
            momentum(&plan, ua, random_vector(&mut rng, 50.0)),
            momentum(&plan, ub, random_vector(&mut rng, 50.0)),
        );
        let q = |u: DVec3| DQuat::from_rotation_arc(DVec3::Z, u);
        let inits = [
            ParticleInit {
                velocity: dir * 0.25,
                angular_momentum: la,
                ..ParticleInit::at_rest(ra, q(ua))
            },
            ParticleInit {
                velocity: dir * -0.25,
                angular_momentum: lb,
                ..ParticleInit::at_rest(rb, q(ub))
            },
        ];
        let (e1, net, touched) = pair_error(&inits, 2e-6, 2e-3);
        if touched == 0 {
            continue; // the spins turned the rods out of each other's way
        }
        net_squares += net * net;
        let (e2, _, _) = pair_error(&inits, 5e-7, 2e-3);
        let (e3, _, _) = pair_error(&inits, 1.25e-7, 2e-3);
        eprintln!(
            "pair {cases}: touched {touched} steps at 2e-6 s; worst |H/H0 − 1| {e1:.3e}, {e2:.3e}, {e3:.3e}; ratios {:.1}, {:.1}; net {net:+.3e}",
            e1 / e2,
            e2 / e3
        );
        assert!(
            e1 > 6.0 * e2 && e2 > 6.0 * e3,
            "pair {cases}: energy error {e1:.3e} → {e2:.3e} → {e3:.3e} is not second order"
        );
        assert!(e2 < 2e-5, "pair {cases}: energy error {e2:.3e} at dt = 5e-7 s");
        cases += 1;
    }
    let rms = (net_squares / cases as f64).sqrt();
    let production = rms * (1e-5_f64 / 2e-6).powi(2);
    eprintln!("pairs: rms net error {rms:.3e} at dt = 2e-6 s, {production:.3e} scaled to 1e-5 s");
    assert!(
        production <= 1.2 * COLLISION_ERROR_RMS,
        "collisions err more ({production:.3e}) than the gas test assumes ({COLLISION_ERROR_RMS:.1e})"
    );
}
