//! Vertical velocity profiles (SPEC §7, Fig. 7, Eq. 19): in the cell row `j` of y (by default the
//! middle row, [`AnalysisGrid::middle_row`]) and the layer `k` holding each requested height, the
//! number-weighted time mean of the particles' `v_z` per cell `i` along x,
//! `v_z(i) = Σ_t Σ_{p ∈ cell} v_z(p, t) / Σ_t N_cell(t)`. Heights outside the box are dropped with
//! a note. Sums are kept in `f64`, so the order of the samples changes the result by round-off only.

use super::grid::AnalysisGrid;
use super::{csv_number, short};
use crate::output::plot::{Curve, LineFamily};
use crate::output::sample::Sample;
use serde::{Deserialize, Serialize};

/// The paper's profile heights (m), cell centres of its 0.015 m grid.
pub const PAPER_HEIGHTS: [f64; 3] = [0.0675, 0.1875, 0.3075];

/// Running `v_z` profiles at a few heights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocityProfiles {
    grid: AnalysisGrid,
    row: usize,
    /// `(requested height, layer k)` of each kept height.
    layers: Vec<(f64, usize)>,
    /// `Σ v_z` per height and cell along x.
    sums: Vec<Vec<f64>>,
    /// `Σ N_cell` per height and cell along x.
    counts: Vec<Vec<u64>>,
    notes: Vec<String>,
}

/// One profile of the result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// The height asked for (m).
    pub requested_z: f64,
    /// Centre height of the layer it falls in (m).
    pub z: f64,
    /// Cell-centre x of each cell (m).
    pub x: Vec<f64>,
    /// Mean `v_z` per cell (m/s); NaN for a cell no particle visited.
    pub mean_vz: Vec<f64>,
    /// Particle-samples counted per cell.
    pub counts: Vec<u64>,
}

impl VelocityProfiles {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        let lengths = |v: &Self| {
            (
                v.sums.iter().map(Vec::len).collect::<Vec<_>>(),
                v.counts.iter().map(Vec::len).collect::<Vec<_>>(),
            )
        };
        self.grid == other.grid && self.row == other.row && self.layers == other.layers && lengths(self) == lengths(other)
    }

    /// Profiles at `heights` (m) in the y row `row` (`None`: the middle row); heights outside the
    /// box and a row outside the grid are noted and left out (the middle row is used instead).
    pub fn new(grid: AnalysisGrid, heights: &[f64], row: Option<usize>) -> Self {
        let mut notes = Vec::new();
        let row = match row {
            Some(j) if j < grid.dims[1] => j,
            Some(j) => {
                notes.push(format!(
                    "y row {j} is outside the grid's {} rows; the middle row is used",
                    grid.dims[1]
                ));
                grid.middle_row()
            }
            None => grid.middle_row(),
        };
        let mut layers = Vec::new();
        for &z in heights {
            match grid.index(2, z as f32).filter(|_| z.is_finite()) {
                Some(k) => layers.push((z, k)),
                None => notes.push(format!(
                    "profile height z = {z} m is outside the box (0 to {} m) and is left out",
                    grid.dims[2] as f64 * grid.cell_size
                )),
            }
        }
        let n = grid.dims[0];
        Self {
            grid,
            row,
            sums: vec![vec![0.0; n]; layers.len()],
            counts: vec![vec![0; n]; layers.len()],
            layers,
            notes,
        }
    }

    /// Add the particles of `sample` in the row and layers of the profiles.
    pub fn add(&mut self, sample: &Sample) {
        for p in &sample.particles {
            let Some([i, j, k]) = self.grid.cell(p.position) else { continue };
            if j != self.row {
                continue;
            }
            for (h, &(_, layer)) in self.layers.iter().enumerate() {
                if layer == k {
                    self.sums[h][i] += f64::from(p.velocity.z);
                    self.counts[h][i] += 1;
                }
            }
        }
    }

    /// The y row of the profiles.
    pub fn row(&self) -> usize {
        self.row
    }

    /// What was left out and why.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The profiles, in the order of the kept heights.
    pub fn profiles(&self) -> Vec<Profile> {
        self.layers
            .iter()
            .zip(self.sums.iter().zip(&self.counts))
            .map(|(&(requested_z, k), (sums, counts))| Profile {
                requested_z,
                z: self.grid.centre(k),
                x: (0..self.grid.dims[0]).map(|i| self.grid.centre(i)).collect(),
                mean_vz: sums.iter().zip(counts).map(|(&s, &n)| s / n as f64).collect(),
                counts: counts.clone(),
            })
            .collect()
    }
}

impl VelocityProfiles {
    /// The CSV table: `z_m,requested_z_m,i,x_m,mean_vz_m_per_s,particle_samples`, one row per
    /// height and cell along x; `mean_vz_m_per_s` is empty for a cell no particle visited.
    pub fn csv(&self) -> String {
        let mut out = String::from("z_m,requested_z_m,i,x_m,mean_vz_m_per_s,particle_samples\n");
        for p in self.profiles() {
            for i in 0..p.x.len() {
                out += &format!(
                    "{},{},{i},{},{},{}\n",
                    csv_number(p.z),
                    csv_number(p.requested_z),
                    csv_number(p.x[i]),
                    csv_number(p.mean_vz[i]),
                    p.counts[i]
                );
            }
        }
        out
    }

    /// The width of the box along x (m).
    fn width(&self) -> f64 {
        self.grid.dims[0] as f64 * self.grid.cell_size
    }

    /// The y range of the row (m).
    fn row_range(&self) -> (f64, f64) {
        let d = self.grid.cell_size;
        (self.row as f64 * d, (self.row + 1) as f64 * d)
    }
}

/// Heading of a `v_z` figure.
const TITLE: &str = "Mean vertical particle velocity along x (Fig. 7, Eq. 19)";

/// The y axis's label of a `v_z` figure.
const Y_LABEL: &str = "number-weighted mean v_z (m/s)";

/// Where a run's profiles lie, for the subtitle.
fn row_text(p: &VelocityProfiles) -> String {
    let (y0, y1) = p.row_range();
    format!("cell row {} in y ({} ≤ y ≤ {} m)", p.row, short(y0), short(y1))
}

/// Fig. 7 of one run: one curve per height; `subtitle` says over what.
pub fn run_figure(profiles: &VelocityProfiles, subtitle: &str) -> LineFamily {
    LineFamily {
        title: TITLE.into(),
        subtitle: format!("{}; {subtitle}", row_text(profiles)),
        x_label: "cell-centre x (m)".into(),
        y_label: Y_LABEL.into(),
        x_range: (0.0, profiles.width()),
        y_range: None,
        curves: profiles
            .profiles()
            .into_iter()
            .map(|p| Curve {
                label: format!("z = {} m", short(p.z)),
                points: p.x.iter().copied().zip(p.mean_vz.iter().copied()).collect(),
            })
            .collect(),
    }
}

/// Fig. 7 of a study: one figure per cell-centre height that any case has, `(z, figure)` in the
/// order of height, each with one curve per case that has that height.
pub fn study_figures(cases: &[(&str, &VelocityProfiles)], subtitle: &str) -> Vec<(f64, LineFamily)> {
    let mut heights: Vec<f64> = cases.iter().flat_map(|(_, p)| p.profiles().into_iter().map(|q| q.z)).collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    let width = cases.iter().map(|(_, p)| p.width()).fold(0.0, f64::max);
    let row = cases.first().map(|(_, p)| row_text(p)).unwrap_or_default();
    heights
        .into_iter()
        .map(|z| {
            let curves = cases
                .iter()
                .filter_map(|(name, p)| {
                    let q = p.profiles().into_iter().find(|q| q.z == z)?;
                    Some(Curve {
                        label: (*name).into(),
                        points: q.x.iter().copied().zip(q.mean_vz.iter().copied()).collect(),
                    })
                })
                .collect();
            let figure = LineFamily {
                title: format!("{TITLE} at z = {} m", short(z)),
                subtitle: format!("{row}; {subtitle}"),
                x_label: "cell-centre x (m)".into(),
                y_label: Y_LABEL.into(),
                x_range: (0.0, width),
                y_range: None,
                curves,
            };
            (z, figure)
        })
        .collect()
}
