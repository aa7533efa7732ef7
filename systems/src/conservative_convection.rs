//! The convection of the gas momentum in Eq. 7's conservative form (scenario key
//! `gas.convection_form: Conservative`):
//!
//! `∂(ρ ε u_a)/∂t + ∇·(ρ ε u u_a)`, written for the predictor as
//! `ρ ε (u*_a − u_a)/Δt + ρ [u_a (εⁿ⁺¹ − εⁿ)/Δt + Σ_b (F_b⁺ − F_b⁻)/h_b]`.
//!
//! `F_b± = φ_b± ũ_a±` is the flux of momentum through the sides of the face's control volume
//! normal to `b`. `φ = εⁿ uⁿ_b` is the volume flux of the previous step, whose velocities satisfy
//! continuity. `ũ_a` is the face value of [`crate::convection::Convection`] (upwind, or van
//! Leer where the far point lies in the grid).
//!
//! - Along `a` the sides are the centres of the two cells the face separates:
//!   `φ = ε_c (u_a,below + u_a,above)/2` ([`centre_momentum_flux`]).
//! - Across `a` they are the edges: `φ = ε_edge (u_b + u_b')/2` of the two `b`-faces on the
//!   edge, with `ε` averaged over the four cells around it.
//!
//! Neighbouring control volumes share each side's flux, so over the whole gas the convection only
//! carries momentum in and out through the boundaries. The advective form
//! ([`crate::vans`]) moves momentum between columns of different void fraction; it agrees with
//! this form only to discretisation error.
//!
//! At the boundaries:
//! - a side wall has no flux through it;
//! - the distributor brings in the inflow with no tangential velocity, so the face value there
//!   is the boundary's;
//! - the outlet carries out what reaches it (zero gradient).

use crate::face_stencil::FaceStencil;
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
/// `ρ [u_a (εⁿ⁺¹ − εⁿ)/Δt + Σ_b (F_b⁺ − F_b⁻)/h_b]` on the face of `st` (module docs), the term
/// the predictor takes in place of `ρ ε (u·∇)u_a`.
pub(crate) fn conservative_convection(fields: &GasFields, s: &GasSettings, st: &FaceStencil) -> f64 {
    let g = &fields.grid;
    let h = g.spacing;
    let a = st.a;
    let top_face = st.idx[a] == g.dims[a];
    let old = |c: [usize; 3]| fields.void_fraction_old[g.flat(c[0], c[1], c[2])];
    let new = |c: [usize; 3]| fields.void_fraction[g.flat(c[0], c[1], c[2])];
    let mut divergence = 0.0;
    for b in 0..3 {
        let [minus, plus] = st.neighbours[b];
        let [far_minus, far_plus] = st.far[b];
        let [below, above] = if b == a {
            let above = if top_face {
                // Out through the outlet, the velocity of zero gradient.
                s.density * old(st.lo) * st.here * st.here
            } else {
                centre_momentum_flux(fields, s, a, st.hi)
            };
            [centre_momentum_flux(fields, s, a, st.lo), above]
        } else {
            [-1isize, 1].map(|side| {
                let interior = st.across(fields, b, side).is_some();
                let eps = st.edge_mean(fields, &fields.void_fraction_old, b, side);
                let [in_lo, in_hi] = st.edge_velocities(fields, b, side);
                let phi = eps * 0.5 * (in_lo + in_hi);
                let value = if !interior {
                    // On a boundary: the boundary's own value, midway to the ghost.
                    0.5 * (st.here + if side > 0 { plus } else { minus })
                } else if (phi > 0.0) == (side > 0) {
                    // Flow out of this side: from the face itself, with the face behind it where
                    // that lies in the grid (as the neighbouring control volume sees it).
                    let behind = if side > 0 {
                        (st.idx[b] > 0).then_some(minus)
                    } else {
                        (st.idx[b] + 1 < g.dims[b]).then_some(plus)
                    };
                    s.numerics
                        .convection
                        .face_value(behind, st.here, if side > 0 { plus } else { minus })
                } else if side > 0 {
                    s.numerics.convection.face_value(far_plus, plus, st.here)
                } else {
                    s.numerics.convection.face_value(far_minus, minus, st.here)
                };
                s.density * phi * value
            })
        };
        divergence += (above - below) / h[b];
    }
    let change = 0.5 * (new(st.lo) + new(st.hi)) - 0.5 * (old(st.lo) + old(st.hi));
    s.density * st.here * change / s.time_step + divergence
}

/// `F = ρ φ ũ_a` through the centre of cell `c` along `a`, `φ = εⁿ_c (u_a,below + u_a,above)/2`
/// with the face value of the scheme: the flux shared by the control volumes of the cell's two
/// `a`-faces, and by a boundary half cell ([`crate::boundary_half_cells`]).
pub fn centre_momentum_flux(fields: &GasFields, s: &GasSettings, a: usize, c: [usize; 3]) -> f64 {
    let g = &fields.grid;
    let u = fields.velocity_component(a);
    let face = |m: isize| {
        let mut f = c;
        f[a] = m as usize;
        (0..=g.dims[a] as isize).contains(&m).then(|| u[fields.face_index(a, f)])
    };
    let mut upper = c;
    upper[a] += 1;
    let (below, above) = (u[fields.face_index(a, c)], u[fields.face_index(a, upper)]);
    let m = c[a] as isize;
    let phi = fields.void_fraction_old[g.flat(c[0], c[1], c[2])] * 0.5 * (below + above);
    let value = if phi > 0.0 {
        s.numerics.convection.face_value(face(m - 1), below, above)
    } else {
        s.numerics.convection.face_value(face(m + 2), above, below)
    };
    s.density * phi * value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convection::Convection;
    use crate::gas_settings::{ConvectionForm, GasNumerics};
    use crate::manufactured::{
        compact_velocity, interior_faces, interior_stencil, sampled_gas, velocity, velocity_gradient, void, void_gradient,
    };
    use glam::DVec3;

    fn settings(convection: Convection) -> GasSettings {
        GasSettings {
            density: 1.0,
            viscosity: 0.0,
            inflow_velocity: 0.0,
            time_step: 1e-4,
            pressure_tolerance: 1e-12,
            pressure_max_iterations: 100,
            gravity: DVec3::ZERO,
            numerics: GasNumerics {
                convection,
                convection_form: ConvectionForm::Conservative,
                ..GasNumerics::default()
            },
        }
    }

    /// `∇·(ε u u_a) = Σ_b (∂_b ε u_b u_a + ε ∂_b u_b u_a + ε u_b ∂_b u_a)` of the manufactured
    /// flow, with the derivatives worked out by hand ([`crate::manufactured`]).
    fn exact(x: DVec3, a: usize) -> f64 {
        let (u, gradient, eps, void_gradient) = (velocity(x), velocity_gradient(x), void(x), void_gradient(x));
        (0..3)
            .map(|b| void_gradient[b] * u[b] * u[a] + eps * gradient[b][b] * u[a] + eps * u[b] * gradient[a][b])
            .sum()
    }

    /// The mean error against [`exact`] over the interior faces of `n³` cells, the flow steady
    /// (`εⁿ⁺¹ = εⁿ`, so the storage term is zero).
    fn mean_error(n: usize, scheme: Convection) -> f64 {
        let mut gas = sampled_gas(n, velocity, void);
        gas.void_fraction_old.clone_from(&gas.void_fraction);
        let s = settings(scheme);
        let mut sum = 0.0;
        let mut count = 0;
        for a in 0..3 {
            for (idx, x) in interior_faces(n, a, 3) {
                let got = conservative_convection(&gas, &s, &interior_stencil(&gas, a, idx));
                sum += (got - exact(x, a)).abs();
                count += 1;
            }
        }
        sum / count as f64
    }

    /// The conservative form converges to `∇·(ε u u_a)` at the order of its scheme on the
    /// manufactured compressible flow with ε varying. The observed order of the mean error from
    /// 32 to 64 cells is within 0.2 of 1 for upwind (measured 0.91) and of 2 for van Leer (1.97).
    /// The largest error is first order for both: van Leer's limiter clips to upwind where a
    /// velocity component turns, as a bounded scheme must.
    #[test]
    fn the_conservative_form_converges_at_the_order_of_its_scheme() {
        let order = |scheme| (mean_error(32, scheme) / mean_error(64, scheme)).log2();
        let upwind = order(Convection::Upwind);
        assert!((upwind - 1.0).abs() < 0.2, "upwind: order {upwind}");
        let van_leer = order(Convection::VanLeer);
        assert!((van_leer - 2.0).abs() < 0.2, "van Leer: order {van_leer}");
    }

    /// The point of the form: it only moves momentum. Over a flow that vanishes near every
    /// boundary, with ε varying from cell to cell, the momentum fluxes out of all the faces'
    /// control volumes sum to zero to round-off (1e-12 of their absolute sum), with either scheme,
    /// because neighbouring control volumes share each side's flux.
    #[test]
    fn the_conservative_form_only_moves_momentum() {
        let n = 12;
        let mut gas = sampled_gas(n, compact_velocity, void);
        gas.void_fraction_old.clone_from(&gas.void_fraction);
        for scheme in [Convection::Upwind, Convection::VanLeer] {
            let s = settings(scheme);
            for a in 0..3 {
                let fluxes: Vec<f64> = interior_faces(n, a, 2)
                    .into_iter()
                    .map(|(idx, _)| conservative_convection(&gas, &s, &interior_stencil(&gas, a, idx)))
                    .collect();
                let net: f64 = fluxes.iter().sum();
                let scale: f64 = fluxes.iter().map(|f| f.abs()).sum();
                assert!(scale > 0.0);
                assert!(net.abs() < 1e-12 * scale, "{scheme:?}, component {a}: net {net} of {scale}");
            }
        }
    }
}
