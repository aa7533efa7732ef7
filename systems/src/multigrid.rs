//! Aggregation multigrid for the pressure-correction operator `A = −∇·(c ∇)` of
//! [`crate::pressure_poisson`], used as the preconditioner of its conjugate-gradient solve.
//!
//! # Operator
//!
//! On a structured grid of `nx × ny × nz` cells with face coefficients `c_f` (the layout of
//! [`FaceCoefficients`]), row `i` of `A` is
//!
//! ```text
//! (A x)_i = d_i x_i − Σ_{f = (i, j) interior} c_f x_j,    d_i = Σ_{f ∋ i} c_f  (+ c_top again on top cells)
//! ```
//!
//! A boundary face contributes to the diagonal only (its coefficient is zero on walls and on the
//! inflow face: Neumann); a top face counts twice, the ghost value `−x_i` of the fixed pressure
//! `δp = 0` on it (Dirichlet). `A` is symmetric positive definite as soon as one top coefficient
//! is positive.
//!
//! # Hierarchy
//!
//! Cells are grouped in aggregates of `2 × 2 × 2` (Hutchinson & Raithby's additive correction
//! multigrid): coarse cell `(I, J, K)` holds the fine cells `i ∈ {2I, 2I + 1}`, likewise `j`, `k`,
//! that exist, so an odd dimension `n` gives `⌈n/2⌉` coarse cells, the last one of a single fine
//! layer (10 × 10 × 66 → 5 × 5 × 33 → 3 × 3 × 17 → 2 × 2 × 9; 100 × 100 × 66 → 50 × 50 × 33
//! → … → 7 × 7 × 5 → 4 × 4 × 3). The prolongation `P` copies a coarse value to its fine cells
//! (piecewise constant), the restriction is `Pᵀ` (a sum over the aggregate), and the coarse operator is the Galerkin product `A_c = Pᵀ A P`. With piecewise
//! constant `P`, faces inside an aggregate cancel and `A_c` is again a seven-point operator of the
//! same form, whose coefficient on a coarse face is the sum of the fine coefficients on it:
//!
//! ```text
//! c_{I+½,J,K} = Σ_{j ∈ J, k ∈ K} c_{2I (or nx) + ½, j, k}   (and likewise on y- and z-faces);
//! ```
//!
//! the top (Dirichlet) and wall (Neumann) faces carry over by the same sums. Coarsening stops at
//! [`COARSEST_CELLS`] cells, where `A_c` is factorised by a dense Cholesky decomposition.
//!
//! # V-cycle
//!
//! On level `ℓ`, from `x = 0`, with `ω =` [`CORRECTION`]:
//!
//! 1. pre-smooth: [`SWEEPS`] red–black Gauss–Seidel sweeps, red cells (`i + j + k` even) then black;
//! 2. restrict the residual `b_c = Pᵀ (b − A x)`, solve `A_c x_c = b_c` by the V-cycle of level
//!    `ℓ + 1` (exactly on the coarsest) and correct `x ← x + ω P x_c`;
//! 3. post-smooth: the same sweeps in the reverse order, black then red.
//!
//! The post-smoother is the `A`-adjoint of the pre-smoother, so the error propagation
//! `E = Kᵀ (I − ω P B_c Pᵀ A) K` (`K` the pre-smoother's) is `A`-self-adjoint; since Gauss–Seidel
//! is a contraction in the `A`-norm and `ω P B_c Pᵀ A` is `A`-positive semidefinite for any `ω > 0`
//! and SPD `B_c`, every eigenvalue of `E` is below 1 and the preconditioner `B = (I − E) A⁻¹` is
//! symmetric positive definite, as the conjugate-gradient method requires. Piecewise-constant
//! aggregation makes `A_c` about twice too stiff for smooth errors (its coarse faces see the
//! fine-grid gradient over one cell, not over two), which `ω` compensates (over-correction:
//! Blaheta 1988; Braess 1995). [`SWEEPS`] = 2 and `ω` = 1.9 gave the fewest fine-grid passes per
//! solve on bed columns like those of `benches/pressure_solve.rs`, with contrasts of 10 and 1e4
//! (8–14 iterations to 1e-8 from 6 600 to 660 000 cells; one sweep needs 14–26, `ω` = 1 about
//! twice as many).
//!
//! # Determinism
//!
//! Every kernel is parallel over grid rows and writes each value from a fixed expression (a cell
//! of one colour only reads cells of the other colour; a coarse cell sums its fine cells in a
//! fixed order); nothing is reduced across threads, so the result is bit-identical whatever the
//! number of threads.

use crate::serial_time::on_one_thread;
use rayon::prelude::*;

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

/// Levels of at most this many cells are not coarsened further but solved exactly (dense Cholesky).
pub const COARSEST_CELLS: usize = 64;

/// Red–black Gauss–Seidel sweeps before (and after) each coarse-grid correction.
pub const SWEEPS: usize = 2;

/// Scaling `ω` of the coarse-grid correction (over-correction of piecewise-constant aggregation).
pub const CORRECTION: f64 = 1.9;

/// Cells per rayon task in the row-parallel kernels, at most: a level is split over the pool's
/// threads in tasks of about `cells / threads`, or this many where that is more.
const CELLS_PER_TASK: usize = 4096;

/// Levels (and vectors) of fewer cells run on the calling thread: there the cost of handing work
/// to the pool exceeds the work (the paper's 10 × 10 × 66 fine level is above, its coarse levels
/// below). Either way each value comes from the same expression.
pub(crate) const PARALLEL_CELLS: usize = 4096;

/// Rows of `width` values per parallel task for a level of `rows` rows: an even share of the
/// pool's threads, capped at [`CELLS_PER_TASK`] cells.
fn rows_per_task(rows: usize, width: usize) -> usize {
    rows.div_ceil(rayon::current_num_threads()).min(CELLS_PER_TASK / width).max(1)
}

/// Run `kernel(row, out_row)` on every row of `width` values of `out`: in parallel tasks of
/// [`rows_per_task`] rows on large levels, in order on the calling thread on small ones.
fn for_rows<F>(out: &mut [f64], width: usize, kernel: F)
where
    F: Fn(usize, &mut [f64]) + Sync,
{
    if out.len() < PARALLEL_CELLS {
        on_one_thread(|| out.chunks_mut(width).enumerate().for_each(|(row, o)| kernel(row, o)));
    } else {
        let rows = rows_per_task(out.len() / width, width);
        out.par_chunks_mut(width)
            .enumerate()
            .with_min_len(rows)
            .for_each(|(row, o)| kernel(row, o));
    }
}

/// `values[f] = value(f)` for `f < len`, in parallel on large levels.
fn collect(len: usize, value: impl Fn(usize) -> f64 + Sync + Send) -> Vec<f64> {
    if len < PARALLEL_CELLS {
        on_one_thread(|| (0..len).map(value).collect())
    } else {
        (0..len).into_par_iter().with_min_len(rows_per_task(len, 1)).map(value).collect()
    }
}

/// The coefficients of the faces of grid row `(j, k)`.
struct RowFaces<'a> {
    /// The `nx + 1` x-faces of the row.
    x: &'a [f64],
    /// y-faces on the `j` and `j + 1` sides.
    south: &'a [f64],
    north: &'a [f64],
    /// z-faces on the `k` and `k + 1` sides.
    bottom: &'a [f64],
    top: &'a [f64],
    /// Weight of the top coefficient on the diagonal: 2 on the top row (ghost value), else 1.
    top_weight: f64,
}

impl RowFaces<'_> {
    /// The diagonals `d_i` of the row.
    #[inline(always)]
    fn diagonals(&self, d: &mut [f64]) {
        let faces = self.south.iter().zip(self.north).zip(self.bottom.iter().zip(self.top));
        for ((d, x), ((s, n), (b, t))) in d.iter_mut().zip(self.x.windows(2)).zip(faces) {
            *d = x[0] + x[1] + s + n + b + self.top_weight * t;
        }
    }

    /// `Σ c_f x_j` over the interior faces of cell `i` of the row (a missing neighbour row is a
    /// zero row): the four neighbours across rows, then the one before and the one after in the row.
    #[inline(always)]
    fn neighbour_sum(&self, around: &RowValues, i: usize) -> f64 {
        let nx = around.centre.len();
        let mut sum = self.south[i] * around.south[i]
            + self.north[i] * around.north[i]
            + self.bottom[i] * around.bottom[i]
            + self.top[i] * around.top[i];
        if i > 0 {
            sum += self.x[i] * around.centre[i - 1];
        }
        if i + 1 < nx {
            sum += self.x[i + 1] * around.centre[i + 1];
        }
        sum
    }
}

/// The values of a field on grid row `(j, k)` and its four neighbour rows (a zero row where the
/// neighbour is outside the grid).
struct RowValues<'a> {
    centre: &'a [f64],
    south: &'a [f64],
    north: &'a [f64],
    bottom: &'a [f64],
    top: &'a [f64],
}

/// The faces of grid row `row` of a level of `dims` cells with coefficients `c`.
fn row_faces(dims: [usize; 3], c: &FaceCoefficients, row: usize) -> RowFaces<'_> {
    let [nx, ny, nz] = dims;
    let k = row / ny;
    let fy = nx * (row + k);
    let fz = nx * row;
    RowFaces {
        x: &c.x[(nx + 1) * row..(nx + 1) * (row + 1)],
        south: &c.y[fy..fy + nx],
        north: &c.y[fy + nx..fy + 2 * nx],
        bottom: &c.z[fz..fz + nx],
        top: &c.z[fz + nx * ny..fz + nx * ny + nx],
        top_weight: if k + 1 == nz { 2.0 } else { 1.0 },
    }
}

/// The diagonals `d_i` of every cell of a level of `dims` cells with coefficients `c`.
fn diagonals(dims: [usize; 3], c: &FaceCoefficients) -> Vec<f64> {
    let mut d = vec![0.0; dims.iter().product()];
    for_rows(&mut d, dims[0], |row, out| row_faces(dims, c, row).diagonals(out));
    d
}

/// The seven-point operator of one level: cell counts, face coefficients and the diagonals
/// (worked out once per level, as every sweep needs them).
#[derive(Clone, Copy)]
struct Stencil<'a> {
    dims: [usize; 3],
    c: &'a FaceCoefficients,
    /// `d_i` of every cell, from [`diagonals`].
    d: &'a [f64],
}

impl<'a> Stencil<'a> {
    fn faces(&self, row: usize) -> RowFaces<'a> {
        row_faces(self.dims, self.c, row)
    }

    /// The diagonals of grid row `row`.
    fn row_diagonals(&self, row: usize) -> &'a [f64] {
        let nx = self.dims[0];
        &self.d[nx * row..nx * (row + 1)]
    }

    fn values<'v>(&self, x: &'v [f64], zeros: &'v [f64], row: usize) -> RowValues<'v> {
        let [nx, ny, nz] = self.dims;
        let (j, k) = (row % ny, row / ny);
        let at = |r: usize| &x[nx * r..nx * (r + 1)];
        RowValues {
            centre: at(row),
            south: if j > 0 { at(row - 1) } else { zeros },
            north: if j + 1 < ny { at(row + 1) } else { zeros },
            bottom: if k > 0 { at(row - ny) } else { zeros },
            top: if k + 1 < nz { at(row + ny) } else { zeros },
        }
    }

    /// `y = A x`.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let nx = self.dims[0];
        let zeros = vec![0.0; nx];
        for_rows(y, nx, |row, out| {
            let (faces, around) = (self.faces(row), self.values(x, &zeros, row));
            let d = self.row_diagonals(row);
            for (i, o) in out.iter_mut().enumerate() {
                *o = d[i] * around.centre[i] - faces.neighbour_sum(&around, i);
            }
        });
    }

    /// One half-sweep of red–black Gauss–Seidel on the cells of `colour` (0 red, 1 black):
    /// `to_i = (b_i + Σ c_f from_j) / d_i` there, `to_i = from_i` on the other colour. A cell of
    /// one colour only has neighbours of the other, so the half-sweep is order-free; the
    /// neighbour sums are formed for the cells of `colour` alone.
    fn half_sweep(&self, b: &[f64], from: &[f64], to: &mut [f64], colour: usize) {
        let [nx, ny, _] = self.dims;
        let zeros = vec![0.0; nx];
        for_rows(to, nx, |row, out| {
            let (faces, around) = (self.faces(row), self.values(from, &zeros, row));
            out.copy_from_slice(around.centre);
            let first = (colour + row % ny + row / ny) % 2;
            let (rhs, d) = (&b[nx * row..nx * (row + 1)], self.row_diagonals(row));
            for i in (first..nx).step_by(2) {
                out[i] = relax(d[i], rhs[i] + faces.neighbour_sum(&around, i));
            }
        });
    }

    /// The first red half-sweep from `x = 0`: `to_i = b_i / d_i` on red cells, 0 on black ones.
    fn half_sweep_from_zero(&self, b: &[f64], to: &mut [f64]) {
        let [nx, ny, _] = self.dims;
        for_rows(to, nx, |row, out| {
            let first = (row % ny + row / ny) % 2;
            let rhs = &b[nx * row..nx * (row + 1)];
            for (i, ((o, d), b)) in out.iter_mut().zip(self.row_diagonals(row)).zip(rhs).enumerate() {
                *o = if i % 2 == first { relax(*d, *b) } else { 0.0 };
            }
        });
    }

    /// `coarse = Pᵀ (b − A x)`: the residual summed over each aggregate, fine rows and cells in
    /// increasing order.
    fn restrict_residual(&self, b: &[f64], x: &[f64], coarse_dims: [usize; 3], coarse: &mut [f64]) {
        let [nx, ny, nz] = self.dims;
        let [cnx, cny, _] = coarse_dims;
        let zeros = vec![0.0; nx];
        for_rows(coarse, cnx, |coarse_row, out| {
            out.fill(0.0);
            let (cj, ck) = (coarse_row % cny, coarse_row / cny);
            for k in aggregate(ck, nz) {
                for j in aggregate(cj, ny) {
                    let row = j + ny * k;
                    let (faces, around) = (self.faces(row), self.values(x, &zeros, row));
                    let rhs = &b[nx * row..nx * (row + 1)];
                    let d = self.row_diagonals(row);
                    for (i, (b, (d, x))) in rhs.iter().zip(d.iter().zip(around.centre)).enumerate() {
                        out[i / 2] += b - (d * x - faces.neighbour_sum(&around, i));
                    }
                }
            }
        });
    }

    /// `x ← x + ω P x_c`.
    fn prolong_add(&self, coarse_dims: [usize; 3], coarse: &[f64], x: &mut [f64]) {
        let [nx, ny, _] = self.dims;
        let [cnx, cny, _] = coarse_dims;
        for_rows(x, nx, |row, out| {
            let coarse_row = (row % ny) / 2 + cny * ((row / ny) / 2);
            let from = &coarse[cnx * coarse_row..cnx * (coarse_row + 1)];
            for (pair, c) in out.chunks_mut(2).zip(from) {
                pair.iter_mut().for_each(|v| *v += CORRECTION * c);
            }
        });
    }

    /// Cell counts of the next coarser level.
    fn coarse_dims(&self) -> [usize; 3] {
        self.dims.map(|n| n.div_ceil(2))
    }

    /// The Galerkin coarse operator `Pᵀ A P`: each coarse face coefficient is the sum of the fine
    /// coefficients on that face.
    fn galerkin(&self) -> FaceCoefficients {
        let [nx, ny, nz] = self.dims;
        let [cnx, cny, cnz] = self.coarse_dims();
        let c = self.c;
        let x = collect((cnx + 1) * cny * cnz, |f| {
            let (i, j, k) = (f % (cnx + 1), (f / (cnx + 1)) % cny, f / ((cnx + 1) * cny));
            let fi = (2 * i).min(nx);
            let mut sum = 0.0;
            for fk in aggregate(k, nz) {
                for fj in aggregate(j, ny) {
                    sum += c.x[fi + (nx + 1) * (fj + ny * fk)];
                }
            }
            sum
        });
        let y = collect(cnx * (cny + 1) * cnz, |f| {
            let (i, j, k) = (f % cnx, (f / cnx) % (cny + 1), f / (cnx * (cny + 1)));
            let fj = (2 * j).min(ny);
            let mut sum = 0.0;
            for fk in aggregate(k, nz) {
                for fi in aggregate(i, nx) {
                    sum += c.y[fi + nx * (fj + (ny + 1) * fk)];
                }
            }
            sum
        });
        let z = collect(cnx * cny * (cnz + 1), |f| {
            let (i, j, k) = (f % cnx, (f / cnx) % cny, f / (cnx * cny));
            let fk = (2 * k).min(nz);
            let mut sum = 0.0;
            for fj in aggregate(j, ny) {
                for fi in aggregate(i, nx) {
                    sum += c.z[fi + nx * (fj + ny * fk)];
                }
            }
            sum
        });
        FaceCoefficients { x, y, z }
    }
}

/// The fine indices of aggregate `coarse` along an axis of `n` fine cells.
fn aggregate(coarse: usize, n: usize) -> std::ops::Range<usize> {
    2 * coarse..(2 * coarse + 2).min(n)
}

/// `rhs / diagonal`, or 0 for a cell without any face (an isolated cell stays at zero).
#[inline(always)]
fn relax(diagonal: f64, rhs: f64) -> f64 {
    if diagonal > 0.0 { rhs / diagonal } else { 0.0 }
}

/// `y = A x` on `dims` cells with coefficients `c`.
pub(crate) fn apply(dims: [usize; 3], c: &FaceCoefficients, x: &[f64], y: &mut [f64]) {
    let d = diagonals(dims, c);
    Stencil { dims, c, d: &d }.apply(x, y);
}

/// Dense Cholesky factor `A = L Lᵀ` of the coarsest operator.
struct DenseCholesky {
    n: usize,
    /// `L`, row-major, lower triangle (the upper triangle is unused).
    lower: Vec<f64>,
    /// `1 / L_ii`, or 0 for a pivot lost to rounding (a singular operator: the solve then leaves
    /// that unknown at zero, keeping the preconditioner semidefinite rather than failing).
    inverse_pivot: Vec<f64>,
}

impl DenseCholesky {
    fn new(stencil: Stencil) -> Self {
        let [nx, ny, nz] = stencil.dims;
        let n = nx * ny * nz;
        let mut a = vec![0.0; n * n];
        for row in 0..ny * nz {
            let faces = stencil.faces(row);
            let (j, k) = (row % ny, row / ny);
            for (i, diagonal) in stencil.row_diagonals(row).iter().enumerate() {
                let cell = i + nx * row;
                a[cell * n + cell] = *diagonal;
                let mut couple = |other: usize, coefficient: f64| {
                    a[cell * n + other] = -coefficient;
                };
                if i > 0 {
                    couple(cell - 1, faces.x[i]);
                }
                if i + 1 < nx {
                    couple(cell + 1, faces.x[i + 1]);
                }
                if j > 0 {
                    couple(cell - nx, faces.south[i]);
                }
                if j + 1 < ny {
                    couple(cell + nx, faces.north[i]);
                }
                if k > 0 {
                    couple(cell - nx * ny, faces.bottom[i]);
                }
                if k + 1 < nz {
                    couple(cell + nx * ny, faces.top[i]);
                }
            }
        }
        let mut inverse_pivot = vec![0.0; n];
        for col in 0..n {
            let original = a[col * n + col];
            let pivot = original - (0..col).map(|m| a[col * n + m] * a[col * n + m]).sum::<f64>();
            if pivot <= 1e-14 * original || pivot <= 0.0 {
                (0..=col).for_each(|m| a[col * n + m] = 0.0);
                (col + 1..n).for_each(|row| a[row * n + col] = 0.0);
                continue;
            }
            let l = pivot.sqrt();
            a[col * n + col] = l;
            inverse_pivot[col] = 1.0 / l;
            for row in col + 1..n {
                let s = a[row * n + col] - (0..col).map(|m| a[row * n + m] * a[col * n + m]).sum::<f64>();
                a[row * n + col] = s / l;
            }
        }
        Self {
            n,
            lower: a,
            inverse_pivot,
        }
    }

    /// `x = A⁻¹ b` by forward and backward substitution.
    fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        for row in 0..n {
            let s = b[row] - (0..row).map(|m| self.lower[row * n + m] * x[m]).sum::<f64>();
            x[row] = s * self.inverse_pivot[row];
        }
        for row in (0..n).rev() {
            let s = x[row] - (row + 1..n).map(|m| self.lower[m * n + row] * x[m]).sum::<f64>();
            x[row] = s * self.inverse_pivot[row];
        }
    }
}

/// Right-hand side, iterate and scratch of one coarse level.
struct Work {
    b: Vec<f64>,
    x: Vec<f64>,
    scratch: Vec<f64>,
}

impl Work {
    fn new(cells: usize) -> Self {
        Self {
            b: vec![0.0; cells],
            x: vec![0.0; cells],
            scratch: vec![0.0; cells],
        }
    }
}

/// One coarse level: cell counts, Galerkin coefficients and their diagonals.
struct CoarseLevel {
    dims: [usize; 3],
    c: FaceCoefficients,
    d: Vec<f64>,
}

impl CoarseLevel {
    fn stencil(&self) -> Stencil<'_> {
        Stencil {
            dims: self.dims,
            c: &self.c,
            d: &self.d,
        }
    }
}

/// The multigrid hierarchy of one operator: the fine coefficients (borrowed) and diagonals, the
/// Galerkin coarse levels, the Cholesky factor of the coarsest and the work vectors of one
/// V-cycle.
pub struct Multigrid<'a> {
    dims: [usize; 3],
    c: &'a FaceCoefficients,
    /// Diagonals of the fine level.
    d: Vec<f64>,
    /// Levels 1, 2, …; the last one is the coarsest.
    coarse: Vec<CoarseLevel>,
    coarsest: DenseCholesky,
    /// Scratch of the fine level.
    fine_scratch: Vec<f64>,
    /// Work vectors of levels 1, 2, ….
    work: Vec<Work>,
}

impl<'a> Multigrid<'a> {
    /// Build the hierarchy of `A = −∇·(c ∇)` on `dims` cells.
    pub fn new(dims: [usize; 3], c: &'a FaceCoefficients) -> Self {
        let d = diagonals(dims, c);
        let mut coarse: Vec<CoarseLevel> = Vec::new();
        loop {
            let last = coarse.last().map_or(Stencil { dims, c, d: &d }, CoarseLevel::stencil);
            let cells = last.dims.iter().product::<usize>();
            if cells <= COARSEST_CELLS || cells == 1 {
                break;
            }
            let (coarse_dims, coarse_c) = (last.coarse_dims(), last.galerkin());
            let coarse_d = diagonals(coarse_dims, &coarse_c);
            coarse.push(CoarseLevel {
                dims: coarse_dims,
                c: coarse_c,
                d: coarse_d,
            });
        }
        let last = coarse.last().map_or(Stencil { dims, c, d: &d }, CoarseLevel::stencil);
        let coarsest = on_one_thread(|| DenseCholesky::new(last));
        let work = coarse.iter().map(|level| Work::new(level.dims.iter().product())).collect();
        Self {
            dims,
            c,
            fine_scratch: vec![0.0; d.len()],
            d,
            coarse,
            coarsest,
            work,
        }
    }

    /// Number of levels, the fine one included.
    pub fn levels(&self) -> usize {
        self.coarse.len() + 1
    }

    /// `y = A x` on the fine level.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.fine().apply(x, y);
    }

    fn fine(&self) -> Stencil<'_> {
        Stencil {
            dims: self.dims,
            c: self.c,
            d: &self.d,
        }
    }

    /// `z = B r`: one V-cycle on `A z = r` from `z = 0`.
    pub fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        let Self {
            dims,
            c,
            d,
            coarse,
            coarsest,
            fine_scratch,
            work,
        } = self;
        let fine = Stencil { dims: *dims, c, d };
        let stencils: Vec<Stencil> = std::iter::once(fine).chain(coarse.iter().map(CoarseLevel::stencil)).collect();
        cycle(&stencils, coarsest, r, z, fine_scratch, work);
    }
}

/// The V-cycle on `stencils[0]` for `A x = b` from `x = 0`; `coarser` holds the work vectors of
/// `stencils[1..]`.
fn cycle(stencils: &[Stencil], coarsest: &DenseCholesky, b: &[f64], x: &mut [f64], scratch: &mut [f64], coarser: &mut [Work]) {
    let Some((level, rest)) = coarser.split_first_mut() else {
        on_one_thread(|| coarsest.solve(b, x));
        return;
    };
    let stencil = stencils[0];
    stencil.half_sweep_from_zero(b, scratch);
    stencil.half_sweep(b, scratch, x, 1);
    for _ in 1..SWEEPS {
        stencil.half_sweep(b, x, scratch, 0);
        stencil.half_sweep(b, scratch, x, 1);
    }
    let coarse_dims = stencils[1].dims;
    stencil.restrict_residual(b, x, coarse_dims, &mut level.b);
    cycle(&stencils[1..], coarsest, &level.b, &mut level.x, &mut level.scratch, rest);
    stencil.prolong_add(coarse_dims, &level.x, x);
    for _ in 0..SWEEPS {
        stencil.half_sweep(b, x, scratch, 1);
        stencil.half_sweep(b, scratch, x, 0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pressure_poisson::tests::noise;

    /// Coefficients on `dims` with walls, a closed bottom, an open top and a random factor per face.
    fn coefficients(dims: [usize; 3]) -> FaceCoefficients {
        let [nx, ny, nz] = dims;
        let random = |n: usize, seed| noise(n, seed).into_iter().map(|v| 1.5 + v).collect::<Vec<_>>();
        let mut c = FaceCoefficients {
            x: random((nx + 1) * ny * nz, 1),
            y: random(nx * (ny + 1) * nz, 2),
            z: random(nx * ny * (nz + 1), 3),
        };
        for f in 0..c.x.len() {
            if f % (nx + 1) == 0 || f % (nx + 1) == nx {
                c.x[f] = 0.0;
            }
        }
        for f in 0..c.y.len() {
            let j = (f / nx) % (ny + 1);
            if j == 0 || j == ny {
                c.y[f] = 0.0;
            }
        }
        c.z[..nx * ny].fill(0.0);
        c
    }

    /// The Galerkin coarse operator built from summed face coefficients equals `Pᵀ A P` applied
    /// to random vectors, with odd dimensions (a single-layer last aggregate) included.
    #[test]
    fn coarse_operator_is_galerkin_product() {
        let dims = [5, 4, 7];
        let c = coefficients(dims);
        let d = diagonals(dims, &c);
        let fine = Stencil { dims, c: &c, d: &d };
        let coarse_c = fine.galerkin();
        let coarse_d = diagonals(fine.coarse_dims(), &coarse_c);
        let coarse = Stencil {
            dims: fine.coarse_dims(),
            c: &coarse_c,
            d: &coarse_d,
        };
        assert_eq!(coarse.dims, [3, 2, 4]);
        let n = 5 * 4 * 7;
        let nc = 3 * 2 * 4;
        let xc = noise(nc, 7);
        let mut px = vec![0.0; n];
        fine.prolong_add(coarse.dims, &xc, &mut px);
        px.iter_mut().for_each(|v| *v /= CORRECTION);
        let mut apx = vec![0.0; n];
        fine.apply(&px, &mut apx);
        let mut galerkin = vec![0.0; nc];
        fine.restrict_residual(&vec![0.0; n], &px, coarse.dims, &mut galerkin);
        let mut direct = vec![0.0; nc];
        coarse.apply(&xc, &mut direct);
        for (g, d) in galerkin.iter().zip(&direct) {
            assert!((-g - d).abs() < 1e-12 * d.abs().max(1.0), "{g} vs {d}");
        }
    }

    /// The V-cycle is a symmetric positive definite operator: `⟨B u, v⟩ = ⟨u, B v⟩` and
    /// `⟨B u, u⟩ > 0` for random vectors.
    #[test]
    fn v_cycle_is_symmetric_positive_definite() {
        let dims = [9, 6, 13];
        let c = coefficients(dims);
        let mut mg = Multigrid::new(dims, &c);
        assert!(mg.levels() >= 2);
        let n = 9 * 6 * 13;
        for seed in 0..4 {
            let (u, v) = (noise(n, 10 + seed), noise(n, 20 + seed));
            let (mut bu, mut bv) = (vec![0.0; n], vec![0.0; n]);
            mg.precondition(&u, &mut bu);
            mg.precondition(&v, &mut bv);
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
            let (buv, ubv) = (dot(&bu, &v), dot(&u, &bv));
            assert!((buv - ubv).abs() < 1e-12 * buv.abs().max(ubv.abs()), "{buv} vs {ubv}");
            assert!(dot(&bu, &u) > 0.0);
        }
    }
}
