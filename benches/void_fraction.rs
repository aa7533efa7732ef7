//! The void-fraction mapping of one coupling step on one thread: 30 000 paper rods (L = 12 mm,
//! 2R = 3 mm, 100 satellite points each) at random centres and orientations in the lower 0.45 m
//! of the paper's 10 × 10 × 66 grid of 0.015 m cells, mapped by
//! [`SolidVolumeMapper::map_bed`]. Most rods cross a cell face (83 % of random paper rods do), so
//! this times the satellite points' placement and counting. Throughput is in particles mapped.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spheroflow_systems::components::Pose;
use spheroflow_systems::fluid_grid::FluidGrid;
use spheroflow_systems::shape::Shape;
use spheroflow_systems::void_fraction::{SolidVolumeMapper, VoidFractionMethod};
use std::time::Duration;

fn void_fraction(c: &mut Criterion) {
    let grid = FluidGrid {
        origin: DVec3::ZERO,
        spacing: DVec3::splat(0.015),
        dims: [10, 10, 66],
    };
    let shape = Shape::from_length_and_diameter(0.012, 0.003);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let count = 30_000;
    let poses: Vec<Pose> = (0..count)
        .map(|_| {
            let position = DVec3::new(rng.random::<f64>() * 0.15, rng.random::<f64>() * 0.15, rng.random::<f64>() * 0.45);
            let axis = DVec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5).normalize();
            Pose {
                position,
                orientation: DQuat::from_rotation_arc(DVec3::Z, axis),
            }
        })
        .collect();
    let shapes = vec![shape; count];
    let mut mapper = SolidVolumeMapper::new(VoidFractionMethod::default());
    let mut solid = Vec::new();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool");
    let mut group = c.benchmark_group("void fraction");
    group.sample_size(20).measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(count as u64));
    group.bench_function("30000 paper rods, 100 satellite points, 1 thread", |b| {
        b.iter(|| pool.install(|| mapper.map_bed(&grid, &poses, &shapes, &mut solid)))
    });
    group.finish();
}

criterion_group!(benches, void_fraction);
criterion_main!(benches);
