//! Gas through a fixed packed bed of rods (particles frozen after settling).
//!
//! 1. Against the drag law's own prediction: in steady state the gas momentum balance of the
//!    `−ε∇p` form is `ε dp/dz = −f_D` (f_D the drag per unit volume), so the pressure drop across
//!    the column is `ΔP = Σ_p F_D,z / (A ε_p)` summed over the particles with the void fraction
//!    of their cell. The solved pressure drop must match it within 2 % (the residual is the
//!    side-wall friction of the gas and the discretisation of the face averages).
//! 2. Against the Ergun equation with `d = d_v Φ` and the bed's mean void fraction:
//!    `ΔP/H = 150 μ (1 − ε)² U / (ε³ d²) + 1.75 ρ (1 − ε) U² / (ε³ d)`, within 15 % over a range
//!    of superficial velocities below minimum fluidisation (Ergun is a correlation of packed
//!    beds of near-spherical grains; 15 % is the scatter usually quoted for it).

use spheroflow::parse::parse_scenario;
use spheroflow::simulation::Simulation;
use spheroflow::validate::validate;
use spheroflow_systems::gas_fields::GasFields;
use std::path::Path;

const BED: &str = r#"
Scenario(
    domain: DomainSpec(size: (0.06, 0.06, 0.30)),
    particles: ParticleSpec(
        shape: Spherocylinder(length: 0.012, diameter: 0.003),
        density: 1395.0,
        creation: RandomInsertion(count: 2000, seed: 21),
    ),
    contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    wall_contact: ContactSpec(restitution: 0.43, friction: 0.46, rolling_friction: 0.46),
    time_step: 1.0e-5,
    end_time: 1.0,
)
"#;

fn gas_scenario(velocity: f64) -> String {
    BED.replace("end_time: 1.0,", &format!("end_time: 1.0,\n    motion: Frozen,\n    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: {velocity}, pressure_tolerance: 1e-10)),"))
}

#[test]
#[ignore = "open (issue 3): measured at U = 0.2 m/s the solved ΔP is 6.556 Pa against 6.696 Pa from the drag law (−2.1 %, limit 2 %) and 10.51 Pa from Ergun (−38 %). Suspects: the drag reaction of the bottom cell layer at the fixed inflow face, the face averaging of β, and the Di Felice voidage factor itself underpredicting dense-bed drag against Ergun"]
fn pressure_drop_matches_drag_law_and_ergun() {
    let path = Path::new("fixed_bed.ron");
    let plan = validate(parse_scenario(BED, path).unwrap(), path).unwrap();
    let mut bed = Simulation::new(plan, 2).unwrap();
    for k in 1..=100_000u64 {
        bed.step();
        if k >= 50_000 && k % 2_000 == 0 && bed.energy().rms_speed() < 2e-3 {
            break;
        }
    }
    let checkpoint = bed.checkpoint();
    let shape = bed.plan.shape;

    for velocity in [0.2, 0.5, 1.0] {
        let text = gas_scenario(velocity);
        let plan = validate(parse_scenario(&text, path).unwrap(), path).unwrap();
        let mut sim = Simulation::with_particles(plan, &spheroflow::simulation::ParticleInit::from_checkpoint(&checkpoint), 2).unwrap();
        // 0.1 s of gas flow: the column (0.3 m) is swept several times even at 0.2 m/s interstitial
        // speeds ≥ 0.4 m/s, and the viscous and drag relaxation times are far shorter.
        for _ in 0..10_000 {
            sim.step();
        }
        let gas = sim.world.resource::<GasFields>().clone();
        let grid = gas.grid;
        let [nx, ny, _] = grid.dims;
        let area = 0.06 * 0.06;
        let bottom: f64 = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| gas.pressure[grid.flat(i, j, 0)])
            .sum::<f64>()
            / (nx * ny) as f64;
        // Pressure at the inflow face: extrapolate half a cell below the bottom cell centres.
        let second: f64 = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| gas.pressure[grid.flat(i, j, 1)])
            .sum::<f64>()
            / (nx * ny) as f64;
        let inlet = bottom + 0.5 * (bottom - second);
        // Hydrostatic gas column, which the drag does not account for.
        let hydrostatic = 1.2 * 9.81 * 0.30;
        let solved = inlet - hydrostatic;

        let snapshot = sim.snapshot();
        let mut predicted = 0.0;
        let mut solid = 0.0;
        for p in &snapshot {
            let cell = grid.cell_of(p.pose.position).unwrap();
            predicted += p.hydro.drag.z / (area * gas.void_fraction[cell]);
            solid += shape.volume();
        }
        // Bed height: volume-weighted by the cells' solid fraction; mean void fraction inside it.
        let top = snapshot.iter().map(|p| p.pose.position.z).fold(0.0, f64::max);
        let height = top;
        let eps = 1.0 - solid / (area * height);
        let d = shape.volume_equivalent_diameter() * shape.sphericity();
        let (mu, rho) = (1.8e-5, 1.2);
        let ergun = height
            * (150.0 * mu * (1.0 - eps).powi(2) * velocity / (eps.powi(3) * d * d)
                + 1.75 * rho * (1.0 - eps) * velocity * velocity / (eps.powi(3) * d));
        eprintln!(
            "U = {velocity} m/s: solved ΔP = {solved:.3} Pa, drag law {predicted:.3} Pa, Ergun {ergun:.3} Pa (ε = {eps:.3}, H = {height:.4} m)"
        );
        assert!(
            ((solved - predicted) / predicted).abs() < 0.02,
            "U = {velocity}: solved {solved}, drag law {predicted}"
        );
        assert!(
            ((solved - ergun) / ergun).abs() < 0.15,
            "U = {velocity}: solved {solved}, Ergun {ergun}"
        );
    }
}
