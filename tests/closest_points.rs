//! The Vega–Lago closest-point routine against a brute-force search.
//!
//! Reference: for fixed λ the squared distance is a convex parabola in μ, minimised exactly by
//! clamping its vertex; the resulting `d(λ)` is convex in λ, so a dense scan followed by a
//! golden-section search finds its minimum to rounding. That is a different algorithm from the
//! one under test (no case analysis), so agreement to 1e-12 (lengths of order 1) is a real check.

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spheroflow::run::insertion::random_axis;
use spheroflow_systems::segment::closest_points;

fn distance_at(lambda: f64, ri: DVec3, ui: DVec3, rj: DVec3, uj: DVec3, hj: f64) -> f64 {
    let si = ri + lambda * ui;
    let mu = ((si - rj).dot(uj)).clamp(-hj, hj);
    (rj + mu * uj - si).length()
}

fn brute_force(ri: DVec3, ui: DVec3, hi: f64, rj: DVec3, uj: DVec3, hj: f64) -> f64 {
    let f = |l: f64| distance_at(l, ri, ui, rj, uj, hj);
    let n = 2000;
    let step = 2.0 * hi / n as f64;
    let best = (0..=n)
        .map(|k| -hi + k as f64 * step)
        .min_by(|a, b| f(*a).total_cmp(&f(*b)))
        .unwrap();
    let (mut a, mut b) = ((best - step).max(-hi), (best + step).min(hi));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    f(0.5 * (a + b)).min(f(-hi)).min(f(hi))
}

fn check(ri: DVec3, ui: DVec3, hi: f64, rj: DVec3, uj: DVec3, hj: f64) {
    let c = closest_points(ri, ui, hi, rj, uj, hj);
    let reference = brute_force(ri, ui, hi, rj, uj, hj);
    assert!(
        (c.distance() - reference).abs() < 1e-12,
        "distance {} vs brute force {} for ri={ri} ui={ui} hi={hi} rj={rj} uj={uj} hj={hj}",
        c.distance(),
        reference
    );
    assert!(c.lambda.abs() <= hi && c.mu.abs() <= hj);
    // The reported separation is that of the reported points.
    let direct = (rj + c.mu * uj) - (ri + c.lambda * ui);
    assert!((direct - c.separation).length() < 1e-14);
}

#[test]
fn random_pairs_agree_with_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..5000 {
        let ri = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let rj = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let (hi, hj) = (rng.random_range(0.0..1.5), rng.random_range(0.0..1.5));
        check(ri, random_axis(&mut rng), hi, rj, random_axis(&mut rng), hj);
    }
}

/// Close, touching-range pairs of paper-like rods (h = 1.5 R), where contacts actually happen.
#[test]
fn close_pairs_agree_with_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..5000 {
        let ri = DVec3::ZERO;
        let rj = 0.8 * random_axis(&mut rng) * rng.random_range(0.0..1.0);
        check(ri, random_axis(&mut rng), 0.45, rj, random_axis(&mut rng), 0.45);
    }
}

/// Parallel and antiparallel pairs: the distance is constant over the overlap, so the midpoint
/// choice must still give the exact minimum distance; and the middle of the overlap is taken.
#[test]
fn parallel_and_antiparallel_pairs() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for k in 0..5000 {
        let ui = random_axis(&mut rng);
        let uj = if k % 2 == 0 { ui } else { -ui };
        let ri = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let rj = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let (hi, hj) = (rng.random_range(0.0..1.5), rng.random_range(0.0..1.5));
        check(ri, ui, hi, rj, uj, hj);
    }
    // A rod lying on an equal rod, shifted along the axis by 0.4: overlap is [−0.6, 1.0] on axis i
    // ([−1, 1] against [−0.6, 1.4]), so its middle λ = 0.2 and μ = −0.2.
    let c = closest_points(DVec3::ZERO, DVec3::X, 1.0, DVec3::new(0.4, 0.0, 0.3), DVec3::X, 1.0);
    assert!((c.lambda - 0.2).abs() < 1e-15 && (c.mu + 0.2).abs() < 1e-15);
    let c = closest_points(DVec3::ZERO, DVec3::X, 1.0, DVec3::new(0.4, 0.0, 0.3), -DVec3::X, 1.0);
    assert!((c.lambda - 0.2).abs() < 1e-15 && (c.mu - 0.2).abs() < 1e-15);
}

/// Spheres are segments of zero length: the distance is the centre distance.
#[test]
fn sphere_limit_is_centre_distance() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..1000 {
        let ri = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let rj = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let c = closest_points(ri, random_axis(&mut rng), 0.0, rj, random_axis(&mut rng), 0.0);
        assert!((c.distance() - ri.distance(rj)).abs() < 1e-15);
    }
}
