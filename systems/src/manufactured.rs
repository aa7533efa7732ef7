//! Manufactured gas states for the tests of the gas discretisation: smooth fields, given in
//! closed form with their derivatives worked out by hand, sampled onto the staggered grid, so a
//! discrete operator can be compared with its continuous value and its order of accuracy read off.

use crate::face_stencil::FaceStencil;
use crate::fluid_grid::FluidGrid;
use crate::gas_fields::GasFields;
use glam::DVec3;

/// The gas on `n³` cells of the unit cube with each velocity component `velocity(x)[a]` at its
/// face centres and `void(x)` at the cell centres.
pub(crate) fn sampled_gas(n: usize, velocity: impl Fn(DVec3) -> [f64; 3], void: impl Fn(DVec3) -> f64) -> GasFields {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(1.0 / n as f64),
        dims: [n, n, n],
    };
    let mut fields = GasFields::new(grid, 0.0);
    for a in 0..3 {
        let mut dims = grid.dims;
        dims[a] += 1;
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let f = fields.face_index(a, [i, j, k]);
                    let value = velocity(face_centre(n, a, [i, j, k]))[a];
                    match a {
                        0 => fields.u[f] = value,
                        1 => fields.v[f] = value,
                        _ => fields.w[f] = value,
                    }
                }
            }
        }
    }
    for c in 0..grid.cell_count() {
        let [i, j, k] = grid.coords(c);
        fields.void_fraction[c] = void(DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) / n as f64);
    }
    fields
}

/// Centre of face `idx` normal to `a` on `n³` cells of the unit cube.
fn face_centre(n: usize, a: usize, idx: [usize; 3]) -> DVec3 {
    let mut x = DVec3::new(idx[0] as f64 + 0.5, idx[1] as f64 + 0.5, idx[2] as f64 + 0.5);
    x[a] -= 0.5;
    x / n as f64
}

/// The faces normal to `a` of `n³` cells whose neighbours, one face or cell further along each
/// axis, stay `margin − 1` cells clear of every boundary, with their centres.
pub(crate) fn interior_faces(n: usize, a: usize, margin: usize) -> Vec<([usize; 3], DVec3)> {
    let range = margin..=n - margin;
    let mut faces = Vec::new();
    for k in range.clone() {
        for j in range.clone() {
            for i in range.clone() {
                let idx = [i, j, k];
                if (0..3).any(|b| b != a && idx[b] == n - margin) {
                    continue;
                }
                faces.push((idx, face_centre(n, a, idx)));
            }
        }
    }
    faces
}

/// A smooth, compressible velocity (`∇·u ≠ 0`):
/// `u = (sin(x + 2y) + z², cos x sin z, xyz + sin z)`.
pub(crate) fn velocity(x: DVec3) -> [f64; 3] {
    [
        (x.x + 2.0 * x.y).sin() + x.z * x.z,
        x.x.cos() * x.z.sin(),
        x.x * x.y * x.z + x.z.sin(),
    ]
}

/// The gradient of [`velocity`], `gradient[a][b] = ∂_b u_a`.
pub(crate) fn velocity_gradient(x: DVec3) -> [[f64; 3]; 3] {
    let c = (x.x + 2.0 * x.y).cos();
    [
        [c, 2.0 * c, 2.0 * x.z],
        [-x.x.sin() * x.z.sin(), 0.0, x.x.cos() * x.z.cos()],
        [x.y * x.z, x.x * x.z, x.x * x.y + x.z.cos()],
    ]
}

/// A velocity that vanishes outside the middle half of the cube along every axis (a `sin²` bump
/// in each coordinate) and differs in each component, so a discrete operator's sum over the gas
/// has no boundary fluxes to hide in.
pub(crate) fn compact_velocity(x: DVec3) -> [f64; 3] {
    let inside = |t: f64| ((t - 0.5).abs() < 0.25).then(|| (4.0 * std::f64::consts::PI * (t - 0.25)).sin().powi(2));
    let bump = match (inside(x.x), inside(x.y), inside(x.z)) {
        (Some(a), Some(b), Some(c)) => a * b * c,
        _ => 0.0,
    };
    [bump * (1.0 + x.y), bump * x.z.cos(), -2.0 * bump * x.x]
}

/// A smooth void fraction, `ε = 0.6 + 0.1 (x + y² + sin z)`, between 0.6 and 0.89 on the cube.
pub(crate) fn void(x: DVec3) -> f64 {
    0.6 + 0.1 * (x.x + x.y * x.y + x.z.sin())
}

/// The gradient of [`void`].
pub(crate) fn void_gradient(x: DVec3) -> [f64; 3] {
    [0.1, 0.2 * x.y, 0.1 * x.z.cos()]
}

/// The stencil of face `idx` of component `a` whose neighbours all lie inside the grid, with its
/// far points where those do.
pub(crate) fn interior_stencil(fields: &GasFields, a: usize, idx: [usize; 3]) -> FaceStencil {
    let u = fields.velocity_component(a);
    let at = |b: usize, d: isize| {
        let mut f = idx;
        let n = if b == a { fields.grid.dims[b] + 1 } else { fields.grid.dims[b] } as isize;
        let m = f[b] as isize + d;
        (0..n).contains(&m).then(|| {
            f[b] = m as usize;
            u[fields.face_index(a, f)]
        })
    };
    let mut lo = idx;
    lo[a] -= 1;
    let near = |b: usize, d: isize| at(b, d).expect("an interior face's neighbours lie in the grid");
    FaceStencil {
        a,
        idx,
        eps: fields.face_void_fraction(a, idx[0], idx[1], idx[2]),
        lo,
        hi: idx,
        here: near(a, 0),
        neighbours: [0, 1, 2].map(|b| [near(b, -1), near(b, 1)]),
        far: [0, 1, 2].map(|b| [at(b, -2), at(b, 2)]),
    }
}
