//! Preferred-orientation maps (SPEC §7, Figs. 9–11, Eq. 21): per cell `(i, k)` of the x–z plane in
//! the y row `j` (the middle row by default), the orientation tensor `S = ⟨u uᵀ⟩` over all
//! particle-visits of the cell in the window (`u uᵀ` does not depend on the sign of `u`), and its
//! class: [`OrientationClass::Random`] where every pairwise difference of the diagonal entries is
//! below [`RANDOM_TOLERANCE`], else aligned with the axis of the largest diagonal entry; cells
//! never visited are [`OrientationClass::Empty`].

use super::grid::AnalysisGrid;
use super::{csv_number, short};
use crate::output::plot::{CellMaps, MapPanel, Shading};
use crate::output::sample::Sample;
use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

/// The paper's bound on the differences of the diagonal of `S` for a random cell.
pub const RANDOM_TOLERANCE: f64 = 0.1;

/// The class of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum OrientationClass {
    /// No particle visited the cell.
    Empty,
    /// No preferred axis: `|S_aa − S_bb| < 0.1` for every pair of axes.
    Random,
    /// Aligned with x (`S_xx` largest).
    X,
    /// Aligned with y (`S_yy` largest).
    Y,
    /// Aligned with z, the flow (`S_zz` largest).
    Z,
}

impl OrientationClass {
    /// The classes that can be drawn, in legend order.
    pub const DRAWN: [Self; 4] = [Self::X, Self::Y, Self::Z, Self::Random];

    /// The class of a tensor's diagonal `[S_xx, S_yy, S_zz]` (ties go to the earlier axis).
    pub fn of_diagonal(d: [f64; 3]) -> Self {
        let random = (0..3).all(|a| (a + 1..3).all(|b| (d[a] - d[b]).abs() < RANDOM_TOLERANCE));
        if random {
            return Self::Random;
        }
        let largest = (0..3).fold(0, |best, a| if d[a] > d[best] { a } else { best });
        [Self::X, Self::Y, Self::Z][largest]
    }

    /// The name in the CSV file and legends: `empty`, `random`, `x`, `y`, `z`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Empty => "empty",
            Self::Random => "random",
            Self::X => "x",
            Self::Y => "y",
            Self::Z => "z",
        }
    }
}

/// One cell of the result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationCell {
    /// Particle-visits counted.
    pub count: u64,
    /// `[S_xx, S_yy, S_zz, S_xy, S_xz, S_yz]` (NaN for an empty cell).
    pub tensor: [f64; 6],
    /// The class.
    pub class: OrientationClass,
}

/// Running orientation tensors of the x–z plane in one y row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationMap {
    grid: AnalysisGrid,
    row: usize,
    /// `Σ [u_x², u_y², u_z², u_x u_y, u_x u_z, u_y u_z]` per plane cell.
    sums: Vec<[f64; 6]>,
    counts: Vec<u64>,
}

impl OrientationMap {
    /// Whether `self` and `other` have the same grid and the same number of accumulators, so
    /// that sums restored from a checkpoint can go on where a fresh analysis would.
    pub fn same_layout(&self, other: &Self) -> bool {
        self.grid == other.grid && self.row == other.row && self.sums.len() == other.sums.len() && self.counts.len() == other.counts.len()
    }

    /// An empty map of the y row `row` (`None` or outside the grid: the middle row).
    pub fn new(grid: AnalysisGrid, row: Option<usize>) -> Self {
        Self {
            grid,
            row: row.filter(|&j| j < grid.dims[1]).unwrap_or(grid.middle_row()),
            sums: vec![[0.0; 6]; grid.plane_cells()],
            counts: vec![0; grid.plane_cells()],
        }
    }

    /// Add the axes of the particles of `sample` in the row.
    pub fn add(&mut self, sample: &Sample) {
        for p in &sample.particles {
            let Some([i, j, k]) = self.grid.cell(p.position) else { continue };
            if j != self.row || !p.axis.is_finite() {
                continue;
            }
            let u = p.axis.as_dvec3();
            let c = self.grid.plane_index(i, k);
            let s = &mut self.sums[c];
            for (sum, term) in s.iter_mut().zip([u.x * u.x, u.y * u.y, u.z * u.z, u.x * u.y, u.x * u.z, u.y * u.z]) {
                *sum += term;
            }
            self.counts[c] += 1;
        }
    }

    /// The y row of the map.
    pub fn row(&self) -> usize {
        self.row
    }

    /// The cells, `i` fastest (index [`AnalysisGrid::plane_index`]).
    pub fn cells(&self) -> Vec<OrientationCell> {
        self.sums
            .iter()
            .zip(&self.counts)
            .map(|(s, &n)| {
                let tensor = s.map(|v| v / n as f64);
                OrientationCell {
                    count: n,
                    tensor,
                    class: if n == 0 {
                        OrientationClass::Empty
                    } else {
                        OrientationClass::of_diagonal([tensor[0], tensor[1], tensor[2]])
                    },
                }
            })
            .collect()
    }
}

impl OrientationClass {
    /// The class's colour in the maps, the paper's: x blue, y green, z red, random cyan.
    fn colour(self) -> RGBColor {
        match self {
            Self::X => RGBColor(0, 80, 220),
            Self::Y => RGBColor(0, 170, 60),
            Self::Z => RGBColor(220, 30, 30),
            Self::Random => RGBColor(0, 210, 230),
            Self::Empty => RGBColor(255, 255, 255),
        }
    }

    /// The legend's text for a drawn class.
    fn legend(self) -> String {
        match self {
            Self::Random => "random (Δ diag. < 0.1)".into(),
            other => format!("{}-aligned", other.name()),
        }
    }
}

impl OrientationMap {
    /// The CSV table: `i,k,x_m,z_m,particle_visits,S_xx,S_yy,S_zz,S_xy,S_xz,S_yz,class`, one row
    /// per cell of the plane, `i` fastest; the tensor is empty for an empty cell.
    pub fn csv(&self) -> String {
        let mut out = String::from("i,k,x_m,z_m,particle_visits,S_xx,S_yy,S_zz,S_xy,S_xz,S_yz,class\n");
        for (c, cell) in self.cells().iter().enumerate() {
            let (i, k) = (c % self.grid.dims[0], c / self.grid.dims[0]);
            let tensor: Vec<String> = cell.tensor.iter().map(|&v| csv_number(v)).collect();
            out += &format!(
                "{i},{k},{},{},{},{},{}\n",
                csv_number(self.grid.centre(i)),
                csv_number(self.grid.centre(k)),
                cell.count,
                tensor.join(","),
                cell.class.name()
            );
        }
        out
    }
}

/// Figs. 9–11: the classes of the cells, one panel per case of `cases` (`(name, map)`, all on
/// the grid of the first); `subtitle` says over what.
pub fn figure(cases: &[(&str, &OrientationMap)], subtitle: &str) -> CellMaps {
    let grid = cases.first().map_or(
        AnalysisGrid {
            cell_size: 1.0,
            dims: [1, 1, 1],
        },
        |c| c.1.grid,
    );
    let row = cases.first().map_or(0, |c| c.1.row);
    let d = grid.cell_size;
    let categories = OrientationClass::DRAWN.iter().map(|c| (c.legend(), c.colour())).collect();
    let index = |class: OrientationClass| OrientationClass::DRAWN.iter().position(|&c| c == class).map(|k| k as f64);
    CellMaps {
        title: "Preferred particle orientation per cell (Figs. 9–11, Eq. 21)".into(),
        subtitle: format!(
            "x–z cells in the y row {row} ({} ≤ y ≤ {} m); {subtitle}",
            short(row as f64 * d),
            short((row + 1) as f64 * d)
        ),
        x_label: "x (m)".into(),
        y_label: "z (m)".into(),
        dims: [grid.dims[0], grid.dims[2]],
        extent: (grid.dims[0] as f64 * d, grid.dims[2] as f64 * d),
        shading: Shading::Categories(categories),
        panels: cases
            .iter()
            .map(|(name, m)| MapPanel {
                label: (*name).into(),
                cells: m.cells().iter().map(|c| index(c.class)).collect(),
            })
            .collect(),
    }
}
