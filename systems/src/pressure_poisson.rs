//! The pressure-correction equation of the projection step, `∇·(c ∇δp) = s`, on the cells of a
//! [`FluidGrid`], solved by the conjugate-gradient method with a Jacobi (diagonal) preconditioner.
//!
//! `c` lives on the cell faces (zero on walls and inflow faces: Neumann); cells on the top face
//! see a fixed pressure `δp = 0` on it (Dirichlet, through a ghost value `−δp`). The discrete
//! operator `A = −∇·(c∇)` is symmetric positive definite. Dot products are summed over fixed
//! chunks in a fixed order, so the result does not depend on the number of threads.

use crate::fluid_grid::FluidGrid;
use rayon::prelude::*;

/// Cells per chunk of the deterministic reductions.
const CHUNK: usize = 4096;

/// Face coefficients of `∇·(c ∇)`: `x[f]` on the x-faces (`(nx + 1) ny nz`, x fastest), and
/// likewise `y`, `z`; the top z-faces carry the Dirichlet coupling to `δp = 0`.
#[derive(Clone, Debug, Default)]
pub struct FaceCoefficients {
    /// On x-faces, already divided by `dx²`.
    pub x: Vec<f64>,
    /// On y-faces, already divided by `dy²`.
    pub y: Vec<f64>,
    /// On z-faces, already divided by `dz²`.
    pub z: Vec<f64>,
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Final residual norm over the right-hand-side norm.
    pub relative_residual: f64,
    /// Whether the tolerance was reached.
    pub converged: bool,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    partial.iter().sum()
}

/// `y = A x` with `A = −∇·(c ∇)` (SPD).
fn apply(grid: &FluidGrid, c: &FaceCoefficients, x: &[f64], y: &mut [f64]) {
    let [nx, ny, nz] = grid.dims;
    y.par_chunks_mut(nx).enumerate().for_each(|(row, out)| {
        let (j, k) = (row % ny, row / ny);
        for (i, o) in out.iter_mut().enumerate() {
            let cell = grid.flat(i, j, k);
            let xc = x[cell];
            let fx = i + (nx + 1) * (j + ny * k);
            let fy = i + nx * (j + (ny + 1) * k);
            let fz = i + nx * (j + ny * k);
            let (cw, ce) = (c.x[fx], c.x[fx + 1]);
            let (cs, cn) = (c.y[fy], c.y[fy + nx]);
            let (cb, ct) = (c.z[fz], c.z[fz + nx * ny]);
            let mut v = (cw + ce + cs + cn + cb + ct) * xc;
            if i > 0 {
                v -= cw * x[cell - 1];
            }
            if i + 1 < nx {
                v -= ce * x[cell + 1];
            }
            if j > 0 {
                v -= cs * x[cell - nx];
            }
            if j + 1 < ny {
                v -= cn * x[cell + nx];
            }
            if k > 0 {
                v -= cb * x[cell - nx * ny];
            }
            if k + 1 < nz {
                v -= ct * x[cell + nx * ny];
            } else {
                // Ghost value −x beyond the fixed-pressure top face.
                v += ct * xc;
            }
            *o = v;
        }
    });
}

fn diagonal(grid: &FluidGrid, c: &FaceCoefficients) -> Vec<f64> {
    let [nx, ny, nz] = grid.dims;
    (0..grid.cell_count())
        .into_par_iter()
        .map(|cell| {
            let [i, j, k] = grid.coords(cell);
            let fx = i + (nx + 1) * (j + ny * k);
            let fy = i + nx * (j + (ny + 1) * k);
            let fz = i + nx * (j + ny * k);
            let top = if k + 1 == nz { 2.0 } else { 1.0 };
            c.x[fx] + c.x[fx + 1] + c.y[fy] + c.y[fy + nx] + c.z[fz] + top * c.z[fz + nx * ny]
        })
        .collect()
}

/// Solve `−∇·(c ∇x) = b` for `x` (initial guess in `x`) to `‖r‖ ≤ tolerance ‖b‖`.
pub fn solve(grid: &FluidGrid, c: &FaceCoefficients, b: &[f64], x: &mut [f64], tolerance: f64, max_iterations: usize) -> SolveReport {
    let n = grid.cell_count();
    let inverse_diagonal: Vec<f64> = diagonal(grid, c).iter().map(|d| if *d > 0.0 { 1.0 / d } else { 0.0 }).collect();
    let mut r = vec![0.0; n];
    apply(grid, c, x, &mut r);
    r.par_iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return SolveReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    let mut z: Vec<f64> = r.iter().zip(&inverse_diagonal).map(|(r, d)| r * d).collect();
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz = dot(&r, &z);
    for iteration in 0..max_iterations {
        let residual = dot(&r, &r).sqrt() / b_norm;
        if residual <= tolerance {
            return SolveReport {
                iterations: iteration,
                relative_residual: residual,
                converged: true,
            };
        }
        apply(grid, c, &p, &mut q);
        let alpha = rz / dot(&p, &q);
        x.par_iter_mut().zip(&p).for_each(|(x, p)| *x += alpha * p);
        r.par_iter_mut().zip(&q).for_each(|(r, q)| *r -= alpha * q);
        z.par_iter_mut().zip(&r).zip(&inverse_diagonal).for_each(|((z, r), d)| *z = r * d);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut().zip(&z).for_each(|(p, z)| *p = z + beta * *p);
    }
    let residual = dot(&r, &r).sqrt() / b_norm;
    SolveReport {
        iterations: max_iterations,
        relative_residual: residual,
        converged: residual <= tolerance,
    }
}

#[cfg(test)]
mod tests {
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
}
