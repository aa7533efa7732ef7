//! `spheroflow closures`: the hydrodynamic closures of SPEC §5 (drag, lift and pitching-torque
//! coefficients) tabulated as CSV over a grid of Reynolds numbers, incidence angles and voidages,
//! for checking them against the paper's figures or another code.

use crate::atomic::write_atomic;
use crate::error::Problem;
use spheroflow_systems::drag_closure::{DragOptions, Sphericities, di_felice_exponent, holzer_sommerfeld_cd};
use spheroflow_systems::lift_torque_closure::{SanjeeviLift, SanjeeviTorque, ZastawnyLift, ZastawnyTorque};
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};

/// The CSV header, one column per number of a row.
pub const HEADER: &str = "re,alpha_deg,voidage,phi_perp,phi_par,cd,chi,cl_zastawny,ct_zastawny,cl_sanjeevi,ct_sanjeevi";

/// Why a closure table cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum ClosuresError {
    /// Arguments outside their limits.
    #[error("refused arguments:\n{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// Every refused value.
        problems: Vec<Problem>,
    },
    /// The output file could not be written.
    #[error("cannot write {}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// A table request: one particle shape and the grid of conditions to evaluate the closures at.
///
/// Each row is one `(re, alpha_deg, voidage)`, `re` outermost and `voidage` fastest. `re` is the
/// particle Reynolds number `ρ_f d_v |v'| / μ_f` (the slip speed made dimensionless); the
/// closures are evaluated at the Reynolds number of `options.reynolds`, which is `re · voidage`
/// under the superficial convention. The lift and torque coefficients are the aspect-ratio-4 fits
/// of SPEC §5, whatever the shape.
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
    fn checked_shape(&self) -> Result<Shape, ClosuresError> {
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
        if problems.is_empty() {
            Ok(Shape::from_length_and_diameter(self.length, self.diameter))
        } else {
            Err(ClosuresError::Invalid { problems })
        }
    }

    /// The table as CSV text: [`HEADER`] and one line per grid point, numbers in Rust's shortest
    /// round-trip form.
    pub fn csv(&self) -> Result<String, ClosuresError> {
        let shape = self.checked_shape()?;
        let (zastawny_lift, zastawny_torque) = (ZastawnyLift::default(), ZastawnyTorque::default());
        let (sanjeevi_lift, sanjeevi_torque) = (SanjeeviLift::default(), SanjeeviTorque::default());
        let mut out = format!("{HEADER}\n");
        for &re in &self.reynolds {
            for &alpha_deg in &self.alpha_deg {
                let alpha = alpha_deg.to_radians();
                let s = Sphericities::new(&shape, alpha, self.options.lengthwise);
                for &voidage in &self.voidage {
                    let re_c = self.options.reynolds.apply(re, voidage);
                    let row = [
                        re,
                        alpha_deg,
                        voidage,
                        s.crosswise,
                        s.lengthwise,
                        holzer_sommerfeld_cd(re_c, &s),
                        di_felice_exponent(re_c),
                        zastawny_lift.coefficient(re_c, alpha),
                        zastawny_torque.coefficient(re_c, alpha),
                        sanjeevi_lift.coefficient(re_c, alpha),
                        sanjeevi_torque.coefficient(re_c, alpha),
                    ];
                    out.push_str(&row.map(|x| x.to_string()).join(","));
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
