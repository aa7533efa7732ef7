//! The standard k–ε turbulence model (Launder & Spalding 1974; SPEC §4) in volume-averaged form,
//! on the cells of the gas grid, with the wall functions of [`crate::wall_function`].
//!
//! Transport of the turbulent kinetic energy k and its dissipation ε:
//!
//! `∂(ε_f ρ k)/∂t + ∇·(ε_f ρ u k) = ∇·(ε_f (μ + μ_t/σ_k) ∇k) + ε_f (P_k − ρ ε)`
//!
//! `∂(ε_f ρ ε)/∂t + ∇·(ε_f ρ u ε) = ∇·(ε_f (μ + μ_t/σ_ε) ∇ε) + ε_f (C_1 ε/k P_k − C_2 ρ ε²/k)`
//!
//! with the eddy viscosity `μ_t = ρ C_μ k²/ε` and the production `P_k = μ_t 2 S:S`,
//! `S = (∇u + ∇uᵀ)/2` of the resolved (interstitial) velocity. The isotropic part `2/3 ρ k` of
//! the turbulent stress is absorbed in the pressure. [`Production::Complete`] keeps, as
//! OpenFOAM's `kEpsilon` does, the parts that the divergence `∇·u ≠ 0` of the volume-averaged
//! flow adds: `P_k = μ_t (2 S:S − ⅔ (∇·u)²)`, `−⅔ ρ k ∇·u` and `−⅔ C_1 ρ ε ∇·u`.
//!
//! Discretisation (one step per gas step, after the velocity and void fraction have been
//! advanced): cell-centred finite volumes; the conservative convection is written with the
//! discrete continuity `Σ_f F_f = −V ρ ∂ε_f/∂t` that the projection enforces, so that it becomes
//! `Σ_f max(−F_f, 0) (φ_N − φ_P)` (first-order upwind, mass fluxes `F_f = ρ ε_f u_f A_f` out of
//! the cell). Convection and diffusion (central, face viscosity the mean of the two cells) are
//! explicit; the sinks are implicit with the old time scale, the sources explicit:
//!
//! `k' = (ρ ε_f k/Δt + T_k + ε_f P_k) / (ρ ε_f/Δt + ε_f ρ ε/k)`,
//!
//! `ε' = (ρ ε_f ε/Δt + T_ε + ε_f C_1 (ε/k) P_k) / (ρ ε_f/Δt + ε_f C_2 ρ ε/k)`,
//!
//! `T` the transport per unit volume. For a uniform field without mean shear this is the
//! semi-implicit Euler step `k' = k/(1 + Δt ε/k)`, `ε' = ε/(1 + C_2 Δt ε/k)` of the decay
//! `dk/dt = −ε`, `dε/dt = −C_2 ε²/k` (first order in Δt). k and ε stay positive when the
//! transport is within its explicit limit (the same convective and diffusive step limits the
//! momentum predictor has); they are clipped at the floors
//! [`KEpsilonConstants::k_floor`](crate::k_epsilon::KEpsilonConstants::k_floor) and
//! [`KEpsilonConstants::epsilon_floor`](crate::k_epsilon::KEpsilonConstants::epsilon_floor)
//! (defaults [`K_FLOOR`](crate::k_epsilon::K_FLOOR), [`EPSILON_FLOOR`](crate::k_epsilon::EPSILON_FLOOR)).
//!
//! Boundaries: the bottom face brings in k and ε with the inflow values of
//! [`KEpsilonSettings`] by convection; the top face has zero gradient; the side walls have zero
//! flux of k and ε, and their near-wall cells are wall-function cells: ε is fixed to
//! `C_μ^¾ k^{3/2}/(κ y)` and the production is that of the wall shear (the mean over the wall
//! faces of a corner cell). The distributor is an inflow for k and ε, so the inflow dissipation,
//! and with it the inflow length scale, is what enters the column. By default it is a wall for the
//! tangential velocity: the momentum equation sees the wall-function shear on it
//! ([`TurbulenceFields::wall_viscosity`]). With
//! [`DistributorShear::Inflow`](crate::gas_settings::DistributorShear::Inflow) it sees `μ + μ_t`
//! there instead, the same inflow the k–ε equations see.

use crate::convection::Convection;
use crate::face_void_fractions::FaceVoidFractions;
use crate::fluid_grid::FluidGrid;
use crate::gas_fields::GasFields;
use crate::gas_settings::GasSettings;
use crate::k_epsilon::{KEpsilonSettings, Production};
use crate::turbulence_fields::TurbulenceFields;
use crate::wall_function::{WallCell, wall_dissipation};
use bevy_ecs::prelude::*;
use glam::DVec3;
use rayon::prelude::*;

/// Faces of cell `[i, j, k]` along `axis` that lie on a side wall (x or y faces of the box).
#[inline]
fn side_wall_faces(grid: &FluidGrid, coords: [usize; 3], axis: usize) -> usize {
    if axis == 2 {
        return 0;
    }
    let n = grid.dims[axis];
    usize::from(coords[axis] == 0) + usize::from(coords[axis] + 1 == n)
}

/// Velocity gradient `g[a][b] = ∂u_a/∂x_b` at the centre of `cell`: the diagonal from the two
/// faces of the cell, the rest by central differences of the cell-centre velocities (one-sided
/// at the boundaries).
fn velocity_gradient(gas: &GasFields, centre: &[DVec3], cell: usize) -> [[f64; 3]; 3] {
    let g = &gas.grid;
    let h = g.spacing;
    let [i, j, k] = g.coords(cell);
    let mut grad = [[0.0; 3]; 3];
    grad[0][0] = (gas.u[gas.x_face(i + 1, j, k)] - gas.u[gas.x_face(i, j, k)]) / h.x;
    grad[1][1] = (gas.v[gas.y_face(i, j + 1, k)] - gas.v[gas.y_face(i, j, k)]) / h.y;
    grad[2][2] = (gas.w[gas.z_face(i, j, k + 1)] - gas.w[gas.z_face(i, j, k)]) / h.z;
    let idx = [i, j, k];
    for b in 0..3 {
        let mut lo = idx;
        let mut hi = idx;
        if idx[b] > 0 {
            lo[b] -= 1;
        }
        if idx[b] + 1 < g.dims[b] {
            hi[b] += 1;
        }
        let span = (hi[b] - lo[b]) as f64 * h[b];
        if span == 0.0 {
            continue;
        }
        let d = (centre[g.flat(hi[0], hi[1], hi[2])] - centre[g.flat(lo[0], lo[1], lo[2])]) / span;
        for a in (0..3).filter(|&a| a != b) {
            grad[a][b] = d[a];
        }
    }
    grad
}

/// `2 S:S` of a velocity gradient, `S = (g + gᵀ)/2`.
fn strain_rate_squared(grad: &[[f64; 3]; 3]) -> f64 {
    let mut sum = 0.0;
    for (a, row) in grad.iter().enumerate() {
        for (b, g) in row.iter().enumerate() {
            let s = 0.5 * (g + grad[b][a]);
            sum += s * s;
        }
    }
    2.0 * sum
}

/// The cell `distance` cells from `coords` along `axis`, upwards or downwards, if inside the grid.
#[inline]
fn step(grid: &FluidGrid, coords: [usize; 3], axis: usize, upwards: bool, distance: usize) -> Option<usize> {
    let mut n = coords;
    if upwards {
        n[axis] += distance;
        (n[axis] < grid.dims[axis]).then(|| grid.flat(n[0], n[1], n[2]))
    } else {
        (coords[axis] >= distance).then(|| {
            n[axis] -= distance;
            grid.flat(n[0], n[1], n[2])
        })
    }
}

/// What every cell's k–ε update reads besides the gas and the settings, worked out once per step.
struct StepInputs<'a> {
    /// k, ε and μ_t at the old time.
    old: &'a TurbulenceFields,
    /// The cell-centre gas velocities.
    centre: &'a [DVec3],
    /// The void fraction on the faces.
    face_eps: &'a FaceVoidFractions,
    /// `k_in` and `ε_in`, carried in by the inflow ([`KEpsilonSettings::inflow_k`],
    /// [`KEpsilonSettings::inflow_epsilon`]).
    inflow: (f64, f64),
}

/// New k and ε of one cell.
fn advance_cell(gas: &GasFields, settings: &GasSettings, model: &KEpsilonSettings, inputs: &StepInputs, cell: usize) -> (f64, f64) {
    let StepInputs {
        old,
        centre,
        face_eps,
        inflow: (k_in, e_in),
    } = *inputs;
    let g = &gas.grid;
    let h = g.spacing;
    let c = &model.constants;
    let (rho, mu, dt) = (settings.density, settings.viscosity, settings.time_step);
    let coords = g.coords(cell);
    let voidage = gas.void_fraction[cell];
    let (k_p, e_p, mut_p) = (old.k[cell], old.epsilon[cell], old.eddy_viscosity[cell]);

    // Transport, Σ_f (max(−F_f, 0) + D_f)(φ_N − φ_P) over the six faces.
    let (mut transport_k, mut transport_e) = (0.0, 0.0);
    for a in 0..3 {
        let area = h.element_product() / h[a];
        for upper in [false, true] {
            let mut face = coords;
            if upper {
                face[a] += 1;
            }
            let f = gas.face_index(a, face);
            let velocity = gas.velocity_component(a)[f];
            let eps_face = face_eps.on(a)[f];
            let outward = if upper { velocity } else { -velocity };
            let inflow = (-rho * eps_face * outward * area).max(0.0);
            let neighbour = step(g, coords, a, upper, 1);
            match neighbour {
                Some(n) => {
                    let mu_t = 0.5 * (mut_p + old.eddy_viscosity[n]);
                    let diffusion = |sigma: f64| eps_face * (mu + mu_t / sigma) * area / h[a];
                    transport_k += (inflow + diffusion(c.sigma_k)) * (old.k[n] - k_p);
                    transport_e += (inflow + diffusion(c.sigma_epsilon)) * (old.epsilon[n] - e_p);
                    if settings.numerics.convection != Convection::Upwind {
                        // The second-order part: `F_f (φ_f − φ_upwind)` of the face value beyond
                        // the upwind one, from the cell behind the upwind cell.
                        let flux = rho * eps_face * outward * area;
                        let (upwind, downwind, behind) = if flux < 0.0 {
                            (n, cell, step(g, coords, a, upper, 2))
                        } else {
                            (cell, n, step(g, coords, a, !upper, 1))
                        };
                        let increment = |phi: &[f64]| {
                            let far = behind.map(|b| phi[b]);
                            settings.numerics.convection.face_value(far, phi[upwind], phi[downwind]) - phi[upwind]
                        };
                        transport_k -= flux * increment(&old.k);
                        transport_e -= flux * increment(&old.epsilon);
                    }
                }
                // The distributor: inflow values carried in.
                None if a == 2 && !upper => {
                    transport_k += inflow * (k_in - k_p);
                    transport_e += inflow * (e_in - e_p);
                }
                // Side walls (no flux) and the outlet (zero gradient).
                None => {}
            }
        }
    }
    let volume = g.cell_volume();
    transport_k /= volume;
    transport_e /= volume;

    // Production: from the wall shear in a side-wall cell, from the resolved strain elsewhere.
    let faces = [side_wall_faces(g, coords, 0), side_wall_faces(g, coords, 1)];
    let walls = faces[0] + faces[1];
    let velocity = centre[cell];
    let production = if walls > 0 {
        let mut sum = 0.0;
        for (b, &n) in faces.iter().enumerate().filter(|(_, n)| **n > 0) {
            let mut tangential = velocity;
            tangential[b] = 0.0;
            sum += n as f64 * WallCell::new(c, k_p, 0.5 * h[b], rho, mu).production(c, tangential.length());
        }
        sum / walls as f64
    } else {
        mut_p * strain_rate_squared(&velocity_gradient(gas, centre, cell))
    };

    let unsteady = rho * voidage / dt;
    let rate = e_p / k_p;
    // ∇·u of the cell, from its faces; zero for the shear-only production, which then gets no
    // deviatoric correction and no dilatation terms (each adds an exact zero).
    let divergence = match model.production {
        Production::Shear => 0.0,
        Production::Complete => {
            let [i, j, k] = coords;
            (gas.u[gas.x_face(i + 1, j, k)] - gas.u[gas.x_face(i, j, k)]) / h.x
                + (gas.v[gas.y_face(i, j + 1, k)] - gas.v[gas.y_face(i, j, k)]) / h.y
                + (gas.w[gas.z_face(i, j, k + 1)] - gas.w[gas.z_face(i, j, k)]) / h.z
        }
    };
    // The deviatoric correction of the strain production (none in a side-wall cell, whose
    // production is the wall shear's).
    let production = if walls > 0 {
        production
    } else {
        production - mut_p * 2.0 / 3.0 * divergence * divergence
    };
    // `−⅔ ρ φ ∇·u` (k) and `−⅔ C_1 ρ φ ∇·u` (ε): implicit sinks, explicit sources.
    let split = |coefficient: f64, phi: f64| {
        let rate = voidage * coefficient * rho * divergence;
        if rate > 0.0 { (0.0, rate) } else { (-rate * phi, 0.0) }
    };
    let (k_source, k_sink) = split(2.0 / 3.0, k_p);
    let k_new =
        ((unsteady * k_p + transport_k + voidage * production + k_source) / (unsteady + voidage * rho * rate + k_sink)).max(c.k_floor);
    let (e_source, e_sink) = split(2.0 / 3.0 * c.c_1, e_p);
    let e_new = if walls > 0 {
        let sum: f64 = (0..2).map(|b| faces[b] as f64 * wall_dissipation(c, k_new, 0.5 * h[b])).sum();
        sum / walls as f64
    } else {
        (unsteady * e_p + transport_e + voidage * c.c_1 * rate * production + e_source) / (unsteady + voidage * c.c_2 * rho * rate + e_sink)
    };
    (k_new, e_new.max(c.epsilon_floor))
}

/// Advance k and ε of `gas.turbulence` by one gas step of `settings.time_step`, with the
/// velocity and void fraction of `gas` already at the new time, and update the viscosities the
/// next momentum predictor uses. Does nothing to a laminar gas.
pub fn advance_turbulence(gas: &mut GasFields, settings: &GasSettings, model: &KEpsilonSettings) {
    let Some(old) = gas.turbulence.take() else {
        return;
    };
    let cells = gas.grid.cell_count();
    let fields = &*gas;
    let centre: Vec<DVec3> = (0..cells).into_par_iter().map(|c| fields.cell_velocity(c)).collect();
    let face_eps = FaceVoidFractions::of(fields);
    let inputs = StepInputs {
        old: &old,
        centre: &centre,
        face_eps: &face_eps,
        inflow: (
            model.inflow_k(settings.inflow_velocity),
            model.inflow_epsilon(settings.inflow_velocity),
        ),
    };
    let (k, epsilon): (Vec<f64>, Vec<f64>) = (0..cells)
        .into_par_iter()
        .map(|cell| advance_cell(fields, settings, model, &inputs, cell))
        .unzip();
    let mut new = TurbulenceFields {
        k,
        epsilon,
        eddy_viscosity: Vec::new(),
        wall_viscosity: Vec::new(),
    };
    new.update_viscosities(&gas.grid, settings, &model.constants);
    gas.turbulence = Some(new);
}

/// Advance the k–ε model by one gas step (after `solve_gas`).
pub fn solve_turbulence(mut gas: ResMut<GasFields>, settings: Res<GasSettings>, model: Res<KEpsilonSettings>) {
    advance_turbulence(&mut gas, &settings, &model);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gas_settings::GasNumerics;
    use crate::k_epsilon::{EPSILON_FLOOR, K_FLOOR, KEpsilonConstants};

    fn settings(time_step: f64) -> GasSettings {
        GasSettings {
            density: 1.2,
            viscosity: 1.8e-5,
            inflow_velocity: 0.0,
            time_step,
            pressure_tolerance: 1e-9,
            pressure_max_iterations: 1000,
            gravity: DVec3::ZERO,
            numerics: GasNumerics::default(),
        }
    }

    fn model() -> KEpsilonSettings {
        KEpsilonSettings {
            constants: KEpsilonConstants::default(),
            inflow_intensity: 0.05,
            inflow_length_scale: 0.01,
            production: Production::Shear,
        }
    }

    fn grid(n: usize) -> FluidGrid {
        FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::splat(0.1),
            dims: [n, n, n],
        }
    }

    /// In a uniform field at rest, a cell away from the walls takes exactly the semi-implicit
    /// Euler step of the decay, `k' = k/(1 + x)`, `ε' = ε/(1 + C_2 x)` with `x = Δt ε/k`: the
    /// transport of a uniform field is zero and there is no shear. Only rounding may differ
    /// (the code divides `ρ ε_f k/Δt` by `ρ ε_f/Δt + ε_f ρ ε/k`).
    #[test]
    fn uniform_decay_is_the_semi_implicit_euler_step() {
        let g = grid(5);
        let s = settings(0.05);
        let m = model();
        let mut gas = GasFields::new(g, 0.0);
        let (k, e) = (0.02, 0.01);
        gas.turbulence = Some(TurbulenceFields::uniform(&g, k, e, &s, &m.constants));
        advance_turbulence(&mut gas, &s, &m);
        let t = gas.turbulence.as_ref().unwrap();
        let centre = g.flat(2, 2, 2);
        let x = s.time_step * e / k;
        assert!((t.k[centre] / (k / (1.0 + x)) - 1.0).abs() < 1e-14, "{}", t.k[centre]);
        assert!((t.epsilon[centre] / (e / (1.0 + m.constants.c_2 * x)) - 1.0).abs() < 1e-14);
        let mu_t = 1.2 * 0.09 * t.k[centre] * t.k[centre] / t.epsilon[centre];
        assert!((t.eddy_viscosity[centre] / mu_t - 1.0).abs() < 1e-14);
    }

    /// Side-wall cells have ε fixed to the wall-function value of their new k; a corner cell
    /// the mean over its two walls (equal here: cubic cells), a distributor cell away from the
    /// side walls solves its own ε.
    #[test]
    fn side_wall_cells_take_the_wall_dissipation() {
        let g = grid(5);
        let s = settings(0.05);
        let m = model();
        let mut gas = GasFields::new(g, 0.0);
        gas.turbulence = Some(TurbulenceFields::uniform(&g, 0.02, 0.01, &s, &m.constants));
        advance_turbulence(&mut gas, &s, &m);
        let t = gas.turbulence.as_ref().unwrap();
        for cell in [g.flat(0, 2, 2), g.flat(4, 4, 2), g.flat(2, 0, 0)] {
            let expected = wall_dissipation(&m.constants, t.k[cell], 0.05);
            assert!((t.epsilon[cell] / expected - 1.0).abs() < 1e-14, "cell {cell}");
        }
        let bottom = g.flat(2, 2, 0);
        let x = s.time_step * 0.01 / 0.02;
        assert!((t.epsilon[bottom] / (0.01 / (1.0 + m.constants.c_2 * x)) - 1.0).abs() < 1e-14);
    }

    /// A step far beyond the explicit transport limit (convection carrying a cell's worth of gas
    /// many times over in one step into cells of much larger k) and a violent sink keep k and ε
    /// at or above their floors and finite.
    #[test]
    fn k_and_epsilon_stay_positive() {
        let g = grid(4);
        let s = settings(1.0);
        let m = model();
        let mut gas = GasFields::new(g, 0.0);
        gas.u
            .iter_mut()
            .enumerate()
            .for_each(|(f, u)| *u = if f % 5 == 0 { 0.0 } else { 50.0 });
        let mut t = TurbulenceFields::uniform(&g, 1.0, 1e3, &s, &m.constants);
        for (c, k) in t.k.iter_mut().enumerate() {
            if c % 2 == 0 {
                *k = 1e-9;
            }
        }
        t.update_viscosities(&g, &s, &m.constants);
        gas.turbulence = Some(t);
        for _ in 0..3 {
            advance_turbulence(&mut gas, &s, &m);
        }
        let t = gas.turbulence.as_ref().unwrap();
        assert!(t.k.iter().all(|k| k.is_finite() && *k >= K_FLOOR));
        assert!(t.epsilon.iter().all(|e| e.is_finite() && *e >= EPSILON_FLOOR));
        assert!(t.eddy_viscosity.iter().all(|v| v.is_finite() && *v >= 0.0));
    }

    /// The second-order part of the k and ε convection as the transport wires it. With a uniform
    /// vertical velocity `W` and `φ` varying along z alone, the convective transport of a cell is
    /// `−ρ W D(φ)`, `D` the one-dimensional derivative of [`Convection::derivative`] (whose order
    /// `convection.rs` tests); diffusion, production and the implicit sinks are the same whatever
    /// the scheme. So van Leer's new k less upwind's is exactly
    /// `−ρ W (D_vanLeer − D_upwind) / (ρ/Δt + ρ ε/k)` in every cell with a cell on either side
    /// (ε likewise with `C_2`), to rounding (1e-9 of the largest difference), for upward and
    /// downward flow: a far cell taken from the wrong side, or the correction applied to the wrong
    /// face, breaks it.
    #[test]
    fn second_order_transport_is_the_one_dimensional_scheme() {
        let n = 24;
        let g = FluidGrid {
            origin: DVec3::ZERO,
            spacing: DVec3::new(0.1, 0.1, 1.0 / n as f64),
            dims: [3, 3, n],
        };
        let m = model();
        let centre = |k: usize| g.flat(1, 1, k);
        let profile = |k: usize, phase: f64| 1.0 + 0.5 * (2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64 + phase).sin();
        for w in [0.7, -0.7] {
            let [(_, upwind, _), (old, van_leer, s)] = [Convection::Upwind, Convection::VanLeer].map(|scheme| {
                let s = GasSettings {
                    numerics: GasNumerics {
                        convection: scheme,
                        ..GasNumerics::default()
                    },
                    ..settings(1e-3)
                };
                let mut gas = GasFields::new(g, w);
                let mut t = TurbulenceFields::uniform(&g, 1.0, 1.0, &s, &m.constants);
                for cell in 0..g.cell_count() {
                    let k = g.coords(cell)[2];
                    t.k[cell] = 0.01 * profile(k, 0.0);
                    t.epsilon[cell] = 0.02 * profile(k, 1.0);
                }
                t.update_viscosities(&g, &s, &m.constants);
                let old = t.clone();
                gas.turbulence = Some(t);
                advance_turbulence(&mut gas, &s, &m);
                (old, gas.turbulence.unwrap(), s)
            });
            let rho = s.density;
            let h = g.spacing.z;
            let d = |phi: &[f64], k: usize, scheme: Convection| {
                let near = [phi[centre(k - 1)], phi[centre(k)], phi[centre(k + 1)]];
                let far = [k.checked_sub(2).map(|m| phi[centre(m)]), (k + 2 < n).then(|| phi[centre(k + 2)])];
                scheme.derivative(w, near, far, h)
            };
            let (mut largest, mut worst) = (0.0f64, 0.0f64);
            for k in 1..n - 1 {
                let cell = centre(k);
                let rate = old.epsilon[cell] / old.k[cell];
                let second = |phi: &[f64]| d(phi, k, Convection::VanLeer) - d(phi, k, Convection::Upwind);
                let expected_k = -rho * w * second(&old.k) / (rho / s.time_step + rho * rate);
                let expected_e = -rho * w * second(&old.epsilon) / (rho / s.time_step + m.constants.c_2 * rho * rate);
                let got_k = van_leer.k[cell] - upwind.k[cell];
                let got_e = van_leer.epsilon[cell] - upwind.epsilon[cell];
                largest = largest.max(expected_k.abs()).max(expected_e.abs());
                worst = worst.max((got_k - expected_k).abs()).max((got_e - expected_e).abs());
            }
            assert!(largest > 1e-6, "no second-order part to compare ({largest})");
            assert!(worst < 1e-9 * largest, "w = {w}: off by {worst} of {largest}");
        }
    }

    /// The production of a flow with divergence. With `u = a x` on the x-faces and nothing else
    /// moving, an interior cell has `∂u/∂x = a`, no other gradient, and a uniform k and ε have no
    /// transport. So `2 S:S = 2a²` and `∇·u = a`. The shear-only production gives
    /// `k' = (ρk/Δt + 2μ_t a²)/(ρ/Δt + ρε/k)`. The complete one (OpenFOAM's `kEpsilon`) gives
    /// `P = μ_t (2a² − ⅔a²)` and adds `−⅔ρk a` to k and `−⅔C_1 ρ ε a` to ε. For `a > 0` these go
    /// to the denominators; for `a < 0` to the numerators, as `+⅔ρk|a|`. Both signs are checked,
    /// to rounding (1e-13).
    #[test]
    fn complete_production_adds_the_terms_of_the_divergence() {
        let g = grid(5);
        let s = settings(1e-3);
        let (k, e) = (0.02, 0.01);
        for a in [40.0, -40.0] {
            let [shear, complete] = [Production::Shear, Production::Complete].map(|production| {
                let m = KEpsilonSettings { production, ..model() };
                let mut gas = GasFields::new(g, 0.0);
                for f in 0..gas.u.len() {
                    let i = f % (g.dims[0] + 1);
                    gas.u[f] = a * i as f64 * g.spacing.x;
                }
                gas.turbulence = Some(TurbulenceFields::uniform(&g, k, e, &s, &m.constants));
                advance_turbulence(&mut gas, &s, &m);
                let t = gas.turbulence.unwrap();
                let cell = g.flat(2, 2, 2);
                (t.k[cell], t.epsilon[cell])
            });
            let (rho, dt, c) = (s.density, s.time_step, KEpsilonConstants::default());
            let mu_t = rho * c.c_mu * k * k / e;
            let (unsteady, rate) = (rho / dt, e / k);
            let p_shear = mu_t * 2.0 * a * a;
            let k_shear = (unsteady * k + p_shear) / (unsteady + rho * rate);
            let e_shear = (unsteady * e + c.c_1 * rate * p_shear) / (unsteady + c.c_2 * rho * rate);
            let p = mu_t * (2.0 - 2.0 / 3.0) * a * a;
            let (dk, de) = (2.0 / 3.0 * rho * a, 2.0 / 3.0 * c.c_1 * rho * a);
            let (k_full, e_full) = if a > 0.0 {
                (
                    (unsteady * k + p) / (unsteady + rho * rate + dk),
                    (unsteady * e + c.c_1 * rate * p) / (unsteady + c.c_2 * rho * rate + de),
                )
            } else {
                (
                    (unsteady * k + p - dk * k) / (unsteady + rho * rate),
                    (unsteady * e + c.c_1 * rate * p - de * e) / (unsteady + c.c_2 * rho * rate),
                )
            };
            let close = |x: f64, y: f64| (x / y - 1.0).abs() < 1e-13;
            assert!(close(shear.0, k_shear) && close(shear.1, e_shear), "a = {a}: shear {shear:?}");
            assert!(
                close(complete.0, k_full) && close(complete.1, e_full),
                "a = {a}: {complete:?} vs ({k_full}, {e_full})"
            );
        }
    }

    /// Inflow turbulence: `k = 3/2 (I V)²`, `ε = C_μ^¾ k^{3/2}/ℓ`; no inflow gives the floors.
    #[test]
    fn inflow_values() {
        let m = model();
        let k = m.inflow_k(2.0);
        assert!((k - 1.5 * 0.1 * 0.1).abs() < 1e-15);
        assert!((m.inflow_epsilon(2.0) - 0.09f64.powf(0.75) * k.powf(1.5) / 0.01).abs() < 1e-15);
        assert_eq!(m.inflow_k(0.0), K_FLOOR);
        assert_eq!(m.inflow_epsilon(0.0), EPSILON_FLOOR);
    }
}
