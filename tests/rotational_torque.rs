//! The rotational (spin) drag torque `T_R = −(ρ_f/2) (d_v/2)⁵ C_R(Re_R) |Ω| Ω`,
//! `Ω = ω − ½ ∇×u_f`, as the plug-in force model of the README's "Adding a force model": a
//! sphere's spin decaying in still gas as the Stokes rotlet predicts, the held torque of the
//! power-law law at the cell's gas state (alone and summed with the pitching torque), the one
//! system the key adds to the schedule, and a free rod in a stream that, with the pitching torque
//! and this damping, turns broadside and stays there.

#[path = "common/column.rs"]
mod column;
#[path = "common/step_order.rs"]
mod step_order;

use column::{PAPER_ROD, column, simulation};
use glam::DVec3;
use spheroflow::commands::check::report;
use spheroflow_systems::drag_closure::{GasProperties, ReynoldsConvention};
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::lift_torque_closure::ZastawnyTorque;
use spheroflow_systems::pitching_torque::{TorqueClosure, TorqueModel};
use spheroflow_systems::schedule::{Cadence, Phase};
use spheroflow_systems::shape::Shape;
use std::f64::consts::PI;
use step_order::{inserted_after, step_systems};

/// One paper rod (L = 12 mm, 2R = 3 mm) given as `particle` in a 4 × 4 × 20-cell laminar column
/// (the column of tests/lift_torque.rs).
fn rod_column(particle: &str, inflow: f64, gas_keys: &str, extra: &str) -> String {
    column(PAPER_ROD, particle, inflow, gas_keys, extra)
}

/// A 5 mm sphere (ρ_p = 1000 kg/m³) spinning at `ω0 = (30, −20, 60)` rad/s in the middle of a
/// 3 × 3 × 3-cell box of gas at rest (no inflow, no gravity, one way) of viscosity 0.0104 Pa s,
/// with the Stokes law: `I dω/dt = −π μ d³ ω`, so `ω = ω0 exp(−a t)`, `a = π μ d³ / I`
/// (`I = m d²/10`, `a = 60 μ/(ρ_p d²) ≈ 25 /s`: one e-fold in 4 000 steps of 1e-5 s). The gas
/// stays at rest (no vorticity: `Ω = ω`) and the sphere does not move (no slip, no drag).
///
/// The torque is computed on coupling steps only (every N = 10 DEM steps, from the ω after that
/// step's first half-kick) and held in between, so the scheme is forward Euler over `N Δt` on the
/// values `ω'_k` at the coupling steps: `ω'_{k+1} = (1 − x) ω'_k`, `x = a N Δt = 2.5e-3`, and at
/// the end of step `n = kN + j` `ω = ω'_k (1 − a Δt (j + ½))`. Checked two ways:
/// - against that recursion: the same arithmetic in another order over up to 8 000 kicks, 1e-11
///   relative;
/// - against `ω0 exp(−a t)` at `t = (n + 1) Δt`: `|ln(ω/ω_exact)| ≤ k (x²/2)/(1 − x) + x/2
///   ≤ (a t/(1 − x) + 1) x/2` (the hold's error, first order in `x`), and the relative error is
///   below `e^B − 1` of that bound B (about 4e-3 at `a t = 2`, step 8 000). The spin's direction is kept to
///   1e-12.
#[test]
fn spinning_sphere_decays_as_the_stokes_rotlet_predicts() {
    let omega0 = DVec3::new(30.0, -20.0, 60.0);
    let viscosity = 0.0104;
    let text = format!(
        r#"
Scenario(
    domain: DomainSpec(size: (0.03, 0.03, 0.03)),
    particles: ParticleSpec(
        shape: Sphere(diameter: 0.005),
        density: 1000.0,
        creation: Explicit(particles: [ExplicitParticle(position: (0.015, 0.015, 0.015), angular_velocity: ({}, {}, {}))]),
    ),
    contact: ContactSpec(restitution: 0.5, friction: 0.3),
    wall_contact: ContactSpec(restitution: 0.5, friction: 0.3),
    gravity: (0.0, 0.0, 0.0),
    time_step: 1.0e-5,
    end_time: 1.0,
    gas: Some(GasSpec(cell_size: 0.01, inflow_velocity: 0.0, viscosity: {viscosity}, coupling: OneWay, turbulence: Laminar,
        forces: (rotational_torque: Some((closure: Stokes))))),
)
"#,
        omega0.x, omega0.y, omega0.z
    );
    let mut sim = simulation(&text, 2);
    let (dt, n) = (1e-5, 10u64);
    let d = sim.plan.shape.volume_equivalent_diameter();
    let inertia = sim.plan.mass.transverse;
    assert!(
        (inertia - sim.plan.mass.axial).abs() <= 1e-15 * inertia,
        "a sphere's inertia is isotropic (to rounding)"
    );
    let a = PI * viscosity * d.powi(3) / inertia;
    let x = a * n as f64 * dt;
    let start = sim.snapshot()[0].pose.position;
    for step in 0..8_000u64 {
        sim.step();
        if (step + 1) % 1_000 != 0 {
            continue;
        }
        let sphere = sim.snapshot()[0];
        let omega = sphere.velocity.angular;
        let (k, j) = (step / n, step % n);
        let scheme = omega0 * (1.0 - x).powi(k as i32) * (1.0 - a * dt * (j as f64 + 0.5));
        let t = (step + 1) as f64 * dt;
        let exact = omega0 * (-a * t).exp();
        let bound = ((a * t / (1.0 - x) + 1.0) * x / 2.0).exp_m1();
        let e_scheme = (omega - scheme).length() / scheme.length();
        let e_exact = (omega.length() - exact.length()).abs() / exact.length();
        assert!(e_scheme < 1e-11, "step {step}: ω {omega} vs scheme {scheme}");
        assert!(
            e_exact <= bound,
            "step {step}, a t = {:.3}: |ω| {} vs {} (bound {bound:.2e})",
            a * t,
            omega.length(),
            exact.length()
        );
        assert!((omega.normalize() - omega0.normalize()).length() < 1e-12, "ω turned: {omega}");
        assert_eq!(sphere.pose.position, start, "the sphere moved");
    }
    let gas = sim.world().resource::<GasFields>();
    assert!(gas.u.iter().chain(&gas.v).chain(&gas.w).all(|u| *u == 0.0), "the gas moved");
}

/// A rod held fixed (`motion: Frozen`, so its ω stays the given one) beside a side wall of a
/// 1 m/s stream, one- and two-way, spinning at ω = (40, −25, 10) rad/s, with the power-law law
/// `r = [30, 0.8, 5, 0.4]`, alone and with the Zastawny pitching torque: `HydroForce.torque` after
/// 101 DEM steps (last computed at coupling step 100) equals the formula
/// `−(ρ_f/2) (d_v/2)⁵ (r1/Re_R^r2 + r3/Re_R^r4) |Ω| Ω`, `Ω = ω − ½ ∇×u_f` of the rod's cell,
/// written out here (plus the pitching torque at the cell's slip when that is on: the systems add).
/// The wall cell has vorticity from the wall's boundary layer starting to grow (about 1e-2 /s
/// here): small next to ω, but over 1e-6 of it, so leaving `½ ∇×u_f` out or weighting it wrongly
/// would miss the 1e-10 by orders of magnitude. Same inputs, the formula in another order: 1e-10
/// relative.
#[test]
fn held_rod_feels_the_power_law_rotational_torque() {
    let axis = DVec3::new(1.0, 0.0, 3f64.sqrt()).normalize();
    let omega = DVec3::new(40.0, -25.0, 10.0);
    let r = [30.0, 0.8, 5.0, 0.4];
    let particle = format!(
        "ExplicitParticle(position: (0.0075, 0.0225, 0.1575), axis: ({}, {}, {}), angular_velocity: ({}, {}, {}))",
        axis.x, axis.y, axis.z, omega.x, omega.y, omega.z
    );
    let law = format!(
        "rotational_torque: Some((closure: PowerLaw((r: [{}, {}, {}, {}]))))",
        r[0], r[1], r[2], r[3]
    );
    for coupling in ["OneWay", "TwoWay"] {
        for pitching in [false, true] {
            let torque = if pitching {
                "pitching_torque: Some((closure: Zastawny(()))), "
            } else {
                ""
            };
            let keys = format!("coupling: {coupling}, forces: ({torque}{law})");
            let mut sim = simulation(&rod_column(&particle, 1.0, &keys, "motion: Frozen,"), 2);
            for _ in 0..101 {
                sim.step();
            }
            let rod = sim.snapshot()[0];
            // ω is the given one up to the round trip through L = I ω at creation.
            let spinning = rod.velocity.angular;
            assert!((spinning - omega).length() < 1e-12 * omega.length(), "ω = {spinning}");
            let gas = sim.world().resource::<GasFields>().clone();
            let cell = gas.grid.nearest_cell(rod.pose.position);
            let vorticity = gas.cell_vorticity(cell);
            assert!(
                0.5 * vorticity.length() > 1e-6 * omega.length(),
                "no vorticity in the wall cell: {vorticity}"
            );
            let props = GasProperties::default();
            let dv = sim.plan.shape.volume_equivalent_diameter();
            let spin = spinning - 0.5 * vorticity;
            let re = props.density * spin.length() * dv * dv / props.viscosity;
            let c_r = r[0] / re.powf(r[1]) + r[2] / re.powf(r[3]);
            let mut want = -(props.density / 2.0) * (dv / 2.0).powi(5) * c_r * spin.length() * spin;
            if pitching {
                let model = TorqueModel {
                    closure: TorqueClosure::Zastawny(ZastawnyTorque::default()),
                };
                let slip = gas.cell_velocity(cell);
                want += model.torque(
                    &sim.plan.shape,
                    &props,
                    ReynoldsConvention::Particle,
                    rod.pose.axis(),
                    slip,
                    gas.void_fraction[cell],
                );
            }
            let error = (rod.hydro.torque - want).length() / want.length();
            assert!(error < 1e-10, "{keys}: torque {} vs {want}", rod.hydro.torque);
        }
    }
}

/// The key adds exactly one system, `compute_rotational_torque`, in the Hydrodynamics phase on
/// coupling steps, right after the drag (and after the pitching torque when that is set too);
/// every other system is where it was. `spheroflow check` lists it only when the key is set.
#[test]
fn the_key_adds_exactly_its_system() {
    let particle = "ExplicitParticle(position: (0.0225, 0.0225, 0.06))";
    let build = |keys: &str| simulation(&rod_column(particle, 1.0, &format!("forces: ({keys})"), ""), 2);
    let short = |name: &str| name.rsplit("::").next().unwrap_or(name).to_string();
    let order = |keys: &str| step_systems(&build(keys));
    let after = |base: Vec<String>, anchor: &str| inserted_after(&base, anchor, &["compute_rotational_torque"]);
    let law = "rotational_torque: Some((closure: PowerLaw((r: [30.0, 0.8, 5.0, 0.4]))))";
    let (plain, with) = (order(""), order(law));
    assert_eq!(with.len(), plain.len() + 1);
    assert_eq!(with, after(plain, "compute_drag"));
    let pitching = "pitching_torque: Some((closure: Zastawny(())))";
    assert_eq!(
        order(&format!("{pitching}, {law}")),
        after(order(pitching), "compute_pitching_torque")
    );
    let sim = build("rotational_torque: Some((closure: Stokes))");
    let entry = sim
        .catalog
        .entries
        .iter()
        .find(|(_, name, _)| short(name) == "compute_rotational_torque");
    assert_eq!(
        entry.map(|(p, _, c)| (*p, *c)),
        Some((Phase::Hydrodynamics, Cadence::CouplingSteps))
    );
    assert!(report(&sim).contains("compute_rotational_torque   (coupling steps only)"));
    assert!(!report(&build("")).contains("compute_rotational_torque"));
}

/// Tilt θ of the axis from +z in the xz-plane, in degrees, of whichever sign of the axis is nearer
/// the previous tilt `previous` (followed continuously through broadside).
fn tilt_degrees(axis: DVec3, previous: f64) -> f64 {
    let a = axis.x.atan2(axis.z).to_degrees();
    let b = (-axis.x).atan2(-axis.z).to_degrees();
    if (a - previous).abs() <= (b - previous).abs() { a } else { b }
}

/// Largest `|θ − 90°|` of a free rod released at 30° to a uniform 8 m/s upflow (no gravity, one
/// way, drag and the Zastawny pitching torque, plus the rotational torque of `rotational` when
/// given), from its first broadside crossing on, with the crossing's step; and its largest
/// `|θ − 90°|` from step `settled` on, with the bound `bound(t)` checked at every step after the
/// crossing. The rod sits on the axis of a 5 × 5-cell column, where the gas has no vorticity by
/// symmetry (to 1e-12 /s), so `Ω = ω`.
fn free_rod(rotational: &str, settled: usize, bound: impl Fn(f64) -> f64) -> (f64, usize, f64) {
    let t = 30f64.to_radians();
    let particle = format!(
        "ExplicitParticle(position: (0.0375, 0.0375, 0.06), axis: ({}, 0.0, {}))",
        t.sin(),
        t.cos()
    );
    let keys = format!("coupling: OneWay, forces: (pitching_torque: Some((closure: Zastawny(()))), {rotational})");
    let text =
        rod_column(&particle, 8.0, &keys, "gravity: (0.0, 0.0, 0.0),").replace("size: (0.06, 0.06, 0.30)", "size: (0.075, 0.075, 0.30)");
    let mut sim = simulation(&text, 2);
    let (mut theta, mut crossed, mut swing, mut late) = (30.0, None, 0.0f64, 0.0f64);
    for step in 0..20_000 {
        sim.step();
        let rod = sim.snapshot()[0];
        theta = tilt_degrees(rod.pose.axis(), theta);
        assert!(rod.pose.axis().y.abs() < 1e-9, "left the xz-plane: {}", rod.pose.axis());
        if crossed.is_none() && theta >= 90.0 {
            crossed = Some(step);
        }
        if crossed.is_some() {
            let off = (theta - 90.0).abs();
            let time = (step + 1) as f64 * 1e-5;
            assert!(
                off <= bound(time),
                "t = {time:.4} s: |θ − 90°| = {off:.3}° above {:.3}°",
                bound(time)
            );
            swing = swing.max(off);
            if step >= settled {
                late = late.max(off);
            }
        }
    }
    (swing, crossed.expect("the rod never turned broadside"), late)
}

/// Issue 4's finding: with the pitching torque alone the rod swings about broadside like an
/// undamped pendulum (the torque depends on α only and the drag acts at the centre, so nothing
/// dissipates the swing: tests/lift_torque.rs); with the rotational torque as well it turns
/// broadside and stays. Both runs here, same rod and stream, 0.2 s (20 000 steps):
/// - pitching torque alone: past 90° by more than 40° (the mirror of the 60° start, less what
///   the slip lost as the rod accelerated: 64° measured);
/// - plus `PowerLaw((r: [1.4e6, 1, 0, 0]))`: `C_R = r1/Re_R` makes a linear damper
///   `T_R = −c Ω`, `c = r1 μ d_v³/64 = 5.8e-8 N m s`, `c/I_t = 50 /s`. The coefficient is chosen to
///   damp the swing within the column's height (the rod reaches z ≈ 0.21 m by 0.2 s), not taken
///   from a fit: the estimate for a rod near broadside in a stream U, the shaft's cross-flow drag
///   varying along it, `c ≈ ρ_f C_D d U L³/12 ≈ 4e-9 N m s` (C_D ≈ 1 at Re_d ≈ 1 600), is
///   `r1 ≈ 1e5`, 14 times less (an e-fold of the swing in 0.6 s).
///
/// Bound, checked at every step after the first crossing: `|θ − 90°| ≤ 2 · 60° e^{−λ t}`,
/// `λ = (c/I_t) p/(p + 2) = 0.47 c/I_t`: the decay rate of the amplitude of an oscillator in the
/// potential `V ∝ |δ|^p` with a weak linear damper (the virial theorem gives the kinetic share
/// `p/(p + 2)` of the energy), `p = 2.3` since the Zastawny C_T ∝ cos(α)^1.3 near broadside at
/// Re ≈ 2 800. The factor 2 covers the damping not being weak (ζ ≈ 0.7) and the restoring
/// torque weakening as the slip falls by 15 %. Measured: 8.1° at 0.09 s against 15°, and
/// within 0.9° of broadside from 0.15 s on against a bound of 3.6° to 1.1°.
#[test]
fn rotational_damping_makes_the_rod_stay_broadside() {
    let (swing, _, _) = free_rod("", 0, |_| f64::INFINITY);
    assert!(swing > 40.0, "the pendulum swing is only {swing:.1}° past broadside");
    let rod = Shape::from_length_and_diameter(0.012, 0.003);
    let (dv, inertia) = (rod.volume_equivalent_diameter(), rod.mass_properties(1395.0).transverse);
    let damping = 1.4e6 * GasProperties::default().viscosity * dv.powi(3) / 64.0 / inertia;
    let rate = damping * 2.3 / 4.3;
    let (swing, crossed, late) = free_rod(
        "rotational_torque: Some((closure: PowerLaw((r: [1.4e6, 1.0, 0.0, 0.0]))))",
        15_000,
        |t| 2.0 * 60.0 * (-rate * t).exp(),
    );
    println!("c/I_t = {damping:.1} /s; broadside at step {crossed}, overshoot {swing:.2}°, within {late:.2}° from 0.15 s");
    assert!(swing < 10.0, "overshoot {swing:.2}°");
}
