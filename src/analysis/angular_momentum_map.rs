//! Angular-momentum maps (SPEC §7, Figs. 12–14): per cell `(i, k)` of the x–z plane, over all y
//! cells, the mean magnitude of the angular momentum `|I ω|` (lab frame) over the particle-visits
//! of the window: `⟨|L|⟩(i, k) = Σ_t Σ_{p ∈ column (i, k)} |L_p(t)| / Σ_t N_(i,k)(t)`.
//! Sums are kept in `f64`: the order of the samples changes the result by round-off only.

use super::csv_number;
use super::grid::AnalysisGrid;
use crate::output::plot::{CellMaps, MapPanel, Shading};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// Running mean `|I ω|` per x–z cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngularMomentumMap {
    grid: AnalysisGrid,
    sums: Vec<f64>,
    counts: Vec<u64>,
}

impl AngularMomentumMap {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        self.grid == other.grid && self.sums.len() == other.sums.len() && self.counts.len() == other.counts.len()
    }

    /// An empty map.
    pub fn new(grid: AnalysisGrid) -> Self {
        Self {
            grid,
            sums: vec![0.0; grid.plane_cells()],
            counts: vec![0; grid.plane_cells()],
        }
    }

    /// Add `|I ω|` of every particle of `sample` in the box to its column's cell.
    pub fn add(&mut self, sample: &Sample) {
        for p in &sample.particles {
            let magnitude = f64::from(p.angular_momentum.length());
            let Some([i, _, k]) = self.grid.cell(p.position) else { continue };
            if !magnitude.is_finite() {
                continue;
            }
            let c = self.grid.plane_index(i, k);
            self.sums[c] += magnitude;
            self.counts[c] += 1;
        }
    }

    /// `⟨|L|⟩` per cell (kg m²/s), `i` fastest; `None` for a cell no particle visited.
    pub fn means(&self) -> Vec<Option<f64>> {
        self.sums
            .iter()
            .zip(&self.counts)
            .map(|(&s, &n)| (n > 0).then(|| s / n as f64))
            .collect()
    }

    /// Particle-visits per cell, `i` fastest.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// The mean `|I ω|` over every particle-visit of the map, `Σ |L| / Σ N` (NaN when empty).
    pub fn overall_mean(&self) -> f64 {
        self.sums.iter().sum::<f64>() / self.counts.iter().sum::<u64>() as f64
    }
}

impl AngularMomentumMap {
    /// The CSV table: `i,k,x_m,z_m,particle_visits,mean_abs_angular_momentum_kg_m2_per_s`, one row
    /// per cell of the plane, `i` fastest; the mean is empty for a cell no particle visited.
    pub fn csv(&self) -> String {
        let mut out = String::from("i,k,x_m,z_m,particle_visits,mean_abs_angular_momentum_kg_m2_per_s\n");
        for (c, (mean, n)) in self.means().iter().zip(&self.counts).enumerate() {
            let (i, k) = (c % self.grid.dims[0], c / self.grid.dims[0]);
            out += &format!(
                "{i},{k},{},{},{n},{}\n",
                csv_number(self.grid.centre(i)),
                csv_number(self.grid.centre(k)),
                mean.map_or_else(String::new, csv_number)
            );
        }
        out
    }
}

/// The power of ten, a multiple of 3, that brings `top` to between 1 and 1000 (0 for a top that
/// is not positive and finite).
fn engineering_exponent(top: f64) -> i32 {
    if top > 0.0 && top.is_finite() {
        (top.log10() / 3.0).floor() as i32 * 3
    } else {
        0
    }
}

/// Figs. 12–14: `⟨|I ω|⟩` per cell, one panel per case of `cases` (`(name, map)`, all on the grid
/// of the first), on one colour scale from 0 to the largest cell of all cases, in units of a
/// power of ten that keeps the tick labels short; `subtitle` says over what.
pub fn figure(cases: &[(&str, &AngularMomentumMap)], subtitle: &str) -> CellMaps {
    let grid = cases.first().map_or(
        AnalysisGrid {
            cell_size: 1.0,
            dims: [1, 1, 1],
        },
        |c| c.1.grid,
    );
    let top = cases.iter().flat_map(|(_, m)| m.means().into_iter().flatten()).fold(0.0, f64::max);
    let exponent = engineering_exponent(top);
    let unit = 10f64.powi(exponent);
    let label = if exponent == 0 {
        "⟨|I ω|⟩ (kg m²/s)".to_string()
    } else {
        let superscript: String = exponent
            .to_string()
            .chars()
            .map(|c| match c {
                '-' => '⁻',
                d => ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'][d.to_digit(10).unwrap_or(0) as usize],
            })
            .collect();
        format!("⟨|I ω|⟩ (10{superscript} kg m²/s)")
    };
    let d = grid.cell_size;
    CellMaps {
        title: "Mean angular momentum per cell, averaged along y (Figs. 12–14)".into(),
        subtitle: format!("|I ω| in the lab frame, mean over particle-visits; {subtitle}"),
        x_label: "x (m)".into(),
        y_label: "z (m)".into(),
        dims: [grid.dims[0], grid.dims[2]],
        extent: (grid.dims[0] as f64 * d, grid.dims[2] as f64 * d),
        shading: Shading::Scale {
            label,
            range: (0.0, if top > 0.0 { top / unit } else { 1.0 }),
        },
        panels: cases
            .iter()
            .map(|(name, m)| MapPanel {
                label: (*name).into(),
                cells: m.means().iter().map(|v| v.map(|v| v / unit)).collect(),
            })
            .collect(),
    }
}
