//! Closest points of two spherocylinder axes (Vega & Lago 1994, SPEC §2).
//!
//! Each axis is the segment `s = r + λ u`, `λ ∈ [−h, h]` with `h = l/2`. The closest pair
//! minimises `|s_j − s_i|²`, a convex quadratic over a rectangle: the unconstrained minimum
//!
//! `λ₀ = (b_i − a b_j)/(1 − a²)`, `μ₀ = (a b_i − b_j)/(1 − a²)`,
//! with `a = u_i·u_j`, `b_i = r_ij·u_i`, `b_j = r_ij·u_j`, `r_ij = r_j − r_i`,
//!
//! is kept when it lies inside; otherwise the coordinate further outside its range is clamped and
//! the other is re-optimised and clamped (Vega & Lago). For (nearly) parallel axes the closest pair
//! is not unique and the middle of the overlapping stretch of the two projections is taken, so a rod
//! lying on a rod feels no spurious torque.

use glam::DVec3;

/// Below this value of `1 − (u_i·u_j)²` the axes are treated as parallel. At this threshold the
/// angle is 1e-6 rad, so the distance error of the midpoint choice is below 1e-6 of the shaft length.
pub const PARALLEL_THRESHOLD: f64 = 1e-12;

/// The closest points `s_i = r_i + λ u_i`, `s_j = r_j + μ u_j` of two axis segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPoints {
    /// Axial coordinate of the closest point on segment i.
    pub lambda: f64,
    /// Axial coordinate of the closest point on segment j.
    pub mu: f64,
    /// `s_j − s_i`, pointing from segment i to segment j.
    pub separation: DVec3,
}

impl ClosestPoints {
    /// Distance `d = |s_j − s_i|`.
    pub fn distance(&self) -> f64 {
        self.separation.length()
    }
}

/// `a` where `c` holds, else `b`, written so that the compiler selects rather than branches.
#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & (c as u64).wrapping_neg()) | (b.to_bits() & (!c as u64).wrapping_neg()))
}

/// Closest points of segment `i` (centre `ri`, unit axis `ui`, half-length `hi`) and segment `j`.
#[inline(always)]
pub fn closest_points(ri: DVec3, ui: DVec3, hi: f64, rj: DVec3, uj: DVec3, hj: f64) -> ClosestPoints {
    let rij = rj - ri;
    if hi == 0.0 && hj == 0.0 {
        // Two spheres: the segments are their centres.
        return ClosestPoints {
            lambda: 0.0,
            mu: 0.0,
            separation: rij,
        };
    }
    let a = ui.dot(uj);
    let bi = rij.dot(ui);
    let bj = rij.dot(uj);
    let det = 1.0 - a * a;
    let (lambda, mu) = if det < PARALLEL_THRESHOLD {
        // Parallel axes: segment j projects on axis i as [b_i − h_j, b_i + h_j]; take the middle
        // of the overlap with [−h_i, h_i] (or the nearest end when they do not overlap).
        let lo = (bi - hj).max(-hi);
        let hi_end = (bi + hj).min(hi);
        let lambda = (0.5 * (lo + hi_end)).clamp(-hi, hi);
        (lambda, (lambda * a - bj).clamp(-hj, hj))
    } else {
        let l0 = (bi - a * bj) / det;
        let m0 = (a * bi - bj) / det;
        let out_i = l0.abs() - hi;
        let out_j = m0.abs() - hj;
        // Both clamped candidates are worked out and one is chosen by a select, not a branch: in
        // a packed bed which case a pair falls in is a coin toss for the branch predictor.
        // Clamp λ₀ first, then μ, then λ again:
        let la = l0.clamp(-hi, hi);
        let ma = (la * a - bj).clamp(-hj, hj);
        let la = (bi + ma * a).clamp(-hi, hi);
        // Clamp μ₀ first, then λ, then μ again:
        let mb = m0.clamp(-hj, hj);
        let lb = (bi + mb * a).clamp(-hi, hi);
        let mb = (lb * a - bj).clamp(-hj, hj);
        let inside = out_i <= 0.0 && out_j <= 0.0;
        let first = out_i > out_j;
        (select(inside, l0, select(first, la, lb)), select(inside, m0, select(first, ma, mb)))
    };
    ClosestPoints {
        lambda,
        mu,
        separation: rij + mu * uj - lambda * ui,
    }
}
