//! Lift and pitching torque as switchable systems (SPEC §5–6; Mema 2019, Eqs. 13–18): their
//! symmetries, a rod held in a stream, free rods turning and drifting, the schedule each force
//! case builds, and the lift's share of the momentum exchange.

#[path = "common/column.rs"]
mod column;
#[path = "common/step_order.rs"]
mod step_order;

use column::{PAPER_ROD, column, simulation};
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use spheroflow::run::insertion::random_axis;
use spheroflow_systems::drag_closure::{GasProperties, ReynoldsConvention};
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::lift::{LiftClosure, LiftModel};
use spheroflow_systems::lift_torque_closure::{SanjeeviLift, SanjeeviTorque, ZastawnyLift, ZastawnyTorque};
use spheroflow_systems::pitching_torque::{TorqueClosure, TorqueModel};
use spheroflow_systems::shape::Shape;
use step_order::{inserted_after, step_systems};

/// The paper rod: L = 12 mm, 2R = 3 mm.
fn paper_rod() -> Shape {
    Shape::from_length_and_diameter(0.012, 0.003)
}

/// `n` directions uniform on the unit sphere, drawn as the insertion draws axes, from a fixed seed.
fn directions(n: usize) -> Vec<DVec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x9e37_79b9);
    (0..n).map(|_| random_axis(&mut rng)).collect()
}

fn lift_models() -> [LiftModel; 4] {
    [
        LiftModel {
            closure: LiftClosure::Zastawny(ZastawnyLift::default()),
            voidage_factor: false,
        },
        LiftModel {
            closure: LiftClosure::Sanjeevi(SanjeeviLift::default()),
            voidage_factor: false,
        },
        LiftModel {
            closure: LiftClosure::Zastawny(ZastawnyLift::default()),
            voidage_factor: true,
        },
        LiftModel {
            closure: LiftClosure::Sanjeevi(SanjeeviLift::default()),
            voidage_factor: true,
        },
    ]
}

fn torque_models() -> [TorqueModel; 2] {
    [
        TorqueModel {
            closure: TorqueClosure::Zastawny(ZastawnyTorque::default()),
        },
        TorqueModel {
            closure: TorqueClosure::Sanjeevi(SanjeeviTorque::default()),
        },
    ]
}

/// What Eqs. 14 and 18 give under the two sign changes, for random axes and slips (speeds 0.1 to
/// 10 m/s), both fits, both Reynolds conventions, with and without the Di Felice factor:
/// - `u → −u`: `sgn(u·v')` and `(u × v') × v'` both change sign in ê_L, `sgn(v'·u)` and
///   `v' × u` both in ê_T: lift and torque unchanged.
/// - `v' → −v'`: ê_L: `sgn` changes sign, `(u × v') × v'` is even in v': ê_L reverses; `|v'|²`,
///   Re and α are unchanged, so F_L reverses. ê_T: `sgn` and `v' × u` both change sign: T is
///   unchanged.
///
/// Exact equality: each sign change only flips signs of the same products (negation is exact in
/// floating point), and Re, α depend on |v'| and |u·v'|, |u × v'| only.
#[test]
fn sign_changes_of_axis_and_slip() {
    let shape = paper_rod();
    let gas = GasProperties::default();
    let d = directions(300);
    for (k, triple) in d.chunks(3).enumerate() {
        let u = triple[0];
        let slip = triple[1] * (0.1 + 10.0 * (triple[2].x.abs()));
        let voidage = 0.4 + 0.6 * triple[2].y.abs();
        let convention = if k % 2 == 0 {
            ReynoldsConvention::Particle
        } else {
            ReynoldsConvention::Superficial
        };
        for model in lift_models() {
            let f = model.force(&shape, &gas, convention, u, slip, voidage);
            assert!(f.length() > 0.0);
            assert_eq!(model.force(&shape, &gas, convention, -u, slip, voidage), f);
            assert_eq!(model.force(&shape, &gas, convention, u, -slip, voidage), -f);
        }
        for model in torque_models() {
            let t = model.torque(&shape, &gas, convention, u, slip, voidage);
            assert!(t.length() > 0.0);
            assert_eq!(model.torque(&shape, &gas, convention, -u, slip, voidage), t);
            assert_eq!(model.torque(&shape, &gas, convention, u, -slip, voidage), t);
        }
    }
}

/// At α = 0 (axis along the slip, either sense) and α = 90° (axis across it) lift and torque are
/// exactly zero, not NaN: the closures' guards at the ends of the incidence range.
#[test]
fn zero_along_and_across_the_flow() {
    let shape = paper_rod();
    let gas = GasProperties::default();
    for slip in [DVec3::new(0.0, 0.0, 3.0), DVec3::new(1.0, -2.0, 0.5)] {
        let along = slip.normalize();
        let across = along.any_orthonormal_vector();
        for u in [along, -along, across, -across] {
            for model in lift_models() {
                assert_eq!(model.force(&shape, &gas, ReynoldsConvention::Particle, u, slip, 0.7), DVec3::ZERO);
            }
            for model in torque_models() {
                assert_eq!(model.torque(&shape, &gas, ReynoldsConvention::Particle, u, slip, 0.7), DVec3::ZERO);
            }
        }
    }
}

/// With no slip (a rod at rest in gas at rest) lift and torque are exactly zero, not NaN: the
/// fits diverge as Re → 0 while |v'|² → 0, so the models must not evaluate them there.
#[test]
fn zero_without_slip() {
    let shape = paper_rod();
    let gas = GasProperties::default();
    for u in directions(8) {
        for model in lift_models() {
            assert_eq!(
                model.force(&shape, &gas, ReynoldsConvention::Particle, u, DVec3::ZERO, 0.7),
                DVec3::ZERO
            );
        }
        for model in torque_models() {
            assert_eq!(
                model.torque(&shape, &gas, ReynoldsConvention::Particle, u, DVec3::ZERO, 0.7),
                DVec3::ZERO
            );
        }
    }
}

/// One rod of the paper size at `position` with axis `axis` in a 4 × 4 × 20-cell laminar column.
fn scenario(axis: DVec3, position: &str, inflow: f64, gas_keys: &str, extra: &str) -> String {
    column(PAPER_ROD, position, inflow, gas_keys, extra).replace("AXIS", &format!("({}, {}, {})", axis.x, axis.y, axis.z))
}

fn one_rod(z: f64) -> String {
    format!("ExplicitParticle(position: (0.0225, 0.0225, {z}), axis: AXIS)")
}

/// A rod held fixed (`motion: Frozen`) in a 1 m/s stream, one- and two-way, with each lift and
/// torque fit (and the Di Felice factor on lift): `HydroForce.lift` and `.torque` after 101 DEM
/// steps (last computed at coupling step 100) equal the closures at the cell's gas state (its
/// cell-centre velocity as the slip of the resting rod, its void fraction), like the drag in
/// `held_rod_drag.rs`. The same functions on the same inputs: 1e-10 relative.
#[test]
fn held_rod_feels_the_closure_lift_and_torque() {
    let axes = [
        DVec3::new(1.0, 0.0, 3f64.sqrt()).normalize(),
        DVec3::new(0.3, -0.5, 0.8).normalize(),
    ];
    let cases = [
        (
            "forces: (lift: Some((closure: Zastawny(()))), pitching_torque: Some((closure: Sanjeevi(()))))",
            lift_models()[0],
            torque_models()[1],
        ),
        (
            "forces: (lift: Some((closure: Sanjeevi(()))), pitching_torque: Some((closure: Zastawny(()))))",
            lift_models()[1],
            torque_models()[0],
        ),
        (
            "forces: (lift: Some((closure: Zastawny(()), voidage_factor: true)), pitching_torque: Some((closure: Zastawny(()))))",
            lift_models()[2],
            torque_models()[0],
        ),
    ];
    for coupling in ["OneWay", "TwoWay"] {
        for axis in axes {
            for (keys, lift, torque) in cases {
                let keys = format!("coupling: {coupling}, {keys}");
                let mut sim = simulation(&scenario(axis, &one_rod(0.1575), 1.0, &keys, "motion: Frozen,"), 2);
                for _ in 0..101 {
                    sim.step();
                }
                let rod = sim.snapshot()[0];
                let gas = sim.world().resource::<GasFields>().clone();
                let cell = gas.grid.nearest_cell(rod.pose.position);
                let slip = gas.cell_velocity(cell);
                let voidage = gas.void_fraction[cell];
                assert!((slip - DVec3::Z).length() < 0.05, "stream {slip}");
                let (shape, props) = (sim.plan.shape, GasProperties::default());
                let want_lift = lift.force(&shape, &props, ReynoldsConvention::Particle, rod.pose.axis(), slip, voidage);
                let want_torque = torque.torque(&shape, &props, ReynoldsConvention::Particle, rod.pose.axis(), slip, voidage);
                let e_lift = (rod.hydro.lift - want_lift).length() / want_lift.length();
                let e_torque = (rod.hydro.torque - want_torque).length() / want_torque.length();
                assert!(e_lift < 1e-10, "{keys} {axis}: lift {} vs {want_lift}", rod.hydro.lift);
                assert!(e_torque < 1e-10, "{keys} {axis}: torque {} vs {want_torque}", rod.hydro.torque);
            }
        }
    }
}

/// Tilt θ of the axis from +z in the xz-plane, in degrees, of whichever sign of the axis is
/// nearer the previous tilt `previous` (the axis's sign is arbitrary; this follows it
/// continuously through broadside).
fn tilt_degrees(axis: DVec3, previous: f64) -> f64 {
    let a = axis.x.atan2(axis.z).to_degrees();
    let b = (-axis.x).atan2(-axis.z).to_degrees();
    if (a - previous).abs() <= (b - previous).abs() { a } else { b }
}

/// A free rod at 30° to a uniform 8 m/s upflow, drag and Zastawny pitching torque only, no
/// gravity, one-way coupling (the stream stays the uniform inflow). The torque turns the axis
/// towards broadside, in the plane of axis and flow. The model has no rotational damping (drag
/// acts on the centre only, and the torque depends on α alone), so the rod does not come to rest
/// at broadside: it swings through it like a pendulum in a potential symmetric about θ = 90°
/// (θ the tilt from the flow taken continuously, α = min(θ, 180° − θ)). It must reach 90°,
/// overshoot to about 180° − 30° = 150° (a little more: drag speeds the rod up, so the slip and
/// the restoring torque fall as it swings) and swing back through 90°. Bound: θ_max in
/// [145°, 170°]; the stream's slight cross-flow off the box centre tilts the axis out of the
/// xz-plane by less than 1e-2.
#[test]
fn free_rod_with_pitching_torque_swings_about_broadside() {
    let t = 30f64.to_radians();
    let axis = DVec3::new(t.sin(), 0.0, t.cos());
    let keys = "coupling: OneWay, forces: (pitching_torque: Some((closure: Zastawny(()))))";
    let mut sim = simulation(&scenario(axis, &one_rod(0.06), 8.0, keys, "gravity: (0.0, 0.0, 0.0),"), 2);
    let mut theta = 30.0;
    let (mut reached, mut max, mut returned) = (None, theta, None);
    for step in 0..15_000 {
        sim.step();
        let rod = sim.snapshot()[0];
        theta = tilt_degrees(rod.pose.axis(), theta);
        assert!(rod.pose.axis().y.abs() < 1e-2, "left the xz-plane: {}", rod.pose.axis());
        if reached.is_none() && theta >= 90.0 {
            reached = Some(step);
        }
        if reached.is_some() && returned.is_none() {
            max = f64::max(max, theta);
            if max > 120.0 && theta < 90.0 {
                returned = Some(step);
            }
        }
    }
    let reached = reached.expect("the rod never turned broadside");
    let returned = returned.expect("the rod did not swing back through broadside");
    println!("broadside at step {reached}, θ_max {max:.2}°, back through broadside at step {returned}");
    assert!((145.0..170.0).contains(&max), "θ_max = {max}");
}

/// A free rod at 30° to a uniform 5 m/s upflow with drag and Zastawny lift only, no gravity, one
/// way. Hand calculation of ê_L (Eq. 14) for `u = (sin 30°, 0, cos 30°)`, `v' = (0, 0, V)`:
/// `u × v' = (0·V − cos30°·0, cos30°·0 − sin30°·V, 0) = (0, −V sin30°, 0)`;
/// `(u × v') × v' = (−V sin30°·V − 0, 0, 0) = (−V² sin30°, 0, 0)`; `sgn(u·v') = +1`; so
/// `ê_L = (−1, 0, 0)`: the lift pushes the rod towards −x, as an inclined plate whose
/// downstream-facing normal `(−cos30°, 0, sin30°)` leans to −x. The rod must move to −x, stay in
/// y (only the stream's own slight cross-flow off the box centre acts there: |Δy| < 1e-3 |Δx|) and not turn (no torque: the axis is unchanged to 1e-12).
#[test]
fn free_rod_with_lift_drifts_like_an_inclined_plate() {
    let t = 30f64.to_radians();
    let axis = DVec3::new(t.sin(), 0.0, t.cos());
    let keys = "coupling: OneWay, forces: (lift: Some((closure: Zastawny(()))))";
    let mut sim = simulation(&scenario(axis, &one_rod(0.06), 5.0, keys, "gravity: (0.0, 0.0, 0.0),"), 2);
    let start = sim.snapshot()[0].pose.position;
    for _ in 0..3_000 {
        sim.step();
    }
    let rod = sim.snapshot()[0];
    let moved = rod.pose.position - start;
    let e_lift = rod.hydro.lift.normalize();
    assert!((e_lift - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-2, "ê_L = {e_lift}");
    assert!(moved.x < -1e-4, "lateral displacement {moved}");
    assert!(moved.y.abs() < 1e-3 * moved.x.abs(), "displacement {moved}");
    assert!((rod.pose.axis() - axis).length() < 1e-12, "axis {}", rod.pose.axis());
}

/// The systems each force case of SPEC §6 builds: L_Zast adds exactly `compute_lift`, T_Sanj
/// exactly `compute_pitching_torque`, All_Zast both, each right after `compute_drag`; everything
/// else is the Drag-only schedule in the same order.
#[test]
fn force_cases_add_exactly_their_systems() {
    let axis = DVec3::Z;
    let order = |keys: &str| step_systems(&simulation(&scenario(axis, &one_rod(0.06), 1.0, keys, ""), 2));
    let drag_only = order("");
    let with = |extra: &[&str]| inserted_after(&drag_only, "compute_drag", extra);
    assert!(drag_only.iter().any(|s| s == "compute_drag"));
    assert_eq!(order("forces: (lift: Some((closure: Zastawny(()))))"), with(&["compute_lift"]));
    assert_eq!(
        order("forces: (pitching_torque: Some((closure: Sanjeevi(()))))"),
        with(&["compute_pitching_torque"])
    );
    assert_eq!(
        order("forces: (lift: Some((closure: Zastawny(()))), pitching_torque: Some((closure: Zastawny(()))))"),
        with(&["compute_lift", "compute_pitching_torque"])
    );
}

/// Two-way coupling, three held rods (two sharing a cell) tilted in a 2 m/s stream, Sanjeevi lift
/// with the Di Felice factor: after a coupling step, `Σ_cells explicit_force · V_cell` equals
/// `−Σ_p F_L` (the gas feels the lift's reaction, nothing else enters the explicit force). Sums of
/// three terms divided and multiplied by V_cell: 1e-12 relative.
#[test]
fn exchange_carries_the_lift_reaction() {
    let t = 40f64.to_radians();
    let axis = DVec3::new(t.sin(), 0.0, t.cos());
    let particles = "ExplicitParticle(position: (0.0225, 0.0225, 0.1575), axis: AXIS), \
        ExplicitParticle(position: (0.0195, 0.0195, 0.1530), axis: AXIS), \
        ExplicitParticle(position: (0.0375, 0.0375, 0.0975), axis: AXIS)";
    let keys = "coupling: TwoWay, forces: (lift: Some((closure: Sanjeevi(()), voidage_factor: true)))";
    let mut sim = simulation(&scenario(axis, particles, 2.0, keys, "motion: Frozen,"), 2);
    for _ in 0..11 {
        sim.step();
    }
    let lift: DVec3 = sim.snapshot().iter().map(|p| p.hydro.lift).sum();
    let gas = sim.world().resource::<GasFields>();
    let volume = gas.grid.cell_volume();
    let fed: DVec3 = gas.exchange.explicit_force.iter().map(|f| *f * volume).sum();
    assert!(lift.length() > 0.0);
    assert!((fed + lift).length() <= 1e-12 * lift.length(), "Σ f V = {fed}, Σ F_L = {lift}");
}

/// All_Sanj with two-way coupling and the Di Felice factor on lift, 60 randomly inserted rods
/// settling into the stream for 300 DEM steps (30 coupling steps) on 1 and on 2 threads: the
/// states and the lift's share of the exchange are bit-identical, because the lift reaction is
/// summed into the cells in particle order, whatever the thread count.
#[test]
fn lift_and_torque_are_thread_count_independent() {
    let text = scenario(
        DVec3::Z,
        "",
        1.5,
        "forces: (lift: Some((closure: Sanjeevi(()), voidage_factor: true)), pitching_torque: Some((closure: Sanjeevi(()))))",
        "",
    )
    .replace(
        "Explicit(particles: [])",
        "RandomInsertion(count: 60, seed: 7, region: Some(RegionSpec(min: (0.0, 0.0, 0.02), max: (0.06, 0.06, 0.12))))",
    );
    let run = |threads: usize| {
        let mut sim = simulation(&text, threads);
        for _ in 0..300 {
            sim.step();
        }
        let explicit: Vec<[u64; 3]> = sim
            .world()
            .resource::<GasFields>()
            .exchange
            .explicit_force
            .iter()
            .map(|f| f.to_array().map(f64::to_bits))
            .collect();
        (sim.state_hash(), explicit)
    };
    let (one, two) = (run(1), run(2));
    assert!(one.1.iter().any(|f| *f != [0; 3]), "no lift reaction in the exchange");
    assert_eq!(one, two);
}
