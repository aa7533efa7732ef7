//! A run of a validation case that has finished: its plan, its folder and what it wrote, read
//! back for the checks.

use crate::commands::study::DoneMarker;
use crate::input::validate::RunPlan;
use crate::output::sample::Sample;
use crate::output::sample_file::{SAMPLES_FILE, SampleReader};
use crate::run::checkpoint::Checkpoint;
use crate::run::run_folder::{FINAL_CHECKPOINT, LOG_FILE};
use crate::run::simulation::Simulation;
use anyhow::{Context, Result, bail};
use std::path::PathBuf;

/// The log's pressure-drop column.
const PRESSURE_DROP: &str = "pressure_drop_Pa";

/// A finished run.
#[derive(Clone, Debug)]
pub struct FinishedRun {
    /// Its name in the case.
    pub name: String,
    /// Its output folder.
    pub folder: PathBuf,
    /// The plan it ran.
    pub plan: RunPlan,
    /// What its marker records.
    pub marker: DoneMarker,
}

impl FinishedRun {
    /// The final state, rebuilt from `final.ckpt` on one thread.
    pub fn final_state(&self) -> Result<Simulation> {
        let path = self.folder.join(FINAL_CHECKPOINT);
        let checkpoint = Checkpoint::read(&path).with_context(|| format!("run {}", self.name))?;
        Simulation::resume(self.plan.clone(), checkpoint, &path, 1)
            .with_context(|| format!("run {}: cannot rebuild its final state", self.name))
    }

    /// The column `name` of `log.csv` against its `time_s` column, in order of time.
    pub fn log_series(&self, name: &str) -> Result<Vec<(f64, f64)>> {
        let path = self.folder.join(LOG_FILE);
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let find = |column: &str| {
            header
                .iter()
                .position(|c| *c == column)
                .with_context(|| format!("{} has no column `{column}`", path.display()))
        };
        let (time, value) = (find("time_s")?, find(name)?);
        let mut series = Vec::new();
        for (row, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            let number = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
            match (number(time), number(value)) {
                (Some(t), Some(v)) => series.push((t, v)),
                _ => bail!("{}: row {} has no number in `time_s` or `{name}`", path.display(), row + 2),
            }
        }
        Ok(series)
    }

    /// The gas column's own weight per area, `ρ_f |g| H` (Pa, `H` the box height): what the
    /// log's pressure drop (the distributor's pressure against the outlet's) holds besides the bed.
    pub fn gas_column(&self) -> Result<f64> {
        let gas = self.plan.gas.as_ref().with_context(|| format!("run {} has no gas", self.name))?;
        Ok(gas.settings.density * self.plan.scenario.gravity.length() * self.plan.scenario.domain.size.z)
    }

    /// The log's pressure drop less the gas column ([`Self::gas_column`]), against time.
    pub fn bed_pressure_drop(&self) -> Result<Vec<(f64, f64)>> {
        let column = self.gas_column()?;
        Ok(self.log_series(PRESSURE_DROP)?.into_iter().map(|(t, p)| (t, p - column)).collect())
    }

    /// The buoyant weight per area of `particles` of the run's particles, `N (ρ_p − ρ_f) V |g| / A`
    /// (Pa, `A` the box's cross-section): what a fluidised bed's pressure drop carries.
    pub fn buoyant_weight_per_area(&self, particles: usize) -> Result<f64> {
        let gas = self.plan.gas.as_ref().with_context(|| format!("run {} has no gas", self.name))?;
        let scenario = &self.plan.scenario;
        let size = scenario.domain.size;
        Ok(
            particles as f64 * (scenario.particles.density - gas.settings.density) * self.plan.shape.volume() * scenario.gravity.length()
                / (size.x * size.y),
        )
    }

    /// Every sample of `samples.bin`, in order of time.
    pub fn samples(&self) -> Result<Vec<Sample>> {
        let path = self.folder.join(SAMPLES_FILE);
        let reader = SampleReader::open(&path).with_context(|| format!("run {} (does its scenario set output.sampling?)", self.name))?;
        let samples = reader.samples(0..reader.times().len())?;
        samples.map(|s| s.map_err(anyhow::Error::from)).collect()
    }
}
