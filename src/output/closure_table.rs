//! The table of `spheroflow closures`: the hydrodynamic closures of SPEC §5 (drag, lift and pitching-torque
//! coefficients) tabulated as CSV over a grid of Reynolds numbers, incidence angles and voidages,
//! for checking them against the paper's figures or another code. Besides the paper's fits, a
//! lift and a torque fit with coefficients of the user's own can be read from RON files
//! ([`read_lift_fit`], [`read_torque_fit`]) and tabulated as the columns `cl_custom` and
//! `ct_custom`; [`crate::output::closure_plot`] draws the same coefficients as figures.

use crate::input::error::{Problem, ScenarioError};
use crate::input::parse::read_ron;
use crate::output::atomic::write_atomic;
use crate::output::plot::PlotError;
use spheroflow_systems::ForceModels;
use spheroflow_systems::drag_closure::{DragOptions, Sphericities, di_felice_exponent, holzer_sommerfeld_cd};
use spheroflow_systems::fitted_range::FittedRange;
use spheroflow_systems::lift::LiftClosure;
use spheroflow_systems::pitching_torque::TorqueClosure;
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};

/// The CSV header without custom fits, one column per number of a row, as the registry's models
/// make it ([`ClosureGrid::header`]; a test holds the two equal): the conditions, the drag's
/// columns, then each published fit's coefficients, fit after fit, in the registry's order
/// ([`ForceModels::closure_columns`]), and for each fit a column that marks the rows whose
/// Reynolds number lies outside the range it was made for ([`spheroflow_systems::fitted_range`]):
/// 1 extrapolated, 0 inside. The columns of custom fits ([`CUSTOM_LIFT_COLUMN`],
/// [`CUSTOM_TORQUE_COLUMN`]) follow when given.
pub const HEADER: &str = "re,alpha_deg,voidage,phi_perp,phi_par,cd,chi,cl_zastawny,ct_zastawny,cl_sanjeevi,ct_sanjeevi,zastawny_extrapolated,sanjeevi_extrapolated";

/// The columns of the conditions and the drag, before the fits' columns.
const DRAG_HEADER: &str = "re,alpha_deg,voidage,phi_perp,phi_par,cd,chi";

/// Name of the column of a custom lift fit.
pub const CUSTOM_LIFT_COLUMN: &str = "cl_custom";
/// Name of the column of a custom torque fit.
pub const CUSTOM_TORQUE_COLUMN: &str = "ct_custom";

/// Why a closure table cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum ClosuresError {
    /// Arguments outside their limits.
    #[error("refused arguments:\n{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// Every refused value.
        problems: Vec<Problem>,
    },
    /// The output file (or the figures' folder) could not be written.
    #[error("cannot write {}", file.display())]
    Io {
        /// The file or folder.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A fit file could not be read or is not a fit (with its file, line and column).
    #[error(transparent)]
    Fit(#[from] ScenarioError),
    /// A figure could not be made.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// A lift or torque fit with coefficients of the user's own, and the file it was read from.
#[derive(Clone, Debug, PartialEq)]
pub struct CustomFit<T> {
    /// The RON file.
    pub file: PathBuf,
    /// The fit.
    pub closure: T,
}

/// Read a [`LiftClosure`] from a RON file, in the form of the `closure` of the scenario key `gas.forces.lift`:
/// `Zastawny((b: [b1, …, b10]))` or `Sanjeevi((b: [b1, …, b9]))`.
pub fn read_lift_fit(file: &Path) -> Result<CustomFit<LiftClosure>, ClosuresError> {
    Ok(CustomFit {
        file: file.to_owned(),
        closure: read_ron(file, "a lift fit is `Zastawny((b: [b1, …, b10]))` or `Sanjeevi((b: [b1, …, b9]))`")?,
    })
}

/// Read a [`TorqueClosure`] from a RON file, in the form of the `closure` of the scenario key `gas.forces.pitching_torque`:
/// `Zastawny((c: [c1, …, c10]))` or `Sanjeevi((c: [c1, …, c8]))`.
pub fn read_torque_fit(file: &Path) -> Result<CustomFit<TorqueClosure>, ClosuresError> {
    Ok(CustomFit {
        file: file.to_owned(),
        closure: read_ron(
            file,
            "a torque fit is `Zastawny((c: [c1, …, c10]))` or `Sanjeevi((c: [c1, …, c8]))`",
        )?,
    })
}

/// A correlation of one column: a registered model's published fit, or a lift or torque fit
/// with the user's coefficients.
#[derive(Clone, Copy, Debug)]
pub enum Correlation {
    /// A published fit, as a model of the registry gives it.
    Published(fn(f64, f64) -> f64),
    /// A lift-coefficient fit.
    Lift(LiftClosure),
    /// A pitching-torque-coefficient fit.
    Torque(TorqueClosure),
}

impl Correlation {
    /// `C_L(Re, α)` or `C_T(Re, α)`, `α` in radians.
    pub fn coefficient(&self, re: f64, alpha: f64) -> f64 {
        match self {
            Self::Published(coefficient) => coefficient(re, alpha),
            Self::Lift(fit) => fit.coefficient(re, alpha),
            Self::Torque(fit) => fit.coefficient(re, alpha),
        }
    }

    /// The fit's coefficients, in order.
    fn coefficients(&self) -> &[f64] {
        match self {
            Self::Published(_) => &[],
            Self::Lift(fit) => fit.coefficients(),
            Self::Torque(fit) => fit.coefficients(),
        }
    }
}

/// One lift or torque column of the table.
#[derive(Clone, Debug)]
pub struct Column {
    /// The column's name in the header (`cl_zastawny`, …, `ct_custom`).
    pub name: &'static str,
    /// The quantity (`lift coefficient C_L`).
    pub quantity: &'static str,
    /// The fit's publication and range (for a custom fit, those of its form).
    pub fit: FittedRange,
    /// Its correlation.
    pub correlation: Correlation,
    /// The file of a custom fit; `None` for the paper's coefficients.
    pub file: Option<PathBuf>,
}

/// A table request: one particle shape and the grid of conditions to evaluate the closures at.
///
/// Each row is one `(re, alpha_deg, voidage)`, `re` outermost and `voidage` fastest. `re` is the
/// particle Reynolds number `ρ_f d_v |v'| / μ_f` (the slip speed made dimensionless); the
/// closures are evaluated at the Reynolds number of `options.reynolds`, which is `re · voidage`
/// under the superficial convention. The lift and torque coefficients are the aspect-ratio-4 fits
/// of SPEC §5, whatever the shape, plus the custom fits where given.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosureGrid {
    /// Particle length `L = l + 2R` (m).
    pub length: f64,
    /// Particle width `2R` (m).
    pub diameter: f64,
    /// Particle Reynolds numbers, each > 0.
    pub reynolds: Vec<f64>,
    /// Incidence angles in degrees, each in [0, 90].
    pub alpha_deg: Vec<f64>,
    /// Voidages, each in (0, 1].
    pub voidage: Vec<f64>,
    /// Reynolds convention and lengthwise-sphericity model of the drag.
    pub options: DragOptions,
    /// A lift fit of the user's own, tabulated as [`CUSTOM_LIFT_COLUMN`].
    pub lift_fit: Option<CustomFit<LiftClosure>>,
    /// A torque fit of the user's own, tabulated as [`CUSTOM_TORQUE_COLUMN`].
    pub torque_fit: Option<CustomFit<TorqueClosure>>,
}

/// One refused value.
fn problem(field: &str, value: f64, reason: &str) -> Problem {
    Problem {
        field: field.to_owned(),
        value: value.to_string(),
        reason: reason.to_owned(),
    }
}

impl ClosureGrid {
    /// The particle's shape, or every argument outside its limits.
    pub(crate) fn checked_shape(&self) -> Result<Shape, ClosuresError> {
        let mut problems = Vec::new();
        if !(self.diameter > 0.0 && self.diameter.is_finite()) {
            problems.push(problem("--diameter", self.diameter, "must be positive and finite"));
        }
        if !self.length.is_finite() || self.length < self.diameter {
            problems.push(problem(
                "--length",
                self.length,
                &format!("must be finite and at least --diameter = {}", self.diameter),
            ));
        }
        for &re in &self.reynolds {
            if !(re > 0.0 && re.is_finite()) {
                problems.push(problem(
                    "--re",
                    re,
                    "must be positive and finite (the coefficients diverge at Re = 0)",
                ));
            }
        }
        for &alpha in &self.alpha_deg {
            if !(0.0..=90.0).contains(&alpha) {
                problems.push(problem("--alpha-deg", alpha, "must be in [0, 90]"));
            }
        }
        for &voidage in &self.voidage {
            if !(voidage > 0.0 && voidage <= 1.0) {
                problems.push(problem("--voidage", voidage, "must be in (0, 1]"));
            }
        }
        let custom = self
            .columns()
            .into_iter()
            .filter_map(|c| c.file.clone().map(|file| (file, c.correlation)));
        for (file, correlation) in custom {
            let (option, letter) = match correlation {
                Correlation::Published(_) => continue,
                Correlation::Lift(_) => ("--lift-fit", 'b'),
                Correlation::Torque(_) => ("--torque-fit", 'c'),
            };
            for (k, value) in correlation.coefficients().iter().enumerate().filter(|(_, v)| !v.is_finite()) {
                problems.push(Problem {
                    field: option.to_owned(),
                    value: file.display().to_string(),
                    reason: format!("coefficient {letter}{} = {value} must be finite", k + 1),
                });
            }
        }
        if problems.is_empty() {
            Ok(Shape::from_length_and_diameter(self.length, self.diameter))
        } else {
            Err(ClosuresError::Invalid { problems })
        }
    }

    /// The lift and torque columns, in the order of the header: the registry's published fits,
    /// fit after fit ([`published_fits`]), each fit's columns in the registry's order
    /// (`cl_zastawny`, `ct_zastawny`, `cl_sanjeevi`, `ct_sanjeevi`), then the custom ones given.
    pub fn columns(&self) -> Vec<Column> {
        let registered = ForceModels::closure_columns();
        let mut columns: Vec<Column> = published_fits()
            .into_iter()
            .flat_map(|fit| registered.iter().filter(move |c| c.fit == fit))
            .map(|c| Column {
                name: c.name,
                quantity: c.quantity,
                fit: c.fit,
                correlation: Correlation::Published(c.coefficient),
                file: None,
            })
            .collect();
        if let Some(fit) = &self.lift_fit {
            columns.push(Column {
                name: CUSTOM_LIFT_COLUMN,
                quantity: "lift coefficient C_L",
                fit: fit.closure.fitted_range(),
                correlation: Correlation::Lift(fit.closure),
                file: Some(fit.file.clone()),
            });
        }
        if let Some(fit) = &self.torque_fit {
            columns.push(Column {
                name: CUSTOM_TORQUE_COLUMN,
                quantity: "pitching-torque coefficient C_T",
                fit: fit.closure.fitted_range(),
                correlation: Correlation::Torque(fit.closure),
                file: Some(fit.file.clone()),
            });
        }
        columns
    }

    /// The table's header: the conditions and the drag, the published fits' columns, a mark of
    /// extrapolation per fit, and the custom fits' columns ([`HEADER`] without custom fits).
    pub fn header(&self) -> String {
        let columns = self.columns();
        let (published, custom): (Vec<&Column>, Vec<&Column>) = columns.iter().partition(|c| c.file.is_none());
        let names = published.iter().map(|c| c.name.to_string());
        let marks = published_fits().into_iter().map(|fit| format!("{}_extrapolated", fit.key));
        let custom = custom.iter().map(|c| c.name.to_string());
        std::iter::once(DRAG_HEADER.to_string())
            .chain(names)
            .chain(marks)
            .chain(custom)
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The table as CSV text: [`header`](Self::header) and one line per grid point, numbers in
    /// Rust's shortest round-trip form.
    pub fn csv(&self) -> Result<String, ClosuresError> {
        let shape = self.checked_shape()?;
        let columns = self.columns();
        let fits = published_fits();
        let published = columns.iter().filter(|c| c.file.is_none()).count();
        let mut out = format!("{}\n", self.header());
        for &re in &self.reynolds {
            for &alpha_deg in &self.alpha_deg {
                let alpha = alpha_deg.to_radians();
                let s = Sphericities::new(&shape, alpha, self.options.lengthwise);
                for &voidage in &self.voidage {
                    let re_c = self.options.reynolds.apply(re, voidage);
                    let drag = [
                        re,
                        alpha_deg,
                        voidage,
                        s.crosswise,
                        s.lengthwise,
                        holzer_sommerfeld_cd(re_c, &s),
                        di_felice_exponent(re_c),
                    ];
                    let mut values: Vec<f64> = drag.to_vec();
                    values.extend(columns.iter().map(|c| c.correlation.coefficient(re_c, alpha)));
                    let marks = fits.iter().map(|fit| if fit.contains(re_c) { 0.0 } else { 1.0 });
                    // After the published fits, before the custom ones (the header's order).
                    let at = drag.len() + published;
                    values.splice(at..at, marks);
                    let row: Vec<String> = values.into_iter().map(|x| x.to_string()).collect();
                    out.push_str(&row.join(","));
                    out.push('\n');
                }
            }
        }
        Ok(out)
    }

    /// Write the table to `out` (atomically) or, without one, to standard output. Returns the
    /// number of rows.
    pub fn emit(&self, out: Option<&Path>) -> Result<usize, ClosuresError> {
        let csv = self.csv()?;
        match out {
            Some(file) => write_atomic(file, csv.as_bytes()).map_err(|source| ClosuresError::Io {
                file: file.to_owned(),
                source,
            })?,
            None => print!("{csv}"),
        }
        Ok(self.reynolds.len() * self.alpha_deg.len() * self.voidage.len())
    }
}

/// The fits of the registry's closure columns, each once, in the order they first appear.
pub fn published_fits() -> Vec<FittedRange> {
    let mut fits: Vec<FittedRange> = Vec::new();
    for column in ForceModels::closure_columns() {
        if !fits.contains(&column.fit) {
            fits.push(column.fit);
        }
    }
    fits
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The documented header is the one the registry's models make: a model that adds or moves a
    /// column changes the table's format, and [`HEADER`] (and the README's description) with it.
    #[test]
    fn the_registry_makes_the_documented_header() {
        let grid = ClosureGrid {
            length: 0.012,
            diameter: 0.003,
            reynolds: vec![100.0],
            alpha_deg: vec![45.0],
            voidage: vec![1.0],
            options: DragOptions::default(),
            lift_fit: None,
            torque_fit: None,
        };
        assert_eq!(grid.header(), HEADER);
        let csv = grid.csv().unwrap();
        let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row.len(), HEADER.split(',').count());
    }
}
