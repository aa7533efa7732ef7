//! The bed's side-to-side circulation, from a run's samples: how long the solids rise on one side
//! of the box and fall on the other before the pattern reverses (issue 15's short cycle).
//!
//! For each sample the asymmetry of the solids' vertical velocity between the two halves of the
//! box along x is
//!
//! ```text
//! A(t) = ⟨v_z⟩_{x < W/2} − ⟨v_z⟩_{x ≥ W/2}
//! ```
//!
//! (number-weighted means over the particle centres in each half, `W` the box's width): positive
//! while the solids rise on the left and fall on the right. A reversal is counted when `A` crosses
//! from beyond `−a` to beyond `+a` or back, `a` a quarter of the root-mean-square of `A`, so that
//! noise about zero adds none. The program prints each reversal, the mean time between them (half
//! a period of the circulation), the bed cycle beside it (the dominant period of the bed height,
//! as `spheroflow analyze` gives it), and the mean of `A` over consecutive blocks, cut as
//! `analyze --block` cuts them.
//!
//! ```sh
//! cargo run --release --example side_circulation -- RUN_DIR [--from T0] [--block S] [--csv FILE]
//! ```
//!
//! With `--csv` it writes `time_s,side_asymmetry_vz_m_per_s,bed_height_m`, one row per sample.

use anyhow::{Context, Result, bail};
use clap::Parser;
use spheroflow::analysis::block_means;
use spheroflow::analysis::time_series::{bed_height, dominant_period};
use spheroflow::input::parse::read_scenario;
use spheroflow::output::sample::Sample;
use spheroflow::output::sample_file::SampleReader;
use std::path::PathBuf;

/// `A(t)` of one sample for a box of width `width` (m); `None` when a half holds no particle.
fn side_asymmetry(sample: &Sample, width: f64) -> Option<f64> {
    let (mut left, mut right) = ((0.0, 0usize), (0.0, 0usize));
    for p in &sample.particles {
        let (x, vz) = (f64::from(p.position.x), f64::from(p.velocity.z));
        if !(x.is_finite() && vz.is_finite()) {
            continue;
        }
        let side = if x < 0.5 * width { &mut left } else { &mut right };
        side.0 += vz;
        side.1 += 1;
    }
    (left.1 > 0 && right.1 > 0).then(|| left.0 / left.1 as f64 - right.0 / right.1 as f64)
}

/// The times at which `signal` reverses: crosses from below `−a` to above `+a` or back, the
/// reversal placed at the sample where it passes the far threshold.
fn reversals(signal: &[(f64, f64)], a: f64) -> Vec<f64> {
    let mut side = 0.0f64;
    let mut out = Vec::new();
    for &(t, x) in signal {
        let now = if x > a {
            1.0
        } else if x < -a {
            -1.0
        } else {
            continue;
        };
        if side != 0.0 && now != side {
            out.push(t);
        }
        side = now;
    }
    out
}

/// The command line.
#[derive(Parser)]
#[command(about = "The bed's side-to-side circulation from a run's samples (issue 15)")]
struct Options {
    /// The run's folder (its scenario.ron and samples.bin).
    run: PathBuf,
    /// Start of the window (s; default: the first sample).
    #[arg(long, allow_negative_numbers = true)]
    from: Option<f64>,
    /// Length of the blocks over which A is averaged (s).
    #[arg(long, default_value_t = 0.5)]
    block: f64,
    /// Write `time_s,side_asymmetry_vz_m_per_s,bed_height_m` to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

fn options() -> Result<Options> {
    let options = Options::parse();
    if !(options.block > 0.0 && options.block.is_finite()) {
        bail!("--block {}: must be a positive time in seconds", options.block);
    }
    Ok(options)
}

fn main() -> Result<()> {
    let options = options()?;
    let from = options.from.unwrap_or(f64::NEG_INFINITY);
    let scenario = read_scenario(&options.run.join("scenario.ron"))?;
    let width = scenario.domain.size.x;
    let reader = SampleReader::open(&options.run.join("samples.bin"))?;
    let mut series = Vec::new();
    for sample in reader.samples(0..reader.times().len())? {
        let sample = sample?;
        if sample.time < from {
            continue;
        }
        if let (Some(a), Some(h)) = (side_asymmetry(&sample, width), bed_height(&sample)) {
            series.push((sample.time, a, h));
        }
    }
    if series.len() < 4 {
        bail!(
            "{} samples with particles on both sides from t = {} s; at least 4 are needed",
            series.len(),
            from
        );
    }
    let asymmetry: Vec<(f64, f64)> = series.iter().map(|&(t, a, _)| (t, a)).collect();
    let heights: Vec<(f64, f64)> = series.iter().map(|&(t, _, h)| (t, h)).collect();
    let rms = (asymmetry.iter().map(|&(_, a)| a * a).sum::<f64>() / asymmetry.len() as f64).sqrt();
    let times = reversals(&asymmetry, 0.25 * rms);
    let (t0, t1) = (series[0].0, series[series.len() - 1].0);
    println!("{} samples, t = {t0} to {t1} s; box width {width} m", series.len());
    println!(
        "side asymmetry A = <v_z>(left half) - <v_z>(right half): rms {rms:.3} m/s, reversal threshold {:.3} m/s",
        0.25 * rms
    );
    println!(
        "reversals at t = {}",
        times.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", ")
    );
    let gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if gaps.is_empty() {
        println!("fewer than two reversals: the circulation's period is longer than the window");
    } else {
        let half = gaps.iter().sum::<f64>() / gaps.len() as f64;
        println!(
            "time between reversals: {} s; mean {half:.2} s, so a full circulation period of about {:.2} s",
            gaps.iter().map(|g| format!("{g:.2}")).collect::<Vec<_>>().join(", "),
            2.0 * half
        );
    }
    match dominant_period(&heights) {
        Ok(cycle) => println!("bed cycle (dominant period of the bed height): {:.3} s", cycle.period),
        Err(reason) => println!("bed cycle: none ({reason})"),
    }
    let sampled: Vec<f64> = asymmetry.iter().map(|&(t, _)| t).collect();
    let slack = 0.5 * reader.header().time_step;
    let means: Vec<String> = block_means::block_ranges(&sampled, reader.header().interval, slack, options.block)
        .into_iter()
        .map(|block| {
            let inside = &asymmetry[block];
            format!("{:+.2}", inside.iter().map(|&(_, a)| a).sum::<f64>() / inside.len().max(1) as f64)
        })
        .collect();
    println!("mean A over blocks of {} s: {}", options.block, means.join(" "));
    if let Some(file) = options.csv {
        let mut text = String::from("time_s,side_asymmetry_vz_m_per_s,bed_height_m\n");
        for (t, a, h) in &series {
            text += &format!("{t},{a},{h}\n");
        }
        std::fs::write(&file, text).with_context(|| format!("cannot write {}", file.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::reversals;

    /// A square wave of ±1 switching every 1.5 s, with noise of ±0.2 about each level and a
    /// stretch at zero: the reversals are where it switches (the threshold 0.25 lies above the
    /// noise, so the noise adds none), and the stretch at zero adds none either.
    #[test]
    fn reversals_of_a_noisy_square_wave_are_its_switches() {
        let signal: Vec<(f64, f64)> = (0..600)
            .map(|i| {
                let t = i as f64 * 0.01;
                let level = if ((t / 1.5).floor() as i64) % 2 == 0 { 1.0 } else { -1.0 };
                let noise = 0.2 * (37.0 * t).sin();
                let value = if (2.0..2.2).contains(&t) { 0.0 } else { level + noise };
                (t, value)
            })
            .collect();
        let found = reversals(&signal, 0.25);
        let expected = [1.5, 3.0, 4.5];
        assert_eq!(found.len(), expected.len(), "{found:?}");
        for (f, e) in found.iter().zip(expected) {
            assert!((f - e).abs() < 0.015, "reversal at {f} s, expected {e} s");
        }
    }
}
