//! A bed of 2 000 paper rods poured at random and settled under gravity comes to rest, packs to
//! a solids fraction plausible for aspect-ratio-4 spherocylinders, and keeps overlaps small.
//!
//! References: poured (frictional) beds of spherocylinders of aspect ratio 4 pack at a solids
//! fraction of about 0.5–0.6 (random close packing of such rods is near 0.6 and friction
//! loosens it; Mema et al.'s 30 000 rods settle to 0.19 m in a 0.15 × 0.15 m box, a fraction of
//! 0.545). We accept 0.45–0.62. "At rest": the kinetic energy per particle is below 1e-4 of
//! `m g R`, the energy to lift a rod by its own radius. Overlap: below 1 % of the width (SPEC §2
//! stiffness was chosen for about 2.5 % at 1 m/s impacts; a resting bed loads far less).

use glam::DVec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::contact::ContactResults;
use std::path::Path;

const SCENARIO: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.05, 0.05, 0.30)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 2000, seed: 3),
    ),
    contact: ContactSpec(normal_stiffness: 1.0e4, restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(normal_stiffness: 1.0e4, restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 1.0,
)
"#;

/// Fraction of grid points in `[lo, hi]` that lie inside some particle (distance to its axis
/// segment below R): a direct measure of the solids fraction, independent of the contact code.
fn solids_fraction(sim: &mut Simulation, lo: DVec3, hi: DVec3) -> f64 {
    let particles = sim.snapshot();
    let n = 40;
    let mut inside = 0usize;
    for ix in 0..n {
        for iy in 0..n {
            for iz in 0..n {
                let f = DVec3::new(ix as f64 + 0.5, iy as f64 + 0.5, iz as f64 + 0.5) / n as f64;
                let p = lo + (hi - lo) * f;
                let hit = particles.iter().any(|q| {
                    let u = q.pose.axis();
                    let lambda = (p - q.pose.position).dot(u).clamp(-q.shape.half_shaft(), q.shape.half_shaft());
                    (q.pose.position + lambda * u).distance(p) < q.shape.radius
                });
                inside += hit as usize;
            }
        }
    }
    inside as f64 / (n * n * n) as f64
}

#[test]
fn poured_bed_settles_to_a_plausible_packing() {
    let path = Path::new("settled_bed.ron");
    let plan = validate(parse_scenario(SCENARIO, path).unwrap(), path).unwrap();
    let (m, g, r) = (plan.mass.mass, 9.81, plan.shape.radius);
    let width = plan.shape.width();
    let mut sim = Simulation::new(plan, 2).unwrap();
    // Pour for 0.6 s of simulated time (a 0.3 m fall takes 0.25 s), then check every 0.05 s.
    let mut settled = false;
    for k in 1..=100_000u64 {
        sim.step();
        if k >= 60_000 && k % 5_000 == 0 {
            let e = sim.energy();
            if e.kinetic() / (e.count as f64) < 1e-4 * m * g * r {
                settled = true;
                break;
            }
        }
    }
    let e = sim.energy();
    assert!(
        settled,
        "kinetic energy per particle {:.3e} J, bound {:.3e} J",
        e.kinetic() / e.count as f64,
        1e-4 * m * g * r
    );

    let max_overlap = sim.world().resource::<ContactResults>().max_overlap();
    assert!(
        max_overlap < 0.01 * width,
        "max overlap {:.3e} m = {:.2} % of the width",
        max_overlap,
        100.0 * max_overlap / width
    );

    // Bed height: highest centre minus the loose top layer; measure the fraction in the core,
    // one particle length away from the walls and the floor and two below the top.
    let top = sim.snapshot().iter().map(|p| p.pose.position.z).fold(0.0, f64::max);
    let (lo, hi) = (DVec3::new(0.012, 0.012, 0.012), DVec3::new(0.038, 0.038, top - 0.024));
    assert!(hi.z - lo.z > 0.03, "bed too shallow: top centre at {top} m");
    let phi = solids_fraction(&mut sim, lo, hi);
    eprintln!(
        "settled at t = {:.3} s: kinetic energy per particle {:.3e} J (m g R = {:.3e} J), max overlap {:.3} % of the width, solids fraction {phi:.3}",
        sim.time(),
        e.kinetic() / e.count as f64,
        m * g * r,
        100.0 * max_overlap / width
    );
    assert!((0.45..=0.62).contains(&phi), "solids fraction {phi:.3}");
}
