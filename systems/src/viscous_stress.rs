//! The viscous force density on the gas at a face of the staggered grid, in the momentum
//! equation of [`crate::vans`], in one of two forms (scenario key `gas.viscous_stress`):
//!
//! - [`ViscousStress::Laplacian`]: `ε ∇·((μ + μ_t) ∇u)`, the face's void fraction taken out of the
//!   divergence and the transposed velocity gradient left out (the form before 2026-12-17).
//! - [`ViscousStress::Deviatoric`]: Eq. 7's `∇·(ε τ)` with the full deviatoric stress
//!   `τ = (μ + μ_t) (∇u + (∇u)ᵀ − ⅔ (∇·u) I)`. This is what CFDEM's solvers write
//!   (`divVoidfractionTau`: `−∇·(ε ν_eff ∇U) − ∇·(ε ν_eff dev2((∇U)ᵀ))`, `dev2(A) = A − ⅔ tr(A) I`),
//!   and it matters because the volume-averaged velocity is not divergence-free, `∇·u ≠ 0`
//!   wherever the void fraction changes.
//!
//! Both are finite volumes on the control volume of the face, a cell long along its own axis `a`.
//! The stress `τ_ab` is taken where the control volume's sides normal to `b` lie:
//!
//! - along `a`, at the centres of the two cells the face separates, where `∂_a u_a` and `∇·u` are
//!   the cell's own differences;
//! - across `a` (`b ≠ a`), on the edges shared with the neighbouring faces, where `∂_b u_a` and
//!   `∂_a u_b` are the differences of the two faces either side of the edge, `μ_t` and `ε` the
//!   means of the four cells around it (of the two cells beside it on a boundary).
//!
//! At a side wall `u_b` vanishes all along the wall, so `∂_a u_b = 0` there and the shear is the
//! wall function's alone, as in the Laplacian form. At the distributor `∂_a w` is that of the
//! inflow faces. At the outlet the velocity has zero gradient along z, so the top faces carry no
//! `∂_z` terms.

use crate::face_stencil::FaceStencil;
use crate::gas_fields::GasFields;
use crate::gas_settings::{DistributorShear, GasSettings, ViscousStress};
use crate::turbulence_fields::TurbulenceFields;
/// The viscous force density on the gas (N/m³) on the face of `stencil`, in the form
/// [`GasSettings::viscous_stress`] chooses.
pub(crate) fn viscous_force(fields: &GasFields, s: &GasSettings, stencil: &FaceStencil) -> f64 {
    match s.numerics.viscous_stress {
        ViscousStress::Laplacian => laplacian(fields, s, stencil),
        ViscousStress::Deviatoric => deviatoric(fields, s, stencil),
    }
}

/// `ε_face (μ ∇²u_a + ∇·(μ_t ∇u_a))`, each axis by central differences.
fn laplacian(fields: &GasFields, s: &GasSettings, st: &FaceStencil) -> f64 {
    let h = fields.grid.spacing;
    let eps = st.eps;
    let turbulence = fields.turbulence.as_ref();
    let here = st.here;
    let mut laplacian = 0.0;
    let mut eddy_diffusion = 0.0;
    for b in 0..3 {
        let [minus, plus] = st.neighbours[b];
        laplacian += (plus - 2.0 * here + minus) / (h[b] * h[b]);
        if let Some(t) = turbulence {
            let [below, above] = eddy_face_viscosity(fields, t, s, st.a, b, st.lo, st.hi);
            eddy_diffusion += (above * (plus - here) - below * (here - minus)) / (h[b] * h[b]);
        }
    }
    match turbulence {
        None => s.viscosity * eps * laplacian,
        Some(_) => s.viscosity * eps * laplacian + eps * eddy_diffusion,
    }
}

/// `Σ_b ∂_b (ε τ_ab)` with `τ_ab = μ_eff (∂_b u_a + ∂_a u_b − ⅔ δ_ab ∇·u)`: the flux of each side
/// of the control volume is `ε μ_eff (∂_b u_a + T)`, where `T` is `∂_a u_a − ⅔ ∇·u` of the cell
/// along `a` and `∂_a u_b` of the edge across it.
fn deviatoric(fields: &GasFields, s: &GasSettings, st: &FaceStencil) -> f64 {
    let g = &fields.grid;
    let h = g.spacing;
    let a = st.a;
    let top_face = st.idx[a] == g.dims[a];
    let void = |c: [usize; 3]| fields.void_fraction[g.flat(c[0], c[1], c[2])];
    let mut force = 0.0;
    for b in 0..3 {
        let [minus, plus] = st.neighbours[b];
        let mu_eff = match fields.turbulence.as_ref() {
            Some(t) => eddy_face_viscosity(fields, t, s, a, b, st.lo, st.hi).map(|e| s.viscosity + e),
            None => [s.viscosity; 2],
        };
        let (eps, transposed) = if b == a {
            let above = if top_face { 0.0 } else { normal_excess(fields, a, st.hi) };
            ([void(st.lo), void(st.hi)], [normal_excess(fields, a, st.lo), above])
        } else {
            (
                [-1, 1].map(|side| st.edge_mean(fields, &fields.void_fraction, b, side)),
                [-1, 1].map(|side| {
                    let [in_lo, in_hi] = st.edge_velocities(fields, b, side);
                    (in_hi - in_lo) / h[a]
                }),
            )
        };
        let below = eps[0] * mu_eff[0] * ((st.here - minus) / h[b] + transposed[0]);
        let above = eps[1] * mu_eff[1] * ((plus - st.here) / h[b] + transposed[1]);
        force += (above - below) / h[b];
    }
    force
}

/// `∂_a u_a − ⅔ ∇·u` at the centre of cell `c`: the part of the normal stress `τ_aa / μ_eff`
/// beyond the Laplacian's `∂_a u_a`.
fn normal_excess(fields: &GasFields, a: usize, c: [usize; 3]) -> f64 {
    let h = fields.grid.spacing;
    let difference = |b: usize| {
        let mut upper = c;
        upper[b] += 1;
        let u = fields.velocity_component(b);
        (u[fields.face_index(b, upper)] - u[fields.face_index(b, c)]) / h[b]
    };
    let divergence = difference(0) + difference(1) + difference(2);
    difference(a) - 2.0 / 3.0 * divergence
}

/// Eddy viscosity at the two flux locations, below and above along `b`, of the control volume
/// of a face of component `a` between cells `lo` and `hi` (`hi == lo` for a top face). Along `a`
/// they are the centres of `lo` and `hi`; across it, the edges shared with the next faces along
/// `b`, where `μ_t` is the mean of the four cells around the edge. An edge on a wall (side wall or
/// distributor) carries the wall viscosity in place of `μ + μ_t`, so it gives `μ_w − μ` here; one
/// on the outlet carries no stress (zero gradient). With [`DistributorShear::Inflow`] an edge on
/// the distributor carries the mean `μ_t` of the two bottom cells instead.
fn eddy_face_viscosity(
    fields: &GasFields,
    t: &TurbulenceFields,
    s: &GasSettings,
    a: usize,
    b: usize,
    lo: [usize; 3],
    hi: [usize; 3],
) -> [f64; 2] {
    let mu = s.viscosity;
    let g = &fields.grid;
    let cell = |c: [usize; 3]| g.flat(c[0], c[1], c[2]);
    let mu_t = &t.eddy_viscosity;
    if b == a {
        return [mu_t[cell(lo)], mu_t[cell(hi)]];
    }
    let n = g.dims[b] as isize;
    [-1isize, 1].map(|side| {
        let m = lo[b] as isize + side;
        if (0..n).contains(&m) {
            let (mut lo_across, mut hi_across) = (lo, hi);
            lo_across[b] = m as usize;
            hi_across[b] = m as usize;
            0.25 * (mu_t[cell(lo)] + mu_t[cell(hi)] + mu_t[cell(lo_across)] + mu_t[cell(hi_across)])
        } else if b == 2 && side > 0 {
            0.0
        } else if b == 2 && s.numerics.distributor_shear == DistributorShear::Inflow {
            0.5 * (mu_t[cell(lo)] + mu_t[cell(hi)])
        } else {
            0.5 * (t.wall_viscosity[cell(lo)][b] + t.wall_viscosity[cell(hi)][b]) - mu
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gas_settings::GasNumerics;
    use crate::k_epsilon::KEpsilonConstants;
    use crate::manufactured::{
        compact_velocity, interior_faces, interior_stencil, sampled_gas, velocity, velocity_gradient, void, void_gradient,
    };
    use crate::turbulence_fields::TurbulenceFields;
    use glam::DVec3;

    fn settings(viscous_stress: ViscousStress) -> GasSettings {
        GasSettings {
            density: 1.2,
            viscosity: 1.0,
            inflow_velocity: 0.0,
            time_step: 1e-4,
            pressure_tolerance: 1e-12,
            pressure_max_iterations: 100,
            gravity: DVec3::ZERO,
            numerics: GasNumerics {
                viscous_stress,
                ..GasNumerics::default()
            },
        }
    }

    /// For the manufactured fields of [`crate::manufactured`] with `μ` uniform, `∇·(ε τ)_a = Σ_b ∂_b ε τ_ab + ε μ (∇²u_a + ⅓ ∂_a ∇·u)` (since
    /// `Σ_b ∂_b ∂_a u_b = ∂_a ∇·u`), and the Laplacian form is `ε μ ∇²u_a`.
    fn exact(x: DVec3, mu: f64) -> ([f64; 3], [f64; 3]) {
        let s = (x.x + 2.0 * x.y).sin();
        let gradient = velocity_gradient(x);
        let laplacian = [-5.0 * s + 2.0, -2.0 * x.x.cos() * x.z.sin(), -x.z.sin()];
        let divergence = gradient[0][0] + gradient[1][1] + gradient[2][2];
        let divergence_gradient = [-s + x.y, -2.0 * s + x.x, -x.z.sin()];
        let eps = void(x);
        let deviatoric = [0, 1, 2].map(|a| {
            let stress = |b: usize| {
                let dilatation = if a == b { 2.0 / 3.0 * divergence } else { 0.0 };
                mu * (gradient[a][b] + gradient[b][a] - dilatation)
            };
            (0..3).map(|b| void_gradient(x)[b] * stress(b)).sum::<f64>() + eps * mu * (laplacian[a] + divergence_gradient[a] / 3.0)
        });
        (deviatoric, laplacian.map(|l| eps * mu * l))
    }

    /// The largest error of each form against its exact value, and of the Laplacian form
    /// against the deviatoric exact value, over all components and interior faces of `n³` cells.
    fn errors(n: usize) -> [f64; 3] {
        let fields = sampled_gas(n, velocity, void);
        let mut largest = [0.0f64; 3];
        for a in 0..3 {
            for (idx, x) in interior_faces(n, a, 2) {
                let st = interior_stencil(&fields, a, idx);
                let (deviatoric, laplacian) = exact(x, 1.0);
                let got_deviatoric = viscous_force(&fields, &settings(ViscousStress::Deviatoric), &st);
                let got_laplacian = viscous_force(&fields, &settings(ViscousStress::Laplacian), &st);
                largest[0] = largest[0].max((got_deviatoric - deviatoric[a]).abs());
                largest[1] = largest[1].max((got_laplacian - laplacian[a]).abs());
                largest[2] = largest[2].max((got_laplacian - deviatoric[a]).abs());
            }
        }
        largest
    }

    /// Both forms converge to their continuous terms at second order, the order of central
    /// differences and of the void fraction averaged to faces and edges: observed order from 16
    /// to 32 cells within 0.25 of 2 (a first-order slip, such as the edge's void fraction taken
    /// from one cell, shows as 1). The fields are smooth and compressible, so the transposed and
    /// dilatational parts and the gradient of ε all count: the Laplacian form misses the
    /// deviatoric term by more than 100 times the deviatoric form's error.
    #[test]
    fn both_forms_converge_at_second_order_to_their_terms() {
        let [coarse, fine] = [errors(16), errors(32)];
        for (form, m) in [("deviatoric", 0), ("laplacian", 1)] {
            let order = (coarse[m] / fine[m]).log2();
            assert!((order - 2.0).abs() < 0.25, "{form}: order {order} ({} → {})", coarse[m], fine[m]);
        }
        assert!(fine[2] > 100.0 * fine[0], "the forms differ by {} only", fine[2]);
    }

    /// Total momentum: the deviatoric form is the divergence of a stress, so over a velocity that
    /// vanishes near every boundary the viscous forces on the gas sum to zero, here to round-off
    /// (1e-12 of their absolute sum), with the void fraction and the eddy viscosity varying
    /// from cell to cell. The Laplacian form, with ε outside the divergence, does not conserve
    /// momentum where ε varies: its net force is more than 1e-4 of the absolute sum.
    #[test]
    fn the_deviatoric_stress_only_moves_momentum() {
        let n = 12;
        let mut fields = sampled_gas(n, compact_velocity, void);
        let s = settings(ViscousStress::Deviatoric);
        let mut turbulence = TurbulenceFields::uniform(&fields.grid, 0.05, 0.5, &s, &KEpsilonConstants::default());
        for (c, mu_t) in turbulence.eddy_viscosity.iter_mut().enumerate() {
            *mu_t *= 1.0 + 0.5 * ((c * 7919) % 13) as f64 / 13.0;
        }
        fields.turbulence = Some(turbulence);
        for form in [ViscousStress::Deviatoric, ViscousStress::Laplacian] {
            let s = settings(form);
            for a in 0..3 {
                let forces: Vec<f64> = interior_faces(n, a, 1)
                    .into_iter()
                    .map(|(idx, _)| viscous_force(&fields, &s, &interior_stencil(&fields, a, idx)))
                    .collect();
                let net: f64 = forces.iter().sum();
                let scale: f64 = forces.iter().map(|f| f.abs()).sum();
                assert!(scale > 0.0);
                match form {
                    ViscousStress::Deviatoric => assert!(net.abs() < 1e-12 * scale, "component {a}: net {net} of {scale}"),
                    ViscousStress::Laplacian => assert!(net.abs() > 1e-4 * scale, "component {a}: net {net} of {scale}"),
                }
            }
        }
    }
}
