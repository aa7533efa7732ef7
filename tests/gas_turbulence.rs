//! The k–ε model of the gas (systems/src/turbulence.rs, wall_function.rs) against answers derived
//! independently of the scheme:
//!
//! 1. Decaying homogeneous turbulence: the analytic decay of k and ε, to the leading-order
//!    time-integration error of the semi-implicit step, derived below.
//! 2. Developed turbulent flow in a square duct at Re_Dh = 2·10⁴: the friction factor of the axial
//!    pressure gradient against Blasius, `f = 0.316 Re^(−1/4)`, at the square duct's
//!    laminar-equivalent Reynolds number (Jones 1976).
//! 3. With zero eddy viscosity and wall viscosity equal to the molecular one, the momentum step
//!    reproduces the laminar step bit for bit (the laminar gas keeps its results).
//! 4. The schedule holds the k–ε system when the model is on and not when it is off, and the gas
//!    VTK file carries k, ε and μ_t when it is on.
//!
//! Thread-count determinism of a coupled k–ε run (the default model) is in tests/determinism.rs.

use glam::DVec3;
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::output::vtk::gas_vti;
use spheroflow::output::vtk_encoding::VtkEncoding;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::{GasNumerics, GasSettings};
use spheroflow_systems::k_epsilon::{KEpsilonConstants, KEpsilonSettings, Production};
use spheroflow_systems::turbulence::advance_turbulence;
use spheroflow_systems::turbulence_fields::TurbulenceFields;
use spheroflow_systems::vans::advance_gas;
use std::path::Path;

fn settings(inflow: f64, time_step: f64) -> GasSettings {
    GasSettings {
        density: 1.2,
        viscosity: 1.8e-5,
        inflow_velocity: inflow,
        time_step,
        pressure_tolerance: 1e-9,
        pressure_max_iterations: 10_000,
        gravity: DVec3::ZERO,
        numerics: GasNumerics::default(),
    }
}

fn model(length_scale: f64) -> KEpsilonSettings {
    KEpsilonSettings {
        constants: KEpsilonConstants::default(),
        inflow_intensity: 0.05,
        inflow_length_scale: length_scale,
        production: Production::Shear,
    }
}

/// Decaying homogeneous turbulence: gas at rest in a 12³ box of 0.1 m cells with uniform
/// `k0 = ε0 = 0.01` (τ0 = k0/ε0 = 1 s), followed at the centre cell for 10 τ0 in steps of
/// `Δt = 0.01 τ0`. There `dk/dt = −ε`, `dε/dt = −C_2 ε²/k`, whose solution is
/// `k = k0 S^(−1/(C_2−1))`, `ε = ε0 S^(−C_2/(C_2−1))`, `S = 1 + (C_2 − 1) t/τ0`
/// (τ = k/ε grows linearly, `τ = τ0 S`).
///
/// The scheme's step is `k' = k/(1 + x)`, `ε' = ε/(1 + C_2 x)`, `x = Δt/τ`. Its modified equations
/// to first order in Δt are `dτ/dt = (C_2 − 1)(1 − Δt/τ)` and
/// `d ln k/dt = −1/τ + c Δt/τ²` with `c = (2 − C_2)/2`, whose solution departs from the exact one
/// by `τ − τ_e = −Δt ln S` and
///
/// `ln k − ln k_e = (Δt/τ0)/(C_2 − 1) · [(ln S + 1 − c)/S − (1 − c)]`,
/// `ln ε − ln ε_e = ln k − ln k_e + (Δt/τ0) ln S / S`.
///
/// The numerical error must match this leading term to within 3 % of its largest size over the
/// run (the remainder is second order, `(Δt/τ0)² = 1e-4` against a leading term near 1e-2), and
/// halving Δt must halve the error (first order: the ratio within 0.1 of 2, the second-order
/// remainder being a few % of the error at this Δt).
///
/// The side walls fix ε in their cells and diffuse into the box, but the explicit transport
/// reaches the centre (six cells in) one cell per step with a factor `ν_t Δt/h² ≈ 1e-3` per cell,
/// and the physical diffusion length `√(ν_t t) ≈ 0.1 m` over 10 s stays well inside the 0.5 m to
/// the walls; the bottom is a closed distributor (no inflow) and the top has zero gradient.
#[test]
fn decaying_homogeneous_turbulence_follows_the_analytic_decay() {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(0.1),
        dims: [12, 12, 12],
    };
    let (k0, e0) = (0.01, 0.01);
    let tau0 = k0 / e0;
    let c = KEpsilonConstants::default();
    let c2 = c.c_2;
    let centre = grid.flat(6, 6, 6);
    let run = |dt: f64| -> (f64, f64, f64, f64) {
        let s = settings(0.0, dt);
        let m = model(0.01);
        let mut gas = GasFields::new(grid, 0.0);
        gas.turbulence = Some(TurbulenceFields::uniform(&grid, k0, e0, &s, &c));
        let steps = (10.0 * tau0 / dt).round() as usize;
        let (mut worst_k, mut worst_e, mut worst_k_pred) = (0.0f64, 0.0f64, 0.0f64);
        let mut final_error = 0.0;
        let cc = (2.0 - c2) / 2.0;
        for n in 1..=steps {
            advance_turbulence(&mut gas, &s, &m);
            let t = n as f64 * dt;
            let big_s = 1.0 + (c2 - 1.0) * t / tau0;
            let k_exact = k0 * big_s.powf(-1.0 / (c2 - 1.0));
            let e_exact = e0 * big_s.powf(-c2 / (c2 - 1.0));
            let turbulence = gas.turbulence.as_ref().unwrap();
            let err_k = (turbulence.k[centre] / k_exact).ln();
            let err_e = (turbulence.epsilon[centre] / e_exact).ln();
            let pred_k = (dt / tau0) / (c2 - 1.0) * ((big_s.ln() + 1.0 - cc) / big_s - (1.0 - cc));
            let pred_e = pred_k + (dt / tau0) * big_s.ln() / big_s;
            worst_k = worst_k.max((err_k - pred_k).abs());
            worst_e = worst_e.max((err_e - pred_e).abs());
            worst_k_pred = worst_k_pred.max(pred_k.abs()).max(pred_e.abs());
            final_error = err_k;
        }
        (worst_k, worst_e, worst_k_pred, final_error)
    };
    let (dk, de, scale, coarse) = run(0.01 * tau0);
    let (_, _, _, fine) = run(0.005 * tau0);
    eprintln!(
        "decay: |error − predicted| k {dk:.3e}, ε {de:.3e} (predicted error up to {scale:.3e}); final ln-error in k {coarse:.4e} (Δt), {fine:.4e} (Δt/2)"
    );
    assert!(dk < 0.03 * scale, "k departs from the predicted error by {dk:e} (scale {scale:e})");
    assert!(de < 0.03 * scale, "ε departs from the predicted error by {de:e} (scale {scale:e})");
    let ratio = coarse / fine;
    assert!((ratio - 2.0).abs() < 0.1, "error ratio for halved Δt: {ratio}");
}

/// Mean pressure over the cells of layer `k`.
fn layer_pressure(gas: &GasFields, k: usize) -> f64 {
    let [nx, ny, _] = gas.grid.dims;
    let mut sum = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            sum += gas.pressure[gas.grid.flat(i, j, k)];
        }
    }
    sum / (nx * ny) as f64
}

/// Developed turbulent flow in a square duct, D = 60 mm, U = 5 m/s, Re_Dh = ρUD/μ = 2·10⁴, on
/// 8 × 8 cells across (h = 7.5 mm: the wall cells sit at y* ≈ 70, in the log layer the wall
/// functions assume) and 30 D long, from a plug flow with 5 % inflow turbulence, run for 1.2
/// flow-through times (the friction factor settles to 0.5 % after one). The friction factor of
/// the axial pressure gradient between 18 D and 28 D, `f = −(dp/dz) D / (½ ρ U²)`, is compared
/// with Blasius, `f = 0.316 Re^(−1/4)`, carried to the square duct by Jones (1976, J. Fluids Eng.
/// 98:173): Blasius at the laminar-equivalent Reynolds number `Re_le = 1.125 Re_Dh` (the ratio
/// 64/56.9 of the pipe's and the square duct's laminar `f Re`), `f = 0.0258` here; the plain
/// Blasius value at Re_Dh is 0.0266.
///
/// The tolerance, 15 %: Jones's correlation fits square-duct data to about ±5 %; the linear
/// k–ε model has no secondary flow of the second kind, which in a real duct carries momentum into
/// the corners, so the corner cells (two walls, the slowest gas) shear the gas less than they
/// should: measured here, the wall shear falls from the middle of a wall to 2/3 of it in the
/// corner cell, and the middle of the wall alone gives f 2.6 % below Blasius while the mean over
/// the perimeter gives 15 % below it (12.5 % below Jones); standard wall functions on a grid
/// this coarse add a few %.
#[test]
fn turbulent_square_duct_friction_factor_matches_blasius() {
    let d = 0.06;
    let n = 8;
    let h = d / n as f64;
    let nz = 30 * n;
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(h),
        dims: [n, n, nz],
    };
    let u = 5.0;
    let s = settings(u, 5e-4);
    let m = model(0.07 * d);
    let mut gas = GasFields::new(grid, u);
    gas.turbulence = Some(TurbulenceFields::inflow(&grid, &s, &m));
    let start = std::time::Instant::now();
    let steps = (1.2 * nz as f64 * h / u / s.time_step).round() as usize;
    for step in 0..steps {
        let report = advance_gas(&mut gas, &s);
        assert!(report.converged, "step {step}: {report:?}");
        advance_turbulence(&mut gas, &s, &m);
    }
    let (k1, k2) = (18 * n, 28 * n);
    let gradient = (layer_pressure(&gas, k2) - layer_pressure(&gas, k1)) / ((k2 - k1) as f64 * h);
    let re = s.density * u * d / s.viscosity;
    let f = -gradient * d / (0.5 * s.density * u * u);
    let blasius = 0.316 * re.powf(-0.25);
    let jones = 0.316 * (1.125 * re).powf(-0.25);
    let t = gas.turbulence.as_ref().unwrap();
    let wall_cell = grid.flat(0, n / 2, k2);
    let y_star = s.density * 0.09f64.powf(0.25) * t.k[wall_cell].sqrt() * 0.5 * h / s.viscosity;
    eprintln!(
        "duct: {steps} steps in {:.1} s; f = {f:.5}: Jones {jones:.5} ({:+.1} %), Blasius {blasius:.5} ({:+.1} %); y* of a mid-wall cell {y_star:.1}",
        start.elapsed().as_secs_f64(),
        100.0 * (f / jones - 1.0),
        100.0 * (f / blasius - 1.0),
    );
    assert!(y_star > 30.0, "wall cells are not in the log layer: y* = {y_star}");
    assert!((f / jones - 1.0).abs() < 0.15, "f = {f}, Jones {jones}, Blasius {blasius}");
    // Away from the corners the duct wall is a plane wall: the wall function's shear at the
    // middle of a wall, `τ_w = μ_w w/(h/2)` from the cell beside it, gives the local friction
    // factor `8 τ_w/(ρ U²)`, which must match Blasius within 5 % (the scatter of Blasius against
    // pipe data, plus the few % of standard wall functions in the log layer).
    let local: f64 = (k1..k2)
        .map(|k| {
            let cell = grid.flat(0, n / 2, k);
            let tau = t.wall_viscosity[cell].x * gas.cell_velocity(cell).z / (0.5 * h);
            8.0 * tau / (s.density * u * u)
        })
        .sum::<f64>()
        / (k2 - k1) as f64;
    eprintln!(
        "duct: mid-wall friction factor {local:.5}, Blasius {blasius:.5} ({:+.1} %)",
        100.0 * (local / blasius - 1.0)
    );
    assert!((local / blasius - 1.0).abs() < 0.05, "mid-wall f = {local}, Blasius {blasius}");
}

/// The momentum step with turbulence fields whose eddy viscosity is zero and whose wall viscosity
/// is the molecular one must give the laminar step's velocities and pressure bit for bit: the
/// turbulent diffusion term is then exactly zero and is added to the unchanged laminar term.
/// 50 steps of a developing laminar duct flow (the start of `gas_empty_column`'s duct case).
#[test]
fn zero_eddy_viscosity_reproduces_the_laminar_step_bit_for_bit() {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(0.0025),
        dims: [8, 8, 32],
    };
    let s = settings(0.01, 5e-3);
    let mut laminar = GasFields::new(grid, 0.01);
    let mut zero = GasFields::new(grid, 0.01);
    let cells = grid.cell_count();
    zero.turbulence = Some(TurbulenceFields {
        k: vec![0.0; cells],
        epsilon: vec![1.0; cells],
        eddy_viscosity: vec![0.0; cells],
        wall_viscosity: vec![DVec3::splat(s.viscosity); cells],
    });
    for _ in 0..50 {
        advance_gas(&mut laminar, &s);
        advance_gas(&mut zero, &s);
    }
    let bits = |g: &GasFields| -> Vec<u64> { g.u.iter().chain(&g.v).chain(&g.w).chain(&g.pressure).map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&laminar), bits(&zero));
    assert!(laminar.u.iter().any(|v| *v != 0.0), "the flow must develop cross-stream velocities");
}

const BED: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.045, 0.045, 0.12)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 400, seed: 11),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 0.02,
    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 3.0TURBULENCE)),
)
"#;

fn bed(turbulence: &str) -> Simulation {
    let text = BED.replace("TURBULENCE", turbulence);
    let path = Path::new("gas_turbulence.ron");
    let plan = validate(parse_scenario(&text, path).unwrap(), path).unwrap();
    Simulation::new(plan, 1).unwrap()
}

/// The k–ε system runs in the fluid phase right after the gas solve when the model is on (the
/// default) and is absent when the scenario says `Laminar`; the gas VTK file has the k, ε and μ_t
/// cell arrays exactly when the model is on.
#[test]
fn schedule_and_output_follow_the_turbulence_key() {
    let mut on = bed("");
    let order = on.system_order();
    let position = |name: &str| order.iter().position(|s| s.ends_with(name));
    let (gas, turbulence, drag) = (position("solve_gas"), position("solve_turbulence"), position("compute_drag"));
    assert!(gas.is_some() && turbulence.is_some() && drag.is_some(), "{order:?}");
    assert!(gas < turbulence && turbulence < drag, "{order:?}");
    let vti = String::from_utf8(gas_vti(on.world().resource::<GasFields>(), VtkEncoding::Ascii)).unwrap();
    for name in ["\"k\"", "\"epsilon\"", "\"eddy_viscosity\""] {
        assert!(vti.contains(&format!("Name={name}")), "no {name} array");
    }

    let mut off = bed(", turbulence: Laminar");
    assert!(
        off.system_order().iter().all(|s| !s.ends_with("solve_turbulence")),
        "{:?}",
        off.system_order()
    );
    assert!(off.world().resource::<GasFields>().turbulence.is_none());
    let vti = String::from_utf8(gas_vti(off.world().resource::<GasFields>(), VtkEncoding::Ascii)).unwrap();
    assert!(!vti.contains("Name=\"epsilon\""));
}
