//! The rotational (Magnus) lift `F_M = (π/8) ρ_f d_v² |v'| C_LR (Ω × v_r)/|Ω|`, the force model
//! added through the registry alone (`systems/src/magnus_lift.rs` and its line in
//! `systems/src/lib.rs`): held spinning spheres feel Rubinow & Keller's lift at their cell's gas
//! state, the gas feels its reaction, and the key adds exactly its system, which `check` names.

#[path = "common/column.rs"]
mod column;
#[path = "common/step_order.rs"]
mod step_order;

use column::{PAPER_ROD, column, simulation};
use glam::DVec3;
use spheroflow::commands::check::report;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::shape::Shape;
use std::f64::consts::PI;
use step_order::{inserted_after, step_systems};

/// A 5 mm sphere.
const SPHERE: &str = "Sphere(diameter: 0.005)";

/// Held particles of `shape` at the given places spinning at the given rates in the column's
/// 1 m/s stream, with the Magnus lift of `closure` and the coupling `coupling`.
fn spinning(shape: &str, particles: &[(DVec3, DVec3)], closure: &str, coupling: &str) -> String {
    let list: Vec<String> = particles
        .iter()
        .map(|(x, w)| {
            format!(
                "ExplicitParticle(position: ({}, {}, {}), angular_velocity: ({}, {}, {}))",
                x.x, x.y, x.z, w.x, w.y, w.z
            )
        })
        .collect();
    let keys = format!("coupling: {coupling}, forces: (magnus_lift: Some((closure: {closure})))");
    column(shape, &list.join(", "), 1.0, &keys, "motion: Frozen,")
}

/// The held particle's Magnus lift after 101 DEM steps (last computed at coupling step 100), with
/// the gas at its cell: the slip `v' = u_f` of the resting particle, and `Ω = ω − ½ ∇×u_f`.
fn held_lift(text: &str, spin: DVec3) -> (DVec3, DVec3, DVec3) {
    let mut sim = simulation(text, 2);
    for _ in 0..101 {
        sim.step();
    }
    let particle = sim.snapshot()[0];
    let gas = sim.world().resource::<GasFields>();
    let cell = gas.grid.cell_of(particle.pose.position).unwrap();
    (particle.hydro.lift, gas.cell_velocity(cell), spin - 0.5 * gas.cell_vorticity(cell))
}

/// A held sphere (it keeps its place and its spin) feels Rubinow & Keller's
/// `(π/8) ρ_f d³ Ω × v_r`, written out here from its cell's gas state (`v_r = −v'`): the model's
/// own arithmetic in another order, 1e-12 relative. The lift is across the stream: the slip is
/// nearly vertical (`v_r` down), so a spin about +x pushes along `x̂ × (−ẑ) = +ŷ`.
#[test]
fn held_spinning_sphere_feels_rubinow_keller_lift() {
    let spin = DVec3::new(300.0, 0.0, 40.0);
    let at = DVec3::new(0.0225, 0.0225, 0.1575);
    let (got, slip, rotation) = held_lift(&spinning(SPHERE, &[(at, spin)], "RubinowKeller", "OneWay"), spin);
    let want = PI / 8.0 * 1.2 * 0.005f64.powi(3) * rotation.cross(-slip);
    assert!(slip.z > 0.5, "the column's stream: slip {slip}");
    assert!((got - want).length() <= 1e-12 * want.length(), "lift {got} vs {want}");
    assert!(got.y > 0.0 && got.y > 10.0 * got.z.abs(), "lift {got}");
}

/// For a rod the sphere's law is taken with the volume-equivalent diameter: the paper's rod,
/// held spinning in the one-way stream (the gas does not feel it, so both see the same gas),
/// feels the lift of the sphere of its volume at its place, to 1e-12 (the two `d_v`s are the
/// same number by two roundings).
#[test]
fn held_rod_feels_the_lift_of_its_volume_sphere() {
    let spin = DVec3::new(0.0, 250.0, 0.0);
    let at = DVec3::new(0.0225, 0.0225, 0.1575);
    let rod = Shape::from_length_and_diameter(0.012, 0.003);
    let sphere = format!("Sphere(diameter: {:?})", rod.volume_equivalent_diameter());
    let (on_rod, _, _) = held_lift(&spinning(PAPER_ROD, &[(at, spin)], "OesterleBuiDinh", "OneWay"), spin);
    let (on_sphere, _, _) = held_lift(&spinning(&sphere, &[(at, spin)], "OesterleBuiDinh", "OneWay"), spin);
    assert!(on_rod.length() > 0.0);
    assert!(
        (on_rod - on_sphere).length() <= 1e-12 * on_sphere.length(),
        "{on_rod} vs {on_sphere}"
    );
}

/// Two-way coupling, three held spheres spinning about different axes (two sharing a cell) with
/// Oesterlé & Bui Dinh's lift: after a coupling step `Σ_cells explicit_force · V_cell = −Σ_p F_M`
/// (the gas feels the lift's reaction and nothing else enters the explicit force; three terms
/// divided and multiplied by V_cell: 1e-12 relative), and the run on 1 thread and on 2 gives the
/// same bits, because the reaction is summed into the cells in particle order.
#[test]
fn gas_feels_the_magnus_reaction_whatever_the_threads() {
    let particles = [
        (DVec3::new(0.0225, 0.0225, 0.1575), DVec3::new(300.0, 0.0, 0.0)),
        (DVec3::new(0.0195, 0.0195, 0.1530), DVec3::new(0.0, -250.0, 60.0)),
        (DVec3::new(0.0375, 0.0375, 0.0975), DVec3::new(120.0, 120.0, 0.0)),
    ];
    let text = spinning(SPHERE, &particles, "OesterleBuiDinh", "TwoWay");
    let run = |threads: usize| {
        let mut sim = simulation(&text, threads);
        for _ in 0..11 {
            sim.step();
        }
        let lift: Vec<DVec3> = sim.snapshot().iter().map(|p| p.hydro.lift).collect();
        (lift, sim.world().resource::<GasFields>().clone())
    };
    let (lift, gas) = run(2);
    let total: DVec3 = lift.iter().copied().sum();
    let volume = gas.grid.cell_volume();
    let fed: DVec3 = gas.exchange.explicit_force.iter().map(|f| *f * volume).sum();
    assert!(lift.iter().all(|f| f.length() > 0.0), "{lift:?}");
    assert!((fed + total).length() <= 1e-12 * total.length(), "Σ f V = {fed}, Σ F_M = {total}");
    let (lift_1, gas_1) = run(1);
    assert_eq!(lift_1, lift);
    assert_eq!(gas_1.exchange.explicit_force, gas.exchange.explicit_force);
}

/// The key adds exactly one system, `compute_magnus_lift`, last of the Hydrodynamics phase
/// (after the drag, and after the rotational torque when that is on too), every other system
/// where it was; `check` prints the model with its law and the Reynolds numbers of its fit.
#[test]
fn the_key_adds_exactly_its_system() {
    let particle = "ExplicitParticle(position: (0.0225, 0.0225, 0.06))";
    let build = |forces: &str| simulation(&column(SPHERE, particle, 1.0, &format!("forces: ({forces})"), ""), 2);
    let order = |forces: &str| step_systems(&build(forces));
    let after = |base: Vec<String>, anchor: &str| inserted_after(&base, anchor, &["compute_magnus_lift"]);
    let magnus = "magnus_lift: Some((closure: OesterleBuiDinh))";
    assert_eq!(order(magnus), after(order(""), "compute_drag"));
    let rotational = "rotational_torque: Some((closure: Stokes))";
    assert_eq!(
        order(&format!("{rotational}, {magnus}")),
        after(order(rotational), "compute_rotational_torque")
    );
    let sim = build(magnus);
    let check = report(&sim);
    assert!(check.contains("compute_magnus_lift"), "{check}");
    assert!(
        check.contains("gas.forces.magnus_lift       Magnus lift, Oesterlé & Bui Dinh (1998)"),
        "{check}"
    );
    assert!(
        check.contains("magnus-lift fit              Oesterlé & Bui Dinh (1998), fitted for 10 ≤ Re ≤ 140"),
        "{check}"
    );
    assert!(!report(&build("")).contains("compute_magnus_lift"));
}
