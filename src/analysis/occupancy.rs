//! Occupancy (SPEC §7, Fig. 5): the mean number of particle centres per cell of each horizontal
//! layer of cells, `⟨n_p⟩(k) = Σ_t N_k(t) / (N_t · n_x n_y)`, against the layer's cell-centre
//! height, where `N_k(t)` counts the centres in layer `k` at sample `t` and `N_t` is the number of
//! samples. Counts are integers, so the result does not depend on the order of the samples.

use super::csv_number;
use super::grid::AnalysisGrid;
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// Running occupancy of the layers of a grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Occupancy {
    grid: AnalysisGrid,
    /// Centres counted per layer over all samples.
    counts: Vec<u64>,
    /// Samples added.
    samples: u64,
}

/// One layer of the result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OccupancyLayer {
    /// Layer index `k`.
    pub k: usize,
    /// Cell-centre height `(k + ½) Δ` (m).
    pub z: f64,
    /// Mean particle centres per cell `⟨n_p⟩` (NaN before any sample).
    pub mean_per_cell: f64,
}

impl Occupancy {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        self.grid == other.grid && self.counts.len() == other.counts.len()
    }

    /// No samples yet.
    pub fn new(grid: AnalysisGrid) -> Self {
        Self {
            grid,
            counts: vec![0; grid.dims[2]],
            samples: 0,
        }
    }

    /// Count the centres of `sample` per layer (centres outside the box are not counted).
    pub fn add(&mut self, sample: &Sample) {
        for p in &sample.particles {
            if let Some([_, _, k]) = self.grid.cell(p.position) {
                self.counts[k] += 1;
            }
        }
        self.samples += 1;
    }

    /// `⟨n_p⟩` of every layer, bottom first.
    pub fn layers(&self) -> Vec<OccupancyLayer> {
        let cells = (self.grid.dims[0] * self.grid.dims[1]) as f64;
        self.counts
            .iter()
            .enumerate()
            .map(|(k, &n)| OccupancyLayer {
                k,
                z: self.grid.centre(k),
                mean_per_cell: n as f64 / (self.samples as f64 * cells),
            })
            .collect()
    }
}

impl Occupancy {
    /// The CSV table: `layer,z_m,mean_particles_per_cell`, bottom layer first.
    pub fn csv(&self) -> String {
        let mut out = String::from("layer,z_m,mean_particles_per_cell\n");
        for l in self.layers() {
            out += &format!("{},{},{}\n", l.k, csv_number(l.z), csv_number(l.mean_per_cell));
        }
        out
    }
}

/// Fig. 5: `⟨n_p⟩` against the cell-centre height, one curve per case of `cases`
/// (`(name, occupancy)`); `subtitle` says over what.
pub fn figure(cases: &[(&str, &Occupancy)], subtitle: &str) -> LineFamily {
    let top = cases
        .iter()
        .map(|(_, o)| o.grid.dims[2] as f64 * o.grid.cell_size)
        .fold(0.0, f64::max);
    LineFamily {
        title: "Particle occupancy per cell against height (Fig. 5)".into(),
        subtitle: subtitle.into(),
        x_label: "cell-centre height z (m)".into(),
        y_label: "mean particle centres per cell ⟨n_p⟩ (–)".into(),
        x_range: (0.0, if top > 0.0 { top } else { 1.0 }),
        y_range: None,
        curves: cases
            .iter()
            .map(|(name, o)| Curve {
                label: (*name).into(),
                points: o.layers().iter().map(|l| (l.z, l.mean_per_cell)).collect(),
            })
            .collect(),
    }
}
