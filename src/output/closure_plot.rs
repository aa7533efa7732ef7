//! `spheroflow closures --plot DIR`: the closures of a [`ClosureGrid`] drawn as families of curves
//! against the incidence α from 0° to 90°, one curve per Reynolds number (and voidage, where
//! several are given): `cd.png` for the drag and one figure per lift and torque column of the
//! table (`cl_zastawny.png`, …, `ct_custom.png`), named as the column.

use crate::output::closure_table::{ClosureGrid, ClosuresError, Column};
use crate::output::plot::{Curve, LineFamily};
use spheroflow_systems::drag_closure::{Sphericities, holzer_sommerfeld_cd};
use spheroflow_systems::shape::Shape;
use std::path::{Path, PathBuf};

/// Steps of α per degree in the figures (0.5° apart: smooth curves, exact ends at 0° and 90°).
const STEPS_PER_DEGREE: u32 = 2;

/// A length in mm, to six significant digits (no float noise such as 12.000000000000002).
fn mm(metres: f64) -> String {
    significant(metres * 1e3)
}

/// `x` to six significant digits, shortest form.
fn significant(x: f64) -> String {
    format!("{x:.5e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |rounded| rounded.to_string())
}

/// The second line of every heading: the particle, and the conventions that set the curves.
fn particle(grid: &ClosureGrid) -> String {
    format!(
        "spherocylinder L = {} mm, 2R = {} mm, L/2R = {}; {} Reynolds number",
        mm(grid.length),
        mm(grid.diameter),
        significant(grid.length / grid.diameter),
        grid.options.reynolds,
    )
}

/// The curves of one coefficient: `f(Re_c, α)` against α in degrees, one per `(re, voidage)` of
/// the grid; the closures see `Re_c`, the grid's Re under its Reynolds convention.
fn curves(grid: &ClosureGrid, f: impl Fn(f64, f64) -> f64) -> Vec<Curve> {
    let several_voidages = grid.voidage.len() > 1;
    let mut curves = Vec::new();
    for &re in &grid.reynolds {
        for &voidage in &grid.voidage {
            let re_c = grid.options.reynolds.apply(re, voidage);
            let points = (0..=90 * STEPS_PER_DEGREE)
                .map(|k| {
                    let alpha_deg = f64::from(k) / f64::from(STEPS_PER_DEGREE);
                    (alpha_deg, f(re_c, alpha_deg.to_radians()))
                })
                .collect();
            let label = if several_voidages {
                format!("Re = {re}, ε_f = {voidage}")
            } else {
                format!("Re = {re}")
            };
            curves.push(Curve { label, points });
        }
    }
    curves
}

/// The heading of a lift or torque column: the correlation by name, and where its coefficients
/// come from.
fn title(column: &Column) -> String {
    let (author, quantity) = (column.fit.source, column.quantity);
    match &column.file {
        None => format!("{author} {quantity}, fit for L/2R = 4"),
        // The file's name only: a long path would run off the figure.
        Some(file) => format!(
            "Custom {quantity}, {author} form, coefficients from {}",
            file.file_name()
                .map_or_else(|| file.display().to_string(), |name| name.to_string_lossy().into_owned())
        ),
    }
}

/// The figure of one lift or torque column.
fn column_figure(grid: &ClosureGrid, column: &Column) -> LineFamily {
    let y_label = format!("{} (–)", column.quantity);
    LineFamily {
        title: title(column),
        subtitle: particle(grid),
        x_label: "incidence α (°)".into(),
        y_label,
        x_range: (0.0, 90.0),
        y_range: None,
        curves: curves(grid, |re, alpha| column.correlation.coefficient(re, alpha)),
    }
}

/// The drag figure: Hölzer–Sommerfeld C_D of the grid's particle.
fn drag_figure(grid: &ClosureGrid, shape: &Shape) -> LineFamily {
    LineFamily {
        title: "Hölzer–Sommerfeld (2008) drag coefficient C_D".into(),
        subtitle: format!("{}; lengthwise sphericity {}", particle(grid), grid.options.lengthwise),
        x_label: "incidence α (°)".into(),
        y_label: "drag coefficient C_D (–)".into(),
        x_range: (0.0, 90.0),
        y_range: None,
        curves: curves(grid, |re, alpha| {
            holzer_sommerfeld_cd(re, &Sphericities::new(shape, alpha, grid.options.lengthwise))
        }),
    }
}

/// Draw every figure of `grid` into the folder `dir` (made if missing), each PNG written
/// atomically; returns the files in order: `cd.png`, then the lift and torque columns'.
pub fn write_figures(grid: &ClosureGrid, dir: &Path) -> Result<Vec<PathBuf>, ClosuresError> {
    let shape = grid.checked_shape()?;
    std::fs::create_dir_all(dir).map_err(|source| ClosuresError::Io {
        file: dir.to_owned(),
        source,
    })?;
    let figures =
        std::iter::once(("cd", drag_figure(grid, &shape))).chain(grid.columns().into_iter().map(|c| (c.name, column_figure(grid, &c))));
    let mut files = Vec::new();
    for (name, figure) in figures {
        let file = dir.join(format!("{name}.png"));
        figure.write_png(&file)?;
        files.push(file);
    }
    Ok(files)
}
