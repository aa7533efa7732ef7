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
//! With `--block S` it also judges finding 10 against the scatter: the window `[T0, T1)` is cut
//! into blocks of `S` seconds as `analyze --block` cuts it ([`block_means::block_ranges`]: a
//! last block the samples do not fill is left out), and for each group the difference `f_p(end bin) − f_p(bin at 0)`
//! of every block is given, with their mean and its standard error `s/√n`
//! ([`block_means::mean_and_error`]) and the lag-1 correlation of the blocks' values
//! ([`block_means::lag_one_correlation`]; above `2/√n` the blocks are not independent and the
//! error is too small). A mean below zero by more than twice its error is a peak across the flow.
//!
//! ```sh
//! cargo run --release --example wall_orientation -- RUN_DIR [--from T0] [--to T1] [--near D] [--block S] [--csv FILE]
//! ```
//!
//! With `--csv` it writes `bin,u_z_low,u_z_high,f_p_near_walls,f_p_interior`.

use anyhow::{Context, Result, bail};
use clap::Parser;
use spheroflow::analysis::block_means;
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

/// `f_p` in the end bin (`|u_z| ≥ 0.95`, along the flow) less `f_p` in the bin at 0
/// (`|u_z| < 0.05`, across it): positive where the rods stand along the flow.
fn along_less_across(group: &OrientationDistribution) -> f64 {
    let f = group.density();
    f[BINS - 1] - f[BINS / 2]
}

/// One group's line about its blocks' `along_less_across`: each block's value, their mean and
/// standard error, and their lag-1 correlation against Bartlett's `2/√n`.
fn describe_blocks(name: &str, values: &[f64]) -> String {
    let (mean, error) = block_means::mean_and_error(values);
    let correlation = block_means::lag_one_correlation(values);
    let bound = 2.0 / (values.len() as f64).sqrt();
    let each: Vec<String> = values.iter().map(|v| format!("{v:+.2}")).collect();
    format!(
        "{name}: f_p(|u_z| >= 0.95) - f_p(|u_z| < 0.05) = {mean:+.3} ± {error:.3} over {} blocks ({}); lag-1 correlation {correlation:+.2}{}",
        values.len(),
        each.join(", "),
        if correlation.abs() > bound {
            format!(" (above 2/sqrt(n) = {bound:.2})")
        } else {
            String::new()
        }
    )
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

/// The command line.
#[derive(Parser)]
#[command(about = "f_p(u_z) of a run's rods near the walls and in the interior (issue 15, finding 10)")]
struct Options {
    /// The run's folder (its scenario.ron and samples.bin).
    run: PathBuf,
    /// Start of the window (s; default: the first sample).
    #[arg(long, allow_negative_numbers = true)]
    from: Option<f64>,
    /// End of the window, not included (s; default: after the last sample).
    #[arg(long, allow_negative_numbers = true)]
    to: Option<f64>,
    /// A rod is near a wall when its centre is closer than this to a side wall or the floor (m;
    /// default: half the rod's length).
    #[arg(long)]
    near: Option<f64>,
    /// Also give each group's end bin less its bin at 0 per block of this many seconds.
    #[arg(long)]
    block: Option<f64>,
    /// Write `bin,u_z_low,u_z_high,f_p_near_walls,f_p_interior` to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

impl Options {
    /// The window `[from, to)` (s).
    fn window(&self) -> (f64, f64) {
        (self.from.unwrap_or(f64::NEG_INFINITY), self.to.unwrap_or(f64::INFINITY))
    }
}

fn options() -> Result<Options> {
    let options = Options::parse();
    if let Some(block) = options.block
        && !(block > 0.0 && block.is_finite())
    {
        bail!("--block {block}: must be a positive time in seconds");
    }
    let (from, to) = options.window();
    if to <= from {
        bail!("--to {to} must be later than --from {from}");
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
    let mut blocks: Vec<Split> = Vec::new();
    let mut samples = 0;
    let (from, to) = options.window();
    let times = reader.times();
    let window = times.partition_point(|&t| t < from)..times.partition_point(|&t| t < to);
    // The block of each sample of the window, `None` past the last whole block.
    let mut block_of = vec![None; window.len()];
    if let Some(block) = options.block {
        let slack = 0.5 * reader.header().time_step;
        for (k, range) in block_means::block_ranges(&times[window.clone()], reader.header().interval, slack, block)
            .into_iter()
            .enumerate()
        {
            block_of[range].fill(Some(k));
            blocks.push(Split::new());
        }
    }
    for (sample, block) in reader.samples(window.clone())?.zip(&block_of) {
        let sample = sample?;
        split.add(&sample, width, depth, reach);
        samples += 1;
        if let Some(k) = block {
            blocks[*k].add(&sample, width, depth, reach);
        }
    }
    let all = split.near.particles() + split.interior.particles();
    if all == 0 {
        bail!("no particle-samples from t = {from} s");
    }
    println!(
        "{samples} samples from t = {:.3} s to {:.3} s; near a wall: centre closer than {reach} m to a side wall or the floor",
        times[window.start],
        times[window.end - 1]
    );
    println!("{}", describe("near a wall", &split.near, all));
    println!("{}", describe("interior", &split.interior, all));
    if let Some(block) = options.block {
        let filled: Vec<&Split> = blocks
            .iter()
            .filter(|b| b.near.particles() > 0 && b.interior.particles() > 0)
            .collect();
        println!("blocks of {block} s from t = {} s:", times[window.start]);
        let near: Vec<f64> = filled.iter().map(|b| along_less_across(&b.near)).collect();
        let interior: Vec<f64> = filled.iter().map(|b| along_less_across(&b.interior)).collect();
        println!("{}", describe_blocks("near a wall", &near));
        println!("{}", describe_blocks("interior", &interior));
    }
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
    /// 0.5 / 0.05 = 10) and all of the interior's in the two bins at 0, and the end bin less the
    /// bin at 0 is +10 near the walls and −10 in the interior.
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
        assert_eq!(along_less_across(&split.near), 10.0);
        assert_eq!(along_less_across(&split.interior), -10.0);
    }
}
