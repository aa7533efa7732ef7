//! Writing the VTK frames of the 30 000-rod bed in each `output.vtk_format`: the time to make a
//! particle frame (`.vtp`) and a gas frame (`.vti`) in memory, and their sizes (printed). The bed
//! is the benchmark bed's insertion (`scenarios/bench/settle_rods_30k.ron`) in the paper's gas
//! after 200 DEM steps, so positions, axes, velocities and forces are the full-entropy doubles of
//! a running bed.
//! Run: cargo bench --bench vtk_write

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use spheroflow::input::parse::parse_scenario;
use spheroflow::input::validate::validate;
use spheroflow::output::vtk::{gas_vti, particles_vtp};
use spheroflow::output::vtk_encoding::VtkEncoding;
use spheroflow::run::simulation::Simulation;
use spheroflow_systems::gas_fields::GasFields;
use std::path::Path;

fn frames(c: &mut Criterion) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/bench/settle_rods_30k.ron");
    let text = std::fs::read_to_string(&file).unwrap().replace(
        "    output: OutputSpec(log_interval: 0.01),",
        "    output: OutputSpec(log_interval: 0.01),\n    gas: Some(GasSpec(cell_size: 0.015, inflow_velocity: 2.89)),",
    );
    let plan = validate(parse_scenario(&text, &file).unwrap(), &file).unwrap();
    let mut sim = Simulation::new(plan, 2).unwrap();
    sim.steps(200);
    let particles = sim.snapshot();
    let gas = sim.world().resource::<GasFields>().clone();
    let mut group = c.benchmark_group("vtk frames of the 30 000-rod bed");
    group.sample_size(10);
    group.throughput(Throughput::Elements(particles.len() as u64));
    for encoding in [VtkEncoding::Ascii, VtkEncoding::Raw, VtkEncoding::Compressed] {
        eprintln!(
            "{encoding:?}: particles.vtp {} bytes, gas.vti {} bytes",
            particles_vtp(&particles, encoding).len(),
            gas_vti(&gas, encoding).len()
        );
        group.bench_function(format!("particles .vtp, {encoding:?}"), |b| {
            b.iter(|| particles_vtp(&particles, encoding))
        });
        group.bench_function(format!("gas .vti, {encoding:?}"), |b| b.iter(|| gas_vti(&gas, encoding)));
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
