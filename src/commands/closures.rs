//! `spheroflow closures`: the closure table ([`crate::output::closure_table`]) with the custom
//! fits given, to a file or standard output, and its figures ([`crate::output::closure_plot`]).

use crate::output::closure_plot::write_figures;
use crate::output::closure_table::{ClosureGrid, read_lift_fit, read_torque_fit};
use std::path::Path;

/// `spheroflow closures`: `grid` with the custom fits read from the files `fits` (lift, torque),
/// the table to `out` or standard output, the figures to `plot`; what was written is said on
/// standard output, or on standard error when standard output is the table.
pub fn write_closures(
    mut grid: ClosureGrid,
    fits: (Option<&Path>, Option<&Path>),
    out: Option<&Path>,
    plot: Option<&Path>,
) -> anyhow::Result<()> {
    grid.lift_fit = fits.0.map(read_lift_fit).transpose()?;
    grid.torque_fit = fits.1.map(read_torque_fit).transpose()?;
    let rows = grid.emit(out)?;
    let say = |message: String| {
        if out.is_some() {
            println!("{message}")
        } else {
            eprintln!("{message}")
        }
    };
    if let Some(file) = out {
        say(format!("wrote {rows} rows to {}", file.display()));
    }
    if let Some(dir) = plot {
        let files = write_figures(&grid, dir)?;
        say(format!("wrote {} figures to {}", files.len(), dir.display()));
    }
    Ok(())
}
