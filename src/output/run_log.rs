//! The per-run CSV log: energies, contacts and overlap at a fixed interval of simulated time.
//! Each line goes to the file in one write, so a killed run leaves only whole lines.

use spheroflow_systems::diagnostics::BedEnergy;
use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;

/// Column names of the log, in order.
pub const COLUMNS: &str = "step,time_s,kinetic_translational_J,kinetic_rotational_J,potential_J,max_speed_m_s,contacts_particle,contacts_wall,max_overlap_over_width,neighbour_builds";

/// Extra columns of a run with gas.
pub const GAS_COLUMNS: &str = "pressure_drop_Pa,gas_mass_in_kg_s,gas_mass_out_kg_s,pressure_iterations";

/// Column of the share of particles whose Reynolds number lies outside the lift fit's range
/// (runs with lift; [`spheroflow_systems::fitted_range`]).
pub const LIFT_RANGE_COLUMN: &str = "lift_outside_fit";

/// Column of the share outside the pitching-torque fit's range (runs with the pitching torque).
pub const TORQUE_RANGE_COLUMN: &str = "torque_outside_fit";

/// Which optional columns a log has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogColumns {
    /// The gas balance ([`GAS_COLUMNS`]).
    pub gas: bool,
    /// [`LIFT_RANGE_COLUMN`].
    pub lift: bool,
    /// [`TORQUE_RANGE_COLUMN`].
    pub torque: bool,
}

/// The gas part of a log line.
#[derive(Clone, Copy, Debug)]
pub struct GasLine {
    /// Pressure at the inflow face relative to the outlet (Pa).
    pub pressure_drop: f64,
    /// Gas mass flux in through the bottom (kg/s).
    pub mass_in: f64,
    /// Gas mass flux out through the top (kg/s).
    pub mass_out: f64,
    /// Iterations of the last pressure solve.
    pub pressure_iterations: usize,
}

/// One line of the log.
#[derive(Clone, Copy, Debug)]
pub struct LogLine {
    /// DEM step.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Energies of the bed.
    pub energy: BedEnergy,
    /// Touching particle–particle contacts.
    pub contacts_particle: u64,
    /// Touching particle–wall contacts (end spheres).
    pub contacts_wall: u64,
    /// Largest overlap over the particle width.
    pub max_overlap_over_width: f64,
    /// Neighbour-list builds so far.
    pub neighbour_builds: u64,
    /// The gas balance, when there is a gas.
    pub gas: Option<GasLine>,
    /// Share of the particles whose Reynolds number, as the drag would evaluate it now, lies
    /// outside the lift fit's range, when there is lift.
    pub lift_outside_fit: Option<f64>,
    /// The same for the pitching-torque fit, when there is a pitching torque.
    pub torque_outside_fit: Option<f64>,
}

/// An open log file.
#[derive(Debug)]
pub struct RunLog {
    file: File,
    length: u64,
}

impl RunLog {
    /// Create the log at `path` with its header: [`COLUMNS`], then the optional `columns`.
    pub fn create(path: &Path, columns: LogColumns) -> std::io::Result<Self> {
        let mut file = File::create(path)?;
        let optional = [
            (columns.gas, GAS_COLUMNS),
            (columns.lift, LIFT_RANGE_COLUMN),
            (columns.torque, TORQUE_RANGE_COLUMN),
        ];
        let mut header = COLUMNS.to_owned();
        for (_, names) in optional.iter().filter(|(on, _)| *on) {
            header.push(',');
            header.push_str(names);
        }
        header.push('\n');
        file.write_all(header.as_bytes())?;
        Ok(Self {
            file,
            length: header.len() as u64,
        })
    }

    /// Continue the log at `path` of a run stopped when it was `length` bytes long: what was
    /// logged after that is cut off, and lines are appended from there. A log shorter than that
    /// is not this run's and is refused.
    pub fn resume(path: &Path, length: u64) -> std::io::Result<Self> {
        let file = OpenOptions::new().write(true).open(path)?;
        let found = file.metadata()?.len();
        if found < length {
            return Err(std::io::Error::other(format!(
                "{} holds {found} bytes, the checkpoint was written when it held {length}",
                path.display()
            )));
        }
        file.set_len(length)?;
        let mut file = file;
        file.seek(SeekFrom::End(0))?;
        Ok(Self { file, length })
    }

    /// Flush the lines written so far to disk.
    pub fn sync(&self) -> std::io::Result<()> {
        self.file.sync_all()
    }

    /// Bytes in the log so far.
    pub fn length(&self) -> u64 {
        self.length
    }

    /// Append one line.
    pub fn write(&mut self, l: &LogLine) -> std::io::Result<()> {
        let mut line = format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{},{},{:.6e},{}",
            l.step,
            l.time,
            l.energy.translational,
            l.energy.rotational,
            l.energy.potential,
            l.energy.max_speed,
            l.contacts_particle,
            l.contacts_wall,
            l.max_overlap_over_width,
            l.neighbour_builds
        );
        if let Some(g) = &l.gas {
            line.push_str(&format!(
                ",{:.9e},{:.9e},{:.9e},{}",
                g.pressure_drop, g.mass_in, g.mass_out, g.pressure_iterations
            ));
        }
        for share in [l.lift_outside_fit, l.torque_outside_fit].into_iter().flatten() {
            line.push_str(&format!(",{share:.6}"));
        }
        line.push('\n');
        if let Err(e) = self.file.write_all(line.as_bytes()) {
            // Best effort: cut a partly written line off again, so the log stays whole.
            let _ = self.file.set_len(self.length);
            return Err(e);
        }
        self.length += line.len() as u64;
        Ok(())
    }
}
