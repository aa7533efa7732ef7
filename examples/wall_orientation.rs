//! The orientation distribution of a run's rods split by where they are: near a side wall or the
//! distributor, or in the interior (issue 15, finding 10).
//!
//! A rod is near a wall when its centre lies closer than `d` to one of the four side walls or
//! the floor, `min(x, W − x, y, D − y, z) < d`, with `d` half the rod's length by default (a rod
//! that close can lean on the wall). Each group's `f_p(u_z)` is made by the analysis itself
//! ([`OrientationDistribution`], Eq. 20: 40 bins of 0.05, each rod half at `u_z` and half at
//! `−u_z`), so the two are what `analyze` would give for those rods alone. The program prints, for
//! each group, its share of the particle-samples, `f_p` in the end bin (`|u_z| ≥ 0.95`, along the
//! flow) and in the bins at 0 (`|u_z| < 0.05`, across it), the largest bin and the shares with
//! `|u_z| > 0.9` and `< 0.1`.
//!
//! ```sh
//! cargo run --release --example wall_orientation -- RUN_DIR [--from T0] [--near D] [--csv FILE]
//! ```
//!
//! With `--csv` it writes `bin,u_z_low,u_z_high,f_p_near_walls,f_p_interior`.

use anyhow::{Context, Result, bail};
use spheroflow::analysis::orientation::{BINS, OrientationDistribution};
use spheroflow::input::parse::read_scenario;
use spheroflow::input::scenario::ShapeSpec;
use spheroflow::output::sample::{ParticleSample, Sample};
use spheroflow::output::sample_file::SampleReader;
use std::path::PathBuf;

/// Distance (m) of a centre `p` from the nearest side wall of a box `width × depth`, or from its
/// floor.
fn distance_to_walls(p: &ParticleSample, width: f64, depth: f64) -> f64 {
    let (x, y, z) = (f64::from(p.position.x), f64::from(p.position.y), f64::from(p.position.z));
    x.min(width - x).min(y).min(depth - y).min(z)
}

/// The two distributions, near the walls and in the interior, of the rods of `samples`.
struct Split {
    near: OrientationDistribution,
    interior: OrientationDistribution,
}

impl Split {
    fn new() -> Self {
        Self {
            near: OrientationDistribution::new(),
            interior: OrientationDistribution::new(),
        }
    }

    /// Add the rods of `sample`: those closer than `reach` to a wall or the floor to `near`, the
    /// others to `interior`.
    fn add(&mut self, sample: &Sample, width: f64, depth: f64, reach: f64) {
        let (near, interior): (Vec<ParticleSample>, Vec<ParticleSample>) =
            sample.particles.iter().partition(|p| distance_to_walls(p, width, depth) < reach);
        for (group, particles) in [(&mut self.near, near), (&mut self.interior, interior)] {
            group.add(&Sample {
                time: sample.time,
                pressure_drop: sample.pressure_drop,
                particles,
            });
        }
    }
}

/// One group's line: its share, the end bin, the bins at 0, the largest bin and the two shares.
fn describe(name: &str, group: &OrientationDistribution, all: u64) -> String {
    let f = group.density();
    let largest = (0..BINS).fold(0, |best, b| if f[b] > f[best] { b } else { best });
    format!(
        "{name}: {:.3} of the particle-samples; f_p {:.2} at |u_z| >= 0.95, {:.2} at |u_z| < 0.05; largest bin {:.2} in {:.2} <= u_z < {:.2}; |u_z| > 0.9: {:.3}, |u_z| < 0.1: {:.3}",
        group.particles() as f64 / all as f64,
        f[BINS - 1],
        f[BINS / 2],
        f[largest],
        OrientationDistribution::bin_start(largest),
        OrientationDistribution::bin_start(largest + 1),
        group.fraction_along(),
        group.fraction_across()
    )
}

struct Options {
    run: PathBuf,
    from: f64,
    near: Option<f64>,
    csv: Option<PathBuf>,
}

fn options() -> Result<Options> {
    let mut args = std::env::args().skip(1);
    let mut options = Options {
        run: PathBuf::new(),
        from: f64::NEG_INFINITY,
        near: None,
        csv: None,
    };
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().with_context(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--from" => options.from = value("--from")?.parse().context("--from: a time in seconds")?,
            "--near" => options.near = Some(value("--near")?.parse().context("--near: a length in metres")?),
            "--csv" => options.csv = Some(value("--csv")?.into()),
            _ if options.run.as_os_str().is_empty() => options.run = arg.into(),
            _ => bail!("unexpected argument {arg}"),
        }
    }
    if options.run.as_os_str().is_empty() {
        bail!("usage: wall_orientation RUN_DIR [--from T0] [--near D] [--csv FILE]");
    }
    Ok(options)
}

fn main() -> Result<()> {
    let options = options()?;
    let scenario = read_scenario(&options.run.join("scenario.ron"))?;
    let length = match scenario.particles.shape {
        ShapeSpec::Spherocylinder { length, .. } => length,
        ShapeSpec::Sphere { diameter } => diameter,
    };
    let reach = options.near.unwrap_or(0.5 * length);
    if !(reach > 0.0 && reach.is_finite()) {
        bail!("--near {reach}: must be a positive length in metres");
    }
    let (width, depth) = (scenario.domain.size.x, scenario.domain.size.y);
    let reader = SampleReader::open(&options.run.join("samples.bin"))?;
    let mut split = Split::new();
    let mut samples = 0;
    for sample in reader.samples(0..reader.times().len())? {
        let sample = sample?;
        if sample.time >= options.from {
            split.add(&sample, width, depth, reach);
            samples += 1;
        }
    }
    let all = split.near.particles() + split.interior.particles();
    if all == 0 {
        bail!("no particle-samples from t = {} s", options.from);
    }
    println!(
        "{samples} samples from t = {} s; near a wall: centre closer than {reach} m to a side wall or the floor",
        options.from
    );
    println!("{}", describe("near a wall", &split.near, all));
    println!("{}", describe("interior", &split.interior, all));
    if let Some(file) = options.csv {
        let (near, interior) = (split.near.density(), split.interior.density());
        let mut text = String::from("bin,u_z_low,u_z_high,f_p_near_walls,f_p_interior\n");
        for b in 0..BINS {
            text += &format!(
                "{b},{},{},{},{}\n",
                OrientationDistribution::bin_start(b),
                OrientationDistribution::bin_start(b + 1),
                near[b],
                interior[b]
            );
        }
        std::fs::write(&file, text).with_context(|| format!("cannot write {}", file.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn rod(position: Vec3, axis: Vec3) -> ParticleSample {
        ParticleSample {
            position,
            axis,
            velocity: Vec3::ZERO,
            angular_momentum: Vec3::ZERO,
        }
    }

    /// In a 0.15 × 0.045 m box two vertical rods stand 2 mm from the wall y = 0 and 3 mm above
    /// the floor, and two horizontal ones lie in the middle: with a reach of 6 mm the first two
    /// are near a wall (distances 2 and 3 mm), the others are not (22.5 mm from y = 0 and
    /// 0.1 m up). So all of the near group's density is in the end bins (each rod half in each:
    /// 0.5 / 0.05 = 10) and all of the interior's in the two bins at 0.
    #[test]
    fn rods_are_split_by_their_distance_to_the_walls() {
        let sample = Sample {
            time: 1.0,
            pressure_drop: None,
            particles: vec![
                rod(Vec3::new(0.07, 0.002, 0.1), Vec3::Z),
                rod(Vec3::new(0.07, 0.02, 0.003), Vec3::Z),
                rod(Vec3::new(0.07, 0.0225, 0.1), Vec3::X),
                rod(Vec3::new(0.05, 0.0225, 0.1), Vec3::X),
            ],
        };
        assert!((distance_to_walls(&sample.particles[0], 0.15, 0.045) - 0.002).abs() < 1e-9);
        assert!((distance_to_walls(&sample.particles[1], 0.15, 0.045) - 0.003).abs() < 1e-9);
        let mut split = Split::new();
        split.add(&sample, 0.15, 0.045, 0.006);
        assert_eq!((split.near.particles(), split.interior.particles()), (2, 2));
        let (near, interior) = (split.near.density(), split.interior.density());
        assert_eq!((near[0], near[BINS - 1]), (10.0, 10.0));
        assert_eq!((interior[BINS / 2 - 1], interior[BINS / 2]), (10.0, 10.0));
        assert_eq!(split.near.fraction_along(), 1.0);
        assert_eq!(split.interior.fraction_across(), 1.0);
    }
}
