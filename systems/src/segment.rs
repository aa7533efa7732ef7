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

use crate::lanes::{Real, V3};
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

/// Closest points of segment `i` (centre `ri`, unit axis `ui`, half-length `hi`) and segment `j`.
#[inline(always)]
pub fn closest_points(ri: DVec3, ui: DVec3, hi: f64, rj: DVec3, uj: DVec3, hj: f64) -> ClosestPoints {
    let (lambda, mu, separation) = closest_points_of(ri.into(), ui.into(), hi, rj.into(), uj.into(), hj);
    ClosestPoints {
        lambda,
        mu,
        separation: separation.into(),
    }
}

/// [`closest_points`] on any [`Real`] (one pair, or one pair per lane): `(λ, μ, s_j − s_i)`.
///
/// Every case (two spheres, parallel axes, the unconstrained minimum inside the rectangle, λ or μ
/// clamped first) is worked out and the one that applies is selected, not branched to: in a
/// packed bed which case a pair falls in is a coin toss for the branch predictor, and lanes need
/// no branches.
#[inline(always)]
pub fn closest_points_of<R: Real>(ri: V3<R>, ui: V3<R>, hi: R, rj: V3<R>, uj: V3<R>, hj: R) -> (R, R, V3<R>) {
    let rij = rj - ri;
    let zero = R::splat(0.0);
    // Two spheres: the segments are their centres.
    let spheres = R::and(R::eq(hi, zero), R::eq(hj, zero));
    let a = ui.dot(uj);
    let bi = rij.dot(ui);
    let bj = rij.dot(uj);
    let det = R::splat(1.0) - a * a;
    // Parallel axes: segment j projects on axis i as [b_i − h_j, b_i + h_j]; take the middle of
    // the overlap with [−h_i, h_i] (or the nearest end when they do not overlap).
    let lo = (bi - hj).max(-hi);
    let hi_end = (bi + hj).min(hi);
    let lambda_parallel = (R::splat(0.5) * (lo + hi_end)).clamp(-hi, hi);
    let mu_parallel = (lambda_parallel * a - bj).clamp(-hj, hj);
    // The unconstrained minimum, kept when it lies inside.
    let l0 = (bi - a * bj) / det;
    let m0 = (a * bi - bj) / det;
    let out_i = l0.abs() - hi;
    let out_j = m0.abs() - hj;
    // Clamp λ₀ first, then μ, then λ again:
    let la = l0.clamp(-hi, hi);
    let ma = (la * a - bj).clamp(-hj, hj);
    let la = (bi + ma * a).clamp(-hi, hi);
    // Clamp μ₀ first, then λ, then μ again:
    let mb = m0.clamp(-hj, hj);
    let lb = (bi + mb * a).clamp(-hi, hi);
    let mb = (lb * a - bj).clamp(-hj, hj);
    // The coordinate further outside its range is clamped first.
    let inside = R::and(R::le(out_i, zero), R::le(out_j, zero));
    let first = R::gt(out_i, out_j);
    let parallel = R::lt(det, R::splat(PARALLEL_THRESHOLD));
    let lambda = R::select(parallel, lambda_parallel, R::select(inside, l0, R::select(first, la, lb)));
    let mu = R::select(parallel, mu_parallel, R::select(inside, m0, R::select(first, ma, mb)));
    let separation = rij + uj.scale(mu) - ui.scale(lambda);
    (
        R::select(spheres, zero, lambda),
        R::select(spheres, zero, mu),
        V3::select(spheres, rij, separation),
    )
}
