//! The void-fraction mapping (SPEC §4; Mema et al. 2019, section 3): satellite points that fill
//! the spherocylinder evenly, conservation of volume, the volume split across a cell face against
//! an independent quadrature, the centre-cell method, the floor, and independence of the thread
//! count.

use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spheroflow_systems::components::Pose;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::shape::Shape;
use spheroflow_systems::void_fraction::{
    CellShare, CentreCell, DEFAULT_SATELLITE_POINTS, DEFAULT_VOID_FLOOR, SatellitePoints, SolidVolumeMapper, VoidFractionMethod,
    void_fraction,
};
use std::f64::consts::{PI, TAU};

/// The paper particle: R = 1.5 mm, L = 12 mm.
fn paper_rod() -> Shape {
    Shape::from_length_and_diameter(0.012, 0.003)
}

/// Uniformly random rotation (Shoemake's method).
fn random_rotation(rng: &mut ChaCha8Rng) -> DQuat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    DQuat::from_xyzw(
        a * (TAU * u2).sin(),
        a * (TAU * u2).cos(),
        b * (TAU * u3).sin(),
        b * (TAU * u3).cos(),
    )
    .normalize()
}

fn cubic_grid(spacing: f64, dims: [usize; 3]) -> FluidGrid {
    FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(spacing),
        dims,
    }
}

/// Distance from body-frame point `p` to the rod's axis segment.
fn distance_to_axis(shape: Shape, p: DVec3) -> f64 {
    let h = shape.half_shaft();
    (p - DVec3::new(0.0, 0.0, p.z.clamp(-h, h))).length()
}

/// Exact fraction of the volume below height `z` along the axis (independent of the module):
/// a cap of height `t` from the tip holds `π t² (R − t/3)`, the shaft `π R²` per unit length.
fn exact_axial_cdf(shape: Shape, z: f64) -> f64 {
    let (r, h) = (shape.radius, shape.half_shaft());
    let below = |z: f64| {
        let t = (z + h + r).clamp(0.0, r);
        let cap = PI * t * t * (r - t / 3.0);
        cap + PI * r * r * (z.clamp(-h, h) + h)
    };
    if z <= 0.0 {
        below(z) / shape.volume()
    } else {
        1.0 - below(-z) / shape.volume()
    }
}

/// Per-cell volumes of one particle.
fn shares_of(points: &SatellitePoints, grid: &FluidGrid, position: DVec3, q: DQuat) -> Vec<CellShare> {
    let mut out = Vec::new();
    points.map_particle(grid, position, q, &mut out);
    out
}

/// Conservation: the total solid volume over all cells equals the particles' total volume, for
/// paper rods in random orientations with centres on cell faces, edges and corners, on the
/// paper's 15 mm cells and on 5 mm cells (a rod spans up to 4 cells along an axis), with some
/// rods hanging out of the grid (their outside points go to the nearest cell). Each particle's
/// shares sum to V to 1e-15 relative (one rounding of the largest share: ≤ 1 ulp ≈ 2.2e-16); the
/// bed total to 1e-12 (a few thousand additions of rounding 1e-16 each).
#[test]
fn volume_is_conserved() {
    let shape = paper_rod();
    let v = shape.volume();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (spacing, dims) in [(0.015, [4, 4, 4]), (0.005, [12, 12, 12])] {
        let grid = cubic_grid(spacing, dims);
        let points = SatellitePoints::new(shape, DEFAULT_SATELLITE_POINTS);
        let mut poses = Vec::new();
        let mut most_cells = 0;
        for k in 0..2000 {
            // Centre on a node of the grid (a corner), then on an edge, then on a face, then inside;
            // a few nodes lie on the outer boundary of the grid.
            let node = DVec3::new(
                rng.random_range(0..=dims[0]) as f64,
                rng.random_range(0..=dims[1]) as f64,
                rng.random_range(0..=dims[2]) as f64,
            );
            let mut jitter = DVec3::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            for a in 0..(3 - (k % 4).min(3)) {
                jitter[a] = 0.0;
            }
            let pose = Pose {
                position: (node + jitter) * spacing,
                orientation: random_rotation(&mut rng),
            };
            let shares = shares_of(&points, &grid, pose.position, pose.orientation);
            let total: f64 = shares.iter().map(|s| s.volume).sum();
            assert!((total - v).abs() <= 1e-15 * v, "particle {k}: {total} vs {v}");
            assert!(shares.iter().all(|s| s.volume > 0.0));
            most_cells = most_cells.max(shares.len());
            poses.push(pose);
        }
        let shapes = vec![shape; poses.len()];
        let mut solid = Vec::new();
        SolidVolumeMapper::new(VoidFractionMethod::default()).map_bed(&grid, &poses, &shapes, &mut solid);
        let total: f64 = solid.iter().sum();
        let expected = v * poses.len() as f64;
        let error = (total - expected).abs() / expected;
        println!("cells {spacing} m: bed total relative error {error:.2e}, most cells per rod {most_cells}");
        assert!(error <= 1e-12);
        // The rods do cross faces: on 15 mm cells a rod on a corner spans 8 cells, on 5 mm ones more.
        assert!(most_cells >= if spacing < 0.01 { 12 } else { 8 }, "{most_cells}");
    }
}

/// The satellite points fill the body evenly. For several shapes and counts:
/// - every point is inside the spherocylinder (fraction inside exactly 1);
/// - exactly the requested count, each of weight V/n;
/// - the centroid is the centre to 1e-12 L (the layout is symmetric; only rounding remains);
/// - the second moments match the solid's inertia per unit mass: ⟨x² + y²⟩ = I_a/m and
///   ⟨x² + z²⟩ = ⟨y² + z²⟩ = I_t/m. The points sit at the middle of equal-volume slabs of
///   thickness ≤ t, so ⟨z²⟩ is low by ≤ t²/12 per slab on the shaft (midpoint rule) and the caps
///   add as much again: allowed error t²/6 on I_t/m and, for the radial moment (exact on the shaft,
///   midpoint rule in the caps), t²/6 on I_a/m;
/// - along the axis, the points' cumulative distribution follows the exact cross-section profile:
///   within half of the largest slab's share of points (each slab's points sit at its volume
///   median, and the slab bounds are at the exact volume fractions).
#[test]
fn satellite_points_fill_the_volume_evenly() {
    let shapes = [
        paper_rod(),
        Shape::from_length_and_diameter(0.003, 0.003),
        Shape::from_length_and_diameter(0.02, 0.002),
    ];
    for shape in shapes {
        let mass = shape.mass_properties(1.0);
        let (axial, transverse) = (mass.axial / mass.mass, mass.transverse / mass.mass);
        for n in [10, 25, 99, 100, 400, 1600, 6400] {
            let sp = SatellitePoints::new(shape, n);
            let p = sp.points();
            assert_eq!(p.len(), n);
            assert_eq!(sp.weight(), shape.volume() / n as f64);
            let inside = p.iter().filter(|&&s| distance_to_axis(shape, s) < shape.radius).count();
            assert_eq!(inside, n, "{shape:?}, n = {n}");
            let centroid = p.iter().copied().sum::<DVec3>() / n as f64;
            assert!(
                centroid.length() <= 1e-12 * shape.length(),
                "{shape:?}, n = {n}: centroid {centroid}"
            );
            let mean = |f: &dyn Fn(DVec3) -> f64| p.iter().map(|&s| f(s)).sum::<f64>() / n as f64;
            let ia = mean(&|s| s.x * s.x + s.y * s.y);
            let itx = mean(&|s| s.y * s.y + s.z * s.z);
            let ity = mean(&|s| s.x * s.x + s.z * s.z);
            // Slabs: the distinct heights; their bounds lie halfway between in volume, so the
            // thickest slab is at most the largest gap between neighbouring heights, or twice the
            // distance from an end height to its tip.
            let mut heights: Vec<f64> = p.iter().map(|s| s.z).collect();
            heights.sort_by(f64::total_cmp);
            heights.dedup();
            let half = 0.5 * shape.length();
            let t = heights
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(2.0 * (heights[0] + half), f64::max)
                .max(2.0 * (half - heights[heights.len() - 1]));
            let bound = t * t / 6.0;
            let (ea, ex, ey) = (ia - axial, itx - transverse, ity - transverse);
            println!(
                "L {:.0} mm n {n}: t = {:.3} mm, I_a/m {:+.2e} rel, I_t/m {:+.2e} {:+.2e} rel, bound {:.2e} {:.2e} rel",
                shape.length() * 1e3,
                t * 1e3,
                ea / axial,
                ex / transverse,
                ey / transverse,
                bound / axial,
                bound / transverse
            );
            assert!(ea.abs() <= bound && ex.abs() <= bound && ey.abs() <= bound, "{shape:?}, n = {n}");
            // Axial distribution: Kolmogorov distance to the exact profile.
            let mut largest_slab = 0;
            let mut ks: f64 = 0.0;
            let mut below = 0;
            for &z in &heights {
                let here = p.iter().filter(|s| s.z == z).count();
                largest_slab = largest_slab.max(here);
                let exact = exact_axial_cdf(shape, z);
                ks = ks.max((below as f64 / n as f64 - exact).abs());
                below += here;
                ks = ks.max((below as f64 / n as f64 - exact).abs());
            }
            let allowed = 0.5 * largest_slab as f64 / n as f64 + 1e-12;
            assert!(ks <= allowed, "{shape:?}, n = {n}: KS {ks} > {allowed}");
            if shape == paper_rod() && n == DEFAULT_SATELLITE_POINTS {
                println!("paper rod, default n: KS distance {ks:.4}, largest slab {largest_slab} points");
            }
        }
    }
}

/// Exact volume of the rod (centre `c`, rotation `q`) on the side `x < x_face` of the plane
/// `x = x_face`, by integrating the exact area of each cross-section's circular segment along the
/// axis (composite Simpson, 200 000 intervals). In the body frame the side is `n·s < d` with
/// `n = q* x̂` and `d = x_face − c_x`; the disc at height z (radius ρ) is cut by the line at
/// signed distance `c = (d − n_z z)/|n_⊥|` from its centre, keeping `ρ²(π − acos(c/ρ)) + c√(ρ² − c²)`.
/// The integrand is continuous with a continuous slope except where ρ has its square-root tip,
/// so the quadrature is good to far better than the 1e-6 V the comparisons need.
fn exact_split(shape: Shape, c: DVec3, q: DQuat, x_face: f64) -> f64 {
    let n = q.inverse() * DVec3::X;
    let d = x_face - c.x;
    let (r, h) = (shape.radius, shape.half_shaft());
    let perp = (n.x * n.x + n.y * n.y).sqrt();
    let area = |z: f64| {
        let beyond = (z.abs() - h).max(0.0);
        let rho2 = (r * r - beyond * beyond).max(0.0);
        let rho = rho2.sqrt();
        let rhs = d - n.z * z;
        if perp < 1e-12 {
            return if rhs > 0.0 { PI * rho2 } else { 0.0 };
        }
        let cut = rhs / perp;
        if cut >= rho {
            PI * rho2
        } else if cut <= -rho {
            0.0
        } else {
            rho2 * (PI - (cut / rho).acos()) + cut * (rho2 - cut * cut).sqrt()
        }
    };
    let intervals = 200_000;
    let (a, b) = (-h - r, h + r);
    let dz = (b - a) / intervals as f64;
    let mut sum = area(a) + area(b);
    for k in 1..intervals {
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * area(a + k as f64 * dz);
    }
    sum * dz / 3.0
}

/// The quadrature reference itself: a whole rod gives V, a plane through the centre V/2 (by
/// symmetry), to 1e-9 relative (Simpson with 2e5 intervals; the cap tips are the roughest part).
#[test]
fn exact_split_reference_is_sound() {
    let shape = paper_rod();
    let v = shape.volume();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..5 {
        let q = random_rotation(&mut rng);
        let c = DVec3::new(0.01, 0.0, 0.0);
        assert!((exact_split(shape, c, q, 0.02) - v).abs() <= 1e-9 * v);
        assert!((exact_split(shape, c, q, 0.01) - 0.5 * v).abs() <= 1e-9 * v);
        assert!(exact_split(shape, c, q, 0.0).abs() <= 1e-9 * v);
    }
}

/// Against the independent reference: a paper rod straddling the face x = 15 mm between two
/// 15 mm cells, centre 0, ±1, ±2.5 mm from the face, 40 random orientations (200 cases). The share
/// given to the lower cell converges to the exact split as n_sp grows. The error of a split comes
/// from the pieces the face cuts, each worth V/n; about n^(2/3) are cut, so the error should fall
/// like n^(-2/3) at least (2.5 times per quadrupling) if their errors add at random: the mean
/// absolute error must fall by at least 2 at each step n = 25, 100, 400, 1600, 6400 and be below
/// 0.1 % of V at 6400. At the default 100 points the mean must be below 1 % of V and the worst
/// case below 3.5 % (measured 3.0 %: a face along a disc of 8–9 points, at 0.9 mm spacing, can
/// misplace three or four of them).
#[test]
fn face_split_converges_to_exact() {
    let shape = paper_rod();
    let v = shape.volume();
    let grid = cubic_grid(0.015, [2, 1, 1]);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut cases = Vec::new();
    for _ in 0..40 {
        let q = random_rotation(&mut rng);
        for offset in [0.0, 0.001, -0.001, 0.0025, -0.0025] {
            let c = DVec3::new(0.015 + offset, 0.0075, 0.0075);
            cases.push((c, q, exact_split(shape, c, q, 0.015)));
        }
    }
    let mut previous = f64::INFINITY;
    for n in [25, 100, 400, 1600, 6400] {
        let points = SatellitePoints::new(shape, n);
        let errors: Vec<f64> = cases
            .iter()
            .map(|&(c, q, exact)| {
                let lower: f64 = shares_of(&points, &grid, c, q)
                    .iter()
                    .filter(|s| s.cell == 0)
                    .map(|s| s.volume)
                    .sum();
                (lower - exact).abs() / v
            })
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let worst = errors.iter().copied().fold(0.0, f64::max);
        let over = errors.iter().filter(|&&e| e > 0.02).count();
        println!(
            "n = {n:5}: split error mean {mean:.2e} V, worst {worst:.2e} V, {over} of {} over 2 %",
            errors.len()
        );
        assert!(mean < 0.5 * previous, "n = {n}: mean error {mean} did not halve from {previous}");
        previous = mean;
        if n == DEFAULT_SATELLITE_POINTS {
            assert!(worst < 0.035 && mean < 0.01, "default n: worst {worst}, mean {mean}");
        }
        if n == 6400 {
            assert!(mean < 0.001, "n = 6400: mean {mean}");
        }
    }
}

/// The centre-cell method gives all of V (exactly) to the cell `FluidGrid::cell_of` names for
/// the centre, whatever the orientation, and clamps centres outside the grid to the nearest cell.
#[test]
fn centre_cell_puts_everything_in_the_centre_cell() {
    let shape = paper_rod();
    let grid = cubic_grid(0.005, [6, 6, 6]);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let centre = CentreCell::new(shape);
    let mut poses = Vec::new();
    for _ in 0..500 {
        let p = DVec3::new(
            rng.random_range(0.0..0.03),
            rng.random_range(0.0..0.03),
            rng.random_range(0.0..0.03),
        );
        let mut out = Vec::new();
        centre.map_particle(&grid, p, &mut out);
        assert_eq!(
            out,
            vec![CellShare {
                cell: grid.cell_of(p).unwrap(),
                volume: shape.volume()
            }]
        );
        poses.push(Pose {
            position: p,
            orientation: random_rotation(&mut rng),
        });
    }
    let mut out = Vec::new();
    centre.map_particle(&grid, DVec3::new(-0.01, 0.012, 0.04), &mut out);
    assert_eq!(out[0].cell, grid.flat(0, 2, 5));
    // The bed version agrees with the cell counts.
    let mut solid = Vec::new();
    SolidVolumeMapper::new(VoidFractionMethod::CentreCell).map_bed(&grid, &poses, &vec![shape; poses.len()], &mut solid);
    // The mapper sums exactly and rounds once (`exact_sum`), so a cell of `n` particles holds
    // `n V` rounded once: the product of the count and the volume, and the comparison is exact.
    for (c, &s) in solid.iter().enumerate() {
        let count = poses.iter().filter(|p| grid.cell_of(p.position) == Some(c)).count();
        assert_eq!(s, count as f64 * shape.volume(), "cell {c}");
    }
}

/// The void fraction: an empty cell gives exactly 1, a partly filled one 1 − V_s/V_cell (to
/// rounding), and a cell packed beyond 1 − floor (or overfull) gives the floor exactly. The
/// default floor is SPEC §4's 0.3.
#[test]
fn void_fraction_floor() {
    assert_eq!(DEFAULT_VOID_FLOOR, 0.3);
    let grid = cubic_grid(0.015, [4, 1, 1]);
    let vc = grid.cell_volume();
    let solid = [0.0, 0.25 * vc, 0.8 * vc, 1.5 * vc];
    let mut eps = Vec::new();
    void_fraction(&grid, &solid, DEFAULT_VOID_FLOOR, &mut eps);
    assert_eq!(eps[0], 1.0);
    assert!((eps[1] - 0.75).abs() < 1e-15);
    assert_eq!(eps[2], 0.3);
    assert_eq!(eps[3], 0.3);
    // A cell packed with rods by the satellite mapping: 200 paper rods in one 15 mm cell (solid
    // fraction 200 × 7.78e-8 / 3.375e-6 ≈ 4.6) gives the floor.
    let points = SatellitePoints::new(paper_rod(), DEFAULT_SATELLITE_POINTS);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let poses: Vec<Pose> = (0..200)
        .map(|_| Pose {
            position: DVec3::new(0.0075, 0.0075, 0.0075),
            orientation: random_rotation(&mut rng),
        })
        .collect();
    let mut solid = Vec::new();
    let mut mapper = SolidVolumeMapper::new(VoidFractionMethod::SatellitePoints { points: 100 });
    mapper.map_bed(&grid, &poses, &vec![points.shape(); poses.len()], &mut solid);
    void_fraction(&grid, &solid, DEFAULT_VOID_FLOOR, &mut eps);
    assert_eq!(eps, vec![0.3, 1.0, 1.0, 1.0]);
}

/// Determinism: per-cell volumes of a bed of 4000 random rods (two shapes, random orientations,
/// on 5 mm cells so most rods cross faces) are bit-identical on 1, 2 and 3 threads, and the same
/// from a mapper reused for a second call.
#[test]
fn thread_count_does_not_change_the_volumes() {
    let grid = cubic_grid(0.005, [10, 10, 30]);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let shapes: Vec<Shape> = (0..4000)
        .map(|k| {
            if k % 3 == 0 {
                Shape::from_length_and_diameter(0.006, 0.002)
            } else {
                paper_rod()
            }
        })
        .collect();
    let poses: Vec<Pose> = (0..4000)
        .map(|_| Pose {
            position: DVec3::new(
                rng.random_range(0.0..0.05),
                rng.random_range(0.0..0.05),
                rng.random_range(0.0..0.15),
            ),
            orientation: random_rotation(&mut rng),
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut mapper = SolidVolumeMapper::new(VoidFractionMethod::default());
            let mut solid = Vec::new();
            mapper.map_bed(&grid, &poses, &shapes, &mut solid);
            let first: Vec<u64> = solid.iter().map(|s| s.to_bits()).collect();
            mapper.map_bed(&grid, &poses, &shapes, &mut solid);
            assert!(first.iter().zip(&solid).all(|(a, b)| *a == b.to_bits()));
            first
        })
    };
    let one = run(1);
    assert!(one.iter().filter(|&&b| b != 0).count() > 1000, "the bed must fill many cells");
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// The scenario key: the default is satellite points, 100 per particle, and both variants read
/// from RON.
#[test]
fn method_reads_from_scenario_text() {
    assert_eq!(VoidFractionMethod::default(), VoidFractionMethod::SatellitePoints { points: 100 });
    let m: VoidFractionMethod = ron::from_str("SatellitePoints(points: 50)").unwrap();
    assert_eq!(m, VoidFractionMethod::SatellitePoints { points: 50 });
    let m: VoidFractionMethod = ron::from_str("CentreCell").unwrap();
    assert_eq!(m, VoidFractionMethod::CentreCell);
}
