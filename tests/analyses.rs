//! The analyses of SPEC §7 on synthetic samples whose answers are known by hand:
//!
//! - occupancy counts, `v_z` profiles and the angular-momentum map match hand counts and means;
//! - a lattice of rods along x is x-aligned in every cell it fills and puts all of `f_p` at
//!   `u_z = 0`; isotropic axes give a flat `f_p` within 4σ of the per-bin sampling error and the
//!   random class;
//! - the bubbling period of a noisy sinusoidal pressure drop is found within the transform's
//!   resolution `1/T`, and too short a window gives no period;
//! - the results do not depend on the order in which samples are added;
//! - the figures are PNGs of the stated size with the expected colours, and the study's findings
//!   hold, do not hold or are not tested as the numbers say.

use glam::{DVec3, Vec3};
use spheroflow::analysis::angular_momentum_map::AngularMomentumMap;
use spheroflow::analysis::grid::AnalysisGrid;
use spheroflow::analysis::occupancy::Occupancy;
use spheroflow::analysis::orientation::{BIN_WIDTH, BINS, OrientationDistribution};
use spheroflow::analysis::orientation_map::{OrientationClass, OrientationMap};
use spheroflow::analysis::run_analysis::{AnalysisOptions, RunAnalysis};
use spheroflow::analysis::study_analysis::{StudyAnalysis, Verdict};
use spheroflow::analysis::time_series::{TimeSeries, bed_height, dominant_period};
use spheroflow::analysis::velocity_profile::VelocityProfiles;
use spheroflow::analysis::{angular_momentum_map, orientation_map};
use spheroflow::output::plot::{HEIGHT, WIDTH};
use spheroflow::output::sample::{ParticleSample, Sample};
use std::f64::consts::TAU;

mod png_check;
use png_check::decode_png;

/// A deterministic pseudo-random generator (SplitMix64), uniform on [0, 1).
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// An isotropic unit vector: u_z uniform on [−1, 1] and the azimuth uniform (Archimedes).
    fn axis(&mut self) -> Vec3 {
        let z = 2.0 * self.next() - 1.0;
        let phi = TAU * self.next();
        let r = (1.0 - z * z).sqrt();
        Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
    }
}

/// A particle at `position` with axis `axis`, at rest.
fn particle(position: Vec3, axis: Vec3) -> ParticleSample {
    ParticleSample {
        position,
        axis,
        velocity: Vec3::ZERO,
        angular_momentum: Vec3::ZERO,
    }
}

/// A sample at `time` of `particles`, without gas.
fn sample(time: f64, particles: Vec<ParticleSample>) -> Sample {
    Sample {
        time,
        pressure_drop: None,
        particles,
    }
}

/// The box 3 × 3 × 4 cells of 0.1 m.
fn small_grid() -> AnalysisGrid {
    AnalysisGrid::new(DVec3::new(0.3, 0.3, 0.4), 0.1).unwrap()
}

/// One rod at the centre of every cell of `grid` below the layer `layers`, along `axis`.
fn lattice(grid: AnalysisGrid, layers: usize, axis: Vec3) -> Vec<ParticleSample> {
    let mut out = Vec::new();
    for k in 0..layers {
        for j in 0..grid.dims[1] {
            for i in 0..grid.dims[0] {
                let c = Vec3::new(grid.centre(i) as f32, grid.centre(j) as f32, grid.centre(k) as f32);
                out.push(particle(c, axis));
            }
        }
    }
    out
}

/// Occupancy: 2 samples; the first has 9 centres in layer 0 and 3 in layer 2, the second 4 in
/// layer 0 and one outside the box; so ⟨n_p⟩ = 13 / (2·9), 0, 3 / 18, 0.
#[test]
fn occupancy_matches_a_hand_count() {
    let grid = small_grid();
    let mut occupancy = Occupancy::new(grid);
    let mut first = lattice(grid, 1, Vec3::X);
    first.extend((0..3).map(|i| particle(Vec3::new(0.05 + 0.1 * i as f32, 0.15, 0.25), Vec3::Z)));
    let mut second: Vec<_> = (0..4)
        .map(|i| particle(Vec3::new(0.01 + 0.07 * i as f32, 0.29, 0.0), Vec3::Z))
        .collect();
    second.push(particle(Vec3::new(0.1, 0.1, 0.5), Vec3::Z));
    occupancy.add(&sample(0.0, first));
    occupancy.add(&sample(0.1, second));
    let layers = occupancy.layers();
    let means: Vec<f64> = layers.iter().map(|l| l.mean_per_cell).collect();
    assert_eq!(means, vec![13.0 / 18.0, 0.0, 3.0 / 18.0, 0.0]);
    assert!((layers[2].z - 0.25).abs() < 1e-12);
    assert!(occupancy.csv().starts_with("layer,z_m,mean_particles_per_cell\n0,0.05,"));
}

/// `v_z` profiles (Eq. 19): in the middle y row (1 of 3) and the layer of z = 0.15 m, cell i = 0
/// has v_z = 1 and 3 (mean 2), i = 1 has −1 in one sample and −2, −3 in the other (number
/// weighted: −2), i = 2 none (NaN); particles in other rows or layers do not count; a height
/// above the box is left out with a note; heights off the cell centres give their cell's centre.
#[test]
fn velocity_profile_of_known_velocities() {
    let grid = small_grid();
    let mut profiles = VelocityProfiles::new(grid, &[0.12, 0.9], None);
    assert_eq!(profiles.row(), 1);
    assert_eq!(profiles.notes().len(), 1, "{:?}", profiles.notes());
    assert!(profiles.notes()[0].contains("z = 0.9 m is outside the box"));
    let moving = |x: f32, y: f32, z: f32, vz: f32| ParticleSample {
        velocity: Vec3::new(5.0, 5.0, vz),
        ..particle(Vec3::new(x, y, z), Vec3::Z)
    };
    profiles.add(&sample(
        0.0,
        vec![
            moving(0.05, 0.15, 0.15, 1.0),
            moving(0.15, 0.15, 0.15, -1.0),
            moving(0.05, 0.05, 0.15, 100.0),
        ],
    ));
    profiles.add(&sample(
        0.1,
        vec![
            moving(0.02, 0.12, 0.18, 3.0),
            moving(0.15, 0.15, 0.15, -2.0),
            moving(0.19, 0.19, 0.11, -3.0),
            moving(0.15, 0.15, 0.35, 100.0),
        ],
    ));
    let profile = &profiles.profiles()[0];
    assert!((profile.z - 0.15).abs() < 1e-12 && profile.requested_z == 0.12);
    assert_eq!(profile.counts, vec![2, 3, 0]);
    assert!((profile.mean_vz[0] - 2.0).abs() < 1e-12 && (profile.mean_vz[1] + 2.0).abs() < 1e-12);
    assert!(profile.mean_vz[2].is_nan());
    assert!(profiles.csv().lines().nth(3).unwrap().ends_with(",,0"), "{}", profiles.csv());
}

/// A lattice of rods along x: every filled cell is x-aligned, S = diag(1, 0, 0), empty cells
/// stay empty; f_p is 10 in the two bins meeting at u_z = 0 (half each, a unit integral) and 0
/// elsewhere.
#[test]
fn rods_along_x() {
    let grid = small_grid();
    let mut map = OrientationMap::new(grid, None);
    let mut distribution = OrientationDistribution::new();
    for t in 0..3 {
        let s = sample(f64::from(t), lattice(grid, 2, Vec3::X));
        map.add(&s);
        distribution.add(&s);
    }
    for (c, cell) in map.cells().iter().enumerate() {
        if c < 2 * grid.dims[0] {
            assert_eq!(cell.class, OrientationClass::X, "cell {c}");
            assert_eq!(cell.count, 3);
            assert_eq!(cell.tensor, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        } else {
            assert_eq!(cell.class, OrientationClass::Empty, "cell {c}");
        }
    }
    let f = distribution.density();
    for (b, &fb) in f.iter().enumerate() {
        let expected = if b == BINS / 2 - 1 || b == BINS / 2 { 10.0 } else { 0.0 };
        assert_eq!(fb, expected, "bin {b}");
    }
    assert!((f.iter().sum::<f64>() * BIN_WIDTH - 1.0).abs() < 1e-12);
    assert_eq!((distribution.fraction_along(), distribution.fraction_across()), (0.0, 1.0));
}

/// Isotropic axes, 200 000 particle-samples: u_z is uniform on [−1, 1], so f_p = ½ in every
/// bin. The mirrored bin counts (c_b + c_{39−b}) / 2 of a multinomial with p = 1/40 have the
/// variance 2Np(1 − 2p) / 4, so f_p(b) = (c_b + c_{39−b}) / (2Nh) has the standard deviation
/// σ = √(2Np(1 − 2p)) / (2Nh) = 0.0049; every bin is within 4σ of ½. Every cell of the map,
/// with about 2 800 visits, is random: the diagonal entries of S have the standard deviation
/// √(4/45 / n) ≈ 0.006 each about ⅓, far inside the 0.1 bound.
#[test]
fn isotropic_axes() {
    let grid = small_grid();
    let mut random = Random(7);
    let mut map = OrientationMap::new(grid, None);
    let mut distribution = OrientationDistribution::new();
    let samples = 500;
    for t in 0..samples {
        let mut particles = lattice(grid, grid.dims[2], Vec3::Z);
        for _ in 0..11 {
            particles.extend(lattice(grid, grid.dims[2], Vec3::Z));
        }
        particles.truncate(400);
        particles.iter_mut().for_each(|p| p.axis = random.axis());
        let s = sample(f64::from(t), particles);
        map.add(&s);
        distribution.add(&s);
    }
    let n = distribution.particles() as f64;
    assert_eq!(n, 200_000.0);
    let p = 1.0 / BINS as f64;
    let sigma = (2.0 * n * p * (1.0 - 2.0 * p)).sqrt() / (2.0 * n * BIN_WIDTH);
    for (b, f) in distribution.density().iter().enumerate() {
        assert!((f - 0.5).abs() < 4.0 * sigma, "bin {b}: f_p = {f}, σ = {sigma}");
    }
    let cells = map.cells();
    assert!(cells.iter().filter(|c| c.count > 0).count() == 12);
    for cell in cells.iter().filter(|c| c.count > 0) {
        assert_eq!(cell.class, OrientationClass::Random, "{cell:?}");
    }
}

/// The classes of a diagonal: within 0.1 pairwise random, else the largest axis.
#[test]
fn classes_of_a_diagonal() {
    assert_eq!(OrientationClass::of_diagonal([0.3, 0.35, 0.35]), OrientationClass::Random);
    assert_eq!(OrientationClass::of_diagonal([0.25, 0.3, 0.45]), OrientationClass::Z);
    assert_eq!(OrientationClass::of_diagonal([0.5, 0.2, 0.3]), OrientationClass::X);
    assert_eq!(OrientationClass::of_diagonal([0.2, 0.5, 0.3]), OrientationClass::Y);
}

/// Angular momentum map: a column (i, k) gathers every y row; |L| of (3, 4, 0) is 5 and of
/// (0, 0, 1) is 1, so the mean over the three visits of cell (0, 0) is (5 + 1 + 5) / 3; cells no
/// particle visited have none.
#[test]
fn angular_momentum_means_over_visits() {
    let grid = small_grid();
    let mut map = AngularMomentumMap::new(grid);
    let spinning = |y: f32, l: Vec3| ParticleSample {
        angular_momentum: l,
        ..particle(Vec3::new(0.05, y, 0.05), Vec3::Z)
    };
    map.add(&sample(
        0.0,
        vec![spinning(0.05, Vec3::new(3.0, 4.0, 0.0)), spinning(0.25, Vec3::Z)],
    ));
    map.add(&sample(0.1, vec![spinning(0.15, Vec3::new(0.0, -4.0, 3.0))]));
    let means = map.means();
    assert!((means[0].unwrap() - 11.0 / 3.0).abs() < 1e-6);
    assert!(means[1..].iter().all(Option::is_none));
    assert_eq!(map.counts()[0], 3);
    assert!((map.overall_mean() - 11.0 / 3.0).abs() < 1e-6);
}

/// Bed height: the 99th percentile (nearest rank) of 100 centres at 0.01, 0.02, …, 1.00 m is the
/// 99th, 0.99 m; of one centre, that centre; of none, none.
#[test]
fn bed_height_is_the_99th_percentile() {
    let at = |z: f32| particle(Vec3::new(0.1, 0.1, z), Vec3::Z);
    let mut particles: Vec<_> = (1..=100).map(|k| at(k as f32 / 100.0)).collect();
    particles.reverse();
    assert!((bed_height(&sample(0.0, particles)).unwrap() - 0.99).abs() < 1e-6);
    assert_eq!(bed_height(&sample(0.0, vec![at(0.3)])), Some(f64::from(0.3f32)));
    assert_eq!(bed_height(&sample(0.0, Vec::new())), None);
}

/// Bubbling period: Δp = 1000 + 50 sin(2π · 0.8 t) + uniform noise of ±40 Pa, sampled every
/// 0.01 s for 13 s: the dominant frequency is found within the resolution 1/T = 1/13 Hz of
/// 0.8 Hz (period 1.25 s). A window of 0.5 s holds less than one period: no period, with the
/// reason; a constant signal and three samples give none either.
#[test]
fn bubbling_period_of_a_noisy_sinusoid() {
    let mut random = Random(3);
    let signal: Vec<(f64, f64)> = (0..1300)
        .map(|n| {
            let t = 5.0 + n as f64 * 0.01;
            (t, 1000.0 + 50.0 * (TAU * 0.8 * t).sin() + 80.0 * (random.next() - 0.5))
        })
        .collect();
    let bubbling = dominant_period(&signal).unwrap();
    assert!((bubbling.window - 13.0).abs() < 1e-9, "{bubbling:?}");
    assert!((bubbling.frequency - 0.8).abs() <= bubbling.resolution, "{bubbling:?}");
    assert!((bubbling.period - 1.25).abs() < 0.15, "{bubbling:?}");
    let short = dominant_period(&signal[..50]).unwrap_err();
    assert!(short.contains("two are needed"), "{short}");
    let flat: Vec<(f64, f64)> = signal.iter().map(|s| (s.0, 1000.0)).collect();
    assert!(dominant_period(&flat).unwrap_err().contains("does not fluctuate"));
    assert!(dominant_period(&signal[..3]).unwrap_err().contains("at least 4"));
    let mut series = TimeSeries::new();
    for &(time, dp) in signal.iter().rev() {
        series.add(&Sample {
            time,
            pressure_drop: Some(dp),
            particles: Vec::new(),
        });
    }
    assert_eq!(series.bubbling(), Ok(bubbling));
    assert!((series.mean_pressure_drop() - 1000.0).abs() < 2.0);
}

/// Bed cycle: a bed whose height h = 0.40 + 0.08 sin(2π · 0.5 t) + noise of ±0.03 m rises and
/// falls every 2 s, while its pressure drop peaks at the third harmonic, 1.5 Hz, twice as
/// strong as the fundamental (as when every bubble that erupts moves Δp). Sampled every 0.02 s
/// for 12 s: the bed cycle is found within the resolution 1/T = 1/12 Hz of 0.5 Hz (period 2 s,
/// to within `P² / T` = 0.33 s), and the bubbling period at 1.5 Hz, from the same samples. The bed
/// height is the 99th percentile of the centres, so each sample holds one rod at height h.
#[test]
fn bed_cycle_is_the_period_of_the_bed_height() {
    let mut random = Random(5);
    let mut series = TimeSeries::new();
    for n in 0..600 {
        let t = 2.0 + n as f64 * 0.02;
        let height = 0.40 + 0.08 * (TAU * 0.5 * t).sin() + 0.06 * (random.next() - 0.5);
        let dp = 1400.0 + 100.0 * (TAU * 0.5 * t).sin() + 200.0 * (TAU * 1.5 * t).sin();
        series.add(&Sample {
            time: t,
            pressure_drop: Some(dp),
            particles: vec![particle(Vec3::new(0.05, 0.05, height as f32), Vec3::Z)],
        });
    }
    let cycle = series.bed_cycle().unwrap();
    assert!((cycle.window - 12.0).abs() < 1e-9, "{cycle:?}");
    assert!((cycle.frequency - 0.5).abs() <= cycle.resolution, "{cycle:?}");
    assert!(
        (cycle.period - 2.0).abs() <= cycle.period * cycle.period * cycle.resolution,
        "{cycle:?}"
    );
    let bubbling = series.bubbling().unwrap();
    assert!((bubbling.frequency - 1.5).abs() <= bubbling.resolution, "{bubbling:?}");
    let mut empty = TimeSeries::new();
    empty.add(&sample(0.0, Vec::new()));
    assert!(empty.bed_cycle().unwrap_err().contains("at least 4"));
}

/// A bed of `n` rods at pseudo-random places, axes, velocities and spins, at `time`, with a
/// pressure drop.
fn random_sample(random: &mut Random, time: f64, n: usize, size: DVec3) -> Sample {
    let mut v = |scale: f64| (2.0 * random.next() - 1.0) * scale;
    let particles = (0..n)
        .map(|_| ParticleSample {
            position: Vec3::new(
                (random_unit(v(1.0)) * size.x) as f32,
                (random_unit(v(1.0)) * size.y) as f32,
                (random_unit(v(1.0)).powi(2) * size.z * 0.5) as f32,
            ),
            axis: Vec3::new(v(1.0) as f32, v(1.0) as f32, v(1.0) as f32).normalize_or(Vec3::Z),
            velocity: Vec3::new(v(0.5) as f32, v(0.5) as f32, v(1.0) as f32),
            angular_momentum: Vec3::new(v(1e-8) as f32, v(1e-8) as f32, v(1e-8) as f32),
        })
        .collect();
    Sample {
        time,
        pressure_drop: Some(900.0 + 100.0 * (TAU * time).sin()),
        particles,
    }
}

/// `x ∈ [−1, 1]` mapped to `[0, 1]`.
fn random_unit(x: f64) -> f64 {
    0.5 * (x + 1.0)
}

/// The paper's reactor cut to 0.045 m in y (3 cells), as the laptop scenarios.
fn laptop_grid() -> AnalysisGrid {
    AnalysisGrid::new(DVec3::new(0.15, 0.045, 0.99), 0.015).unwrap()
}

/// Streaming equals batch: 40 samples added in order, reversed and interleaved give the same
/// counts exactly and the same means to round-off.
#[test]
fn order_of_samples_does_not_matter() {
    let grid = laptop_grid();
    let mut random = Random(11);
    let samples: Vec<Sample> = (0..40)
        .map(|t| random_sample(&mut random, 0.05 * t as f64, 300, DVec3::new(0.15, 0.045, 0.99)))
        .collect();
    let run = |order: &mut dyn Iterator<Item = &Sample>| {
        let mut a = RunAnalysis::new(grid, &AnalysisOptions::default());
        order.for_each(|s| a.add(s));
        a
    };
    let forward = run(&mut samples.iter());
    let backward = run(&mut samples.iter().rev());
    let mixed = run(&mut samples.iter().step_by(2).chain(samples.iter().skip(1).step_by(2)));
    for other in [&backward, &mixed] {
        assert_eq!(forward.occupancy(), other.occupancy());
        assert_eq!(forward.orientation(), other.orientation());
        assert_eq!(forward.time_series().states(), other.time_series().states());
        let close = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-12 * a.abs().max(1e-300);
        for (p, q) in forward.profiles().profiles().iter().zip(other.profiles().profiles()) {
            assert_eq!(p.counts, q.counts);
            assert!(p.mean_vz.iter().zip(&q.mean_vz).all(|(&a, &b)| close(a, b)));
        }
        for (p, q) in forward.orientation_map().cells().iter().zip(other.orientation_map().cells()) {
            assert_eq!((p.count, p.class), (q.count, q.class));
            assert!(p.tensor.iter().zip(q.tensor).all(|(&a, b)| close(a, b)));
        }
        let (m, n) = (forward.angular_momentum_map().means(), other.angular_momentum_map().means());
        assert!(m.iter().zip(&n).all(|(a, b)| close(a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN))));
        let (s, t) = (forward.summary(), other.summary());
        assert_eq!(s.bubbling, t.bubbling);
        assert!(close(s.mid_bed_speed, t.mid_bed_speed) && close(s.mean_angular_momentum, t.mean_angular_momentum));
    }
}

/// How many pixels of `rgb` (8-bit RGB) have the colour `colour`.
fn pixels_of(rgb: &[u8], colour: [u8; 3]) -> usize {
    rgb.chunks_exact(3).filter(|p| *p == colour).count()
}

/// Whether a picture is more than a blank: more than 50 distinct colours.
fn colours(rgb: &[u8]) -> usize {
    rgb.chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect::<std::collections::HashSet<_>>()
        .len()
}

/// The files a run writes: every CSV with its header, every PNG decoding as 8-bit RGB of the
/// figure's size and not blank; the orientation map of rods along x shows the x-aligned blue,
/// the angular-momentum map the scale's colours; nothing temporary is left.
#[test]
fn run_files_and_figures() {
    let grid = laptop_grid();
    let mut random = Random(5);
    let mut analysis = RunAnalysis::new(grid, &AnalysisOptions::default());
    for t in 0..30 {
        let mut s = random_sample(&mut random, 0.1 * t as f64, 400, DVec3::new(0.15, 0.045, 0.99));
        s.particles.iter_mut().for_each(|p| p.axis = Vec3::X);
        analysis.add(&s);
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("analysis");
    let files = analysis.write(&out, "Drag").unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let expected = [
        "occupancy.csv",
        "velocity_profiles.csv",
        "orientation_distribution.csv",
        "orientation_map.csv",
        "angular_momentum_map.csv",
        "time_series.csv",
        "summary.csv",
        "summary.md",
        "occupancy.png",
        "velocity_profiles.png",
        "orientation_distribution.png",
        "bed_height.png",
        "pressure_drop.png",
        "orientation_map.png",
        "angular_momentum_map.png",
    ];
    assert_eq!(names, expected);
    let mut listed: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    listed.sort();
    let mut sorted = expected.map(String::from).to_vec();
    sorted.sort();
    assert_eq!(listed, sorted, "nothing else, no temporary");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.starts_with("case,samples,mean_bed_height_m,"), "{summary}");
    assert!(summary.lines().nth(1).unwrap().starts_with("Drag,30,"), "{summary}");
    let map_width = orientation_map::figure(&[("Drag", analysis.orientation_map())], "").width();
    assert_eq!(
        map_width,
        angular_momentum_map::figure(&[("Drag", analysis.angular_momentum_map())], "").width()
    );
    for file in files.iter().filter(|f| f.extension().is_some_and(|e| e == "png")) {
        let (info, rgb) = decode_png(file);
        let map = file.file_name().unwrap().to_string_lossy().contains("map");
        let width = if map { map_width } else { WIDTH };
        assert_eq!((info.width, info.height), (width, HEIGHT), "{}", file.display());
        assert_eq!((info.color_type, info.bit_depth), (png::ColorType::Rgb, png::BitDepth::Eight));
        assert!(colours(&rgb) > 50, "{}: {} colours", file.display(), colours(&rgb));
    }
    let (_, orientation) = decode_png(&out.join("orientation_map.png"));
    assert!(pixels_of(&orientation, [0, 80, 220]) > 2000, "x-aligned blue");
    assert!(
        pixels_of(&orientation, [220, 30, 30]) <= 24 * 24,
        "z-aligned red only in the legend's swatch"
    );
    let (_, spin) = decode_png(&out.join("angular_momentum_map.png"));
    assert!(pixels_of(&spin, [253, 231, 37]) > 50, "the top of the scale");
}

/// A case whose rods all lie along `axis` at mid-bed |v_z| = `speed` and |I ω| = `spin`, 20
/// samples of a 300-rod bed 0.3 m high.
fn case(axis: Vec3, speed: f32, spin: f32) -> RunAnalysis {
    let mut analysis = RunAnalysis::new(laptop_grid(), &AnalysisOptions::default());
    for t in 0..20 {
        let particles = (0..300)
            .map(|k| ParticleSample {
                position: Vec3::new(0.075, 0.02, 0.001 * k as f32),
                axis,
                velocity: Vec3::new(0.0, 0.0, if k % 2 == 0 { speed } else { -speed }),
                angular_momentum: Vec3::new(spin, 0.0, 0.0),
            })
            .collect();
        analysis.add(&Sample {
            time: f64::from(t) * 0.1,
            pressure_drop: Some(1000.0),
            particles,
        });
    }
    analysis
}

/// The findings from designed cases: Zastawny lift faster and spinning more than Drag, Sanjeevi
/// lift slower (its finding does not hold), torque across the flow and spinning less, and the
/// All_ cases missing (not tested, naming them). The study's files are written, its map panels
/// side by side.
#[test]
fn study_findings_and_files() {
    let cases = vec![
        ("Drag".to_string(), case(Vec3::Z, 0.1, 2.0)),
        ("L_Zast".to_string(), case(Vec3::Z, 0.3, 3.0)),
        ("L_Sanj".to_string(), case(Vec3::Z, 0.05, 3.0)),
        ("T_Zast".to_string(), case(Vec3::X, 0.12, 1.0)),
        ("T_Sanj".to_string(), case(Vec3::Y, 0.1, 1.0)),
    ];
    let study = StudyAnalysis::new(cases.clone()).unwrap();
    let findings = study.findings();
    let verdict = |start: &str| findings.iter().find(|f| f.claim.starts_with(start)).unwrap().verdict.clone();
    assert_eq!(verdict("Zastawny lift raises v_z"), Verdict::Holds);
    assert_eq!(verdict("Sanjeevi lift raises v_z"), Verdict::DoesNotHold);
    assert_eq!(verdict("Zastawny lift raises it more"), Verdict::Holds);
    assert_eq!(verdict("Zastawny torque leaves v_z"), Verdict::Holds);
    assert_eq!(verdict("Sanjeevi torque leaves v_z"), Verdict::Holds);
    assert_eq!(verdict("With drag only"), Verdict::Holds);
    assert_eq!(verdict("Zastawny torque turns"), Verdict::Holds);
    assert_eq!(verdict("Sanjeevi torque turns"), Verdict::Holds);
    assert_eq!(
        verdict("With Zastawny lift and torque"),
        Verdict::NotTested("needs case All_Zast".into())
    );
    assert_eq!(verdict("Zastawny lift raises the angular"), Verdict::Holds);
    assert_eq!(verdict("Zastawny torque damps the angular"), Verdict::Holds);
    assert_eq!(
        verdict("Sanjeevi torque damps it with lift"),
        Verdict::NotTested("needs case All_Sanj".into())
    );
    let line = findings
        .iter()
        .find(|f| f.claim.starts_with("Zastawny lift raises v_z"))
        .unwrap()
        .line();
    assert!(line.contains("L_Zast 0.3000 > Drag 0.1000 m/s: holds"), "{line}");
    let dir = tempfile::tempdir().unwrap();
    let files = study.write(dir.path()).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "summary.csv",
            "summary.md",
            "occupancy.png",
            "orientation_distribution.png",
            "velocity_profile_z_0.0675m.png",
            "velocity_profile_z_0.1875m.png",
            "velocity_profile_z_0.3075m.png",
            "bed_height.png",
            "pressure_drop.png",
            "orientation_maps.png",
            "angular_momentum_maps.png",
        ]
    );
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 6);
    let markdown = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(
        markdown.contains("| T_Sanj | 20 |") && markdown.contains("not tested: needs case All_Zast"),
        "{markdown}"
    );
    let maps = orientation_map::figure(
        &cases.iter().map(|(n, a)| (n.as_str(), a.orientation_map())).collect::<Vec<_>>(),
        "",
    );
    let (info, rgb) = decode_png(&dir.path().join("orientation_maps.png"));
    assert_eq!((info.width, info.height), (maps.width(), HEIGHT));
    assert!(maps.width() > 5 * 150, "five panels side by side: {}", maps.width());
    for colour in [[0, 80, 220], [0, 170, 60], [220, 30, 30]] {
        assert!(pixels_of(&rgb, colour) > 24 * 24, "{colour:?}");
    }
    let mut other = cases.clone();
    other.push(("Drag".to_string(), case(Vec3::Z, 0.1, 2.0)));
    assert!(
        StudyAnalysis::new(other)
            .unwrap_err()
            .to_string()
            .contains("two cases are named Drag")
    );
    let small = RunAnalysis::new(small_grid(), &AnalysisOptions::default());
    let mixed = vec![cases[0].clone(), ("Small".to_string(), small)];
    assert!(StudyAnalysis::new(mixed).unwrap_err().to_string().contains("must share the grid"));
    assert!(StudyAnalysis::new(Vec::new()).is_err());
}

/// The findings against the scatter between blocks, from designed block values whose means and
/// standard errors are worked by hand (s/√n with the n − 1 deviation, n = 4):
/// - Drag's mid-bed speeds 0.10, 0.12, 0.08, 0.10: mean 0.10, error 0.0082;
/// - L_Zast's 0.30, 0.32, 0.28, 0.30: mean 0.30, 0.2 above Drag with a combined error of 0.0115:
///   holds;
/// - L_Sanj's 0.05, 0.20, 0.00, 0.15: mean 0.10, the same as Drag: within the scatter;
/// - the angular momentum is set equal to the speeds: T_Zast's mean 0.02 lies 0.08 ± 0.0115
///   below Drag's, so Zastawny torque damps it (holds);
/// - every block has the shares 0.2 along and 0.1 across, without scatter.
#[test]
fn study_findings_against_block_scatter() {
    use spheroflow::analysis::block_means::BlockSummaries;
    use spheroflow::analysis::run_analysis::RunSummary;
    let blocks = |speeds: [f64; 4]| BlockSummaries {
        blocks: speeds
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let summary = RunSummary {
                    samples: 10,
                    mean_bed_height: 0.2,
                    mean_pressure_drop: 1000.0,
                    mid_bed_speed: v,
                    fraction_along: 0.2,
                    fraction_across: 0.1,
                    mean_angular_momentum: v,
                    bubbling: Err("none".into()),
                    bed_cycle: Err("none".into()),
                };
                (k as f64, k as f64 + 1.0, summary)
            })
            .collect(),
    };
    let cases = vec![
        ("Drag".to_string(), case(Vec3::Z, 0.1, 2.0)),
        ("L_Zast".to_string(), case(Vec3::Z, 0.3, 3.0)),
        ("L_Sanj".to_string(), case(Vec3::Z, 0.05, 3.0)),
        ("T_Zast".to_string(), case(Vec3::X, 0.12, 1.0)),
    ];
    let study = StudyAnalysis::new(cases)
        .unwrap()
        .with_blocks(vec![
            blocks([0.10, 0.12, 0.08, 0.10]),
            blocks([0.30, 0.32, 0.28, 0.30]),
            blocks([0.05, 0.20, 0.00, 0.15]),
            blocks([0.02, 0.04, 0.00, 0.02]),
        ])
        .unwrap();
    let findings = study.findings();
    let find = |start: &str| findings.iter().find(|f| f.claim.starts_with(start)).unwrap();
    let zastawny = find("Zastawny lift raises v_z");
    assert_eq!(zastawny.verdict, Verdict::Holds, "{}", zastawny.line());
    assert!(
        zastawny.comparison.contains("difference 0.2000 ± 0.01155 (4 blocks)"),
        "{}",
        zastawny.line()
    );
    assert_eq!(find("Sanjeevi lift raises v_z").verdict, Verdict::WithinScatter);
    assert_eq!(find("Zastawny torque damps the angular").verdict, Verdict::Holds);
    // Orientation: every block has along 0.2 and across 0.1 with no scatter, so along holds and
    // "turns across" does not.
    assert_eq!(find("With drag only").verdict, Verdict::Holds);
    assert_eq!(find("Zastawny torque turns").verdict, Verdict::DoesNotHold);
    // Equal shares with no scatter: a difference of exactly zero is within it.
    assert_eq!(find("Zastawny torque lowers the share along").verdict, Verdict::WithinScatter);
    let one_block = BlockSummaries {
        blocks: blocks([0.1, 0.1, 0.1, 0.1]).blocks[..1].to_vec(),
    };
    let refused = StudyAnalysis::new(vec![("Drag".to_string(), case(Vec3::Z, 0.1, 2.0))])
        .unwrap()
        .with_blocks(vec![one_block]);
    assert!(refused.is_err(), "one block gives no scatter");
}

/// A run with no sample in its window writes every file (NaN results as empty CSV cells) and
/// says why in its notes; a sample before `from_time` is skipped.
#[test]
fn empty_run_writes_its_files() {
    let options = AnalysisOptions {
        from_time: 1.0,
        ..AnalysisOptions::default()
    };
    let mut analysis = RunAnalysis::new(laptop_grid(), &options);
    analysis.add(&sample(0.5, lattice(laptop_grid(), 2, Vec3::Z)));
    let notes = analysis.notes();
    assert!(notes.iter().any(|n| n.contains("1 samples before t = 1 s")), "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("no samples were analysed")), "{notes:?}");
    let dir = tempfile::tempdir().unwrap();
    let files = analysis.write(dir.path(), "Empty, \"none\"").unwrap();
    assert_eq!(files.len(), 14, "no pressure-drop figure without gas");
    let occupancy = std::fs::read_to_string(dir.path().join("occupancy.csv")).unwrap();
    assert!(occupancy.lines().nth(1).unwrap().ends_with(','), "{occupancy}");
    assert!(analysis.summary().bubbling.is_err());
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    assert!(
        summary.lines().nth(1).unwrap().starts_with("\"Empty, \"\"none\"\"\",0,"),
        "{summary}"
    );
}

/// The grid of a scenario is its gas grid (the CI-sized case: 3 × 3 × 12 cells of 0.015 m); a
/// cell size given overrides it; a run without gas needs one.
#[test]
fn grid_of_a_scenario() {
    let mut scenario = spheroflow::input::parse::read_scenario(std::path::Path::new("scenarios/paper/case_tiny.ron")).unwrap();
    assert_eq!(AnalysisGrid::of_scenario(&scenario, None).unwrap().dims, [3, 3, 12]);
    assert_eq!(AnalysisGrid::of_scenario(&scenario, Some(0.045)).unwrap().dims, [1, 1, 4]);
    scenario.gas = None;
    let refused = AnalysisGrid::of_scenario(&scenario, None).unwrap_err().to_string();
    assert!(refused.contains("needs a cell size"), "{refused}");
    assert_eq!(AnalysisGrid::of_scenario(&scenario, Some(0.015)).unwrap().dims, [3, 3, 12]);
}
