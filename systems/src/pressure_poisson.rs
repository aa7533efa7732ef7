//! The pressure-correction equation of the projection step, `∇·(c ∇δp) = s`, on the cells of a
//! [`FluidGrid`], solved by the conjugate-gradient method preconditioned by one V-cycle of
//! aggregation multigrid ([`crate::multigrid`]).
//!
//! `c` lives on the cell faces (zero on walls and inflow faces: Neumann); cells on the top face
//! see a fixed pressure `δp = 0` on it (Dirichlet, through a ghost value `−δp`). The discrete
//! operator `A = −∇·(c∇)` is symmetric positive definite, and so is the V-cycle, so the
//! preconditioned conjugate-gradient method applies; its iteration count stays nearly constant as
//! the grid is refined and under strong coefficient contrasts (a dense bed), where a diagonal
//! preconditioner's count grows in proportion to the cells across the domain. Dot products are
//! summed over fixed chunks in a fixed order and the multigrid kernels reduce nothing across
//! threads, so the result does not depend on the number of threads.

use crate::fluid_grid::FluidGrid;
use crate::multigrid::{self, FaceCoefficients, Multigrid, PARALLEL_CELLS};
use crate::serial_time::on_one_thread;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Cells per chunk of the deterministic reductions.
const CHUNK: usize = 4096;

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Final residual norm over the right-hand-side norm.
    pub relative_residual: f64,
    /// Whether the tolerance was reached.
    pub converged: bool,
}

/// `Σ a_i b_i`, summed per chunk of [`CHUNK`] cells and then over the chunks in order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let chunk = |(x, y): (&[f64], &[f64])| -> f64 { x.iter().zip(y).map(|(p, q)| p * q).sum() };
    if a.len() < PARALLEL_CELLS {
        on_one_thread(|| a.chunks(CHUNK).zip(b.chunks(CHUNK)).map(chunk).collect::<Vec<f64>>().iter().sum())
    } else {
        a.par_chunks(CHUNK)
            .zip(b.par_chunks(CHUNK))
            .map(chunk)
            .collect::<Vec<f64>>()
            .iter()
            .sum()
    }
}

/// `kernel(a_chunk, b_chunk)` over matching chunks of `a` and `b`, in parallel on large grids.
fn zip_chunks(a: &mut [f64], b: &[f64], kernel: impl Fn(&mut [f64], &[f64]) + Sync) {
    if a.len() < PARALLEL_CELLS {
        on_one_thread(|| a.chunks_mut(CHUNK).zip(b.chunks(CHUNK)).for_each(|(a, b)| kernel(a, b)));
    } else {
        a.par_chunks_mut(CHUNK).zip(b.par_chunks(CHUNK)).for_each(|(a, b)| kernel(a, b));
    }
}

/// `x += α p`, `r −= α q` and the new `‖r‖²`, summed per chunk as in [`dot`].
fn update(x: &mut [f64], r: &mut [f64], p: &[f64], q: &[f64], alpha: f64) -> f64 {
    let chunk = |x: &mut [f64], r: &mut [f64], p: &[f64], q: &[f64]| -> f64 {
        let mut sum = 0.0;
        for ((x, r), (p, q)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(q)) {
            *x += alpha * p;
            *r -= alpha * q;
            sum += *r * *r;
        }
        sum
    };
    let partial: Vec<f64> = if x.len() < PARALLEL_CELLS {
        on_one_thread(|| {
            x.chunks_mut(CHUNK)
                .zip(r.chunks_mut(CHUNK))
                .zip(p.chunks(CHUNK).zip(q.chunks(CHUNK)))
                .map(|((x, r), (p, q))| chunk(x, r, p, q))
                .collect()
        })
    } else {
        x.par_chunks_mut(CHUNK)
            .zip(r.par_chunks_mut(CHUNK))
            .zip(p.par_chunks(CHUNK).zip(q.par_chunks(CHUNK)))
            .map(|((x, r), (p, q))| chunk(x, r, p, q))
            .collect()
    };
    partial.iter().sum()
}

/// `y = A x` with `A = −∇·(c ∇)` (SPD) on the cells of `grid`.
pub fn apply(grid: &FluidGrid, c: &FaceCoefficients, x: &[f64], y: &mut [f64]) {
    multigrid::apply(grid.dims, c, x, y);
}

/// Solve `−∇·(c ∇x) = b` for `x` (initial guess in `x`) to `‖r‖ ≤ tolerance ‖b‖`, with `r` the
/// recursively updated conjugate-gradient residual `b − A x`.
pub fn solve(grid: &FluidGrid, c: &FaceCoefficients, b: &[f64], x: &mut [f64], tolerance: f64, max_iterations: usize) -> SolveReport {
    let n = grid.cell_count();
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.fill(0.0);
        return SolveReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    let mut preconditioner = Multigrid::new(grid.dims, c);
    let mut r = vec![0.0; n];
    preconditioner.apply(x, &mut r);
    zip_chunks(&mut r, b, |r, b| r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r));
    let mut residual = dot(&r, &r).sqrt() / b_norm;
    if residual <= tolerance {
        return SolveReport {
            iterations: 0,
            relative_residual: residual,
            converged: true,
        };
    }
    let mut z = vec![0.0; n];
    preconditioner.precondition(&r, &mut z);
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz = dot(&r, &z);
    for iteration in 1..=max_iterations {
        preconditioner.apply(&p, &mut q);
        let alpha = rz / dot(&p, &q);
        residual = update(x, &mut r, &p, &q, alpha).sqrt() / b_norm;
        if residual <= tolerance {
            return SolveReport {
                iterations: iteration,
                relative_residual: residual,
                converged: true,
            };
        }
        preconditioner.precondition(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        zip_chunks(&mut p, &z, |p, z| p.iter_mut().zip(z).for_each(|(p, z)| *p = z + beta * *p));
    }
    SolveReport {
        iterations: max_iterations,
        relative_residual: residual,
        converged: false,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::DVec3;

    /// A 1D column (walls on the sides, no flux at the bottom, fixed pressure on top) with
    /// varying face coefficients: the conjugate-gradient solution must equal a direct tridiagonal
    /// (Thomas) solve of the same system to 1e-10 relative, and for unit coefficients and unit
    /// source it must approximate the continuous parabola `(H² − z²)/2` within the ghost-cell
    /// error `dz²/8` of the fixed-pressure face.
    #[test]
    fn column_matches_direct_solve() {
        let nz = 50;
        let dz = 0.02;
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::new(1.0, 1.0, dz),
            dims: [1, 1, nz],
        };
        for varying in [false, true] {
            let coefficient = |k: usize| {
                if varying {
                    (1.0 + 0.5 * (k as f64 * 0.7).sin()) / (dz * dz)
                } else {
                    1.0 / (dz * dz)
                }
            };
            let c = FaceCoefficients {
                x: vec![0.0; 2 * nz],
                y: vec![0.0; 2 * nz],
                z: (0..=nz).map(|k| if k == 0 { 0.0 } else { coefficient(k) }).collect(),
            };
            let b: Vec<f64> = (0..nz).map(|k| if varying { 1.0 + (k % 3) as f64 } else { 1.0 }).collect();
            let mut x = vec![0.0; nz];
            let report = solve(&grid, &c, &b, &mut x, 1e-13, 1000);
            assert!(report.converged, "{report:?}");
            // Thomas algorithm on rows  −c_k x_{k−1} + (c_k + c_{k+1} (×2 on top)) x_k − c_{k+1} x_{k+1} = b_k.
            let (mut lower, mut diag, mut upper) = (vec![0.0; nz], vec![0.0; nz], vec![0.0; nz]);
            for k in 0..nz {
                let (cb, ct) = (c.z[k], c.z[k + 1]);
                lower[k] = -cb;
                upper[k] = if k + 1 < nz { -ct } else { 0.0 };
                diag[k] = cb + if k + 1 < nz { ct } else { 2.0 * ct };
            }
            let (mut cp, mut dp) = (vec![0.0; nz], vec![0.0; nz]);
            for k in 0..nz {
                let m = diag[k] - if k > 0 { lower[k] * cp[k - 1] } else { 0.0 };
                cp[k] = upper[k] / m;
                dp[k] = (b[k] - if k > 0 { lower[k] * dp[k - 1] } else { 0.0 }) / m;
            }
            let mut direct = vec![0.0; nz];
            for k in (0..nz).rev() {
                direct[k] = dp[k] - if k + 1 < nz { cp[k] * direct[k + 1] } else { 0.0 };
            }
            for k in 0..nz {
                assert!(
                    (x[k] - direct[k]).abs() < 1e-10 * direct[0].abs(),
                    "cell {k}: {} vs {}",
                    x[k],
                    direct[k]
                );
            }
            if !varying {
                let h = nz as f64 * dz;
                for (k, v) in x.iter().enumerate() {
                    let z = (k as f64 + 0.5) * dz;
                    assert!((v - 0.5 * (h * h - z * z)).abs() <= dz * dz / 8.0 * (1.0 + 1e-9), "cell {k}: {v}");
                }
            }
        }
    }

    /// Deterministic values in [−1, 1) (a small LCG).
    pub(crate) fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    /// A column of `dims` cells with a dense bed in its lower third: the face coefficients are
    /// `1/contrast` there and 1 above (times a random factor in [0.5, 1.5) per face), zero on the
    /// walls and the bottom, open at the top.
    fn bed(dims: [usize; 3], contrast: f64) -> (FluidGrid, FaceCoefficients) {
        let [nx, ny, nz] = dims;
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.015),
            dims,
        };
        let level = |k: usize| if 3 * k < nz { 1.0 / contrast } else { 1.0 };
        let (rx, ry, rz) = (
            noise((nx + 1) * ny * nz, 1),
            noise(nx * (ny + 1) * nz, 2),
            noise(nx * ny * (nz + 1), 3),
        );
        let mut c = FaceCoefficients {
            x: vec![0.0; rx.len()],
            y: vec![0.0; ry.len()],
            z: vec![0.0; rz.len()],
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 1..nx {
                    let f = i + (nx + 1) * (j + ny * k);
                    c.x[f] = level(k) * (1.0 + 0.5 * rx[f]);
                }
            }
            for j in 1..ny {
                for i in 0..nx {
                    let f = i + nx * (j + (ny + 1) * k);
                    c.y[f] = level(k) * (1.0 + 0.5 * ry[f]);
                }
            }
        }
        for k in 1..=nz {
            let faces = nx * ny * k..nx * ny * (k + 1);
            for (c, r) in c.z[faces.clone()].iter_mut().zip(&rz[faces]) {
                *c = level(k - 1).min(level(k.min(nz - 1))) * (1.0 + 0.5 * r);
            }
        }
        (grid, c)
    }

    /// On small grids with odd dimensions (so aggregates of a single layer occur) and a dense-bed
    /// band of 1e4 coefficient contrast, the solution from a nonzero initial guess matches a dense
    /// Gaussian elimination of the same system to 1e-11 of its largest value.
    #[test]
    fn matches_direct_solve_with_strong_contrast() {
        for dims in [[5, 5, 17], [6, 3, 11], [1, 4, 33]] {
            let (grid, c) = bed(dims, 1e4);
            let n = grid.cell_count();
            assert!(Multigrid::new(dims, &c).levels() >= 2, "{dims:?} must exercise the coarse levels");
            let b = noise(n, 4);
            let mut x = noise(n, 5);
            let report = solve(&grid, &c, &b, &mut x, 1e-13, 200);
            assert!(report.converged, "{dims:?}: {report:?}");
            // Dense matrix column by column, A e_m, then elimination with partial pivoting.
            let mut a = vec![vec![0.0; n + 1]; n];
            let (mut unit, mut column) = (vec![0.0; n], vec![0.0; n]);
            for m in 0..n {
                unit[m] = 1.0;
                apply(&grid, &c, &unit, &mut column);
                unit[m] = 0.0;
                for (row, v) in a.iter_mut().zip(&column) {
                    row[m] = *v;
                }
            }
            for (row, b) in a.iter_mut().zip(&b) {
                row[n] = *b;
            }
            for col in 0..n {
                let pivot = (col..n).max_by(|p, q| a[*p][col].abs().total_cmp(&a[*q][col].abs())).unwrap();
                a.swap(col, pivot);
                let (upper, lower) = a.split_at_mut(col + 1);
                let pivot_row = &upper[col];
                for row in lower {
                    let factor = row[col] / pivot_row[col];
                    row[col..].iter_mut().zip(&pivot_row[col..]).for_each(|(v, p)| *v -= factor * p);
                }
            }
            let mut direct = vec![0.0; n];
            for row in (0..n).rev() {
                let s: f64 = (row + 1..n).map(|m| a[row][m] * direct[m]).sum();
                direct[row] = (a[row][n] - s) / a[row][row];
            }
            let scale = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (cell, (x, d)) in x.iter().zip(&direct).enumerate() {
                assert!((x - d).abs() <= 1e-11 * scale, "{dims:?} cell {cell}: {x} vs {d}");
            }
        }
    }

    /// The multigrid-preconditioned iteration count stays nearly flat when the grid is refined
    /// (8 × 8 × 22 to 64 × 64 × 176, 1 408 to 720 896 cells), with and without a 1e4 bed contrast:
    /// at most 14 iterations to 1e-8 on every grid, and the finest needs at most 5 more than the
    /// coarsest (measured: 7, 8, 8, 8 without contrast, 8, 11, 10, 12 with it; a diagonal
    /// preconditioner's count doubles with each refinement).
    #[test]
    fn iterations_stay_flat_under_refinement() {
        for contrast in [1.0, 1e4] {
            let counts: Vec<usize> = [[8, 8, 22], [16, 16, 44], [32, 32, 88], [64, 64, 176]]
                .into_iter()
                .map(|dims| {
                    let (grid, c) = bed(dims, contrast);
                    let b = noise(grid.cell_count(), 6);
                    let mut x = vec![0.0; grid.cell_count()];
                    let report = solve(&grid, &c, &b, &mut x, 1e-8, 100);
                    assert!(report.converged, "{dims:?}: {report:?}");
                    report.iterations
                })
                .collect();
            assert!(counts.iter().all(|n| *n <= 14), "contrast {contrast}: {counts:?}");
            assert!(counts[3] <= counts[0] + 5, "contrast {contrast}: {counts:?}");
        }
    }

    /// The solve is bit-identical in rayon pools of 1 and 2 threads, on a grid large enough
    /// (76 800 cells) for the kernels and reductions to run in parallel.
    #[test]
    fn bit_identical_across_thread_counts() {
        let (grid, c) = bed([40, 40, 48], 1e4);
        let b = noise(grid.cell_count(), 7);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut x = vec![0.0; grid.cell_count()];
                let report = solve(&grid, &c, &b, &mut x, 1e-10, 100);
                (report, x.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
            })
        };
        let (one, two) = (run(1), run(2));
        assert!(one.0.converged, "{:?}", one.0);
        assert_eq!(one.0, two.0);
        assert!(one.1 == two.1, "solutions differ between 1 and 2 threads");
    }
}
