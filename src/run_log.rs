//! The per-run CSV log: energies, contacts and overlap at a fixed interval of simulated time.
//! Each line goes to the file in one write, so a killed run leaves only whole lines.

use spheroflow_systems::diagnostics::BedEnergy;
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Column names of the log, in order.
pub const COLUMNS: &str = "step,time_s,kinetic_translational_J,kinetic_rotational_J,potential_J,max_speed_m_s,contacts_particle,contacts_wall,max_overlap_over_width,neighbour_builds";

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
}

/// An open log file.
#[derive(Debug)]
pub struct RunLog {
    file: File,
}

impl RunLog {
    /// Create the log at `path` with its header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut file = File::create(path)?;
        file.write_all(format!("{COLUMNS}\n").as_bytes())?;
        Ok(Self { file })
    }

    /// Append one line.
    pub fn write(&mut self, l: &LogLine) -> std::io::Result<()> {
        let line = format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{},{},{:.6e},{}\n",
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
        self.file.write_all(line.as_bytes())
    }
}
