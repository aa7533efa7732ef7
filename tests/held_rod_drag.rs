//! A single rod held at a fixed orientation (`motion: Frozen`) in a gas stream feels exactly the
//! forces of the closures at the gas state of the cell that holds its centre (SPEC §4–5):
//!
//! - drag `F_D = ½ C_D ρ_f ε^(2−χ) (π/4) d_v² |v'| v'` from [`drag`] with the cell's interstitial
//!   velocity as the slip `v'` (the rod is at rest) and the cell's void fraction, in one-way
//!   coupling (ε = 1, the stream undisturbed by the rod) and two-way (ε of the rod's cell < 1);
//! - in still gas, the pressure-gradient force `−V ∇p` equals the buoyancy `ρ_f V g` of the
//!   hydrostatic pressure the gas solve must produce.
//!
//! Tolerances: the drag is the same closure evaluated at the same inputs, so only the order of
//! floating-point operations may differ (1e-10 relative). The hydrostatic pressure is linear in z,
//! so its central and one-sided differences are exact; what remains is the pressure solve's
//! residual (1e-12 relative) and the gas transient after the first step, bounded by 1e-9.

#[path = "common/column.rs"]
mod column;

use column::{PAPER_ROD, column, simulation};
use glam::DVec3;
use spheroflow::input::key_path::set;
use spheroflow::input::key_settings::resolved_text;
use spheroflow::input::parse::parse_scenario;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::components::HydroForce;
use spheroflow_systems::drag_closure::{DragOptions, GasProperties, drag};
use spheroflow_systems::gas_fields::GasFields;
use std::path::Path;

/// One rod at the centre of cell (1, 1, 10) of the shared 4 × 4 × 20-cell column (it fits inside
/// that cell in every orientation used here), axis `axis`, held still, coupling `coupling`.
fn scenario(axis: DVec3, inflow: f64, coupling: &str) -> String {
    let rod = format!(
        "ExplicitParticle(position: (0.0225, 0.0225, 0.1575), axis: ({}, {}, {}))",
        axis.x, axis.y, axis.z
    );
    column(PAPER_ROD, &rod, inflow, &format!("coupling: {coupling}"), "motion: Frozen,")
}

/// Run `steps` DEM steps; return the gas fields, the rod's axis and its hydrodynamic forces.
fn held_rod(text: &str, steps: u64) -> (GasFields, DVec3, HydroForce, Simulation) {
    // The hydrostatic check needs the pressure solved to 1e-12 (the column's is 1e-10).
    let scenario = parse_scenario(text, Path::new("held_rod.ron")).unwrap();
    let scenario = set(&scenario, &"gas.pressure_tolerance".parse().unwrap(), "1e-12").unwrap();
    let mut sim = simulation(&resolved_text(&scenario).unwrap(), 2);
    for _ in 0..steps {
        sim.step();
    }
    let rod = sim.snapshot()[0];
    (sim.world().resource::<GasFields>().clone(), rod.pose.axis(), rod.hydro, sim)
}

#[test]
fn held_rod_feels_the_closure_drag() {
    let axes = [
        DVec3::X,
        DVec3::Z,
        DVec3::new(1.0, 0.0, 3f64.sqrt()).normalize(),
        DVec3::new(0.3, -0.5, 0.8).normalize(),
    ];
    for coupling in ["OneWay", "TwoWay"] {
        for axis in axes {
            // 101 DEM steps: the forces were last computed at the coupling step 100, after 11
            // gas steps, and are held since.
            let (gas, held_axis, hydro, mut sim) = held_rod(&scenario(axis, 1.0, coupling), 101);
            let position = sim.snapshot()[0].pose.position;
            let cell = gas.grid.nearest_cell(position);
            let stream = gas.cell_velocity(cell);
            let voidage = gas.void_fraction[cell];
            // The stream is the uniform inflow to within the developing wall layers and the rod's
            // own wake: a physical sanity check that the rod sits in a 1 m/s upflow.
            assert!((stream - DVec3::Z).length() < 0.05, "{coupling} {axis}: stream {stream}");
            if coupling == "OneWay" {
                assert_eq!(voidage, 1.0);
            } else {
                // The rod lies wholly inside its cell, so all its volume is mapped there.
                let expected = 1.0 - sim.plan.shape.volume() / gas.grid.cell_volume();
                assert!((voidage - expected).abs() < 1e-12, "{coupling}: ε {voidage} vs {expected}");
            }
            let closure = drag(
                &sim.plan.shape,
                &GasProperties::default(),
                &DragOptions::default(),
                held_axis,
                stream,
                voidage,
            );
            let error = (hydro.drag - closure.force).length() / closure.force.length();
            assert!(
                error < 1e-10,
                "{coupling} {axis}: held {} vs closure {} ({error:e})",
                hydro.drag,
                closure.force
            );
            // Lift and torque are not switched on: nothing but drag and pressure.
            assert_eq!(hydro.lift, DVec3::ZERO);
            assert_eq!(hydro.torque, DVec3::ZERO);
        }
    }
}

#[test]
fn held_rod_in_still_gas_feels_buoyancy() {
    let (_, _, hydro, sim) = held_rod(&scenario(DVec3::X, 0.0, "TwoWay"), 101);
    let buoyancy = 1.2 * 9.81 * sim.plan.shape.volume();
    assert!(hydro.drag.length() < 1e-9 * buoyancy, "drag in still gas: {}", hydro.drag);
    let error = (hydro.pressure - DVec3::new(0.0, 0.0, buoyancy)).length() / buoyancy;
    assert!(error < 1e-9, "pressure force {} vs buoyancy {buoyancy} ({error:e})", hydro.pressure);
}
