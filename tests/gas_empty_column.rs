//! The gas solver on an empty column (no particles, ε = 1).
//!
//! 1. Plug flow: a uniform inflow through the bottom leaves the column with the same mass flux
//!    through every horizontal plane, to the pressure solver's tolerance (continuity is what the
//!    projection enforces), with either convection scheme.
//! 2. Laminar duct flow: far from the inlet of a square duct the axial velocity takes the
//!    analytic fully developed profile (series solution of `∇²w = −G/μ` in a square with `w = 0`
//!    on the walls; e.g. White, *Viscous Fluid Flow*, Eq. 3-48). The scheme is second order in
//!    space (central diffusion, mirrored ghost values at the no-slip walls), so the error must
//!    fall by close to 4× when the cells are halved; we require at least 2.5× (pre-asymptotic
//!    range) and bound the errors at 10 % of the mean velocity on 8 × 8 cells and 3 % on 16 × 16
//!    (measured: 8.5 % and 2.3 %).

use glam::DVec3;
use spheroflow_systems::convection::Convection;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::{GasNumerics, GasSettings};
use spheroflow_systems::vans::advance_gas;
use std::f64::consts::PI;

fn settings(inflow: f64) -> GasSettings {
    GasSettings {
        density: 1.2,
        viscosity: 1.8e-5,
        inflow_velocity: inflow,
        time_step: 1e-4,
        pressure_tolerance: 1e-12,
        pressure_max_iterations: 10_000,
        gravity: DVec3::new(0.0, 0.0, -9.81),
        numerics: GasNumerics::default(),
    }
}

#[test]
fn uniform_inflow_conserves_mass_flux_through_every_plane() {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(0.015),
        dims: [10, 10, 66],
    };
    for convection in [Convection::Upwind, Convection::VanLeer] {
        let s = GasSettings {
            numerics: GasNumerics {
                convection,
                ..GasNumerics::default()
            },
            ..settings(2.89)
        };
        // Start from rest except the inflow face so the projection has work to do.
        let mut gas = GasFields::new(grid, 0.0);
        for steps in 0..200 {
            let report = advance_gas(&mut gas, &s);
            assert!(report.converged, "{convection:?}, step {steps}: {report:?}");
        }
        let inflow = s.density * s.inflow_velocity * 0.15 * 0.15;
        for k in 0..=66 {
            let flux = gas.mass_flux_through_layer(k, s.density);
            assert!(
                ((flux - inflow) / inflow).abs() < 1e-9,
                "{convection:?}, layer {k}: {flux} vs {inflow}"
            );
        }
    }
}

/// Analytic fully developed velocity in the square duct `[−a, a]²`, normalised by its mean.
fn duct_profile(x: f64, y: f64, a: f64) -> f64 {
    let term = |x: f64, y: f64| {
        let mut w = 0.0;
        for n in (1..200).step_by(2) {
            let nf = n as f64;
            let sign = if (n / 2) % 2 == 0 { 1.0 } else { -1.0 };
            w +=
                sign / (nf * nf * nf) * (1.0 - (nf * PI * y / (2.0 * a)).cosh() / (nf * PI / 2.0).cosh()) * (nf * PI * x / (2.0 * a)).cos();
        }
        w
    };
    // Mean over the square by the same series integrated: mean = Σ 8/(n⁴π)·(1 − tanh(nπ/2)·2/(nπ))·... ;
    // simpler and independent of the scheme: a fine midpoint quadrature.
    let m = 200;
    let mut mean = 0.0;
    for p in 0..m {
        for q in 0..m {
            let xs = -a + (p as f64 + 0.5) * 2.0 * a / m as f64;
            let ys = -a + (q as f64 + 0.5) * 2.0 * a / m as f64;
            mean += term(xs, ys);
        }
    }
    mean /= (m * m) as f64;
    term(x, y) / mean
}

/// Largest deviation, in units of the mean velocity, of the computed axial velocity from the
/// analytic profile over the cells of the row next to the mid-plane, at 3/4 of the height.
fn duct_error(n: usize) -> f64 {
    let width = 0.02;
    let a = 0.5 * width;
    let h = width / n as f64;
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(h),
        dims: [n, n, 4 * n],
    };
    // Re = ρ V D / μ = 1.2 · 0.01 · 0.02 / 1.8e-5 ≈ 13: entrance length ≈ 0.06 Re D ≈ 16 mm,
    // below the 60 mm of column under the sampling plane. Starting from a plug, the slowest
    // transient decays with τ = 2a²/(π² ν) ≈ 1.4 s; 8 s is 6τ (residual e⁻⁶ ≈ 0.25 %).
    let mut s = settings(0.01);
    s.gravity = DVec3::ZERO;
    s.time_step = 5e-3;
    s.pressure_tolerance = 1e-9;
    let mut gas = GasFields::new(grid, 0.01);
    for _ in 0..1600 {
        advance_gas(&mut gas, &s);
    }
    let (j, k) = (n / 2, 3 * n);
    let mean = gas.mass_flux_through_layer(k, 1.0) / (width * width);
    let y = (j as f64 + 0.5) * h - a;
    (0..n)
        .map(|i| {
            let x = (i as f64 + 0.5) * h - a;
            (gas.w[gas.z_face(i, j, k)] / mean - duct_profile(x, y, a)).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn laminar_square_duct_matches_analytic_profile() {
    let coarse = duct_error(8);
    let fine = duct_error(16);
    eprintln!("duct profile error: 8 × 8 cells {coarse:.4}, 16 × 16 cells {fine:.4} (of the mean velocity)");
    assert!(coarse < 0.10, "8 × 8 cells: {coarse}");
    assert!(fine < 0.03, "16 × 16 cells: {fine}");
    assert!(fine < coarse / 2.5, "16 × 16 cells: {fine} vs {coarse}");
}
