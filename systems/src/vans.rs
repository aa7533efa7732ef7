//! One gas step of the volume-averaged Navier–Stokes equations (Mema 2019, Eqs. 6–7; SPEC §4)
//! by a pressure-correction projection on the staggered grid of [`GasFields`].
//!
//! Momentum (non-conservative form, drag semi-implicit with `β = Σ K_p / V_cell`):
//!
//! `ρ ε (u* − uⁿ)/Δt + ρ ε (uⁿ·∇)uⁿ = V(uⁿ) − ε ∇pⁿ + ρ ε g − β (u* − ū_p) + f_explicit`,
//!
//! `V` the viscous force of [`crate::viscous_stress`]: `ε ∇·((μ + μ_t) ∇u)` by default, or Eq. 7's
//! `∇·(ε τ)` with the full deviatoric stress.
//!
//! then the pressure correction `δp` makes the new velocity `uⁿ⁺¹ = u* − a ∇δp`,
//! `a = ε / (ρ ε/Δt + β)`, satisfy continuity `(εⁿ⁺¹ − εⁿ)/Δt + ∇·(ε uⁿ⁺¹) = 0`:
//!
//! `∇·(ε a ∇δp) = ∇·(ε u*) + (εⁿ⁺¹ − εⁿ)/Δt`,  `pⁿ⁺¹ = pⁿ + δp`,
//!
//! or, with [`crate::gas_settings::VoidFractionRate::Omitted`] (CFDEM's default), the same
//! without the void fraction's rate: `∇·(ε uⁿ⁺¹) = 0`.
//!
//! Convection is first-order upwind or van Leer's bounded second-order scheme
//! ([`crate::convection`], [`GasNumerics::convection`](crate::gas_settings::GasNumerics::convection)), diffusion central. The advective form of
//! the convection is Eq. 7's conservative `∇·(ε ρ u u)` less `u` times continuity, which CFDEM's
//! solvers subtract too; the two agree to discretisation error (tested below). With
//! [`GasNumerics::convection_form`](crate::gas_settings::GasNumerics::convection_form) `Conservative` the predictor takes Eq. 7's own form instead
//! ([`crate::conservative_convection`]), whose fluxes only move momentum. Boundaries: the
//! bottom face imposes the superficial inflow `ε w = V_f` with no tangential velocity; the top face
//! holds `p = 0` with zero-gradient velocity; the side walls are no-slip.
//!
//! With a turbulence model ([`GasFields::turbulence`]) the eddy viscosity `μ_t` of the k–ε model
//! enters at the flux locations of each face's control volume: the cell centres either side of it
//! along its own axis, and the mean of the four cells around each edge across it. At a wall face
//! (side wall or distributor) the effective viscosity is the wall function's `μ_w` of the cells
//! beside it, so the wall shear is `τ_w = μ_w u / (h/2)`. A laminar gas (no turbulence fields)
//! takes the molecular viscosity `μ` alone, exactly as before the model existed.

use crate::conservative_convection::conservative_convection;
use crate::convection::Convection;
use crate::face_stencil::FaceStencil;
use crate::face_void_fractions::FaceVoidFractions;
use crate::fluid_grid::FluidGrid;
use crate::gas_fields::GasFields;
use crate::gas_settings::{ConvectionForm, GasSettings, VoidFractionRate};
use crate::multigrid::FaceCoefficients;
use crate::pressure_poisson::{SolveReport, solve};
use crate::serial_time::on_one_thread;
use crate::viscous_stress::viscous_force;
use rayon::prelude::*;

/// Whether face `idx` of component `a` is an unknown of the predictor (not a wall or inflow face).
#[inline]
fn is_free_face(fields: &GasFields, a: usize, idx: [usize; 3]) -> bool {
    let n = fields.grid.dims[a];
    idx[a] > 0 && (idx[a] < n || a == 2)
}

/// The cells a free face of component `a` separates: the one below it along `a`, and the one
/// above it, or `None` for a top face (whose other side is the outlet).
#[inline]
fn adjacent_cells(g: &FluidGrid, a: usize, idx: [usize; 3]) -> (usize, Option<usize>) {
    let mut lo = idx;
    lo[a] -= 1;
    let above = (idx[a] < g.dims[a]).then(|| g.flat(idx[0], idx[1], idx[2]));
    (g.flat(lo[0], lo[1], lo[2]), above)
}

/// The predicted velocity `u*` of component `a` at interior face `idx` (flat index `f`), with
/// the void fraction `eps` on that face.
fn predict(fields: &GasFields, s: &GasSettings, a: usize, idx: [usize; 3], f: usize, eps: f64) -> f64 {
    let g = &fields.grid;
    let h = g.spacing;
    let dt = s.time_step;
    let rho = s.density;
    let (n, stride) = g.face_layout(a);
    let u = fields.velocity_component(a);
    let here = u[f];
    // `u_a` on the face `d` steps along `b`, where that face lies in the grid.
    let inside = |b: usize, d: isize| {
        let m = idx[b] as isize + d;
        (0..n[b] as isize)
            .contains(&m)
            .then(|| u[(f as isize + d * stride[b] as isize) as usize])
    };
    // The next face along b, or beyond a boundary (only across one normal to b ≠ a, or the
    // outlet above a top face) its ghost value: the wall mirrored (no slip: `−u`), the inflow
    // plane mirrored (no tangential velocity: `−u`), or the outlet's zero gradient (`u`).
    let at = |b: usize, d: isize| {
        inside(b, d).unwrap_or_else(|| {
            let top = b == 2 && d > 0;
            (if top { 1.0 } else { -1.0 }) * here
        })
    };
    // The face two steps along b, where it lies inside the grid (the far point of the
    // second-order schemes; outside it, the face falls back to upwind).
    let beyond = inside;
    // The two cells this face separates (the top face has only the one below).
    let mut lo = idx;
    lo[a] -= 1;
    let hi = if idx[a] == g.dims[a] { lo } else { idx };
    let (cell_lo, above) = adjacent_cells(g, a, idx);
    let top_face = above.is_none();
    let cell_hi = above.unwrap_or(cell_lo);
    let ex = &fields.exchange;
    let beta = 0.5 * (ex.beta[cell_lo] + ex.beta[cell_hi]);
    let beta_up = 0.5 * (ex.beta_velocity[cell_lo][a] + ex.beta_velocity[cell_hi][a]);
    let explicit = 0.5 * (ex.explicit_force[cell_lo][a] + ex.explicit_force[cell_hi][a]);

    let mut convection = 0.0;
    let mut neighbours = [[0.0; 2]; 3];
    let mut far = [[None; 2]; 3];
    for b in 0..3 {
        let (minus, plus) = (at(b, -1), at(b, 1));
        neighbours[b] = [minus, plus];
        far[b] = [beyond(b, -2), beyond(b, 2)];
        // Velocity component b at this face: own value, or the mean of the four b-faces around it.
        let carrier = if b == a {
            here
        } else {
            let mut sum = 0.0;
            for (da, db) in [(0usize, 0usize), (0, 1), (1, 0), (1, 1)] {
                let mut c = idx;
                c[a] = if da == 0 { lo[a] } else { hi[a] };
                c[b] += db;
                sum += fields.velocity_component(b)[fields.face_index(b, c)];
            }
            0.25 * sum
        };
        let gradient = match s.numerics.convection {
            Convection::Upwind if carrier > 0.0 => (here - minus) / h[b],
            Convection::Upwind => (plus - here) / h[b],
            scheme => scheme.derivative(carrier, [minus, here, plus], far[b], h[b]),
        };
        convection += carrier * gradient;
    }
    let pressure_gradient = if top_face {
        (0.0 - fields.pressure[cell_lo]) / (0.5 * h[a])
    } else {
        (fields.pressure[cell_hi] - fields.pressure[cell_lo]) / h[a]
    };
    let stencil = FaceStencil {
        a,
        idx,
        eps,
        lo,
        hi,
        here,
        neighbours,
        far,
    };
    let viscous = viscous_force(fields, s, &stencil);
    let momentum_flux = match s.numerics.convection_form {
        ConvectionForm::Advective => rho * eps * convection,
        ConvectionForm::Conservative => conservative_convection(fields, s, &stencil),
    };
    let rhs = rho * eps * here / dt - momentum_flux + viscous - eps * pressure_gradient + rho * eps * s.gravity[a] + beta_up + explicit;
    rhs / (rho * eps / dt + beta)
}

/// `∇·(ε u)` of cell `[i, j, k]`: the fluxes `ε_f u_f` through its six faces over its widths,
/// with the face void fractions `eps` and the face velocities `u` (x, y, z components): the
/// discrete divergence whose balance the pressure correction enforces.
fn flux_divergence(fields: &GasFields, eps: &FaceVoidFractions, u: [&[f64]; 3], [i, j, k]: [usize; 3]) -> f64 {
    let h = fields.grid.spacing;
    let flux = |a: usize, idx: [usize; 3]| {
        let f = fields.face_index(a, idx);
        eps.on(a)[f] * u[a][f]
    };
    (flux(0, [i + 1, j, k]) - flux(0, [i, j, k])) / h.x
        + (flux(1, [i, j + 1, k]) - flux(1, [i, j, k])) / h.y
        + (flux(2, [i, j, k + 1]) - flux(2, [i, j, k])) / h.z
}

/// Advance the gas by one step of `settings.time_step` with the void fraction already updated
/// in `fields.void_fraction` and the exchange terms in `fields.exchange`.
pub fn advance_gas(fields: &mut GasFields, settings: &GasSettings) -> SolveReport {
    let g = fields.grid;
    let h = g.spacing;
    let dt = settings.time_step;

    let eps = FaceVoidFractions::of(fields);

    // Predictor.
    let mut predicted: [Vec<f64>; 3] = on_one_thread(|| [0, 1, 2].map(|a| vec![0.0; fields.velocity_component(a).len()]));
    for (a, out) in predicted.iter_mut().enumerate() {
        let (snapshot, eps) = (&*fields, eps.on(a));
        g.for_each_face(a, out, |f, idx, value| {
            *value = if is_free_face(snapshot, a, idx) {
                predict(snapshot, settings, a, idx, f, eps[f])
            } else if a == 2 && idx[2] == 0 {
                settings.inflow_velocity / eps[f]
            } else {
                0.0
            };
        });
    }

    // Face coefficients ε a / h² of the pressure equation (zero on walls and the inflow face).
    let faces = |a: usize| -> Vec<f64> {
        let mut out = vec![0.0; fields.velocity_component(a).len()];
        let eps = eps.on(a);
        g.for_each_face(a, &mut out, |f, idx, value| {
            if !is_free_face(fields, a, idx) {
                return;
            }
            let (below, above) = adjacent_cells(&g, a, idx);
            let beta = 0.5 * (fields.exchange.beta[below] + fields.exchange.beta[above.unwrap_or(below)]);
            let eps = eps[f];
            // The top face's neighbour is the outlet half a cell away; the ghost formulation of the
            // solver doubles the coefficient there, so it is given for a full cell here.
            *value = eps * eps / (settings.density * eps / dt + beta) / (h[a] * h[a]);
        });
        out
    };
    let c = FaceCoefficients {
        x: faces(0),
        y: faces(1),
        z: faces(2),
    };

    // Right-hand side: −(∇·(ε u*) + (εⁿ⁺¹ − εⁿ)/Δt), since the solver's operator is −∇·(c∇);
    // without the rate of the void fraction, −∇·(ε u*).
    let rate = settings.numerics.void_fraction_rate;
    let rhs: Vec<f64> = (0..g.cell_count())
        .into_par_iter()
        .map(|cell| {
            let div = flux_divergence(fields, &eps, [&predicted[0], &predicted[1], &predicted[2]], g.coords(cell));
            match rate {
                VoidFractionRate::Included => -(div + (fields.void_fraction[cell] - fields.void_fraction_old[cell]) / dt),
                VoidFractionRate::Omitted => -div,
            }
        })
        .collect();
    let mut correction = vec![0.0; g.cell_count()];
    // The solve times its own sections that run on one thread (the levels and vectors below
    // `PARALLEL_CELLS` cells).
    let report = solve(
        &g,
        &c,
        &rhs,
        &mut correction,
        settings.pressure_tolerance,
        settings.pressure_max_iterations,
    );

    // Correct the velocities: u = u* − a ∇δp on every free face (a = c h² / ε).
    for (a, out) in predicted.iter_mut().enumerate() {
        let coefficients = match a {
            0 => &c.x,
            1 => &c.y,
            _ => &c.z,
        };
        let eps = eps.on(a);
        g.for_each_face(a, out, |f, idx, value| {
            if coefficients[f] == 0.0 {
                return;
            }
            let (cell_below, cell_above) = adjacent_cells(&g, a, idx);
            let below = correction[cell_below];
            // Beyond the top face: the ghost value −δp of the fixed outlet pressure.
            let above = cell_above.map_or(-below, |c| correction[c]);
            // c = ε a / h², so a ∇δp = (c h²/ε)(above − below)/h = c h (above − below)/ε.
            *value -= coefficients[f] * h[a] * (above - below) / eps[f];
        });
    }
    let [u, v, w] = predicted;
    fields.u = u;
    fields.v = v;
    fields.w = w;
    on_one_thread(|| {
        fields.pressure.iter_mut().zip(&correction).for_each(|(p, d)| *p += d);
        fields.void_fraction_old.clone_from(&fields.void_fraction);
    });
    fields.last_solve = Some(report);
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convection::Convection;
    use crate::gas_settings::{DistributorShear, GasNumerics, ViscousStress};
    use glam::DVec3;
    use std::f64::consts::PI;

    /// Face `(i, j, k)` of component `a` from its flat index.
    fn face_coords(fields: &GasFields, a: usize, f: usize) -> [usize; 3] {
        let (d, _) = fields.grid.face_layout(a);
        [f % d[0], (f / d[0]) % d[1], f / (d[0] * d[1])]
    }

    /// [`predict`] at face `idx` of component `a`, with the face's index and void fraction.
    fn predict_at(fields: &GasFields, s: &GasSettings, a: usize, idx: [usize; 3]) -> f64 {
        let eps = fields.face_void_fraction(a, idx[0], idx[1], idx[2]);
        predict(fields, s, a, idx, fields.face_index(a, idx), eps)
    }

    /// An inviscid gas at rest in pressure, without gravity or particles, on 5 × 3 × `n` cells,
    /// the column `n` cells of `1/n` high.
    fn column(n: usize, convection: Convection) -> (GasFields, GasSettings) {
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::new(0.1, 0.1, 1.0 / n as f64),
            dims: [5, 3, n],
        };
        let settings = GasSettings {
            density: 1.0,
            viscosity: 0.0,
            inflow_velocity: 1.0,
            time_step: 1e-3,
            pressure_tolerance: 1e-12,
            pressure_max_iterations: 100,
            gravity: DVec3::ZERO,
            numerics: GasNumerics {
                convection,
                ..GasNumerics::default()
            },
        };
        (GasFields::new(grid, 1.0), settings)
    }

    /// The predictor's convective derivative along z, `(u − u*)/(Δt c)` for the carrier `c`,
    /// of a face of component `a` at `(2, 1, k)`; its largest error against `exact(z)` over the
    /// faces at heights in `[0.32, 0.68]` (a monotone stretch of `sin 2πz`, away from its
    /// extrema at 0.25 and 0.75 and from the ends of the column).
    fn largest_error(gas: &GasFields, s: &GasSettings, a: usize, carrier: impl Fn(f64) -> f64, exact: impl Fn(f64) -> f64) -> f64 {
        let n = gas.grid.dims[2];
        let h = 1.0 / n as f64;
        let offset = if a == 2 { 0.0 } else { 0.5 };
        (1..n)
            .map(|k| (k, (k as f64 + offset) * h))
            .filter(|(_, z)| (0.32..=0.68).contains(z))
            .map(|(k, z)| {
                let idx = [2, 1, k];
                let here = gas.velocity_component(a)[gas.face_index(a, idx)];
                let derivative = (here - predict_at(gas, s, a, idx)) / (s.time_step * carrier(here));
                (derivative - exact(z)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The scheme as the momentum predictor wires it, across a component's own axis and along
    /// it. (1) The x-velocity `u = sin 2πz` carried upwards by a uniform `w = 1`: its derivative
    /// along z is `2π cos 2πz`. (2) The z-velocity `w = 2 + sin 2πz` carrying itself: the same
    /// derivative. With no viscosity, pressure, gravity or drag the predictor is
    /// `u* = u − Δt c ∂u/∂z`, so its convective derivative is read off exactly. Van Leer must show
    /// the second order of `convection.rs` (observed order within 0.1 of 2 from 128 to 256 cells)
    /// and upwind the first (within 0.1 of 1): a far point taken from the wrong face, or a
    /// reconstruction from downwind, would show neither.
    #[test]
    fn the_predictor_convects_with_the_order_of_its_scheme() {
        let derivative = |z: f64| 2.0 * PI * (2.0 * PI * z).cos();
        for (scheme, expected) in [(Convection::VanLeer, 2.0), (Convection::Upwind, 1.0)] {
            let errors = |a: usize, n: usize| {
                let (mut gas, s) = column(n, scheme);
                let h = 1.0 / n as f64;
                if a == 0 {
                    for f in 0..gas.u.len() {
                        let [i, _, k] = face_coords(&gas, 0, f);
                        gas.u[f] = if i == 0 || i == 5 {
                            0.0
                        } else {
                            (2.0 * PI * (k as f64 + 0.5) * h).sin()
                        };
                    }
                    largest_error(&gas, &s, 0, |_| 1.0, derivative)
                } else {
                    for f in 0..gas.w.len() {
                        let [_, _, k] = face_coords(&gas, 2, f);
                        gas.w[f] = 2.0 + (2.0 * PI * k as f64 * h).sin();
                    }
                    largest_error(&gas, &s, 2, |w| w, derivative)
                }
            };
            for a in [0, 2] {
                let order = (errors(a, 128) / errors(a, 256)).log2();
                assert!((order - expected).abs() < 0.1, "{scheme:?}, component {a}: order {order}");
            }
        }
    }

    /// The shear on a tangential velocity at the distributor under k–ε. Take a uniform
    /// x-velocity U on the interior faces of a 5 × 3 × 4 column, no other motion, pressure or
    /// gravity, and uniform k and ε. Then a bottom-layer face away from the side walls feels only
    /// the shear towards the distributor's ghost value −U: `u* = U (1 − 2 Δt μ_eff / (ρ h²))`.
    /// `μ_eff` is the wall function's `μ_w` with `WallFunction`, and `μ + μ_t` of the bottom
    /// cells with `Inflow`, as the k–ε equations treat the distributor. Either form of the viscous
    /// stress gives it: with no flow through the distributor and ε uniform the deviatoric form's
    /// extra terms vanish.
    #[test]
    fn distributor_shear_is_the_wall_functions_or_the_inflows() {
        use crate::k_epsilon::KEpsilonConstants;
        use crate::turbulence_fields::TurbulenceFields;
        let grid = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.015),
            dims: [5, 3, 4],
        };
        let constants = KEpsilonConstants::default();
        let (k, e, u) = (0.05, 0.5, 2.0);
        let forms = [ViscousStress::Laplacian, ViscousStress::Deviatoric];
        for (shear, viscous_stress) in [DistributorShear::WallFunction, DistributorShear::Inflow]
            .into_iter()
            .flat_map(|shear| forms.map(|form| (shear, form)))
        {
            let settings = GasSettings {
                density: 1.2,
                viscosity: 1.8e-5,
                inflow_velocity: 0.0,
                time_step: 1e-4,
                pressure_tolerance: 1e-12,
                pressure_max_iterations: 100,
                gravity: DVec3::ZERO,
                numerics: GasNumerics {
                    distributor_shear: shear,
                    viscous_stress,
                    ..GasNumerics::default()
                },
            };
            let mut gas = GasFields::new(grid, 0.0);
            for f in 0..gas.u.len() {
                let [i, _, _] = face_coords(&gas, 0, f);
                gas.u[f] = if i == 0 || i == 5 { 0.0 } else { u };
            }
            let turbulence = TurbulenceFields::uniform(&grid, k, e, &settings, &constants);
            let cell = grid.flat(2, 1, 0);
            let mu_eff = match shear {
                DistributorShear::WallFunction => turbulence.wall_viscosity[cell].z,
                DistributorShear::Inflow => settings.viscosity + turbulence.eddy_viscosity[cell],
            };
            gas.turbulence = Some(turbulence);
            let h = grid.spacing.z;
            let expected = u * (1.0 - 2.0 * settings.time_step * mu_eff / (settings.density * h * h));
            let got = predict_at(&gas, &settings, 0, [2, 1, 0]);
            assert!(
                (got / expected - 1.0).abs() < 1e-12,
                "{shear:?}, {viscous_stress:?}: {got} against {expected}"
            );
        }
    }

    /// The continuity the correction enforces, cell by cell, on a column whose void fraction
    /// changes between the steps: `∇·(ε uⁿ⁺¹) = −(εⁿ⁺¹ − εⁿ)/Δt` with the rate included (Eq. 6),
    /// `∇·(ε uⁿ⁺¹) = 0` with it omitted (CFDEM's `useDDTvoidfraction off`). The divergence is
    /// the discrete one the pressure equation is built from ([`flux_divergence`]), so both hold
    /// to the solve's tolerance: 1e-12 relative residual, checked at 1e-9 of the largest rate
    /// term `|Δε|/Δt` (about 10 here). Each option must also miss the other's balance by that
    /// rate term, so a switch that did nothing would fail.
    #[test]
    fn continuity_holds_with_and_without_the_void_fractions_rate() {
        let n = 8;
        for rate in [VoidFractionRate::Included, VoidFractionRate::Omitted] {
            let (mut gas, mut s) = column(n, Convection::VanLeer);
            s.numerics.void_fraction_rate = rate;
            let g = gas.grid;
            for cell in 0..g.cell_count() {
                let [i, j, k] = g.coords(cell);
                gas.void_fraction_old[cell] = 0.6 + 0.05 * ((i + 2 * j + 3 * k) % 5) as f64;
                gas.void_fraction[cell] = 0.6 + 0.05 * ((3 * i + j + k) % 5) as f64;
            }
            let (old, new) = (gas.void_fraction_old.clone(), gas.void_fraction.clone());
            let eps = FaceVoidFractions::of(&gas);
            advance_gas(&mut gas, &s);
            let (mut largest_rate, mut own, mut other) = (0.0f64, 0.0f64, 0.0f64);
            for cell in 0..g.cell_count() {
                let div = flux_divergence(&gas, &eps, [&gas.u, &gas.v, &gas.w], g.coords(cell));
                let change = (new[cell] - old[cell]) / s.time_step;
                let (balance, missed) = match rate {
                    VoidFractionRate::Included => (div + change, div),
                    VoidFractionRate::Omitted => (div, div + change),
                };
                largest_rate = largest_rate.max(change.abs());
                own = own.max(balance.abs());
                other = other.max(missed.abs());
            }
            assert!(
                own < 1e-9 * largest_rate,
                "{rate:?}: continuity off by {own} against a rate of {largest_rate}"
            );
            assert!(other > 0.1 * largest_rate, "{rate:?}: the other balance holds too ({other})");
        }
    }

    /// The convection as Eq. 7 writes it, `∇·(ε u u_a)`, against the predictor's advective form
    /// `ε (u·∇) u_a`. The two differ by `u_a (∂ε/∂t + ∇·(ε u))`, zero by continuity, and CFDEM's
    /// solvers subtract that term from their conservative operator (`fvm::div(phi, U) −
    /// fvm::Sp(fvc::div(phi), U)` and the same for `ddt`), so what they solve is the advective form
    /// discretised another way. Here the conservative form is discretised as they do, on the face's
    /// control volume: fluxes `φ = ε u_b` on its sides, upwind face values, minus `u_a ∇·φ`. On
    /// the manufactured compressible flow both converge to `(u·∇) u_a` at first order (observed
    /// order from 32 to 64 cells within 0.3 of 1; the conservative form shows 0.8 there and 0.9
    /// from 64 to 96, still approaching its asymptote), and their difference falls at first order
    /// too: the two forms agree to the discretisation error of upwind convection.
    #[test]
    fn advective_and_conservative_convection_agree_to_discretisation_error() {
        use crate::manufactured::{interior_faces, sampled_gas, velocity, velocity_gradient, void};
        let errors = |n: usize| {
            let gas = sampled_gas(n, velocity, void);
            let h = 1.0 / n as f64;
            let mut s = column(n, Convection::Upwind).1;
            s.time_step = 1e-3;
            let g = gas.grid;
            let eps = |c: [usize; 3]| gas.void_fraction[g.flat(c[0], c[1], c[2])];
            let u = |b: usize, f: [usize; 3]| gas.velocity_component(b)[gas.face_index(b, f)];
            let mut largest = [0.0f64; 3];
            for a in 0..3 {
                for (idx, x) in interior_faces(n, a, 2) {
                    let here = u(a, idx);
                    let (mut lo, hi) = (idx, idx);
                    lo[a] -= 1;
                    let mut conservative = 0.0;
                    for b in 0..3 {
                        let step = |d: isize| {
                            let mut f = idx;
                            f[b] = (f[b] as isize + d) as usize;
                            f
                        };
                        let (minus, plus) = (u(a, step(-1)), u(a, step(1)));
                        let [below, above] = [0usize, 1].map(|side| {
                            if b == a {
                                let cell = if side == 0 { lo } else { hi };
                                let neighbour = if side == 0 { minus } else { plus };
                                eps(cell) * 0.5 * (here + neighbour)
                            } else {
                                let across = |c: [usize; 3]| {
                                    let mut d = c;
                                    d[b] = if side == 0 { c[b] - 1 } else { c[b] + 1 };
                                    d
                                };
                                let on_edge = |c: [usize; 3]| {
                                    let mut f = c;
                                    f[b] += side;
                                    u(b, f)
                                };
                                0.25 * (eps(lo) + eps(hi) + eps(across(lo)) + eps(across(hi))) * 0.5 * (on_edge(lo) + on_edge(hi))
                            }
                        });
                        let upper = if above > 0.0 { here } else { plus };
                        let lower = if below > 0.0 { minus } else { here };
                        conservative += (above * (upper - here) - below * (lower - here)) / h;
                    }
                    conservative /= gas.face_void_fraction(a, idx[0], idx[1], idx[2]);
                    let advective = (here - predict_at(&gas, &s, a, idx)) / s.time_step;
                    let gradient = velocity_gradient(x);
                    let exact: f64 = (0..3).map(|b| velocity(x)[b] * gradient[a][b]).sum();
                    largest[0] = largest[0].max((advective - exact).abs());
                    largest[1] = largest[1].max((conservative - exact).abs());
                    largest[2] = largest[2].max((advective - conservative).abs());
                }
            }
            largest
        };
        let [coarse, fine] = [errors(32), errors(64)];
        for (what, m) in [("advective", 0), ("conservative", 1), ("their difference", 2)] {
            let order = (coarse[m] / fine[m]).log2();
            assert!((order - 1.0).abs() < 0.3, "{what}: order {order} ({} → {})", coarse[m], fine[m]);
        }
    }
}
