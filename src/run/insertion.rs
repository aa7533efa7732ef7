//! Random non-overlapping insertion with uniformly random orientations (SPEC §6: the initial bed).
//!
//! Candidates are drawn one at a time from a seeded ChaCha8 stream: a centre uniform in the
//! region, an axis uniform on the sphere (`u_z` uniform in [−1, 1], azimuth uniform). A candidate
//! is kept when it lies wholly inside the box and its axis stays at least `2R` from the axis of
//! every particle already placed (looked up on a cell grid), so the result depends only on the seed.

use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spheroflow_systems::domain::Domain;
use spheroflow_systems::segment::closest_points;
use spheroflow_systems::shape::Shape;
use std::collections::HashMap;

/// Attempts allowed per particle before insertion gives up.
pub const ATTEMPTS_PER_PARTICLE: usize = 10_000;

/// Insertion could not place every particle.
#[derive(Debug, thiserror::Error)]
#[error(
    "random insertion placed only {placed} of {requested} particles ({ATTEMPTS_PER_PARTICLE} attempts for the next one failed): enlarge the region or lower the count"
)]
pub struct InsertionError {
    /// Particles placed before giving up.
    pub placed: usize,
    /// Particles asked for.
    pub requested: usize,
}

/// Uniformly random unit vector.
pub fn random_axis(rng: &mut ChaCha8Rng) -> DVec3 {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let s = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Place `count` particles of `shape` with centres in `[min, max]`, wholly inside `domain`.
pub fn insert(
    shape: &Shape,
    count: usize,
    region: (DVec3, DVec3),
    domain: &Domain,
    seed: u64,
) -> Result<Vec<(DVec3, DQuat)>, InsertionError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cell = shape.length();
    let key = |p: DVec3| ((p / cell).floor()).as_ivec3();
    let mut grid: HashMap<glam::IVec3, Vec<usize>> = HashMap::new();
    let mut placed: Vec<(DVec3, DVec3, DQuat)> = Vec::with_capacity(count);
    let (h, r) = (shape.half_shaft(), shape.radius);
    while placed.len() < count {
        let mut found = None;
        for _ in 0..ATTEMPTS_PER_PARTICLE {
            let c = DVec3::new(
                rng.random_range(region.0.x..=region.1.x),
                rng.random_range(region.0.y..=region.1.y),
                rng.random_range(region.0.z..=region.1.z),
            );
            let u = random_axis(&mut rng);
            let spin: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let inside = [c - h * u, c + h * u]
                .iter()
                .all(|e| e.cmpge(domain.min + r).all() && e.cmple(domain.max - r).all());
            if !inside {
                continue;
            }
            let k = key(c);
            let overlaps = (-1..=1).any(|dz| {
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        grid.get(&(k + glam::IVec3::new(dx, dy, dz))).is_some_and(|members| {
                            members.iter().any(|&m| {
                                let (cm, um, _) = placed[m];
                                closest_points(c, u, h, cm, um, h).separation.length() < 2.0 * r
                            })
                        })
                    })
                })
            });
            if !overlaps {
                found = Some((c, u, DQuat::from_rotation_arc(DVec3::Z, u) * DQuat::from_rotation_z(spin)));
                break;
            }
        }
        let Some((c, u, q)) = found else {
            return Err(InsertionError {
                placed: placed.len(),
                requested: count,
            });
        };
        grid.entry(key(c)).or_default().push(placed.len());
        placed.push((c, u, q));
    }
    Ok(placed.into_iter().map(|(c, _, q)| (c, q)).collect())
}
