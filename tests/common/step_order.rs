//! The order of the systems in a simulation's step, for the tests that check where a force
//! model's systems run (tests/lift_torque.rs, tests/rotational_torque.rs, tests/magnus_lift.rs,
//! tests/force_models.rs).

use spheroflow::run::simulation::Simulation;

/// The systems of `sim`'s step in the order they run, by their short names (`compute_drag`).
pub fn step_systems(sim: &Simulation) -> Vec<String> {
    sim.system_order()
        .iter()
        .map(|name| name.rsplit("::").next().unwrap_or(name).to_string())
        .collect()
}

/// `order` with `systems` inserted right after `anchor`, in their order.
pub fn inserted_after(order: &[String], anchor: &str, systems: &[&str]) -> Vec<String> {
    let mut v = Vec::new();
    for s in order {
        v.push(s.clone());
        if s == anchor {
            v.extend(systems.iter().map(|e| e.to_string()));
        }
    }
    v
}
