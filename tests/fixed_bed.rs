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
//!    walls. The layer check (1) holds for it too: its extra terms are of the cross flow.
//!    **Complete, with no boundary term left over:** with the boundary half cells balanced
//!    (`gas.boundary_half_cells`, the distributor pressure from the bottom half cell's own
//!    momentum balance) and the convection conservative (`gas.convection_form`), every term of
//!    the discrete budget is a sum the solver itself makes: the gas weight, the particles' drag,
//!    the pressure force on the cells' solid volume `Σ (1 − ε) V ∇p`, each column's momentum
//!    flux out less in, and the wall shear. The residual must be below half the wall shear, the
//!    one term estimated rather than summed (from cell-centre velocities, where the solver takes
//!    face values): measured 2.8e-5 N at 0.5 m/s and 1.8e-4 N at 1.5 m/s, a quarter of the
//!    shear and about 1e-4 of the distributor's force. The particles' own pressure force, read at
//!    their centres, differs from the cells' by about 0.2 %: that is the centre-cell reading's
//!    error, not a boundary's.
//! 3. **Ergun** with `d = d_v Φ` and the bed's mean void fraction,
//!    `ΔP/H = 150 μ (1 − ε)² U / (ε³ d²) + 1.75 ρ (1 − ε) U² / (ε³ d)`, within 15 % (the scatter
//!    usually quoted for it) at 1.0–1.5 m/s, where the bed approaches fluidisation and the
//!    paper's bed operates. Below that, Hölzer–Sommerfeld with the Di Felice voidage factor (the
//!    SPEC's drag law) gives less drag than Ergun in a dense bed: measured −36 % at 0.2 m/s and
//!    −20 % at 0.5 m/s, a property of the correlation that the local check (1) shows the solver
//!    reproduces; those speeds are printed, not asserted against Ergun.

mod common;

use common::{distributor_pressure, gas_momentum, inflow_voidage, wall_shear};
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::run::simulation::{ParticleInit, Simulation};
use spheroflow_systems::boundary_half_cells::{self, pressure_drop};
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::GasSettings;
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

fn gas_scenario(velocity: f64, keys: &str) -> String {
    BED.replace(
        "end_time: 1.0,",
        &format!(
            "end_time: 1.0,\n    motion: Frozen,\n    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: {velocity}, pressure_tolerance: 1e-10{keys})),"
        ),
    )
}

/// The z-momentum the gas carries out of the column less what it brings in (N): over each column
/// of cells, `ρ ε w²` through its top face less `ρ ε w²` through its inflow face, times the face
/// area, with the void fraction of the cell beside each face.
pub fn momentum_outflow(gas: &GasFields, density: f64) -> f64 {
    let g = &gas.grid;
    let [nx, ny, nz] = g.dims;
    let area = g.spacing.x * g.spacing.y;
    let flux = |i: usize, j: usize, face: usize, cell: usize| {
        let w = gas.w[gas.z_face(i, j, face)];
        density * gas.void_fraction[g.flat(i, j, cell)] * w * w * area
    };
    (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| flux(i, j, nz, nz - 1) - flux(i, j, 0, 0))
        .sum()
}

/// Per cell layer: mean pressure, mean void fraction, `Σ F_D,z / ε_p` and `Σ (F_D + F_p)_z`.
struct Layers {
    pressure: Vec<f64>,
    void_fraction: Vec<f64>,
    drag_over_voidage: Vec<f64>,
    hydro: Vec<f64>,
    drag: f64,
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
        drag: 0.0,
    };
    for p in sim.snapshot() {
        let cell = grid.nearest_cell(p.pose.position);
        let k = cell / per_layer;
        out.drag_over_voidage[k] += p.hydro.drag.z / gas.void_fraction[cell];
        out.hydro[k] += p.hydro.drag.z + p.hydro.pressure.z;
        out.drag += p.hydro.drag.z;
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

    // Each case: the superficial velocity and the gas keys beyond the defaults.
    let complete = ", boundary_half_cells: Balanced, convection_form: Conservative";
    let cases = [0.2, 0.5, 1.0, 1.25, 1.5].map(|v| (v, "")).into_iter().chain([
        (1.0, ", interpolation: Trilinear"),
        (1.0, ", viscous_stress: Deviatoric"),
        (0.5, complete),
        (1.5, complete),
    ]);
    for (velocity, keys) in cases {
        // The trilinear reading spreads each particle's reaction over the layers around it, so
        // the layer-by-layer check (1) and Ergun (3) are for the centre cell; the budget (2) must
        // close with either.
        let centre_cell = !keys.contains("Trilinear");
        let balanced = keys.contains("Balanced");
        let text = gas_scenario(velocity, keys);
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
        let (extrapolated, extrapolation) = distributor_pressure(gas);
        let inlet = if balanced { pressure_drop(gas, &settings) } else { extrapolated };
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
            "U = {velocity} m/s{keys}: A p_in = {:.5} N, budget {budget:.5} N, residual {residual:.2e} N (bound {bound:.2e} N, wall shear {shear:.2e} N)",
            AREA * inlet
        );
        assert!(
            residual.abs() <= bound,
            "U = {velocity}: momentum budget off by {residual} N (bound {bound} N)"
        );
        // 2b. Complete: with every boundary half cell balanced and the convection conservative
        //     the discrete budget has no term left to estimate. The gas's momentum flux is that
        //     of each column, the solids' pressure force that of the cells' solid volume, and the
        //     wall shear enters the budget instead of its bound.
        if balanced {
            let cell_volume = gas.grid.cell_volume();
            let on_solids: f64 = (0..gas.grid.cell_count())
                .map(|c| -(1.0 - gas.void_fraction[c]) * cell_volume * boundary_half_cells::pressure_gradient(gas, &settings, c).z)
                .sum();
            let complete = RHO * G * (AREA * HEIGHT - solid) + l.drag + on_solids + momentum_outflow(gas, RHO) + momentum_rate + shear;
            let residual = AREA * inlet - complete;
            eprintln!(
                "U = {velocity} m/s, complete budget: residual {residual:.2e} N; pressure force on the particles {:.5} N, on the cells' solids {on_solids:.5} N",
                l.hydro.iter().sum::<f64>() - l.drag
            );
            assert!(
                residual.abs() <= 0.5 * shear,
                "U = {velocity}: complete budget off by {residual} N (wall shear {shear} N)"
            );
        }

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
