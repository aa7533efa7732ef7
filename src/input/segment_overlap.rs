//! Brute-force overlap search among particles given by hand (validation of explicit lists).

use glam::DVec3;
use spheroflow_systems::segment::closest_points;
use spheroflow_systems::shape::Shape;

/// The first pair `(a, b, overlap)` of `(index, centre, axis)` particles of `shape` whose overlap
/// exceeds 1 % of the width, if any. Checks every pair: explicit lists are short.
pub fn overlapping_pair(particles: &[(usize, DVec3, DVec3)], shape: &Shape) -> Option<(usize, usize, f64)> {
    let (h, reach) = (shape.half_shaft(), 2.0 * shape.radius);
    for (m, &(a, ra, ua)) in particles.iter().enumerate() {
        for &(b, rb, ub) in &particles[m + 1..] {
            let overlap = reach - closest_points(ra, ua, h, rb, ub, h).distance();
            if overlap > 0.01 * shape.width() {
                return Some((a, b, overlap));
            }
        }
    }
    None
}
