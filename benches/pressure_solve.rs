//! The pressure-correction solve of one gas step, `−∇·(c ∇δp) = b` to a relative residual of
//! 1e-8 from a zero guess, by three solvers:
//!
//! - `jacobi-pcg`: conjugate gradients with a diagonal preconditioner (the solver before the
//!   multigrid, kept here only for this comparison);
//! - `multigrid-pcg`: [`spheroflow_systems::pressure_poisson::solve`], conjugate gradients
//!   preconditioned by an aggregation-multigrid V-cycle;
//! - `faer-llt`: faer's sparse Cholesky, symbolic and numeric factorisation and solve (the
//!   coefficients change every gas step, so each step pays the factorisation), and
//!   `faer-llt-solve-only`, the triangular solves with a reused factorisation, for reference.
//!   On 100 × 100 × 66 one factorisation takes minutes and ~9 GB (faer orders by approximate
//!   minimum degree, whose fill on a 3D grid is large), so there faer is timed only once and only
//!   when `PRESSURE_BENCH_LARGE_FAER=1` is set.
//!
//! Grids: the paper's 10 × 10 × 66 cells and 100 × 100 × 66, cells of 0.015 m. Coefficients
//! `ε²/(ρ ε/Δt + β)/h²` of a bed: ε = 0.45, β = 2e4 kg/(m³ s) in the lower third, ε = 1,
//! β = 0 above (ρ = 1.2 kg/m³, Δt = 1e-4 s), face values the mean of the two cells. The
//! right-hand side is pseudo-random (every wavelength present). Before timing, each solver's
//! iteration count and true relative residual `‖b − A x‖/‖b‖` are printed.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{ColMut, Side};
use glam::DVec3;
use rayon::prelude::*;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::multigrid::FaceCoefficients;
use spheroflow_systems::pressure_poisson::{SolveReport, apply, solve};
use std::time::{Duration, Instant};

const TOLERANCE: f64 = 1e-8;
const MAX_ITERATIONS: usize = 100_000;
/// Grids up to this many cells time faer under criterion; larger ones once, on request.
const FAER_CRITERION_CELLS: usize = 100_000;
/// Environment variable asking for one timed faer run on the grids above [`FAER_CRITERION_CELLS`].
const LARGE_FAER: &str = "PRESSURE_BENCH_LARGE_FAER";

/// A pressure system of a fluidised bed on `dims` cells of 0.015 m.
struct Case {
    grid: FluidGrid,
    c: FaceCoefficients,
    b: Vec<f64>,
}

impl Case {
    fn new(dims: [usize; 3]) -> Self {
        let [nx, ny, nz] = dims;
        let h = 0.015;
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(h),
            dims,
        };
        let (rho, dt) = (1.2, 1e-4);
        let bed = |k: usize| 3 * k < nz;
        let eps = |k: usize| if bed(k) { 0.45 } else { 1.0 };
        let beta = |k: usize| if bed(k) { 2e4 } else { 0.0 };
        let coefficient = |below: usize, above: usize| {
            let (e, b) = (0.5 * (eps(below) + eps(above)), 0.5 * (beta(below) + beta(above)));
            e * e / (rho * e / dt + b) / (h * h)
        };
        let mut c = FaceCoefficients {
            x: vec![0.0; (nx + 1) * ny * nz],
            y: vec![0.0; nx * (ny + 1) * nz],
            z: vec![0.0; nx * ny * (nz + 1)],
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 1..nx {
                    c.x[i + (nx + 1) * (j + ny * k)] = coefficient(k, k);
                }
            }
            for j in 1..ny {
                for i in 0..nx {
                    c.y[i + nx * (j + (ny + 1) * k)] = coefficient(k, k);
                }
            }
        }
        for k in 1..=nz {
            for f in 0..nx * ny {
                c.z[f + nx * ny * k] = coefficient(k - 1, k.min(nz - 1));
            }
        }
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let b = (0..nx * ny * nz)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        Self { grid, c, b }
    }

    fn name(&self) -> String {
        let [nx, ny, nz] = self.grid.dims;
        format!("{nx}x{ny}x{nz}")
    }

    /// `‖b − A x‖ / ‖b‖`.
    fn relative_residual(&self, x: &[f64]) -> f64 {
        let mut ax = vec![0.0; x.len()];
        apply(&self.grid, &self.c, x, &mut ax);
        let r: f64 = ax.iter().zip(&self.b).map(|(a, b)| (b - a) * (b - a)).sum();
        (r / self.b.iter().map(|b| b * b).sum::<f64>()).sqrt()
    }

    /// The lower triangle of `A` in faer's compressed-column form.
    fn lower_triangle(&self) -> SparseColMat<usize, f64> {
        let [nx, ny, nz] = self.grid.dims;
        let c = &self.c;
        let mut entries = Vec::with_capacity(4 * nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let cell = i + nx * (j + ny * k);
                    let fx = i + (nx + 1) * (j + ny * k);
                    let fy = i + nx * (j + (ny + 1) * k);
                    let fz = cell;
                    let (ce, cn, ct) = (c.x[fx + 1], c.y[fy + nx], c.z[fz + nx * ny]);
                    let top = if k + 1 == nz { 2.0 } else { 1.0 };
                    let diagonal = c.x[fx] + ce + c.y[fy] + cn + c.z[fz] + top * ct;
                    entries.push(Triplet::new(cell, cell, diagonal));
                    if i + 1 < nx {
                        entries.push(Triplet::new(cell + 1, cell, -ce));
                    }
                    if j + 1 < ny {
                        entries.push(Triplet::new(cell + nx, cell, -cn));
                    }
                    if k + 1 < nz {
                        entries.push(Triplet::new(cell + nx * ny, cell, -ct));
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(nx * ny * nz, nx * ny * nz, &entries).expect("valid triplets")
    }
}

/// The chunked, thread-count independent dot product of the library.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(4096)
        .zip(b.par_chunks(4096))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    partial.iter().sum()
}

/// Conjugate gradients with the Jacobi (diagonal) preconditioner: the previous solver.
fn jacobi_pcg(case: &Case, x: &mut [f64]) -> SolveReport {
    let (grid, c, b) = (&case.grid, &case.c, &case.b);
    let [nx, ny, nz] = grid.dims;
    let n = grid.cell_count();
    let inverse_diagonal: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|cell| {
            let [i, j, k] = grid.coords(cell);
            let fx = i + (nx + 1) * (j + ny * k);
            let fy = i + nx * (j + (ny + 1) * k);
            let top = if k + 1 == nz { 2.0 } else { 1.0 };
            let d = c.x[fx] + c.x[fx + 1] + c.y[fy] + c.y[fy + nx] + c.z[cell] + top * c.z[cell + nx * ny];
            if d > 0.0 { 1.0 / d } else { 0.0 }
        })
        .collect();
    let mut r = vec![0.0; n];
    apply(grid, c, x, &mut r);
    r.par_iter_mut().zip(b).for_each(|(r, b)| *r = b - *r);
    let b_norm = dot(b, b).sqrt();
    let mut z: Vec<f64> = r.iter().zip(&inverse_diagonal).map(|(r, d)| r * d).collect();
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz = dot(&r, &z);
    for iteration in 0..MAX_ITERATIONS {
        let residual = dot(&r, &r).sqrt() / b_norm;
        if residual <= TOLERANCE {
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
    SolveReport {
        iterations: MAX_ITERATIONS,
        relative_residual: dot(&r, &r).sqrt() / b_norm,
        converged: false,
    }
}

fn multigrid_pcg(case: &Case, x: &mut [f64]) -> SolveReport {
    solve(&case.grid, &case.c, &case.b, x, TOLERANCE, MAX_ITERATIONS)
}

/// Factorise (symbolic and numeric) and solve.
fn faer_llt(case: &Case, x: &mut [f64]) {
    let llt = case.lower_triangle().sp_cholesky(Side::Lower).expect("SPD");
    x.copy_from_slice(&case.b);
    llt.solve_in_place(ColMut::from_slice_mut(x));
}

fn pressure_solve(criterion: &mut Criterion) {
    for dims in [[10, 10, 66], [100, 100, 66]] {
        let case = Case::new(dims);
        let name = case.name();
        let n = case.grid.cell_count();
        for (solver, run) in [
            ("jacobi-pcg", jacobi_pcg as fn(&Case, &mut [f64]) -> SolveReport),
            ("multigrid-pcg", multigrid_pcg),
        ] {
            let mut x = vec![0.0; n];
            let report = run(&case, &mut x);
            assert!(report.converged, "{solver} on {name}: {report:?}");
            println!(
                "{name} {solver}: {} iterations, true relative residual {:.2e}",
                report.iterations,
                case.relative_residual(&x)
            );
        }
        let faer_in_criterion = n <= FAER_CRITERION_CELLS;
        if faer_in_criterion || std::env::var_os(LARGE_FAER).is_some() {
            let mut x = vec![0.0; n];
            let start = Instant::now();
            let llt = case.lower_triangle().sp_cholesky(Side::Lower).expect("SPD");
            let factorised = start.elapsed();
            x.copy_from_slice(&case.b);
            llt.solve_in_place(ColMut::from_slice_mut(&mut x));
            let solved = start.elapsed();
            println!(
                "{name} faer-llt: direct, true relative residual {:.2e}; one run: factorisation {:.3} s, factorisation + solve {:.3} s, \
                 solve {:.3} s",
                case.relative_residual(&x),
                factorised.as_secs_f64(),
                solved.as_secs_f64(),
                (solved - factorised).as_secs_f64()
            );
        } else {
            println!("{name} faer-llt: skipped (minutes and ~9 GB on this grid); set {LARGE_FAER}=1 to time one run");
        }

        let mut group = criterion.benchmark_group(format!("pressure solve {name}"));
        group.sample_size(10).warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(if n > 100_000 { 12 } else { 3 }));
        group.bench_function(BenchmarkId::from_parameter("jacobi-pcg"), |bench| {
            bench.iter(|| {
                let mut x = vec![0.0; n];
                jacobi_pcg(&case, &mut x);
                x
            })
        });
        group.bench_function(BenchmarkId::from_parameter("multigrid-pcg"), |bench| {
            bench.iter(|| {
                let mut x = vec![0.0; n];
                multigrid_pcg(&case, &mut x);
                x
            })
        });
        if !faer_in_criterion {
            group.finish();
            continue;
        }
        group.bench_function(BenchmarkId::from_parameter("faer-llt"), |bench| {
            bench.iter(|| {
                let mut x = vec![0.0; n];
                faer_llt(&case, &mut x);
                x
            })
        });
        let llt = case.lower_triangle().sp_cholesky(Side::Lower).expect("SPD");
        group.bench_function(BenchmarkId::from_parameter("faer-llt-solve-only"), |bench| {
            bench.iter(|| {
                let mut x = case.b.clone();
                llt.solve_in_place(ColMut::from_slice_mut(&mut x));
                x
            })
        });
        group.finish();
    }
}

criterion_group!(benches, pressure_solve);
criterion_main!(benches);
