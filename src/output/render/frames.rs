//! The bed at chosen moments of a run, read from what the run wrote: its samples
//! (`samples.bin`, every sampled moment) or its VTK frames (`particles.pvd` and the `.vtp` files
//! it lists, in any of the encodings a run writes).

use crate::output::sample::{ParticleSample, Sample};
use crate::output::sample_file::{SAMPLES_FILE, SampleReader};
use crate::output::vtk_read::{VtkFile, attribute};
use anyhow::{Context, Result, bail};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// The particle collection a run writes.
const COLLECTION: &str = "particles.pvd";

/// Which moments to draw.
#[derive(Clone, Debug, PartialEq)]
pub enum Moments {
    /// The sampled moments (or, without samples, the frames) nearest these times (s).
    Times(Vec<f64>),
    /// These VTK frames, by their index in `particles.pvd` from 0.
    Frames(Vec<usize>),
    /// The last sample, or without samples the last frame.
    Last,
}

/// The frames `particles.pvd` lists: time and file.
fn frames(run: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let path = run.join(COLLECTION);
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let attribute = |line: &str, name: &str| {
        let start = line.find(&format!("{name}=\""))? + name.len() + 2;
        let end = start + line[start..].find('"')?;
        Some(line[start..end].to_string())
    };
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let time = attribute(l, "timestep").and_then(|t| t.parse::<f64>().ok());
            let file = attribute(l, "file");
            match (time, file) {
                (Some(t), Some(f)) => Ok((t, run.join(f))),
                _ => bail!("{}: a DataSet line without a timestep or file: {l}", path.display()),
            }
        })
        .collect()
}

/// The `n` vectors of the array `name` of a `.vtp` file.
fn vectors(vtp: &VtkFile, name: &str, n: usize, file: &Path) -> Result<Vec<Vec3>> {
    let numbers = vtp.array(name)?;
    if numbers.len() != 3 * n {
        bail!("{}: array `{name}` holds {} numbers, not 3 × {n}", file.display(), numbers.len());
    }
    Ok(numbers
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
        .collect())
}

/// The bed in one `.vtp` frame of time `time`.
fn read_frame(time: f64, file: &Path) -> Result<Sample> {
    let vtp = VtkFile::read(file)?;
    let count = attribute(vtp.xml(), "NumberOfPoints")
        .and_then(|n| n.parse::<usize>().ok())
        .with_context(|| format!("{} has no NumberOfPoints", file.display()))?;
    let position = vectors(&vtp, "position", count, file)?;
    let axis = vectors(&vtp, "axis", count, file)?;
    let velocity = vectors(&vtp, "velocity", count, file)?;
    Ok(Sample {
        time,
        pressure_drop: None,
        particles: (0..count)
            .map(|k| ParticleSample {
                position: position[k],
                axis: axis[k],
                velocity: velocity[k],
                angular_momentum: Vec3::ZERO,
            })
            .collect(),
    })
}

/// The index of the entry of `times` nearest `t`, if `t` lies within their span widened by half
/// the mean spacing.
fn nearest(times: &[f64], t: f64) -> Option<usize> {
    let (first, last) = (*times.first()?, *times.last()?);
    let half = if times.len() > 1 {
        0.5 * (last - first) / (times.len() - 1) as f64
    } else {
        0.0
    };
    if !(t >= first - half && t <= last + half) {
        return None;
    }
    (0..times.len()).min_by(|&i, &j| (times[i] - t).abs().total_cmp(&(times[j] - t).abs()))
}

/// The first and last of `times` (NaN when there are none).
fn span(times: &[f64]) -> (f64, f64) {
    (
        times.first().copied().unwrap_or(f64::NAN),
        times.last().copied().unwrap_or(f64::NAN),
    )
}

/// The index in `times` nearest each of `requested`, refusing one outside them with what the run
/// has (`what`: its samples or frames, with their span).
fn nearest_each(times: &[f64], requested: &[f64], what: &str) -> Result<Vec<usize>> {
    requested
        .iter()
        .map(|&t| nearest(times, t).with_context(|| format!("--time {t}: outside the run's {what}")))
        .collect()
}

/// The bed at `moments` of the run in `run`; refuses a time outside the run's samples or frames
/// and a frame the run did not write, naming what there is.
pub fn read(run: &Path, moments: &Moments) -> Result<Vec<Sample>> {
    if !run.is_dir() {
        bail!("{} is not a run folder", run.display());
    }
    let samples = run.join(SAMPLES_FILE);
    let use_samples = samples.is_file() && !matches!(moments, Moments::Frames(_));
    if use_samples {
        let reader = SampleReader::open(&samples)?;
        let times = reader.times().to_vec();
        let indices: Vec<usize> = match moments {
            Moments::Times(ts) => nearest_each(
                &times,
                ts,
                &format!("samples ({} to {} s, {} of them)", span(&times).0, span(&times).1, times.len()),
            )?,
            Moments::Last if !times.is_empty() => vec![times.len() - 1],
            _ => bail!("{} holds no samples", samples.display()),
        };
        return indices
            .into_iter()
            .map(|i| {
                reader
                    .samples(i..i + 1)?
                    .next()
                    .context("the sample vanished")?
                    .map_err(anyhow::Error::from)
            })
            .collect();
    }
    let frames = frames(run).with_context(|| format!("{} has neither samples ({SAMPLES_FILE}) nor VTK frames", run.display()))?;
    let times: Vec<f64> = frames.iter().map(|f| f.0).collect();
    let indices: Vec<usize> = match moments {
        Moments::Frames(ks) => ks
            .iter()
            .map(|&k| {
                if k < frames.len() {
                    Ok(k)
                } else {
                    bail!(
                        "--frame {k}: the run wrote {} frames (0 to {})",
                        frames.len(),
                        frames.len().saturating_sub(1)
                    )
                }
            })
            .collect::<Result<_>>()?,
        Moments::Times(ts) => nearest_each(&times, ts, &format!("frames ({} to {} s)", span(&times).0, span(&times).1))?,
        Moments::Last if !frames.is_empty() => vec![frames.len() - 1],
        Moments::Last => bail!("{} lists no frames", run.join(COLLECTION).display()),
    };
    indices.into_iter().map(|k| read_frame(frames[k].0, &frames[k].1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest time, with the span widened by half a spacing and nothing beyond.
    #[test]
    fn nearest_times() {
        let times = [1.0, 1.1, 1.2];
        assert_eq!(nearest(&times, 1.14), Some(1));
        assert_eq!(nearest(&times, 1.249), Some(2));
        assert_eq!(nearest(&times, 1.26), None);
        assert_eq!(nearest(&times, 0.94), None);
        assert_eq!(nearest(&[], 1.0), None);
    }
}
