//! Gas through a fixed packed bed of rods (2 000 paper particles settled, then frozen), at
//! superficial velocities from 0.2 to 1.5 m/s (U_mf = 1.7 m/s), after 0.1 s of flow (the 0.3 m
//! column is swept several times; the viscous and drag relaxation times are far shorter).
//!
//! 1. **The drag law's own prediction, locally.** In steady state the gas momentum balance of the
//!    `−ε∇p` form is `ε (−dp/dz − ρ_f g) = f_D` with `f_D = Σ F_D,z / V` the drag per unit
//!    volume (Eqs. 7–8). Between two cell layers inside the bed (at least one layer from the
//!    distributor and from the layer holding the bed surface) the solved pressure gradient must
//!    match the particles' own drag, `Σ_p F_D,z/ε_p` over the two layers, within 2 %: what
//!    remains is the variation of ε within a layer, the cross flow and the side-wall friction.
//! 2. **The momentum budget of the column** (tests/common): the distributor pressure carries the
//!    gas weight, the reaction of every hydrodynamic force on the particles, the momentum the gas
//!    loses between distributor and outlet, the side-wall shear and the (vanishing) change of the
//!    gas momentum. Without the wall shear, the residual must lie within the bound of the
//!    distributor pressure's half-cell extrapolation plus the wall shear itself. This holds for
//!    the gas read at the centre cell and, at 1.0 m/s, for the trilinear reading, whose reaction
//!    goes back with the same weights (`gas.interpolation`), and for the deviatoric viscous
//!    stress (`gas.viscous_stress`), which like the Laplacian form only moves momentum to the
//!    walls. The layer check (1) holds for it too: its extra terms are of the cross flow. With
//!    the balanced boundary half cells (`gas.boundary_half_cells`) the distributor pressure is
//!    the half cell's balance instead of the extrapolation; its residual (about 1e-3 of the
//!    distributor's force, against 1e-4 one-sided) is held to the same bound.
//! 3. **Ergun** with `d = d_v Φ` and the bed's mean void fraction,
//!    `ΔP/H = 150 μ (1 − ε)² U / (ε³ d²) + 1.75 ρ (1 − ε) U² / (ε³ d)`, within 15 % (the scatter
//!    usually quoted for it) at 1.0–1.5 m/s, where the bed approaches fluidisation and the
//!    paper's bed operates. Below that, Hölzer–Sommerfeld with the Di Felice voidage factor (the
//!    SPEC's drag law) gives less drag than Ergun in a dense bed: measured −36 % at 0.2 m/s and
//!    −20 % at 0.5 m/s, a property of the correlation that the local check (1) shows the solver
//!    reproduces; those speeds are printed, not asserted against Ergun.

mod common;

use common::{distributor_pressure, gas_momentum, inflow_voidage, wall_shear};
use spheroflow::parse::parse_scenario;
use spheroflow::simulation::{ParticleInit, Simulation};
use spheroflow::validate::validate;
use spheroflow_systems::boundary_half_cells::pressure_drop;
use spheroflow_systems::gas_fields::{GasFields, GasSettings};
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

const AREA: f64 = 0.06 * 0.06;
const HEIGHT: f64 = 0.30;
const RHO: f64 = 1.2;
const MU: f64 = 1.8e-5;
const G: f64 = 9.81;
const DT: f64 = 1e-5;

fn gas_scenario(velocity: f64, interpolation: &str, viscous_stress: &str, half_cells: &str) -> String {
    BED.replace(
        "end_time: 1.0,",
        &format!(
            "end_time: 1.0,\n    motion: Frozen,\n    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: {velocity}, pressure_tolerance: 1e-10, interpolation: {interpolation}, viscous_stress: {viscous_stress}, boundary_half_cells: {half_cells})),"
        ),
    )
}

/// Per cell layer: mean pressure, mean void fraction, `Σ F_D,z / ε_p` and `Σ (F_D + F_p)_z`.
struct Layers {
    pressure: Vec<f64>,
    void_fraction: Vec<f64>,
    drag_over_voidage: Vec<f64>,
    hydro: Vec<f64>,
}

fn layers(sim: &mut Simulation) -> Layers {
    let gas = sim.world().resource::<GasFields>().clone();
    let grid = gas.grid;
    let [nx, ny, nz] = grid.dims;
    let per_layer = nx * ny;
    let mean = |field: &[f64], k: usize| field[k * per_layer..(k + 1) * per_layer].iter().sum::<f64>() / per_layer as f64;
    let mut out = Layers {
        pressure: (0..nz).map(|k| mean(&gas.pressure, k)).collect(),
        void_fraction: (0..nz).map(|k| mean(&gas.void_fraction, k)).collect(),
        drag_over_voidage: vec![0.0; nz],
        hydro: vec![0.0; nz],
    };
    for p in sim.snapshot() {
        let cell = grid.nearest_cell(p.pose.position);
        let k = cell / per_layer;
        out.drag_over_voidage[k] += p.hydro.drag.z / gas.void_fraction[cell];
        out.hydro[k] += p.hydro.drag.z + p.hydro.pressure.z;
    }
    out
}

#[test]
fn packed_bed_pressure_drop() {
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
    let settled = bed.snapshot();
    let solid = settled.len() as f64 * shape.volume();
    let bed_height = settled.iter().map(|p| p.pose.position.z).fold(0.0, f64::max);

    let cases = [0.2, 0.5, 1.0, 1.25, 1.5]
        .map(|v| (v, "CentreCell", "Laplacian", "OneSided"))
        .into_iter()
        .chain([
            (1.0, "Trilinear", "Laplacian", "OneSided"),
            (1.0, "CentreCell", "Deviatoric", "OneSided"),
            (0.5, "CentreCell", "Laplacian", "Balanced"),
            (1.5, "CentreCell", "Laplacian", "Balanced"),
        ]);
    for (velocity, interpolation, viscous_stress, half_cells) in cases {
        // The trilinear reading spreads each particle's reaction over the layers around it, so
        // the layer-by-layer check (1) and Ergun (3) are for the centre cell; the budget (2) must
        // close with either.
        let centre_cell = interpolation == "CentreCell";
        let text = gas_scenario(velocity, interpolation, viscous_stress, half_cells);
        let plan = validate(parse_scenario(&text, path).unwrap(), path).unwrap();
        let mut sim = Simulation::with_particles(plan, &ParticleInit::from_checkpoint(&checkpoint), 2).unwrap();
        for _ in 0..9_000 {
            sim.step();
        }
        let momentum_before = gas_momentum(sim.world().resource::<GasFields>(), RHO);
        for _ in 0..1_000 {
            sim.step();
        }
        let h = sim.world().resource::<GasFields>().grid.spacing.z;
        let l = layers(&mut sim);
        let layer_volume = AREA * h;

        // 1. Inside the bed: the faces between layers k and k + 1 with both a full layer below
        //    and the surface layer (the last one below ε = 0.9) at least two layers above.
        let surface = l.void_fraction.iter().position(|e| *e > 0.9).unwrap() - 1;
        assert!(surface >= 4, "U = {velocity}: the bed reaches only layer {surface}");
        for k in 1..surface - 1 {
            let solved = -(l.pressure[k + 1] - l.pressure[k]) / h - RHO * G;
            let drag_law = 0.5 * (l.drag_over_voidage[k] + l.drag_over_voidage[k + 1]) / layer_volume;
            let error = solved / drag_law - 1.0;
            eprintln!(
                "U = {velocity} m/s, face {}: −dp/dz − ρg = {solved:.3} Pa/m, drag law {drag_law:.3} ({:+.2} %)",
                k + 1,
                100.0 * error
            );
            assert!(
                !centre_cell || error.abs() < 0.02,
                "U = {velocity}, face {}: solved {solved} vs drag law {drag_law}",
                k + 1
            );
        }

        // 2. The momentum budget of the column.
        let settings = *sim.world().resource::<GasSettings>();
        let gas = sim.world().resource::<GasFields>();
        // The bound keeps the one-sided extrapolation's estimate for the balanced half cells too:
        // their residual, about 1e-3 of A p_in, is not yet down to the wall shear (issue 12).
        let (extrapolated, extrapolation) = distributor_pressure(gas);
        let inlet = if half_cells == "Balanced" {
            pressure_drop(gas, &settings)
        } else {
            extrapolated
        };
        let momentum_rate = (gas_momentum(gas, RHO) - momentum_before) / (1_000.0 * DT);
        let hydro: f64 = l.hydro.iter().sum();
        let budget = RHO * G * (AREA * HEIGHT - solid)
            + hydro
            + AREA * RHO * velocity * velocity * (1.0 - 1.0 / inflow_voidage(gas))
            + momentum_rate;
        let shear = wall_shear(gas, MU);
        let bound = AREA * extrapolation + shear;
        let residual = AREA * inlet - budget;
        eprintln!(
            "U = {velocity} m/s, {interpolation}, {viscous_stress}, {half_cells}: A p_in = {:.5} N, budget {budget:.5} N, residual {residual:.2e} N (bound {bound:.2e} N, wall shear {shear:.2e} N)",
            AREA * inlet
        );
        assert!(
            residual.abs() <= bound,
            "U = {velocity}: momentum budget off by {residual} N (bound {bound} N)"
        );

        // 3. Ergun.
        let solved = inlet - RHO * G * HEIGHT;
        let eps = 1.0 - solid / (AREA * bed_height);
        let d = shape.volume_equivalent_diameter() * shape.sphericity();
        let ergun = bed_height
            * (150.0 * MU * (1.0 - eps).powi(2) * velocity / (eps.powi(3) * d * d)
                + 1.75 * RHO * (1.0 - eps) * velocity * velocity / (eps.powi(3) * d));
        let error = solved / ergun - 1.0;
        eprintln!(
            "U = {velocity} m/s: ΔP = {solved:.3} Pa, Ergun {ergun:.3} Pa ({:+.1} %; ε = {eps:.3}, H = {bed_height:.4} m)",
            100.0 * error
        );
        if centre_cell && velocity >= 1.0 {
            assert!(error.abs() < 0.15, "U = {velocity}: solved {solved} Pa vs Ergun {ergun} Pa");
        }
    }
}
