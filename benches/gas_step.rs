//! Cost of one gas step (predictor, pressure solve to 1e-8, correction; laminar, and with the
//! k–ε step the default model adds) alone, without particles,
//! on the paper's grid (10 × 10 × 66 cells of 0.015 m) and on a box ten times wider
//! (100 × 100 × 66), to show how it grows with the number of cells. The cells hold a bed: in the
//! lower third ε = 0.45 and the semi-implicit drag coefficient β = 2e4 kg/(m³ s) (the paper
//! bed's order of magnitude at 2.89 m/s), above it empty gas. The whole coupled step with 30 000
//! particles is `spheroflow bench scenarios/bench/fluidised_rods_30k.ron` (see BENCHMARKS.md).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::gas_fields::GasFields;
use spheroflow_systems::gas_settings::{GasNumerics, GasSettings};
use spheroflow_systems::k_epsilon::{KEpsilonConstants, KEpsilonSettings, Production};
use spheroflow_systems::turbulence::advance_turbulence;
use spheroflow_systems::turbulence_fields::TurbulenceFields;
use spheroflow_systems::vans::advance_gas;
use std::time::Duration;

/// The paper's k–ε model: SPEC constants, 5 % inflow intensity, length scale 0.07 × 0.15 m.
fn k_epsilon() -> KEpsilonSettings {
    KEpsilonSettings {
        constants: KEpsilonConstants::default(),
        inflow_intensity: 0.05,
        inflow_length_scale: 0.07 * 0.15,
        production: Production::Shear,
    }
}

/// One gas step, with the k–ε step when the fields carry turbulence.
fn step(fields: &mut GasFields, settings: &GasSettings) {
    advance_gas(fields, settings);
    if fields.turbulence.is_some() {
        advance_turbulence(fields, settings, &k_epsilon());
    }
}

fn bed(nx: usize, ny: usize, nz: usize, turbulent: bool) -> (GasFields, GasSettings) {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(0.015),
        dims: [nx, ny, nz],
    };
    let settings = GasSettings {
        density: 1.2,
        viscosity: 1.8e-5,
        inflow_velocity: 2.89,
        time_step: 1e-4,
        pressure_tolerance: 1e-8,
        pressure_max_iterations: 10_000,
        gravity: DVec3::new(0.0, 0.0, -9.81),
        numerics: GasNumerics::default(),
    };
    let mut fields = GasFields::new(grid, settings.inflow_velocity);
    for cell in 0..grid.cell_count() {
        if grid.coords(cell)[2] < nz / 3 {
            fields.void_fraction[cell] = 0.45;
            fields.exchange.beta[cell] = 2e4;
        }
    }
    fields.void_fraction_old.clone_from(&fields.void_fraction);
    if turbulent {
        fields.turbulence = Some(TurbulenceFields::inflow(&grid, &settings, &k_epsilon()));
    }
    // Reach the bed's flow before timing, so each timed step starts from a developed state.
    for _ in 0..20 {
        step(&mut fields, &settings);
    }
    (fields, settings)
}

fn gas_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("gas step");
    group.sample_size(10).measurement_time(Duration::from_secs(20));
    for (nx, ny, nz) in [(10, 10, 66), (100, 100, 66)] {
        for turbulent in [false, true] {
            let (mut fields, settings) = bed(nx, ny, nz, turbulent);
            let model = if turbulent { "k-epsilon" } else { "laminar" };
            group.throughput(Throughput::Elements((nx * ny * nz) as u64));
            group.bench_function(format!("{nx}x{ny}x{nz} cells, {model}"), |b| {
                b.iter(|| step(&mut fields, &settings))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, gas_step);
criterion_main!(benches);
