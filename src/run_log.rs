//! The per-run CSV log: energies, contacts and overlap at a fixed interval of simulated time.
//! Each line goes to the file in one write, so a killed run leaves only whole lines.

use spheroflow_systems::diagnostics::BedEnergy;
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Column names of the log, in order.
pub const COLUMNS: &str = "step,time_s,kinetic_translational_J,kinetic_rotational_J,potential_J,max_speed_m_s,contacts_particle,contacts_wall,max_overlap_over_width,neighbour_builds";

/// Extra columns of a run with gas.
pub const GAS_COLUMNS: &str = "pressure_drop_Pa,gas_mass_in_kg_s,gas_mass_out_kg_s,pressure_iterations";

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
}

/// An open log file.
#[derive(Debug)]
pub struct RunLog {
    file: File,
}

impl RunLog {
    /// Create the log at `path` with its header (and the gas columns when `gas`).
    pub fn create(path: &Path, gas: bool) -> std::io::Result<Self> {
        let mut file = File::create(path)?;
        let header = if gas {
            format!("{COLUMNS},{GAS_COLUMNS}\n")
        } else {
            format!("{COLUMNS}\n")
        };
        file.write_all(header.as_bytes())?;
        Ok(Self { file })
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
        line.push('\n');
        self.file.write_all(line.as_bytes())
    }
}
